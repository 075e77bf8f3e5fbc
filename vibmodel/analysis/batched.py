r"""Batched eigenpulsations: many configurations of one platform assembled and solved at once.

The structure exploited (method.md §3–5). A chain's released stiffness is (eq. 12, congruent form)

    ηK_chain = B (Bᵀ C B)⁻¹ Bᵀ,      C = Σ_bars T c_loc Tᵀ        (eqs. 9, 10)

with ``B = D N`` the scaled constraint basis (it depends on the joints only) and ``c_loc`` the
cantilever compliance of eqs. (6)–(7). ``c_loc`` is a sum of eight fixed patterns ``P_k`` weighted
by ``L/(G Ix)``, ``L/(E Iy)``, ``L/(E Iz)``, ``L/(E A)``, ``L³/(3 E Iz)``, ``L³/(3 E Iy)``,
``L²/(2 E Iy)``, ``L²/(2 E Iz)``. Hence the reduced chain compliance is a *linear combination of fixed
matrices*,

    Bᵀ C B = Σ_bars Σ_k f_k(E, G, A, I, L) Q_{bar,k},   Q_{bar,k} = Bᵀ T P_k Tᵀ B,

and a whole stack of configurations is one matrix product followed by small batched solves and a
batched symmetric eigen-solve of the whitened stiffness ``K̂ = L⁻¹ K_r L⁻ᵀ`` (``M_r = L Lᵀ``,
eqs. 17–19, 25).

Uniform geometric scaling by ``s`` (every point and stiffness length times ``s``, e.g. the paper's
``l``) is exact in the same kernel: with ``D_s = diag(I, s I)`` the transforms become
``T(s) = D_s T D_s⁻¹``, the joint screws span ``D_s span U``, so ``B(s) = D_s⁻¹ B`` and
``D_s⁻¹ P_k D_s⁻¹`` only rescales the patterns (by ``1``, ``s⁻²`` or ``s⁻¹``). In the coordinates
``Δ = D_s U q̃`` the reduced stiffness keeps the form ``Wᵀ (BᵀCB)⁻¹ W`` (``W = Uᵀ B`` fixed) and the
mass becomes ``Uᵀ D_s ηM D_s U``; eigenvalues do not depend on the choice of coordinates.

Everything numeric is held in :class:`State` (stacked arrays, leading axis = configuration); the
fixed part in :class:`Kernel`. Both are plain frozen dataclasses of arrays, so they pickle cheaply
to worker processes (``concurrent.futures`` or Dask).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from ..mechanics.bars import COMPLIANCE_ENTRIES, compliance_coefficients, compliance_patterns
from ..mechanics.platform import Platform
from ..mechanics.screws import skew

#: number of compliance patterns per bar (see the module docstring)
N_PATTERNS = len(COMPLIANCE_ENTRIES)
#: powers of ``1/s`` applied to the patterns under geometric scaling
_SCALE_POWERS = np.array([0, 0, 0, 2, 2, 2, 1, 1])


@dataclass(frozen=True)
class State:
    """Numeric data of a stack of configurations (SI units; leading axis: configuration, size N or 1).

    Attributes
    ----------
    E, G : ndarray (N, n_bars)
        Young's and shear moduli of every bar of the platform (chain by chain, body side first), Pa;
        NaN for rigid bars.
    A, Ix, Iy, Iz : ndarray (N, n_bars)
        Section area (m²), torsion constant and second moments (m⁴).
    L : ndarray (N, n_bars)
        Stiffness (effective) length, m.
    scale : ndarray (N,)
        Geometric scale factor ``s`` of every point relative to the compiled platform.
    mass : ndarray (N,)
        Body mass, kg.
    inertia : ndarray (N, 3, 3)
        Central inertia tensor, kg·m².
    centre : ndarray (N, 3)
        Centre of mass, m (already scaled).
    """

    E: np.ndarray
    G: np.ndarray
    A: np.ndarray
    Ix: np.ndarray
    Iy: np.ndarray
    Iz: np.ndarray
    L: np.ndarray
    scale: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    centre: np.ndarray

    @property
    def size(self) -> int:
        """Number of configurations ``N`` (1 for a broadcastable base state)."""
        return int(max(a.shape[0] for a in (self.E, self.scale, self.mass, self.inertia, self.centre)))

    def broadcast(self, n: int) -> State:
        """The same state with every array broadcast (read-only views) to ``n`` configurations."""
        def b(a: np.ndarray) -> np.ndarray:
            return np.broadcast_to(a, (n,) + a.shape[1:])
        return State(*(b(getattr(self, f)) for f in self.__dataclass_fields__))

    def varies_mass(self) -> bool:
        """Whether the (scaled) mass matrix differs between configurations."""
        return any(a.shape[0] > 1 and np.ptp(a, axis=0).any() for a in
                   (self.scale, self.mass, self.inertia, self.centre))


@dataclass(frozen=True)
class Kernel:
    """Fixed (geometry- and joint-dependent) part of a platform, compiled once by :func:`compile_kernel`.

    Attributes
    ----------
    dof : int
        Number of generalised coordinates ``n``.
    mechanism_dof : int
        Zero-stiffness motions (set exactly to zero, as :func:`vibmodel.analysis.modes.modes` does).
    U : ndarray (6, n)
        ``Δ = U q`` at scale 1.
    chain_bars : tuple of ndarray
        For each elastic, constraining chain: indices of its elastic bars in the :class:`State` arrays.
    Q : tuple of ndarray (n_b, 8, r, r)
        Reduced pattern matrices ``Bᵀ T P_k Tᵀ B`` of those bars.
    W : tuple of ndarray (n, r)
        ``Uᵀ B`` of each such chain.
    bar_index : tuple of (int, int)
        ``(chain, bar)`` of every column of the :class:`State` bar arrays.
    """

    dof: int
    mechanism_dof: int
    U: np.ndarray
    chain_bars: tuple[np.ndarray, ...]
    Q: tuple[np.ndarray, ...]
    W: tuple[np.ndarray, ...]
    bar_index: tuple[tuple[int, int], ...]


def base_state(platform: Platform) -> State:
    """The :class:`State` (N = 1) of ``platform`` as it is."""
    cols: dict[str, list[float]] = {k: [] for k in ("E", "G", "A", "Ix", "Iy", "Iz", "L")}
    for chain in platform.chains:
        for bar in chain.bars:
            ok = not bar.rigid and bar.material is not None and bar.section is not None
            vals = bar.stiffness_properties() if ok else (np.nan,) * 6 + (bar.effective_length,)
            for k, v in zip(cols, vals, strict=True):
                cols[k].append(float(v))
    row = {k: np.array(v, dtype=float).reshape(1, -1) for k, v in cols.items()}
    b = platform.body
    return State(**row, scale=np.ones(1), mass=np.array([float(b.mass)]),
                 inertia=np.asarray(b.inertia, dtype=float).reshape(1, 3, 3),
                 centre=np.asarray(b.centre, dtype=float).reshape(1, 3))


def compile_kernel(platform: Platform) -> Kernel:
    """Precompute the fixed matrices of ``platform`` for :func:`eigenpulsations`.

    Raises :class:`vibmodel.errors.LockedError` if the rigid chains lock the solid.
    """
    model = platform.model()
    U = np.array(model.U, dtype=float)
    P = compliance_patterns()
    chain_bars, Qs, Ws, bar_index = [], [], [], []
    col = 0
    for ci, chain in enumerate(platform.chains):
        idx = []
        for bi, bar in enumerate(chain.bars):
            bar_index.append((ci, bi))
            if not bar.rigid and bar.material is not None and bar.section is not None:
                idx.append(col)
            col += 1
        if chain.rigid:
            continue
        D, N = chain.constraint_basis_scaled()
        if N.shape[1] == 0:
            continue
        B = D[:, None] * N
        Q = []
        for j in idx:
            ci_, bi_ = bar_index[j]
            TB = platform.chains[ci_].bars[bi_].transform().T @ B          # Tᵀ B  (6, r)
            Q.append(np.einsum("ia,kij,jb->kab", TB, P, TB))
        r = B.shape[1]
        chain_bars.append(np.array(idx, dtype=int))
        Qs.append(np.array(Q).reshape(len(idx), N_PATTERNS, r, r) if idx else np.zeros((0, N_PATTERNS, r, r)))
        Ws.append(U.T @ B)
    for a in [U, *Qs, *Ws, *chain_bars]:
        a.setflags(write=False)
    return Kernel(model.dof, model.mechanism_dof, U, tuple(chain_bars), tuple(Qs), tuple(Ws), tuple(bar_index))


def _coefficients(state: State, cols: np.ndarray) -> np.ndarray:
    """Pattern weights ``f_k`` of the bars ``cols``, batch-last: shape (8 · n_b, N) (eqs. 6–7,
    rescaled by ``s`` for geometric scaling); row ``k · n_b + b`` is pattern ``k`` of bar ``b``."""
    E, G, A = (np.ascontiguousarray(a[:, cols].T) for a in (state.E, state.G, state.A))
    Ix, Iy, Iz, L = (np.ascontiguousarray(a[:, cols].T) for a in (state.Ix, state.Iy, state.Iz, state.L))
    f = np.stack(compliance_coefficients(E, G, A, Ix, Iy, Iz, L))            # (8, n_b, N|1)
    s = state.scale
    if np.any(s != 1.0):
        f = f * (1.0 / s)[None, None, :] ** _SCALE_POWERS[:, None, None]
    return f.reshape(-1, f.shape[-1])


def _chol_last(A: np.ndarray) -> np.ndarray:
    """Lower Cholesky factors of SPD matrices stored batch-last, ``A`` (r, r, N) → ``L`` (r, r, N).

    Vectorised over the batch, looping only over the (small) matrix dimension.
    """
    r = A.shape[0]
    L = np.zeros_like(A)
    for j in range(r):
        d = A[j, j] - np.einsum("kn,kn->n", L[j, :j], L[j, :j]) if j else A[j, j]
        L[j, j] = np.sqrt(d)
        inv = 1.0 / L[j, j]
        for i in range(j + 1, r):
            v = A[i, j] - np.einsum("kn,kn->n", L[i, :j], L[j, :j]) if j else A[i, j]
            L[i, j] = v * inv
    return L


def _forward_last(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Solve ``L X = B`` (``L`` lower, (r, r, N); ``B`` (r, m, N)) batch-last by forward substitution."""
    r = L.shape[0]
    X = np.empty(np.broadcast_shapes(B.shape, (r, 1, L.shape[-1])))
    for i in range(r):
        v = B[i] - np.einsum("kn,kmn->mn", L[i, :i], X[:i]) if i else B[i]
        X[i] = v / L[i, i]
    return X


