"""Tests of controller.fmu (fmus/controller): the electronic control block BEC.

A scripted plant in Python (not physics: a kinematic stand-in reacting to the
Table 1 signals) closes the loop through an FMU2Slave: the slide accelerates to
a constant speed in AR (u1, u3 on), coasts with constant deceleration to rest
``D`` after the point where AL (u3 only) began, retracts at constant speed in
RR (u2, u3 on), stops at once when the brake clamps (u3 off), and the piezo
stage adds ``GAIN * (u_a - 5 V)`` behind a first-order lag. The FMU must learn
the braking start, hand over to the piezo and end Done close to the target.
Variables are looked up by name.
"""

from __future__ import annotations

import math
import random

import pytest
from fmpy.fmi2 import fmi2Warning

from conftest import ExtractedFMU, Slave, assert_logged, discover_fmus, fmu_dirs

Y_P, Y_R, Y_F0 = 0.25, 0.2, 0.22
RES = 0.025e-3
T_S = 1e-3
GAIN = 70e-6  # m/V: 700 um over 10 V
PHASES = ("Reference", "AR", "AL", "S", "RR", "Piezo", "Done", "Failed")


@pytest.fixture(scope="module")
def controller(fmu_loader) -> ExtractedFMU:
    path = next((p for p in discover_fmus() if p.stem == "controller"), None)
    if path is None:
        pytest.skip(f"controller.fmu not found in {', '.join(map(str, fmu_dirs()))}")
    return fmu_loader(path)


class ScriptedPlant:
    """Slide + piezo stage driven by the controller's signals (see the module docstring)."""

    def __init__(self, y0: float = 0.0, d: float = 0.02, v_ar: float = 0.6, a_ar: float = 8.0,
                 v_rr: float = 0.4, tau_piezo: float = 1e-3, noise_counts: float = 0.0, seed: int = 1):
        self.slide, self.v, self.x = y0, 0.0, 0.0
        self.d, self.v_ar, self.a_ar, self.v_rr, self.tau = d, v_ar, a_ar, v_rr, tau_piezo
        self.mode, self.stop, self.decel = "held", 0.0, 0.0
        self.noise = noise_counts * RES
        self.rng = random.Random(seed)

    def reading(self) -> float:
        return self.slide + self.x + self.rng.uniform(-self.noise, self.noise)

    def step(self, u1: float, u2: float, u3: float, u_a: float, dt: float) -> None:
        on1, on2, on3 = u1 > 12, u2 > 12, u3 > 12
        if not on3 or (on1 and on2):
            mode = "held"
        elif on1:
            mode = "AR"
        elif on2:
            mode = "RR"
        else:
            mode = "AL"
        if mode == "AL" and self.mode != "AL":  # the coast begins: ends D further on
            self.stop = self.slide + self.d
            self.decel = self.v * self.v / (2 * self.d)
        self.mode = mode
        if mode == "held":
            self.v = 0.0
        elif mode == "AR":
            v_next = min(self.v + self.a_ar * dt, self.v_ar)
            self.slide += 0.5 * (self.v + v_next) * dt
            self.v = v_next
        elif mode == "AL":
            v_next = max(self.v - self.decel * dt, 0.0)
            self.slide = self.stop if v_next == 0.0 else self.slide + 0.5 * (self.v + v_next) * dt
            self.v = v_next
        else:
            self.v = -self.v_rr
            self.slide -= self.v_rr * dt
        target = GAIN * (u_a - 5.0)
        self.x = target + (self.x - target) * math.exp(-dt / self.tau)

    @property
    def load(self) -> float:
        return self.slide + self.x


OUTS = ("u1", "u2", "u3", "u_a", "phase", "trial", "y_f", "epsilon", "done", "y_q")


def closed_loop(slave: Slave, plant: ScriptedPlant, t_end: float, h: float = T_S,
                substeps: int = 1) -> list[dict]:
    """FMU2Slave loop: set y, doStep(h), read the outputs, advance the plant by h (in substeps)."""
    rows = []
    n = round(t_end / h)
    for _ in range(n):
        slave.set("y", plant.reading())
        slave.step(h)
        row = {name: slave.get(name) for name in OUTS}
        row["t"], row["load"] = slave.time, plant.load
        rows.append(row)
        if row["phase"] in (6, 7):
            break
        for _ in range(substeps):
            plant.step(row["u1"], row["u2"], row["u3"], row["u_a"], h / substeps)
    return rows


