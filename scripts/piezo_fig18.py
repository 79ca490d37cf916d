"""Equivalent of the paper's Fig. 18: displacement of the piezoelectric stage
against the control voltage of the amplifier, rising and falling branches.

Drives piezo.fmu with a slow 0 -> 10 -> 0 V triangle on ``u`` (FMPy
simulate_fmu with an input signal), once with the Bouc-Wen and once with the
Prandtl-Ishlinskii hysteresis, and draws x against u.

    tests/.venv/bin/python scripts/piezo_fig18.py [out.png] [--fmu dist/piezo.fmu]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import fmpy
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
HALF = 1.0  # s per ramp: quasi-static for the ~80 Hz stage
STEP = 1e-3  # s
MODELS = {0: "Bouc-Wen", 1: "Prandtl-Ishlinskii"}


def triangle() -> np.ndarray:
    return np.array([(0.0, 0.0, 0.0, 0.0), (HALF, 10.0, 0.0, 0.0), (2 * HALF, 0.0, 0.0, 0.0)],
                    dtype=[("time", np.float64), ("u", np.float64), ("y_base", np.float64), ("a_base", np.float64)])


def sweep(fmu: Path, hysteresis: int) -> tuple[np.ndarray, np.ndarray]:
    """(u held over each step, x at its end) along the triangle."""
    signal = triangle()
    result = fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=2 * HALF, step_size=STEP,
                               output_interval=STEP, start_values={"hysteresis": hysteresis},
                               input=signal, output=["x"])
    # simulate_fmu applies the input at the start of each step: x(t) belongs to u(t - STEP).
    u = np.interp(result["time"] - STEP, signal["time"], signal["u"])
    return u, result["x"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default=str(REPO / "out" / "piezo_fig18.png"))
    parser.add_argument("--fmu", default=str(REPO / "dist" / "piezo.fmu"))
    args = parser.parse_args()

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, (hysteresis, name) in zip(axes, MODELS.items()):
        u, x = sweep(Path(args.fmu), hysteresis)
        top = int(np.argmax(u))
        ax.plot(u[: top + 1], x[: top + 1] * 1e6, color="tab:red", label="voltage increase")
        ax.plot(u[top:], x[top:] * 1e6, color="tab:blue", linestyle="--", label="voltage decrease")
        # widest gap between the branches, as a number on the plot
        grid = np.linspace(0.5, 9.5, 181)
        gap = (np.interp(grid, u[top:][::-1], x[top:][::-1]) - np.interp(grid, u[: top + 1], x[: top + 1]))
        travel = x[top] - x[0]
        i = int(np.argmax(gap))
        lo = np.interp(grid[i], u[: top + 1], x[: top + 1]) * 1e6
        ax.annotate("", xy=(grid[i], lo + gap[i] * 1e6), xytext=(grid[i], lo),
                    arrowprops=dict(arrowstyle="<->", color="0.3"))
        ax.text(grid[i] + 0.25, lo - 40, f"widest gap\n{100 * gap[i] / travel:.1f} % of travel", color="0.3", va="top")
        ax.set_title(f"{name} hysteresis")
        ax.set_xlabel("control voltage u [V] (amplifier input, x100 at the stack)")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0, 10)
        ax.legend(loc="upper left")
    axes[0].set_ylabel("stage displacement x [µm]")
    fig.suptitle("Piezoelectric stage characteristics (cf. Fig. 18): slow 0 → 10 → 0 V triangle")
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
