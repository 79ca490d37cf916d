"""Model exchange from FMPy: every FMU that offers <ModelExchange> beside
<CoSimulation>, integrated by FMPy's CVode and compared with its own
co-simulation run; the FMI misuse checks of test_fmu_generic.py, in model
exchange (wrong state, NaN, unknown value reference, state restore).

Tolerances: CVode at rtol 1e-8 keeps each step's local error below about
1e-8 relative; over a run the global error grows to a few tens of that
(measured on the lag against its closed form: 2e-7 over 5 time
constants), and the co-simulation run at rtol 1e-8 has the same order of
error. Their difference is bounded by the sum, so 1e-6 of the signal's
range is the bound asserted for continuous signals."""

from __future__ import annotations

import math

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from conftest import ExtractedFMU, bits, make_callbacks, raises_status

RTOL = 1e-8


def model_exchange(fmu: ExtractedFMU) -> None:
    if fmu.md.modelExchange is None:
        pytest.skip(f"{fmu.path.name} offers co-simulation only")


class MeInstance:
    """One FMPy FMU2Model instance with the recording logger."""

    def __init__(self, fmu: ExtractedFMU):
        self.log: list = []
        self.callbacks = make_callbacks(self.log)
        self.fmu = FMU2Model(guid=fmu.md.guid, unzipDirectory=str(fmu.unzipdir),
                             modelIdentifier=fmu.md.modelExchange.modelIdentifier,
                             instanceName="me")
        self.fmu.instantiate(callbacks=self.callbacks)
        self.nx = fmu.md.numberOfContinuousStates
        self.ni = fmu.md.numberOfEventIndicators

    def initialize(self, values: dict[int, float] | None = None) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for vr, value in (values or {}).items():
            self.fmu.setReal([vr], [value])
        self.fmu.exitInitializationMode()
        # FMPy: (newDiscreteStatesNeeded, terminateSimulation, nominalsChanged,
        # valuesChanged, nextEventTimeDefined, nextEventTime)
        info = self.fmu.newDiscreteStates()
        assert not info[1], "terminateSimulation"
        self.fmu.enterContinuousTimeMode()

    def states(self) -> np.ndarray:
        x = np.zeros(self.nx)
        self.fmu.getContinuousStates(x.ctypes.data_as(fmpy.fmi2.POINTER(fmpy.fmi2.fmi2Real)), self.nx)
        return x

    def derivatives(self) -> np.ndarray:
        dx = np.zeros(self.nx)
        self.fmu.getDerivatives(dx.ctypes.data_as(fmpy.fmi2.POINTER(fmpy.fmi2.fmi2Real)), self.nx)
        return dx

    def set_states(self, x: np.ndarray) -> None:
        x = np.ascontiguousarray(x, dtype=float)
        self.fmu.setContinuousStates(x.ctypes.data_as(fmpy.fmi2.POINTER(fmpy.fmi2.fmi2Real)), self.nx)

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_validate_with_both_interfaces(fmu: ExtractedFMU):
    model_exchange(fmu)
    assert fmu.md.coSimulation is not None
    assert fmu.md.modelExchange.modelIdentifier == fmu.md.coSimulation.modelIdentifier
    assert validate_fmu(str(fmu.path)) == []
    # every state has its derivative variable, declared as such
    derivatives = [v for v in fmu.md.modelVariables if v.derivative is not None]
    assert len(derivatives) == fmu.md.numberOfContinuousStates
    assert len(fmu.md.derivatives) == fmu.md.numberOfContinuousStates


