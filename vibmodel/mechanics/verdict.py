r"""One conditioning verdict per model: may the analyses trust it, and if not, which field is to blame.

The assembly's checks (:mod:`vibmodel.mechanics.conditioning`) decide what the *assembly* can resolve.
Every command then analyses the model in its own way — modes and statics in the well-conditioned
coordinates about the centre of mass, the state space (responses, FMUs, reports) in the model's own
coordinates at O, time histories on grids sampled by the highest eigenpulsation — so a model could be
fine for one command and not for the next (issue 24: a platform far from O gave finite modes but
"matrix is not positive definite" in ``static``). :func:`verdict` adds the two figures the other
analyses need and decides once; :attr:`Model.verdict <vibmodel.mechanics.platform.Model.verdict>`
holds it and every command consults it (``vibmodel.commands.core.load_model``) before any work:

* ``origin_ratio`` — ``m |c|² / J_min`` (``c`` the centre of mass, m; ``J_min`` the smallest principal
  central moment): the mass matrix about O is ``[[J + m c̃ᵀc̃, m c̃], [m c̃ᵀ, m I]]``, whose factorisation
  recovers ``J`` only to about ``ε · origin_ratio`` relative. Beyond :data:`ORIGIN_RATIO_LIMIT` (10¹⁰:
  ``J`` kept to ~2·10⁻⁶, so the state space's eigenpulsations to ~10⁻⁶) the model is refused, naming
  ``body.centre``. With rigid chains too: their coordinates are the joints' and the mass matrix is formed
  about the centre, but statics recovers every chain's joint motions from its stiffness at O (the paper
  platform with a rigid chain moved 1.4·10⁷ m from O gave finite modes, responses and report, and
  "LinAlgError: matrix is not positive definite" in ``static``).
* ``pulsation_max`` — the highest eigenpulsation, 1/s. Time histories resolve ``sin(p t)`` only while
  ``p t ≤ 10¹⁰`` rad (``vibmodel response``): beyond :data:`PULSATION_LIMIT` (10¹⁰ 1/s) not even the default
  1 s could be shown, so the model is refused, naming what makes the mode that fast (a chain that carries
  most of its strain energy, a bar material's ``density`` for a strut mode, else ``body.mass``).

The modes computed for the verdict are the model's own (``Model.modes()`` keeps them), so the verdict
costs nothing beyond one pass over the highest mode.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .conditioning import NumericalRangeError

#: largest ``m |c|² / J_min`` (dimensionless) for analyses at O
ORIGIN_RATIO_LIMIT = 1e10
#: highest eigenpulsation every command resolves, 1/s
PULSATION_LIMIT = 1e10
#: share of the highest mode's strain energy above which one chain is named as its cause
DOMINANT_SHARE = 0.9


@dataclass(frozen=True)
class Verdict:
    """Whether every analysis may trust a model, with the figures it was decided on.

    Attributes
    ----------
    origin_ratio : float
        ``m |c|² / J_min`` (dimensionless; 0 with the centre of mass at O).
    pulsation_max : float
        Highest eigenpulsation, 1/s.
    field : str
        The field to blame when refused (``""`` when accepted).
    reason : str
        Why, one line (``""`` when accepted).
    """

    origin_ratio: float
    pulsation_max: float
    field: str = ""
    reason: str = ""

    @property
    def accepted(self) -> bool:
        """True when every analysis may trust the model."""
        return not self.reason

    def require(self) -> None:
        """Raise the refusal as :class:`~vibmodel.mechanics.conditioning.NumericalRangeError` (an
        :class:`~vibmodel.errors.InputError` naming :attr:`field`); nothing when accepted."""
        if self.reason:
            raise NumericalRangeError(self.field, self.reason)

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {"origin_ratio": float(self.origin_ratio), "pulsation_max": float(self.pulsation_max),
                "accepted": self.accepted, "field": self.field, "reason": self.reason}


def origin_ratio(model: Any) -> float:
    """``m |c|² / J_min`` of the model's body (0 with the centre of mass at O)."""
    body = model.platform.body
    if not any(body.centre):
        return 0.0
    c2 = math.fsum(float(v) * float(v) for v in body.centre)
    J = np.asarray(body.inertia, dtype=float)
    big = float(np.max(np.abs(J))) or 1.0
    j_min = float(np.linalg.eigvalsh(J / big)[0]) * big
    return float(body.mass) * c2 / j_min if j_min > 0 else math.inf


def _pulsation_culprit(model: Any, md: Any) -> tuple[str, str]:
    """``(field, why)`` for the highest mode: a strut mode's material density, a chain carrying at least
    :data:`DOMINANT_SHARE` of its strain energy, else the body's mass."""
    label = md.labels[0] if len(md.labels) else "platform"
    chains = model.platform.chains
    if label.startswith("strut "):
        name = label[len("strut "):]
        for ch in chains:
            if ch.name == name:
                for b in ch.bars:
                    if getattr(b.material, "density", 0.0):
                        return f"materials.{b.material.name}.density", f"makes chain {name[:80]!r} vibrate"
    if model.struts is None and md.shapes_delta.shape[1]:
        d = md.shapes_delta[:, 0]
        energy = [0.0 if K is None else float(d @ K @ d) for K in model.chain_stiffness]
        total = math.fsum(energy)
        if total > 0 and math.isfinite(total):
            i = int(np.argmax(energy))
            if energy[i] >= DOMINANT_SHARE * total:
                return f"chains[{i}]", f"carries {energy[i] / total:.0%} of the strain energy of the highest mode, which"
    return "body.mass", f"{float(model.platform.body.mass)!r} kg, against the chains' stiffness,"


def verdict(model: Any) -> Verdict:
    """The :class:`Verdict` of an assembled ``model`` (see the module documentation)."""
    ratio = origin_ratio(model)
    md = model.modes()
    p = md.eigenpulsations
    p_max = float(p[0]) if p.size else 0.0
    if not ratio <= ORIGIN_RATIO_LIMIT:
        c = math.sqrt(math.fsum(float(v) * float(v) for v in model.platform.body.centre))
        return Verdict(ratio, p_max, "body.centre",
                       f"lies {c:.3g} m from O: the mass matrix about O keeps the body's inertia only to "
                       f"{min(ratio * 2.2e-16, 1.0):.1g} relative (m|c|²/J = {ratio:.3g}, limit {ORIGIN_RATIO_LIMIT:g}); "
                       "put O near the platform")
    if not p_max <= PULSATION_LIMIT:
        field, why = _pulsation_culprit(model, md)
        return Verdict(ratio, p_max, field,
                       f"{why} gives an eigenpulsation of {p_max:.3g} 1/s, above the {PULSATION_LIMIT:g} 1/s that "
                       "time histories resolve (sin(p·t) to 6 digits over 1 s)")
    return Verdict(ratio, p_max)
