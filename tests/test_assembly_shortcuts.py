"""The assembly's shortcuts decide exactly as the general path (issue 14).

* :func:`~vibmodel.mechanics.platform.full_rank_certain` (an LU determinant bound in place of the SVD of
  the six carried wrenches) is checked against singular values in 40-digit arithmetic (mpmath): it
  never certifies a matrix whose smallest singular value is below its margin, so it never says "no
  mechanism" where the SVD could have found one.
* The centred-platform checks (:func:`~vibmodel.mechanics.conditioning.check_platform` from each
  chain's cached :meth:`~vibmodel.mechanics.chains.Chain.geometry`) give the same figures, bit for bit,
  as the general functions (every point's distance, every bar's length), and the same errors.
"""
from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

import vibmodel
from vibmodel.mechanics import conditioning as cd
from vibmodel.mechanics import platform as pf
from vibmodel.mechanics.chains import RANK_TOL
from vibmodel.mechanics.conditioning import NumericalRangeError


def _matrix(rng: np.random.Generator, sigma: np.ndarray) -> np.ndarray:
    """A random 6×6 matrix with the singular values ``sigma`` (random orthogonal factors)."""
    U = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    V = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    return (U * sigma) @ V.T


def _certain(A: np.ndarray) -> bool:
    return pf.full_rank_certain([tuple(r) for r in A.tolist()], float(np.sum(A * A)))


def _sigma_40_digits(A: np.ndarray) -> tuple[float, float]:
    """(σ_min, σ_max) of the float matrix ``A`` (its exact entries) in 40-digit arithmetic."""
    with mpmath.workdps(40):
        s = mpmath.svd_r(mpmath.matrix(A.tolist()), compute_uv=False)
        values = sorted(float(v) for v in s)
    return values[0], values[-1]


@pytest.mark.parametrize("seed", range(6))
def test_full_rank_certificate_never_certifies_below_its_margin(seed):
    """Matrices from well conditioned to rank deficient within rounding (σ_min from 1 down to 1e-14,
    σ_max up to 10): whenever the certificate says "full rank", the 40-digit σ_min is at least the
    margin times max(1, σ_max) — a thousand times what the SVD rank test (RANK_TOL) asks. A certificate
    without the ‖A‖_F⁵ factor (det ≥ margin alone) fails this test."""
    rng = np.random.default_rng(seed)
    certified = 0
    for k in range(12):
        top = 10.0 ** rng.uniform(-1, 1)
        sigma = np.concatenate([[top], top * 10.0 ** rng.uniform(-0.5, 0, size=4), [top * 10.0 ** -(14 * k / 11)]])
        A = _matrix(rng, sigma)
        s_min, s_max = _sigma_40_digits(A)
        if _certain(A):
            certified += 1
            assert s_min >= pf.FULL_RANK_MARGIN * max(1.0, s_max), (sigma, s_min, s_max)
            assert s_min > 1e3 * RANK_TOL * max(1.0, s_max)
    assert certified >= 2                      # the well conditioned ones are certified (the fast path is used)


def test_full_rank_certificate_declines_rank_deficient_stacks():
    """Two equal rows, a zero row, a mechanism-like stack of σ_min = 1e-8: never certified."""
    rng = np.random.default_rng(7)
    A = rng.normal(size=(6, 6))
    twin = A.copy()
    twin[5] = twin[4]
    zero = A.copy()
    zero[2] = 0.0
    near = _matrix(rng, np.array([1.0, 0.9, 0.8, 0.7, 0.6, 1e-8]))
    for M in (twin, zero, near):
        assert _certain(M) is False


def test_benchmark_platforms_need_no_svd_for_their_mechanism(monkeypatch):
    """The hexapod and the paper platform (six carried wrenches in closed form) are decided by the
    certificate: with the SVD routes disabled, model() still assembles, with no mechanism; a platform
    with a mechanism (two paper chains) still goes to the SVD."""
    def no_svd(*args, **kwargs):
        raise AssertionError("SVD called")
    for platform in (vibmodel.hexapod_platform(), vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))):
        with monkeypatch.context() as m:
            m.setattr(pf, "intersect_motion_spaces", no_svd)
            m.setattr(pf.lapack, "dgesdd", no_svd)
            assert platform.model().mechanism_dof == 0
    two = vibmodel.paper_platform(0.2)
    two = pf.replace(two, chains=two.chains[:2])
    assert two.model().mechanism_dof == 2


