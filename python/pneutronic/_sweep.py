"""sweep(): the sweep library of ``pneutronic sweep``, on this machine (rayon)
or on a ``dask.distributed`` cluster, one task per chunk of run indices."""

from __future__ import annotations

import json
import math
import os
import tomllib
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import _native
from ._run import default_fmu_dir

#: Tasks per worker thread: a few, so that runs of unequal length even out.
CHUNKS_PER_THREAD = 4


def _read_spec(spec: str | os.PathLike) -> tuple[str, Path]:
    """The spec's TOML text and the folder its relative paths start from.

    A spec of the embedded system that says nowhere where its FMUs are
    (no ``system``, no ``fmu_dir``) gets the ones in the package, so that
    it runs from any folder (the CLI looks in ``dist/``)."""
    if isinstance(spec, os.PathLike) or ("\n" not in spec and spec.endswith(".toml")):
        path = Path(spec)
        text, base = path.read_text(), path.resolve().parent
    else:
        text, base = spec, Path.cwd()
    try:
        keys = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return text, base  # the native reader names what is wrong
    packaged = default_fmu_dir()
    if packaged is not None and "system" not in keys and "fmu_dir" not in keys:
        # A top-level key before the file's first table (JSON's string
        # escapes are TOML's).
        text = f"fmu_dir = {json.dumps(str(packaged))}\n{text}"
    return text, base


def _run_chunk(worker_spec: str, ssp: bytes, indices: Sequence[int]) -> list[tuple]:
    """One Dask task: run these indices of the packed sweep on this worker."""
    return _native.sweep_chunk(worker_spec, ssp, list(indices))


def _chunks(samples: int, parts: int) -> list[list[int]]:
    size = max(1, math.ceil(samples / max(1, parts)))
    return [list(range(a, min(a + size, samples))) for a in range(0, samples, size)]


def _run_on_dask(client: Any, text: str, base: Path, chunk_size: int | None) -> list[tuple]:
    worker_spec, ssp, samples = _native.sweep_pack(text, str(base))
    if chunk_size is None:
        threads = sum(client.nthreads().values()) or 1
        chunks = _chunks(samples, threads * CHUNKS_PER_THREAD)
    else:
        chunks = [list(range(a, min(a + chunk_size, samples))) for a in range(0, samples, chunk_size)]
    # The packed system travels to each worker once, not with every task.
    packed = client.scatter(ssp, broadcast=True)
    futures = [client.submit(_run_chunk, worker_spec, packed, c, pure=False) for c in chunks]
    rows = [row for part in client.gather(futures) for row in part]
    rows.sort(key=lambda r: r[0])
    return rows


def sweep(
    spec: str | os.PathLike,
    client: Any = None,
    jobs: int | None = None,
    output_dir: str | os.PathLike | None = None,
    chunk_size: int | None = None,
) -> dict[str, np.ndarray]:
    """Run a sweep spec (a path to its TOML file, or the TOML text). A spec of
    the embedded paper system without ``fmu_dir`` runs the package's FMUs.

    Without ``client``: on ``jobs`` threads of this machine (default: every
    core), the code of ``pneutronic sweep``. With a ``dask.distributed``
    ``Client``: the system and its FMUs are packed as one ``.ssp`` sent to
    the workers (which need only this package), one task per chunk of run
    indices (``chunk_size`` runs each; default: a few chunks per worker
    thread). Either way every run is computed from its index alone, so the
    table is the same bit for bit.

    Returns the table as columns: ``index`` (int64), ``status`` (str:
    done / failed / error), ``reason`` (str or None), ``time_reached``, each
    varied parameter and each figure (float64, NaN where a run gave none).
    With ``output_dir``: also writes sweep.csv, sweep.parquet and sweep.json
    there, as ``pneutronic sweep`` does.
    """
    text, base = _read_spec(spec)
    if client is None:
        rows = _native.sweep_local(text, str(base), 0 if jobs is None else int(jobs))
    else:
        if jobs is not None:
            raise ValueError("jobs is for a sweep on this machine; a Dask cluster has its own workers")
        rows = _run_on_dask(client, text, base, chunk_size)
    if output_dir is not None:
        _native.sweep_write(text, str(base), rows, os.fspath(output_dir))
    parameters, figures = _native.sweep_columns(text, str(base))
    return _table(rows, parameters, figures)


def _table(rows: list[tuple], parameters: list[str], figures: list[str]) -> dict[str, np.ndarray]:
    nan = float("nan")
    table: dict[str, np.ndarray] = {
        "index": np.array([r[0] for r in rows], dtype=np.int64),
        "status": np.array([r[1] for r in rows], dtype=str),
        "reason": np.array([r[2] for r in rows], dtype=object),
        "time_reached": np.array([nan if r[3] is None else r[3] for r in rows], dtype=np.float64),
    }
    for k, name in enumerate(parameters):
        table[name] = np.array([r[4][k][1] for r in rows], dtype=np.float64)
    for k, name in enumerate(figures):
        table[name] = np.array([nan if r[5][k][1] is None else r[5][k][1] for r in rows], dtype=np.float64)
    return table