def scaled_mass(state: State, U: np.ndarray) -> np.ndarray:
    r"""``Uᵀ D_s ηM D_s U`` stacked (N, n, n); ``ηM = [[J − m S², m S], [−m S, m I]]`` (method.md §5)."""
    m = state.mass.reshape(-1, 1, 1)
    S = skew(state.centre)
    J = state.inertia
    I3 = np.eye(3)
    shape = np.broadcast_shapes(J.shape, S.shape, m.shape)
    top = np.concatenate([np.broadcast_to(J - m * (S @ S), shape), np.broadcast_to(m * S, shape)], axis=-1)
    bot = np.concatenate([np.broadcast_to(-m * S, shape), np.broadcast_to(m * I3, shape)], axis=-1)
    etaM = np.concatenate([top, bot], axis=-2)
    ds = np.concatenate([np.ones((state.scale.shape[0], 3)), np.repeat(state.scale[:, None], 3, axis=1)], axis=1)
    etaM = etaM * ds[:, :, None] * ds[:, None, :]
    return U.T @ etaM @ U


def whitened_stiffness(kernel: Kernel, state: State, factor: bool = False) -> tuple[np.ndarray, np.ndarray]:
    r"""``(K̂, L)``: the whitened reduced stiffness ``L⁻¹ K_r L⁻ᵀ`` (N, n, n) and the mass Cholesky
    factor ``M̃ = L Lᵀ`` ((N|1, n, n); leading size 1 when the mass is the same for all configurations).

    ``K̂ = F Fᵀ`` with ``F = [L⁻¹ W_c R_c⁻ᵀ]_c`` and ``Bᵀ C B = R_c R_cᵀ`` per chain (eqs. 10, 12, 15).
    """
    n_cfg = state.size
    varies = state.varies_mass()
    Mt = scaled_mass(state if varies else _first(state), kernel.U)
    Mt = 0.5 * (Mt + np.swapaxes(Mt, -1, -2))
    if varies:
        Lm_last = _chol_last(np.ascontiguousarray(np.moveaxis(Mt, 0, -1)))
        Lc = np.moveaxis(Lm_last, -1, 0)
    else:
        Lc = np.linalg.cholesky(Mt)
    blocks = []
    for cols, Q, W in zip(kernel.chain_bars, kernel.Q, kernel.W, strict=True):
        r = W.shape[1]
        f = _coefficients(state, cols)                                     # (8 n_b, N)
        Qf = np.ascontiguousarray(np.swapaxes(Q, 0, 1)).reshape(-1, r * r)  # (8 n_b, r²)
        Cr = (Qf.T @ f).reshape(r, r, -1)                                  # Bᵀ C B, batch-last
        if varies:
            Wh = _forward_last(Lm_last, np.broadcast_to(W[:, :, None], W.shape + (n_cfg,)))  # L⁻¹ W (n, r, N)
        else:
            Wh = np.linalg.solve(Lc[0], W)[:, :, None]                     # (n, r, 1)
        Rr = _chol_last(Cr)
        blocks.append(_forward_last(Rr, np.swapaxes(Wh, 0, 1)))          # R⁻¹ (L⁻¹W)ᵀ  (r, n, N)
    if blocks:
        F = np.concatenate([np.broadcast_to(b, b.shape[:2] + (n_cfg,)) for b in blocks], axis=0)  # (R, n, N)
        if factor:                                   # K̂ = Fᵀ F, F batch-first (N, R, n)
            return np.ascontiguousarray(np.moveaxis(F, -1, 0)), Lc
        n = kernel.dof
        K_last = np.empty((n, n, n_cfg))
        for a in range(n):
            for b in range(a, n):
                K_last[a, b] = K_last[b, a] = np.einsum("kn,kn->n", F[:, a], F[:, b])   # (F Fᵀ)_ab
        K = np.ascontiguousarray(np.moveaxis(K_last, -1, 0))
    else:
        K = np.zeros((n_cfg, 0 if factor else kernel.dof, kernel.dof))
    return K, Lc


