"""The Rust master (``pneutronic run``) against the independent FMPy master of
``fmpy_master.py``: same systems, same algorithm and step, results equal to a
relative 1e-9 (both Gauss-Seidel and Jacobi), plus closed-form checks so that
both cannot be wrong together.

Systems are written on the fly into a temporary folder, as SSP ``.ssd`` files
with inline and external (``.ssv``) parameter bindings, around the test FMUs
``lag`` (first-order lag with a threshold event) and ``gain`` (y = k*u + offset,
sampled), found like every FMU of the harness (``PNEUTRONIC_FMU_DIRS``).
"""

from __future__ import annotations

import csv
import math
import os
import subprocess
from pathlib import Path

import fmpy
import pytest

from conftest import REPO, fmu_dirs
import fmpy_master

PAPER_FMUS = ("controller", "valve", "cylinder", "piezo")
REL = 1e-9


def find_fmu(stem: str) -> Path:
    for d in fmu_dirs():
        p = d / f"{stem}.fmu"
        if p.is_file():
            return p.resolve()
    pytest.fail(f"{stem}.fmu not found in {', '.join(map(str, fmu_dirs()))}: run `cargo xtask dist` first", pytrace=False)


@pytest.fixture(scope="session")
def pneutronic() -> Path:
    """The CLI binary: $PNEUTRONIC_BIN, else built (debug) with cargo."""
    if os.environ.get("PNEUTRONIC_BIN"):
        return Path(os.environ["PNEUTRONIC_BIN"])
    subprocess.run(["cargo", "build", "-q", "-p", "pneutronic-cli"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "pneutronic"


def read_csv(path: Path) -> tuple[list[str], list[list[float]]]:
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def assert_same(rust: Path, python: Path) -> None:
    (hr, rr), (hp, rp) = read_csv(rust), read_csv(python)
    assert hr == hp, "the two masters record different columns"
    assert len(rr) == len(rp), f"{len(rr)} rows from the Rust master, {len(rp)} from FMPy"
    for a, b in zip(rr, rp):
        for name, x, y in zip(hr, a, b):
            assert math.isclose(x, y, rel_tol=REL, abs_tol=1e-300), f"t = {a[0]}: {name} = {x} (Rust) vs {y} (FMPy)"


def ssd(components: str, connections: str, stop: float = 1.0, step: float | None = None) -> str:
    master = f'<ssc:Annotations><ssc:Annotation type="org.pneutronic.master"><Master stepSize="{step}"/></ssc:Annotation></ssc:Annotations>' if step else ""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="test" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="test">
    <ssd:Elements>{components}</ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}">{master}</ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def component(name: str, source: Path, inline: dict[str, float] | None = None, ssv: str | None = None,
              step_multiple: int | None = None) -> str:
    body = ""
    if inline or ssv:
        body += "<ssd:ParameterBindings>"
        if inline:
            params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in inline.items())
            body += (f'<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="{name}">'
                     f"<ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>")
        if ssv:
            body += f'<ssd:ParameterBinding source="{ssv}"/>'
        body += "</ssd:ParameterBindings>"
    if step_multiple:
        body += (f'<ssc:Annotations><ssc:Annotation type="org.pneutronic.master"><Component stepMultiple="{step_multiple}"/>'
                 "</ssc:Annotation></ssc:Annotations>")
    return f'<ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="{source}">{body}</ssd:Component>'


def connect(a: str, b: str) -> str:
    (ae, ac), (be, bc) = a.split("."), b.split(".")
    return f'<ssd:Connection startElement="{ae}" startConnector="{ac}" endElement="{be}" endConnector="{bc}"/>'


def write_ssv(path: Path, values: dict[str, float]) -> None:
    params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in values.items())
    path.write_text('<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet version="1.0" name="p" '
                    'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">'
                    f"<ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>\n")


def chain(tmp: Path) -> Path:
    """gain (constant 1) -> lag1 -> lag2 -> lag3, parameters from all three kinds of binding."""
    lag, gain = find_fmu("lag"), find_fmu("gain")
    write_ssv(tmp / "lag2.ssv", {"tau": 0.05, "k": 2.0, "threshold": 1.0})
    comps = (component("src", gain, inline={"offset": 1.0, "k": 3.0})
             + component("lag1", lag)
             + component("lag2", lag, ssv="lag2.ssv")
             + component("lag3", lag, inline={"tau": 0.3, "threshold": 0.25}))
    conns = connect("src.y", "lag1.u") + connect("lag1.y", "lag2.u") + connect("lag2.y", "lag3.u")
    path = tmp / "chain.ssd"
    path.write_text(ssd(comps, conns, stop=2.0, step=0.01))
    return path


