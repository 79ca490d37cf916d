"""``pneutronic run X.fmu`` against FMPy's ``simulate_fmu`` on the same FMU.

- ``--input FILE``: the same CSV as FMPy's ``input=`` (read with FMPy's own
  ``read_csv``) drives the lag test model; the continuous input ``u`` is
  interpolated linearly between rows, the tunable parameter ``k`` holds its
  last row's value, a repeated time is a jump taken at that time. FMPy sets
  each value at the communication point and holds it over the step, as the
  master does, so the two runs agree at every communication point.

Where they cannot agree: FMPy adds a communication point at an input event
(a repeated time, a change of a discrete column) when the FMU can change its
step size; the master keeps its fixed step. The file below puts its events
on the communication grid, where both take them at the same point.
"""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from conftest import REPO, fmu_dirs

# Rows between the grid points too (0.2505), a jump of u at 0.4 and steps of
# k at 0.25 and 0.7, the last row before the stop time (held after it).
INPUT = """time,u,k
0,0,1
0.1,0.5,1
0.25,1,2
0.2505,0.8,2
0.4,1,2
0.4,-0.5,2
0.7,0.2,3
0.9,0.4,3
"""


def find_fmu(stem: str) -> Path:
    for d in fmu_dirs():
        if (d / f"{stem}.fmu").is_file():
            return d / f"{stem}.fmu"
    pytest.skip(f"{stem}.fmu is not built: run `cargo xtask dist`")


@pytest.fixture(scope="module")
def pneutronic() -> Path:
    """The CLI binary: $PNEUTRONIC_BIN, else built (debug) with cargo."""
    if os.environ.get("PNEUTRONIC_BIN"):
        return Path(os.environ["PNEUTRONIC_BIN"])
    subprocess.run(["cargo", "build", "-q", "-p", "pneutronic-cli"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "pneutronic"


def rows(path: Path) -> list[dict[str, float]]:
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def test_input_file_drives_the_fmu_as_fmpy_does(pneutronic, tmp_path):
    lag = find_fmu("lag")
    table = tmp_path / "input.csv"
    table.write_text(INPUT)
    out = tmp_path / "ours"
    done = subprocess.run([str(pneutronic), "run", str(lag), "--input", str(table), "--quiet",
                           "--output-dir", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "is not connected" not in done.stderr, "the file gives u its values"
    ours = rows(out / "results.csv")

    theirs = simulate_fmu(str(lag), fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
                          input=read_csv(table), output=["y"])
    assert len(theirs) == len(ours) == 1001
    t_theirs = theirs["time"]
    t_ours = np.array([r["time"] for r in ours])
    assert np.array_equal(t_theirs, t_ours)
    y_theirs = theirs["y"]
    y_ours = np.array([r["lag.y"] for r in ours])
    worst = np.max(np.abs(y_theirs - y_ours))
    assert worst <= 1e-9, f"lag.y differs from FMPy by {worst:.3g} at t = {t_ours[np.argmax(np.abs(y_theirs - y_ours))]}"
    # Not trivially equal: the input moved y far from its start value and
    # back (u jumps to -0.5 at 0.4), and the jump shows within one step.
    k = int(round(0.4 / 1e-3))
    assert y_ours.max() > 0.5 and y_ours[-1] < y_ours.max()
    assert y_ours[k + 1] < y_ours[k]


def test_an_input_file_naming_an_output_is_refused_before_anything_runs(pneutronic, tmp_path):
    lag = find_fmu("lag")
    table = tmp_path / "input.csv"
    table.write_text("time,y\n0,1\n")
    out = tmp_path / "ours"
    done = subprocess.run([str(pneutronic), "run", str(lag), "--input", str(table), "--quiet",
                           "--output-dir", str(out)], capture_output=True, text=True)
    assert done.returncode != 0
    assert f"input file {table}, column 'y': lag.y is neither an input nor a tunable parameter" in done.stderr
    assert not (out / "results.csv").exists()