def _first(state: State) -> State:
    return replace(state, scale=state.scale[:1], mass=state.mass[:1], inertia=state.inertia[:1],
                   centre=state.centre[:1])


def eigenpulsations(kernel: Kernel, state: State, vectors: bool = False,
                    solver: str = "svd") -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenpulsations (1/s) of every configuration of ``state``, descending per row, like ``modes()``.

    Parameters
    ----------
    kernel : Kernel
    state : State
        N configurations (arrays with leading axis N, or 1 to broadcast).
    vectors : bool
        Also return the mass-normalised mode shapes as platform displacements ``Δ`` (rad, m) and the
        screw mass matrices ``ηM``, for mode tracking.
    solver : {"svd", "eigh"}
        ``"svd"`` (default): the eigenpulsations are the singular values of the stiffness factor
        ``F`` (``K̂ = Fᵀ F``), accurate to ``ε · p_max`` *absolutely in p* (not in p²), so the lowest
        mode keeps ~13 digits for ``p_max/p_min`` up to 10³; ``"eigh"``: eigenvalues of ``K̂``
        (about 1.5× faster, errors ``ε · p_max²`` in ``p²``). Shapes always come from ``eigh``.

    Returns
    -------
    p : ndarray (N, n)
        Eigenpulsations, descending; the ``mechanism_dof`` lowest are exactly 0 (eqs. 17–19, 25).
    shapes : ndarray (N, 6, n), only if ``vectors``
    eta_M : ndarray (N, 6, 6), only if ``vectors``
    """
    if solver not in ("svd", "eigh"):
        raise ValueError(f"solver must be 'svd' or 'eigh', got {solver!r}")
    n, k = kernel.dof, kernel.mechanism_dof
    if solver == "svd" and not vectors:
        F, Lc = whitened_stiffness(kernel, state, factor=True)
        sv = np.linalg.svd(F, compute_uv=False) if F.shape[1] else np.zeros((F.shape[0], 0))
        p = np.zeros((F.shape[0], n))
        m = min(n, sv.shape[1])
        p[:, :m] = sv[:, :m]                                                # descending already
        if k:
            p[:, n - k:] = 0.0
        return p
    K, Lc = whitened_stiffness(kernel, state)
    if vectors:
        lam, psi = np.linalg.eigh(K)
    else:
        lam = np.linalg.eigvalsh(K)
    if k:
        lam[:, :k] = 0.0
    p = np.sqrt(np.clip(lam, 0.0, None))[:, ::-1]
    if not vectors:
        return p
    if solver == "svd":                             # values from the factor, shapes from eigh
        p = cast(np.ndarray, eigenpulsations(kernel, state, solver="svd"))   # vectors=False: the array
    phi = np.linalg.solve(np.swapaxes(Lc, -1, -2), psi)[:, :, ::-1]       # L⁻ᵀ ψ, descending
    n_cfg = state.size
    s = np.broadcast_to(state.scale, (n_cfg,))
    delta = kernel.U @ phi                                                  # U q̃
    delta = np.concatenate([delta[:, :3], delta[:, 3:] * s[:, None, None]], axis=1)   # D_s U q̃
    eta_M = scaled_mass(replace(state, scale=np.ones_like(state.scale)), np.eye(6))
    return p, delta, np.broadcast_to(eta_M, (n_cfg, 6, 6))
