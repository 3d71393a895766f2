"""safeform's dense QP solver (Goldfarb–Idnani), the one every controller calls."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from . import _safeform


def _vector(v: Optional[ArrayLike]) -> Optional[np.ndarray]:
    return None if v is None else np.asarray(v, dtype=float).reshape(-1)


def solve(
    H: ArrayLike,
    f: ArrayLike,
    A: Optional[ArrayLike] = None,
    b: Optional[ArrayLike] = None,
    lo: Optional[ArrayLike] = None,
    hi: Optional[ArrayLike] = None,
) -> dict[str, Any]:
    """Minimises ½ xᵀHx + fᵀx subject to A x ≥ b and lo ≤ x ≤ hi (H symmetric positive definite).

    A is [m, n] with b of length m (both or neither); lo and hi have length n or are None, with
    ±inf for a free side. Returns a dict: "status" ("solved", "infeasible", "max_iterations",
    "invalid_input"), "x", "row_multipliers" (λ ≥ 0), "bound_multipliers" (z), "iterations",
    "kkt_residual" and "objective". Infeasibility is a status, not an exception; dimensions that
    disagree raise safeform.Error.
    """
    f_vec = _vector(f)
    A_mat = None if A is None else np.atleast_2d(np.asarray(A, dtype=float))
    out = _safeform._solve_qp(np.asarray(H, dtype=float), f_vec, A_mat, _vector(b), _vector(lo), _vector(hi))
    for key in ("x", "row_multipliers", "bound_multipliers"):
        out[key] = np.asarray(out[key], dtype=float)
    return out
