"""Standalone tests of valve.fmu (fmus/valve): the solenoid directional valve.

configuration 0 = 5/3 pressure-centre valve (DPa, coils u1/u2), 1 = 3/2 valve (DPf,
coil u1). Outputs: the four flow sections, ``opening``, spool position ``z``, coil
currents and fluxes. Variables are looked up by name; the expected timings come
from the FMU's own parameters (eq. 26 closed form) or from the physics of the
edges (order of events), not from recorded runs.
"""

from __future__ import annotations

import math

import pytest
from fmpy.fmi2 import fmi2Error

from conftest import ExtractedFMU, Slave, assert_logged, discover_fmus, fmu_dirs, raises_status, refused_by_name

U = 24.0
H = 1e-4  # communication step of these tests [s]
SECTIONS = ("section_supply_1", "section_1_exhaust", "section_supply_2", "section_2_exhaust")
MU_0 = 4e-7 * math.pi


@pytest.fixture(scope="module")
def valve(fmu_loader) -> ExtractedFMU:
    path = next((p for p in discover_fmus() if p.stem == "valve"), None)
    if path is None:
        pytest.skip(f"valve.fmu not found in {', '.join(map(str, fmu_dirs()))}")
    return fmu_loader(path)


def start(make_slave, valve: ExtractedFMU, **parameters) -> Slave:
    slave = make_slave(valve)
    slave.set_all(parameters)
    slave.initialize()
    return slave


NAMES = SECTIONS + ("opening", "z", "i1", "i2", "phi1", "phi2")


def record(slave: Slave, u1: float, u2: float, duration: float) -> list[dict[str, float]]:
    """Hold the inputs for ``duration``; one row (t + every output) per step."""
    slave.set("u1", u1)
    slave.set("u2", u2)
    rows = []
    for _ in range(round(duration / H)):
        slave.step(H)
        rows.append({"t": slave.time, **{n: slave.get(n) for n in NAMES}})
    return rows


def first(rows, predicate) -> float:
    """Time of the first row where ``predicate(row)`` holds."""
    return next(r["t"] for r in rows if predicate(r))


def eq26_delay(slave: Slave, u: float) -> float:
    """t_1 of eq. 26 from the FMU's parameters (q of eq. 20, p of eq. 21, phi_0)."""
    g = {n: slave.get(n) for n in ("R", "N", "A", "d", "l_c", "mu_r", "alpha", "phi_0")}
    q = g["R"] * (g["l_c"] / g["mu_r"] + g["d"]) / (MU_0 * g["A"] * g["N"] ** 2 * (1 + g["alpha"]))
    p = 1 / (g["N"] * (1 + g["alpha"]))
    return math.log(p * u / (p * u - q * g["phi_0"])) / q


# --- model description -----------------------------------------------------


def test_interface_variables_and_units(valve: ExtractedFMU):
    expected = {"u1": ("input", "V"), "u2": ("input", "V"), "opening": ("output", "1"), "z": ("output", "m"),
                "i1": ("output", "A"), "i2": ("output", "A"), "phi1": ("output", "Wb"), "phi2": ("output", "Wb"),
                **{s: ("output", "m2") for s in SECTIONS}}
    for name, (causality, unit) in expected.items():
        v = valve.var(name)
        assert (v.causality, v.type, v.unit) == (causality, "Real", unit), name
    conf = valve.var("configuration")
    assert (conf.causality, conf.variability, conf.type, conf.start) == ("parameter", "fixed", "Integer", "0")


def test_no_direct_feedthrough(valve: ExtractedFMU):
    outputs = valve.md.outputs
    assert {o.variable.name for o in outputs} >= set(SECTIONS) | {"opening", "z"}
    # No output depends on an input; for a model-exchange host they list
    # the states they are computed from.
    states = {d.variable.derivative.name for d in valve.md.derivatives}
    for o in outputs:
        names = {d.name for d in o.dependencies}
        assert not names & {"u1", "u2"}, f"{o.variable.name} depends on an input"
        assert names <= states, f"{o.variable.name}: {names - states} are not states"


# --- 5/3 valve --------------------------------------------------------------


def test_u1_step_delay_stroke_then_sections_in_order(valve, make_slave):
    slave = start(make_slave, valve)
    a_n, zn, ov = slave.get("section_nominal"), slave.get("z_n"), slave.get("overlap")
    assert a_n == pytest.approx(math.pi * 4e-3 ** 2 / 4, rel=1e-12)  # d_n = 4 mm
    rest = {s: slave.get(s) for s in SECTIONS}
    assert rest == {"section_supply_1": a_n, "section_1_exhaust": 0.0, "section_supply_2": a_n, "section_2_exhaust": 0.0}
    rows = record(slave, U, 0.0, 0.05)

    t_move = first(rows, lambda r: r["z"] > 0)
    t_closing = first(rows, lambda r: r["section_supply_2"] < a_n)
    t_closed = first(rows, lambda r: r["section_supply_2"] == 0)
    t_opens = first(rows, lambda r: r["section_2_exhaust"] > 0)
    t_open = first(rows, lambda r: r["section_2_exhaust"] == a_n)
    print(f"moves {t_move}, supply->2 closing {t_closing} closed {t_closed}, 2->exhaust opens {t_opens} full {t_open}")
    # 1. the delay: nothing moves before t_1 (eq. 26), the current rises meanwhile
    t1 = eq26_delay(slave, U)
    assert t1 == pytest.approx(8e-3, abs=0.5e-3)
    assert t1 <= t_move <= t1 + H
    before = [r for r in rows if r["t"] < t1]
    assert all(r["z"] == 0 and r["section_supply_2"] == a_n for r in before)
    assert all(b["i1"] < a["i1"] for b, a in zip(before, before[1:]))
    # 2. the stroke, 3. supply->2 closes, then (positive overlap) 2->exhaust opens
    assert t_move <= t_closing < t_closed < t_opens < t_open
    assert first(rows, lambda r: r["z"] >= zn) == t_closed
    assert first(rows, lambda r: r["z"] > ov) == t_opens
    assert t_open == pytest.approx(15e-3, abs=1e-3)
    # port 1 stays on supply throughout, its exhaust closed
    assert all(r["section_supply_1"] == a_n and r["section_1_exhaust"] == 0 for r in rows)
    end = rows[-1]
    assert end["z"] == slave.get("z_max")
    assert end["i1"] == pytest.approx(U / slave.get("R"), rel=1e-3)
    assert end["opening"] == 1.0


