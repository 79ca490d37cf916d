"""Per-run overhead of a sweep on Dask against the CLI's path, side by side.

The same spec (the paper system, RUNS runs) three ways, alternating, REPEATS
times each; the medians are compared:
- cli:   `pneutronic sweep SPEC --jobs 2` (the binary given with --cli);
- local: `pneutronic.sweep(spec, jobs=2)`: the CLI's code (the rayon pool)
  in this process;
- dask:  `pneutronic.sweep(spec, client=...)` on a LocalCluster of 2 worker
  processes x 1 thread, started once before the timings (its start-up is
  printed on its own: a cluster is started once for many sweeps).

The overhead per run is (dask - reference) / RUNS * 2 (two runs at a time),
quoted as a fraction of one run's cost on one core (reference * 2 / RUNS).
On a loaded machine the whole-sweep timings are noisy; the fixed costs of
the Dask path are also timed alone (medians of 10, in this process): the
packing of the system (once per sweep) and a worker's unpacking of it
(once per chunk, timed as a chunk of no runs), spread over the runs.

Usage: bench_sweep_dask.py [--cli target/release/pneutronic] [--fmu-dir dist]
                           [--runs 40] [--repeats 3] [--stop-time 1.0]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import pneutronic

SPEC = """\
samples = {runs}
seed = 5
fmu_dir = "{fmu_dir}"

[run]
stop_time = {stop_time}

[[parameter]]
name = "mpl.m_r"
uniform = [1.0, 10.0]

[[parameter]]
name = "bec.y_p"
uniform = [0.25, 0.4]

[[parameter]]
name = "bec.y_f0"
follows = {{ parameter = "bec.y_p", offset = -0.03 }}
"""


def timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", type=Path, help="the pneutronic binary (release); without it, no cli timing")
    ap.add_argument("--fmu-dir", type=Path, default=Path("dist"))
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stop-time", type=float, default=1.0)
    args = ap.parse_args()

    from dask.distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.toml"
        spec.write_text(SPEC.format(runs=args.runs, fmu_dir=args.fmu_dir.resolve(), stop_time=args.stop_time))
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        startup = time.perf_counter() - t0
        ways = {
            "local": lambda: pneutronic.sweep(spec, jobs=2),
            "dask": lambda: pneutronic.sweep(spec, client=client),
        }
        if args.cli:
            ways["cli"] = lambda: subprocess.run(
                [str(args.cli), "sweep", str(spec), "--jobs", "2", "--quiet", "--output-dir", str(Path(tmp) / "cli")],
                check=True,
            )
        # One warm-up of each (the workers import the package, FMUs are unpacked).
        for f in ways.values():
            f()
        times: dict[str, list[float]] = {k: [] for k in ways}
        for _ in range(args.repeats):
            for name, f in ways.items():
                times[name].append(timed(f))
        client.close()
        cluster.close()

        text = spec.read_text()
        pack = [timed(lambda: pneutronic._native.sweep_pack(text, tmp)) for _ in range(10)]
        worker_spec, ssp, _ = pneutronic._native.sweep_pack(text, tmp)
        unpack = [timed(lambda: pneutronic._native.sweep_chunk(worker_spec, ssp, [])) for _ in range(10)]
        chunks = len(pneutronic._sweep._chunks(args.runs, 2 * pneutronic._sweep.CHUNKS_PER_THREAD))

    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{args.runs} runs of {args.stop_time} s, 2 at a time, medians of {args.repeats}")
    print(f"LocalCluster start-up (once): {startup:.2f} s")
    for k, v in times.items():
        print(f"  {k:<6} {med[k]:7.3f} s   ({', '.join(f'{x:.3f}' for x in v)})")
    for ref in [k for k in ("cli", "local") if k in med]:
        per_run = med[ref] * 2 / args.runs
        overhead = (med["dask"] - med[ref]) * 2 / args.runs
        print(f"dask vs {ref}: {overhead * 1e3:+.1f} ms per run, {overhead / per_run:+.1%} of a run ({per_run * 1e3:.0f} ms)")
    p, u = statistics.median(pack), statistics.median(unpack)
    fixed = (p + chunks * u / 2) * 2 / args.runs
    per_run = min(med.values()) * 2 / args.runs
    print(f"fixed costs: pack {p * 1e3:.1f} ms once, unpack {u * 1e3:.1f} ms per chunk ({chunks} chunks): "
          f"{fixed * 1e3:.1f} ms per run, {fixed / per_run:.1%} of the fastest way's run ({per_run * 1e3:.0f} ms)")


if __name__ == "__main__":
    main()
