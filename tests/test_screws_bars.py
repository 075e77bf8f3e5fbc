"""Screw conventions (design.md: rotation first for Δ, force first for F) and the bar of Appendix A."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vibmodel.mechanics.bars import Bar, Material, Section, local_compliance, local_stiffness
from vibmodel.mechanics.screws import ETA, frame_from_x, point_wrench, screw_transform, screw_transform_inverse, skew

vec3 = st.lists(st.floats(-2, 2, allow_nan=False), min_size=3, max_size=3).map(np.array)


def _rotation(v):
    from scipy.spatial.transform import Rotation
    return Rotation.from_rotvec(v).as_matrix()


@given(vec3, vec3)
def test_skew_is_cross_product(r, v):
    assert np.allclose(skew(r) @ v, np.cross(r, v), atol=1e-12)


@given(vec3, vec3)
def test_transform_inverse_and_work_invariance(rv, r):
    """T⁻¹ in closed form is the inverse; the reciprocal product Fᵀ η Δ is frame-independent."""
    R = _rotation(rv)
    T = screw_transform(R, r)
    assert np.allclose(screw_transform_inverse(R, r) @ T, np.eye(6), atol=1e-12)
    assert np.allclose(T.T @ ETA @ T, ETA, atol=1e-12)  # T⁻¹ = η Tᵀ η
    rng = np.random.default_rng(0)
    F, D = rng.normal(size=6), rng.normal(size=6)
    assert np.isclose((T @ F) @ ETA @ (T @ D), F @ ETA @ D)


def test_ordering_conventions():
    """A unit rotation about Z through P=(1,0,0) moves O by P × e_Z = (0,-1,0); a force e_Y at P has moment e_Z."""
    T = screw_transform(np.eye(3), [1.0, 0, 0])
    rot_z_at_P = T @ np.array([0, 0, 1, 0, 0, 0.0])
    assert np.allclose(rot_z_at_P, [0, 0, 1, 0, -1, 0])
    assert np.allclose(point_wrench([0, 1.0, 0], [1.0, 0, 0]), [0, 1, 0, 0, 0, 1])
    # work of that force on that rotation: moment·θ + f·δ = 1·1 + 1·(-1) = 0 (force passes through the axis)
    assert np.isclose(point_wrench([0, 1.0, 0], [1.0, 0, 0]) @ ETA @ rot_z_at_P, 0.0)


@pytest.mark.parametrize("L", [0.2, 0.4, 1.7])
def test_local_compliance_is_inverse_of_eq6(L):
    E, G, d = 2.1e11, 8e10, 0.01
    s = Section.circle(d)
    k = local_stiffness(E, G, s.A, s.Ix, s.Iy, s.Iz, L)
    c = local_compliance(E, G, s.A, s.Ix, s.Iy, s.Iz, L)
    assert np.allclose(c @ ETA @ k, np.eye(6), rtol=0, atol=1e-9)   # h = c η, h k = I


def test_cantilever_tip_deflection_closed_form():
    """A tip force P_y at the loaded end: δ = PL³/3EI, θz = −PL²/2EI (clamp at x = +L)."""
    E, G, L = 2.0e11, 7.7e10, 0.5
    s = Section.rectangle(0.02, 0.01)
    c = local_compliance(E, G, s.A, s.Ix, s.Iy, s.Iz, L)
    w = ETA @ np.array([0, 1.0, 0, 0, 0, 0])      # force fy = 1 N
    disp = c @ w
    assert np.isclose(disp[4], L**3 / (3 * E * s.Iz))
    assert np.isclose(disp[2], -L**2 / (2 * E * s.Iz))
    # Iz = h b³/12 with b along y: 0.01·0.02³/12
    assert np.isclose(s.Iz, 0.01 * 0.02**3 / 12) and np.isclose(s.Iy, 0.02 * 0.01**3 / 12)


def test_paper_appendix_b_axial_stiffness():
    """Appendix B prints EA/L = 8.247e7 (L = l = 0.2) and 4.123e7 (L = 2l) for d = 0.01."""
    s = Section.circle(0.01)
    assert np.isclose(2.1e11 * s.A / 0.2, 8.247e7, rtol=1e-4)
    assert np.isclose(2.1e11 * s.A / 0.4, 4.123e7, rtol=1e-3)


@given(vec3, st.floats(0.05, 2.0))
@settings(max_examples=30)
def test_bar_global_compliance_is_frame_independent(rv, length):
    """Rotating a bar and its y hint rotates its global compliance congruently: C' = T_R C T_Rᵀ."""
    R = _rotation(rv)
    mat, sec = Material(2.1e11, 8e10), Section.rectangle(0.03, 0.01, y=(0.3, 0.9, 0.1))
    a, b = np.array([0.1, -0.2, 0.05]), np.array([0.1, -0.2, 0.05]) + length * np.array([0.6, 0.0, -0.8])
    bar = Bar(tuple(a), tuple(b), mat, sec)
    sec2 = Section.rectangle(0.03, 0.01, y=tuple(R @ np.array(sec.y)))
    bar2 = Bar(tuple(R @ a), tuple(R @ b), mat, sec2)
    TR = screw_transform(R, np.zeros(3))
    C1, C2 = bar.compliance(), bar2.compliance()
    assert np.allclose(C2, TR @ C1 @ TR.T, rtol=1e-10, atol=1e-12 * np.abs(C1).max())


def test_frame_from_x_default_is_horizontal_y():
    R = frame_from_x([0.5, 0.0, -np.sqrt(3) / 2])
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    assert np.isclose(R[2, 1], 0.0)      # local y horizontal
