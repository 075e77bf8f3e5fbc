"""Conventions of ``Model.modes()`` checked with independent array code, and its finiteness guard.

Shapes: each column's largest-magnitude component (the first of equal ones, as ``numpy.argmax``
finds it) is positive; eigenpulsations descending; ``shapes`` mass-normalised. The guard that keeps
NaN and infinities away from LAPACK must agree with ``numpy.isfinite`` also where a plain sum of the
(finite) entries overflows.
"""
from __future__ import annotations

import numpy as np
from reference.platform_docs import random_doc

import vibmodel
from vibmodel import config
from vibmodel.mechanics.modes import _all_finite, _largest_is_negative


def test_sign_and_order_conventions_on_random_platforms():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(40):
        model = config.from_dict(random_doc(rng)).model()
        md = model.modes()
        phi = md.shapes
        cols = np.arange(phi.shape[1])
        assert (phi[np.abs(phi).argmax(axis=0), cols] > 0).all()
        p = md.eigenpulsations
        assert (np.diff(p) <= 0).all()
        np.testing.assert_allclose(phi.T @ model.mass @ phi, np.eye(model.dof), atol=1e-9)
        checked += 1
    for platform in (vibmodel.paper_platform(0.2), vibmodel.hexapod_platform(), vibmodel.paper_platform(0.2, rigid_chain=1)):
        phi = platform.model().modes().shapes
        assert (phi[np.abs(phi).argmax(axis=0), np.arange(phi.shape[1])] > 0).all()
    assert checked == 40


def test_finite_guard_matches_numpy():
    big = np.finfo(float).max
    cases = [np.ones((6, 6)), np.zeros((6, 4)), np.full((3, 3), big), np.full((2, 2), -big),
             np.array([[big, big], [-big, 1.0]]), np.array([[1.0, np.nan]]), np.array([[np.inf, 1.0]]),
             np.array([[big, np.inf]]), np.array([[big, big, np.nan]]), np.array([[-np.inf, np.inf]]),
             np.array([[5e-324, -5e-324]])]
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.standard_normal((6, 6)) * 10.0 ** rng.uniform(-300, 308)
        if rng.random() < 0.3:
            a[rng.integers(6), rng.integers(6)] = rng.choice([np.nan, np.inf, -np.inf, big])
        cases.append(a)
    for a in cases:
        assert _all_finite(a) == bool(np.isfinite(a).all()), a


def test_largest_is_negative_is_numpy_s_first_largest_magnitude():
    """The sign rule on columns full of ties (``a`` and ``−a``, signed zeros, subnormals): the first
    largest-magnitude entry as ``numpy.argmax`` of ``|col|`` finds it, negative."""
    rng = np.random.default_rng(3)
    values = np.array([0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 1e-300, -1e-300, 5e-324, -5e-324])
    for _ in range(20_000):
        n = int(rng.integers(1, 8))
        col = np.where(rng.random(n) < 0.7, rng.choice(values, n), rng.uniform(-2, 2, n))
        first = col[np.abs(col).argmax()]
        assert _largest_is_negative(col.tolist()) == bool(first < 0), col
