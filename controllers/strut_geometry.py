r"""Where an actuated strut meets the platform: its extension sign and its platform-end velocity row.

A chain runs from its body end (``bars[0].start``) to its base end (``bars[-1].end``). The unit
vector ``n`` from the base end to the body end is the strut's line; ``P`` the body-end point (m, in
the frame of ``O``). The velocity of ``P`` along ``n`` for a platform twist ``Δ̇ = [θ̇; δ̇]`` at ``O``
(rad/s, m/s) is ``n · (δ̇ + θ̇ × P) = J Δ̇`` with ``J = [(P × n)ᵀ, nᵀ]`` (one row per strut) — the
signal an inertial (geophone) sensor on the platform end of the strut reads when the base is fixed;
with a moving base its absolute velocity adds ``J V_b`` (``V_b`` the base twist at ``O``).
"""
from __future__ import annotations

from typing import Any

import numpy as np


def strut_line(chain: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(P, e)``: the chain's body-end point and the vector from its base end to it (m)."""
    P = np.asarray(chain.bars[0].start, dtype=float)
    return P, P - np.asarray(chain.bars[-1].end, dtype=float)


def extension_sign(chain: Any, joint: Any) -> float:
    """``sign(a · e)``: +1 when the joint coordinate extends the chain (base end → body end)."""
    a = np.asarray(joint.screws()[3:, 0], dtype=float)
    if not chain.bars:
        return 1.0
    _, e = strut_line(chain)
    d = float(a @ e)
    return -1.0 if d < -1e-9 * float(np.linalg.norm(e)) else 1.0


def platform_end_rows(chains: Any, actuated: Any) -> np.ndarray:
    """``J`` (na × 6): for each actuated chain index, the row ``[(P × n)ᵀ, nᵀ]`` (module docstring;
    ``n`` the joint axis oriented to extend the strut when the chain has no bars)."""
    rows = []
    for c, joint, sign in actuated:
        ch = chains[c]
        if ch.bars:
            P, e = strut_line(ch)
            n = e / np.linalg.norm(e)
        else:       # a strut without bars: the joint's own point and axis
            P = np.asarray(joint.at, dtype=float)
            n = sign * np.asarray(joint.screws()[3:, 0], dtype=float)
        rows.append(np.concatenate([np.cross(P, n), n]))
    return np.array(rows).reshape(len(rows), 6)
