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


@st.composite
def _spaced_case(draw):
    """An evenly spaced grid as the tables' axes are written (``arange``, ``linspace``: spacings
    within rounding of each other), or an uneven one; a query inside, on a node, outside or NaN."""
    n = draw(st.integers(2, 300))
    start = draw(st.floats(min_value=-1e3, max_value=1e3))
    step = draw(st.sampled_from([0.01, 0.1, 5.0, 50.0, 250.0, 1.0 / 3.0]))
    kind = draw(st.sampled_from(["arange", "linspace", "uneven"]))
    if kind == "arange":
        g = start + step * np.arange(n)
    elif kind == "linspace":
        g = np.linspace(start, start + step * (n - 1), n)
    else:
        g = _grid(start, draw(_steps))
    g = np.unique(g)
    if g.shape[0] < 2:
        g = np.array([start, start + 1.0])
    where = draw(st.sampled_from(["inside", "node", "outside", "nan"]))
    if where == "inside":
        x = draw(st.floats(min_value=float(g[0]), max_value=float(g[-1])))
    elif where == "node":
        k = draw(st.integers(0, g.shape[0] - 1))
        x = float(g[k]) if draw(st.booleans()) else float(np.nextafter(g[k], draw(st.sampled_from([-np.inf, np.inf]))))
    elif where == "outside":
        x = draw(st.sampled_from([float(g[0]) - 1.0, float(g[-1]) + 1.0, -math.inf, math.inf]))
    else:
        x = math.nan
    return g, x


@settings(max_examples=600, deadline=None)
@given(_spaced_case())
def test_locate_spaced_is_the_bisection(case):
    """Expected: ``locate`` (the bisection the shift decision's lookups used), for nodes, their
    neighbouring floats (where the guess from the spacing rounds to the wrong cell), ends and NaN."""
    grid, x = case
    n = grid.shape[0]
    assert _same(lookup.locate_spaced(grid, n, x), lookup.locate(grid, n, x))


def test_locate_spaced_at_every_node_and_between_of_an_arange_axis():
    """Hand case: the engine map's speed axis 550, 600, ..., 6850 rpm (``arange``): every node, the
    floats either side of it and the cells' middles give bisection's cell and fraction."""
    g = np.arange(550.0, 6851.0, 50.0)
    n = g.shape[0]
    xs = np.concatenate([g, np.nextafter(g, -np.inf), np.nextafter(g, np.inf), 0.5 * (g[:-1] + g[1:])])
    for x in xs:
        assert _same(lookup.locate_spaced(g, n, float(x)), lookup.locate(g, n, float(x))), x


def test_a_node_is_its_own_cell_with_zero_fraction():
    """Hand case: on grid (0, 1, 2, 3) the node 2 is cell 2 with f = 0 from below and above, the
    last node cell 2 with f = 1; values 10 x the grid read 25 at 2.5 (cell 2)."""
    g = np.array([0.0, 1.0, 2.0, 3.0])
    for hint in (0, 1, 2, 5):
        assert lookup.locate_near(g, 4, 2.0, hint) == (2, 0.0)
    assert lookup.locate_near(g, 4, 3.0, 0) == (2, 1.0)
    assert lookup.interp1_row_near(g[None, :], g[None, :] * 10.0, np.array([4.0]), 0, 2.5, 0) == (25.0, 2)


# ---------------------------------------------------------------- grids shared by two tables

def test_same_grid_is_equality_bit_for_bit():
    """Hand cases: a copy is the same grid; one node moved by one ulp, one node fewer, or a zero of
    the other sign is not (``locate``'s fraction at that node could differ in sign)."""
    g = np.array([-2.0, 0.0, 250.0, 500.0, 750.0])
    assert lookup.same_grid(g, g.copy())
    for k in range(g.shape[0]):
        moved = g.copy()
        moved[k] = np.nextafter(moved[k], np.inf)
        assert not lookup.same_grid(g, moved), k
    assert not lookup.same_grid(g, g[:-1]) and not lookup.same_grid(g[:-1], g)
    signed = g.copy()
    signed[1] = -0.0
    assert not lookup.same_grid(g, signed)


@settings(max_examples=200, deadline=None)
@given(_case())
def test_a_lookup_on_the_same_grid_serves_both(case):
    """Expected: the lookup on the other array itself (the loop reuses the first's cell)."""
    grid, x, hint = case
    n = grid.shape[0]
    if n < 2:
        return
    other = grid.copy()
    assert lookup.same_grid(grid, other)
    assert _same(lookup.locate_near(grid, n, x, hint), lookup.locate_near(other, n, x, hint))


def _refined(grid, table, axis):
    """``grid`` with a node added in every cell's middle, and ``table`` (linear along ``axis``) there:
    the same piecewise-linear surface on a grid that is not the other tables' (synthetic truth)."""
    mid = 0.5 * (grid[:-1] + grid[1:])
    fine = np.sort(np.concatenate([grid, mid]))
    lo = np.take(table, range(grid.shape[0] - 1), axis=axis)
    hi = np.take(table, range(1, grid.shape[0]), axis=axis)
    parts = [np.take(table, [0], axis=axis)]
    for k in range(grid.shape[0] - 1):
        parts.append(0.5 * (np.take(lo, [k], axis=axis) + np.take(hi, [k], axis=axis)))
        parts.append(np.take(hi, [k], axis=axis))
    return np.ascontiguousarray(fine), np.ascontiguousarray(np.concatenate(parts, axis=axis))


def test_the_loop_reads_each_table_on_its_own_grid_when_the_axes_differ(tmp_path):
    """The step loop shares one lookup between the spin-loss, efficiency and pump tables only where
    their axes are the same (``lookup.same_grid``). Each of the spin loss's speed and pressure axes
    and the efficiency's speed axis, refined in turn to a grid of its own carrying the same
    piecewise-bilinear surface, must give the run of the shared axes to rounding (expected value:
    that run); a table read at another table's cell would not (the runs part by percent)."""
    import simfixtures as fx
    from simulate import core, inputs
    from simulate.params import SimulationParameters

    p = SimulationParameters()
    model = inputs.load_derived(fx.write_derived(tmp_path), fx.SETUP, p).model(fx.SETUP, "heavy", p)
    assert lookup.same_grid(model.sp_n, model.pu_n) and lookup.same_grid(model.ef_n, model.pu_n)
    assert lookup.same_grid(model.sp_p, model.pu_p)
    # the fixture's efficiency is flat in speed: tilt it, so that a cell read wrong shows
    model = model._replace(ef=np.ascontiguousarray(model.ef * (1.0 - 0.1 * model.ef_n[None, :, None] / model.ef_n[-1])))
    t = np.arange(0.0, 121.0)
    sched = np.clip(np.minimum(t * 0.6, (120.0 - t) * 0.6), 0.0, 25.0)  # a launch to 25 m/s and a stop
    bounds = np.array([0.0, 120.0])
    opts = core.default_options(trace_every=100)
    base, _ = core.run(model, sched, 1.0, bounds, opts)
    sp_n, sp = _refined(model.sp_n, model.sp, 2)
    sp_p, sp2 = _refined(model.sp_p, model.sp, 1)
    ef_n, ef = _refined(model.ef_n, model.ef, 1)
    for changed in ({"sp_n": sp_n, "sp": sp}, {"sp_p": sp_p, "sp": sp2}, {"ef_n": ef_n, "ef": ef}):
        acc, _ = core.run(model._replace(**changed), sched, 1.0, bounds, opts)
        np.testing.assert_allclose(acc, base, rtol=1e-9, atol=1e-6, err_msg=", ".join(changed))
