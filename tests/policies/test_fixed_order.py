"""The spatial queue's matrix products sum in a fixed order (the same bits on every host)."""

from __future__ import annotations

import numpy as np
import pytest

from policies.spatial_queue import allocator as spatial_queue
from policies.spatial_queue.allocator import FIXED_ORDER_MAX, fixed_order_matmul, task_scores


def sequential_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` with each entry summed term by term in index order, in Python floats."""
    out = np.zeros((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            total = 0.0
            for t in range(a.shape[1]):
                total += float(a[i, t]) * float(b[t, j])
            out[i, j] = total
    return out


@pytest.mark.parametrize("shape", [(20, 24, 24), (5, 7, 7), (1, 30, 3), (3, 0, 4)])
def test_products_are_summed_term_by_term_in_index_order(shape):
    m, k, n = shape
    rng = np.random.default_rng(k)
    a, b = rng.random((m, k)), rng.random((k, n))
    got = fixed_order_matmul(a, b)
    assert got.shape == (m, n)
    assert got.tobytes() == sequential_product(a, b).tobytes()


class _CountsMatmul(np.ndarray):
    """An array that counts its ``@`` products (the BLAS route)."""

    calls = 0

    def __matmul__(self, other):
        type(self).calls += 1
        return np.asarray(self) @ other


def test_large_products_go_to_blas(monkeypatch):
    rng = np.random.default_rng(1)
    a, b = rng.random((4, 5)), rng.random((5, 6))
    spy = a.view(_CountsMatmul)
    _CountsMatmul.calls = 0
    fixed_order_matmul(spy, b)  # 120 multiply-adds: the fixed order, no BLAS
    assert _CountsMatmul.calls == 0
    monkeypatch.setattr(spatial_queue, "FIXED_ORDER_MAX", 10)
    got = fixed_order_matmul(spy, b)
    assert _CountsMatmul.calls == 1
    assert np.asarray(got).tobytes() == (a @ b).tobytes()
    assert FIXED_ORDER_MAX >= 20 * 24 * 24  # every thesis world sums in the fixed order


def test_scores_of_both_matrix_readings_use_the_fixed_order():
    rng = np.random.default_rng(5)
    robots, tasks = rng.uniform(-9, 9, (20, 2)), rng.uniform(-9, 9, (24, 2))
    V = spatial_queue.state_vector(robots, tasks)
    shared = sequential_product(V, spatial_queue.transition_matrix(tasks)) + V
    assert task_scores(robots, tasks).tobytes() == shared.tobytes()
    own = rng.random((20, 24)) > 0.3  # each robot its own matrix
    V = np.where(own, V, 0.0)
    W = spatial_queue.task_inverse_distances(tasks)
    D = sequential_product(own.astype(float), W)
    X = np.divide(V, D, out=np.zeros_like(V), where=D > 0)
    mixed = np.where(own, sequential_product(X, W) + V, 0.0)
    assert task_scores(robots, tasks, own).tobytes() == mixed.tobytes()
