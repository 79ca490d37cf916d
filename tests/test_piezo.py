"""Standalone FMPy tests of piezo.fmu, the piezoelectric compensator SEP (fmus/piezo).

A slow 0 -> 10 -> 0 V triangle on the amplifier input ``u``, fed through
``fmpy.simulate_fmu(input=...)``, must give the hysteresis loop of Fig. 18:
widest gap between the falling and the rising branch 10-15 % of the travel,
falling branch above the rising one, the loop closed at 0 V; the full-scale
displacement 700 um +/- 2 %. Also: y_load = y_base + x, the slew limit and
the refusal of non-physical parameters. Variables are looked up by name.
"""

from __future__ import annotations

import numpy as np
import pytest
import fmpy
from fmpy.fmi2 import fmi2Error

from conftest import ExtractedFMU, assert_logged, discover_fmus, fmu_dirs, raises_status, refused_by_name

NOMINAL = 700e-6  # m at 10 V (1000 V on the stack), the paper's P-287 stroke
HALF = 1.0  # s per ramp of the triangle: quasi-static for a ~80 Hz stage
STEP = 1e-3
TAIL = 0.2  # s at 0 V after the triangle, for the stage ringing to die out (tau = 2 m/c = 40 ms)


@pytest.fixture(scope="module")
def piezo(fmu_loader) -> ExtractedFMU:
    path = next((p for p in discover_fmus() if p.stem == "piezo"), None)
    if path is None:
        pytest.skip(f"piezo.fmu not found in {', '.join(map(str, fmu_dirs()))}")
    return fmu_loader(path)


def triangle_input() -> np.ndarray:
    """FMPy input signal: u rises 0 -> 10 V in HALF seconds, falls back in HALF.

    Sampled at every communication point, as the controller drives it: u is a
    discrete input (held over a step), which FMPy applies as a staircase of
    the table's samples, not as the straight line between them."""
    t = np.arange(0.0, 2 * HALF + STEP / 2, STEP)
    u = 10.0 * (1.0 - np.abs(t - HALF) / HALF)
    signal = np.zeros(len(t), dtype=[("time", np.float64), ("u", np.float64),
                                     ("y_base", np.float64), ("a_base", np.float64)])
    signal["time"], signal["u"] = t, u
    return signal


def simulate_triangle(fmu: ExtractedFMU, hysteresis: int) -> np.ndarray:
    return fmpy.simulate_fmu(
        str(fmu.path), start_time=0.0, stop_time=2 * HALF + TAIL, step_size=STEP, output_interval=STEP,
        start_values={"hysteresis": hysteresis}, input=triangle_input(), output=["x", "V_amp", "y_load"])


def loop_figures(result: np.ndarray) -> tuple[float, float, float, float]:
    """(widest gap / travel, narrowest gap / travel, remanence / travel, top) of a triangle run.

    Each sample x(t) is paired with the control voltage the FMU held over the
    step that ended at t, u(t - STEP) (simulate_fmu applies the input at the
    start of each step), as in Fig. 18 (displacement against control voltage)."""
    t, x = result["time"], result["x"]
    u = np.interp(t - STEP, triangle_input()["time"], triangle_input()["u"])
    top = int(np.argmax(u))
    u_r, x_r = u[: top + 1], x[: top + 1]
    u_f, x_f = u[top:][::-1], x[top:][::-1]
    travel = x_r[-1] - x_r[0]
    grid = np.linspace(0.5, 9.5, 181)
    gap = np.interp(grid, u_f, x_f) - np.interp(grid, u_r, x_r)
    return gap.max() / travel, gap.min() / travel, x[-1] / travel, x_r[-1]


@pytest.mark.parametrize("hysteresis", [0, 1], ids=["bouc-wen", "prandtl-ishlinskii"])
def test_triangle_sweep_reproduces_the_hysteresis_loop(piezo: ExtractedFMU, hysteresis: int):
    result = simulate_triangle(piezo, hysteresis)
    widest, narrowest, remanence, top = loop_figures(result)
    print(f"hysteresis {hysteresis}: widest gap {widest:.4f}, narrowest {narrowest:.2e}, "
          f"remanence {remanence:.2e}, top {top * 1e6:.1f} um")
    assert 0.10 <= widest <= 0.15
    assert narrowest > -1e-3, "the falling branch must lie above the rising one"
    assert abs(remanence) < 2e-3, "a unipolar loop closes at 0 V"
    assert top == pytest.approx(NOMINAL, rel=0.02)
    assert result["V_amp"].max() == pytest.approx(1000.0, abs=1.0)


def test_no_hysteresis_gives_one_branch(piezo: ExtractedFMU):
    """Control: with the linear stack the branches coincide, so the loop above is
    the stack's hysteresis, not amplifier or stage lag."""
    widest, _, _, top = loop_figures(simulate_triangle(piezo, 2))
    # What is left is the stage ringing after the velocity jump at the turning
    # point, amplitude dv/omega_n with dv = 2 travel / HALF; bound: that + 25 %.
    md = {v.name: float(v.start) for v in piezo.md.modelVariables if v.start is not None and v.type == "Real"}
    omega_n = np.sqrt((md["k"] + md["beta"]) / md["m"])
    assert abs(widest) < 1.25 * 2.0 / (HALF * omega_n)
    assert top == pytest.approx(NOMINAL, rel=0.02)


def test_load_position_follows_the_slide(piezo: ExtractedFMU, make_slave):
    slave = make_slave(piezo)
    slave.set_all({"u": 5.0, "y_base": 0.25})
    slave.initialize()
    slave.run(20)
    x = slave.get("x")
    assert 0.25e-3 < x < 0.35e-3  # rising (lower) branch at half voltage: below half the stroke
    assert slave.get("y_load") == 0.25 + x
    # Direct feedthrough: a new slide position shows in y_load before any step.
    slave.set_all({"y_base": 0.30})
    assert slave.get("y_load") == 0.30 + x
    dep = piezo.md.outputs
    y_load = next(o for o in dep if o.variable.name == "y_load")
    # the one input it feeds through; in model exchange also the states
    assert [d.name for d in y_load.dependencies if d.causality == "input"] == ["y_base"]
    assert "x" in [d.name for d in y_load.dependencies]


def test_full_range_step_is_slew_limited(piezo: ExtractedFMU, make_slave):
    slave = make_slave(piezo)
    slave.initialize()
    slave.set("u", 10.0)
    h = 1e-4
    volts = [row for row in (slave.run(1, h) and [slave.get("V_amp")] for _ in range(100))]
    slew = slave.get("I_max") / slave.get("C_s")
    t = h * np.arange(1, 101)
    assert np.allclose(np.ravel(volts), slew * t, rtol=1e-3)  # 10 ms of the 15 ms ramp


@pytest.mark.parametrize("name, value", [("m", 0.0), ("C_s", 0.05e-6), ("bw_gamma", 0.01)])
def test_non_physical_parameters_are_refused(piezo: ExtractedFMU, make_slave, name: str, value: float):
    refused_by_name(make_slave(piezo), name, value)
