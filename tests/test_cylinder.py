"""Standalone tests of cylinder.fmu (fmus/cylinder): pneumatic linear motor MPL with brake DF.

The valve is scripted here as an ideal 5/3 pressure-centre valve (sections switch
instantly at communication points): AR from rest at the blind end (supply -> 1 and
2 -> exhaust open at the nominal section, brake released), AL at y = 220 mm (pressure
centre: supply to both chambers), brake at standstill (S). docs/parameters.md
expects a ~0.8 m/s plateau with the defaults; a stop within +-15 mm of the
246 mm quick estimate (235-265 mm) is asked of the model. Variables are looked
up by name.
"""

from __future__ import annotations

import math

import pytest
from fmpy.fmi2 import fmi2Error

from conftest import ExtractedFMU, Slave, assert_logged, discover_fmus, fmu_dirs, raises_status, refused_by_name

S_NOMINAL = math.pi * 4e-3 ** 2 / 4  # valve section, d_n = 4 mm (parameters.md)
Y_AL = 0.220  # AL start [m], the paper's y_f,0
STANDSTILL = 1e-3  # [m/s] what the (scripted) controller calls standstill


@pytest.fixture(scope="module")
def cylinder(fmu_loader) -> ExtractedFMU:
    path = next((p for p in discover_fmus() if p.stem == "cylinder"), None)
    if path is None:
        pytest.skip(f"cylinder.fmu not found in {', '.join(map(str, fmu_dirs()))}")
    return fmu_loader(path)


def ideal_cycle(slave: Slave, h: float, t_al: float | None = None, t_stop: float | None = None) -> dict:
    """AR -> AL -> S with an ideal valve; switching at the given times, else by y and v."""
    slave.initialize(0.0)
    slave.set_all({"section_supply_1": S_NOMINAL, "section_2_exhaust": S_NOMINAL, "brake_opening": 1.0})
    plateau = 0.0
    while True:  # AR
        slave.step(h)
        plateau = max(plateau, slave.get("v"))
        if (slave.time >= t_al - 1e-9) if t_al is not None else (slave.get("y") >= Y_AL):
            break
        assert slave.time < 2.0, "AR never reached 220 mm"
    result = {"plateau": plateau, "t_al": slave.time, "y_al": slave.get("y"), "v_al": slave.get("v")}
    slave.set_all({"section_2_exhaust": 0.0, "section_supply_2": S_NOMINAL})  # AL: pressure centre
    while True:
        slave.step(h)
        if (slave.time >= t_stop - 1e-9) if t_stop is not None else (slave.get("v") < STANDSTILL):
            break
        assert slave.time < result["t_al"] + 2.0, "no standstill in AL"
    result["t_stop"] = slave.time
    slave.set("brake_opening", 0.0)  # S: brake; the valve stays in its pressure centre
    for _ in range(round(0.3 / h)):
        slave.step(h)
    result.update(y_end=slave.get("y"), v_end=slave.get("v"), braked=slave.get("brake_engaged"),
                  P1=slave.get("P1"), P2=slave.get("P2"))
    return result


def test_interface_variables(cylinder: ExtractedFMU):
    inputs = ["section_supply_1", "section_1_exhaust", "section_supply_2", "section_2_exhaust",
              "brake_opening", "F_r", "P_a"]
    outputs = ["y", "v", "a", "P1", "P2", "qm1", "qm2", "brake_engaged", "F_friction"]
    for name in inputs:
        assert cylinder.var(name).causality == "input", name
    for name in outputs:
        assert cylinder.var(name).causality == "output", name
    assert cylinder.var("brake_engaged").type == "Boolean"
    # no direct feedthrough: every output depends on no input (for a
    # model-exchange host, only on the states)
    states = {d.variable.derivative.name for d in cylinder.md.derivatives}
    for unknown in cylinder.md.outputs:
        names = {d.name for d in unknown.dependencies}
        assert not names & set(inputs), f"{unknown.variable.name} depends on {names & set(inputs)}"
        assert names <= states, f"{unknown.variable.name}: {names - states} are not states"


def test_ideal_valve_cycle(cylinder: ExtractedFMU, make_slave):
    r = ideal_cycle(make_slave(cylinder), 1e-3)
    print(f"\nplateau speed {r['plateau']:.4f} m/s (at the AL switch {r['v_al']:.4f} m/s), "
          f"AL from y = {1e3 * r['y_al']:.3f} mm at t = {r['t_al']:.3f} s, standstill at t = {r['t_stop']:.3f} s, "
          f"stop position {1e3 * r['y_end']:.3f} mm")
    assert 0.7 < r["plateau"] < 0.95
    assert r["v_al"] > 0.9 * r["plateau"], "no plateau: still accelerating at the end of AR"
    assert 0.235 < r["y_end"] < 0.265
    assert r["braked"] and r["v_end"] == 0.0
    assert r["P1"] == pytest.approx(7e5, abs=10) and r["P2"] == pytest.approx(7e5, abs=10)


