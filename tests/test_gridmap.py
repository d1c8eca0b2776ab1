"""map_eval (buffers, threads on large grids) against CasADi's plain mapped call."""

import casadi as ca
import numpy as np
import pytest

from tens_ocp.gridmap import THREAD_MIN_POINTS, map_eval


def _reference(fn: ca.Function, *args: np.ndarray) -> list[np.ndarray]:
    """Point-by-point evaluation with DM outputs (independent of the mapped call)."""
    per_point = [fn.call([ca.DM(a[j]) for a in args]) for j in range(args[0].shape[0])]
    return [np.stack([np.array(out[k]) for out in per_point]) for k in range(fn.n_out())]


@pytest.mark.parametrize("N", [1, 7, THREAD_MIN_POINTS + 3])
def test_matches_pointwise_evaluation_with_sparse_and_matrix_outputs(N):
    """A sparse (structurally zero) entry, a matrix output and two inputs: the buffer path
    scatters nonzeros back into place; every entry must equal the point-by-point DM value
    exactly (same SX instructions, so bit-for-bit)."""
    x, y = ca.SX.sym("x", 2), ca.SX.sym("y")
    sparse = ca.SX(2, 2)  # 2x2 with two structural zeros
    sparse[0, 0], sparse[1, 1] = x[0] * y, ca.sin(x[1])
    fn = ca.Function("f", [x, y], [sparse, ca.horzcat(x[0], y, x[1] ** 2)])
    assert fn.nnz_out(0) < fn.numel_out(0)
    rng = np.random.default_rng(0)
    X, Y = rng.normal(size=(N, 2)), rng.normal(size=N)
    got = map_eval(fn, X, Y)
    ref = _reference(fn, X, Y)
    assert [g.shape for g in got] == [(N, 2, 2), (N, 1, 3)]
    for g, r in zip(got, ref):
        np.testing.assert_array_equal(g, r)


def test_repeated_calls_do_not_share_results():
    """The cached buffers are reused: an earlier result must not change with a later call."""
    s = ca.SX.sym("s")
    fn = ca.Function("f", [s], [ca.vertcat(s, 2 * s)])
    a = map_eval(fn, np.arange(300.0))[0]
    b = map_eval(fn, -np.arange(300.0))[0]
    np.testing.assert_array_equal(a[:, 1, 0], 2 * np.arange(300.0))
    np.testing.assert_array_equal(b[:, 1, 0], -2 * np.arange(300.0))


@pytest.mark.parametrize("N", [1, 4, THREAD_MIN_POINTS + 3])
def test_map_scalar_matches_pointwise_evaluation(N):
    """map_scalar (one scalar input, one column output) against the point-by-point DM
    evaluation: the same numbers bit for bit, in (N, rows) layout."""
    from tens_ocp.gridmap import map_scalar

    s = ca.SX.sym("s")
    fn = ca.Function("g", [s], [ca.vertcat(s ** 2, ca.cos(s), 3.0 * s)])
    x = np.random.default_rng(1).normal(size=N)
    got = map_scalar(fn, x)
    ref = _reference(fn, x)[0][:, :, 0]
    assert got.shape == (N, 3)
    assert np.array_equal(got, ref)
