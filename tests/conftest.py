"""Shared fixtures and helpers of the FMU test harness (FMPy, FMI 2.0 co-simulation).

FMUs are looked up (not recursively) in the folders listed in the environment
variable ``PNEUTRONIC_FMU_DIRS`` (colon-separated; default ``<repo>/dist`` and
``<repo>/target/test-fmus``). Every test that uses the ``fmu`` fixture runs once
per FMU found, with the file stem as test id. When no FMU is found at all, those
tests fail, telling to run ``cargo xtask dist``.

Test modules import the helpers below with ``from conftest import ...`` (pytest's
default "prepend" import mode puts this folder on ``sys.path``).
"""

from __future__ import annotations

import itertools
import math
import os
import struct
from contextlib import contextmanager
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import fmpy
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Error,
    fmi2False,
)
from fmpy.model_description import ModelDescription, ModelVariable

REPO = Path(__file__).resolve().parent.parent
DEFAULT_FMU_DIRS = (REPO / "dist", REPO / "target" / "test-fmus")
STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")

# ---------------------------------------------------------------------------
# Discovery
# ---------------------------------------------------------------------------


def fmu_dirs() -> list[Path]:
    """Folders searched for FMUs: $PNEUTRONIC_FMU_DIRS (colon-separated) or the defaults."""
    raw = os.environ.get("PNEUTRONIC_FMU_DIRS", "")
    dirs = [Path(p).expanduser().resolve() for p in raw.split(":") if p.strip()]
    return dirs or list(DEFAULT_FMU_DIRS)


def discover_fmus() -> list[Path]:
    """Every ``*.fmu`` directly inside the folders of :func:`fmu_dirs`, in a stable order."""
    found: list[Path] = []
    for folder in fmu_dirs():
        if folder.is_dir():
            found += [p.resolve() for p in sorted(folder.glob("*.fmu")) if p.resolve() not in found]
    return found


def no_fmu_message() -> str:
    dirs = ", ".join(str(d) for d in fmu_dirs())
    return f"no *.fmu found in {dirs}: run `cargo xtask dist` first (or set PNEUTRONIC_FMU_DIRS)"


