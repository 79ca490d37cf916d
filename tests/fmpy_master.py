"""An independent co-simulation master on FMPy's ``FMU2Slave``.

It exists to check the Rust master (``pneutronic run``): written from the FMI
2.0 standard (co-simulation, chapter 4) and SSP 1.0, not from the Rust code,
it reads the same ``.ssd``, runs the same fixed-step algorithm and writes the
same CSV layout (``time``, then ``instance.variable`` for every output), so
the two results can be compared number for number.

What a run does (FMI 2.0, 4.2.4 state machine):

1. one ``FMU2Slave`` per component (``fmi2Instantiate`` with the GUID of the
   model description), ``fmi2SetupExperiment(tolerance, start, stop)``;
2. the parameter values of the SSP bindings and of ``--set`` (in that order),
   set before ``fmi2EnterInitializationMode``;
3. in initialization mode: read every connected output, then repeatedly set
   the connected inputs and read the outputs, instance by instance in the
   stepping order, until no value changes; ``fmi2ExitInitializationMode``;
   read the outputs again; record the row at the start time;
4. step ``n`` goes from ``t_n = t0 + n*h`` to ``t_(n+1)`` (never accumulated);
   an instance with step multiple ``m`` steps only when ``n % m == 0``, by
   ``m*h``, and its outputs are passed on (and recorded) at the point where
   that step ends.  Gauss-Seidel: instance by instance, set its inputs from the
   newest outputs, doStep, read its outputs.  Jacobi: all inputs from the
   outputs at ``t_n``, then all doSteps, then all outputs read.
   Interpolating Gauss-Seidel: as Gauss-Seidel with input derivatives
   (``Slopes``), a step split where a source's derivatives say its output
   bends inside it (``Slopes.step_gauss_seidel``); the first instance of the order may end its step early at an
   event when it can be set back (``early_end_step``), and the others then
   step to that instant, the rest of the step a second sweep from there.
5. The stepping order (Gauss-Seidel): an instance goes after the instances
   that feed it; where a cycle leaves no such instance, the first (in
   declaration order) whose inputs from the remaining instances have no
   direct feedthrough (``ModelStructure/Outputs``: ``dependencies`` absent
   means all inputs, ``""`` none) goes first; but before it, a component the
   system marks as sampled (``samplePeriod`` in its annotation): it samples its
   inputs at the step's start, which it sees only when nothing it reads from
   has stepped past it.
6. Jacobi with feedthrough: after the outputs are read, every instance with a
   feedthrough input gets its inputs again and its outputs are read again,
   in the stepping order, repeated until no value changes (an instance
   visited early may read an output that a later visit renews).

Usage: ``python fmpy_master.py SYSTEM.ssd --output results.csv [--stop-time T]
[--step H] [--algorithm gauss-seidel|jacobi|jacobi-feedthrough|gauss-seidel-interpolating] [--set inst.var=value]...
[--step-multiple inst=N]... [--tolerance TOL]``
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2Discard, fmi2False, fmi2LastSuccessfulTime,
                       fmi2Terminated)

ANNOTATION = "org.pneutronic.master"


def local(tag: str) -> str:
    """An element name without its namespace."""
    return tag.rsplit("}", 1)[-1]


def children(element: ET.Element, name: str) -> list[ET.Element]:
    return [c for c in element if local(c.tag) == name]


def child(element: ET.Element, name: str) -> ET.Element | None:
    found = children(element, name)
    return found[0] if found else None


# ---------------------------------------------------------------------------
# SSP 1.0 reading
# ---------------------------------------------------------------------------

@dataclass
class Component:
    name: str
    source: Path
    parameters: list[tuple[str, str, str]] = field(default_factory=list)  # (name, type, value)
    step_multiple: int = 1
    tolerance: float | None = None  # the system's choice, over the FMU's DefaultExperiment
    sampled: bool = False  # the system declares a sample period for it


@dataclass
class System:
    components: list[Component]
    connections: list[tuple[str, str, str, str]]  # start element, connector, end element, connector
    parameters: list[tuple[str, str, str]]  # system level: ("inst.var", type, value)
    start: float | None = None
    stop: float | None = None
    step: float | None = None
    algorithm: str | None = None


def parameter_set(root: ET.Element, prefix: str | None) -> list[tuple[str, str, str]]:
    """(name, type, value) of an ssv:ParameterSet."""
    out = []
    params = child(root, "Parameters")
    for p in children(params, "Parameter") if params is not None else []:
        name = p.get("name")
        if prefix and name.startswith(prefix):
            name = name[len(prefix):]
        for typed in p:
            kind = local(typed.tag)
            if kind in ("Real", "Integer", "Boolean", "String", "Enumeration"):
                out.append((name, kind, typed.get("value")))
    return out


def bindings(element: ET.Element, base: Path) -> list[tuple[str, str, str]]:
    out = []
    pbs = child(element, "ParameterBindings")
    for b in children(pbs, "ParameterBinding") if pbs is not None else []:
        values = child(b, "ParameterValues")
        if values is not None:
            root = child(values, "ParameterSet")
        else:
            root = ET.parse(base / b.get("source")).getroot()
        out += parameter_set(root, b.get("prefix"))
    return out


def our_annotation(element: ET.Element | None, name: str) -> ET.Element | None:
    if element is None:
        return None
    annotations = child(element, "Annotations")
    for a in children(annotations, "Annotation") if annotations is not None else []:
        if a.get("type") == ANNOTATION:
            return child(a, name)
    return None


def read_ssd(path: Path, base: Path | None = None) -> System:
    base = path.parent if base is None else base
    root = ET.parse(path).getroot()
    system = child(root, "System")
    components = []
    for c in children(child(system, "Elements"), "Component"):
        settings = our_annotation(c, "Component")
        components.append(Component(
            name=c.get("name"), source=base / c.get("source"), parameters=bindings(c, base),
            step_multiple=int(settings.get("stepMultiple", "1")) if settings is not None else 1,
            tolerance=float(settings.get("tolerance")) if settings is not None and settings.get("tolerance") else None,
            sampled=settings is not None and settings.get("samplePeriod") is not None))
    connections = []
    conns = child(system, "Connections")
    for k in children(conns, "Connection") if conns is not None else []:
        connections.append((k.get("startElement"), k.get("startConnector"), k.get("endElement"), k.get("endConnector")))
    s = System(components, connections, bindings(system, base))
    de = child(root, "DefaultExperiment")
    if de is not None:
        s.start = float(de.get("startTime")) if de.get("startTime") else None
        s.stop = float(de.get("stopTime")) if de.get("stopTime") else None
        master = our_annotation(de, "Master")
        if master is not None:
            s.step = float(master.get("stepSize")) if master.get("stepSize") else None
            s.algorithm = master.get("algorithm")
    return s


# ---------------------------------------------------------------------------
# The master
# ---------------------------------------------------------------------------

def convert(kind: str, text: str):
    if kind == "Real":
        return float(text)
    if kind in ("Integer", "Enumeration"):
        return int(text)
    if kind == "Boolean":
        return text.strip() in ("true", "1")
    return text


class Node:
    """One instance: an FMU2Slave and its model description."""

    def __init__(self, component: Component, unzipdir: str, md) -> None:
        self.name = component.name
        self.md = md
        self.multiple = component.step_multiple
        self.tolerance = component.tolerance
        self.sampled = component.sampled
        self.vars = {v.name: v for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=component.name)

    def get(self, v):
        getter = {"Real": self.slave.getReal, "Integer": self.slave.getInteger, "Enumeration": self.slave.getInteger,
                  "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type]
        return getter([v.valueReference])[0]

    def set(self, v, value) -> None:
        setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger, "Enumeration": self.slave.setInteger,
                  "Boolean": self.slave.setBoolean, "String": self.slave.setString}[v.type]
        setter([v.valueReference], [value])

    def feedthrough_inputs(self) -> set[str]:
        """Inputs some output depends on directly (ModelStructure/Outputs)."""
        inputs = {v.name for v in self.md.modelVariables if v.causality == "input"}
        found: set[str] = set()
        for unknown in self.md.outputs:
            if unknown.dependencies is None:
                found |= inputs  # absent: all inputs
            else:
                found |= {d.name for d in unknown.dependencies if d.causality == "input"}
        return found


def stepping_order(nodes: list[Node], links) -> list[int]:
    n = len(nodes)
    placed = [False] * n
    order: list[int] = []
    feed = [node.feedthrough_inputs() for node in nodes]

    def blocked(i: int, strict_only: bool) -> bool:
        for (a, _, b, inp) in links:
            if b == i and a != i and not placed[a] and (not strict_only or inp in feed[b]):
                return True
        return False

    while len(order) < n:
        free = [i for i in range(n) if not placed[i] and not blocked(i, False)]
        if not free:
            free = [i for i in range(n) if not placed[i] and nodes[i].sampled]
        if not free:
            free = [i for i in range(n) if not placed[i] and not blocked(i, True)]
        if not free:
            free = [i for i in range(n) if not placed[i]]
        placed[free[0]] = True
        order.append(free[0])
    return order


class Slopes:
    """First-order input derivatives (fmi2SetRealInputDerivatives) for the
    interpolating Gauss-Seidel, from the FMI 2.0 standard: a continuous Real
    input of an FMU with canInterpolateInputs follows u(t) + s*du over the
    step. du is the chord to u(t+h) when the source has already stepped in
    this step, else the source's fmi2GetRealOutputDerivatives at t when its
    maxOutputDerivativeOrder >= 1, else the slope of its last two points (none
    at the first step). Only between instances of step multiple 1."""

    def __init__(self, nodes, links, order, values, write_inputs) -> None:
        self.nodes, self.values, self.plain = nodes, values, write_inputs
        self.position = {i: p for p, i in enumerate(order)}
        self.start: dict = {}
        self.previous: dict = {}
        self.previous_step = None
        self.slope: dict = {}
        self.end: dict = {}
        # Second output derivatives at the step's start and end, of the
        # sources with maxOutputDerivativeOrder >= 2.
        self.curvature: dict = {}
        self.end_curvature: dict = {}
        # ... and third ones, of the sources with maxOutputDerivativeOrder >= 3.
        self.jerk: dict = {}
        self.end_jerk: dict = {}
        self.interpolated = []
        for (a, ac, b, bc) in links:
            src, dst = nodes[a].vars[ac], nodes[b].vars[bc]
            if (src.type == "Real" and src.variability == "continuous"
                    and nodes[b].md.coSimulation.canInterpolateInputs
                    and nodes[a].multiple == 1 and nodes[b].multiple == 1):
                self.interpolated.append((a, ac, b, dst))

    def begin(self, h: float) -> None:
        self.previous, self.start = self.start, dict(self.values)
        self.slope = {}
        for (a, ac, _, _) in self.interpolated:
            node = self.nodes[a]
            if (node.md.coSimulation.maxOutputDerivativeOrder or 0) >= 1:
                vr = node.vars[ac].valueReference
                self.slope[(a, ac)] = node.slave.getRealOutputDerivatives([vr], [1])[0]
                if self.curved(a):
                    self.curvature[(a, ac)] = node.slave.getRealOutputDerivatives([vr], [2])[0]
                if self.jerked(a):
                    self.jerk[(a, ac)] = node.slave.getRealOutputDerivatives([vr], [3])[0]
            elif self.previous_step is not None:
                self.slope[(a, ac)] = (self.start[(a, ac)] - self.previous[(a, ac)]) / self.previous_step
            else:
                self.slope[(a, ac)] = 0.0
        self.previous_step = h

    def derived(self, a: int) -> bool:
        return (self.nodes[a].md.coSimulation.maxOutputDerivativeOrder or 0) >= 1

    def curved(self, a: int) -> bool:
        return (self.nodes[a].md.coSimulation.maxOutputDerivativeOrder or 0) >= 2

    def jerked(self, a: int) -> bool:
        return (self.nodes[a].md.coSimulation.maxOutputDerivativeOrder or 0) >= 3

    def read_source_end(self, i: int) -> None:
        """After instance i stepped: its output derivatives at the step's end,
        for the bends of its outputs into the instances after it."""
        for (a, ac, _, _) in self.interpolated:
            if a == i and self.derived(a):
                vr = self.nodes[a].vars[ac].valueReference
                self.end[(a, ac)] = self.nodes[a].slave.getRealOutputDerivatives([vr], [1])[0]
                if self.curved(a):
                    self.end_curvature[(a, ac)] = self.nodes[a].slave.getRealOutputDerivatives([vr], [2])[0]
                if self.jerked(a):
                    self.end_jerk[(a, ac)] = self.nodes[a].slave.getRealOutputDerivatives([vr], [3])[0]

    def step_gauss_seidel(self, i: int, t: float, h: float) -> None:
        """Step instance i from t by h in a Gauss-Seidel sweep. An input from a
        source that has stepped and gives output derivatives follows, where
        they say the signal bends inside the step (bend), the Taylor
        polynomial of each end (to second order where the source gives it)
        on its side of the instant where the two meet (curved_bend), the
        step then taken in pieces there; elsewhere the quadratic through both
        values whose slope goes from d0 to d1 (smooth). An input from a source
        without derivatives follows the chord, one from a source later in the
        order its extrapolated slope; any other input as write_inputs sets
        it."""
        slave = self.nodes[i].slave
        mine = [x for x in self.interpolated if x[2] == i]
        bends = []
        for (a, ac, _, _) in mine:
            k = None
            key = (a, ac)
            if self.position[a] < self.position[i] and self.derived(a):
                u0, u1, d0, d1 = self.start[key], self.values[key], self.slope[key], self.end[key]
                k = bend(u0, u1, d0, d1, h)
                if k is not None and self.curved(a):
                    c0, c1 = self.curvature[key], self.end_curvature[key]
                    k = curved_bend(u0, u1, d0, d1, c0, c1, h, k)
                    if self.jerked(a):
                        k = cubic_bend(u0, u1, d0, d1, c0, c1, self.jerk[key], self.end_jerk[key], h, k)
                elif k is None and self.curved(a) and not (min(d0, d1) <= (u1 - u0) / h <= max(d0, d1)):
                    # The tangents miss a bend the signal curves into: the
                    # Taylor polynomials of the two ends may still meet.
                    c0, c1 = self.curvature[key], self.end_curvature[key]
                    j0, j1 = (self.jerk[key], self.end_jerk[key]) if self.jerked(a) else (0.0, 0.0)
                    k = taylor_bend(u0, u1, d0, d1, c0, c1, j0, j1, h)
            bends.append(k)
        found = sorted(k for k in bends if k is not None)
        cuts = []
        for k in found:
            if not cuts or k - cuts[-1] > 1e-9 * h:
                cuts.append(k)
        cuts.append(h)
        a0 = 0.0
        for n, b in enumerate(cuts):
            self.plain(i)
            for (a, ac, _, dst), k in zip(mine, bends):
                key = (a, ac)
                u0, u1 = self.start[key], self.values[key]
                lo, hi = min(u0, u1), max(u0, u1)
                c2 = 0.0
                if k is not None:
                    d0, d1 = self.slope[key], self.end[key]
                    c0, c1 = (self.curvature[key], self.end_curvature[key]) if self.curved(a) else (0.0, 0.0)
                    j0, j1 = (self.jerk[key], self.end_jerk[key]) if self.jerked(a) else (0.0, 0.0)
                    # Each end's cubic Taylor polynomial on its side of the
                    # cut; the receiver takes quadratics: on each piece the
                    # one with the cubic's value and slope at the piece's end
                    # nearer the cubic's step end and the cubic's integral
                    # over the piece (curvature + jerk * length / 4).
                    n_len = b - a0
                    if b <= k:
                        value = u0 + d0 * a0 + 0.5 * c0 * a0 * a0 + j0 * a0 * a0 * a0 / 6.0
                        du = d0 + c0 * a0 + 0.5 * j0 * a0 * a0
                        c2 = (c0 + j0 * a0) + 0.25 * j0 * n_len
                    else:
                        r = h - b
                        pv = u1 - d1 * r + 0.5 * c1 * r * r - j1 * r * r * r / 6.0
                        ps = d1 - c1 * r + 0.5 * j1 * r * r
                        c2 = (c1 - j1 * r) + 0.25 * (-j1) * n_len
                        value, du = pv - ps * n_len + 0.5 * c2 * n_len * n_len, ps - c2 * n_len
                    value = min(max(value, lo), hi)
                elif (self.position[a] < self.position[i] and self.derived(a)
                      and min(self.slope[key], self.end[key]) <= (u1 - u0) / h <= max(self.slope[key], self.end[key])):
                    # The values agree with the derivatives (the chord's slope
                    # between them, as a smooth signal's; not across a jump).
                    c2 = (self.end[key] - self.slope[key]) / h
                    du0 = (u1 - u0) / h - 0.5 * c2 * h
                    value, du = u0 + du0 * a0 + 0.5 * c2 * a0 * a0, du0 + c2 * a0
                elif self.position[a] < self.position[i]:
                    du = (u1 - u0) / h
                    value = min(max(u0 + du * a0, lo), hi)
                else:
                    du = self.slope[key]
                    value = u0 + du * a0
                slave.setReal([dst.valueReference], [value])
                slave.setRealInputDerivatives([dst.valueReference], [1], [du])
                if c2 != 0.0:
                    slave.setRealInputDerivatives([dst.valueReference], [2], [c2])
            frm = t + a0
            to = t + h if n + 1 == len(cuts) else t + b
            slave.doStep(currentCommunicationPoint=frm, communicationStepSize=to - frm)
            a0 = b

    def write_inputs(self, i: int, h: float) -> None:
        self.plain(i)
        for (a, ac, b, dst) in self.interpolated:
            if b != i:
                continue
            if self.position[a] < self.position[i]:
                du = (self.values[(a, ac)] - self.start[(a, ac)]) / h
            else:
                du = self.slope[(a, ac)]
            self.nodes[b].slave.setReal([dst.valueReference], [self.start[(a, ac)]])
            self.nodes[b].slave.setRealInputDerivatives([dst.valueReference], [1], [du])


def bend(u0: float, u1: float, d0: float, d1: float, h: float):
    """Where a signal known at both ends of a step of h (values u0, u1,
    derivatives d0, d1) bends inside it: the instant from the step's start
    where the tangents at the two ends meet, if it turns by more than it moves
    on average, the chord's slope lies strictly between the derivatives and
    they do not change sign; else None."""
    m = (u1 - u0) / h
    between = (d0 < m < d1) or (d1 < m < d0)
    if not between or d0 * d1 < 0.0 or abs(d1 - d0) <= abs(m):
        return None
    s = (u1 - u0 - d1 * h) / (d0 - d1)
    return s if 1e-9 * h < s < h * (1.0 - 1e-9) else None


def taylor_gap(u0, u1, d0, d1, c0, c1, j0, j1, h: float, s: float) -> float:
    """The end's cubic Taylor polynomial less the start's at s from the
    step's start: where it is zero the two meet."""
    r = h - s
    return (u1 - d1 * r + 0.5 * c1 * r * r - j1 * r * r * r / 6.0) - (u0 + d0 * s + 0.5 * c0 * s * s + j0 * s * s * s / 6.0)


