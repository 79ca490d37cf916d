"""The Python package `pneutronic` (PyO3): simulate() against `pneutronic run`,
the master's errors as exceptions, the GIL released during a run, inspect()
against FMPy's reading of the same FMU.

`cargo xtask test` builds the wheel and installs it into the test venv
(and sets PNEUTRONIC_REQUIRE_PACKAGE=1, so that a missing package fails
instead of skipping, as it does in a venv without it).
"""

from __future__ import annotations

import csv
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import REPO, fmu_dirs

try:
    import pneutronic
except ImportError as e:  # pragma: no cover - depends on the venv
    if os.environ.get("PNEUTRONIC_REQUIRE_PACKAGE") == "1":
        raise
    pytest.skip(f"the pneutronic package is not installed ({e}): run `cargo xtask test`", allow_module_level=True)

PAPER_FMUS = ("controller", "valve", "cylinder", "piezo")


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    """The folder with the paper system's four FMUs."""
    for d in fmu_dirs():
        if all((d / f"{s}.fmu").is_file() for s in PAPER_FMUS):
            return d
    pytest.fail(f"no folder of {', '.join(map(str, fmu_dirs()))} holds {PAPER_FMUS}: run `cargo xtask dist`", pytrace=False)


@pytest.fixture(scope="session")
def cli() -> Path:
    """The CLI binary: $PNEUTRONIC_BIN, else built (debug) with cargo."""
    if os.environ.get("PNEUTRONIC_BIN"):
        return Path(os.environ["PNEUTRONIC_BIN"])
    subprocess.run(["cargo", "build", "-q", "-p", "pneutronic-cli"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "pneutronic"


def run_cli(cli: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(cli), *args], capture_output=True, text=True)


def assert_rows_equal_to_csv(results: np.ndarray, path: Path) -> None:
    """Every value of results.csv, parsed exactly (the CSV holds the shortest
    text that reads back to the same float), equals the array's, bit for bit."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(results.dtype.names) == header
    assert len(results) == len(body)
    for k, name in enumerate(header):
        column = results[name]
        texts = [r[k] for r in body]
        if column.dtype == np.float64:
            expected = np.array([float(t) for t in texts], dtype=np.float64)
            assert np.array_equal(column.view(np.uint64), expected.view(np.uint64)), name
        elif column.dtype == np.int32:
            assert column.tolist() == [int(t) for t in texts], name
        elif column.dtype == np.bool_:
            assert column.tolist() == [t == "1" for t in texts], name
        else:
            pytest.fail(f"{name}: unexpected dtype {column.dtype}")


def test_simulate_reproduces_the_cli_results_to_the_bit(cli, paper_dir, tmp_path):
    out = tmp_path / "cli"
    done = run_cli(cli, "run", "--quiet", "--allow-unfinished", "--fmu-dir", str(paper_dir),
                   "--stop-time", "0.4",
                   "--set", "mpl.m_r=3.5", "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    results, summary = pneutronic.simulate(stop_time=0.4, parameters={"mpl.m_r": 3.5}, fmu_dir=paper_dir)
    assert_rows_equal_to_csv(results, out / "results.csv")
    # FMPy's dtypes: the controller's phase is an Integer, the brake a Boolean.
    assert results.dtype["bec.phase"] == np.int32 and results.dtype["mpl.brake_engaged"] == np.bool_
    # 0.4 s is inside the first trial: the run completes, the positioning does not.
    assert results["time"][-1] == 0.4 and summary["status"] == "not done by stop time"
    assert summary["rows"] == 0 and summary["results_csv"] is None, "no file written without output_dir"
    # The paper layer's positioning summary, as in summary.json.
    import json

    cli_summary = json.loads((out / "summary.json").read_text())
    assert summary["positioning"] == cli_summary["positioning"]
    assert summary["steps"] == cli_summary["steps"] and summary["algorithm"] == cli_summary["algorithm"]


def test_simulate_with_options_and_selected_records_matches_the_cli(cli, paper_dir, tmp_path):
    out = tmp_path / "cli"
    record = ["mpl.y", "bec.phase", "bec.done"]
    done = run_cli(cli, "run", "--quiet", "--allow-unfinished", "--fmu-dir", str(paper_dir),
                   "--stop-time", "0.2", "--step", "0.0005",
                   "--algorithm", "jacobi", "--scenario", "paper-simulation", "--record", ",".join(record),
                   "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    results, summary = pneutronic.simulate(stop_time=0.2, step=0.0005, algorithm="jacobi",
                                           scenario="paper-simulation", record=record, fmu_dir=paper_dir,
                                           output_dir=tmp_path / "py")
    assert results.dtype.names == ("time", *record)
    assert_rows_equal_to_csv(results, out / "results.csv")
    # With output_dir the package writes the same results.csv as the CLI.
    assert (tmp_path / "py" / "results.csv").read_bytes() == (out / "results.csv").read_bytes()
    assert summary["algorithm"] == "jacobi" and summary["rows"] == len(results)


def test_an_unknown_parameter_raises_the_masters_message(cli, paper_dir, tmp_path):
    done = run_cli(cli, "run", "--quiet", "--fmu-dir", str(paper_dir), "--set", "mpl.no_such=1",
                   "--output-dir", str(tmp_path))
    assert done.returncode == 1
    message = done.stderr.strip().splitlines()[-1].removeprefix("pneutronic: error: ")
    assert "no_such" in message
    with pytest.raises(pneutronic.Error) as raised:
        pneutronic.simulate(parameters={"mpl.no_such": 1}, fmu_dir=paper_dir)
    assert str(raised.value) == message
    assert isinstance(raised.value, RuntimeError)


def test_a_value_an_fmu_refuses_raises_with_the_fmus_reason(paper_dir):
    with pytest.raises(pneutronic.Error, match=r"(?s)instance bec: .*'T_s' = 2 is above its max = 1"):
        pneutronic.simulate(parameters={"bec.T_s": 2.0}, fmu_dir=paper_dir)


def test_a_run_that_fails_midway_raises_with_the_rows_before_it(cli, tmp_path):
    lag = next((d / "lag.fmu" for d in fmu_dirs() if (d / "lag.fmu").is_file()), None)
    assert lag is not None, "lag.fmu (a test FMU) not found: run `cargo xtask dist`"
    args = ("--stop-time", "0.5", "--step", "0.01", "--set", "lag.panic_at=0.1")
    done = run_cli(cli, "run", str(lag), "--quiet", *args, "--output-dir", str(tmp_path))
    assert done.returncode == 1
    with pytest.raises(pneutronic.Error) as raised:
        pneutronic.simulate(lag, stop_time=0.5, step=0.01, parameters={"lag.panic_at": 0.1})
    message = str(raised.value)
    assert message.startswith("instance lag: fmi2DoStep returned fmi2Fatal at t = 0.1")
    assert f"pneutronic: error: {message}" in done.stderr
    # The rows up to the failing step, as the CLI keeps them in results.csv.
    assert len(raised.value.results) == 11 and raised.value.results["time"][-1] == 0.1
    assert_rows_equal_to_csv(raised.value.results, tmp_path / "results.csv")
    assert raised.value.summary["status"] == "error" and raised.value.summary["time_reached"] == 0.1


def test_bad_options_are_named():
    with pytest.raises(pneutronic.Error, match="algorithm 'simplex': expected one of .*gauss-seidel"):
        pneutronic.simulate(algorithm="simplex")
    with pytest.raises(pneutronic.Error, match="scenario 'nope'"):
        pneutronic.simulate(scenario="nope")
    with pytest.raises(TypeError, match=r"parameter mpl.m_r: \[1\] is not a number"):
        pneutronic.simulate(parameters={"mpl.m_r": [1]})


def test_the_run_releases_the_gil(paper_dir, tmp_path):
    """While one thread is inside simulate(), this thread runs Python code and
    sees results.csv partly written: the run is provably still in progress
    (the file is complete when simulate() returns), which it could not be
    seen to be if the native run held the GIL."""
    out = tmp_path / "run"
    stop = 1.5
    failure: list[BaseException] = []

    def run() -> None:
        try:
            pneutronic.simulate(stop_time=stop, fmu_dir=paper_dir, output_dir=out, record=["mpl.y"])
        except BaseException as e:  # noqa: BLE001 - reported below
            failure.append(e)

    worker = threading.Thread(target=run)
    worker.start()
    seen_in_progress = threading.Event()
    csv_path = out / "results.csv"
    while worker.is_alive() and not seen_in_progress.is_set():
        if csv_path.is_file():
            lines = csv_path.read_text().splitlines()
            # A whole row after the header whose time is short of the stop.
            complete = [line for line in lines[1:-1] if line]
            if complete and float(complete[-1].split(",")[0]) < stop:
                seen_in_progress.set()
        time.sleep(0.005)
    worker.join()
    assert not failure, failure
    last = csv_path.read_text().splitlines()[-1]
    assert float(last.split(",")[0]) == stop, "the run reached its stop time"
    assert seen_in_progress.is_set(), "this thread never ran while the run was in progress"


@pytest.mark.parametrize("stem", PAPER_FMUS)
def test_inspect_describes_the_fmu_as_fmpy_reads_it(paper_dir, stem):
    path = paper_dir / f"{stem}.fmu"
    info = pneutronic.inspect(path)
    md = read_model_description(str(path))
    assert info["model_name"] == md.modelName and info["guid"] == md.guid
    assert info["model_identifier"] == md.coSimulation.modelIdentifier
    assert info["capabilities"]["canGetAndSetFMUstate"] == md.coSimulation.canGetAndSetFMUstate
    assert info["default_experiment"]["step_size"] == float(md.defaultExperiment.stepSize)
    assert [v["name"] for v in info["variables"]] == [v.name for v in md.modelVariables]
    for ours, theirs in zip(info["variables"], md.modelVariables):
        assert ours["value_reference"] == theirs.valueReference
        assert ours["causality"] == theirs.causality
        assert ours["variability"] == theirs.variability
        assert ours["type"] == theirs.type
        if theirs.start is not None and theirs.type == "Real":
            assert ours["start"] == float(theirs.start), ours["name"]
        if theirs.type == "Real" and theirs.min is not None:
            assert ours["min"] == float(theirs.min), ours["name"]


def test_inspect_of_a_missing_file_raises():
    with pytest.raises(pneutronic.Error, match="no-such.fmu"):
        pneutronic.inspect("no-such.fmu")


# ---------------------------------------------------------------------------
# Sweeps: the same table bit for bit from the CLI, the local pool and Dask
# ---------------------------------------------------------------------------

SWEEP_SPEC = """\
samples = 20
seed = 11
fmu_dir = "{fmu_dir}"

[run]
stop_time = 0.3

[[parameter]]
name = "mpl.m_r"
uniform = [1.0, 10.0]

[[parameter]]
name = "mpl.F_coulomb"
normal = {{ mean = 20.0, sd = 2.0 }}

[[parameter]]
name = "bec.y_p"
uniform = [0.25, 0.4]

[[parameter]]
name = "bec.y_f0"
follows = {{ parameter = "bec.y_p", offset = -0.03 }}

[figures]
final = ["mpl.y"]
max = ["mpl.P1"]
"""


@pytest.fixture(scope="module")
def cli_sweep(cli, paper_dir, tmp_path_factory) -> tuple[Path, Path]:
    """A 20-run spec of the paper system (0.3 s each) and the CLI's output folder."""
    root = tmp_path_factory.mktemp("sweep")
    spec = root / "spec.toml"
    spec.write_text(SWEEP_SPEC.format(fmu_dir=paper_dir))
    out = root / "cli"
    done = run_cli(cli, "sweep", str(spec), "--jobs", "2", "--quiet", "--output-dir", str(out))
    assert done.returncode == 0, done.stderr
    return spec, out


def read_sweep_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_table_is_the_csv(table: dict, path: Path) -> None:
    """Each column of the returned table equals sweep.csv's, floats bit for bit
    (an empty field is a missing value: NaN in the table)."""
    header, body = read_sweep_csv(path)
    assert list(table) == header
    assert len(body) == 20
    for k, name in enumerate(header):
        texts = [r[k] for r in body]
        column = table[name]
        if name == "index":
            assert column.tolist() == [int(t) for t in texts]
        elif name in ("status", "reason"):
            assert [x or "" for x in column.tolist()] == texts, name
        else:
            expected = np.array([float(t) if t else np.nan for t in texts])
            assert np.array_equal(column.view(np.uint64), expected.view(np.uint64)), name


def test_a_sweep_on_dask_gives_the_clis_table_bit_for_bit(cli_sweep, tmp_path):
    from dask.distributed import Client, LocalCluster

    spec, cli_out = cli_sweep
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        table = pneutronic.sweep(spec, client=client, output_dir=tmp_path)
        # Both worker processes took part (the chunks went to both).
        assert len(client.scheduler_info()["workers"]) == 2
    assert (tmp_path / "sweep.csv").read_bytes() == (cli_out / "sweep.csv").read_bytes()
    assert (tmp_path / "sweep.parquet").read_bytes() == (cli_out / "sweep.parquet").read_bytes()
    assert_table_is_the_csv(table, cli_out / "sweep.csv")
    # The runs did run: every one reached the stop time with its own values.
    assert set(table["status"]) == {"done"}
    assert np.all(table["time_reached"] == 0.3)
    assert len(set(table["mpl.m_r"].tolist())) == 20
    assert np.array_equal(table["bec.y_f0"], table["bec.y_p"] - 0.03)


def test_a_sweep_on_one_thread_here_gives_the_clis_table_bit_for_bit(cli_sweep, tmp_path):
    spec, cli_out = cli_sweep
    # The spec as text (relative paths from the current folder; it has none).
    table = pneutronic.sweep(spec.read_text(), jobs=1, output_dir=tmp_path)
    assert (tmp_path / "sweep.csv").read_bytes() == (cli_out / "sweep.csv").read_bytes()
    assert_table_is_the_csv(table, cli_out / "sweep.csv")


def test_a_bad_spec_raises_before_anything_runs(paper_dir):
    out_of_range = f'fmu_dir = "{paper_dir}"\n[[parameter]]\nname = "mpl.m_r"\nvalues = [2.0, -1.0]\n'
    with pytest.raises(pneutronic.Error, match=r"mpl\.m_r: .*-1\.0, outside its declared range"):
        pneutronic.sweep(out_of_range)
    with pytest.raises(pneutronic.Error, match="unknown field `sample`"):
        pneutronic.sweep("sample = 3\n")


def test_a_spec_of_the_embedded_system_without_fmu_dir_runs_the_packaged_fmus(paper_dir, tmp_path, monkeypatch):
    """From a folder without dist/, the package's own FMUs (copied from dist/
    when the wheel was built): the rows of the same spec pointed at dist/."""
    spec = "samples = 2\nseed = 4\n[run]\nstop_time = 0.1\n[[parameter]]\nname = \"mpl.m_r\"\nuniform = [1.0, 10.0]\n"
    monkeypatch.chdir(tmp_path)
    packaged = pneutronic.sweep(spec, jobs=1)
    pointed = pneutronic.sweep(f'fmu_dir = "{paper_dir}"\n' + spec, jobs=1)
    assert list(packaged["status"]) == ["done", "done"]
    for name, column in pointed.items():
        if column.dtype == np.float64:
            assert np.array_equal(column.view(np.uint64), packaged[name].view(np.uint64)), name
        else:
            assert list(column) == list(packaged[name]), name
