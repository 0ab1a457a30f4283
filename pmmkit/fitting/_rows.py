"""Products of tall, skinny arrays (n samples x a few columns) without BLAS threads.

The analysis multiplies arrays of ~1e5 rows and <= ~25 columns. A multi-threaded BLAS gains
nothing on such products, and its worker threads keep spinning after each call, which slows
every numpy operation that follows on a two-core machine by several times (and far more when
the cores are shared). Products of at most ~2.5e5 multiply-adds run on the calling thread
(OpenBLAS' threading threshold for gemm is 65536 * 4 = 262144), so the rows are fed in blocks
of that size (gemv, a matrix times a vector, below 9216 elements): a few dozen to a few
hundred calls per product, and each block stays in cache. 1-D dot products
use numpy's own (single-threaded, SIMD) loop instead of BLAS ddot, which threads above 1e4
elements.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dot", "gram_rows", "cross_rows", "slice_grams", "slice_grams_t",
           "slice_grams_t_scaled", "matmul_rows",
           "matmul_cols", "add_matmul_cols", "cols_dot"]

_MNK = 250_000
# OpenBLAS runs gemv (matrix times vector) on one thread below m n = 2304 * 4 elements
_MN_GEMV = 9_000


def _rows_per_block(k: int) -> int:
    return max(256, _MNK // max(k * k, 1))


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """Sum of a_i b_i of two 1-D arrays (float)."""
    return float(np.einsum("i,i->", a, b))


def gram_rows(Z: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
    """Z^T diag(w) Z (w = 1 when None), shape (k, k)."""
    return slice_grams(Z, w, (0, Z.shape[0]))[0]


def cross_rows(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A^T B for A (n, p) and B (n, q) or (n,)."""
    n = A.shape[0]
    vec = B.ndim == 1
    B2 = B[:, None] if vec else B
    rows = (max(64, _MN_GEMV // max(A.shape[1], 1)) if B2.shape[1] == 1
            else _rows_per_block(max(A.shape[1], B2.shape[1])))
    out = np.zeros((A.shape[1], B2.shape[1]))
    for c in range(0, n, rows):
        out += A[c:c + rows].T @ B2[c:c + rows]
    return out[:, 0] if vec else out


def slice_grams(Z: np.ndarray, w: np.ndarray | None, bounds) -> np.ndarray:
    """Weighted Grams ``Z_s^T diag(w_s) Z_s`` of the row slices [bounds[k], bounds[k+1]).

    Returns
    -------
    ndarray, shape (len(bounds) - 1, k, k)
    """
    k = Z.shape[1]
    rows = _rows_per_block(k)
    out = np.zeros((len(bounds) - 1, k, k))
    for s in range(len(bounds) - 1):
        a, b = int(bounds[s]), int(bounds[s + 1])
        acc = out[s]
        for c in range(a, b, rows):
            e = min(c + rows, b)
            zc = Z[c:e]
            acc += zc.T @ (zc if w is None else zc * w[c:e, None])
    return out


def matmul_rows(X: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X @ B for X (n, p) and B (p, m) or (p,)."""
    n = X.shape[0]
    B = np.asarray(B, dtype=float)
    out = np.empty((n,) + B.shape[1:])
    m = B.shape[1] if B.ndim == 2 else 1
    rows = (max(64, _MN_GEMV // max(X.shape[1], 1)) if m == 1
            else max(256, _MNK // max(X.shape[1] * m, 1)))
    for c in range(0, n, rows):
        np.matmul(X[c:c + rows], B, out=out[c:c + rows])
    return out


def slice_grams_t(R: np.ndarray, w: np.ndarray | None, bounds) -> np.ndarray:
    """:func:`slice_grams` for variables stored as rows, R of shape (k, n): ``R_s diag(w_s)
    R_s^T`` of the column slices [bounds[j], bounds[j+1])."""
    k = R.shape[0]
    cols = _rows_per_block(k)
    out = np.zeros((len(bounds) - 1, k, k))
    for s in range(len(bounds) - 1):
        a, b = int(bounds[s]), int(bounds[s + 1])
        acc = out[s]
        for c in range(a, b, cols):
            e = min(c + cols, b)
            rc = R[:, c:e]
            acc += (rc if w is None else rc * w[c:e]) @ rc.T
    return out


def slice_grams_t_scaled(R: np.ndarray, scale: dict, w: np.ndarray | None,
                         bounds) -> np.ndarray:
    """:func:`slice_grams_t` of R with its rows ``i`` times ``scale[i]`` (arrays of shape
    (n,)), the scaled rows made block by block in one small buffer instead of a scaled copy of
    R (k x n fresh pages): the same products on the same numbers, so the same Grams.
    """
    k, n = R.shape
    cols = _rows_per_block(k)
    out = np.zeros((len(bounds) - 1, k, k))
    buf = np.empty((k, cols))
    for s in range(len(bounds) - 1):
        a, b = int(bounds[s]), int(bounds[s + 1])
        acc = out[s]
        for c in range(a, b, cols):
            e = min(c + cols, b)
            rc = buf[:, :e - c]
            np.copyto(rc, R[:, c:e])
            for i, f in scale.items():
                rc[i] *= f[c:e]
            acc += (rc if w is None else rc * w[c:e]) @ rc.T
    return out


def _cols_per_block(A: np.ndarray) -> int:
    if A.shape[0] == 1:  # numpy calls gemv
        return max(64, _MN_GEMV // max(A.shape[1], 1))
    return max(256, _MNK // max(A.shape[0] * A.shape[1], 1))


def matmul_cols(A: np.ndarray, R: np.ndarray) -> np.ndarray:
    """A @ R for A (m, p) and row-stacked variables R (p, n), by blocks of columns."""
    n = R.shape[1]
    out = np.empty((A.shape[0], n))
    cols = _cols_per_block(A)
    for c in range(0, n, cols):
        np.matmul(A, R[:, c:c + cols], out=out[:, c:c + cols])
    return out


def add_matmul_cols(A: np.ndarray, R: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out += A @ R`` in place (out (m, n)), by the blocks of :func:`matmul_cols`: the same
    numbers as ``matmul_cols(A, R) + out`` without a full-length temporary (a residual written
    over the channel it is taken from)."""
    n = R.shape[1]
    cols = _cols_per_block(A)
    buf = np.empty((A.shape[0], min(cols, n)))
    for c in range(0, n, cols):
        e = min(c + cols, n)
        blk = buf[:, :e - c]
        np.matmul(A, R[:, c:e], out=blk)
        out[:, c:e] += blk
    return out


def cols_dot(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R @ v for row-stacked variables R (k, n) and a vector v (n,), by blocks of columns."""
    k, n = R.shape
    cols = max(64, _MN_GEMV // max(k, 1))  # gemv
    out = np.zeros(k)
    for c in range(0, n, cols):
        out += R[:, c:c + cols] @ v[c:c + cols]
    return out

