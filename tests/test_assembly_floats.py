"""The assembly's float shortcuts give the general route's bits (issue 14, team asm2).

* :meth:`~vibmodel.mechanics.body.Body.mass_matrix` of a body centred at (+0, +0, +0) writes the
  screw mass matrix out (``_centred_mass_matrix``); it must be the array of the general expressions
  (:func:`~vibmodel.mechanics.body.mass_matrix_entries` at the centre) to the bit, signed zeros and
  the NaNs of a non-finite mass included.
* :meth:`~vibmodel.mechanics.chains.Chain.geometry` takes the distance of a point object it meets again
  (the file reader shares a bar's end with the next bar's start and with the joints there); it must be
  the definition's result (every point's ``math.dist`` from O, in order) on read and hand-made chains.
* The centred checks keep the attachment distances' min and max as they go; with chains attached at the
  centre itself they must still be :func:`~vibmodel.mechanics.conditioning._attach_distances`'.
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


def _geometry_by_definition(chain) -> tuple:
    """Chain.geometry's definition, point by point: math.dist from O of every bar start, every bar end,
    every joint (in that order), each bar's length."""
    pts = [b.start for b in chain.bars] + [b.end for b in chain.bars] + [j.at for j in chain.joints]
    dist = [math.dist(p, (0.0, 0.0, 0.0)) for p in pts]
    return (max(dist) if dist else None, sum(dist), tuple(math.dist(b.end, b.start) for b in chain.bars),
            dist[0] if chain.bars else None)


def _shared_point_chains():
    """Chains whose point objects are shared the ways the file reader shares them, and some that are not:
    bars in series (end = next start), joints at the first start, at the last end, at an inner point,
    at a point equal in value but another object, a chain without bars."""
    from vibmodel.mechanics.bars import Bar, Material, Section
    from vibmodel.mechanics.chains import Chain
    from vibmodel.mechanics.joints import Joint
    steel, sec = Material(2.1e11, 8.0e10), Section.circle(0.01)
    P, M, B = (0.1, -0.2, 0.0), (0.3, 0.1, -0.35), (0.5, 0.4, -0.7)
    b1, b2 = Bar(P, M, steel, sec), Bar(M, B, steel, sec)
    yield Chain("series", (b1, b2), (Joint("spherical", P), Joint("revolute", B, ((0.0, 0.0, 1.0),))))
    yield Chain("inner", (b1, b2), (Joint("spherical", M), Joint("spherical", B), Joint("spherical", P)))
    yield Chain("copies", (Bar(P, M, steel, sec), Bar(tuple(M), B, steel, sec)),
                (Joint("spherical", tuple(list(P))), Joint("revolute", tuple(list(B)), ((1.0, 0.0, 0.0),))))
    yield Chain("last-is-first", (Bar(P, M, steel, sec), Bar(M, P, steel, sec)), (Joint("spherical", P),))
    yield Chain("one bar", (Bar(B, P, steel, sec),), (Joint("spherical", P), Joint("spherical", B)))
    yield Chain("no bars", (), (Joint("spherical", P), Joint("spherical", B)))


def test_chain_geometry_reuses_shared_points_exactly():
    """The distance of a point object met again is reused; the result is the definition's, bit for bit,
    for chains read from files (hexapod, paper, random platforms: the reader shares the point objects)
    and for hand-made chains that share points in every way (and some that only look alike). Reusing
    the wrong distance (a joint at the last end given the first start's) fails here."""
    from reference.platform_docs import random_doc

    import vibmodel
    from vibmodel import config
    chains = list(_shared_point_chains())
    for platform in [vibmodel.hexapod_platform(), vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))]:
        chains += list(config.from_dict(config.to_dict(platform)).chains)
    rng = np.random.default_rng(5)
    for _ in range(12):
        chains += list(config.from_dict(random_doc(rng, scale=1.0, nrigid=0)).chains)
    shared = 0
    for ch in chains:
        got = ch.geometry()
        want = _geometry_by_definition(ch)
        assert repr(got) == repr(want), ch.name
        shared += any(j.at is b.start or j.at is b.end for j in ch.joints for b in ch.bars)
    assert shared >= 10                       # the shared-object branches are exercised


@pytest.mark.parametrize("at_origin", [0, 1, 3])
def test_centred_attachment_distances_are_the_general_ones(at_origin):
    """Chains attached at the centre itself (distance 0, left out of the gyration radii) and elsewhere:
    the centred checks' (r_min, r_max) are _attach_distances' — (0, 0) when every chain starts at O."""
    import vibmodel
    from vibmodel.mechanics import conditioning as cd
    from vibmodel.mechanics import platform as pf
    def platform() -> vibmodel.Platform:
        base = vibmodel.paper_platform(0.2)
        chains = list(base.chains)
        for i in range(at_origin):
            c = chains[i]
            b = c.bars[0]
            chains[i] = pf.replace(c, bars=(pf.replace(b, start=(0.0, 0.0, 0.0)),) + c.bars[1:])
        return pf.replace(base, chains=tuple(chains))
    centred = cd._centred_geometry(platform())
    assert centred is not None
    assert centred[1:3] == cd._attach_distances(platform())
