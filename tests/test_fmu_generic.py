"""Checks every FMU must pass: FMI 2.0 co-simulation conformance as seen from FMPy."""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import fmpy
import pytest
from fmpy.fmi2 import fmi2Error
from fmpy.validation import validate_fmu

from conftest import (
    ExtractedFMU,
    Slave,
    assert_logged,
    bits,
    offset_value,
    raises_status,
    start_value,
)

FMI2_FUNCTIONS = frozenset({
    # common
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging",
    "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
    "fmi2Terminate", "fmi2Reset",
    "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
    "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
    "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    # co-simulation
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
    # model exchange: export_fmu! defines them in every binary; a
    # co-simulation-only model refuses fmi2ModelExchange at fmi2Instantiate
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates",
    "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
})
assert len(FMI2_FUNCTIONS) == 44

WRONG_GUID = "{00000000-0000-0000-0000-000000000000}"
STEPS = 20  # communication steps of the state / independence / reset runs


def stimulus(fmu: ExtractedFMU) -> dict[str, float]:
    """Values != start for every Real input; else for one tunable (or fixed) Real parameter."""
    inputs = fmu.variables(causality="input", type="Real")
    if inputs:
        return {v.name: offset_value(v) for v in inputs}
    for variability in ("tunable", "fixed"):
        params = fmu.variables(causality="parameter", variability=variability, type="Real")
        if params:
            return {params[0].name: offset_value(params[0])}
    return {}


# --- static checks ---------------------------------------------------------


def test_validate_fmu(fmu: ExtractedFMU):
    problems = validate_fmu(str(fmu.path))
    for problem in problems:
        print("validation problem:", problem)
    assert problems == []


def test_is_fmi2_cosimulation(fmu: ExtractedFMU):
    assert fmu.md.fmiVersion == "2.0"
    assert fmu.md.coSimulation is not None, "no <CoSimulation> element"
    assert fmu.library.is_file(), f"missing {fmu.library.relative_to(fmu.unzipdir)}"


def test_exported_functions_resolve(fmu: ExtractedFMU):
    lib = ctypes.CDLL(str(fmu.library))
    try:
        missing = sorted(name for name in FMI2_FUNCTIONS if not hasattr(lib, name))
    finally:
        fmpy.freeLibrary(lib._handle)
    assert missing == []


def test_exactly_the_fmi2_functions_are_exported(fmu: ExtractedFMU):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm not available")
    listing = subprocess.run([nm, "-D", "--defined-only", str(fmu.library)],
                             check=True, capture_output=True, text=True).stdout
    symbols = {line.split()[-1].split("@")[0] for line in listing.splitlines() if line.strip()}
    fmi2 = {s for s in symbols if s.startswith("fmi2")}
    assert sorted(fmi2 - FMI2_FUNCTIONS) == [], "unexpected fmi2* symbols"
    assert sorted(FMI2_FUNCTIONS - fmi2) == [], "missing fmi2* symbols"
    assert len(fmi2) == 44


def test_version_and_types_platform(fmu: ExtractedFMU, make_slave):
    slave = make_slave(fmu)
    assert slave.fmu.getVersion() == "2.0"
    assert slave.fmu.getTypesPlatform() == "default"


# --- simulation ------------------------------------------------------------


def test_simulate_default_experiment(fmu: ExtractedFMU):
    result = fmpy.simulate_fmu(str(fmu.path))
    assert len(result) > 0
    assert result["time"][0] == pytest.approx(fmu.start_time)
    assert result["time"][-1] == pytest.approx(fmu.stop_time, rel=1e-9, abs=1e-12)
    for name in result.dtype.names:
        column = result[name]
        if column.dtype.kind == "f":
            assert all(math.isfinite(x) for x in column), f"{name} is not finite"


# --- misuse: error status, an Error log message naming the problem --------


def test_do_step_before_initialization(fmu: ExtractedFMU, make_slave):
    slave = make_slave(fmu)
    with raises_status(fmi2Error):
        slave.step()
    assert_logged(slave, fmi2Error, "illegal call sequence")


def test_set_real_nan(fmu: ExtractedFMU, make_slave):
    candidates = (fmu.variables(causality="input", type="Real")
                  or fmu.variables(causality="parameter", variability="tunable", type="Real"))
    if not candidates:
        pytest.skip("no Real input nor tunable Real parameter")
    var = candidates[0]
    slave = make_slave(fmu)
    slave.initialize()
    with raises_status(fmi2Error):
        slave.fmu.setReal([var.valueReference], [math.nan])
    assert_logged(slave, fmi2Error, var.name)


