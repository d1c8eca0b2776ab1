"""Evaluate CasADi Functions over a whole grid with ``Function.map``.

CasADi's mapped functions concatenate their outputs horizontally: an output of shape
(r, c) at N points comes back as an (r, c·N) matrix. :func:`map_eval` undoes that and
returns numpy arrays with the grid as the leading axis.

Mapped functions are cached per (function, N), so a solver that evaluates the same grid
repeatedly builds them once. They are called through CasADi's buffer interface
(``Function.buffer``: the inputs and outputs are numpy arrays, no ``DM`` in between) and,
on grids of at least ``THREAD_MIN_POINTS`` points, split over ``THREADS`` threads
(``map(N, "thread", k)``; every point is independent, so the numbers are the same as a
serial evaluation). Measured on the 12-coordinate helix-mcmp path dynamics at N = 1000 on a
2-core machine: 0.098 s serial with ``DM`` conversion, 0.047 s threaded through buffers.
"""

from __future__ import annotations

import os
import threading
from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["map_eval", "map_scalar", "point_eval", "THREADS", "THREAD_MIN_POINTS"]

THREADS = max(1, min(os.cpu_count() or 1, 4))
"""Threads of a mapped evaluation on a large grid (the machine's cores, at most 4)."""
THREAD_MIN_POINTS = 256
"""Smallest grid that is split over threads (below it, starting the threads costs more)."""


class _Mapped:
    """A mapped Function with its numpy input and output buffers (one per (fn, N))."""

    def __init__(self, fn: ca.Function, N: int) -> None:
        threaded = THREADS > 1 and N >= THREAD_MIN_POINTS
        self.fn = fn.map(N, "thread", THREADS) if threaded else fn.map(N)
        self.lock = threading.Lock()  # the buffers are shared by every call
        self.buffer = None
        if not hasattr(self.fn, "buffer") or any(
                self.fn.nnz_in(i) != self.fn.numel_in(i) for i in range(self.fn.n_in())):
            return  # older CasADi, or a sparse input: the plain call
        self.buffer, self._eval = self.fn.buffer()
        self.args = [np.empty(self.fn.nnz_in(i)) for i in range(self.fn.n_in())]
        self.res = [np.empty(self.fn.nnz_out(i)) for i in range(self.fn.n_out())]
        for i, a in enumerate(self.args):
            self.buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buffer.set_res(i, memoryview(r))
        # column-major positions of each output's nonzeros (None: dense)
        self.where = [None if self.fn.nnz_out(i) == self.fn.numel_out(i) else
                      np.asarray(self.fn.sparsity_out(i).find(), np.int64) for i in range(self.fn.n_out())]

    def __call__(self, cols: list[np.ndarray]) -> list[np.ndarray]:
        """Outputs as column-major flat arrays of the (r, c·N) mapped shape."""
        if self.buffer is None:
            outs = self.fn(*cols)
            outs = outs if isinstance(outs, (list, tuple)) else [outs]
            return [np.asarray(o, float).ravel(order="F") for o in outs]
        with self.lock:
            for a, c in zip(self.args, cols):
                a[:] = c.ravel(order="F")
            self._eval()
            out = []
            for i, (r, where) in enumerate(zip(self.res, self.where)):
                if where is None:
                    out.append(r.copy())
                else:
                    dense = np.zeros(self.fn.numel_out(i))
                    dense[where] = r
                    out.append(dense)
            return out


@lru_cache(maxsize=256)
def _mapped(fn: ca.Function, N: int) -> _Mapped:
    return _Mapped(fn, N)


def map_eval(fn: ca.Function, *args: np.ndarray) -> list[np.ndarray]:
    """Evaluate ``fn`` at N grid points.

    Parameters
    ----------
    fn : casadi.Function
        Function whose inputs are column vectors (or scalars).
    *args : ndarray, shape (N, k_i) or (N,)
        Inputs with the grid along the first axis.

    Returns
    -------
    list of ndarray
        One array per output, shape (N, r, c) for an (r, c) output.
    """
    arrs = [np.asarray(a, float) for a in args]
    N = arrs[0].shape[0]
    cols = [a.reshape(N, -1).T for a in arrs]
    flat = _mapped(fn, N)(cols)
    result = []
    for k, o in enumerate(flat):
        r, c = fn.size_out(k)
        # column j·N... of the (r, c·N) matrix is point j // c, column j % c
        result.append(np.ascontiguousarray(o.reshape(N, c, r).transpose(0, 2, 1)))
    return result


def map_scalar(fn: ca.Function, x: np.ndarray) -> np.ndarray:
    """``fn`` of one scalar input and one dense column output at the N points ``x``:
    shape (N, rows), as ``map_eval(fn, x)[0][:, :, 0]`` without its general reshaping
    (~7 µs less a call: the phase-plane searches make many calls of a few points)."""
    N = x.size
    return _mapped(fn, N)([x.reshape(1, N)])[0].reshape(N, -1)


def point_eval(fn: ca.Function):
    """``fn`` at one point, for calls in a loop (a control step, an ODE right-hand side).

    Returns a callable ``call(*args) -> list of ndarray``: the inputs as numpy arrays (any
    shape with the input's number of entries, column-major), the outputs as flat
    column-major arrays (copies). It goes through the same buffers as :func:`map_eval`
    (``Function.buffer``): measured 1.6 µs of CasADi time instead of 50–90 µs for a call
    with DM conversion on the tracking loop's Functions.
    """
    mapped = _Mapped(fn, 1)

    def call(*args: np.ndarray) -> list[np.ndarray]:
        return mapped([np.asarray(a, float).reshape(-1, 1) for a in args])

    return call
