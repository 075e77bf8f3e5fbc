"""The decoupled coordinate groups of ``Modes.blocks`` against an independent graph algorithm.

``coupling_blocks`` thresholds each entry against its diagonal (in floats, on nested lists) and joins
coordinates by relabelling; here the same documented rule is applied with arrays and the components
are found by ``scipy.sparse.csgraph.connected_components``, on random symmetric matrices with entries
placed on both sides of the threshold, zero diagonals and zero blocks.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import connected_components

from vibmodel.mechanics.modes import COUPLING_RTOL, coupling_blocks


def reference_blocks(matrices, labels, rtol):
    """The rule of the docstring, with arrays: ``|X_ij| > rtol·√|X_ii X_jj|`` (``rtol·max|X|`` for a
    zero diagonal) in any matrix; components ordered by their first coordinate."""
    n = len(labels)
    adj = np.zeros((n, n), dtype=bool)
    for X in matrices:
        A = np.abs(np.asarray(X, dtype=float))
        d = np.sqrt(np.diag(A))
        scale = np.outer(d, d)
        if not scale.all():
            scale = np.where(scale == 0, A.max() if A.max() > 0 else 1.0, scale)
        adj |= A > rtol * scale
    _, lab = connected_components(adj, directed=False)
    groups: dict = {}
    for i in range(n):
        groups.setdefault(lab[i], []).append(labels[i])
    return tuple(tuple(g) for g in sorted(groups.values(), key=lambda g: labels.index(g[0])))


def random_pair(rng, n):
    out = []
    for _ in range(2):
        A = rng.standard_normal((n, n))
        A = A @ A.T + n * np.eye(n)
        off = np.triu(rng.random((n, n)) < 0.6, 1)
        off = off | off.T
        # entries set relative to the threshold rtol·√(A_ii A_jj): below, just above, far above, zero
        d = np.sqrt(np.diag(A))
        f = rng.choice([0.0, 1e-12, 0.5e-9, 2e-9, 5e-9, 1e-6], size=(n, n))
        f = np.triu(f, 1) + np.triu(f, 1).T
        A = np.where(off, np.sign(A) * f * np.outer(d, d), A)
        if rng.random() < 0.05:
            A[0, :] = A[:, 0] = 0.0          # a zero diagonal: the max|X| rule
        out.append(A)
    return out


def test_blocks_match_connected_components():
    rng = np.random.default_rng(20261218)
    labels = [f"q{i}" for i in range(6)]
    seen_split = seen_zero_diag = 0
    for _ in range(4000):
        n = int(rng.integers(1, 7))
        mats = random_pair(rng, n)
        got = coupling_blocks(mats, labels[:n])
        assert got == reference_blocks(mats, labels[:n], COUPLING_RTOL)
        seen_split += len(got) > 1
        seen_zero_diag += any(m[0, 0] == 0 for m in mats)
    assert seen_split > 50 and seen_zero_diag > 50       # both paths and many partitions were exercised


def test_three_matrices_use_the_general_rule():
    """More than two matrices (no fast path): a coupling present in the third only joins the block."""
    M = np.eye(3)
    K = np.diag([1.0, 2.0, 3.0])
    C = np.eye(3)
    C[0, 2] = C[2, 0] = 1e-3
    assert coupling_blocks([M, K], ["a", "b", "c"]) == (("a",), ("b",), ("c",))
    assert coupling_blocks([M, K, C], ["a", "b", "c"]) == (("a", "c"), ("b",))