def _scaled_hexapod(scale: float, seed: int, kind: type = float) -> vibmodel.Platform:
    """The hexapod with every point multiplied by ``scale`` and jittered (centre of mass kept at O),
    its coordinates of type ``kind`` (Python or numpy floats)."""
    rng = np.random.default_rng(seed)
    base = vibmodel.hexapod_platform()
    move = lambda p: tuple(kind(float(v) * scale * (1.0 + 1e-3 * rng.normal())) for v in p)  # noqa: E731
    chains = tuple(pf.replace(c, bars=tuple(pf.replace(b, start=move(b.start), end=move(b.end)) for b in c.bars),
                              joints=tuple(pf.replace(j, at=move(j.at)) for j in c.joints)) for c in base.chains)
    body = pf.replace(base.body, inertia=tuple(tuple(float(v) * scale * scale for v in row) for row in base.body.inertia))
    return pf.replace(base, chains=chains, body=body)


@pytest.mark.parametrize("scale, kind", [(1e-3, float), (1.0, float), (1.0, np.float64), (7.5e4, float),
                                         (1e60, np.float64), (1e98, float)])
def test_centred_checks_equal_the_general_ones(scale, kind):
    """The figures from the chains' geometry passes are those of the general functions, bit for bit
    (a fresh copy of the platform for each route, so no cache is shared)."""
    fast = cd.check_platform(_scaled_hexapod(scale, 1, kind))
    general = _scaled_hexapod(scale, 1, kind)
    assert cd._centred_geometry(_scaled_hexapod(scale, 1, kind)) is not None
    gyr, inertia_ratio, mass_cond = cd._mass_figures(general)           # attachments and length recomputed
    length = max([c.length_about((0.0, 0.0, 0.0)) for c in general.chains] + [1e-3])
    assert fast == (cd.geometry_scale(general)[0], gyr, inertia_ratio, mass_cond, length)
    for c in general.chains:
        assert c.characteristic_length() == c.length_about((0.0, 0.0, 0.0))
        assert c.geometry()[2] == tuple(b.length for b in c.bars)


@pytest.mark.parametrize("where, value", [("bar", 5e99), ("joint", 1e100), ("joint", 2e100), ("joint", math.nan),
                                          ("bar", math.inf), ("joint", 1e8)])
def test_centred_platform_errors_are_the_general_ones(where, value):
    """Coordinates at and beyond the certificate's 1e99 m and the 1e100 m limit, NaN, infinity, a
    geometry scale beyond 1e8: the centred route declines and the general checks give their error."""
    def hostile() -> vibmodel.Platform:
        p = vibmodel.hexapod_platform()
        ch = p.chains[2]
        if where == "bar":
            b = ch.bars[1]
            ch = pf.replace(ch, bars=(ch.bars[0], pf.replace(b, end=(b.end[0], value, b.end[2]))))
        else:
            ch = pf.replace(ch, joints=(ch.joints[0], pf.replace(ch.joints[1], at=(value, 0.0, -0.6))))
        return pf.replace(p, chains=p.chains[:2] + (ch,) + p.chains[3:])
    assert cd._centred_geometry(hostile()) is None
    with pytest.raises(NumericalRangeError) as got:
        hostile().model()
    general = hostile()
    with pytest.raises(NumericalRangeError) as expected:
        points = cd._raw_points(general)
        cd.check_coordinates(general, points)
        scale, far_path, short_path = cd.geometry_scale(general, points)
        raise NumericalRangeError(*cd._geometry_culprit(general, scale, far_path, short_path))
    assert str(got.value) == str(expected.value)


def test_huge_centred_platform_refused_at_its_coordinates():
    """A hexapod 3e100 times its size: its geometry scale is fine, but coordinates pass 1e100 m — the
    centred route declines (beyond its 1e99 m certificate) and the coordinate check names the point."""
    platform = _scaled_hexapod(3e100, 2)
    assert cd._centred_geometry(platform) is None
    first = next(f"{path}[{k}]" for i, c in enumerate(platform.chains)
                 for path, p in [(f"chains[{i}].bars[{j}].{end}", getattr(b, attr)) for j, b in enumerate(c.bars)
                                 for end, attr in (("from", "start"), ("to", "end"))]
                 + [(f"chains[{i}].joints[{j}].at", jt.at) for j, jt in enumerate(c.joints)]
                 for k, v in enumerate(p) if abs(v) > 1e100)
    with pytest.raises(NumericalRangeError) as got:
        _scaled_hexapod(3e100, 2).model()
    assert str(got.value).startswith(f"{first}: must be finite and within ±1e+100 m")


