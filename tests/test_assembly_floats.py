"""The assembly's float shortcuts give the general route's bits (issue 14, team asm2).

* :meth:`~vibmodel.mechanics.body.Body.mass_matrix` of a body centred at (+0, +0, +0) writes the
  screw mass matrix out (``_centred_mass_matrix``); it must be the array of the general expressions
  (:func:`~vibmodel.mechanics.body.mass_matrix_entries` at the centre) to the bit, signed zeros and
  the NaNs of a non-finite mass included.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from vibmodel.mechanics.body import Body, mass_matrix_entries


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


_INERTIAS = [((0.45, 0.0, 0.0), (0.0, 0.45, 0.0), (0.0, 0.0, 0.9)),
             ((-0.0, -0.0, 0.0), (-0.0, 0.45, -0.0), (0.0, -0.0, -0.0)),
             ((0.3, 0.01, -0.02), (0.01, 0.4, 0.003), (-0.02, 0.003, 0.5)),
             ((1, 0, 0), (0, 2, 0), (0, 0, 3)),
             ((np.float32(0.1), np.float64(-0.0), 0.0), (0.0, np.float32(0.2), 0.0), (0.0, 0.0, np.float64(0.3)))]


@pytest.mark.parametrize("mass", [20.0, 1e-300, 1e300, 0.0, -0.0, -3.0, math.inf, -math.inf, math.nan, 7, np.float64(2.5)])
@pytest.mark.parametrize("inertia", _INERTIAS)
def test_centred_mass_matrix_is_the_general_expressions(mass, inertia):
    """Centred bodies: the written-out matrix against the general expressions with c = (+0, +0, +0).
    Writing J_ii instead of J_ii + m·0 (−0.0 moments become +0.0 in the general route), m·0 for (−m)·0,
    or dropping the NaNs of an infinite mass, fails here."""
    body = Body(mass, inertia, (0.0, 0.0, 0.0))
    general = np.array(mass_matrix_entries(float(mass), inertia, (0.0, 0.0, 0.0)), dtype=float)
    got = body.mass_matrix()
    assert got.dtype == np.float64 and got.shape == (6, 6) and got.flags.owndata and got.flags.c_contiguous
    assert _bits(got) == _bits(general)


@pytest.mark.parametrize("centre", [(-0.0, 0.0, 0.0), (0.0, -0.0, 0.0), (0.0, 0.0, -0.0), (0, 0, 0), [0.0, 0.0, 0.0],
                                    (np.float64(0.0), 0.0, 0.0), (1e-300, 0.0, 0.0), (0.2, -0.1, 0.05)])
def test_other_centres_keep_the_general_expressions(centre):
    """Negative zeros, ints, lists, NumPy scalars and true offsets: the general expressions' bits."""
    inertia = _INERTIAS[1]
    for mass in (20.0, -1.0, math.inf):
        got = Body(mass, inertia, centre).mass_matrix()
        general = np.array(mass_matrix_entries(float(mass), inertia, tuple(float(v) for v in centre)), dtype=float)
        assert _bits(got) == _bits(general)