def test_lag_in_model_exchange_matches_co_simulation(fmu: ExtractedFMU):
    if fmu.model_identifier != "lag":
        pytest.skip("the lag's scenario")
    common = dict(start_values={"u": 1.0}, stop_time=0.5, output_interval=1e-3,
                  output=["y", "crossings", "above"])
    me = fmpy.simulate_fmu(str(fmu.path), fmi_type="ModelExchange", solver="CVode",
                           relative_tolerance=RTOL, **common)
    cs = fmpy.simulate_fmu(str(fmu.path), fmi_type="CoSimulation",
                           relative_tolerance=RTOL, step_size=1e-3, **common)
    # y = 1 - exp(-t/tau), tau = 0.1: ME against the closed form, and ME
    # against CS at the common output points (ME adds rows at events).
    t = me["time"]
    assert np.max(np.abs(me["y"] - (1.0 - np.exp(-t / 0.1)))) < 1e-6
    y_me = np.interp(cs["time"], t, me["y"])
    assert np.max(np.abs(y_me - cs["y"])) < 1e-6
    # one threshold crossing (0.5 at t = tau ln 2), located by CVode's
    # root finder to its time tolerance
    assert me["crossings"][-1] == cs["crossings"][-1] == 1
    t_event = t[np.argmax(me["crossings"] > 0)]
    assert abs(t_event - 0.1 * math.log(2.0)) < 1e-6


def test_wrong_calls_are_errors_in_model_exchange(fmu: ExtractedFMU):
    model_exchange(fmu)
    inst = MeInstance(fmu)
    try:
        # before initialization: no time
        with raises_status():
            inst.fmu.setTime(0.0)
        inst.initialize()
        # continuous-time mode: no event iteration, no co-simulation step
        with raises_status():
            inst.fmu.newDiscreteStates()
        with raises_status():
            inst.fmu.enterContinuousTimeMode()
        # NaN state and unknown value reference
        if inst.nx > 0:
            x = inst.states()
            with raises_status():
                inst.set_states(np.full(inst.nx, np.nan))
            assert inst.states().tobytes() == x.tobytes(), "a refused state changes nothing"
        with raises_status():
            inst.fmu.setReal([999_999], [1.0])
        with raises_status():
            inst.fmu.getReal([999_999])
        assert any("illegal call sequence" in r.message for r in inst.log)
        assert any("unknown value reference" in r.message for r in inst.log)
    finally:
        inst.free()


def test_state_restore_in_model_exchange_is_bit_for_bit(fmu: ExtractedFMU):
    model_exchange(fmu)
    if fmu.md.numberOfContinuousStates == 0:
        pytest.skip("no continuous states")
    inst = MeInstance(fmu)
    try:
        inst.initialize()

        def euler(n: int) -> list:
            rows, t = [], inst_time[0]
            for _ in range(n):
                x, dx = inst.states(), inst.derivatives()
                t += 1e-4
                inst.fmu.setTime(t)
                inst.set_states(x + 1e-4 * dx)
                rows.append(tuple(inst.states()) + tuple(inst.derivatives()))
            inst_time[0] = t
            return rows

        inst_time = [0.0]
        euler(5)
        state = inst.fmu.getFMUstate()
        data = inst.fmu.serializeFMUstate(state)
        t_saved = inst_time[0]
        first = euler(20)
        restored = inst.fmu.deSerializeFMUstate(data)
        inst.fmu.setFMUstate(restored)
        inst.fmu.freeFMUstate(restored)
        inst.fmu.freeFMUstate(state)
        inst_time[0] = t_saved
        assert bits(euler(20)) == bits(first)
    finally:
        inst.free()


def me_against_cs(fmu: ExtractedFMU, start_values: dict, stop_time: float, h: float,
                  signals: dict[str, float]) -> dict[str, float]:
    """Run ``fmu`` in ME (CVode) and CS (step ``h``) at rtol 1e-8; assert each
    signal's largest difference at the CS points is below its bound times the
    signal's range; return the differences relative to the range."""
    common = dict(start_values=start_values, stop_time=stop_time, output_interval=h,
                  output=list(signals))
    me = fmpy.simulate_fmu(str(fmu.path), fmi_type="ModelExchange", solver="CVode",
                           relative_tolerance=RTOL, **common)
    cs = fmpy.simulate_fmu(str(fmu.path), fmi_type="CoSimulation",
                           relative_tolerance=RTOL, step_size=h, **common)
    found = {}
    for name, bound in signals.items():
        scale = max(float(np.ptp(cs[name])), float(np.max(np.abs(cs[name]))), 1e-300)
        diff = np.max(np.abs(np.interp(cs["time"], me["time"], me[name]) - cs[name])) / scale
        print(f"{fmu.path.name} {name}: ME - CS = {diff:.2e} of its range")
        found[name] = diff
        assert diff < bound, f"{name}: ME - CS = {diff:.2e} of its range (bound {bound:.0e})"
    return found