def loop(tmp: Path) -> Path:
    """Negative feedback: lag1 -> lag2 -> fb (y = 1 - u) -> lag1; a cycle without direct feedthrough."""
    lag, gain = find_fmu("lag"), find_fmu("gain")
    comps = (component("lag1", lag, inline={"tau": 0.05})
             + component("lag2", lag, inline={"tau": 0.1, "k": 1.5})
             + component("fb", gain, inline={"k": -1.0, "offset": 1.0}))
    conns = connect("lag1.y", "lag2.u") + connect("lag2.y", "fb.u") + connect("fb.y", "lag1.u")
    path = tmp / "loop.ssd"
    path.write_text(ssd(comps, conns, stop=2.0, step=0.005))
    return path


def run_both(pneutronic: Path, system: Path, tmp: Path, algorithm: str, *extra: str,
             sets: tuple[str, ...] = (), multiples: tuple[str, ...] = (), stop: float | None = None) -> tuple[Path, Path]:
    out = tmp / f"rust-{algorithm}"
    args = [str(pneutronic), "run", str(system), "--algorithm", algorithm, "--output-dir", str(out),
            "--tolerance", "1e-9", "--allow-unfinished", *extra]
    if stop is not None:
        args += ["--stop-time", repr(stop)]
    for s in sets:
        args += ["--set", s]
    for m in multiples:
        args += ["--step-multiple", m]
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    py = tmp / f"fmpy-{algorithm}.csv"
    fmpy_master.run(system, py, algorithm=algorithm, tolerance=1e-9, stop_time=stop,
                    sets=[tuple(s.split("=", 1)) for s in sets],
                    step_multiples=[tuple(m.split("=", 1)) for m in multiples])
    return out / "results.csv", py


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_master_matches_fmpy_on_a_chain_of_lags(pneutronic, tmp_path, algorithm):
    system = chain(tmp_path)
    rust, py = run_both(pneutronic, system, tmp_path, algorithm, sets=("lag1.tau=0.02", "lag3.k=0.5"))
    assert_same(rust, py)
    header, rows = read_csv(rust)
    col = {n: header.index(n) for n in header}
    # Closed form of the first lag (its input is the constant 3*0 + 1 = 1
    # from t = 0 under both algorithms): y = 1 - exp(-t/0.02).
    for r in rows:
        assert r[col["lag1.y"]] == pytest.approx(1 - math.exp(-r[0] / 0.02), abs=1e-6)
    # Both the --set and the ssv values took effect: lag2 settles at k2*1 = 2,
    # lag3 at 0.5 * 2 = 1 (inline threshold 0.25 crossed once).
    assert rows[-1][col["lag2.y"]] == pytest.approx(2.0, rel=1e-6)
    assert rows[-1][col["lag3.y"]] == pytest.approx(1.0, rel=2e-2)
    assert rows[-1][col["lag3.crossings"]] == 1 and rows[-1][col["lag2.crossings"]] == 1


