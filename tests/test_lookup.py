"""The step loop's table lookups from a remembered cell give the bisection's answer exactly.

``simulate.lookup.locate_near`` (and its padded-row form ``locate_row_near``) walks from
the cell the loop found last step instead of bisecting; the simulator's outputs stay
byte-identical only if it returns the very ``(i, f)`` of ``locate`` for every query
and every starting cell. Expected values: ``locate`` itself (the bisection, the
reference the walk replaces), on grids and queries hypothesis draws, including the
cases where the two could part: a query on a node, below or above the grid, NaN, and
a starting cell beyond the grid (a row of another length).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from simulate import lookup

_steps = st.lists(st.floats(min_value=1e-3, max_value=1e3), min_size=1, max_size=40)


def _grid(start, steps):
    """A strictly increasing grid from ``start`` with the given positive steps."""
    g = np.cumsum(np.concatenate(([start], steps)))
    return g if np.all(np.diff(g) > 0.0) else np.unique(g)


def _same(a, b):
    """Equal index and bit-identical fraction (NaN equal to NaN)."""
    (ia, fa), (ib, fb) = a, b
    return ia == ib and (fa == fb or (math.isnan(fa) and math.isnan(fb)))


@st.composite
def _case(draw):
    g = _grid(draw(st.floats(min_value=-1e3, max_value=1e3)), draw(_steps))
    n = g.shape[0]
    kind = draw(st.sampled_from(["inside", "node", "outside", "nan"]))
    if kind == "inside":
        x = draw(st.floats(min_value=float(g[0]), max_value=float(g[-1])))
    elif kind == "node":
        x = float(g[draw(st.integers(0, n - 1))])
    elif kind == "outside":
        x = draw(st.sampled_from([float(g[0]) - 1.0, float(g[-1]) + 1.0, -math.inf, math.inf]))
    else:
        x = math.nan
    return g, x, draw(st.integers(0, n + 3))


@settings(max_examples=400, deadline=None)
@given(_case())
def test_locate_near_is_the_bisection_from_any_cell(case):
    grid, x, hint = case
    n = grid.shape[0]
    if n < 2:
        return
    assert _same(lookup.locate_near(grid, n, x, hint), lookup.locate(grid, n, x))


@settings(max_examples=200, deadline=None)
@given(_case(), st.integers(0, 3))
def test_locate_row_near_is_the_bisection_on_the_padded_row(case, pad):
    grid, x, hint = case
    n = grid.shape[0]
    if n < 2:
        return
    rows = np.full((2, n + pad), np.nan)
    rows[1, :n] = grid
    assert _same(lookup.locate_row_near(rows, 1, n, x, hint), lookup.locate(grid, n, x))


def test_a_node_is_its_own_cell_with_zero_fraction():
    """Hand case: on grid (0, 1, 2, 3) the node 2 is cell 2 with f = 0 from below and above, the
    last node cell 2 with f = 1; values 10 x the grid read 25 at 2.5 (cell 2)."""
    g = np.array([0.0, 1.0, 2.0, 3.0])
    for hint in (0, 1, 2, 5):
        assert lookup.locate_near(g, 4, 2.0, hint) == (2, 0.0)
    assert lookup.locate_near(g, 4, 3.0, 0) == (2, 1.0)
    assert lookup.interp1_row_near(g[None, :], g[None, :] * 10.0, np.array([4.0]), 0, 2.5, 0) == (25.0, 2)