def pytest_report_header(config: pytest.Config) -> str:
    fmus = discover_fmus()
    if not fmus:
        return f"FMUs: NONE -- {no_fmu_message()}"
    return "FMUs: " + ", ".join(str(p) for p in fmus)


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrize ``fmu_path`` (hence ``fmu``) over the FMUs found; a failing placeholder if none."""
    if "fmu_path" in metafunc.fixturenames:
        paths: list[Path | None] = list(discover_fmus()) or [None]
        ids = [p.stem if p else "no-fmu-found" for p in paths]
        metafunc.parametrize("fmu_path", paths, ids=ids, scope="session")


# ---------------------------------------------------------------------------
# Extracted FMUs
# ---------------------------------------------------------------------------


def _float(text: str | None, default: float) -> float:
    return default if text is None else float(text)


@dataclass(frozen=True)
class ExtractedFMU:
    """An FMU unzipped into a folder, with its model description."""

    path: Path
    unzipdir: Path
    md: ModelDescription

    @property
    def model_identifier(self) -> str:
        return self.md.coSimulation.modelIdentifier

    @property
    def library(self) -> Path:
        """The shared library for this platform (binaries/linux64/<modelIdentifier>.so on Linux)."""
        name = self.model_identifier + fmpy.sharedLibraryExtension
        return self.unzipdir / "binaries" / fmpy.platform / name

    @property
    def start_time(self) -> float:
        return _float(self.md.defaultExperiment and self.md.defaultExperiment.startTime, 0.0)

    @property
    def stop_time(self) -> float:
        """DefaultExperiment stopTime, else start + 1 (as FMPy's simulate_fmu does)."""
        return _float(self.md.defaultExperiment and self.md.defaultExperiment.stopTime, self.start_time + 1.0)

    @property
    def step_size(self) -> float:
        """The communication step of the tests: DefaultExperiment stepSize, else 1e-3."""
        return _float(self.md.defaultExperiment and self.md.defaultExperiment.stepSize, 1e-3)

    @property
    def tolerance(self) -> float | None:
        tol = self.md.defaultExperiment and self.md.defaultExperiment.tolerance
        return None if tol is None else float(tol)

    def var(self, name: str) -> ModelVariable:
        """The model variable called ``name`` (value references are never hard-coded)."""
        for v in self.md.modelVariables:
            if v.name == name:
                return v
        raise KeyError(f"{self.path.name} has no variable {name!r}")

    def variables(self, causality: str | None = None, variability: str | None = None,
                  type: str | None = None) -> list[ModelVariable]:
        """The model variables matching all the given attributes."""
        return [v for v in self.md.modelVariables
                if causality in (None, v.causality) and variability in (None, v.variability)
                and type in (None, v.type)]


def load_fmu(path: Path, unzipdir: Path) -> ExtractedFMU:
    """Extract ``path`` into ``unzipdir`` with fmpy.extract and read its model description."""
    fmpy.extract(str(path), unzipdir=str(unzipdir))
    return ExtractedFMU(path=path, unzipdir=unzipdir, md=fmpy.read_model_description(str(path)))


# ---------------------------------------------------------------------------
# Logging: every message an FMU instance sends is recorded in its Slave.log
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LogRecord:
    status: int
    category: str
    message: str
    instance: str

    def __str__(self) -> str:
        status = STATUS_NAMES[self.status] if 0 <= self.status < len(STATUS_NAMES) else self.status
        return f"[{status}] {self.instance} {self.category}: {self.message}"


def _text(raw: bytes | None) -> str:
    return "" if raw is None else raw.decode("utf-8", errors="replace")


# componentEnvironment value -> log list of the instance it was given to.
_LOGS: dict[int, list[LogRecord]] = {}
_UNROUTED: list[LogRecord] = []  # messages whose componentEnvironment is not one of ours
_KEYS = itertools.count(1)  # 0 is NULL: FMPy's own default callbacks


def _route_log(env: int | None, instance: bytes, status: int, category: bytes, message: bytes) -> None:
    record = LogRecord(status, _text(category), _text(message), _text(instance))
    print(record)  # shown by pytest when a test fails
    if env in _LOGS:
        _LOGS[env].append(record)
    else:
        _UNROUTED.append(record)
        print(f"  (not recorded: componentEnvironment {env} is not one of the harness' instances)")


# One C-callable logger for the whole process, kept alive forever. FMPy's native
# proxy (fmpy.logging.addLoggerProxy) formats the printf-style message with its
# variadic arguments before calling it, but it keeps a single global target, so
# the messages are routed by the componentEnvironment given to each instance.
_LOGGER = fmi2CallbackLoggerTYPE(_route_log)


def make_callbacks(log: list[LogRecord]) -> fmi2CallbackFunctions:
    """fmi2CallbackFunctions whose logger appends every message of the instance to ``log``."""
    key = next(_KEYS)
    _LOGS[key] = log
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _LOGGER
    callbacks.allocateMemory = defaultCallbacks.allocateMemory  # calloc
    callbacks.freeMemory = defaultCallbacks.freeMemory  # free
    callbacks.componentEnvironment = key
    try:
        from fmpy.logging import addLoggerProxy
    except Exception:  # pragma: no cover - no native proxy: messages arrive unformatted
        pass
    else:
        addLoggerProxy(byref(callbacks))
    return callbacks


# ---------------------------------------------------------------------------
# Slave: an FMU2Slave with its own log and a few conveniences
# ---------------------------------------------------------------------------

_NAMES = itertools.count(1)


@dataclass
class Slave:
    """One co-simulation instance: ``fmu`` is the FMPy FMU2Slave, ``log`` its messages.

    ``time`` is the current communication point, advanced by :meth:`step`.
    """

    model: ExtractedFMU
    guid: str | None = None
    fmu: FMU2Slave = field(init=False)
    log: list[LogRecord] = field(init=False, default_factory=list)
    time: float = field(init=False, default=0.0)
    freed: bool = field(init=False, default=False)

    def __post_init__(self) -> None:
        self.callbacks = make_callbacks(self.log)  # referenced here so it outlives the instance
        self.fmu = FMU2Slave(guid=self.guid or self.model.md.guid,
                             unzipDirectory=str(self.model.unzipdir),
                             modelIdentifier=self.model.model_identifier,
                             instanceName=f"{self.model.model_identifier}_{next(_NAMES)}")
        self.time = self.model.start_time

    def instantiate(self, logging_on: bool = True) -> None:
        """fmi2Instantiate with the recording callbacks (FMPy raises if it returns NULL)."""
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def initialize(self, start: float | None = None, stop: float | None = None) -> None:
        """setupExperiment + enter/exitInitializationMode; the slave is then at ``start``."""
        start = self.model.start_time if start is None else start
        self.fmu.setupExperiment(tolerance=self.model.tolerance, startTime=start, stopTime=stop)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = start

    def step(self, h: float | None = None) -> None:
        """doStep(time, h) and advance ``time`` (noSetFMUStatePriorToCurrentPoint = false)."""
        h = self.model.step_size if h is None else h
        self.fmu.doStep(self.time, h, fmi2False)
        self.time = self.time + h

    def run(self, n: int, h: float | None = None) -> list[tuple]:
        """Do ``n`` steps; return :meth:`outputs` after each."""
        result = []
        for _ in range(n):
            self.step(h)
            result.append(self.outputs())
        return result

    def set(self, name: str, value: Any) -> None:
        v = self.model.var(name)
        setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                  "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[v.type]
        setter([v.valueReference], [value])

    def set_all(self, values: dict[str, Any]) -> None:
        for name, value in values.items():
            self.set(name, value)

    def get(self, name: str) -> Any:
        v = self.model.var(name)
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[v.type]
        value = getter([v.valueReference])[0]
        return bool(value) if v.type == "Boolean" else value

    def outputs(self) -> tuple:
        """The values of all output variables, in model description order."""
        names = [v.name for v in self.model.variables(causality="output")]
        assert names, f"{self.model.path.name} has no output variable"
        return tuple(self.get(n) for n in names)

    def free(self) -> None:
        """fmi2FreeInstance (or just unload the library if instantiation failed); idempotent."""
        if self.freed:
            return
        self.freed = True
        if self.fmu.component is not None:
            self.fmu.freeInstance()  # also unloads the library
        else:
            self.fmu.freeLibrary()


# ---------------------------------------------------------------------------
# Assertion helpers
# ---------------------------------------------------------------------------


@contextmanager
def raises_status(status: int = fmi2Error) -> Iterator[pytest.ExceptionInfo[FMICallException]]:
    """Expect an FMI call to fail with ``status`` (FMPy raises FMICallException above Warning)."""
    with pytest.raises(FMICallException) as info:
        yield info
    assert info.value.status == status, (
        f"{info.value.function} returned {STATUS_NAMES[info.value.status]}, "
        f"expected {STATUS_NAMES[status]}")


def refused_by_name(slave: Slave, name: str, value: float) -> None:
    """Expect ``name = value`` refused with fmi2Error naming it: by fmi2SetReal
    when the value lies outside the declared min/max, else when
    initialization ends (a relation with another parameter)."""
    try:
        slave.set(name, value)
    except FMICallException as e:
        assert e.status == fmi2Error, STATUS_NAMES[e.status]
        assert_logged(slave, fmi2Error, f"'{name}' = ")
        return
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    with raises_status(fmi2Error):
        slave.fmu.exitInitializationMode()
    assert_logged(slave, fmi2Error, f"parameter {name} = ")


def _contains(message: str, needle: str) -> bool:
    """Case-insensitive; spaces ignored, so "step size" matches "communicationStepSize"."""
    m, n = message.lower(), needle.lower()
    return n in m or n.replace(" ", "") in m.replace(" ", "")


def assert_logged(slave: Slave, status: int, *needles: str, category: str | None = None) -> LogRecord:
    """Assert that ``slave`` logged a message with ``status`` containing every needle."""
    for record in slave.log:
        if (record.status == status and category in (None, record.category)
                and all(_contains(record.message, n) for n in needles)):
            return record
    recorded = "\n".join(f"  {r}" for r in slave.log) or "  (nothing)"
    unrouted = [r for r in _UNROUTED if r.instance == slave.fmu.instanceName]
    hint = (f"\n{len(unrouted)} message(s) of this instance came with a wrong componentEnvironment"
            " (the FMU must pass callbacks->componentEnvironment to the logger)") if unrouted else ""
    pytest.fail(f"no {STATUS_NAMES[status]} log message containing {list(needles)}"
                f"{f' in category {category}' if category else ''}; recorded:\n{recorded}{hint}")


def bits(rows: Any) -> Any:
    """Floats replaced by their IEEE-754 bytes (nested lists/tuples kept), for bit-for-bit checks."""
    if isinstance(rows, float):
        return struct.pack("<d", rows)
    if isinstance(rows, (list, tuple)):
        return type(rows)(bits(r) for r in rows)
    return rows


def start_value(v: ModelVariable) -> float:
    return _float(v.start, 0.0)


def offset_value(v: ModelVariable, delta: float = 1.0) -> float:
    """A value != start within [min, max]: start + delta, else start - delta, else a midpoint."""
    lo, hi, start = _float(v.min, -math.inf), _float(v.max, math.inf), start_value(v)
    for candidate in (start + delta, start - delta):
        if lo <= candidate <= hi:
            return candidate
    return (start + (hi if hi - start > start - lo else lo)) / 2


# ---------------------------------------------------------------------------
# Fixtures
# ---------------------------------------------------------------------------


@pytest.fixture(scope="session")
def fmu_loader(tmp_path_factory: pytest.TempPathFactory):
    """A function FMU path -> ExtractedFMU that extracts each FMU once per session."""
    cache: dict[Path, ExtractedFMU] = {}

    def load(path: Path) -> ExtractedFMU:
        if path not in cache:
            cache[path] = load_fmu(path, tmp_path_factory.mktemp(path.stem))
        return cache[path]

    return load


@pytest.fixture(scope="session")
def fmu(fmu_path: Path | None, fmu_loader) -> ExtractedFMU | None:
    """The FMU under test (parametrized over every FMU found), extracted.

    None for the "no-fmu-found" placeholder, whose tests then fail in pytest_pyfunc_call.
    """
    return None if fmu_path is None else fmu_loader(fmu_path)


@pytest.hookimpl(tryfirst=True)
def pytest_pyfunc_call(pyfuncitem: pytest.Function) -> None:
    """Fail (not error, not skip) every per-FMU test when no FMU was found."""
    callspec = getattr(pyfuncitem, "callspec", None)
    if callspec is not None and "fmu_path" in callspec.params and callspec.params["fmu_path"] is None:
        pytest.fail(no_fmu_message(), pytrace=False)


@pytest.fixture
def make_slave():
    """Factory: ``make_slave(model, guid=None, instantiate=True, logging_on=True) -> Slave``.

    Every slave is freed at teardown.
    """
    created: list[Slave] = []

    def make(model: ExtractedFMU, *, guid: str | None = None, instantiate: bool = True,
             logging_on: bool = True) -> Slave:
        slave = Slave(model, guid)
        created.append(slave)
        if instantiate:
            slave.instantiate(logging_on=logging_on)
        return slave

    yield make
    for slave in reversed(created):
        slave.free()
