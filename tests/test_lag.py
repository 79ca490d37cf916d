"""Tests of the export layer's test model lag.fmu (fmus/export/test-model).

dy/dt = (k*u - y)/tau, y(0) = y0; ``crossings`` counts the state events where y
crosses ``threshold``, ``above`` is y > threshold; ``panic_at`` / ``discard_at``
(>= 0) make doStep panic / return fmi2Discard. Variables are looked up by name.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)

from conftest import (
    ExtractedFMU,
    Slave,
    assert_logged,
    discover_fmus,
    fmu_dirs,
    raises_status,
)

TAU = 0.1
THRESHOLD = 0.5
T_UP = TAU * math.log(2)  # y = 1 - exp(-t/tau) reaches 0.5 (u = 1 from y = 0)
Y_AT_02 = 1 - math.exp(-0.2 / TAU)
T_DOWN = 0.2 + TAU * math.log(Y_AT_02 / THRESHOLD)  # back below 0.5 with u = 0 from t = 0.2
REL = 1e-5


@pytest.fixture(scope="module")
def lag(fmu_loader) -> ExtractedFMU:
    path = next((p for p in discover_fmus() if p.stem == "lag"), None)
    if path is None:
        pytest.skip(f"lag.fmu not found in {', '.join(map(str, fmu_dirs()))}")
    return fmu_loader(path)


def lag_response(t: float, k: float = 1.0, u: float = 1.0, tau: float = TAU, y0: float = 0.0) -> float:
    """Exact solution of dy/dt = (k*u - y)/tau for constant k, u."""
    return k * u + (y0 - k * u) * math.exp(-t / tau)


def run_to(slave: Slave, t_end: float, schedule: list[float]) -> list[tuple[float, float]]:
    """Step to ``t_end`` cycling through the step sizes of ``schedule``; return (t, y) after each."""
    rows = []
    for h in itertools.cycle(schedule):
        if slave.time >= t_end - 1e-12:
            return rows
        slave.step(min(h, t_end - slave.time))
        rows.append((slave.time, slave.get("y")))


def mismatches(rows, reference) -> list[tuple[float, float, float]]:
    """(t, y, expected) wherever y is not within REL of reference(t)."""
    return [(t, y, reference(t)) for t, y in rows if not math.isclose(y, reference(t), rel_tol=REL)]


# --- model description -----------------------------------------------------

EXPECTED_VARIABLES = {  # name: (causality, variability or None = not checked, type, start)
    "u": ("input", None, "Real", 0.0),
    "k": ("parameter", "tunable", "Real", 1.0),
    "tau": ("parameter", "fixed", "Real", 0.1),
    "y0": ("parameter", "fixed", "Real", 0.0),
    "threshold": ("parameter", "tunable", "Real", 0.5),
    "panic_at": ("parameter", "tunable", "Real", -1.0),
    "discard_at": ("parameter", "tunable", "Real", -1.0),
    "y": ("output", None, "Real", None),
    "crossings": ("output", None, "Integer", None),
    "above": ("output", None, "Boolean", None),
}


@pytest.mark.parametrize("name", EXPECTED_VARIABLES)
def test_variable(lag: ExtractedFMU, name: str):
    causality, variability, type_, start = EXPECTED_VARIABLES[name]
    v = lag.var(name)
    assert (v.causality, v.type) == (causality, type_)
    if variability:
        assert v.variability == variability
    if start is not None:
        assert float(v.start) == start


def test_tau_unit_and_min(lag: ExtractedFMU):
    tau = lag.var("tau")
    declared = tau.declaredType
    assert (tau.unit or (declared and declared.unit)) == "s"
    minimum = tau.min or (declared and declared.min)
    assert minimum is not None and float(minimum) > 0


def test_capabilities(lag: ExtractedFMU):
    cs = lag.md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert "logEvents" in [c.name for c in lag.md.logCategories]
    assert cs.canInterpolateInputs
    assert cs.maxOutputDerivativeOrder == 2


# --- input and output derivatives --------------------------------------------


def lag_polynomial_response(t: float, a: float, b: float, c: float, tau: float = TAU) -> float:
    """Exact y of dy/dt = (u - y)/tau, y(0) = 0, for u = a + b t + c t^2/2 (k = 1)."""
    gamma, beta = c / 2, b - tau * c
    alpha = a - tau * beta
    return alpha + beta * t + gamma * t * t - alpha * math.exp(-t / tau)


@pytest.mark.parametrize("orders,abc", [([1], (0.2, 3.0, 0.0)), ([1, 2], (0.0, 1.0, -8.0))],
                         ids=["ramp via u'", "parabola via u' and u''"])
def test_polynomial_input_via_its_derivatives(lag: ExtractedFMU, make_slave, orders, abc):
    a, b, c = abc
    u = lag.var("u").valueReference
    slave = make_slave(lag)
    slave.initialize(0.0)
    h, worst, held_worst = 0.05, 0.0, 0.0
    held = make_slave(lag)
    held.initialize(0.0)
    for n in range(10):
        t = n * h
        for s in (slave, held):
            s.set("u", a + b * t + c * t * t / 2)
        derivatives = {1: b + c * t, 2: c}
        slave.fmu.setRealInputDerivatives([u] * len(orders), orders, [derivatives[o] for o in orders])
        slave.step(h)
        held.step(h)
        exact = lag_polynomial_response(t + h, a, b, c)
        worst = max(worst, abs(slave.get("y") - exact))
        held_worst = max(held_worst, abs(held.get("y") - exact))
    assert worst < 1e-6, f"with derivatives: {worst}"
    assert held_worst > 1e3 * worst, f"held inputs are first-order wrong: {held_worst}"


def test_output_derivatives_are_the_lag_s_own(lag: ExtractedFMU, make_slave):
    y = lag.var("y").valueReference
    u = lag.var("u").valueReference
    slave = make_slave(lag)
    slave.set("u", 1.0)
    slave.initialize(0.0)
    slave.step(0.05)
    slave.fmu.setRealInputDerivatives([u], [1], [4.0])
    d1, d2 = slave.fmu.getRealOutputDerivatives([y, y], [1, 2])
    yv = slave.get("y")
    assert d1 == pytest.approx((1.0 - yv) / TAU, rel=1e-14)
    assert d2 == pytest.approx((4.0 - d1) / TAU, rel=1e-14)


# --- dynamics --------------------------------------------------------------


@pytest.mark.parametrize("schedule", [[1e-3], [1e-2], [1e-3, 7e-3, 2.5e-2, 4e-4, 1e-2, 5.3e-2]],
                         ids=["h=1e-3", "h=1e-2", "variable"])
def test_step_response(lag: ExtractedFMU, make_slave, schedule: list[float]):
    slave = make_slave(lag)
    slave.set("u", 1.0)
    slave.initialize(0.0)
    assert slave.get("y") == 0.0
    rows = run_to(slave, 1.0, schedule)
    assert slave.time == pytest.approx(1.0)
    assert mismatches(rows, lag_response) == []


def test_parameters_shape_the_response(lag: ExtractedFMU, make_slave):
    k, tau, y0 = 2.0, 0.2, 0.3
    slave = make_slave(lag)
    slave.set_all({"k": k, "tau": tau, "y0": y0, "u": 1.0})
    slave.initialize(0.0)
    assert slave.get("y") == y0
    rows = run_to(slave, 0.5, [1e-2])
    assert mismatches(rows, lambda t: lag_response(t, k=k, tau=tau, y0=y0)) == []


def test_tunable_gain_during_run(lag: ExtractedFMU, make_slave):
    slave = make_slave(lag)
    slave.set("u", 1.0)
    slave.initialize(0.0)
    run_to(slave, 0.3, [1e-2])
    y_03 = slave.get("y")
    slave.set("k", 2.0)
    rows = run_to(slave, 0.8, [1e-2])
    assert mismatches(rows, lambda t: lag_response(t - 0.3, k=2.0, y0=y_03)) == []


@pytest.mark.parametrize("h", [1e-3, 1e-2, 0.2])
def test_threshold_crossings(lag: ExtractedFMU, make_slave, h: float):
    slave = make_slave(lag)
    slave.set("u", 1.0)
    slave.initialize(0.0)
    assert (slave.get("crossings"), slave.get("above")) == (0, False)

    def check_phase(t_end: float, t_cross: float, before: int, rising: bool):
        while slave.time < t_end - 1e-12:
            slave.step(min(h, t_end - slave.time))
            y, crossed = slave.get("y"), slave.time > t_cross
            if abs(slave.time - t_cross) > 1e-4:  # clearly on one side of the event
                assert slave.get("crossings") == before + crossed, f"t = {slave.time}"
                assert slave.get("above") == (crossed == rising), f"t = {slave.time}"
            if abs(y - THRESHOLD) > 1e-9:
                assert slave.get("above") == (y > THRESHOLD), f"t = {slave.time}, y = {y}"

    check_phase(0.2, T_UP, 0, rising=True)
    assert (slave.get("crossings"), slave.get("above")) == (1, True)
    assert slave.get("y") == pytest.approx(Y_AT_02, rel=REL)  # the event did not spoil y

    slave.set("u", 0.0)
    check_phase(0.4, T_DOWN, 1, rising=False)
    assert (slave.get("crossings"), slave.get("above")) == (2, False)
    assert slave.get("y") == pytest.approx(Y_AT_02 * math.exp(-0.2 / TAU), rel=REL)


# --- panic -> fmi2Fatal, the process survives ------------------------------


def panic_scenario(model: ExtractedFMU) -> dict:
    """Make the model panic at t = 0.05 (h = 0.04), then run a new instance. JSON-able result."""
    result: dict = {"steps_before_panic": 0, "status": None, "fatal_panic_logs": []}
    panicking = Slave(model)
    try:
        panicking.instantiate()
        panicking.set("panic_at", 0.05)
        panicking.initialize(0.0)
        panicking.step(0.04)
        result["steps_before_panic"] = 1
        try:
            panicking.step(0.04)
        except FMICallException as e:
            result["status"] = e.status
        result["fatal_panic_logs"] = [r.message for r in panicking.log
                                      if r.status == fmi2Fatal and "panic" in r.message.lower()]
    finally:
        panicking.free()

    result["alive"] = sum(i * i for i in range(10)) == 285
    fresh = Slave(model)
    try:
        fresh.instantiate()
        fresh.set("u", 1.0)
        fresh.initialize(0.0)
        fresh.step(0.04)
        fresh.step(0.04)
        result["y_new_instance"] = fresh.get("y")
    finally:
        fresh.free()
    return result


def check_panic_result(result: dict) -> None:
    assert result["steps_before_panic"] == 1, "the step before panic_at failed"
    assert result["status"] == fmi2Fatal
    assert result["fatal_panic_logs"], "no Fatal log message containing 'panic'"
    assert result["alive"]
    assert result["y_new_instance"] == pytest.approx(lag_response(0.08), rel=REL)


_SUBPROCESS_SCRIPT = """
import json, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
import fmpy, test_lag
from conftest import ExtractedFMU
path, unzipdir = Path(sys.argv[2]), Path(sys.argv[3])
model = ExtractedFMU(path, unzipdir, fmpy.read_model_description(str(path)))
print("RESULT " + json.dumps(test_lag.panic_scenario(model)))
"""


def test_panic_in_subprocess(lag: ExtractedFMU):
    here = Path(__file__).resolve().parent
    proc = subprocess.run(
        [sys.executable, "-X", "faulthandler", "-c", _SUBPROCESS_SCRIPT,
         str(here), str(lag.path), str(lag.unzipdir)],
        capture_output=True, text=True, timeout=300, cwd=here,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    print(proc.stdout)
    print(proc.stderr, file=sys.stderr)
    assert proc.returncode == 0, f"the subprocess died (return code {proc.returncode})"
    lines = [line for line in proc.stdout.splitlines() if line.startswith("RESULT ")]
    assert lines, "no result from the subprocess"
    check_panic_result(json.loads(lines[-1].removeprefix("RESULT ")))


def test_panic_in_process(lag: ExtractedFMU):
    check_panic_result(panic_scenario(lag))


# --- discard ---------------------------------------------------------------


def test_discard(lag: ExtractedFMU, make_slave):
    slave = make_slave(lag)
    slave.set_all({"u": 1.0, "discard_at": 0.25})
    slave.initialize(0.0)
    slave.step(0.1)
    slave.step(0.1)
    with raises_status(fmi2Discard):  # the step from 0.2 to 0.3
        slave.step(0.1)
    assert slave.fmu.getBooleanStatus(fmi2Terminated) is True
    assert slave.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.25
    assert slave.get("y") == pytest.approx(lag_response(0.25), rel=REL)


# --- logging and argument checks -------------------------------------------


def test_set_debug_logging_unknown_category(lag: ExtractedFMU, make_slave):
    slave = make_slave(lag)
    with raises_status(fmi2Error):
        slave.fmu.setDebugLogging(True, ["nonexistent"])
    assert_logged(slave, fmi2Error, "nonexistent")


@pytest.mark.parametrize("mode", ["enabled", "off", "disabled"])
def test_log_events_category(lag: ExtractedFMU, make_slave, mode: str):
    """enabled: loggingOn=false + setDebugLogging(true, [logEvents]); off: loggingOn=false;
    disabled: loggingOn=true + setDebugLogging(false, [logEvents])."""
    slave = make_slave(lag, logging_on=mode == "disabled")
    if mode != "off":
        slave.fmu.setDebugLogging(mode == "enabled", ["logEvents"])
    slave.set("u", 1.0)
    slave.initialize(0.0)
    run_to(slave, 0.1, [1e-2])
    assert slave.get("crossings") == 1
    events = [r for r in slave.log if r.category == "logEvents"]
    if mode == "enabled":
        assert events, "crossing the threshold logged nothing in logEvents"
    else:
        assert events == []


def test_tau_below_min_is_rejected(lag: ExtractedFMU, make_slave):
    slave = make_slave(lag)
    with raises_status(fmi2Error):
        slave.set("tau", -1.0)
    assert_logged(slave, fmi2Error, "tau")
