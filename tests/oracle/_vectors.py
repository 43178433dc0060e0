"""Small vector helpers of the oracle, row-wise over the six struts (numpy only)."""

from __future__ import annotations

import numpy as np


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


_CYC1 = np.array([1, 2, 0])
_CYC2 = np.array([2, 0, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis, with broadcasting (a cheaper np.cross)."""
    return a.take(_CYC1, axis=-1) * b.take(_CYC2, axis=-1) - a.take(_CYC2, axis=-1) * b.take(
        _CYC1, axis=-1
    )


def _rdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (k, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def _matvec(mats: np.ndarray, vecs: np.ndarray) -> np.ndarray:
    """Row-wise matrix-vector product: (k, 3, 3) x (k, 3) -> (k, 3)."""
    return np.einsum("kij,kj->ki", mats, vecs)


def _axisym_inertia(n: np.ndarray, i_axial: float, i_normal: float) -> np.ndarray:
    """Appendix (d): I = I_aa n n^T + I_nn (I3 - n n^T), for each row n -> (k, 3, 3)."""
    nn = n[:, :, None] * n[:, None, :]
    return i_axial * nn + i_normal * (np.eye(3) - nn)


def _as_q(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (6,):
        raise ValueError(f"expected a 6-vector, got shape {q.shape}")
    return q