def phase_sequence(rows: list[dict]) -> list[str]:
    seq: list[str] = []
    for r in rows:
        name = PHASES[r["phase"]]
        if not seq or seq[-1] != name:
            seq.append(name)
    return seq


def start(slave: Slave, plant: ScriptedPlant, **params) -> None:
    slave.set_all(params)
    slave.set("y", plant.reading())
    slave.initialize()


def test_outputs_at_start_are_table_1_reference(controller: ExtractedFMU, make_slave):
    slave = make_slave(controller)
    slave.initialize()
    assert [slave.get(n) for n in ("u1", "u2", "u3", "u_a", "phase", "trial", "done")] == [0, 0, 0, 5, 0, 0, False]
    assert slave.get("y_f") == Y_F0
    for name in OUTS:
        assert controller.var(name).causality == "output"
    assert controller.var("y").causality == "input"


def test_full_learning_run_and_piezo_phase(controller: ExtractedFMU, make_slave):
    slave = make_slave(controller)
    plant = ScriptedPlant(d=0.02, noise_counts=0.45)
    start(slave, plant)
    rows = closed_loop(slave, plant, 5.0)
    seq = phase_sequence(rows)
    print(seq)
    assert seq[:4] == ["Reference", "AR", "AL", "S"]
    assert seq[-3:] == ["S", "Piezo", "Done"]
    # between: only learning loops RR, S, AR, AL, S (Fig. 3)
    loop = seq[4:-2]
    assert len(loop) % 5 == 0 and loop == ["RR", "S", "AR", "AL", "S"] * (len(loop) // 5), seq
    last = rows[-1]
    assert last["done"] and last["phase"] == 6
    assert 2 <= last["trial"] <= 5
    # the gross error of the accepted trial is in the piezo's range, the final one at a count
    assert abs(last["epsilon"]) <= 0.35e-3
    assert abs(plant.load - Y_P) <= 1.5 * RES, plant.load - Y_P
    # the learned braking start is the one that lands on y_p (the switch lags y_f by < one sample of travel)
    assert Y_P - plant.d - plant.v_ar * T_S - 1e-3 <= last["y_f"] <= Y_P - plant.d + 1e-3
    # Table 1 in every row
    for r in rows:
        valves = (r["u1"], r["u2"], r["u3"])
        expected = {0: (0, 0, 0), 1: (24, 0, 24), 2: (0, 0, 24), 3: (0, 0, 0), 4: (0, 24, 24),
                    5: (0, 0, 0), 6: (0, 0, 0)}[r["phase"]]
        assert valves == expected, r
        if r["phase"] <= 4:
            assert r["u_a"] == 5.0, r
        else:
            assert 0.0 <= r["u_a"] <= 10.0
    assert rows[-1]["u_a"] != 5.0  # 5 +- delta u_a


def test_step_sizes_that_are_not_multiples_of_t_s(controller: ExtractedFMU, make_slave):
    """Half and 2.5 sample steps: samples fall where they fall, the run still lands.

    With h = T_s/2 the samples are the same instants as with h = T_s (the plant
    is advanced exactly), so the run is the same. With h = 2.5 T_s the master
    holds y for 2.5 ms: the switch AR -> AL scatters over v*h of travel
    (1.5 mm at 0.6 m/s, more than the piezo can take), so that run uses a slide
    slow enough (0.1 m/s) for a 2.5 ms loop.
    """
    runs = {}
    for h, substeps, v_ar in ((T_S, 2, 0.6), (T_S / 2, 1, 0.6), (2.5 * T_S, 5, 0.1)):
        slave = make_slave(controller)
        plant = ScriptedPlant(d=0.015, v_ar=v_ar)
        start(slave, plant)
        rows = closed_loop(slave, plant, 8.0, h=h, substeps=substeps)
        seq = phase_sequence(rows)
        assert seq[-1] == "Done", (h, seq)
        assert abs(plant.load - Y_P) <= 1.5 * RES
        runs[h] = (seq, rows[-1]["trial"], rows[-1]["t"])
    assert runs[T_S / 2][:2] == runs[T_S][:2]
    assert runs[T_S / 2][2] == pytest.approx(runs[T_S][2], abs=T_S)


def test_one_long_step_samples_every_instant(controller: ExtractedFMU, make_slave):
    """doStep(h = 50 T_s) with y held: Reference needs t_standstill = 30 samples, then AR."""
    slave = make_slave(controller)
    slave.set("y", 0.0)
    slave.initialize()
    slave.step(29 * T_S)
    assert slave.get("phase") == 0
    slave.step(T_S)  # the 30th sample at rest
    assert slave.get("phase") == 1 and slave.get("trial") == 1


def test_a_sample_instant_runs_when_y_arrives(controller: ExtractedFMU, make_slave):
    """Through FMPy: at a sample instant not yet taken, setting y runs that
    sample and the outputs answer it (every output declares y); the last y
    set wins; the next doStep commits it once; until y is set the outputs
    are those of the previous sample; between sample instants a set
    changes nothing."""
    for name in OUTS:
        deps = next(u.dependencies for u in controller.md.outputs if u.variable.name == name)
        assert [d.name for d in deps] == ["y"], name
    slave = make_slave(controller)
    slave.set("y", 0.0)
    slave.initialize()
    slave.step(30 * T_S)  # 30 samples at rest: AR; the sample of 30 ms is due
    assert slave.get("phase") == 1 and slave.get("u1") == 24.0, "left limit: AR"
    slave.set("y", 0.221)  # past y_f,0 = 220 mm
    assert slave.get("phase") == 2 and slave.get("u1") == 0.0, "the sample of 30 ms sees it: AL"
    slave.set("y", 0.1)
    assert slave.get("phase") == 1, "set again: the sample runs again from before it"
    slave.set("y", 0.221)
    assert slave.get("y_q") == pytest.approx(0.221, abs=RES / 2)
    slave.step(T_S / 2)  # commits the sample of 30 ms with the last y
    assert slave.get("phase") == 2 and slave.get("trial") == 1
    # 30.5 ms is no sample instant: a set changes nothing.
    slave.set("y", 0.1)
    assert slave.get("y_q") == pytest.approx(0.221, abs=RES / 2)
    # One sample committed once: the same as a host that set y once and stepped.
    once = make_slave(controller)
    once.set("y", 0.0)
    once.initialize()
    once.step(30 * T_S)
    once.set("y", 0.221)
    once.step(T_S / 2)
    once.set("y", 0.1)
    slave.step(T_S / 2)
    once.step(T_S / 2)
    assert slave.outputs() == once.outputs()


def test_stall_ends_in_failed_with_a_logged_reason(controller: ExtractedFMU, make_slave):
    slave = make_slave(controller)
    slave.set("y", 0.0)
    slave.initialize()
    for _ in range(700):
        slave.step()
    assert slave.get("phase") == 7
    assert not slave.get("done")
    assert (slave.get("u1"), slave.get("u2"), slave.get("u3")) == (0, 0, 0)
    assert_logged(slave, fmi2Warning, "stall in AR")


def test_overshoot_past_the_stroke_ends_in_failed(controller: ExtractedFMU, make_slave):
    slave = make_slave(controller)
    plant = ScriptedPlant(d=0.3)
    start(slave, plant)
    rows = closed_loop(slave, plant, 3.0)
    assert phase_sequence(rows) == ["Reference", "AR", "AL", "Failed"]
    assert_logged(slave, fmi2Warning, "overshoot")


def test_initial_braking_start_from_eq_31(controller: ExtractedFMU, make_slave):
    # coast of m dv/dt = -c v - F from 0.8 m/s: m v/c - F m/c^2 ln(1 + c v/F),
    # after the valve's release time travelled at v
    m, c, f, v = 3.0, 60.0, 20.0, 0.8
    coast = m * v / c - f * m / c**2 * math.log1p(c * v / f)
    for t_release in (0.0, 0.028):
        slave = make_slave(controller)
        slave.set_all({"y_f0_from_eq31": True, "m_r": m, "c_eta": c, "F_resist": f, "v_f": v,
                       "t_release": t_release})
        slave.initialize()
        assert slave.get("y_f") == pytest.approx(Y_P - coast - v * t_release, rel=1e-12)


def test_invalid_parameter_is_refused_by_name(controller: ExtractedFMU, make_slave):
    from fmpy.fmi2 import fmi2Error
    from conftest import raises_status
    slave = make_slave(controller)
    slave.set("y_f0", 0.3)  # beyond the target
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    with raises_status(fmi2Error):
        slave.fmu.exitInitializationMode()
    assert_logged(slave, 3, "y_f0")