def test_set_real_unknown_value_reference(fmu: ExtractedFMU, make_slave):
    vr = max(v.valueReference for v in fmu.md.modelVariables) + 1000
    slave = make_slave(fmu)
    slave.initialize()
    with raises_status(fmi2Error):
        slave.fmu.setReal([vr], [1.0])
    assert_logged(slave, fmi2Error, str(vr))


def test_set_fixed_parameter_after_initialization(fmu: ExtractedFMU, make_slave):
    fixed = fmu.variables(causality="parameter", variability="fixed", type="Real")
    if not fixed:
        pytest.skip("no fixed Real parameter")
    var = fixed[0]
    slave = make_slave(fmu)
    slave.initialize()
    with raises_status(fmi2Error):
        slave.fmu.setReal([var.valueReference], [start_value(var)])
    assert_logged(slave, fmi2Error, var.name)


def test_instantiate_with_wrong_guid(fmu: ExtractedFMU, make_slave):
    slave = make_slave(fmu, guid=WRONG_GUID, instantiate=False)
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate()
    assert slave.fmu.component is None
    assert_logged(slave, fmi2Error, "GUID")


@pytest.mark.parametrize("factor", [0.0, -1.0], ids=["zero", "negative"])
def test_do_step_non_positive_step_size(fmu: ExtractedFMU, make_slave, factor: float):
    slave = make_slave(fmu)
    slave.initialize()
    with raises_status(fmi2Error):
        slave.step(factor * fmu.step_size)
    assert_logged(slave, fmi2Error, "step size")


def test_do_step_at_wrong_communication_point(fmu: ExtractedFMU, make_slave):
    slave = make_slave(fmu)
    slave.initialize()
    slave.step()
    h = fmu.step_size
    with raises_status(fmi2Error):
        slave.fmu.doStep(slave.time + 5 * h, h)
    assert_logged(slave, fmi2Error, "communication point")


# --- FMU state -------------------------------------------------------------


def stepped_slave(fmu: ExtractedFMU, make_slave) -> Slave:
    """An initialized slave under :func:`stimulus`, three steps into the run."""
    assert fmu.md.coSimulation.canGetAndSetFMUstate
    slave = make_slave(fmu)
    slave.set_all(stimulus(fmu))
    slave.initialize()
    slave.run(3)
    return slave


def test_get_set_fmu_state(fmu: ExtractedFMU, make_slave):
    slave = stepped_slave(fmu, make_slave)
    state, t_state = slave.fmu.getFMUstate(), slave.time
    first = slave.run(STEPS)
    slave.fmu.setFMUstate(state)
    slave.time = t_state
    second = slave.run(STEPS)
    slave.fmu.freeFMUstate(state)
    assert bits(second) == bits(first)


def test_serialized_fmu_state(fmu: ExtractedFMU, make_slave):
    assert fmu.md.coSimulation.canSerializeFMUstate
    slave = stepped_slave(fmu, make_slave)
    state, t_state = slave.fmu.getFMUstate(), slave.time
    data = slave.fmu.serializeFMUstate(state)
    slave.fmu.freeFMUstate(state)
    assert isinstance(data, bytes) and len(data) > 0
    first = slave.run(STEPS)

    restored = slave.fmu.deSerializeFMUstate(data)
    slave.fmu.setFMUstate(restored)
    slave.fmu.freeFMUstate(restored)
    slave.time = t_state
    assert bits(slave.run(STEPS)) == bits(first)

    # the bytes carry the whole state: another (fresh) instance continues identically
    other = make_slave(fmu)
    other.initialize()
    restored = other.fmu.deSerializeFMUstate(data)
    other.fmu.setFMUstate(restored)
    other.fmu.freeFMUstate(restored)
    other.time = t_state
    assert bits(other.run(STEPS)) == bits(first)


@pytest.mark.parametrize("kind", ["garbage", "truncated"])
def test_deserialize_invalid_state(fmu: ExtractedFMU, make_slave, kind: str):
    slave = stepped_slave(fmu, make_slave)
    if kind == "garbage":
        data = b"not a state".ljust(64, b"\xff")
    else:
        state = slave.fmu.getFMUstate()
        data = slave.fmu.serializeFMUstate(state)[:-1]
        slave.fmu.freeFMUstate(state)
    with raises_status(fmi2Error):
        slave.fmu.deSerializeFMUstate(data)
    assert_logged(slave, fmi2Error)