@pytest.mark.parametrize("shape", [(6, 6), (6, 4), (0, 6), (3,)])
def test_require_finite_raises_exactly_for_non_finite_entries(shape):
    """The finiteness check (a dot product with zeros) against ``numpy.isfinite``: huge finite entries
    (±1.7e308, whose products and sums overflow) pass; one ±∞ or NaN anywhere is refused."""
    rng = np.random.default_rng(3)
    for trial in range(40):
        a = rng.choice([1.7e308, -1.7e308, 5e-324, 0.0, -0.0, 1.0], size=shape)
        if trial % 2 and a.size:
            a.flat[rng.integers(a.size)] = [math.inf, -math.inf, math.nan][trial % 3]
        if np.isfinite(a).all():
            cd.require_finite("x", "values", a)
        else:
            with pytest.raises(NumericalRangeError, match=r"^x: values overflow the double range"):
                cd.require_finite("x", "values", a)


@pytest.mark.parametrize("direction", ["random", "vertical", "near_vertical", "hinted"])
def test_carried_factor_is_the_matrix_product(direction):
    """``Bᵀ C B`` summed bar by bar in floats (``chain_factor.carried_compliance``) and its 1×1 / 2×2
    factor in floats (``chain_factor.small_factor``) against the plain matrix route: ``C = Σ T_b c_b T_bᵀ`` from ``Bar.transform`` and
    ``Bar.local_compliance`` (numpy), ``G = B L⁻ᵀ`` with numpy's Cholesky; random, vertical, nearly
    vertical (the frame's second branch) and hinted bars, one and two carried wrenches."""
    from vibmodel.mechanics.bars import Bar, Material, Section
    from vibmodel.mechanics.chain_factor import carried_compliance, closed_form_basis, small_factor
    from vibmodel.mechanics.chains import Chain
    from vibmodel.mechanics.joints import Joint
    rng = np.random.default_rng(11)
    steel = Material(2.1e11, 8.0e10, "steel")
    for trial in range(12):
        P = rng.normal(size=3) * 0.3
        axis = {"random": rng.normal(size=3), "vertical": np.array([0.0, 0.0, -1.0]),
                "near_vertical": np.array([1e-13, -2e-13, -1.0]), "hinted": rng.normal(size=3)}[direction]
        Q = P + 0.4 * axis / np.linalg.norm(axis)
        M = 0.5 * (P + Q) + (0.0 if direction != "random" else rng.normal(size=3) * 0.05)
        hint = tuple(rng.normal(size=3)) if direction == "hinted" else None
        sec = Section.rectangle(0.01, 0.02, y=hint) if trial % 2 else Section.circle(0.012)
        bars = (Bar(tuple(P), tuple(M), steel, sec), Bar(tuple(M), tuple(Q), steel, Section.tube(0.04, 0.03)))
        other = Joint("universal", tuple(Q), ((1.0, 0.2, 0.1), (0.1, -1.0, 0.3))) if trial % 3 else \
            Joint("prismatic", tuple(Q), (tuple(rng.normal(size=3)),))
        ch = Chain("c", bars, (Joint("spherical", tuple(P)), other))
        B = closed_form_basis(ch, (0.0, 0.0, 0.0), ch.characteristic_length())
        assert B is not None
        G, ratio = small_factor(B, carried_compliance(ch, B, (0.0, 0.0, 0.0)))
        Bm = np.array(B).T
        C = sum(b.transform() @ b.local_compliance() @ b.transform().T for b in bars)
        Cr = Bm.T @ C @ Bm
        expected = Bm @ np.linalg.inv(np.linalg.cholesky(0.5 * (Cr + Cr.T))).T
        np.testing.assert_allclose(np.array(G).T, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_point_that_is_not_a_3_vector_fails_as_in_the_general_checks():
    """A joint point given as a 2-vector (a programming error the file validation never lets through):
    the centred route declines and model() raises the general checks' error (math.dist's ValueError)."""
    def bad() -> vibmodel.Platform:
        p = vibmodel.hexapod_platform()
        ch = p.chains[1]
        j = ch.joints[1]
        ch = pf.replace(ch, joints=(ch.joints[0], pf.replace(j, at=(j.at[0], j.at[1]))))
        return pf.replace(p, chains=p.chains[:1] + (ch,) + p.chains[2:])
    assert cd._centred_geometry(bad()) is None
    general = bad()
    with pytest.raises(ValueError) as expected:
        cd.geometry_scale(general, cd._raw_points(general))
    with pytest.raises(ValueError) as got:
        bad().model()
    assert str(got.value) == str(expected.value) and type(got.value) is type(expected.value)
