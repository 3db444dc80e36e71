"""Small, fast 3-vector helpers for (N, 3) arrays.

numpy's generic `cross`, `einsum` and `linalg.norm` carry per-call overhead
(axis normalisation, moveaxis copies) that dominates at N of a few thousand;
these component formulas give the same values (same operation order as the
textbook formulas) at a fraction of the cost.
"""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for (N, 3) arrays (b may be (3,))."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a . b, (N,)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def norm(a: np.ndarray) -> np.ndarray:
    """Row-wise |a|, (N,)."""
    return np.sqrt(dot(a, a))


def matvec(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """r @ v for (N, 3, 3) and (N, 3): body to world with r body-to-world."""
    return r[:, :, 0] * v[:, 0:1] + r[:, :, 1] * v[:, 1:2] + r[:, :, 2] * v[:, 2:3]


def rmatvec(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """r^T @ v for (N, 3, 3) and (N, 3): world to body."""
    return r[:, 0, :] * v[:, 0:1] + r[:, 1, :] * v[:, 1:2] + r[:, 2, :] * v[:, 2:3]
