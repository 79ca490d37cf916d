"""SSPs written for other tools, run in our master and in the tool they were
written for (test data under ``tests/third_party/<tool>/``, each with its
licence and a README naming its source).

libcosim's demo (``tests/third_party/libcosim/demo.ssp``): a crane controller
and a knuckle-boom crane in a closed loop, libcosim's step given only by its
``com.opensimulationplatform`` annotation. libcosim's fixed-step algorithm
steps every FMU from the same values and exchanges them afterwards: our
``--algorithm jacobi``.

Where they differ, and why: libcosim keeps time in integer nanoseconds and
gives each fmi2DoStep the difference of its two communication points
converted to double (``to_double_duration`` in libcosim's
``include/cosim/time.hpp``), so from t = 0 its step sizes differ from 1e-4 in
the last bits, while ours is h exactly. The closed loop amplifies that
round-off: 4e-13 (relative) after 200 steps, 1e-8 after 1000, 3e-6 after 3000.
(With the master's step computed libcosim's way the two runs were identical to
the bit over 5000 steps: checked by hand, not in the tests.) The comparison of
the archive therefore covers its first 500 steps, where the round-off is below
1e-11, at 1e-9. libcosim's second system starts at t = 5 s, where its step
differences vanish in the rounding of t + h: there the runs agree to the bit,
and the whole run is compared.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import zipfile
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


def libcosim_agrees(system: Path, ours: list[dict[str, float]], step_ns: int | None = None) -> None:
    """Run ``system`` in libcosim for as many steps as ``ours`` has, and
    compare every recorded output at every communication point after t_0."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(system), step_ns)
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
    assert ex.status().current_time == round(ours[-1]["time"] * 1e9)
    assert worst[0] <= TOL, f"libcosim differs from ours by {worst[0]:.3g} (relative) in {worst[1]} at step {worst[2]}"


def test_libcosims_demo_archive_runs_in_ours_as_in_libcosim(pneutronic, tmp_path):
    pytest.importorskip("libcosimpy")
    ssp = THIRD_PARTY / "libcosim" / "demo.ssp"
    # No step given: ours reads libcosim's annotation too.
    ours = run_ours(pneutronic, ssp, tmp_path / "ours", "--algorithm", "jacobi", "--stop-time", "0.05")
    assert len(ours) == 501, "0.05 s in steps of 1e-4"
    assert ours[1]["time"] == pytest.approx(1e-4, rel=1e-12)
    libcosim_agrees(ssp, ours)
    # The inline parameter set is applied (KnuckleBoomCrane's mt0_init = 69
    # shows in its first actuator limit), and the loop moves: not two runs
    # that agree by standing still.
    assert ours[0]["KnuckleBoomCrane.Act_Limits[1]"] == pytest.approx(69.0)
    e2 = [r["CraneController.p_Crane.e[2]"] for r in ours]
    assert max(e2) - min(e2) > 1e4


def test_libcosims_demo_without_a_step_starting_at_5_s_runs_in_ours_as_in_libcosim(pneutronic, tmp_path):
    pytest.importorskip("libcosimpy")
    # libcosim's layout: the .ssd two folders below fmi2/ with the FMUs.
    ssd = tmp_path / "ssp" / "demo" / "no_algorithm_element" / "SystemStructure.ssd"
    ssd.parent.mkdir(parents=True)
    shutil.copy(THIRD_PARTY / "libcosim" / "ssp" / "demo" / "no_algorithm_element" / "SystemStructure.ssd", ssd)
    (tmp_path / "fmi2").mkdir()
    with zipfile.ZipFile(THIRD_PARTY / "libcosim" / "demo.ssp") as z:
        for name in ("CraneController.fmu", "KnuckleBoomCrane.fmu"):
            (tmp_path / "fmi2" / name).write_bytes(z.read(name))
    # The file gives neither step nor stop time: both tools are told them.
    ours = run_ours(pneutronic, ssd, tmp_path / "ours", "--algorithm", "jacobi", "--step", "1e-4",
                    "--stop-time", "5.1")
    assert ours[0]["time"] == 5.0, "the file's start time"
    assert len(ours) == 1001
    libcosim_agrees(ssd, ours, step_ns=100_000)
    assert ours[0]["KnuckleBoomCrane.Act_Limits[1]"] == pytest.approx(69.0)
