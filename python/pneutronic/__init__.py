"""pneutronic from Python: co-simulation of FMI 2.0 FMUs, the paper's
pneumatic-piezo positioning system by default.

- :func:`simulate` runs a system the way ``pneutronic run`` does and returns
  the results as a NumPy structured array (FMPy's layout) and the summary.
- :func:`inspect` describes an FMU (what ``pneutronic inspect`` prints).
- :func:`sweep` runs a parameter sweep: with rayon on this machine, or on a
  ``dask.distributed`` cluster.

The runs are in Rust (``pneutronic._native``) and release the GIL.
Errors of the master are :class:`Error` (a ``RuntimeError``).
"""

from __future__ import annotations

from ._native import Error
from ._run import inspect, simulate
from ._sweep import sweep

# Shown as pneutronic.Error in tracebacks, where users catch it.
Error.__module__ = "pneutronic"

__all__ = ["Error", "inspect", "simulate", "sweep"]
