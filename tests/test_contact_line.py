"""contact_line: arc lengths along boundary chains and the layout of pair sets."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from thermocontact.contact_line import arc_lengths, contact_layout

# nodes 0..6 on the x axis at x = 0, 1, ..., 6; node 7 far away
X = np.array([[float(i), 0.0] for i in range(7)] + [[10.0, 10.0]])


def test_chain_walked_from_its_first_node_whatever_the_edge_directions():
    edges = np.array([[2, 1, 0], [2, 3, 4], [6, 5, 4]])  # Q8 edges [start, mid, end], mixed
    s = arc_lengths(X, edges, first=0)
    assert s == {i: float(i) for i in range(7)}
    s = arc_lengths(X, edges, first=6)
    assert s == {i: 6.0 - i for i in range(7)}


def test_pieces_continue_across_the_gap():
    s = arc_lengths(X, np.array([[0, 1], [1, 2], [4, 5], [5, 6]]), first=0)
    assert s == {0: 0.0, 1: 1.0, 2: 2.0, 4: 4.0, 5: 5.0, 6: 6.0}


def test_a_curved_chain_measures_its_length():
    t = np.linspace(0, np.pi / 2, 9)
    C = np.column_stack([np.cos(t), np.sin(t)])
    e = np.column_stack([np.arange(0, 8, 2), np.arange(1, 9, 2), np.arange(2, 9, 2)])
    s = arc_lengths(C, e, first=0)
    assert s[8] == pytest.approx(np.pi / 2, rel=2e-3)


def mesh(kind="Q4", **bnd):
    return SimpleNamespace(kind=kind, coords=X, boundary_nodes={k: np.array(v) for k, v in bnd.items()})


def test_layout_of_sets_subsets_and_strays():
    m = mesh(line=[0, 1, 2, 3, 4, 5, 6], short=[4, 5, 6])
    lay = contact_layout([m], ["b"], [(0, [2, 3, 4], "part of line"), (0, [6, 5], "short"),
                                      (0, [7, 0], "strays")])
    a, b, c = lay.sets
    assert (a.boundary, b.boundary, c.boundary) == ("line", "short", None)
    np.testing.assert_array_equal(lay.s, [2.0, 3.0, 4.0, 2.0, 1.0, 0.0, np.hypot(10, 10)])
    assert a.cells.tolist() == [[0, 1], [1, 2]]        # edges 2-3, 3-4 rebuilt from the chain
    assert b.cells.tolist() == [[4, 3]]                # edge 5-6 of 'short', as pair indices
    assert c.cells.shape == (0, 2)
    assert lay.set_of().tolist() == [0, 0, 0, 1, 1, 2, 2]
    assert lay.node.tolist() == [2, 3, 4, 6, 5, 7, 0] and (lay.body == 0).all()


def test_layout_round_trips_through_json():
    from thermocontact.contact_line import ContactLayout

    lay = contact_layout([mesh(line=[0, 1, 2])], ["b"], [(0, [0, 1, 2], "x")])
    meta, arrays = lay.to_json()
    back = ContactLayout.from_json(meta, arrays)
    assert back.sets[0].label == "x" and back.sets[0].cells.tolist() == [[0, 1], [1, 2]]
    np.testing.assert_array_equal(back.s, lay.s)