def test_gauss_seidel_and_jacobi_really_differ(pneutronic, tmp_path):
    """Jacobi delays every link by one step, Gauss-Seidel none in a chain: the
    comparisons above would not notice two masters that mixed them up otherwise."""
    system = chain(tmp_path)
    gs, _ = run_both(pneutronic, system, tmp_path, "gauss-seidel")
    ja, _ = run_both(pneutronic, system, tmp_path, "jacobi")
    (h, a), (_, b) = read_csv(gs), read_csv(ja)
    k = h.index("lag2.y")
    assert max(abs(x[k] - y[k]) for x, y in zip(a, b)) > 1e-3


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-feedthrough", "gauss-seidel-interpolating"])
def test_master_matches_fmpy_on_a_feedback_loop(pneutronic, tmp_path, algorithm):
    system = loop(tmp_path)
    rust, py = run_both(pneutronic, system, tmp_path, algorithm)
    assert_same(rust, py)
    header, rows = read_csv(rust)
    # Steady state of u1 = 1 - 1.5 y1, y1 = u1: y1 = 1 / 2.5 = 0.4.
    assert rows[-1][header.index("lag1.y")] == pytest.approx(0.4, abs=1e-3)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_master_matches_fmpy_multi_rate(pneutronic, tmp_path, algorithm):
    """lag2 steps every 5 communication steps (ssd annotation), lag3 every 2 (--step-multiple)."""
    lag, gain = find_fmu("lag"), find_fmu("gain")
    comps = (component("src", gain, inline={"offset": 1.0}) + component("lag1", lag, inline={"tau": 0.05})
             + component("lag2", lag, step_multiple=5) + component("lag3", lag))
    conns = connect("src.y", "lag1.u") + connect("lag1.y", "lag2.u") + connect("lag2.y", "lag3.u")
    system = tmp_path / "multirate.ssd"
    system.write_text(ssd(comps, conns, stop=0.5, step=0.002))
    rust, py = run_both(pneutronic, system, tmp_path, algorithm, multiples=("lag3=2",))
    assert_same(rust, py)
    header, rows = read_csv(rust)
    k = header.index("lag2.y")
    # lag2 is held between its own steps: its value changes only at the
    # rows where one of its steps ends (every 5th).
    changes = [i for i in range(1, len(rows)) if rows[i][k] != rows[i - 1][k]]
    assert changes and all(i % 5 == 0 for i in changes), changes[:10]
    # ... and at every one of them but the first under Jacobi (whose first
    # step of lag2 sees lag1.y(0) = 0 and stays at 0).
    assert len(changes) >= len(rows) // 5 - 1


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-feedthrough", "gauss-seidel-interpolating"])
def test_master_matches_fmpy_on_the_paper_system(pneutronic, tmp_path, algorithm):
    missing = [s for s in PAPER_FMUS if not any((d / f"{s}.fmu").is_file() for d in fmu_dirs())]
    if missing:
        pytest.skip(f"the paper's FMUs are not built yet ({', '.join(missing)}.fmu missing)")
    fmu_dir = next(d for d in fmu_dirs() if (d / "valve.fmu").is_file())
    system = tmp_path / "positioning.ssd"
    text = (REPO / "systems" / "positioning.ssd").read_text().replace('source="resources/', f'source="{fmu_dir}/')
    system.write_text(text)
    rust, py = run_both(pneutronic, system, tmp_path, algorithm, stop=0.5)
    assert_same(rust, py)


def test_fmpy_reproduces_the_paper_experiment(pneutronic, tmp_path):
    """``pneutronic run`` with no arguments but the algorithm (the paper's
    experiment, 5 s) against the FMPy master on the same system. The system's
    own algorithm is ``adaptive``, which the FMPy master does not implement:
    both run ``gauss-seidel``. systems/positioning.ssd with the
    scenario bound the SSP way (a system-level ParameterBinding of
    systems/paper-experiment.ssv), and no tolerance: each FMU then runs at its
    own DefaultExperiment tolerance, which is what the Rust master gives each
    instance when none is asked for. The whole CSV, every column and row, to a
    relative 1e-9."""
    missing = [s for s in PAPER_FMUS if not any((d / f"{s}.fmu").is_file() for d in fmu_dirs())]
    if missing:
        pytest.skip(f"the paper's FMUs are not built yet ({', '.join(missing)}.fmu missing)")
    fmu_dir = next(d for d in fmu_dirs() if (d / "valve.fmu").is_file())
    out = tmp_path / "rust"
    done = subprocess.run([str(pneutronic), "run", "--quiet", "--algorithm", "gauss-seidel", "--output-dir", str(out),
                           "--fmu-dir", str(fmu_dir)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr

    (tmp_path / "paper-experiment.ssv").write_text((REPO / "systems" / "paper-experiment.ssv").read_text())
    text = (REPO / "systems" / "positioning.ssd").read_text().replace('source="resources/', f'source="{fmu_dir}/')
    text = text.replace("<ssd:Elements>", '<ssd:ParameterBindings><ssd:ParameterBinding source="paper-experiment.ssv"/>'
                        "</ssd:ParameterBindings><ssd:Elements>", 1)
    system = tmp_path / "positioning.ssd"
    system.write_text(text)
    py = tmp_path / "fmpy.csv"
    fmpy_master.run(system, py, algorithm="gauss-seidel")
    assert_same(out / "results.csv", py)
    header, rows = read_csv(py)
    assert rows[-1][0] == 5.0 and len(rows) == 5001
    # the run is the experiment that ends positioned (phase 6 = Done)
    assert rows[-1][header.index("bec.phase")] == 6
