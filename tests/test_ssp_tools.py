"""Our SSP files and FMUs in other people's tools, as a user would run them.

- Every ``.ssd`` and ``.ssv`` the project ships or writes is valid against the
  official SSP 1.0 XML schemas (the XSDs that FMPy ships, checked with lxml).
- The ``.ssp`` of ``pneutronic export-ssp`` runs in ecos (CLI and Python API)
  and in libcosim, and both agree with ``pneutronic run --algorithm jacobi`` on
  the same archive to 1e-9 at every communication point.
- Each of our FMUs alone runs in both.

What the tools need, from their sources: ecos applies parameter sets only when
one is named (``--parameterSet``, ``init(parameter_set=...)``): every set of the
export carries the scenario's name for that. libcosim applies every binding
and takes its step from the ``com.opensimulationplatform`` annotation: it needs
nothing.
"""

from __future__ import annotations

import csv
import os
import stat
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

from conftest import REPO, fmu_dirs
import fmpy_master

PAPER_FMUS = ("controller", "valve", "cylinder", "piezo")
SCHEMAS = Path(fmpy.__file__).parent / "ssp" / "schema"
SCHEMA_OF_ROOT = {
    "SystemStructureDescription": "SystemStructureDescription.xsd",
    "ParameterSet": "SystemStructureParameterValues.xsd",
}
SCENARIO = "paper-experiment"
TOL = 1e-9

# What is compared at each communication point t_k: outputs whose value at
# t_k does not depend on an input set at t_k (states). ecos reads values
# after it has set the next inputs, so a direct-feedthrough output
# (sep.y_load = y_base + x) shows there the new input already: sep.x stands
# for the piezo instead. libcosim records before setting inputs, as we do,
# so there sep.y_load is compared too. The controller's commands answer the
# y set at a sample instant (the sample runs when y arrives): ecos shows at
# t_k the sample of t_k, which we record after the step from t_k, at
# t_(k+1); libcosim shows what we show.
SAMPLED = ("bec.u1", "bec.u2", "bec.u3", "bec.u_a")
COMPARED = (
    "dpa.section_supply_1", "dpa.section_1_exhaust", "dpa.section_supply_2", "dpa.section_2_exhaust",
    "dpf.opening",
    "mpl.y", "mpl.v", "mpl.a",
    "sep.x", "sep.V_amp", "sep.F_a",
)


def validate(xml: bytes, origin: str) -> None:
    """Assert that the document is valid against the SSP 1.0 schema of its root."""
    root = etree.fromstring(xml)
    name = etree.QName(root).localname
    assert name in SCHEMA_OF_ROOT, f"{origin}: root element {name} is no SSP document"
    schema = etree.XMLSchema(etree.parse(str(SCHEMAS / SCHEMA_OF_ROOT[name])))
    if not schema.validate(root):
        errors = "\n".join(f"  line {e.line}: {e.message}" for e in schema.error_log)
        pytest.fail(f"{origin} is not valid SSP 1.0:\n{errors}", pytrace=False)


def paper_fmu_dir() -> Path:
    missing = [s for s in PAPER_FMUS if not any((d / f"{s}.fmu").is_file() for d in fmu_dirs())]
    if missing:
        pytest.skip(f"the paper's FMUs are not built yet ({', '.join(missing)}.fmu missing): run `cargo xtask dist`")
    return next(d for d in fmu_dirs() if all((d / f"{s}.fmu").is_file() for s in PAPER_FMUS))


