"""The published reading reproduces the paper's printed numbers (docs/method.md §7).

The expected values below are typed from the paper's tables (docs/method.md §7), not taken from the code.
"""
import numpy as np
import pytest

import vibmodel

# case: (l, d, (a) all elastic, (b) chain 1 rigid) — the paper's printed eigenpulsations, 1/s
PAPER = {
    "i": (0.2, (0.01, 0.01, 0.01), [30.27, 25.36, 25.36, 10.51, 8.87, 8.87], [25.83, 13.49, 12.54, 8.96]),
    "ii": (0.5, (0.01, 0.01, 0.01), [7.66, 6.42, 6.42, 2.66, 2.24, 2.24], [6.53, 3.41, 3.17, 2.27]),
    "iii": (0.2, (0.03, 0.01, 0.01), [189.55, 177.01, 25.83, 13.42, 12.49, 8.94], [25.83, 13.49, 12.54, 8.96]),
    "iv": (0.2, (0.03, 0.01, 0.02), [194.39, 184.60, 80.14, 45.66, 14.66, 10.82], [80.86, 48.64, 14.69, 10.86]),
}


def _tolerances(case, situation, n):
    tol = np.full(n, 0.005)
    if situation == "a" and case == "iii":
        tol[-3:] = 0.01          # the three lowest of (iii)(a): rounding-sensitive
    if situation == "a" and case == "iv":
        tol[-1] = 0.01
    return tol


@pytest.mark.parametrize("case", list(PAPER))
@pytest.mark.parametrize("situation", ["a", "b"])
def test_published_eigenpulsations(case, situation):
    l, d, pa, pb = PAPER[case]
    expected = np.array(pa if situation == "a" else pb)
    model = vibmodel.paper_platform(l, d, rigid_chain=None if situation == "a" else 1, reading="published").model()
    got = model.modes().eigenpulsations
    assert got.shape == expected.shape
    assert np.all(np.abs(got / expected - 1) <= _tolerances(case, situation, len(expected))), got


def test_appendix_c_coefficient_matrix():
    """Appendix C, case (i)(a): θ̈X + 441.8 θX − 7652 δY = 0, …, δ̈Z + 110.4 δZ = 0."""
    A = vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01), reading="published").model().dynamic_matrix()
    printed = {(0, 0): 441.8, (0, 4): -7652, (1, 1): 441.8, (1, 3): 7652, (2, 2): 916.3,
               (3, 1): 9.565, (3, 3): 280.2, (4, 0): -9.565, (4, 4): 280.2, (5, 5): 110.4}
    for (i, j), v in printed.items():
        assert abs(A[i, j] / v - 1) < 0.005, ((i, j), A[i, j], v)
    mask = np.ones((6, 6), bool)
    for ij in printed:
        mask[ij] = False
    assert np.all(np.abs(A[mask]) < 1e-9 * np.abs(A).max())


def test_blocks_found_automatically():
    md = vibmodel.paper_platform(0.2, (0.01,) * 3, reading="published").model().modes()
    assert set(md.blocks) == {("theta_X", "delta_Y"), ("theta_Y", "delta_X"), ("theta_Z",), ("delta_Z",)}
    assert md.degenerate == ((1, 2), (4, 5))


def test_published_rigid_chain_coordinates_are_appendix_c():
    """Rigid chain 1: U_r = [T_A1[:, :3], T_B1 e4] — three rotations at A1 in the bar frame, the slide along B1C1."""
    model = vibmodel.paper_platform(0.2, (0.01,) * 3, rigid_chain=1, reading="published").model()
    l = 0.2
    A1 = np.array([l / 2, 0, 0])
    x = np.array([0.5, 0, -np.sqrt(3) / 2])
    U = model.U
    assert U.shape == (6, 4)
    assert np.allclose(U[:3, 0], x) and np.allclose(U[3:, 0], np.cross(A1, x))
    assert np.allclose(U[:3, 3], 0) and np.allclose(U[3:, 3], [-0.5, 0, -np.sqrt(3) / 2])
    assert model.coordinates[3].endswith("delta")


def test_stiffness_lengths_are_swapped_in_published_reading():
    pub = vibmodel.paper_platform(0.2, reading="published")
    con = vibmodel.paper_platform(0.2, reading="consistent")
    b_pub, b_con = pub.chains[0].bars, con.chains[0].bars
    assert np.isclose(b_pub[0].effective_length, 0.2) and np.isclose(b_pub[1].effective_length, 0.4)
    assert np.isclose(b_con[0].effective_length, 0.4) and np.isclose(b_con[1].effective_length, 0.2)
    assert np.isclose(b_pub[0].length, 0.4)
