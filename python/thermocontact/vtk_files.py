"""VTK XML files for ParaView: unstructured grids (``.vtu``) and collections
(``.pvd``), numpy only.

:func:`write_vtu` writes one ``UnstructuredGrid`` piece with point, cell and
field data, every array binary (base64, zlib-compressed blocks, the layout
VTK's own writer uses), each multi-component array with its component names
(``ComponentName0``...; a 6-component array named XX, YY, ZZ, XY, YZ, XZ is a
symmetric tensor to ParaView). ``TimeValue`` in the field data gives a file
read on its own its time. :func:`write_pvd` groups files by time and part.
"""

from __future__ import annotations

import base64
import zlib
from pathlib import Path
from typing import Iterable, Mapping, Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["VTK_VERTEX", "VTK_LINE", "VTK_QUAD", "VTK_QUADRATIC_EDGE", "VTK_QUADRATIC_QUAD",
           "TENSOR_COMPONENTS", "write_vtu", "write_pvd"]

VTK_VERTEX, VTK_LINE, VTK_QUAD, VTK_QUADRATIC_EDGE, VTK_QUADRATIC_QUAD = 1, 3, 9, 21, 23
#: VTK's component order of a symmetric tensor
TENSOR_COMPONENTS = ("XX", "YY", "ZZ", "XY", "YZ", "XZ")

_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32",
          np.dtype(np.int64): "Int64", np.dtype(np.int32): "Int32", np.dtype(np.int8): "Int8",
          np.dtype(np.uint8): "UInt8"}
_BLOCK = 32768


def _encode(a: np.ndarray) -> str:
    """VTK's compressed binary: base64(header) + base64(zlib blocks); header
    UInt64 [#blocks, block size, last block size, compressed sizes...]."""
    raw = np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<"), copy=False).tobytes()
    if not raw:
        return base64.b64encode(np.array([0, _BLOCK, 0], dtype="<u8").tobytes()).decode()
    blocks = [raw[i:i + _BLOCK] for i in range(0, len(raw), _BLOCK)]
    comp = [zlib.compress(b) for b in blocks]
    header = np.array([len(blocks), _BLOCK, len(blocks[-1]), *map(len, comp)], dtype="<u8")
    return base64.b64encode(header.tobytes()).decode() + base64.b64encode(b"".join(comp)).decode()


def _array(name: str, a: np.ndarray, components: Sequence[str] | None = None,
           indent: str = "        ") -> str:
    a = np.asarray(a)
    if a.dtype == bool:
        a = a.astype(np.int8)
    if a.dtype not in _TYPES:
        a = a.astype(np.float64 if a.dtype.kind == "f" else np.int64)
    attrs = f'type="{_TYPES[a.dtype]}" Name={quoteattr(name)}'
    if a.ndim == 2:
        attrs += f' NumberOfComponents="{a.shape[1]}"'
        for i, c in enumerate(components or ()):
            attrs += f' ComponentName{i}={quoteattr(c)}'
    return f'{indent}<DataArray {attrs} format="binary">{_encode(a)}</DataArray>\n'


def write_vtu(path: str | Path, points: np.ndarray, cells: Sequence[tuple[int, np.ndarray]], *,
              point_data: Mapping[str, np.ndarray] | None = None,
              cell_data: Mapping[str, np.ndarray] | None = None,
              field_data: Mapping[str, np.ndarray] | None = None,
              components: Mapping[str, Sequence[str]] | None = None) -> Path:
    """One unstructured grid: ``points`` (n,2|3), ``cells`` a list of
    (VTK cell type, connectivity (m,k)) blocks; cell data runs over the blocks
    in order. ``components`` names the components of multi-component arrays."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    comp = dict(components or {})
    conn = [np.asarray(c, dtype=np.int64).reshape(len(c), -1) for _, c in cells]
    n_cells = sum(len(c) for c in conn)
    flat = np.concatenate([c.ravel() for c in conn]) if conn else np.zeros(0, np.int64)
    sizes = np.concatenate([np.full(len(c), c.shape[1]) for c in conn]) if conn else np.zeros(0)
    offsets = np.cumsum(sizes).astype(np.int64)
    types = (np.concatenate([np.full(len(c), t, np.uint8) for (t, _), c in zip(cells, conn)])
             if conn else np.zeros(0, np.uint8))
    out = ['<?xml version="1.0"?>\n',
           '<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian" '
           'header_type="UInt64" compressor="vtkZLibDataCompressor">\n',
           "  <UnstructuredGrid>\n"]
    if field_data:
        out.append("    <FieldData>\n")
        for k, v in field_data.items():
            v = np.atleast_1d(np.asarray(v))
            out.append(_array(k, v, indent="      ").replace(
                "<DataArray ", f'<DataArray NumberOfTuples="{len(v)}" ', 1))
        out.append("    </FieldData>\n")
    out.append(f'    <Piece NumberOfPoints="{len(pts)}" NumberOfCells="{n_cells}">\n')
    for tag, data in (("PointData", point_data), ("CellData", cell_data)):
        if data:
            out.append(f"      <{tag}>\n")
            out += [_array(k, v, comp.get(k)) for k, v in data.items()]
            out.append(f"      </{tag}>\n")
    out += ["      <Points>\n", _array("Points", pts), "      </Points>\n",
            "      <Cells>\n", _array("connectivity", flat), _array("offsets", offsets),
            _array("types", types), "      </Cells>\n",
            "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n"]
    path = Path(path)
    path.write_text("".join(out))
    return path


def write_pvd(entries: Iterable[tuple[float, int, str, str]], path: str | Path) -> Path:
    """ParaView collection: entries (time, part, name, file)."""
    rows = "\n".join(
        f'    <DataSet timestep="{_num(t)}" group="" part="{part}" name={quoteattr(name)} '
        f"file={quoteattr(file)}/>" for t, part, name, file in entries)
    path = Path(path)
    path.write_text('<?xml version="1.0"?>\n'
                    '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                    f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")
    return path


def _num(t: float) -> str:
    """A time as the shortest text that reads back to the same float (integers without '.0')."""
    t = float(t)
    return str(int(t)) if t.is_integer() and abs(t) < 1e15 else repr(t)