@pytest.fixture(scope="session")
def pneutronic() -> Path:
    """The CLI binary: $PNEUTRONIC_BIN, else built (debug) with cargo."""
    if os.environ.get("PNEUTRONIC_BIN"):
        return Path(os.environ["PNEUTRONIC_BIN"])
    subprocess.run(["cargo", "build", "-q", "-p", "pneutronic-cli"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "pneutronic"


@pytest.fixture(scope="session")
def exported(pneutronic, tmp_path_factory) -> Path:
    """The paper's system exported as an .ssp, with its default scenario."""
    fmu_dir = paper_fmu_dir()
    out = tmp_path_factory.mktemp("export") / "positioning.ssp"
    done = subprocess.run([str(pneutronic), "export-ssp", "--fmu-dir", str(fmu_dir), "-o", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out


def own_tolerances(fmu_dir: Path) -> list[str]:
    """ecos and libcosim read no org.pneutronic.master annotation, so an FMU
    whose tolerance positioning.ssd sets (the cylinder's) runs there at its own
    DefaultExperiment tolerance: the ``--tolerance`` arguments that make our run
    do the same."""
    system = fmpy_master.read_ssd(REPO / "systems" / "positioning.ssd")
    args = []
    for c in system.components:
        if c.tolerance is not None:
            own = fmpy.read_model_description(str(fmu_dir / Path(c.source).name)).defaultExperiment.tolerance
            args += ["--tolerance", f"{c.name}={own}"]
    return args


@pytest.fixture(scope="session")
def ours(pneutronic, exported, tmp_path_factory) -> list[dict[str, float]]:
    """``pneutronic run --algorithm jacobi`` on the exported archive: a row a point."""
    out = tmp_path_factory.mktemp("ours")
    done = subprocess.run([str(pneutronic), "run", str(exported), "--algorithm", "jacobi", "--quiet", "--allow-unfinished",
                           *own_tolerances(paper_fmu_dir()), "--output-dir", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with open(out / "results.csv", newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def ecos_binary() -> Path:
    ecospy = pytest.importorskip("ecospy")
    exe = Path(ecospy.__file__).parent / "binaries" / "ecos"
    # The wheel may unpack it without the execute bit.
    if not os.access(exe, os.X_OK):
        exe.chmod(exe.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return exe


def assert_agree(name: str, theirs: list[dict[str, float]], ours: list[dict[str, float]], names) -> None:
    assert len(theirs) == len(ours), f"{name}: {len(theirs)} points, ours {len(ours)}"
    worst = (0.0, "", 0)
    for k, (a, b) in enumerate(zip(theirs, ours)):
        for n in names:
            d = abs(a[n] - b[n])
            if d > worst[0]:
                worst = (d, n, k)
    assert worst[0] <= TOL, (f"{name} differs from pneutronic (jacobi) by {worst[0]:.3g} "
                             f"in {worst[1]} at point {worst[2]} (t = {ours[worst[2]]['time']})")


# ---------------------------------------------------------------------------
# Schemas
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted((REPO / "systems").glob("*.ss[dv]")), ids=lambda p: p.name)
def test_shipped_files_are_valid_ssp(path):
    validate(path.read_bytes(), str(path.relative_to(REPO)))


def test_the_exported_archive_is_valid_ssp_and_packs_every_scenario(exported):
    with zipfile.ZipFile(exported) as z:
        names = z.namelist()
        for n in names:
            if n.endswith((".ssd", ".ssv")):
                validate(z.read(n), f"{exported.name}!{n}")
        ssd = z.read("SystemStructure.ssd").decode()
    shipped = sorted(p.name for p in (REPO / "systems").glob("*.ssv"))
    assert sorted(n.removeprefix("resources/") for n in names if n.endswith(".ssv")) == shipped
    # Every parameter set of the description carries the scenario's name.
    root = etree.fromstring(ssd.encode())
    sets = root.findall(".//{http://ssp-standard.org/SSP1/SystemStructureParameterValues}ParameterSet")
    assert sets and {s.get("name") for s in sets} == {SCENARIO}


def test_a_file_the_schema_refuses_is_reported_with_its_line():
    bad = (REPO / "systems" / "positioning.ssd").read_text().replace("ssd:Annotations>", "ssc:Annotations>")
    with pytest.raises(pytest.fail.Exception, match=r"not valid SSP 1.0:\n  line \d+: .*Annotations"):
        validate(bad.encode(), "edited")


# ---------------------------------------------------------------------------
# ecos
# ---------------------------------------------------------------------------


def test_ecos_cli_runs_the_export_with_the_parameters_applied(exported, tmp_path):
    exe = ecos_binary()
    done = subprocess.run([str(exe), "simulate", "--path", str(exported), "--stepSize", "1e-3", "--stopTime", "0.01",
                           "--parameterSet", SCENARIO, "--noParallel"], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    with open(tmp_path / f"{exported.stem}.csv", newline="") as f:
        rows = [{k.strip(): v.strip() for k, v in row.items()} for row in csv.DictReader(f)]
    # Without the set the slide would start at the cylinder's default 0 and
    # the throttles stay at its 2 mm2 (ecos writes 6 decimals: 0.000001).
    assert float(rows[0]["mpl::y_start[REAL]"]) == pytest.approx(0.2)
    assert float(rows[0]["mpl::section_throttle_1[REAL]"]) == pytest.approx(1.2e-6, abs=5e-7)
    assert float(rows[0]["mpl::y[REAL]"]) == pytest.approx(0.2)


def test_ecos_agrees_with_our_jacobi_at_every_point(exported, ours):
    ecospy = pytest.importorskip("ecospy")
    ecos_binary()
    h = ours[1]["time"] - ours[0]["time"]
    sim = ecospy.EcosSimulation(step_size=h, ssp_path=str(exported))
    try:
        sim.init(parameter_set=SCENARIO)
        theirs = []
        for k in range(len(ours)):
            row = {n: sim.get_real(n.replace(".", "::")) for n in COMPARED + SAMPLED}
            row["time"] = sim.get_time()
            theirs.append(row)
            if k + 1 < len(ours):
                sim.step()
    finally:
        sim.terminate()
    assert theirs[-1]["time"] == pytest.approx(ours[-1]["time"], abs=1e-9)
    assert_agree("ecos", theirs, ours, COMPARED)
    assert_agree("ecos (the sample of t_k, ours after the step from it)", theirs[:-1], ours[1:], SAMPLED)


# ---------------------------------------------------------------------------
# libcosim
# ---------------------------------------------------------------------------


def test_libcosim_agrees_with_our_jacobi_at_every_point(exported, ours):
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    # No step given: libcosim reads it from the archive's annotation.
    ex = CosimExecution.from_ssp_file(str(exported))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    refs = {}
    for info in ex.slave_infos():
        for v in ex.slave_variables(info.index):
            refs[f"{info.name.decode()}.{v.name.decode()}"] = (info.index, v.reference)
    names = COMPARED + SAMPLED + ("sep.y_load",)
    theirs = [None]  # libcosim initialises on its first step: t_0 is not observable before.
    for _ in range(1, len(ours)):
        assert ex.step()
        theirs.append({n: observer.last_real_values(refs[n][0], [refs[n][1]])[0] for n in names})
    assert ex.status().current_time == round(ours[-1]["time"] * 1e9)
    assert_agree("libcosim", theirs[1:], ours[1:], names)


# ---------------------------------------------------------------------------
# Each FMU alone
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("stem", PAPER_FMUS)
def test_each_fmu_alone_runs_in_ecos_and_libcosim(stem, tmp_path):
    fmu = paper_fmu_dir() / f"{stem}.fmu"
    exe = ecos_binary()
    done = subprocess.run([str(exe), "simulate", "--path", str(fmu), "--stepSize", "1e-3", "--stopTime", "0.05",
                           "--noParallel"], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    with open(tmp_path / f"{stem}.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 50, f"ecos recorded {len(rows)} points of {stem}"

    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave

    ex = CosimExecution.from_step_size(step_size=1_000_000)  # 1 ms, in ns
    slave = CosimLocalSlave(fmu_path=str(fmu), instance_name=stem)
    assert ex.add_local_slave(local_slave=slave) == 0
    assert ex.simulate_until(target_time=50_000_000)
    assert ex.status().current_time == 50_000_000


def test_the_scenario_chosen_on_export_is_the_one_libcosim_applies(pneutronic, tmp_path):
    """Section 3's scenario (no friction, eps_p = 0.25 mm) exported instead of
    section 4's: libcosim, given nothing but the archive, runs it as our master
    does, and the slide then moves otherwise than with friction (section 4)."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    fmu_dir = paper_fmu_dir()
    runs = {}
    for scenario in ("paper-simulation", "paper-experiment"):
        ssp = tmp_path / f"{scenario}.ssp"
        done = subprocess.run([str(pneutronic), "export-ssp", "--fmu-dir", str(fmu_dir), "-o", str(ssp),
                               "--scenario", scenario], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        out = tmp_path / scenario
        done = subprocess.run([str(pneutronic), "run", str(ssp), "--algorithm", "jacobi", "--stop-time", "0.3", "--allow-unfinished",
                               *own_tolerances(fmu_dir), "--quiet", "--output-dir", str(out)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        with open(out / "results.csv", newline="") as f:
            ours = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
        ex = CosimExecution.from_ssp_file(str(ssp))
        observer = CosimObserver.create_last_value()
        ex.add_observer(observer)
        refs = {f"{i.name.decode()}.{v.name.decode()}": (i.index, v.reference)
                for i in ex.slave_infos() for v in ex.slave_variables(i.index)}
        names = ("mpl.y", "mpl.v", "mpl.F_friction")
        theirs = []
        for _ in range(1, len(ours)):
            assert ex.step()
            theirs.append({n: observer.last_real_values(refs[n][0], [refs[n][1]])[0] for n in names})
        assert_agree(f"libcosim ({scenario})", theirs, ours[1:], names)
        runs[scenario] = ours
    # Without Coulomb and Stribeck friction the slide runs on farther: the
    # two archives really carry different scenarios (here 263 vs 250 mm).
    ends = {s: r[-1]["mpl.y"] for s, r in runs.items()}
    assert ends["paper-simulation"] - ends["paper-experiment"] > 1e-3, ends


def test_a_linear_transformation_is_applied_as_libcosim_applies_it(pneutronic, tmp_path):
    """A lag decaying from y0 = 1 drives a gain through factor 2 and offset 0.5
    (the order matters: 2 y + 0.5, not 2 (y + 0.5)); libcosim, Jacobi like our
    ``--algorithm jacobi``, must give the gain's output at every point."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    fmus = {s: next((d / f"{s}.fmu" for d in fmu_dirs() if (d / f"{s}.fmu").is_file()), None) for s in ("lag", "gain")}
    if None in fmus.values():
        pytest.skip("the test FMUs lag and gain are not built: run `cargo xtask dist`")
    ssd = tmp_path / "linear.ssd"
    ssd.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="linear"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="linear"><ssd:Elements>
    <ssd:Component name="src" source="{fmus['lag']}">
      <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
      <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
        <ssv:ParameterSet version="1.0" name="initial"><ssv:Parameters>
          <ssv:Parameter name="y0"><ssv:Real value="1"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet>
      </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    </ssd:Component>
    <ssd:Component name="b" source="{fmus['gain']}">
      <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
        <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
    </ssd:Component>
  </ssd:Elements><ssd:Connections>
    <ssd:Connection startElement="src" startConnector="y" endElement="b" endConnector="u">
      <ssc:LinearTransformation factor="2" offset="0.5"/>
    </ssd:Connection>
  </ssd:Connections></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.2"><ssd:Annotations>
    <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm></ssc:Annotation>
  </ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
""")
    validate(ssd.read_bytes(), ssd.name)
    out = tmp_path / "ours"
    done = subprocess.run([str(pneutronic), "run", str(ssd), "--algorithm", "jacobi", "--quiet", "--allow-unfinished",
                           "--output-dir", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with open(out / "results.csv", newline="") as f:
        ours = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    assert len(ours) == 21

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssd))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    refs = {f"{i.name.decode()}.{v.name.decode()}": (i.index, v.reference)
            for i in ex.slave_infos() for v in ex.slave_variables(i.index)}
    theirs = [None]
    for _ in range(1, len(ours)):
        assert ex.step()
        theirs.append({n: observer.last_real_values(refs[n][0], [refs[n][1]])[0] for n in ("src.y", "b.y")})
    assert_agree("libcosim", theirs[1:], ours[1:], ("src.y", "b.y"))
    # Jacobi: b holds the lag's value of the point before.
    for k in range(1, len(ours)):
        assert ours[k]["b.y"] == pytest.approx(2 * ours[k - 1]["src.y"] + 0.5, rel=1e-12)
    assert ours[-1]["src.y"] < 0.2, "the lag decayed: the values moved"
