r"""Following modes along a sweep: by rank (sorted) or by shape continuity (MAC)."""
from __future__ import annotations

import numpy as np

TRACKINGS = ("sorted", "mac")


def mac_order(shapes: np.ndarray, eta_M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""Order modes along a sweep by shape continuity (modal assurance criterion w.r.t. the mass).

    ``MAC_ab = (φ_aᵀ ηM φ_b)² / ((φ_aᵀ ηM φ_a)(φ_bᵀ ηM φ_b))`` between the modes of consecutive
    values; the assignment maximising the total MAC (Hungarian algorithm) links them.

    Parameters
    ----------
    shapes : ndarray (N, 6, n)
        Mode shapes as platform displacements, in the sorted (descending) order of each row.
    eta_M : ndarray (N, 6, 6)

    Returns
    -------
    order : ndarray (N, n) of int
        ``tracked[i, j] = sorted[i, order[i, j]]``; row 0 is the identity.
    mac : ndarray (N − 1, n)
        MAC of each tracked mode between value ``i`` and ``i + 1``.
    """
    from scipy.optimize import linear_sum_assignment
    N, _, n = shapes.shape
    order = np.zeros((N, n), dtype=int)
    order[0] = np.arange(n)
    macs = np.ones((max(N - 1, 0), n))
    if N < 2:
        return order, macs
    a, b, M = shapes[:-1], shapes[1:], eta_M[1:]
    Mb = M @ b
    cross = np.einsum("nia,nib->nab", a, Mb)
    na = np.einsum("nia,nij,nja->na", a, M, a)
    nb = np.einsum("nia,nia->na", b, Mb)
    mac = cross**2 / (na[:, :, None] * nb[:, None, :])
    for i in range(N - 1):
        r, c = linear_sum_assignment(-mac[i])
        perm = np.empty(n, dtype=int)
        perm[r] = c
        order[i + 1] = perm[order[i]]
        macs[i] = mac[i][order[i], order[i + 1]]
    return order, macs


