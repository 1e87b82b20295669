"""Where the contact pairs lie: each pair's body, node and arc length s along its
contact boundary, and the line cells that join the pairs (numpy only).

A *contact set* is one ``add_pairs`` or ``add_mortar`` call: the pairs of body
1's nodes on one boundary (for a mortar set, body 1 is the slave and a pair is
a slave node). Its pairs are found on the boundary of body 1 whose nodes contain
them (the smallest such boundary), and

* ``s`` (mm) is the arc length of a pair's node along that boundary, measured
  from the boundary's first node (the first of ``Mesh.boundary_nodes``: the
  start of the boundary chain), through the mid-side nodes of quadratic
  edges. A boundary of several pieces is walked piece after piece, each gap
  counted by the straight distance across it. A set on no single boundary is
  measured along its nodes in the order given.
* ``cells`` are the boundary edges whose nodes are all pairs of the set, as
  pair indices: ``[start, mid, end]`` for Q8 edges, ``[start, end]`` for Q4.

The layout is stored with the results (:meth:`ContactLayout.to_json`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["ContactSet", "ContactLayout", "contact_layout", "arc_lengths"]


@dataclass(frozen=True, eq=False)
class ContactSet:
    """One set of pairs: ``pairs`` (indices into the solve's pairs) of body
    ``body`` (index, name) on ``boundary`` (None when no boundary holds them all);
    ``cells`` (e, 2|3) pair indices of the boundary edges along it;
    ``discretization`` 'node' (node-to-node or node-to-rigid) or 'mortar'."""

    label: str
    body: int
    body_name: str
    boundary: str | None
    pairs: np.ndarray
    cells: np.ndarray
    discretization: str = "node"


@dataclass(frozen=True, eq=False)
class ContactLayout:
    """The contact sets plus, per pair, its body index, node and arc length s (mm)."""

    sets: tuple[ContactSet, ...]
    body: np.ndarray
    node: np.ndarray
    s: np.ndarray

    @property
    def n_pairs(self) -> int:
        return len(self.s)

    def set_of(self) -> np.ndarray:
        """(p,) index of each pair's set."""
        out = np.full(self.n_pairs, -1, dtype=np.int64)
        for i, cs in enumerate(self.sets):
            out[cs.pairs] = i
        return out

    def to_json(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(metadata, arrays) for a results file; :meth:`from_json` reads them back."""
        arrays = {"body": self.body, "node": self.node, "s": self.s}
        meta = []
        for i, cs in enumerate(self.sets):
            arrays[f"set{i}.pairs"] = cs.pairs
            arrays[f"set{i}.cells"] = cs.cells
            meta.append({"label": cs.label, "body": cs.body, "body_name": cs.body_name,
                         "boundary": cs.boundary, "discretization": cs.discretization})
        return {"sets": meta}, arrays

    @classmethod
    def from_json(cls, meta: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> "ContactLayout":
        sets = tuple(ContactSet(m["label"], int(m["body"]), m["body_name"], m["boundary"],
                                np.asarray(arrays[f"set{i}.pairs"], np.int64),
                                np.asarray(arrays[f"set{i}.cells"], np.int64),
                                m.get("discretization", "node"))
                     for i, m in enumerate(meta["sets"]))
        return cls(sets, np.asarray(arrays["body"], np.int64), np.asarray(arrays["node"], np.int64),
                   np.asarray(arrays["s"], float))


def arc_lengths(coords: np.ndarray, edges: np.ndarray, first: int | None = None) -> dict[int, float]:
    """Arc length (mm) of every node of ``edges`` ((e, 2|3), end nodes first and
    last) walked from ``first`` (default an end of the first piece), through the
    mid-side nodes; pieces after the first continue across the straight gap."""
    edges = np.asarray(edges, dtype=np.int64).reshape(len(edges), -1)
    X = np.asarray(coords, dtype=float)
    adj: dict[int, list[int]] = {}
    for j, ed in enumerate(edges):
        for end in (int(ed[0]), int(ed[-1])):
            adj.setdefault(end, []).append(j)
    used = np.zeros(len(edges), dtype=bool)
    s: dict[int, float] = {}

    def free(n: int) -> list[int]:
        return [j for j in adj.get(n, ()) if not used[j]]

    def piece_start(near: int | None) -> int:
        ends = [n for n in adj if len(free(n)) == 1]
        cand = ends or [int(edges[np.flatnonzero(~used)[0], 0])]
        if near is None:
            return cand[0]
        d = [float(np.hypot(*(X[n] - X[near]))) for n in cand]
        return cand[int(np.argmin(d))]

    cur = first if first is not None and first in adj else piece_start(None)
    s[cur] = 0.0
    while not used.all():
        nxt = free(cur)
        if not nxt:  # this piece is done: jump to the nearest free end
            new = piece_start(cur)
            s.setdefault(new, s[cur] + float(np.hypot(*(X[new] - X[cur]))))
            cur = new
            continue
        j = nxt[0]
        used[j] = True
        ed = [int(v) for v in edges[j]]
        seq = ed[1:] if ed[0] == cur else ed[-2::-1]
        prev = cur
        for n in seq:
            s.setdefault(n, s[prev] + float(np.hypot(*(X[n] - X[prev]))))
            prev = n
        cur = prev
    return s


def _edges_of(mesh: Any, boundary: str) -> np.ndarray:
    """The boundary's edges: stored ones, else rebuilt from its node chain."""
    e = (getattr(mesh, "boundary_edges", None) or {}).get(boundary)
    if e is not None:
        return np.asarray(e, dtype=np.int64)
    chain = np.asarray(mesh.boundary_nodes[boundary], dtype=np.int64)
    if mesh.kind == "Q8" and len(chain) >= 3 and len(chain) % 2 == 1:
        return np.column_stack([chain[0:-1:2], chain[1::2], chain[2::2]])
    return np.column_stack([chain[:-1], chain[1:]])


def contact_layout(meshes: Sequence[Any], body_names: Sequence[str],
                   sets: Sequence[tuple]) -> ContactLayout:
    """The layout of pair sets ``(body index, body-1 nodes, label)`` or
    ``(body index, body-1 nodes, label, discretization)`` given in the order the
    pairs were added; ``meshes[i]`` is body i's mesh (``coords``, ``kind``,
    ``boundary_nodes`` and optionally ``boundary_edges`` mappings)."""
    body, node, s_all, out = [], [], [], []
    start = 0
    for entry in sets:
        b, nodes, label = entry[:3]
        disc = str(entry[3]) if len(entry) > 3 else "node"
        nodes = np.asarray(nodes, dtype=np.int64).ravel()
        m = meshes[b]
        X = np.asarray(m.coords, dtype=float)
        members = set(nodes.tolist())
        holders = [(len(bn), name) for name, bn in m.boundary_nodes.items()
                   if members <= set(np.asarray(bn).tolist())]
        idx = np.arange(start, start + len(nodes), dtype=np.int64)
        where = {int(n): int(i) for n, i in zip(nodes, idx)}
        if holders and len(nodes):
            bname = min(holders)[1]
            edges = _edges_of(m, bname)
            first = int(np.asarray(m.boundary_nodes[bname])[0])
            sl = arc_lengths(X, edges, first)
            s = np.array([sl.get(int(n), np.nan) for n in nodes])
            keep = [ed for ed in edges.tolist() if all(v in where for v in ed)]
            k = edges.shape[1] if edges.ndim == 2 and len(edges) else 2
            cells = np.array([[where[v] for v in ed] for ed in keep], dtype=np.int64).reshape(-1, k)
        else:
            bname = None
            d = np.hypot(*np.diff(X[nodes], axis=0).T) if len(nodes) > 1 else np.zeros(0)
            s = np.concatenate([[0.0], np.cumsum(d)])[:len(nodes)]
            cells = np.zeros((0, 2), dtype=np.int64)
        out.append(ContactSet(str(label), int(b), str(body_names[b]), bname, idx, cells, disc))
        body.append(np.full(len(nodes), b, dtype=np.int64))
        node.append(nodes)
        s_all.append(s)
        start += len(nodes)
    cat = (lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros(0, dt))
    return ContactLayout(tuple(out), cat(body, np.int64), cat(node, np.int64), cat(s_all, float))
