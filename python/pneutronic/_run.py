"""simulate() and inspect(): argument checks and NumPy arrays around the native run."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import _native

#: The paper system's FMUs shipped inside the wheel (absent in a source tree).
PACKAGED_FMUS = Path(__file__).resolve().parent / "fmus"


def default_fmu_dir() -> Path | None:
    """Where the embedded system's FMUs are found unless told: the packaged ones."""
    return PACKAGED_FMUS if (PACKAGED_FMUS / "controller.fmu").is_file() else None


def _value_text(name: str, value: Any) -> str:
    """A parameter value as ``--set`` takes it (floats in their shortest exact form)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str):
        return value
    raise TypeError(f"parameter {name}: {value!r} is not a number, a bool or a str")


def _path(p: str | os.PathLike | None) -> str | None:
    return None if p is None else os.fspath(p)


def simulate(
    system: str | os.PathLike | None = None,
    stop_time: float | None = None,
    step: float | None = None,
    parameters: Mapping[str, Any] | None = None,
    algorithm: str | None = None,
    record: Sequence[str] = (),
    scenario: str | None = None,
    fmu_dir: str | os.PathLike | None = None,
    output_dir: str | os.PathLike | None = None,
) -> tuple[np.ndarray, dict]:
    """Run a system as ``pneutronic run`` does; return ``(results, summary)``.

    ``system``: an ``.ssd``, ``.ssp`` or ``.fmu``; ``None``: the embedded
    positioning system (scenario ``paper-experiment`` unless ``scenario``
    says otherwise), its FMUs from ``fmu_dir`` or the ones in the package.
    ``parameters``: ``{"instance.variable": value}`` set before
    initialization (``--set``). ``record``: the variables to record
    (default: every output). ``output_dir``: also write results.csv,
    summary.json (and the paper's figures and report) there.

    ``results`` is a structured array: ``time`` and one field per recorded
    ``instance.variable`` (float64 for Reals, int32 for Integers and
    Enumerations, bool for Booleans), the rows of results.csv. ``summary``
    is what summary.json holds.

    Raises :class:`pneutronic.Error` with the master's message; for a run
    that stopped on an error, the exception's ``results`` and ``summary``
    hold the rows before it and the summary.
    """
    if isinstance(record, str):
        record = [record]
    sets = [(str(k), _value_text(k, v)) for k, v in (parameters or {}).items()]
    if fmu_dir is None and system is None:
        fmu_dir = default_fmu_dir()
    time, columns, summary, error = _native.simulate(
        _path(system),
        None if stop_time is None else float(stop_time),
        None if step is None else float(step),
        sets,
        algorithm,
        [str(r) for r in record],
        scenario,
        _path(fmu_dir),
        _path(output_dir),
    )
    results, summary = _structured(time, columns), json.loads(summary)
    if error is not None:
        e = _native.Error(error)
        # The rows before the error and the summary, as `pneutronic run`
        # keeps them in results.csv and summary.json.
        e.results, e.summary = results, summary
        raise e
    return results, summary


def _structured(time: bytes, columns: list[tuple[str, str, Any]]) -> np.ndarray:
    """FMPy's layout: one record per row, ``time`` first."""
    arrays = [("time", np.frombuffer(time, dtype=np.float64))]
    for name, kind, data in columns:
        if kind == "str":
            arrays.append((name, np.array(data, dtype=object)))
        else:
            arrays.append((name, np.frombuffer(data, dtype=np.dtype(kind))))
    rows = len(arrays[0][1])
    out = np.empty(rows, dtype=[(name, a.dtype) for name, a in arrays])
    for name, a in arrays:
        out[name] = a
    return out


def inspect(fmu_path: str | os.PathLike) -> dict:
    """An FMU's description, capabilities and variables (``pneutronic inspect`` as data)."""
    return json.loads(_native.inspect(os.fspath(fmu_path)))
