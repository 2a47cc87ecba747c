"""Lawson-Hanson NNLS (controller_fmu/nnls.py): KKT conditions, agreement with scipy, iteration cap."""
import numpy as np
import pytest
import scipy.optimize

from controller_fmu.nnls import nnls, nnls_gram


def random_matrices(seed: int, count: int):
    """(E, f) of random shapes (m > k and m < k), rank-deficient, with duplicate and zero columns."""
    rng = np.random.default_rng(seed)
    for trial in range(count):
        k, m = rng.integers(1, 9), rng.integers(1, 12)
        E = rng.normal(size=(k, m))
        if trial % 3 == 0:
            rank = rng.integers(1, min(k, m) + 1)
            E = rng.normal(size=(k, rank)) @ rng.normal(size=(rank, m))
        if trial % 5 == 0:
            E[:, rng.integers(m)] = 0.0
        if trial % 7 == 0:
            E[:, -1] = E[:, 0]
        yield E, rng.normal(size=k) * 10 ** rng.uniform(-3, 3)


def kkt_violation(E, f, x) -> float:
    """Largest of: -x, the dual w = E^T (f - E x) and |w| on x > 0, scaled by ||e_j|| ||f||."""
    w = E.T @ (f - E @ x)
    scale = np.linalg.norm(E, axis=0) * np.linalg.norm(f) + 1e-300
    return max((-x).max(initial=0.0), (w / scale).max(), (np.abs(w) / scale)[x > 0].max(initial=0.0))


@pytest.mark.parametrize("seed", range(4))
def test_kkt_conditions_hold(seed):
    for E, f in random_matrices(seed, 300):
        result = nnls(E, f)
        assert result.converged
        assert result.x.min() >= 0.0
        assert kkt_violation(E, f, result.x) <= 1e-10


@pytest.mark.parametrize("seed", range(2))
def test_residual_agrees_with_scipy(seed):
    for E, f in random_matrices(100 + seed, 300):
        reference = scipy.optimize.nnls(E, f)[1]
        assert abs(nnls(E, f).rnorm - reference) <= 1e-8 * np.linalg.norm(f)


def test_full_rank_solution_agrees_with_scipy():
    rng = np.random.default_rng(7)
    for _ in range(200):
        E, f = rng.normal(size=(8, 5)), rng.normal(size=8)
        np.testing.assert_allclose(nnls(E, f).x, scipy.optimize.nnls(E, f)[0], atol=1e-10)


def test_known_solution():
    E = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    result = nnls(E, np.array([2.0, -1.0, 1.0]))
    np.testing.assert_allclose(result.x, [1.5, 0.0])
    assert result.rnorm == pytest.approx(np.sqrt(1.5))


def test_zero_matrix_and_negative_f_give_zero():
    assert not nnls(np.zeros((3, 2)), np.ones(3)).x.any()
    assert not nnls(np.eye(3), -np.ones(3)).x.any()


def test_iteration_cap_stops_without_converging():
    rng = np.random.default_rng(3)
    E, f = rng.normal(size=(5, 8)), rng.normal(size=5)
    assert nnls(E, f).iterations > 1
    capped = nnls(E, f, max_iter=1)
    assert not capped.converged and capped.iterations == 1


def test_warm_start_reaches_the_same_residual():
    rng = np.random.default_rng(4)
    for _ in range(200):
        E, f = rng.normal(size=(5, 8)), rng.normal(size=5)
        gram, etf = (E.T @ E).tolist(), (E.T @ f).tolist()
        cold = nnls_gram(gram, etf, float(np.linalg.norm(f)))
        start = list(rng.choice(8, rng.integers(1, 5), replace=False))
        warm = nnls_gram(gram, etf, float(np.linalg.norm(f)), start=start)
        assert warm[3]
        np.testing.assert_allclose(np.linalg.norm(E @ warm[0] - f), np.linalg.norm(E @ cold[0] - f), atol=1e-12)
