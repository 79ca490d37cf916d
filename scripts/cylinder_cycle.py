"""The pneumatic positioning stroke of the paper (its Fig. 15 a, one trial) from
cylinder.fmu with an ideal valve scripted here: AR from rest at the blind end
(supply -> 1, 2 -> exhaust at the nominal 12.6 mm^2, brake released), AL (pressure
centre) from y = 220 mm, brake at standstill. Position, speed and the two chamber
pressures against time, with dry friction (default) and without it (the paper's
idealised eq. 15).

    tests/.venv/bin/python scripts/cylinder_cycle.py [out.png] [--fmu dist/cylinder.fmu]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import fmpy
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
S_NOMINAL = math.pi * 4e-3 ** 2 / 4
Y_AL = 0.220
H = 1e-3


def cycle(fmu: Path, unzipdir: str, friction: bool) -> dict[str, list[float]]:
    md = fmpy.read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="mpl")
    slave.instantiate()
    slave.setBoolean([vr["friction_on"]], [friction])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    names = ["y", "v", "P1", "P2"]
    rows: dict[str, list[float]] = {n: [] for n in ["t", *names]}

    def record(t: float) -> None:
        rows["t"].append(t)
        for n, x in zip(names, slave.getReal([vr[n] for n in names])):
            rows[n].append(x)

    def set_sections(s1: float, e1: float, s2: float, e2: float) -> None:
        slave.setReal([vr[n] for n in ("section_supply_1", "section_1_exhaust", "section_supply_2",
                                       "section_2_exhaust")], [s1, e1, s2, e2])

    t, phase, t_brake = 0.0, "AR", None
    record(t)
    set_sections(S_NOMINAL, 0.0, 0.0, S_NOMINAL)
    slave.setReal([vr["brake_opening"]], [1.0])
    while t < 0.9:
        slave.doStep(t, H)
        t += H
        record(t)
        y, v = rows["y"][-1], rows["v"][-1]
        if phase == "AR" and y >= Y_AL:
            phase = "AL"
            set_sections(S_NOMINAL, 0.0, S_NOMINAL, 0.0)
        elif phase == "AL" and v < 1e-3:
            phase, t_brake = "S", t
            slave.setReal([vr["brake_opening"]], [0.0])
    slave.terminate()
    slave.freeInstance()
    rows["t_brake"] = [t_brake]
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default=str(REPO / "out" / "cylinder_cycle.png"))
    parser.add_argument("--fmu", default=str(REPO / "dist" / "cylinder.fmu"))
    args = parser.parse_args()
    fmu = Path(args.fmu)
    unzipdir = fmpy.extract(str(fmu))
    runs = {"with dry friction": cycle(fmu, unzipdir, True), "without (paper's eq. 15)": cycle(fmu, unzipdir, False)}

    fig, (ax_y, ax_v, ax_p) = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True)
    for (label, r), style in zip(runs.items(), ("-", "--")):
        ax_y.plot(r["t"], [1e3 * y for y in r["y"]], style, color="C0", label=f"{label}: stop {1e3 * r['y'][-1]:.2f} mm")
        ax_v.plot(r["t"], r["v"], style, color="C1", label=label)
        ax_p.plot(r["t"], [p / 1e5 for p in r["P1"]], style, color="C2", label=f"P1, {label}")
        ax_p.plot(r["t"], [p / 1e5 for p in r["P2"]], style, color="C3", label=f"P2, {label}")
        ax_y.axvline(r["t_brake"][0], color="grey", ls=style, lw=0.8)
    ax_y.axhline(1e3 * Y_AL, color="grey", lw=0.6)
    ax_y.axhline(250, color="k", lw=0.6, ls=":")
    ax_y.text(0.01, 252, "target 250 mm", fontsize=8)
    ax_y.text(0.01, 1e3 * Y_AL + 2, "AL from 220 mm", fontsize=8)
    ax_y.set_ylabel("slide position y [mm]")
    ax_v.set_ylabel("speed v [m/s]")
    ax_p.set_ylabel("chamber pressure [bar abs]")
    ax_p.set_xlabel("time [s]  (grey lines: brake command at standstill)")
    for ax in (ax_y, ax_v, ax_p):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle("Cylinder MPL, one pneumatic positioning stroke: AR, AL (pressure centre), S")
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
