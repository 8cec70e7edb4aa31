"""Linear programmes over clamped cubic B-splines: the tool of level 3's reach offset
(:mod:`ballast.level3.derived`) and of the reactive arm (:mod:`ballast.estop.responses`).

A trajectory is a clamped cubic B-spline (:class:`ClampedSpline`), so its value and
derivatives at any time are sparse rows times its coefficients, and every constraint of the
linearised ZMP, of a vehicle's limits or of rest at the ends is a linear inequality; a
:class:`LinearProgramme` assembles them by blocks of slack variables and solves with HiGHS
(``scipy.optimize.linprog``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.optimize import linprog

__all__ = ["ClampedSpline", "LinearProgramme", "worst_in_windows"]


def worst_in_windows(zmp: np.ndarray, valid, stride: int) -> np.ndarray:
    """(W,) int array: in each window of ``stride`` samples of ``zmp`` (N, 2), the sample
    closest to (or furthest beyond) the ``valid`` region's edge (NaN samples count as the
    origin), so that a programme's points do not miss a pulse narrower than their spacing."""
    stride = max(1, stride)
    inside = valid.signed_distance(np.nan_to_num(zmp))
    usable = len(inside) // stride * stride
    if usable == 0:
        return np.zeros(0, dtype=int)
    return stride * np.arange(usable // stride) + np.argmin(
        inside[:usable].reshape(-1, stride), axis=1)


@dataclass(frozen=True)
class ClampedSpline:
    """A function of time as a clamped cubic B-spline with uniform knots over ``[start, end]``:
    its value, rate and acceleration at any points and its jerk (piecewise constant) on each
    knot interval are sparse design matrices times its coefficients. Clamped ends: the first
    coefficient is the value at ``start``; fixing the first two, three or four at zero puts
    the value, its rate, acceleration and jerk at zero there (likewise the last ones)."""

    knots: np.ndarray  # (K + 4,) [s]
    jerk: sparse.csr_matrix  # (J, K): δ⃛ on each of the J knot intervals

    @classmethod
    def build(cls, end: float, spacing: float, start: float = 0.0) -> ClampedSpline:
        """Knots at most ``spacing`` [s] apart over ``[start, end]`` [s]."""
        intervals = max(4, int(np.ceil((end - start) / spacing)))
        inner = np.linspace(start, end, intervals + 1)
        knots = np.concatenate([[start] * 3, inner, [end] * 3])
        basis = cls(knots, sparse.csr_matrix((0, 0)))
        mids = 0.5 * (inner[1:] + inner[:-1])
        return cls(knots, basis._design(mids, 3))

    @property
    def size(self) -> int:
        return len(self.knots) - 4

    def _design(self, points: np.ndarray, derivative: int) -> sparse.csr_matrix:
        spline = BSpline(self.knots, np.eye(self.size), 3, extrapolate=False)
        if derivative:
            spline = spline.derivative(derivative)
        m = spline(points)
        return sparse.csr_matrix(np.where(np.abs(m) > 1e-14, m, 0.0))

    def design(self, points: np.ndarray) -> tuple[sparse.csr_matrix, ...]:
        """δ, δ̇ and δ̈ at ``points`` (M,) [s]: three (M, K) matrices."""
        return tuple(self._design(points, d) for d in range(3))

    def sample(self, coef: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """The function (or its ``derivative``) (N,) at times ``t`` [s], held outside."""
        spline = BSpline(self.knots, coef, 3, extrapolate=False)
        if derivative:
            spline = spline.derivative(derivative)
        return spline(np.clip(t, self.knots[0], self.knots[-1]))


class LinearProgramme:
    """A linear programme assembled by blocks of variables: rows ``A_coef c − s ≤ b`` where
    ``s`` is, per row, one variable of a named slack block (or none)."""

    def __init__(self, sizes: dict[str, int]):
        self.offsets, start = {}, 0
        for name, size in sizes.items():
            self.offsets[name] = (start, size)
            start += size
        self.n = start
        self.rows: list = []
        self.rhs: list = []

    def add(self, a_coef, b, slack: str | None = None, index=None,
            plus: tuple | None = None) -> None:
        """Rows ``a_coef @ coef − slack[index] (+ plus[1] of block plus[0]) ≤ b`` (``index``
        per row, default 0, 1, …; ``plus = (name, index)`` adds +1 entries likewise)."""
        a_coef = sparse.csr_matrix(a_coef)
        rows = a_coef.shape[0]
        k = self.offsets["coef"][1]
        cols, vals = [], []
        for name, idx, sign in ((slack, index, -1.0), *(((plus[0], plus[1], 1.0),)
                                                         if plus else ())):
            if name is None:
                continue
            start = self.offsets[name][0] - k
            cols.append(start + (np.arange(rows) if idx is None else np.asarray(idx)))
            vals.append(np.full(rows, sign))
        if cols:
            extra = sparse.csr_matrix((np.concatenate(vals), (np.tile(np.arange(rows), len(cols)),
                                                              np.concatenate(cols))),
                                      shape=(rows, self.n - k))
        else:
            extra = sparse.csr_matrix((rows, self.n - k))
        self.rows.append(sparse.hstack([a_coef, extra]).tocsr())
        self.rhs.append(np.asarray(b, dtype=float))

    def solve(self, costs: dict[str, float], bounds: list) -> np.ndarray | None:
        cost = np.zeros(self.n)
        for name, weight in costs.items():
            start, size = self.offsets[name]
            cost[start:start + size] = weight
        result = linprog(cost, A_ub=sparse.vstack(self.rows).tocsc(),
                         b_ub=np.concatenate(self.rhs), bounds=bounds, method="highs")
        return result.x if result.status == 0 else None
