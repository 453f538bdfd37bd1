"""Cubic B-splines with not-a-knot ends: numpy for the coefficients, JAX or numpy for evaluation."""

import jax.numpy as jnp
import numpy as np


def not_a_knot(x: np.ndarray) -> np.ndarray:
    """Not-a-knot cubic knots for data sites `x`: x0 and x_last four times, no knot at x1, x_{m-2}."""
    return np.concatenate([[x[0]] * 4, x[2:-2], [x[-1]] * 4])


def basis(knots, x, xp=jnp, step=None):
    """(span i, the four cubic B-splines B_{i-3..i} at x) by Cox-de Boor; `x` is clamped to the
    knot range (callers check the range first). With `step`, the data sites are uniform with that
    spacing, and the span is found by arithmetic instead of a search."""
    m = knots.shape[0]
    x = xp.clip(x, knots[0], knots[-1])
    if step is None:
        i = xp.clip(xp.searchsorted(knots, x, side="right") - 1, 3, m - 5)
    else:  # cell j of the sites lies in span j + 2 (the two end spans are two cells wide)
        i = xp.clip(xp.floor((x - knots[0]) / step).astype(int) + 2, 3, m - 5)
    values = [xp.ones_like(x)]
    left, right = [], []
    for j in range(1, 4):
        left.append(x - knots[i + 1 - j])
        right.append(knots[i + j] - x)
        saved = xp.zeros_like(x)
        new = []
        for r in range(j):
            temp = values[r] / (right[r] + left[j - r - 1])
            new.append(saved + right[r] * temp)
            saved = left[j - r - 1] * temp
        new.append(saved)
        values = new
    return i, xp.stack(values)


def interpolate(x: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The B-spline coefficients of the not-a-knot cubic through `values` (first axis along the
    sites; any trailing shape) at the sites `x`."""
    return solve_banded(collocation(x), values)


def solve_banded(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """`a⁻¹ b` for a collocation matrix `a` (square), by Gaussian elimination within its band and
    without pivoting. A B-spline collocation matrix whose sites satisfy Schoenberg-Whitney is
    totally positive, and for such matrices elimination without pivoting is stable (de Boor, *A
    Practical Guide to Splines*, ch. XIII). Each step touches only the band (at most 3 rows below
    the pivot and 3 columns right of it for cubics), so a table's 1000-site axes take
    milliseconds where a dense solve takes a tenth of a second."""
    rows, cols = np.nonzero(a)
    below, above = int(np.max(rows - cols, initial=0)), int(np.max(cols - rows, initial=0))
    a = np.array(a, dtype=float)
    x = np.array(b, dtype=float).reshape(a.shape[0], -1)
    m = a.shape[0]
    for j in range(m - 1):
        lower, right = slice(j + 1, min(j + 1 + below, m)), slice(j, min(j + 1 + above, m))
        factor = a[lower, j] / a[j, j]
        a[lower, right] -= factor[:, None] * a[j, right]
        x[lower] -= factor[:, None] * x[j]
    for j in range(m - 1, -1, -1):
        right = slice(j + 1, min(j + 1 + above, m))
        x[j] = (x[j] - a[j, right] @ x[right]) / a[j, j]
    return x.reshape(np.shape(b))


def evaluate(knots, coefficients, x, xp=jnp, step=None):
    """The cubic spline with 1-D B-spline `coefficients` on `knots` at `x` (`step` as for
    `basis`)."""
    i, b = basis(knots, x, xp=xp, step=step)
    rows = coefficients[i[..., None] - 3 + np.arange(4)]
    return xp.sum(xp.moveaxis(b, 0, -1) * rows, axis=-1)


def collocation(x: np.ndarray) -> np.ndarray:
    """The matrix A[k, j] = B_j(x_k) of the not-a-knot cubic spline on sites x."""
    return _basis_matrix(not_a_knot(x), x)


def _basis_matrix(knots: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The matrix A[k, j] = B_j(points_k) of the cubic B-splines on `knots` (numpy, vectorised)."""
    i, b = basis(knots, points, xp=np)  # (points,), (4, points)
    a = np.zeros((points.size, knots.size - 4))
    rows = np.arange(points.size)[:, None]
    a[rows, i[:, None] - 3 + np.arange(4)] = b.T
    return a


def cell_polynomials(x: np.ndarray, coefficients: np.ndarray) -> np.ndarray:
    """The not-a-knot spline on sites `x` with B-spline `coefficients` (first axis) as one cubic
    per cell in power form: `p[c, ..., d]` with s(x_c + t·(x_{c+1} - x_c)) = Σ_d p[c, ..., d]·t^d,
    0 ≤ t ≤ 1 (exact: each cell holds one cubic piece)."""
    # The interior of each cell, so that the span is this cell's piece even at t = 0, 1.
    t = np.clip(np.array([0.0, 1 / 3, 2 / 3, 1.0]), 1e-9, 1 - 1e-9)
    points = x[:-1, None] + t * np.diff(x)[:, None]  # (cells, 4)
    # The four nonzero B-splines at each point (one span per cell), and the coefficients they weigh.
    i, b = basis(not_a_knot(x), points, xp=np)  # (cells, 4), (4 splines, cells, 4 points)
    rows = coefficients[i[:, 0, None] - 3 + np.arange(4)]  # (cells, 4 splines, ...)
    # Power-form coefficient d of cell c = Σ_t inverse[d, t] Σ_r b[r, c, t] rows[c, r].
    weights = np.einsum("dt,rct->cdr", np.linalg.inv(np.vander(t, 4, increasing=True)), b)
    return np.einsum("cdr,cr...->c...d", weights, rows)
