"""safeform.qp.solve against the KKT conditions computed here, and
safeform.geometry.signed_distance against hand-computed distances."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import safeform


def kkt_residual(H, f, A, b, x, lam):
    """Worst of stationarity, primal and dual feasibility and complementarity (rows only)."""
    stationarity = np.abs(H @ x + f - A.T @ lam).max()
    primal = max(0.0, (b - A @ x).max()) if len(b) else 0.0
    dual = max(0.0, (-lam).max()) if len(lam) else 0.0
    complementarity = np.abs(lam * (A @ x - b)).max() if len(b) else 0.0
    return max(stationarity, primal, dual, complementarity)


def brute_force(H, f, A, b):
    """The best feasible point over every active set whose equality-constrained KKT system
    solves: the QP's minimiser, found without the solver."""
    best = None
    m = len(b)
    for size in range(0, min(m, len(f)) + 1):
        for active in itertools.combinations(range(m), size):
            Aa = A[list(active)]
            kkt = np.block([[H, -Aa.T], [Aa, np.zeros((size, size))]])
            rhs = np.concatenate([-f, b[list(active)]])
            try:
                sol = np.linalg.solve(kkt, rhs)
            except np.linalg.LinAlgError:
                continue
            x = sol[: len(f)]
            if m and (A @ x - b).min() < -1e-9:
                continue
            value = 0.5 * x @ H @ x + f @ x
            if best is None or value < best[0] - 1e-12:
                best = (value, x)
    return best


def test_random_problems_meet_kkt_and_match_enumeration():
    rng = np.random.default_rng(3)
    solved = 0
    for _ in range(200):
        n = int(rng.integers(1, 4))
        m = int(rng.integers(0, 6))
        M = rng.normal(size=(n, n))
        H = M @ M.T + 0.5 * np.eye(n)
        f = rng.normal(size=n)
        A = rng.normal(size=(m, n))
        b = rng.normal(size=m)
        out = safeform.qp.solve(H, f, A if m else None, b if m else None)
        best = brute_force(H, f, A, b)
        if best is None:
            assert out["status"] == "infeasible"
            continue
        assert out["status"] == "solved"
        solved += 1
        x, lam = out["x"], out["row_multipliers"]
        assert kkt_residual(H, f, A, b, x, lam) < 1e-8
        np.testing.assert_allclose(x, best[1], atol=1e-7)
        assert out["objective"] == pytest.approx(best[0], rel=1e-9, abs=1e-9)
    assert solved > 100


def test_bounds_and_infeasibility():
    H = np.eye(2)
    out = safeform.qp.solve(H, [-3.0, -3.0], lo=[-1.0, -1.0], hi=[1.0, 2.0])
    assert out["status"] == "solved"
    np.testing.assert_allclose(out["x"], [1.0, 2.0], atol=1e-12)
    # x ≥ 1 and −x ≥ 0 cannot both hold.
    out = safeform.qp.solve(np.eye(1), [0.0], A=[[1.0], [-1.0]], b=[1.0, 0.0])
    assert out["status"] == "infeasible"


def test_mismatched_dimensions_raise():
    with pytest.raises(safeform.Error, match="n×n"):
        safeform.qp.solve(np.eye(3), [0.0, 0.0])
    with pytest.raises(safeform.Error, match="both or neither"):
        safeform.qp.solve(np.eye(2), [0.0, 0.0], A=[[1.0, 0.0]])
    with pytest.raises(safeform.Error, match="one entry per row"):
        safeform.qp.solve(np.eye(2), [0.0, 0.0], A=[[1.0, 0.0]], b=[1.0, 2.0])
    with pytest.raises(safeform.Error, match="lo and hi"):
        safeform.qp.solve(np.eye(2), [0.0, 0.0], lo=[0.0])


SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]


@pytest.mark.parametrize(
    "point,distance,closest,gradient",
    [
        ([3.0, 1.0], 1.0, [2.0, 1.0], [1.0, 0.0]),  # beside an edge
        ([3.0, 3.0], np.sqrt(2.0), [2.0, 2.0], [np.sqrt(0.5), np.sqrt(0.5)]),  # off a corner
        ([1.0, 0.5], -0.5, [1.0, 0.0], [0.0, -1.0]),  # inside, nearest the bottom edge
    ],
)
def test_signed_distance_by_hand(point, distance, closest, gradient):
    out = safeform.geometry.signed_distance(SQUARE, point)
    assert out["distance_m"] == pytest.approx(distance, abs=1e-12)
    np.testing.assert_allclose(out["closest_point_m"], closest, atol=1e-12)
    np.testing.assert_allclose(out["gradient"], gradient, atol=1e-12)


def test_signed_distance_gradient_is_the_finite_difference():
    rng = np.random.default_rng(5)
    triangle = [[0.0, 0.0], [1.5, 0.2], [0.4, 1.1]]
    h = 1e-6
    for _ in range(50):
        p = rng.uniform(-1.0, 2.0, size=2)
        g = safeform.geometry.signed_distance(triangle, p)["gradient"]
        fd = [
            (safeform.geometry.signed_distance(triangle, p + h * e)["distance_m"]
             - safeform.geometry.signed_distance(triangle, p - h * e)["distance_m"]) / (2 * h)
            for e in np.eye(2)
        ]
        np.testing.assert_allclose(g, fd, atol=1e-5)


def test_a_polygon_that_is_not_simple_raises():
    with pytest.raises(safeform.Error):
        safeform.geometry.signed_distance([[0, 0], [1, 1], [1, 0], [0, 1]], [0.5, 2.0])
    with pytest.raises(safeform.Error, match=r"\[K, 2\]"):
        safeform.geometry.signed_distance([0.0, 1.0, 2.0], [0.5, 2.0])
