"""Pencils with known stabilizing sets, shared by the synthesis tests."""

from __future__ import annotations

import math

import numpy as np


def hidden_pencil(
    blocks0: np.ndarray, blocks1: np.ndarray, n_rest: int = 110, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """``T blockdiag(B0, C) T^-1`` and ``T blockdiag(B1, 0) T^-1``: the pencil's stabilizing
    set is that of ``B0 + k B1`` (``C`` is stable, ``T`` a random well-conditioned similarity
    that hides the block structure)."""
    rng = np.random.default_rng(seed)
    C = (
        -np.diag(rng.uniform(0.8, 3.0, n_rest))
        + 0.2 * rng.normal(size=(n_rest, n_rest)) / n_rest**0.5
    )
    b = blocks0.shape[0]
    A0 = np.zeros((b + n_rest, b + n_rest))
    A1 = np.zeros_like(A0)
    A0[:b, :b], A0[b:, b:] = blocks0, C
    A1[:b, :b] = blocks1
    T = np.eye(b + n_rest) + 0.3 * rng.normal(size=A0.shape) / math.sqrt(b + n_rest)
    Ti = np.linalg.inv(T)
    return T @ A0 @ Ti, T @ A1 @ Ti
