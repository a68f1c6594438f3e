"""Hand-written table lookups for the numba core: plain floats in, plain floats out.

Grids are strictly increasing 1-D arrays (regular or not); a query outside a
grid is held at the end value (no extrapolation). A lookup allocates nothing:
:func:`locate` finds the cell by bisection; :func:`locate_near` and
:func:`locate_row_near` walk to it from a cell the caller remembers (the step
loop's operating points move a cell or less a step, so the walk is a
comparison or two) and return exactly what :func:`locate` returns; :func:`locate_spaced`
walks from the cell an evenly spaced grid's spacing gives (the shift decision's lookups, which
have no last cell), and :func:`same_grid` tells when two tables' axes are equal bit for bit, so
that one lookup serves both.

Each is a plain compiled function, not inlined by numba (``inline="always"``) and
compiled without reference counting (``_nrt=False``: it allocates nothing). LLVM
inlines them into the step loop when it optimises the linked module, so a run takes
the same time, while numba's front end types each once per signature instead of once
per call site (the loop has about thirty): the compile took 18.6-18.8 s of CPU with
them inlined by numba and 13.6-15.3 s without (``docs/simulator.md``, "Speed").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

#: 1 as an unsigned index: ``_u(i) + _ONE`` stays unsigned (an int64 literal would make numba add in float64)
_ONE = np.uint64(1)


@njit(cache=True, inline="always")
def _u(i):
    """``i`` (an index known to be >= 0) as an unsigned integer, to index an array with.

    numba wraps a signed index around (``a[-1]`` is the last element): every read with one costs a
    compare and a conditional add on each axis, and the step loop makes some two hundred such reads.
    An unsigned index has no negative values to wrap, so none is emitted; the element read, and
    so every result, is the same. Counted with ``bench/step_instructions.py``: 2,481 -> 2,179
    instructions an audited step, 1,546 -> 1,303 a bare one (``docs/simulator.md``, "Speed").
    """
    return uint64(i)


@njit(cache=True, error_model="numpy", _nrt=False)
def locate(grid, n, x):
    """Cell index ``i`` and fraction ``f`` of ``x`` in ``grid[:n]``, clamped to the ends.

    Notes
    -----
    :math:`x \\approx g_i + f (g_{i+1} - g_i)` with :math:`0 \\le f \\le 1`.
    """
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if grid[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@njit(cache=True, error_model="numpy", _nrt=False)
def locate_near(grid, n, x, i):
    """:func:`locate`, the cell walked to from cell ``i >= 0`` (the caller's last answer for this grid).

    Notes
    -----
    Returns the same ``(i, f)`` as :func:`locate` for every ``x``: the ends are the
    same two tests, and inside the grid the walk stops at the largest ``i`` with
    ``grid[i] <= x``, the cell bisection converges to (``x`` equal to a node gives
    that node's cell with ``f = 0``). A NaN ``x`` walks down to cell 0, as bisection
    ends there.
    """
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    if i > n - 2:
        i = n - 2
    while i > 0 and not grid[_u(i)] <= x:
        i -= 1
    # grid[n - 1] > x here: the walk up stops at n - 2 at the latest
    while grid[_u(i) + _ONE] <= x:
        i += 1
    u = _u(i)
    return i, (x - grid[u]) / (grid[u + _ONE] - grid[u])


@njit(cache=True, error_model="numpy", _nrt=False)
def locate_spaced(grid, n, x):
    """:func:`locate`, the cell guessed from the grid's mean spacing and walked to from there (:func:`locate_near`).

    Notes
    -----
    On an evenly spaced grid the guess :math:`\\lfloor (n - 1)(x - g_0)/(g_{n-1} - g_0) \\rfloor` is the
    cell or, by rounding, its neighbour, so the walk is a comparison or two where bisection takes
    :math:`\\log_2 n` branches that cannot be predicted; on any other grid it is a starting cell like
    any other. The answer is :func:`locate`'s for every ``x`` (the walk's, whatever the guess); a NaN
    ``x`` starts from the last cell and walks down to cell 0, as bisection ends there.
    """
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    h = (x - grid[0]) / (grid[n - 1] - grid[0]) * (n - 1)
    return locate_near(grid, n, x, int(h) if h < n - 2 else n - 2)


@njit(cache=True, error_model="numpy", _nrt=False)
def locate_row_near(grid2, row, n, x, i):
    """:func:`locate_near` on row ``row`` of padded grids ``grid2`` (valid length ``n``), without a row view."""
    r = _u(row)
    if x <= grid2[r, 0]:
        return 0, 0.0
    if x >= grid2[r, _u(n - 1)]:
        return n - 2, 1.0
    if i > n - 2:
        i = n - 2
    while i > 0 and not grid2[r, _u(i)] <= x:
        i -= 1
    while grid2[r, _u(i) + _ONE] <= x:
        i += 1
    u = _u(i)
    return i, (x - grid2[r, u]) / (grid2[r, u + _ONE] - grid2[r, u])


@njit(cache=True, error_model="numpy", _nrt=False)
def same_grid(a, b):
    """Whether grids ``a`` and ``b`` are the same numbers bit for bit (length, values, signs of zeros).

    Notes
    -----
    :func:`locate` and :func:`locate_near` read nothing of a grid but its values, so on two such
    grids they return the same ``(i, f)`` for every query: one lookup then serves both (the
    transmission's tables measured on common axes). NaN is never the same (a grid has none).
    """
    if a.shape[0] != b.shape[0]:
        return False
    for k in range(a.shape[0]):
        if not (a[k] == b[k] and math.copysign(1.0, a[k]) == math.copysign(1.0, b[k])):
            return False
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def at(values, i, f):
    """Value of a 1-D table at a located point: ``values[i] + f (values[i+1] − values[i])``."""
    u = _u(i)
    return values[u] + f * (values[u + _ONE] - values[u])


@njit(cache=True, error_model="numpy", _nrt=False)
def at2(z, i, fx, j, fy):
    """Value of a 2-D table at located points ``(i, fx)``, ``(j, fy)`` (bilinear)."""
    a, b = _u(i), _u(j)
    a1, b1 = a + _ONE, b + _ONE
    z0 = z[a, b] + fy * (z[a, b1] - z[a, b])
    z1 = z[a1, b] + fy * (z[a1, b1] - z[a1, b])
    return z0 + fx * (z1 - z0)


@njit(cache=True, error_model="numpy", _nrt=False)
def at3(z, k, i, fx, j, fy):
    """Value of the slice ``z[k]`` of a 3-D table at located points (as :func:`bilinear3`)."""
    c, a, b = _u(k), _u(i), _u(j)
    a1, b1 = a + _ONE, b + _ONE
    z0 = z[c, a, b] + fy * (z[c, a, b1] - z[c, a, b])
    z1 = z[c, a1, b] + fy * (z[c, a1, b1] - z[c, a1, b])
    return z0 + fx * (z1 - z0)


@njit(cache=True, error_model="numpy", _nrt=False)
def interp1(grid, values, x):
    """Linear interpolation of ``values`` on ``grid`` at ``x``, held at the ends."""
    i, f = locate(grid, grid.shape[0], x)
    return values[i] + f * (values[i + 1] - values[i])


@njit(cache=True, error_model="numpy", _nrt=False)
def interp1_row(grid2, values2, lens, row, x):
    """Linear interpolation on row ``row`` of padded curves (valid length ``lens[row]``)."""
    n = int(lens[row])
    i, f = locate(grid2[row], n, x)
    return values2[row, i] + f * (values2[row, i + 1] - values2[row, i])


@njit(cache=True, error_model="numpy", _nrt=False)
def bilinear(gx, gy, z, x, y):
    """Bilinear interpolation of ``z[ix, iy]`` at ``(x, y)``, held at the grid's edges.

    Notes
    -----
    :math:`z = (1-f_x)(1-f_y) z_{00} + f_x (1-f_y) z_{10} + (1-f_x) f_y z_{01} + f_x f_y z_{11}`;
    exact at the nodes and for any function bilinear within a cell.
    """
    i, fx = locate(gx, gx.shape[0], x)
    j, fy = locate(gy, gy.shape[0], y)
    z0 = z[i, j] + fy * (z[i, j + 1] - z[i, j])
    z1 = z[i + 1, j] + fy * (z[i + 1, j + 1] - z[i + 1, j])
    return z0 + fx * (z1 - z0)


@njit(cache=True, error_model="numpy", _nrt=False)
def bilinear3(gx, gy, z, k, x, y):
    """:func:`bilinear` on the slice ``z[k]`` of a 3-D table."""
    i, fx = locate(gx, gx.shape[0], x)
    j, fy = locate(gy, gy.shape[0], y)
    z0 = z[k, i, j] + fy * (z[k, i, j + 1] - z[k, i, j])
    z1 = z[k, i + 1, j] + fy * (z[k, i + 1, j + 1] - z[k, i + 1, j])
    return z0 + fx * (z1 - z0)


@njit(cache=True, error_model="numpy", _nrt=False)
def slope(grid, values, i, x):
    """Slope of a 1-D table in the located cell ``i`` of ``x``; 0 outside the grid (held ends)."""
    if x > grid[0] and x < grid[grid.shape[0] - 1]:
        u = _u(i)
        return (values[u + _ONE] - values[u]) / (grid[u + _ONE] - grid[u])
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def interp1_row_near(grid2, values2, lens, row, x, i):
    """:func:`interp1_row`, the cell walked to from cell ``i``; returns ``(value, cell)``."""
    i, f = locate_row_near(grid2, row, int(lens[_u(row)]), x, i)
    r, u = _u(row), _u(i)
    return values2[r, u] + f * (values2[r, u + _ONE] - values2[r, u]), i