def test_communication_step_does_not_move_the_stop(cylinder: ExtractedFMU, make_slave):
    coarse = ideal_cycle(make_slave(cylinder), 1e-3)
    # the same switching times (multiples of 1 ms), ten times finer steps
    fine = ideal_cycle(make_slave(cylinder), 1e-4, t_al=coarse["t_al"], t_stop=coarse["t_stop"])
    diff = abs(fine["y_end"] - coarse["y_end"])
    print(f"\nstop at {1e3 * coarse['y_end']:.5f} mm (h = 1 ms) vs {1e3 * fine['y_end']:.5f} mm (h = 0.1 ms): "
          f"difference {1e6 * diff:.3f} um")
    assert diff < 1e-6  # 1 um, against the transducer's 25 um


def test_dry_friction_off_reproduces_the_idealised_model(cylinder: ExtractedFMU, make_slave):
    on = ideal_cycle(make_slave(cylinder), 1e-3)
    slave = make_slave(cylinder)
    slave.set("friction_on", False)
    off = ideal_cycle(slave, 1e-3)
    print(f"\nstop with friction {1e3 * on['y_end']:.3f} mm, without (eq. 15 as printed) {1e3 * off['y_end']:.3f} mm")
    assert off["y_end"] > on["y_end"] and off["plateau"] > on["plateau"]


def test_non_physical_parameter_is_refused(cylinder: ExtractedFMU, make_slave):
    refused_by_name(make_slave(cylinder), "V_P0", 0.0)


def test_non_physical_tunable_change_is_refused_and_rolled_back(cylinder: ExtractedFMU, make_slave):
    slave = make_slave(cylinder)
    slave.initialize(0.0)
    with raises_status(fmi2Error):
        slave.set("F_static", 10.0)  # below F_coulomb = 20 N
    assert_logged(slave, fmi2Error, "F_static")
    assert slave.get("F_static") == 30.0
    slave.step()


def test_the_brake_holds_a_load_below_its_force(cylinder: ExtractedFMU, make_slave):
    slave = make_slave(cylinder)
    slave.set_all({"y_start": 0.25, "P1_start": 3e5, "P2_start": 3e5})
    slave.initialize(0.0)
    assert slave.get("brake_engaged")
    slave.set("F_r", -929.0)  # pushes +y, just below brake (900 N) + static friction (30 N)
    for _ in range(100):
        slave.step(1e-3)
    assert slave.get("y") == 0.25 and slave.get("F_friction") == pytest.approx(-929.0)
    slave.set("F_r", -931.0)
    for _ in range(100):
        slave.step(1e-3)
    assert slave.get("y") > 0.25


def test_energy_equation_relaxes_to_the_wall_temperature(cylinder: ExtractedFMU, make_slave):
    """thermal_model = 1 through the C ABI: a braked, sealed chamber at T_a = 293 K in a
    313 K wall: T1 = T_wall - 20 K exp(-t/tau), tau = m1 c_v / hA_wall."""
    slave = make_slave(cylinder)
    h_a, t_wall = 0.5, 313.0
    slave.set_all({"thermal_model": 1, "hA_wall": h_a, "T_wall": t_wall,
                   "y_start": 0.25, "P1_start": 7e5, "P2_start": 3e5})
    slave.initialize(0.0)
    tau = slave.get("m1") * 287.0 / 0.4 / h_a
    t_end = 2.0
    while slave.time < t_end - 1e-9:
        slave.step(1e-2)
    expected = t_wall - 20.0 * math.exp(-t_end / tau)
    print(f"\nT1 after {t_end} s: {slave.get('T1'):.6f} K, closed form {expected:.6f} K (tau {tau:.4f} s)")
    assert slave.get("T1") == pytest.approx(expected, abs=1e-4)
    assert slave.get("y") == 0.25


def test_the_default_thermal_form_is_the_papers(cylinder: ExtractedFMU, make_slave):
    """The default (thermal_model = 0): no wall heat, the braked sealed chamber keeps T_a."""
    slave = make_slave(cylinder)
    slave.set_all({"T_wall": 313.0, "y_start": 0.25, "P1_start": 7e5, "P2_start": 3e5})
    slave.initialize(0.0)
    assert slave.get("thermal_model") == 0
    for _ in range(100):
        slave.step(1e-2)
    assert slave.get("T1") == pytest.approx(293.0, abs=1e-9)
