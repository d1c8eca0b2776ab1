"""Evaluate CasADi Functions over a whole grid with ``Function.map``.

CasADi's mapped functions concatenate their outputs horizontally: an output of shape
(r, c) at N points comes back as an (r, c·N) matrix. :func:`map_eval` undoes that and
returns numpy arrays with the grid as the leading axis. Mapped functions are cached per
(function, N) so a solver that evaluates the same grid repeatedly builds them once.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["map_eval"]


@lru_cache(maxsize=256)
def _mapped(fn: ca.Function, N: int) -> ca.Function:
    return fn.map(N)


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
    outs = _mapped(fn, N)(*cols)
    if not isinstance(outs, (list, tuple)):
        outs = [outs]
    result = []
    for k, o in enumerate(outs):
        r, c = fn.size_out(k)
        a = np.array(o).reshape(r, N, c)  # columns are [out_1 | out_2 | ...]
        result.append(np.ascontiguousarray(a.transpose(1, 0, 2)))
    return result