def taylor_bend(u0, u1, d0, d1, c0, c1, j0, j1, h: float):
    """Where the cubic Taylor polynomials of the two ends cross when the
    chord's slope is outside the two derivatives (a section that accelerates
    into its full stop): None if the derivatives change sign or the end
    polynomial and the start polynomial pass on the same side of the other
    end's value (a jump); else bisection on their difference to 1e-12 h
    (one of the crossings, as the master's taylor_bend)."""
    if d0 * d1 < 0.0:
        return None

    def gap(s):
        return taylor_gap(u0, u1, d0, d1, c0, c1, j0, j1, h, s)

    g0, gh = gap(0.0), gap(h)
    if not g0 * gh < 0.0:
        return None
    lo, hi = 0.0, h
    while hi - lo > 1e-12 * h:
        mid = 0.5 * (lo + hi)
        if gap(mid) * g0 > 0.0:
            lo = mid
        else:
            hi = mid
    s = 0.5 * (lo + hi)
    return s if 1e-9 * h < s < h * (1.0 - 1e-9) else None


def curved_bend(u0: float, u1: float, d0: float, d1: float, c0: float, c1: float, h: float, k: float) -> float:
    """Where the quadratic Taylor polynomials of the two ends of a step of h
    meet: the root in the step of their difference, a quadratic in the
    instant s from the step's start, nearest the tangents' meeting point k;
    the vertex where the two only touch or miss each other; k where no
    candidate lies inside the step."""
    qa = 0.5 * (c1 - c0)
    qb = d1 - c1 * h - d0
    qc = u1 - d1 * h + 0.5 * c1 * h * h - u0
    if abs(qa) * h <= 1e-12 * abs(qb):
        roots = [-qc / qb]
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc <= 0.0:
            roots = [-qb / (2.0 * qa)]
        else:
            q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
            roots = [q / qa, qc / q]
    inside = [r for r in roots if math.isfinite(r) and 1e-9 * h < r < h * (1.0 - 1e-9)]
    return min(inside, key=lambda r: abs(r - k)) if inside else k


