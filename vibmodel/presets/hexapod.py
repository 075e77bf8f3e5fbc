r"""A general 6-6 Gough–Stewart hexapod: six legs from platform joints to base joints.

Each leg is a chain of two bars — the piston rod (platform joint → mid-stroke point) and the
cylinder (mid-stroke → base joint) — with a spherical joint on the platform, a universal (UPS) or
spherical (SPS) joint on the base, and the actuator at mid-stroke. ``actuator="locked"`` models
the actuator as holding its length (the leg is an elastic strut: one constraint per leg, six in
all); ``actuator="free"`` releases the prismatic joint (the paper's free slider; the hexapod is then
a mechanism). An SPS leg has a redundant joint motion (spin about its own axis), which the chain
analysis reports.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..mechanics.bars import Bar, Material, Section
from ..mechanics.body import Body
from ..mechanics.chains import Chain
from ..mechanics.joints import Joint
from ..mechanics.platform import Platform
from ..mechanics.screws import Vector


def _t(v: Vector) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def hexapod_points(base_radius: float, platform_radius: float, height: float,
                   base_half_angle: float, platform_half_angle: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Platform and base joint points of the six legs (m; angles in rad).

    Base joints at ``120°k ± β_b`` on a circle of radius ``base_radius`` in the plane ``Z = −height``;
    platform joints at ``120°k ± (60° − β_p)`` on a circle of radius ``platform_radius`` in ``Z = 0``;
    leg ``2k`` joins base ``120°k + β_b`` to platform ``120°k + 60° − β_p``, leg ``2k+1`` joins
    ``120°k − β_b`` to ``120°k − 60° + β_p``.
    """
    legs = []
    for k in range(3):
        c = 2 * np.pi * k / 3
        for s in (+1, -1):
            ab = c + s * base_half_angle
            ap = c + s * (np.pi / 3 - platform_half_angle)
            P = np.array([platform_radius * np.cos(ap), platform_radius * np.sin(ap), 0.0])
            B = np.array([base_radius * np.cos(ab), base_radius * np.sin(ab), -height])
            legs.append((P, B))
    return legs


def _check_choices_and_sizes(legs: str, actuator: str, sizes: tuple[tuple[str, float], ...]) -> None:
    """Raise InputError unless ``legs`` and ``actuator`` are known and every named size (SI) is > 0 and
    within the range whose squares (and a section's ``d⁴``) stay finite."""
    if legs not in ("UPS", "SPS"):
        raise InputError("legs", f"must be 'UPS' or 'SPS', got {legs!r}")
    if actuator not in ("locked", "free"):
        raise InputError("actuator", f"must be 'locked' or 'free', got {actuator!r}")
    for name, v in sizes:
        if not np.isfinite(v) or v <= 0:
            raise InputError(name, f"must be > 0, got {v}")
        hi = 1e50 if name == "strut_diameter" else 1e100   # squares (and a section's d⁴) stay finite
        if not 1e-100 <= v <= hi:
            raise InputError(name, f"must be within 1e-100 … {hi:g} (SI), got {v}")


