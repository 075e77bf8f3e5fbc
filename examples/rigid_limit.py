"""The rigid-chain results ARE the limit of the elastic ones (docs/method.md §8) — the paper says otherwise.

Scale chain 1's E and G by s: the four lowest eigenpulsations converge to the rigid-chain values
with an error ∝ 1/s, the two highest grow like √s. The factored stiffness and the Jacobi SVD of
vibmodel keep this visible up to s = 1e14 (a plain eigen-solve of the assembled matrices loses it
beyond s ≈ 1e8).

Run: python examples/rigid_limit.py [out.png]
"""
import sys

import numpy as np
import scipy.linalg as sla

import vibmodel


def main(out=None):
    l, d = 0.2, (0.03, 0.01, 0.02)
    rigid = vibmodel.paper_platform(l, d, rigid_chain=1).model().modes().eigenpulsations
    scales = np.logspace(0, 14, 15)
    err_svd, err_eigh, high = [], [], []
    for s in scales:
        model = vibmodel.paper_platform(l, d, E=(2.1e11 * s, 2.1e11, 2.1e11), G=(8e10 * s, 8e10, 8e10)).model()
        p = model.modes().eigenpulsations
        naive = np.sqrt(np.clip(np.sort(sla.eigh(model.stiffness, model.mass, eigvals_only=True))[::-1], 0, None))
        err_svd.append(np.max(np.abs(p[2:] / rigid - 1)))
        err_eigh.append(np.max(np.abs(naive[2:] / rigid - 1)))
        high.append(p[:2] / np.sqrt(s))
    print(f"rigid chain 1: {np.round(rigid, 4)} 1/s")
    print(f"{'s':>8} {'max rel. gap (vibmodel)':>24} {'(plain eigh)':>14} {'p1/sqrt(s)':>12} {'p2/sqrt(s)':>12}")
    for s, a, b, h in zip(scales, err_svd, err_eigh, high):
        print(f"{s:8.0e} {a:24.3e} {b:14.3e} {h[0]:12.5f} {h[1]:12.5f}")
    if out:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 4.5))
        ax.loglog(scales, err_svd, "o-", label="vibmodel (factored stiffness, Jacobi SVD)")
        ax.loglog(scales, err_eigh, "s--", label="plain eigh of assembled K, M")
        ax.loglog(scales, err_svd[1] * scales[1] / scales, ":", color="gray", label="∝ 1/s")
        ax.set_xlabel("stiffness scale s of chain 1")
        ax.set_ylabel("max |p_elastic / p_rigid − 1|, four lowest modes")
        ax.set_title("Rigid chain = limit of a stiffening elastic chain (case iv)")
        ax.legend()
        ax.grid(True, which="both", alpha=0.3)
        fig.savefig(out, dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