def cubic_bend(u0, u1, d0, d1, c0, c1, j0, j1, h: float, q: float) -> float:
    """Where the cubic Taylor polynomials of the two ends meet: Newton from the
    quadratics' meeting point q, q itself if it leaves the step or does not
    settle in 20 iterations."""
    def gap(s):
        return taylor_gap(u0, u1, d0, d1, c0, c1, j0, j1, h, s)

    def rate(s):
        r = h - s
        return (d1 - c1 * r + 0.5 * j1 * r * r) - (d0 + c0 * s + 0.5 * j0 * s * s)

    s = q
    for _ in range(20):
        d = rate(s)
        if d == 0.0 or not math.isfinite(d):
            return q
        nxt = s - gap(s) / d
        if not (1e-9 * h < nxt < h * (1.0 - 1e-9)):
            return q
        if abs(nxt - s) <= 1e-12 * h:
            return nxt
        s = nxt
    return q


def early_end_step(node: Node, slopes: Slopes, i: int, s: float, end: float) -> float:
    """Step the instance stepped first from s towards end with its state
    taken at s (noSetFMUStatePriorToCurrentPoint = fmi2False), so that it may
    end the step early at an event inside it (FMI 2.0, 4.2.3: fmi2Discard, not
    terminated, fmi2LastSuccessfulTime the instant). It is then in stepFailed:
    set back to s and stepped to the instant exactly. Returns where its step
    ended; the others step to there."""
    slave = node.slave
    slopes.write_inputs(i, end - s)
    state = slave.getFMUstate()
    reached = end
    try:
        slave.doStep(currentCommunicationPoint=s, communicationStepSize=end - s,
                     noSetFMUStatePriorToCurrentPoint=fmi2False)
    except FMICallException as e:
        if e.status != fmi2Discard or slave.getBooleanStatus(fmi2Terminated):
            raise
        reached = slave.getRealStatus(fmi2LastSuccessfulTime)
        if not s < reached < end:
            raise
        slave.setFMUstate(state)
    finally:
        slave.freeFMUstate(state)
    if reached < end:
        slopes.previous_step = reached - s
        slopes.write_inputs(i, reached - s)
        slave.doStep(currentCommunicationPoint=s, communicationStepSize=reached - s)
    return reached