# Bound per signal, as a fraction of its range: 1000 rtol. Each run's local
# error is below rtol (relative to the state) per step; the global error of
# the ~300 output intervals adds up to at most a few hundred rtol, and a
# mode switch (the spool at its stop) turns the solvers' event-time
# difference dt into a position difference v dt, with CVode's root located
# to ~1e-10 s and v ~ 1 m/s: ~1e-10 m, 1e-7 of the stroke. Measured (valve
# step): z 7e-7, phi1 2e-7 of their ranges; the opening is identical.
BOUND = 1000 * RTOL


def test_valve_step_in_model_exchange_matches_co_simulation(fmu: ExtractedFMU):
    if fmu.model_identifier != "valve":
        pytest.skip("the valve's scenario")
    me_against_cs(fmu, {"u1": 24.0}, 0.03, 1e-4,
                  {"z": BOUND, "phi1": BOUND, "opening": BOUND, "section_supply_1": BOUND})


def test_controller_samples_on_time_events_at_t0_plus_k_ts(fmu: ExtractedFMU, make_slave):
    """The controller with test_controller's scripted plant, once in CS (h = T_s)
    and once in ME driven from its time events: the same outputs at every
    sample, bit for bit, and every nextEventTime exactly t0 + k T_s. The
    braking timer is off: with it, ME has one more time event at the
    switch (exact) where a CS host that cannot redo a step gets the
    nearest sample, so the two differ by design."""
    if fmu.model_identifier != "controller":
        pytest.skip("the controller's scenario")
    from test_controller import OUTS, T_S, ScriptedPlant, closed_loop, start

    t_end = 3.0
    plant = ScriptedPlant()
    slave = make_slave(fmu)
    start(slave, plant, timer_switch=False)
    cs_rows = closed_loop(slave, plant, t_end)

    plant = ScriptedPlant()
    inst = MeInstance(fmu)
    vr = {v.name: v.valueReference for v in fmu.md.modelVariables}

    def read(name: str):
        getter = {"Real": inst.fmu.getReal, "Integer": inst.fmu.getInteger,
                  "Boolean": inst.fmu.getBoolean}[fmu.var(name).type]
        return getter([vr[name]])[0]

    try:
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.setBoolean([vr["timer_switch"]], [False])
        inst.fmu.enterInitializationMode()
        inst.fmu.setReal([vr["y"]], [plant.reading()])
        inst.fmu.exitInitializationMode()
        # the initial event iteration takes sample 0, as CS's first step does
        info = inst.fmu.newDiscreteStates()
        me_rows, event_times = [], []
        for k in range(1, len(cs_rows) + 1):
            assert info[4], "nextEventTimeDefined"
            event_times.append(info[5])
            row = {name: read(name) for name in OUTS}
            me_rows.append(row)
            inst.fmu.enterContinuousTimeMode()
            plant.step(row["u1"], row["u2"], row["u3"], row["u_a"], T_S)
            inst.fmu.setTime(info[5])
            inst.fmu.setReal([vr["y"]], [plant.reading()])
            inst.fmu.enterEventMode()
            info = inst.fmu.newDiscreteStates()
    finally:
        inst.free()
    assert [t for t in event_times] == [k * T_S for k in range(1, len(cs_rows) + 1)]
    for k, (a, b) in enumerate(zip(me_rows, cs_rows)):
        assert bits([float(a[n]) for n in OUTS]) == bits([float(b[n]) for n in OUTS]), f"sample {k}"
    assert len({r["phase"] for r in me_rows}) > 2, "the program went through its phases"


def test_cylinder_advance_in_model_exchange_matches_co_simulation(fmu: ExtractedFMU):
    """The first phase of test_cylinder's ideal-valve cycle: supply 1 and
    exhaust 2 open at the nominal section, brake released; the slide
    breaks away (a state event) and accelerates."""
    if fmu.model_identifier != "cylinder":
        pytest.skip("the cylinder's scenario")
    s_nominal = math.pi * 4e-3 ** 2 / 4
    start = {"section_supply_1": s_nominal, "section_2_exhaust": s_nominal, "brake_opening": 1.0}
    me_against_cs(fmu, start, 0.15, 1e-3, {"y": BOUND, "v": BOUND, "P1": BOUND, "P2": BOUND})


