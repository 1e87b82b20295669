"""Read a 2-D quadrilateral mesh from a file (gmsh ``.msh`` or anything meshio reads).

Cells ``quad8`` give a Q8 mesh, ``quad`` a Q4 mesh. Line cells (``line3`` for
Q8, ``line`` for Q4) that belong to a physical group become named boundaries,
named by the group's physical name (or its number when it has none); lines
of no physical group (physical tag 0) are ignored. Every
other cell type is rejected, since the core has no element for it; gmsh's
default second-order quadrangle is the 9-node ``quad9``: the message then
names the option that makes gmsh write 8-node ones
(``Mesh.SecondOrderIncomplete = 1``).

Only a regular file is handed to meshio: a FIFO or a device would hang it
(:mod:`thermocontact.inputfiles`). meshio's own output while reading (a blank line per file it tries, its
"Warning:" and "Error:" lines) is captured: what matters goes into the
:class:`MeshFileError`, nothing reaches the terminal.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .inputfiles import not_regular

__all__ = ["MeshFileError", "MeshData", "read_mesh"]

_ELEMENT = {"quad8": "Q8", "quad": "Q4"}
_EDGE = {"Q8": "line3", "Q4": "line"}


class MeshFileError(Exception):
    """A mesh file cannot be used; the message says why (no file prefix)."""


@dataclass(frozen=True, eq=False)
class MeshData:
    """Plain arrays of a mesh, as the core's :class:`Mesh` constructor takes them.

    coords (n,2) mm; elements (m,8) for Q8 or (m,4) for Q4, 0-based node ids;
    boundaries name -> (e,3) ``[start, mid, end]`` for Q8 or (e,2) for Q4.
    """

    kind: str
    coords: np.ndarray
    elements: np.ndarray
    boundaries: dict[str, np.ndarray]


def read_mesh(path: Path) -> MeshData:
    """Read ``path`` with meshio; raise :class:`MeshFileError` on anything unusable."""
    import meshio  # imported here: only file meshes need it

    try:
        why = not_regular(path)
    except FileNotFoundError:
        why = "no such file"
    except OSError as e:
        why = e.strerror or str(e)
    if why is not None:
        raise MeshFileError(f"cannot read mesh file '{path}': {why}")
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            m = meshio.read(path)
    except (Exception, SystemExit) as e:  # meshio raises many types, and sys.exit()s on
        # a file none of its readers takes (meshio._helpers._read_file)
        what = " ".join(said.getvalue().split()) or str(e) or type(e).__name__
        raise MeshFileError(f"cannot read mesh file '{path}': {what}") from None

    pts = np.asarray(m.points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 2 or len(pts) == 0:
        raise MeshFileError(f"mesh file '{path}' has no 2-D points")
    if pts.shape[1] > 2 and np.any(pts[:, 2:] != 0.0):
        raise MeshFileError(f"mesh file '{path}' is not planar (non-zero z coordinates)")

    tag_name = {int(v[0]): k for k, v in m.field_data.items() if len(v) >= 2 and int(v[1]) == 1}
    phys = m.cell_data.get("gmsh:physical")

    elems: dict[str, list[np.ndarray]] = {}
    lines: dict[str, list[tuple[np.ndarray, np.ndarray | None]]] = {}
    for i, block in enumerate(m.cells):
        data = np.asarray(block.data, dtype=np.int64)
        if block.type in _ELEMENT:
            elems.setdefault(block.type, []).append(data)
        elif block.type in ("line3", "line"):
            tags = None if phys is None else np.asarray(phys[i], dtype=np.int64)
            lines.setdefault(block.type, []).append((data, tags))
        else:
            hint = ""
            if block.type == "quad9":
                hint = ("; gmsh writes 8-node quad8 cells with the option "
                        "Mesh.SecondOrderIncomplete = 1 (in the .geo file, or "
                        "-setnumber Mesh.SecondOrderIncomplete 1 on the command line)")
            raise MeshFileError(
                f"mesh file '{path}' contains unsupported cells of type '{block.type}' "
                f"(supported: quad8, quad, line3, line){hint}")

    if not elems:
        raise MeshFileError(f"mesh file '{path}' has no quad8 or quad cells")
    if len(elems) > 1:
        raise MeshFileError(f"mesh file '{path}' mixes quad8 and quad cells")
    (ctype, blocks), = elems.items()
    kind = _ELEMENT[ctype]
    el = np.concatenate(blocks)
    etype = _EDGE[kind]
    wrong = set(lines) - {etype}
    if wrong:
        raise MeshFileError(
            f"mesh file '{path}' has {ctype} elements but '{wrong.pop()}' boundary lines "
            f"(expected '{etype}')")

    # Drop nodes no element uses (gmsh keeps geometry points): they would be
    # unconstrained, singular degrees of freedom in the core.
    used = np.unique(el)
    if used[0] < 0 or used[-1] >= len(pts):
        raise MeshFileError(f"mesh file '{path}' has cells referring to missing points")
    new = np.full(len(pts), -1, dtype=np.int64)
    new[used] = np.arange(len(used))

    bnd: dict[str, list[np.ndarray]] = {}
    for data, tags in lines.get(etype, []):
        if tags is None:
            continue  # lines outside any physical group have no name to refer to
        if etype == "line3":
            data = data[:, [0, 2, 1]]  # gmsh/meshio order [a, b, mid] -> core [a, mid, b]
        for t in np.unique(tags):
            if t <= 0:
                continue  # gmsh's physical tag 0: the line belongs to no physical group
            bnd.setdefault(tag_name.get(int(t), str(int(t))), []).append(data[tags == t])
    boundaries = {}
    for name, parts in bnd.items():
        e = new[np.concatenate(parts)]
        if np.any(e < 0):
            raise MeshFileError(f"boundary '{name}' in '{path}' uses nodes of no element")
        boundaries[name] = e
    return MeshData(kind, np.ascontiguousarray(pts[used, :2]), new[el], boundaries)