def _leg_axes(P: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(n, u1, u2)``: the unit leg axis from ``P`` to ``B`` and two unit axes ⟂ it (``u1`` horizontal)."""
    n = (B - P) / np.linalg.norm(B - P)
    u1 = np.cross(n, [0.0, 0.0, 1.0])
    u1 /= np.linalg.norm(u1)
    return n, u1, np.cross(n, u1)


def _platform_joint(i: int, P: np.ndarray, n: np.ndarray, u1: np.ndarray,
                    k6: tuple[float, ...] | None) -> Joint:
    """Leg ``i``'s (0-based) platform joint ``P<i+1>``: spherical, or a flexure of stiffnesses ``k6``."""
    if k6 is None:
        return Joint("spherical", _t(P), name=f"P{i + 1}")
    return Joint("flexure", _t(P), (_t(n), _t(u1)), name=f"P{i + 1}", stiffness=k6)


def _base_joint(i: int, B: np.ndarray, n: np.ndarray, u1: np.ndarray, u2: np.ndarray, legs: str,
                k6: tuple[float, ...] | None) -> Joint:
    """Leg ``i``'s (0-based) base joint ``B<i+1>``: a flexure of stiffnesses ``k6``, else universal
    (axes ``u1``, ``u2``) for ``"UPS"`` legs or spherical for ``"SPS"``."""
    if k6 is not None:
        return Joint("flexure", _t(B), (_t(n), _t(u1)), name=f"B{i + 1}", stiffness=k6)
    if legs == "UPS":
        return Joint("universal", _t(B), (_t(u1), _t(u2)), name=f"B{i + 1}")
    return Joint("spherical", _t(B), name=f"B{i + 1}")


def _actuator_joint(i: int, Mid: np.ndarray, n: np.ndarray, actuator: str, stiffness: float | None,
                    damping: float) -> Joint | None:
    """Leg ``i``'s (0-based) mid-stroke prismatic joint ``L<i+1>`` along ``n``: sprung (``stiffness`` N/m,
    ``damping`` N·s/m) when a stiffness is given, free for ``actuator="free"``; None for a locked actuator
    (no joint: the leg is one elastic strut)."""
    if stiffness is not None:
        return Joint("prismatic", _t(Mid), (_t(n),), name=f"L{i + 1}", stiffness=(float(stiffness),),
                     damping=(float(damping),) if damping else ())
    if actuator == "free":
        return Joint("prismatic", _t(Mid), (_t(n),), name=f"L{i + 1}")
    return None


def hexapod_platform(base_radius: float = 0.5, platform_radius: float = 0.3, height: float = 0.6,
                     base_half_angle: float = np.radians(15), platform_half_angle: float = np.radians(15),
                     legs: str = "UPS", actuator: str = "locked", strut_diameter: float = 0.02,
                     cylinder_diameters: tuple[float, float] | None = None, E: float = 2.1e11, G: float = 8e10,
                     mass: float = 20.0, inertia: Vector | None = None,
                     centre: Vector = (0.0, 0.0, 0.0), rigid_leg: int | None = None, density: float = 0.0,
                     actuator_stiffness: float | None = None, actuator_damping: float = 0.0,
                     flexure: Vector | None = None) -> Platform:
    """A 6-6 Gough–Stewart platform.

    The defaults (also those of ``vibmodel hexapod-config``) give a non-singular hexapod: base and
    platform joints 15° either side of their pair's centre line, 60° apart between the circles, so
    no leg lies in a radial plane and the six legs constrain all six motions (six non-zero
    eigenpulsations). Pairing both half-angles so that platform and base joints sit on the same
    radii (``platform_half_angle = 60° − base_half_angle``) makes every leg radial and the platform a
    mechanism with three zero-frequency motions.

    Parameters
    ----------
    base_radius, platform_radius, height : float
        Joint circles (m); the platform joints lie in ``Z = 0``, the base joints in ``Z = −height``.
    base_half_angle, platform_half_angle : float
        Half-separations of the joint pairs (rad).
    legs : {"UPS", "SPS"}
        Base joint universal (axes ⟂ the leg) or spherical.
    actuator : {"locked", "free"}
        Whether the mid-stroke prismatic joint is held (elastic strut) or released.
    strut_diameter : float
        Piston-rod diameter (solid circle), m.
    cylinder_diameters : (float, float) or None
        Cylinder tube outer/inner diameters, m (default ``2d``, ``1.5d``).
    E, G : float
        Steel moduli, Pa.
    mass : float
        Platform mass, kg.
    inertia : 3 floats or None
        Principal central inertia (kg·m²); default a disc of radius ``platform_radius``.
    centre : 3 floats
        Centre of mass, m.
    rigid_leg : int or None
        1-based index of a leg made rigid.
    density : float
        Density of the struts' steel, kg/m³ (0: massless bars, the paper's idealisation; 7850: steel).
    actuator_stiffness, actuator_damping : float or None
        With a stiffness (N/m), the mid-stroke prismatic joint is an actuator with that stiffness ``k_a``
        and damping (N·s/m) in series with the bars (``actuator`` is then ignored).
    flexure : 6 floats or None
        Flexure joints at both ends of every leg instead of the spherical/universal joints: stiffnesses
        ``[torsion, bending, bending, axial, shear, shear]`` about / along the leg axis (N·m/rad, N/m).
    """
    _check_choices_and_sizes(legs, actuator, (("base_radius", base_radius), ("platform_radius", platform_radius),
                                              ("height", height), ("strut_diameter", strut_diameter),
                                              ("mass", mass), ("E", E), ("G", G)))
    d = strut_diameter
    do, di = cylinder_diameters if cylinder_diameters is not None else (2 * d, 1.5 * d)
    if not (np.isfinite(density) and density >= 0):
        raise InputError("density", f"must be finite and >= 0, got {density}")
    steel = Material(E, G, name="steel", density=float(density))
    rod, cyl = Section.circle(d), Section.tube(do, di)
    k6 = None if flexure is None else tuple(float(v) for v in flexure)
    chains = []
    for i, (P, B) in enumerate(hexapod_points(base_radius, platform_radius, height,
                                              base_half_angle, platform_half_angle)):
        Mid = 0.5 * (P + B)
        n, u1, u2 = _leg_axes(P, B)
        joints = [_platform_joint(i, P, n, u1, k6)]
        mid = _actuator_joint(i, Mid, n, actuator, actuator_stiffness, actuator_damping)
        if mid is not None:
            joints.append(mid)
        joints.append(_base_joint(i, B, n, u1, u2, legs, k6))
        bars = (Bar(_t(P), _t(Mid), steel, rod), Bar(_t(Mid), _t(B), steel, cyl))
        chains.append(Chain(f"leg{i + 1}", bars, tuple(joints), rigid=(rigid_leg == i + 1)))
    if inertia is None:
        r = platform_radius
        inertia = (mass * r**2 / 4, mass * r**2 / 4, mass * r**2 / 2)
    body = Body.from_principal(mass, inertia, centre)
    return Platform(body, tuple(chains), name=f"hexapod {legs} {actuator}", reading="custom")