def cvode_roots_with_continuous_inputs_only(monkeypatch) -> None:
    """FMPy 0.3.32's CVode root function applies every input, discrete ones
    too, in continuous-time mode, which FMI 2.0 forbids (section 3.2.3:
    discrete inputs change only in event mode) and which at an event
    instant would set the value from before the event again. simulate_fmu
    itself applies the discrete inputs in event mode (after_event=True); the
    root function here applies only the continuous ones."""
    from fmpy.sundials import NV_DATA_S, CVodeSolver

    def g(self, t, y, gout, user_data):
        self.set_time(t)
        self.input.apply(t, discrete=False)
        if not self.discrete:
            self.set_x(NV_DATA_S(y), self.nx)
        self.get_z(gout, self.nz)
        return 0

    monkeypatch.setattr(CVodeSolver, "g", g)


# The piezo triangle is 2200 input events (u steps every 1 ms, in ME a time
# event each), and after each both solvers restart. The hysteresis keeps
# what they leave: Bouc-Wen's h and the play operators are functions of
# V's whole path, so each interval's local error (rtol of the range) adds
# up, 2200 rtol = 2.2e-5 of the range at most for x and y_load (measured:
# 3.0e-6). V_amp forgets: it relaxes towards gain*u with tau = 80 us, so
# only the last interval's error stays (1000 rtol, measured 1.3e-7). F_a =
# beta (y_free - x) is the difference of two displacements, each within
# x's bound, times beta = 100 k: relative to F_a's range (about k x) that is
# 100 times x's bound (measured 2.3e-5).
PIEZO_EVENTS = 2200
PIEZO_BOUNDS = {"x": PIEZO_EVENTS * RTOL, "y_load": PIEZO_EVENTS * RTOL,
                "V_amp": BOUND, "F_a": 100 * PIEZO_EVENTS * RTOL}


@pytest.mark.parametrize("hysteresis", [0, 1], ids=["bouc-wen", "prandtl-ishlinskii"])
def test_piezo_triangle_in_model_exchange_matches_co_simulation(fmu: ExtractedFMU, monkeypatch,
                                                               hysteresis: int):
    """test_piezo's 0 -> 10 -> 0 V triangle, u a staircase held over each
    1 ms: in ME each step of u is an input event, where the play operators
    are committed; in CS each communication point."""
    if fmu.model_identifier != "piezo":
        pytest.skip("the piezo's scenario")
    from test_piezo import HALF, STEP, TAIL, triangle_input

    cvode_roots_with_continuous_inputs_only(monkeypatch)
    common = dict(start_values={"hysteresis": hysteresis}, stop_time=2 * HALF + TAIL,
                  output_interval=STEP, input=triangle_input(), output=list(PIEZO_BOUNDS))
    me = fmpy.simulate_fmu(str(fmu.path), fmi_type="ModelExchange", solver="CVode",
                           relative_tolerance=RTOL, **common)
    cs = fmpy.simulate_fmu(str(fmu.path), fmi_type="CoSimulation", relative_tolerance=RTOL,
                           step_size=STEP, **common)
    # ME records each input event twice (before and after); CS's output at
    # a communication point is the one before the input there changes.
    before = np.searchsorted(me["time"], cs["time"] - 1e-12)
    assert np.allclose(me["time"][before], cs["time"], rtol=0, atol=1e-9)
    for name, bound in PIEZO_BOUNDS.items():
        scale = max(float(np.ptp(cs[name])), float(np.max(np.abs(cs[name]))))
        diff = float(np.max(np.abs(me[name][before] - cs[name]))) / scale
        print(f"piezo hysteresis {hysteresis} {name}: ME - CS = {diff:.2e} of its range")
        assert diff < bound, f"{name}: ME - CS = {diff:.2e} of its range (bound {bound:.0e})"
    # the loop itself: the ME run's top and remanence are the CS run's
    assert me["x"].max() == pytest.approx(cs["x"].max(), rel=1e-5)
