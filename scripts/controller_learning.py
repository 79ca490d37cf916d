"""The BEC's pneumatic positioning procedure (paper, Fig. 3) and the piezo
correction, from controller.fmu driven by a scripted slide.

The slide (not the cylinder FMU: a kinematic stand-in) accelerates at 8 m/s^2
up to 0.8 m/s in AR and coasts in AL with a constant 10 m/s^2 deceleration, so
its stop grows with the braking start y_f (the longer the AR run, the faster
the slide): the first trial from the origin overshoots, the next ones start
from y_r and the learning (eq. 32 with the lambda adaptation) finds y_f. The
piezo stage adds 70 um/V * (u_a - 5 V). Quantised reading.

The controller samples at T_s = 0.25 ms here, not the FMU's default 1 ms: at
~0.65 m/s one millisecond is 0.65 mm of travel between two possible switch
points, and with this slide's stop growing 1.8 times as fast as y_f the
reachable stops lie 1.2 mm apart, more than the piezo's +-0.35 mm can bridge
(the default run ends Failed after 10 trials at -0.75 / +0.45 mm). A PIC24
samples a quadrature counter at 4 kHz easily.

Usage: controller_learning.py [out.png]   (default out/controller_learning.png)
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import fmpy
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
FMU = REPO / "dist" / "controller.fmu"
H = 0.25e-3  # controller sample period and communication step (see the docstring)
Y_P, Y_R = 0.25, 0.2
PHASES = ("Reference", "AR", "AL", "S", "RR", "Piezo", "Done", "Failed")
COLOURS = ("#dddddd", "#f4a582", "#92c5de", "#bbbbbb", "#b2df8a", "#fdd835", "#66bb6a", "#e57373")


class Slide:
    def __init__(self, a_ar=8.0, v_max=0.8, a_dec=10.0, v_rr=0.4, gain=70e-6, tau=1e-3):
        self.y = self.v = self.x = 0.0
        self.a_ar, self.v_max, self.a_dec, self.v_rr, self.gain, self.tau = a_ar, v_max, a_dec, v_rr, gain, tau

    def step(self, u1, u2, u3, u_a, dt):
        if u3 < 12 or (u1 > 12 and u2 > 12):
            self.v = 0.0
        elif u1 > 12:
            v = min(self.v + self.a_ar * dt, self.v_max)
            self.y += 0.5 * (self.v + v) * dt
            self.v = v
        elif u2 > 12:
            self.v = -self.v_rr
            self.y -= self.v_rr * dt
        else:
            v = max(self.v - self.a_dec * dt, 0.0)
            self.y += 0.5 * (self.v + v) * dt if v > 0 else self.v * self.v / (2 * self.a_dec)
            self.v = v
        target = self.gain * (u_a - 5.0)
        self.x = target + (self.x - target) * math.exp(-dt / self.tau)

    @property
    def load(self):
        return self.y + self.x


def run(fmu_path: Path):
    md = fmpy.read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = tempfile.mkdtemp()
    fmpy.extract(str(fmu_path), unzipdir=unzip)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bec")
    fmu.instantiate()
    fmu.setReal([vr["T_s"]], [H])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    slide = Slide()
    rows, t = [], 0.0
    reals = ["u1", "u2", "u3", "u_a", "y_f", "epsilon", "y_q"]
    for _ in range(round(20.0 / H)):
        fmu.setReal([vr["y"]], [slide.load])
        fmu.doStep(t, H)
        t += H
        r = dict(zip(reals, fmu.getReal([vr[n] for n in reals])))
        r["phase"], r["trial"] = fmu.getInteger([vr["phase"], vr["trial"]])
        r["t"], r["load"] = t, slide.load
        rows.append(r)
        if r["phase"] in (6, 7):
            break
        slide.step(r["u1"], r["u2"], r["u3"], r["u_a"], H)
    fmu.terminate()
    fmu.freeInstance()
    return rows


def shade(ax, rows):
    start = 0
    for i in range(1, len(rows) + 1):
        if i == len(rows) or rows[i]["phase"] != rows[start]["phase"]:
            p = rows[start]["phase"]
            ax.axvspan(rows[start]["t"] - H, rows[i - 1]["t"], color=COLOURS[p], alpha=0.5, lw=0)
            start = i


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "out" / "controller_learning.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = run(FMU)
    t = [r["t"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 7.5), gridspec_kw={"height_ratios": [3, 2]})
    shade(ax1, rows)
    ax1.plot(t, [r["load"] * 1e3 for r in rows], "k", lw=1.2, label="load position y")
    ax1.step(t, [r["y_f"] * 1e3 for r in rows], "C3--", lw=1, where="post", label="braking start $y_{f,k}$")
    ax1.axhline(Y_P * 1e3, color="C0", lw=0.8, ls=":", label="$y_p$ = 250 mm")
    ax1.axhline(Y_R * 1e3, color="C2", lw=0.8, ls=":", label="$y_r$ = 200 mm")
    for i in range(1, len(rows)):
        if rows[i]["phase"] == 3 and rows[i - 1]["phase"] == 2:
            ax1.annotate(f"k={rows[i]['trial']}\n$\\varepsilon$={(Y_P - rows[i]['load']) * 1e3:+.2f} mm",
                         (rows[i]["t"], rows[i]["load"] * 1e3), textcoords="offset points", xytext=(-10, 8),
                         fontsize=7)
    ax1.set_ylim(150, 265)
    ax1.set_ylabel("position [mm]")
    ax1.set_title("BEC: pneumatic positioning procedure (Fig. 3) and piezo correction, $T_s$ = 0.25 ms")
    handles, labels = ax1.get_legend_handles_labels()
    from matplotlib.patches import Patch
    used = sorted({r["phase"] for r in rows})
    handles += [Patch(color=COLOURS[p], alpha=0.5) for p in used]
    labels += [PHASES[p] for p in used]
    ax1.legend(handles, labels, loc="lower right", fontsize=7, ncol=2)

    i0 = next(i for i, r in enumerate(rows) if r["phase"] == 5) - round(0.02 / H)
    tail = rows[i0:]
    shade(ax2, tail)
    ax2.plot([r["t"] for r in tail], [(Y_P - r["load"]) * 1e6 for r in tail], "k", lw=1.2, label="error $y_p - y$")
    ax2.step([r["t"] for r in tail], [(Y_P - r["y_q"]) * 1e6 for r in tail], "C1", lw=0.8, where="post",
             label="error seen by the BEC (0.025 mm counts)")
    ax2.axhspan(-25, 25, color="C2", alpha=0.15, label="$\\pm\\varepsilon_{piezo}$ = 0.025 mm")
    ax2.set_ylabel("error [um]")
    ax2.set_xlabel("time [s]")
    ax3 = ax2.twinx()
    ax3.plot([r["t"] for r in tail], [r["u_a"] for r in tail], "C4", lw=1, label="$u_a$")
    ax3.set_ylabel("$u_a$ [V]", color="C4")
    ax2.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    last = rows[-1]
    print(f"{out}: {PHASES[last['phase']]} after {last['trial']} trials at t = {last['t']:.3f} s, "
          f"gross error {last['epsilon'] * 1e3:.3f} mm, final error {(Y_P - last['load']) * 1e6:.1f} um")


if __name__ == "__main__":
    main()
