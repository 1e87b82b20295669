"""Writes the two meshes of examples/hertz_two_body.toml (committed beside it, so
running the example needs no gmsh): an elastic cylinder R = 100 mm on an elastic
block, half model (x >= 0), meshed independently, 8-node quadrilaterals.

    pip install gmsh && python examples/meshes/make_hertz_two_body.py

* ``hertz_cylinder.msh``: the quarter disc below the cylinder's centre (0, R),
  touching the block at the origin. Boundaries: ``axis`` (x = 0), ``top`` (the
  cut y = R through the centre, where the load is applied), ``contact`` (the arc
  from the origin to x = X_CONTACT), ``arc`` (the rest of the arc).
* ``hertz_block.msh``: the block [0, L] x [-H, 0]. Boundaries: ``left`` (x = 0),
  ``bottom``, ``right``, ``contact`` (y = 0, x <= X_CONTACT), ``top`` (the rest of y = 0).

Both are refined toward the contact zone, |x| <= a = 1.5 mm (element size
H_FINE along it, growing to H_COARSE), with different sizes on the two sides
(H_FINE and H_FINE * RATIO) so that their nodes do not match: the contact pairs
are dual mortar pairs.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import gmsh

R = 100.0          # cylinder radius, mm
L, H = 40.0, 40.0  # block width (half model) and height, mm
X_CONTACT = 4.0    # the contact boundaries reach x = 4 mm (a = 1.5 mm)
X_FINE = 2.2       # the fine part of the contact boundaries
H_FINE = 0.06      # element size along the fine part (block)
RATIO = 0.83       # the cylinder's fine size: H_FINE * RATIO (non-matching)
H_COARSE = 8.0     # far from the contact

HERE = Path(__file__).resolve().parent
#: the gmsh that wrote the committed files (another version may place nodes differently)
GMSH_VERSION = "4.15.2"


def _refine(curve: int, h_fine: float) -> None:
    """Element size h_fine within 0.25 mm of ``curve``, growing to H_COARSE at 30 mm."""
    f = gmsh.model.mesh.field
    d = f.add("Distance")
    f.setNumbers(d, "CurvesList", [curve])
    f.setNumber(d, "Sampling", 400)
    t = f.add("Threshold")
    f.setNumber(t, "InField", d)
    f.setNumber(t, "SizeMin", h_fine)
    f.setNumber(t, "SizeMax", H_COARSE)
    f.setNumber(t, "DistMin", 0.25)
    f.setNumber(t, "DistMax", 30.0)
    f.setAsBackgroundMesh(t)


def _finish(path: Path) -> None:
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.Algorithm", 8)            # frontal-Delaunay for quads
    gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 2)  # blossom, full quads
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)  # quad8, not quad9
    gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
    gmsh.option.setNumber("General.Verbosity", 2)
    gmsh.model.mesh.generate(2)
    gmsh.write(str(path))


def block(path: Path) -> None:
    gmsh.model.add("block")
    occ = gmsh.model.geo
    p = [occ.addPoint(*xy, 0.0) for xy in
         [(0, 0), (X_FINE, 0), (X_CONTACT, 0), (L, 0), (L, -H), (0, -H)]]
    fine = occ.addLine(p[0], p[1])
    rest = occ.addLine(p[1], p[2])
    top = occ.addLine(p[2], p[3])
    right = occ.addLine(p[3], p[4])
    bottom = occ.addLine(p[4], p[5])
    left = occ.addLine(p[5], p[0])
    loop = occ.addCurveLoop([fine, rest, top, right, bottom, left])
    s = occ.addPlaneSurface([loop])
    occ.synchronize()
    m = gmsh.model
    m.addPhysicalGroup(2, [s], name="block")
    m.addPhysicalGroup(1, [fine, rest], name="contact")
    m.addPhysicalGroup(1, [top], name="top")
    m.addPhysicalGroup(1, [right], name="right")
    m.addPhysicalGroup(1, [bottom], name="bottom")
    m.addPhysicalGroup(1, [left], name="left")
    _refine(fine, H_FINE)
    _finish(path)


def cylinder(path: Path) -> None:
    gmsh.model.add("cylinder")
    occ = gmsh.model.geo
    c = occ.addPoint(0.0, R, 0.0)
    th = [math.asin(x / R) for x in (X_FINE, X_CONTACT)]
    arcpt = [occ.addPoint(R * math.sin(t), R - R * math.cos(t), 0.0) for t in th]
    o = occ.addPoint(0.0, 0.0, 0.0)
    right = occ.addPoint(R, R, 0.0)
    fine = occ.addCircleArc(o, c, arcpt[0])
    rest = occ.addCircleArc(arcpt[0], c, arcpt[1])
    arc = occ.addCircleArc(arcpt[1], c, right)
    top = occ.addLine(right, c)
    axis = occ.addLine(c, o)
    loop = occ.addCurveLoop([fine, rest, arc, top, axis])
    s = occ.addPlaneSurface([loop])
    occ.synchronize()
    m = gmsh.model
    m.addPhysicalGroup(2, [s], name="cylinder")
    m.addPhysicalGroup(1, [fine, rest], name="contact")
    m.addPhysicalGroup(1, [arc], name="arc")
    m.addPhysicalGroup(1, [top], name="top")
    m.addPhysicalGroup(1, [axis], name="axis")
    _refine(fine, H_FINE * RATIO)
    _finish(path)


def main(out: Path = HERE) -> None:
    gmsh.initialize(sys.argv[:1])
    try:
        block(out / "hertz_block.msh")
        gmsh.clear()
        cylinder(out / "hertz_cylinder.msh")
    finally:
        gmsh.finalize()


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