# --- instances -------------------------------------------------------------


def test_two_instances_are_independent(fmu: ExtractedFMU, make_slave):
    assert not fmu.md.coSimulation.canBeInstantiatedOnlyOncePerProcess
    changed = stimulus(fmu)
    if not changed:
        pytest.skip("no Real input nor Real parameter to tell the instances apart")
    configs = ({}, changed)

    def alone(values):
        slave = make_slave(fmu)
        slave.set_all(values)
        slave.initialize()
        rows = slave.run(STEPS)
        slave.free()
        return rows

    expected = [alone(values) for values in configs]
    assert bits(expected[0]) != bits(expected[1]), f"outputs do not respond to {changed}"

    a, b = make_slave(fmu), make_slave(fmu)
    for slave, values in zip((a, b), configs):
        slave.set_all(values)
    a.initialize()
    b.initialize()
    rows_a, rows_b = [], []
    for _ in range(STEPS):  # interleaved
        rows_a += a.run(1)
        rows_b += b.run(1)
    assert bits(rows_a) == bits(expected[0])
    assert bits(rows_b) == bits(expected[1])


def test_reset(fmu: ExtractedFMU, make_slave):
    slave = make_slave(fmu)
    slave.set_all(stimulus(fmu))
    slave.initialize()
    slave.run(STEPS)
    slave.fmu.reset()
    slave.initialize()

    fresh = make_slave(fmu)
    fresh.initialize()
    assert bits(slave.outputs()) == bits(fresh.outputs())
    assert bits(slave.run(STEPS)) == bits(fresh.run(STEPS))


# --- input and output derivatives -------------------------------------------


def continuous_inputs(fmu: ExtractedFMU) -> list:
    return fmu.variables(causality="input", variability="continuous", type="Real")


def test_input_derivatives_as_declared(fmu: ExtractedFMU, make_slave):
    """canInterpolateInputs true: orders 1 and 2 of every continuous Real input are taken; else refused."""
    inputs = continuous_inputs(fmu)
    slave = make_slave(fmu)
    slave.initialize()
    if not fmu.md.coSimulation.canInterpolateInputs:
        candidates = inputs or fmu.variables(causality="input", type="Real")
        if not candidates:
            pytest.skip("no Real input")
        with raises_status(fmi2Error):
            slave.fmu.setRealInputDerivatives([candidates[0].valueReference], [1], [1.0])
        assert_logged(slave, fmi2Error, "canInterpolateInputs is false")
        return
    assert inputs, "canInterpolateInputs without a continuous Real input"
    vrs = [v.valueReference for v in inputs]
    slave.fmu.setRealInputDerivatives(vrs + vrs, [1] * len(vrs) + [2] * len(vrs), [0.0] * (2 * len(vrs)))
    slave.step()
    # Inputs whose variability is not continuous are sampled: no derivative.
    for v in fmu.variables(causality="input", type="Real"):
        if v.variability != "continuous":
            with raises_status(fmi2Error):
                slave.fmu.setRealInputDerivatives([v.valueReference], [1], [1.0])
            assert_logged(slave, fmi2Error, v.name, "continuous")


@pytest.mark.parametrize("case", ["order 0", "order 3", "unknown vr", "NaN", "output"])
def test_bad_input_derivative_is_an_error(fmu: ExtractedFMU, make_slave, case: str):
    if not fmu.md.coSimulation.canInterpolateInputs:
        pytest.skip("canInterpolateInputs is false")
    u = continuous_inputs(fmu)[0]
    unknown = max(v.valueReference for v in fmu.md.modelVariables) + 1000
    output = fmu.variables(causality="output", type="Real")[0]
    vr, order, value, needle = {
        "order 0": (u.valueReference, 0, 1.0, "order 0"),
        "order 3": (u.valueReference, 3, 1.0, "order 3"),
        "unknown vr": (unknown, 1, 1.0, str(unknown)),
        "NaN": (u.valueReference, 1, math.nan, "finite"),
        "output": (output.valueReference, 1, 1.0, output.name),
    }[case]
    slave = make_slave(fmu)
    slave.initialize()
    with raises_status(fmi2Error):
        slave.fmu.setRealInputDerivatives([vr], [order], [value])
    assert_logged(slave, fmi2Error, needle)


