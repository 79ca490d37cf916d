"""FMPy's FMU2Slave on a chain of `n` gain FMUs: the same calls per communication
step as the Rust master (setReal u, doStep, getReal y per instance, Gauss-Seidel).
Prints the best of 3 runs in microseconds per doStep. Usage: fmpy_loop.py GAIN_FMU N STEPS"""

import sys
import tempfile
import time

import fmpy
from fmpy.fmi2 import FMU2Slave


def main() -> None:
    path, n, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    md = fmpy.read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with tempfile.TemporaryDirectory() as d:
        unzipdir = fmpy.extract(path, unzipdir=d)
        slaves = []
        for i in range(n):
            s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"g{i}")
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            slaves.append(s)
        u, y, h = [vr["u"]], [vr["y"]], 1e-3
        best = float("inf")
        k = 0
        for _ in range(3):
            value = [0.0]
            start = time.perf_counter()
            for _ in range(steps):
                t = k * h
                for s in slaves:
                    s.setReal(u, value)
                    s.doStep(t, h)
                    value = s.getReal(y)
                k += 1
            best = min(best, (time.perf_counter() - start) / (steps * n) * 1e6)
        for s in slaves:
            s.terminate()
            s.freeInstance()
    print(f"{best:.4f}")


if __name__ == "__main__":
    main()