def test_release_returns_every_section_to_the_centre_values(valve, make_slave):
    slave = start(make_slave, valve)
    rest = {s: slave.get(s) for s in SECTIONS}
    record(slave, U, 0.0, 0.05)
    rows = record(slave, 0.0, 0.0, 0.1)
    t_leave = first(rows, lambda r: r["z"] < slave.get("z_max")) - 0.05
    t_back = first(rows, lambda r: all(r[s] == rest[s] for s in SECTIONS)) - 0.05
    print(f"release: spool leaves the stop after {t_leave}, sections at rest after {t_back}")
    assert 0 < t_leave < t_back < 0.05
    # the flux decays before the spring can return the spool (release delay)
    assert t_leave > 5e-3
    end = rows[-1]
    assert end["z"] == 0.0
    assert {s: end[s] for s in SECTIONS} == rest
    assert abs(end["phi1"]) < 0.01 * slave.get("phi_0")


def test_u2_mirrors_u1(valve, make_slave):
    a, b = start(make_slave, valve), start(make_slave, valve)
    ra, rb = record(a, U, 0.0, 0.03), record(b, 0.0, U, 0.03)
    mirror = {"section_supply_1": "section_supply_2", "section_1_exhaust": "section_2_exhaust",
              "section_supply_2": "section_supply_1", "section_2_exhaust": "section_1_exhaust",
              "i1": "i2", "phi1": "phi2"}
    for x, y in zip(ra, rb):
        assert y["z"] == pytest.approx(-x["z"], rel=1e-9, abs=1e-15)
        for p, q in mirror.items():
            assert y[q] == pytest.approx(x[p], rel=1e-9, abs=1e-15), (x["t"], p)
    assert rb[-1]["section_1_exhaust"] == rb[-1]["section_supply_2"] == a.get("section_nominal")


def test_sections_stay_within_zero_and_nominal(valve, make_slave):
    slave = start(make_slave, valve)
    a_n = slave.get("section_nominal")
    rows = []
    for u1, u2, duration in ((U, 0, 0.03), (0, U, 0.05), (0, 0, 0.06), (30, 0, 0.02), (0, 0, 0.04)):
        rows += record(slave, u1, u2, duration)
    values = [r[s] for r in rows for s in SECTIONS]
    assert min(values) == 0.0 and max(values) == a_n
    assert all(0.0 <= x <= a_n for x in values)
    assert all(abs(r["z"]) <= slave.get("z_max") for r in rows)
    assert all(0.0 <= r["opening"] <= 1.0 for r in rows)


# --- 3/2 valve --------------------------------------------------------------


def test_three_two_opens_and_closes_its_port(valve, make_slave):
    slave = start(make_slave, valve, configuration=1)
    a_n = slave.get("section_nominal")
    assert (slave.get("section_supply_1"), slave.get("section_1_exhaust"), slave.get("opening")) == (0.0, a_n, 0.0)
    ignored = record(slave, 0.0, U, 0.02)  # no second coil
    assert all(r["z"] == 0 and r["i2"] == 0 for r in ignored)
    on = record(slave, U, 0.0, 0.05)
    t_open = first(on, lambda r: r["opening"] == 1.0) - 0.02
    print(f"3/2: port fully pressurised {t_open} s after the step")
    assert t_open == pytest.approx(15e-3, abs=1e-3)
    assert (on[-1]["section_supply_1"], on[-1]["section_1_exhaust"]) == (a_n, 0.0)
    off = record(slave, 0.0, 0.0, 0.1)
    assert (off[-1]["section_supply_1"], off[-1]["section_1_exhaust"], off[-1]["opening"]) == (0.0, a_n, 0.0)
    for r in ignored + on + off:
        assert r["section_supply_2"] == r["section_2_exhaust"] == 0.0
        assert 0.0 <= r["z"] <= slave.get("z_max")
        assert 0.0 <= r["section_supply_1"] <= a_n and 0.0 <= r["section_1_exhaust"] <= a_n


# --- parameters that make no sense ----------------------------------------


@pytest.mark.parametrize("name, value", [
    ("R", 0.0), ("N", -10.0), ("d", 0.0), ("d_n", -4e-3), ("z_max", 0.0), ("m_r", 0.0),
    ("z_max", 5e-3),  # beyond the air gap d = 3 mm
    ("l_s", 4e-3),    # overlap (l_s + l_a)/2 beyond the stroke
])
def test_non_physical_parameter_is_refused_by_name(valve, make_slave, name, value):
    refused_by_name(make_slave(valve), name, value)