def run(ssd: Path, output: Path, stop_time=None, step=None, algorithm=None, sets=(), step_multiples=(),
        tolerance=None, start_time=None) -> int:
    system = read_ssd(ssd)
    for name, m in step_multiples:
        next(c for c in system.components if c.name == name).step_multiple = int(m)
    start = start_time if start_time is not None else (system.start if system.start is not None else 0.0)
    stop = stop_time if stop_time is not None else system.stop
    h = step if step is not None else system.step
    algorithm = algorithm or system.algorithm or "gauss-seidel"
    assert stop is not None and h is not None, "stop time and step are needed"
    steps = round((stop - start) / h)

    tmp = tempfile.mkdtemp(prefix="fmpy-master-")
    unzipped: dict[Path, tuple[str, object]] = {}
    nodes: list[Node] = []
    try:
        for c in system.components:
            if c.source not in unzipped:
                d = fmpy.extract(str(c.source), unzipdir=os.path.join(tmp, str(len(unzipped))))
                unzipped[c.source] = (d, fmpy.read_model_description(str(c.source)))
            d, md = unzipped[c.source]
            nodes.append(Node(c, d, md))
        index = {node.name: i for i, node in enumerate(nodes)}
        links = [(index[a], ac, index[b], bc) for (a, ac, b, bc) in system.connections]
        order = stepping_order(nodes, links)
        # Connected outputs: value store keyed by (instance, output name).
        sources = sorted({(a, ac) for (a, ac, _, _) in links})
        values: dict[tuple[int, str], object] = {}

        def read_outputs(i: int) -> None:
            for (a, ac) in sources:
                if a == i:
                    values[(a, ac)] = nodes[a].get(nodes[a].vars[ac])

        def write_inputs(i: int) -> None:
            for (a, ac, b, bc) in links:
                if b == i:
                    nodes[b].set(nodes[b].vars[bc], values[(a, ac)])

        for node in nodes:
            node.slave.instantiate()
            # The user's tolerance, else the system's for this component,
            # else none (the FMU's own DefaultExperiment).
            own = tolerance if tolerance is not None else node.tolerance
            node.slave.setupExperiment(tolerance=own, startTime=start, stopTime=stop)
        settings = [(full, kind, value) for (full, kind, value) in system.parameters]
        settings += [(f"{c.name}.{name}", kind, value) for c in system.components for (name, kind, value) in c.parameters]
        settings += [(full, None, value) for (full, value) in sets]
        for full, kind, value in settings:
            inst, var = full.split(".", 1)
            node = nodes[index[inst]]
            v = node.vars[var]
            node.set(v, convert(v.type, value))
        for node in nodes:
            node.slave.enterInitializationMode()
        for i in order:
            read_outputs(i)
        for _ in range(len(nodes) + 2):
            before = dict(values)
            for i in order:
                write_inputs(i)
                read_outputs(i)
            if values == before:
                break
        else:
            raise RuntimeError("initialization did not settle")
        for node in nodes:
            node.slave.exitInitializationMode()
        for i in order:
            read_outputs(i)

        feeds = [any(b == i and bc in nodes[i].feedthrough_inputs() for (_, _, b, bc) in links)
                 for i in range(len(nodes))]
        slopes = Slopes(nodes, links, order, values, write_inputs)
        # The instance stepped first may end a step early at an event when
        # it can be set back and every instance can take a step of any size
        # (see early_end_step).
        cs = [node.md.coSimulation for node in nodes]
        leader = order[0] if (cs[order[0]].canGetAndSetFMUstate
                              and all(c.canHandleVariableCommunicationStepSize for c in cs)
                              and all(node.multiple == 1 for node in nodes)) else None

        columns = [(i, v) for i, node in enumerate(nodes) for v in node.md.modelVariables if v.causality == "output"]
        with open(output, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time"] + [f"{nodes[i].name}.{v.name}" for i, v in columns])

            # Recorded values per column; an instance's are refreshed at the
            # communication points where one of its own steps ends.
            shown: list[object] = [None] * len(columns)

            def refresh(done: int) -> None:
                for k, (i, v) in enumerate(columns):
                    if done % nodes[i].multiple == 0:
                        shown[k] = nodes[i].get(v)

            def row(t: float) -> None:
                cells = [repr(t)]
                for (i, v), x in zip(columns, shown):
                    cells.append(str(int(x)) if v.type == "Boolean" else repr(x))
                w.writerow(cells)

            refresh(0)
            row(start)
            for n in range(steps):
                t = start + n * h
                # An instance of step multiple m starts a step of m*h when
                # n % m == 0; its outputs are passed on where that step ends.
                starting = [i for i in range(len(nodes)) if n % nodes[i].multiple == 0]
                ending = [i for i in range(len(nodes)) if (n + 1) % nodes[i].multiple == 0]
                if algorithm == "gauss-seidel":
                    for i in order:
                        if i in starting:
                            write_inputs(i)
                            nodes[i].slave.doStep(currentCommunicationPoint=t, communicationStepSize=nodes[i].multiple * h)
                        if i in ending:
                            read_outputs(i)
                elif algorithm == "gauss-seidel-interpolating" and leader is not None:
                    # Sweeps from s until the instance stepped first reaches
                    # the step's end without an event (see early_end_step).
                    s, end = t, t + h
                    while True:
                        slopes.begin(end - s)
                        reached = end
                        for i in order:
                            if i == leader:
                                reached = early_end_step(nodes[i], slopes, i, s, end)
                            else:
                                slopes.step_gauss_seidel(i, s, reached - s)
                            read_outputs(i)
                            slopes.read_source_end(i)
                        if reached >= end:
                            break
                        s = reached
                elif algorithm == "gauss-seidel-interpolating":
                    slopes.begin(h)
                    for i in order:
                        if i in starting:
                            slopes.step_gauss_seidel(i, t, nodes[i].multiple * h)
                        if i in ending:
                            read_outputs(i)
                            slopes.read_source_end(i)
                elif algorithm in ("jacobi", "jacobi-feedthrough"):
                    for i in starting:
                        write_inputs(i)
                    for i in starting:
                        nodes[i].slave.doStep(currentCommunicationPoint=t, communicationStepSize=nodes[i].multiple * h)
                    for i in ending:
                        read_outputs(i)
                    if algorithm == "jacobi-feedthrough":
                        # Outputs that depend directly on inputs answer the
                        # inputs of this point: set them again in order,
                        # until nothing changes.
                        for _ in range(len(nodes) + 1):
                            before = dict(values)
                            for i in order:
                                if i in ending and feeds[i]:
                                    write_inputs(i)
                                    read_outputs(i)
                            if values == before:
                                break
                        else:
                            raise RuntimeError(f"the feedthrough passes at t = {t + h} did not settle")
                else:
                    raise ValueError(f"unknown algorithm {algorithm}")
                refresh(n + 1)
                row(start + (n + 1) * h)
        for node in nodes:
            node.slave.terminate()
    finally:
        for node in nodes:
            if node.slave.component is not None:
                node.slave.freeInstance()
        shutil.rmtree(tmp, ignore_errors=True)
    return steps


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("system", type=Path)
    p.add_argument("--output", type=Path, required=True)
    p.add_argument("--stop-time", type=float)
    p.add_argument("--start-time", type=float)
    p.add_argument("--step", type=float)
    p.add_argument("--tolerance", type=float)
    p.add_argument("--algorithm", choices=["gauss-seidel", "jacobi", "jacobi-feedthrough",
                                           "gauss-seidel-interpolating"])
    p.add_argument("--set", action="append", default=[], dest="sets")
    p.add_argument("--step-multiple", action="append", default=[], dest="step_multiples")
    a = p.parse_args(argv)
    run(a.system, a.output, a.stop_time, a.step, a.algorithm, [tuple(s.split("=", 1)) for s in a.sets],
        [tuple(s.split("=", 1)) for s in a.step_multiples], a.tolerance, a.start_time)
    return 0


if __name__ == "__main__":
    sys.exit(main())