def test_output_derivatives_as_declared(fmu: ExtractedFMU, make_slave):
    """Every Real output has finite derivatives up to maxOutputDerivativeOrder; beyond, an error."""
    top = fmu.md.coSimulation.maxOutputDerivativeOrder
    outputs = fmu.variables(causality="output", type="Real")
    if not outputs:
        pytest.skip("no Real output")
    slave = stepped_slave(fmu, make_slave)
    vrs = [v.valueReference for v in outputs]
    if top == 0:
        with raises_status(fmi2Error):
            slave.fmu.getRealOutputDerivatives(vrs[:1], [1])
        assert_logged(slave, fmi2Error, "maxOutputDerivativeOrder is 0")
        return
    for order in range(1, top + 1):
        values = slave.fmu.getRealOutputDerivatives(vrs, [order] * len(vrs))
        assert all(math.isfinite(x) for x in values), dict(zip((v.name for v in outputs), values))
        for v, x in zip(outputs, values):
            if v.variability == "discrete":
                assert x == 0.0, f"{v.name} is discrete, its derivative {x}"
    with raises_status(fmi2Error):
        slave.fmu.getRealOutputDerivatives(vrs[:1], [top + 1])
    assert_logged(slave, fmi2Error, f"order {top + 1}")


@pytest.mark.parametrize("case", ["unknown vr", "input", "order 0"])
def test_bad_output_derivative_is_an_error(fmu: ExtractedFMU, make_slave, case: str):
    if fmu.md.coSimulation.maxOutputDerivativeOrder == 0:
        pytest.skip("maxOutputDerivativeOrder is 0")
    unknown = max(v.valueReference for v in fmu.md.modelVariables) + 1000
    not_output = (fmu.variables(causality="input", type="Real")
                  or fmu.variables(causality="parameter", type="Real"))[0]
    output = fmu.variables(causality="output", type="Real")[0]
    vr, order, needle = {
        "unknown vr": (unknown, 1, str(unknown)),
        "input": (not_output.valueReference, 1, not_output.name),
        "order 0": (output.valueReference, 0, "order 0"),
    }[case]
    slave = stepped_slave(fmu, make_slave)
    with raises_status(fmi2Error):
        slave.fmu.getRealOutputDerivatives([vr], [order])
    assert_logged(slave, fmi2Error, needle)


def test_output_derivatives_before_initialization_are_an_error(fmu: ExtractedFMU, make_slave):
    outputs = fmu.variables(causality="output", type="Real")
    if not outputs or fmu.md.coSimulation.maxOutputDerivativeOrder == 0:
        pytest.skip("no output derivatives")
    slave = make_slave(fmu)
    with raises_status(fmi2Error):
        slave.fmu.getRealOutputDerivatives([outputs[0].valueReference], [1])
    assert_logged(slave, fmi2Error, "illegal call sequence")


# --- ModelStructure dependencies --------------------------------------------

DEPENDENCY_KINDS = frozenset({"dependent", "constant", "fixed", "tunable", "discrete"})


def test_model_structure_lists_knowns_of_the_right_causality(fmu: ExtractedFMU):
    """FMI 2.0 section 2.2.8: outputs and derivatives depend on inputs and
    continuous states; initial unknowns on inputs and variables with
    initial="exact". Each initial unknown lists its own (none written would
    mean "all knowns": an algebraic loop to a host through every input)."""
    md = fmu.md
    states = {id(u.variable.derivative) for u in md.derivatives}
    inputs = {id(v) for v in md.modelVariables if v.causality == "input"}
    exact = {id(v) for v in md.modelVariables
             if v.causality in ("parameter", "input") or v.initial == "exact"}
    lists = [("output", u, inputs | states) for u in md.outputs]
    lists += [("derivative", u, inputs | states) for u in md.derivatives]
    lists += [("initial unknown", u, exact) for u in md.initialUnknowns]
    for what, unknown, allowed in lists:
        name = unknown.variable.name
        if what == "output":
            assert unknown.variable.causality == "output", name
        if what == "derivative":
            assert unknown.variable.derivative is not None, name
        if what == "initial unknown":
            assert unknown.dependencies is not None, f"initial unknown {name} depends on all knowns"
        for dep in unknown.dependencies or []:
            assert id(dep) in allowed, f"{what} {name} depends on {dep.name} ({dep.causality}, initial {dep.initial})"
        kinds = unknown.dependenciesKind
        if unknown.dependencies:
            assert kinds is not None and len(kinds) == len(unknown.dependencies), name
        for kind in kinds or []:
            assert kind in DEPENDENCY_KINDS, f"{what} {name}: dependenciesKind {kind!r}"
