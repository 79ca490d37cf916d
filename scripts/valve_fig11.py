"""The equivalent of the paper's Fig. 11 ("the characteristic of the electromagnet")
from valve.fmu: coil voltage, coil current and the opening flow section against
time for a 24 V step on coil 1 of the 5/3 valve (DPa), then its release.

The paper measured u_c (coil voltage), u_1 (voltage over a series resistor, i.e.
the current) and u_m (flow meter: the flow section opening). The current rises as
eq. 24 until the spool moves at t_1 (eq. 26), dips while the moving armature
induces a back-EMF, then climbs to u/R; the section opens only after the delay.

Usage: python scripts/valve_fig11.py [out.png] [--fmu path/to/valve.fmu]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
U = 24.0
T_ON, T_OFF, T_END, H = 5e-3, 55e-3, 100e-3, 5e-5
MU_0 = 4e-7 * math.pi


def simulate(fmu_path: Path) -> tuple[dict[str, list[float]], dict[str, float]]:
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="dpa")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    names = ["u1", "i1", "z", "section_supply_2", "section_2_exhaust"]
    params = ["R", "N", "A", "d", "l_c", "mu_r", "alpha", "phi_0", "section_nominal", "z_max"]
    par = dict(zip(params, slave.getReal([vr[p] for p in params])))
    rows: dict[str, list[float]] = {n: [] for n in ["t"] + names}
    t = 0.0
    while t < T_END - 1e-12:
        slave.setReal([vr["u1"]], [U if T_ON <= t < T_OFF else 0.0])
        slave.doStep(t, H)
        t += H
        rows["t"].append(t)
        for n, x in zip(names, slave.getReal([vr[n] for n in names])):
            rows[n].append(x)
    slave.terminate()
    slave.freeInstance()
    return rows, par


def closed_forms(par: dict[str, float]) -> tuple[float, float, float]:
    """q (eq. 20), steady current u/R and t_1 (eq. 26)."""
    q = par["R"] * (par["l_c"] / par["mu_r"] + par["d"]) / (MU_0 * par["A"] * par["N"] ** 2 * (1 + par["alpha"]))
    p = 1 / (par["N"] * (1 + par["alpha"]))
    t1 = math.log(p * U / (p * U - q * par["phi_0"])) / q
    return q, U / par["R"], t1


def plot(rows, par, out: Path) -> None:
    q, i_inf, t1 = closed_forms(par)
    ms = [1e3 * t for t in rows["t"]]
    fig, (ax_u, ax_i, ax_s) = plt.subplots(3, 1, sharex=True, figsize=(7.5, 7.5))
    ax_u.plot(ms, rows["u1"], color="k")
    ax_u.set_ylabel("coil voltage $u_c$ [V]")
    ax_u.set_ylim(-2, 27)

    ax_i.plot(ms, [1e3 * i for i in rows["i1"]], color="tab:blue", label="coil current $i_1$ (FMU)")
    t_cf = [t for t in rows["t"] if T_ON <= t <= T_ON + t1]
    ax_i.plot([1e3 * t for t in t_cf], [1e3 * i_inf * (1 - math.exp(-q * (t - T_ON))) for t in t_cf],
              "--", color="tab:orange", label="eq. 24 (spool held)")
    ax_i.axvline(1e3 * (T_ON + t1), color="grey", lw=0.8, ls=":")
    ax_i.annotate("$t_1$ (eq. 26)", (1e3 * (T_ON + t1), 0.05 * 1e3 * i_inf), xytext=(4, 0),
                  textcoords="offset points", color="grey")
    ax_i.set_ylabel("current [mA]")
    ax_i.legend(loc="lower right", fontsize=8)

    a_n = par["section_nominal"]
    ax_s.plot(ms, [s * 1e6 for s in rows["section_2_exhaust"]], color="tab:green", label="opening: 2 → exhaust")
    ax_s.plot(ms, [s * 1e6 for s in rows["section_supply_2"]], color="tab:red", ls="--", label="closing: supply → 2")
    ax_s.axhline(a_n * 1e6, color="grey", lw=0.6, ls=":")
    ax_z = ax_s.twinx()
    ax_z.plot(ms, [1e3 * z for z in rows["z"]], color="tab:purple", lw=0.8, alpha=0.6)
    ax_z.set_ylabel("spool z [mm]", color="tab:purple")
    ax_z.set_ylim(-0.05, 1.2e3 * par["z_max"])
    ax_s.set_ylabel("flow section [mm²]")
    ax_s.set_xlabel("time [ms]")
    ax_s.legend(loc="center right", fontsize=8)
    fig.suptitle("Valve DPa, coil 1: 24 V step and release (cf. paper Fig. 11)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"t_1 = {1e3 * t1:.2f} ms after the step; wrote {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="out/valve_fig11.png", type=Path)
    ap.add_argument("--fmu", default=REPO / "dist" / "valve.fmu", type=Path)
    args = ap.parse_args()
    rows, par = simulate(args.fmu)
    plot(rows, par, args.out)


if __name__ == "__main__":
    main()
