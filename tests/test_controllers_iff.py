"""IFF / DVF on actuated struts against closed forms (issue 21).

Single-strut example (Preumont, *Vibration Control of Active Structures*, Springer, chapter on
collocated active damping, "Integral Force Feedback"): a mass ``m`` on a passive spring ``k_p``
(a rigid guide along Z with a sprung prismatic joint) and one actuated strut — an elastic bar of
axial stiffness ``k_b = EA/L`` in series with the actuator's spring ``k_a`` and force ``u``.
Eliminating the massless junction, the tension is ``N = k_s x − β u`` with ``k_s = (1/k_b + 1/k_a)⁻¹``,
``β = k_b/(k_a + k_b)``; with ``u = (g/s) N`` and ``m s² x = −k_p x − N``:

    s³ + βg s² + ω² s + βg z² = 0,     ω² = (k_p + k_s)/m,   z² = k_p/m.

Writing the roots ``ρ(−ζ ± j√(1−ζ²))`` and ``−r`` and matching coefficients gives
``ζ² = (ω² − ρ²)(ρ² − z²)/(4 ρ² z²)``, largest at ``ρ² = ωz``: ``ζ_max = (ω − z)/(2z)`` exactly, reached
at ``βg = 2ζρ³/(ρ² − z²) = ω √(ω/z)`` — Preumont's formulas, exact for one mode; ``β`` is the bar's
share (``β = 1`` for a rigid bar).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from controllers import design, design_struts, strut_plant
from controllers.root_locus import open_loop_pulsations, poles
from controllers.struts import iff_zeros
from vibmodel.errors import InputError
from vibmodel.mechanics.bars import Bar, Material, Section
from vibmodel.mechanics.body import Body
from vibmodel.mechanics.chains import Chain
from vibmodel.mechanics.joints import Joint
from vibmodel.mechanics.platform import Platform
from vibmodel.presets.hexapod import hexapod_platform

M_, KP, KA, L, D, E = 4.0, 2e5, 1e6, 0.3, 0.004, 2.1e11


def single_strut(m: float = M_) -> Platform:
    steel = Material(E, 8e10, name="steel")
    guide = Chain("guide", (Bar((0, 0, 0), (0, 0, -L), None, None, rigid=True),),
                  (Joint("prismatic", (0, 0, 0), ((0, 0, 1),), name="G", stiffness=(KP,)),), rigid=True)
    strut = Chain("strut", (Bar((0.1, 0, 0), (0.1, 0, -L), steel, Section.circle(D)),),
                  (Joint("prismatic", (0.1, 0, 0), ((0, 0, -1),), name="A", stiffness=(KA,)),))
    return Platform(Body.from_principal(m, (0.1, 0.1, 0.1)), (guide, strut), name="single strut", reading="custom")


def closed_forms(m: float = M_) -> tuple[float, float, float]:
    kb = E * math.pi * D**2 / 4 / L
    ks = 1 / (1 / kb + 1 / KA)
    return math.sqrt((KP + ks) / m), math.sqrt(KP / m), kb / (KA + kb)


def test_single_strut_optimum_gain_and_zeta_max_are_preumonts():
    w, z, beta = closed_forms()
    P = strut_plant(single_strut().model(), actuators=["A"], damping=0)
    assert open_loop_pulsations(P)[0] == pytest.approx(w, rel=1e-12)
    assert iff_zeros(P)[0] == pytest.approx(z, rel=1e-12)
    d = design_struts(P, "iff", mass_scales=(1,))
    assert d.gain == pytest.approx(w * math.sqrt(w / z) / beta, rel=1e-6)
    assert d.nominal_min_damping_ratio == pytest.approx((w - z) / (2 * z), rel=1e-9)
    (mode,) = d.modes
    assert mode.zeta_max == pytest.approx((w - z) / (2 * z), rel=1e-12)
    assert mode.zeta == pytest.approx((w - z) / (2 * z), rel=1e-9)
    assert abs(mode.pole) == pytest.approx(math.sqrt(w * z), rel=1e-6)
    # the closed loop itself is the cubic, for any gain
    for g in (0.1 * d.gain, d.gain, 30 * d.gain):
        ref = np.sort_complex(np.roots([1, beta * g, w * w, beta * g * z * z]))
        assert np.allclose(np.sort_complex(poles(P, "iff", g)), ref, rtol=1e-10, atol=0)


def test_single_strut_robust_set_is_the_worst_cubic():
    d = design_struts(strut_plant(single_strut().model(), actuators=["A"], damping=0), "iff")
    assert d.mass_scales == (0.5, 1.0, 2.0)
    per = []
    for s in d.mass_scales:        # the body's mass and inertia scaled: m s, so ω, z scale by 1/√s
        w, z, beta = closed_forms(M_ * s)
        r = np.roots([1, beta * d.gain, w * w, beta * d.gain * z * z])
        c = r[np.abs(r.imag) > 0]
        per.append(float(np.min(-c.real / np.abs(c))) if c.size else 1.0)
    assert d.worst_case_min_damping_ratio == pytest.approx(min(per), rel=1e-9)
    assert d.min_damping_by_scale == pytest.approx(per, rel=1e-9)
    w, z, _ = closed_forms()
    assert d.worst_case_min_damping_ratio < (w - z) / (2 * z)       # one gain cannot be optimal for all three


def test_structural_damping_is_honoured_with_actuator_stiffness():
    for plat in (hexapod_platform(actuator_stiffness=2e7),
                 hexapod_platform(actuator_stiffness=5e6, flexure=[236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7], mass=12.0)):
        m = plat.model()
        for zeta in (0.005, 0.02):
            ev = np.linalg.eigvals(strut_plant(m, damping=zeta).matrices["A"])
            assert np.min(-ev.real / np.abs(ev)) == pytest.approx(zeta, rel=1e-9)
            assert np.max(-ev.real / np.abs(ev)) == pytest.approx(zeta, rel=1e-9)


def test_scaled_plant_equals_the_rebuilt_platform():
    plat = hexapod_platform(actuator_stiffness=1e7, flexure=[236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7], centre=(0.01, -0.02, 0.05))
    P = strut_plant(plat.model(), inputs="base")
    b = plat.body
    for s in (0.5, 2.0):
        body = dataclasses.replace(b, mass=b.mass * s, inertia=tuple(tuple(v * s for v in row) for row in b.inertia))
        Q = strut_plant(dataclasses.replace(plat, body=body).model(), inputs="base")
        S = P.scaled(s)
        for a, r in ((S.mass, Q.mass), (S.damping, Q.damping), (S.G, Q.G)):
            assert np.allclose(a, r, rtol=0, atol=1e-11 * np.abs(r).max())


def test_signals_and_sensor_relation():
    P = strut_plant(hexapod_platform(actuator_stiffness=1e7).model(), inputs="wrench")
    sys = P.sys
    assert list(sys.input_labels) == ["F_X", "F_Y", "F_Z", "M_X", "M_Y", "M_Z"] + [f"u_L{i}" for i in range(1, 7)]
    assert list(sys.output_labels)[:6] == [f"N_L{i}" for i in range(1, 7)]
    C, Dm = np.asarray(sys.C), np.asarray(sys.D)
    iN, ix = slice(0, 6), slice(6, 12)
    # N = k_a x − u, row by row (no joint damper here)
    assert np.allclose(C[iN], 1e7 * C[ix], rtol=1e-12, atol=0)
    assert np.allclose(Dm[iN, 6:], 1e7 * Dm[ix, 6:] - np.eye(6), rtol=1e-12, atol=1e-12)
    # extension: a pure upward platform motion shortens no leg of this hexapod → every leg extends (x > 0)
    up = np.zeros(12)
    up[5] = 1e-6
    assert np.all(C[ix] @ up > 0)


def test_bad_choices_are_field_errors():
    m = hexapod_platform(actuator_stiffness=1e7).model()
    with pytest.raises(InputError, match="actuators"):
        strut_plant(m, actuators=["P1"])
    with pytest.raises(InputError, match="structure"):
        design_struts(strut_plant(m), "geophone")
    with pytest.raises(InputError, match="actuators"):
        strut_plant(hexapod_platform().model())
    with pytest.raises(InputError, match="objective"):
        design(strut_plant(m), "iff", "lqg")
    with pytest.raises(InputError, match="objective"):       # the transmissibility needs the base inputs
        design(strut_plant(m), "iff", "transmissibility")


def test_damp_files_through_the_python_api(tmp_path):
    import json

    from vibmodel.commands.damp_struts import StrutOptions, run_strut_damp
    plat = hexapod_platform(actuator_stiffness=1e7)
    s = run_strut_damp(plat, tmp_path, StrutOptions("dvf", structural_damping=0.0, mass_scales=(1.0,)))
    on_disk = json.loads((tmp_path / "damp.json").read_text())
    assert on_disk["gain"] == s["gain"] and on_disk["gain_unit"] == "N.s/m"
    assert {"nominal_min_damping_ratio", "worst_case_min_damping_ratio", "modes", "zero_frequency_poles"} <= set(on_disk)
    # the written controller closes the loop to the damping it reports (independent: the strut-level model)
    from test_controllers_iff_struts import dvf_poles
    lam = dvf_poles(plat, 1e7, s["gain"])
    lam = lam[np.abs(lam) > 1e-6 * s["modes"][0]["omega"]]
    assert float(np.min(-lam.real / np.abs(lam))) == pytest.approx(s["nominal_min_damping_ratio"], rel=1e-8)
    assert (tmp_path / "root_locus.png").read_bytes()[:4] == b"\x89PNG"
    npz = np.load(tmp_path / "controller.npz")
    assert list(npz["inputs"]) == [f"v_L{i}" for i in range(1, 7)]


def test_damp_cli_strut_structure_needs_sprung_prismatic_joints(tmp_path, capsys):
    from vibmodel.cli import main
    assert main(["damp", "paper:iv", "--structure", "iff", "-o", str(tmp_path / "o")]) == 2
    assert "actuators" in capsys.readouterr().err
    assert main(["damp", "paper:iv", "--structure", "iff", "--mass-scales", "1,-2", "-o", str(tmp_path / "o")]) == 2
    assert "--mass-scales" in capsys.readouterr().err
