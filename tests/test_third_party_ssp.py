"""SSPs written for other tools, run in our master and in the tool they were
written for (test data under ``tests/third_party/<tool>/``, each with its
licence and a README naming its source).

libcosim's demo (``tests/third_party/libcosim/demo.ssp``): a crane controller
and a knuckle-boom crane in a closed loop, libcosim's step given only by its
``com.opensimulationplatform`` annotation. libcosim's fixed-step algorithm
steps every FMU from the same values and exchanges them afterwards: our
``--algorithm jacobi``.

Where they differ: from the third step on, some outputs differ in their last
bit (the FMUs' arithmetic is not reached through exactly the same calls), and
the closed loop amplifies that round-off: 4e-13 (relative) after 200 steps,
1e-8 after 1000, 3e-6 after 3000. The comparison therefore covers the first
500 steps (0.05 s), where the round-off is still below 1e-11, at 1e-9.
"""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

import pytest

from conftest import REPO

THIRD_PARTY = Path(__file__).resolve().parent / "third_party"
TOL = 1e-9


@pytest.fixture(scope="module")
def pneutronic() -> Path:
    """The CLI binary: $PNEUTRONIC_BIN, else built (debug) with cargo."""
    if os.environ.get("PNEUTRONIC_BIN"):
        return Path(os.environ["PNEUTRONIC_BIN"])
    subprocess.run(["cargo", "build", "-q", "-p", "pneutronic-cli"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "pneutronic"


def run_ours(pneutronic: Path, system: Path, out: Path, *args: str) -> list[dict[str, float]]:
    done = subprocess.run([str(pneutronic), "run", str(system), "--quiet", "--output-dir", str(out), *args],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with open(out / "results.csv", newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def test_libcosims_demo_runs_in_ours_as_in_libcosim(pneutronic, tmp_path):
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ssp = THIRD_PARTY / "libcosim" / "demo.ssp"
    # No step given: ours reads libcosim's annotation too.
    ours = run_ours(pneutronic, ssp, tmp_path / "ours", "--algorithm", "jacobi", "--stop-time", "0.05")
    assert len(ours) == 501, "0.05 s in steps of 1e-4"
    assert ours[1]["time"] == pytest.approx(1e-4, rel=1e-12)

    ex = CosimExecution.from_ssp_file(str(ssp))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    refs = {f"{i.name.decode()}.{v.name.decode()}": (i.index, v.reference)
            for i in ex.slave_infos() for v in ex.slave_variables(i.index)}
    names = [n for n in ours[0] if n != "time"]
    assert len(names) == 9, names
    worst = (0.0, "", 0)
    # libcosim initialises on its first step: t_0 is not observable before.
    for k in range(1, len(ours)):
        assert ex.step()
        for n in names:
            theirs = observer.last_real_values(refs[n][0], [refs[n][1]])[0]
            d = abs(theirs - ours[k][n]) / max(1.0, abs(ours[k][n]))
            if d > worst[0]:
                worst = (d, n, k)
    assert ex.status().current_time == 50_000_000
    assert worst[0] <= TOL, f"libcosim differs from ours by {worst[0]:.3g} (relative) in {worst[1]} at step {worst[2]}"
    # The inline parameter set is applied (KnuckleBoomCrane's mt0_init = 69
    # shows in its first actuator limit), and the loop moves: not two runs
    # that agree by standing still.
    assert ours[0]["KnuckleBoomCrane.Act_Limits[1]"] == pytest.approx(69.0)
    e2 = [r["CraneController.p_Crane.e[2]"] for r in ours]
    assert max(e2) - min(e2) > 1e4
