"""Load histories: a scene's steps and amplitudes as the core's amplitude
channels, and every load of the scene as terms on those channels.

The core takes each load as ``value(t) = sum_c v_c a_c(t)`` over amplitude
channels c and a history ``{"time": (K,), "step": (K,), "amplitudes": (K, C)}``
giving every increment its time, its step (1-based) and a_c at that time
(``Problem.solve(..., history=...)``). :func:`plan` turns a validated scene into
that history and into the core calls of every load (:class:`LoadPlan`).

Time: step j (0-based) of N_j increments and duration tau_j starts at
T_j = tau_0 + ... + tau_{j-1}; its increment k ends at t = T_j + tau_j k/N_j.
A scene without ``[[steps]]`` is one step of ``load.increments`` over time 1.

Amplitude of a load applied in step s (its ``step``), at an increment of step j:

* ``ramp``: 0 for j < s, k/N_j for j = s, 1 for j > s (ABAQUS's static default);
* ``constant``: 0 for j < s, 1 from step s on;
* a table over total time: 0 for j < s, A(t) from step s on;
* a table over step time: 0 for j < s, A(t - T_s) in step s, A(tau_s) after it.

A load is ``start + (value - start) a(t)``: at ``start`` (default 0) before its
step. Channels: 0 is the constant 1, 1 the ramp of the first step (so a scene
without steps gives the core exactly the single-step ramp it always had), then
one per other (step, amplitude) that some load uses, in the order the scene
lists its loads, and one per prescribed displacement or temperature that sums
entries on several channels (the core takes those as base + value a_c of one
channel).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

from .errors import SceneError
from .scene_model import AmplitudeSpec, BodySpec, LoadSpec, StepSpec

__all__ = ["Timeline", "Channels", "LoadPlan", "plan", "Terms"]

#: a load on the channels: ((channel, coefficient), ...), channels increasing
Terms = tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class Timeline:
    """The steps of a history (at least one) and the increments they give."""

    steps: tuple[StepSpec, ...]

    @classmethod
    def of(cls, load: LoadSpec) -> "Timeline":
        return cls(load.steps or (StepSpec("", load.increments, 1.0),))

    @property
    def increments(self) -> int:
        return sum(s.increments for s in self.steps)

    def index(self, name: str | None) -> int:
        """The 0-based index of the step ``name`` (None: the first)."""
        if name is None:
            return 0
        for i, s in enumerate(self.steps):
            if s.name == name:
                return i
        raise KeyError(name)

    @property
    def starts(self) -> np.ndarray:
        """T_j, the start time of every step (S,)."""
        return np.concatenate([[0.0], np.cumsum([s.time for s in self.steps])[:-1]])

    @property
    def step(self) -> np.ndarray:
        """The 0-based step of every increment (K,)."""
        return np.concatenate([np.full(s.increments, j, dtype=np.int64)
                               for j, s in enumerate(self.steps)])

    @property
    def fraction(self) -> np.ndarray:
        """k/N_j: how far through its step every increment ends (K,)."""
        return np.concatenate([np.arange(1, s.increments + 1) / s.increments for s in self.steps])

    @property
    def time(self) -> np.ndarray:
        """The time at the end of every increment (K,): T_j + tau_j k/N_j (k/N in a
        single step of time 1, bit for bit)."""
        out = []
        for s, t0 in zip(self.steps, self.starts):
            f = np.arange(1, s.increments + 1) / s.increments
            out.append(f if (t0 == 0.0 and s.time == 1.0) else t0 + s.time * f)
        return np.concatenate(out)


class Channels:
    """The amplitude channels of one history, made on demand and numbered in order."""

    def __init__(self, timeline: Timeline, amplitudes: Iterable[AmplitudeSpec] = ()) -> None:
        self.timeline = timeline
        self.amplitudes = {a.name: a for a in amplitudes}
        self._step = timeline.step
        self._frac = timeline.fraction
        self._time = timeline.time
        self._keys: list[tuple] = []
        self._index: dict[tuple, int] = {}
        self._columns: list[np.ndarray] = []
        self._add(("constant", 0), np.ones(timeline.increments))
        self._add(("ramp", 0), self._column("ramp", 0))

    def _add(self, key: tuple, column: np.ndarray) -> int:
        self._index[key] = len(self._keys)
        self._keys.append(key)
        self._columns.append(column)
        return self._index[key]

    def _column(self, shape: str, s: int) -> np.ndarray:
        j, before, inside = self._step, self._step < s, self._step == s
        if shape == "ramp":
            return np.where(before, 0.0, np.where(inside, self._frac, 1.0))
        if shape == "constant":
            return np.where(before, 0.0, 1.0)
        a = self.amplitudes[shape]
        if a.reference == "total":
            return np.where(before, 0.0, a.at(self._time))
        st = self.timeline.steps[s]
        local = np.where(inside, st.time * self._frac, st.time)
        return np.where(j < s, 0.0, a.at(local))

    def channel(self, shape: str, step: int) -> int:
        """The channel of amplitude ``shape`` ('ramp', 'constant' or a table's name)
        for a load applied in step ``step`` (0-based)."""
        key = ("constant", 0) if (shape == "constant" and step == 0) else (shape, step)
        if key in self._index:
            return self._index[key]
        return self._add(key, self._column(shape, step))

    def combination(self, terms: Terms) -> int:
        """A channel whose amplitude is sum_c v_c a_c(t) of ``terms``."""
        key = ("sum", terms)
        if key in self._index:
            return self._index[key]
        col = np.zeros(self.timeline.increments)
        for c, v in terms:
            col = col + v * self._columns[c]
        return self._add(key, col)

    @property
    def keys(self) -> list[tuple]:
        """What each channel is: ('constant', 0), ('ramp', s), ('constant', s),
        (amplitude name, s) or ('sum', terms)."""
        return list(self._keys)

    def matrix(self) -> np.ndarray:
        """The amplitudes (K, C): column c is channel c at every increment."""
        return np.column_stack(self._columns)

    def values(self, terms: Terms) -> np.ndarray:
        """A load's value at every increment (K,)."""
        out = np.zeros(self.timeline.increments)
        for c, v in terms:
            out = out + v * self._columns[c]
        return out


def _terms(ch: int, value: float, start: float = 0.0) -> Terms:
    """start + (value - start) a_ch: on channel 0 alone when ch is the constant."""
    if ch == 0:
        return ((0, value),)
    if start == 0.0:
        return ((ch, value),)
    return ((0, start), (ch, value - start))


def _sum(terms: Iterable[Terms]) -> Terms:
    acc: dict[int, float] = {}
    for t in terms:
        for c, v in t:
            acc[c] = acc.get(c, 0.0) + v
    return tuple(sorted(acc.items()))


def _as_list(terms: Terms) -> list[list[float]]:
    """The ``[[channel, value], ...]`` form of ``add_pairs``."""
    return [[c, v] for c, v in terms]


@dataclass
class LoadPlan:
    """Every load of a scene as core calls on the channels of its history.

    ``body_calls[body]``: ``(method, args, kwargs)`` of ``_core.Body`` in order;
    ``rigid_temperature[rigid]``: the ``rigid_temperature=`` of its pairs (None:
    adiabatic); ``rigid_motion[rigid]``: the ``rigid_motion=`` dict (None: fixed);
    ``gap_change[i]``: pair set i's ``gap_change=`` (None: none); ``terms[key path]``:
    each load entry's terms (the x and y of a displacement under ``.x``/``.y``,
    a traction's under ``.tx``/``.ty`` or ``.pressure``)."""

    timeline: Timeline
    channels: Channels
    body_calls: dict[str, list[tuple[str, tuple, dict]]] = field(default_factory=dict)
    rigid_temperature: dict[str, list | None] = field(default_factory=dict)
    rigid_motion: dict[str, dict | None] = field(default_factory=dict)
    gap_change: list[list | None] = field(default_factory=list)
    terms: dict[str, Terms] = field(default_factory=dict)

    @property
    def increments(self) -> int:
        return self.timeline.increments

    def history(self) -> dict[str, np.ndarray]:
        """The ``history=`` of ``Problem.solve``: time (K,), step (K,) 1-based,
        amplitudes (K, C) with column 0 the constant 1 and column 1 the first step's ramp."""
        return {"time": self.timeline.time, "step": self.timeline.step + 1,
                "amplitudes": self.channels.matrix()}


def plan(scene: Any) -> LoadPlan:
    """The load plan of a validated scene (a :class:`~thermocontact.scene.Scene`).

    Raises SceneError for two entries that prescribe the same displacement
    component or temperature on one boundary with the same value and timing
    (entries add up, so a repeated entry would double the load)."""
    tl = Timeline.of(scene.load)
    ch = Channels(tl, scene.load.amplitudes)
    out = LoadPlan(tl, ch)

    def channel(load: Any) -> int:
        """The channel of a load entry (its amplitude, in its step)."""
        return ch.channel(load.shape, tl.index(load.step))

    for b in scene.bodies:
        out.body_calls[b.name] = _body_calls(scene.source, b, channel, ch, out.terms)
    for name, rb in scene.rigid.items():
        base = f"rigid.{name}"
        if rb.temperature is None:
            out.rigid_temperature[name] = None
        else:
            c = ch.channel(rb.temperature_shape, tl.index(rb.temperature_step))
            t = _terms(c, rb.temperature, rb.temperature_start)
            out.terms[f"{base}.temperature"] = t
            out.rigid_temperature[name] = _as_list(t)
        out.rigid_motion[name] = _motion(rb, channel, out.terms, base) if rb.motion else None
    for i, ps in enumerate(scene.contact.pairs):
        if ps.interference is None:
            out.gap_change.append(None)
            continue
        t = _terms(channel(ps.interference), -ps.interference.value)
        out.terms[f"contact.pairs[{i}].interference"] = t
        out.gap_change.append(_as_list(t))
    return out


def _body_calls(source: str, b: BodySpec, channel, ch: Channels,
                terms: dict[str, Terms]) -> list[tuple[str, tuple, dict]]:
    base = f"bodies.{b.name}"
    calls: list[tuple[str, tuple, dict]] = []
    # prescribed values: entries on one boundary (and component) add up into one load
    groups: dict[tuple, list[tuple[str, Terms, tuple]]] = {}
    order: list[tuple] = []

    def prescribe(key: tuple, path: str, t: Terms, ident: tuple) -> None:
        if key not in groups:
            groups[key] = []
            order.append(key)
            # its place in the call order; the value is the group's sum, known at the end
            calls.append(("prescribed", key, {}))
        for p0, _, id0 in groups[key]:
            if id0 == ident and ident[0] != 0.0:
                raise SceneError(source, path, f"repeats {p0}: entries on one boundary add up, so "
                                               "this doubles the load; give the total once")
        groups[key].append((path, t, ident))
        terms[path] = t

    for i, d in enumerate(b.displacement):
        p = f"{base}.displacement[{i}]"
        c = channel(d)
        for dof, val in (("x", d.x), ("y", d.y)):
            if val is not None:
                prescribe(("fix", d.boundary, dof), f"{p}.{dof}", _terms(c, val),
                          (val, d.shape, d.step))
    for i, t in enumerate(b.temperature):
        p = f"{base}.temperature[{i}]"
        prescribe(("temperature", t.boundary), p, _terms(channel(t), t.value, t.start),
                  (t.value, t.start, t.shape, t.step))
    for i, t in enumerate(b.traction):
        p = f"{base}.traction[{i}]"
        c = channel(t)
        if t.pressure is not None:
            tt = _terms(c, t.pressure, t.start)
            terms[f"{p}.pressure"] = tt
            calls += [("pressure", (t.boundary, v), {"amplitude": cc}) for cc, v in tt]
        else:
            terms[f"{p}.tx"], terms[f"{p}.ty"] = ((c, t.tx),), ((c, t.ty),)
            calls.append(("traction", (t.boundary, t.tx, t.ty), {"amplitude": c}))
    for i, q in enumerate(b.heat_flux):
        tt = _terms(channel(q), q.q, q.start)
        terms[f"{base}.heat_flux[{i}]"] = tt
        calls += [("heat_flux", (q.boundary, v), {"amplitude": cc}) for cc, v in tt]
    for i, cv in enumerate(b.convection):
        c = channel(cv)
        tt = _terms(c, cv.t_inf, cv.start)
        terms[f"{base}.convection[{i}]"] = tt
        value, amp, base_v = _one_channel(tt, ch)
        calls.append(("convection", (cv.boundary, cv.h, value), {"amplitude": amp, "base": base_v}))

    out = []
    for call in calls:
        if call[0] != "prescribed":
            out.append(call)
            continue
        key = call[1]
        value, amp, base_v = _one_channel(_sum(t for _, t, _ in groups[key]), ch, canonical=True)
        if key[0] == "fix":
            out.append(("fix", (key[1], key[2], value), {"amplitude": amp, "base": base_v}))
        else:
            out.append(("temperature", (key[1], value), {"amplitude": amp, "base": base_v}))
    return out


def _one_channel(t: Terms, ch: Channels, canonical: bool = False) -> tuple[float, int, float]:
    """(value, channel, base) with the load = base + value a_channel: the constant
    term as base, the others on their one channel or on a channel made of their
    sum. ``canonical``: zero terms dropped, so that equal loads compare equal in
    the core (a zero displacement is the constant 0 whatever its ramp)."""
    const = sum(v for c, v in t if c == 0)
    rest = tuple((c, v) for c, v in t if c != 0 and (v != 0.0 or not canonical))
    if not rest:
        return const, 0, 0.0
    if len(rest) == 1:
        return rest[0][1], rest[0][0], const
    return 1.0, ch.combination(rest), const


def _motion(rb: Any, channel, terms: dict[str, Terms], base: str) -> dict[str, Any]:
    """The ``rigid_motion=`` dict of a rigid body: its motion entries summed; a
    rotation about another centre than the first entry's becomes that rotation
    plus a translation."""
    center = rb.motion[0].center or rb.reference_point
    ux: list[Terms] = []
    uy: list[Terms] = []
    rot: list[Terms] = []
    for i, m in enumerate(rb.motion):
        c = channel(m)
        cx, cy = m.center or rb.reference_point
        # rotation w about (cx, cy) = rotation w about the centre + (w (cy - Cy), -w (cx - Cx))
        ux.append(((c, m.ux + m.rotation * (cy - center[1])),))
        uy.append(((c, m.uy - m.rotation * (cx - center[0])),))
        rot.append(((c, m.rotation),))
        p = f"{base}.motion[{i}]"
        terms[f"{p}.ux"], terms[f"{p}.uy"], terms[f"{p}.rotation"] = ((c, m.ux),), ((c, m.uy),), rot[-1]
    def nonzero(t: Iterable[Terms]) -> list[list[float]]:
        return [[c, v] for c, v in _sum(t) if v != 0.0]

    return {"ux": nonzero(ux), "uy": nonzero(uy), "rotation": nonzero(rot),
            "center": [float(center[0]), float(center[1])]}

