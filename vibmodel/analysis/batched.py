r"""Batched eigenpulsations: many configurations of one platform assembled and solved at once.

The structure exploited (docs/method.md §3–5). A chain's released stiffness is (eq. 12, congruent form)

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
from typing import TYPE_CHECKING

import numpy as np

from ..mechanics.bars import COMPLIANCE_ENTRIES, compliance_coefficients, compliance_patterns
from ..mechanics.screws import skew

if TYPE_CHECKING:
    from ..mechanics.platform import Platform

#: number of compliance patterns per bar (see the module docstring)
N_PATTERNS = len(COMPLIANCE_ENTRIES)
#: powers of ``1/s`` applied to the patterns under geometric scaling
_SCALE_POWERS = np.array([0, 0, 0, 2, 2, 2, 1, 1])
#: relative accuracy the "auto" solver guarantees per row (10× below the sweep's 1e-10 contract)
EIGH_TOL = 1e-11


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
        return any(a.shape[0] > 1 and a.strides[0] != 0 and np.ptp(a, axis=0).any() for a in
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
    chain_bars: tuple
    Q: tuple
    W: tuple
    bar_index: tuple


def base_state(platform: Platform) -> State:
    """The :class:`State` (N = 1) of ``platform`` as it is."""
    cols: dict[str, list[float]] = {k: [] for k in ("E", "G", "A", "Ix", "Iy", "Iz", "L")}
    for chain in platform.chains:
        for bar in chain.bars:
            ok = not bar.rigid and bar.material is not None and bar.section is not None
            m, s = bar.material, bar.section
            vals = (m.E, m.G, s.A, s.Ix, s.Iy, s.Iz, bar.effective_length) if ok else (np.nan,) * 6 + (bar.effective_length,)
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
    r"""``Uᵀ D_s ηM D_s U`` stacked (N, n, n); ``ηM = [[J − m S², m S], [−m S, m I]]`` (docs/method.md §5)."""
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


def _constant(a: np.ndarray) -> bool:
    """Whether every configuration (leading axis) holds the same values."""
    return a.shape[0] == 1 or a.strides[0] == 0 or bool(np.all(a == a[:1]))


def _chain_constant(state: State, cols: np.ndarray) -> bool:
    """Whether a chain's bar data (and the geometric scale) are the same in every configuration."""
    return _constant(state.scale) and all(
        _constant(getattr(state, f)[:, cols]) for f in ("E", "G", "A", "Ix", "Iy", "Iz", "L"))


def _factor_blocks(kernel: Kernel, state: State) -> tuple[list, np.ndarray]:
    r"""``(blocks, L)``: per constraining chain the block ``R_c⁻¹ (L⁻¹ W_c)ᵀ`` of the whitened stiffness
    factor ``F``, batch-last (r_c, n, N) — or (r_c, n, 1) when it is the same for every configuration;
    ``K̂ = Fᵀ F = Σ_c F_cᵀ F_c``, ``Bᵀ C B = R_c R_cᵀ`` (eqs. 10, 12, 15); and the mass Cholesky factor
    ``M̃ = L Lᵀ`` ((N|1, n, n)).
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
    first = _first_all(state)
    for cols, Q, W in zip(kernel.chain_bars, kernel.Q, kernel.W, strict=True):
        r = W.shape[1]
        const = _chain_constant(state, cols)
        f = _coefficients(first if const else state, cols)                 # (8 n_b, N|1)
        Qf = np.ascontiguousarray(np.swapaxes(Q, 0, 1)).reshape(-1, r * r)  # (8 n_b, r²)
        Cr = (Qf.T @ f).reshape(r, r, -1)                                  # Bᵀ C B, batch-last
        if varies:
            Wh = _forward_last(Lm_last, np.broadcast_to(W[:, :, None], W.shape + (n_cfg,)))  # L⁻¹ W (n, r, N)
        else:
            Wh = np.linalg.solve(Lc[0], W)[:, :, None]                     # (n, r, 1)
        blocks.append(_forward_last(_chol_last(Cr), np.swapaxes(Wh, 0, 1)))  # R⁻¹ (L⁻¹W)ᵀ  (r, n, N|1)
    return blocks, Lc


def _factor_rows(blocks: list, n: int, rows: np.ndarray) -> np.ndarray:
    """The factor ``F`` of configurations ``rows``, batch-first (len(rows), R, n)."""
    parts = [b[..., rows] if b.shape[-1] > 1 else np.broadcast_to(b, b.shape[:2] + (rows.size,)) for b in blocks]
    if not parts:
        return np.zeros((rows.size, 0, n))
    return np.ascontiguousarray(np.moveaxis(np.concatenate(parts, axis=0), -1, 0))


def _gram(blocks: list, n: int, n_cfg: int) -> np.ndarray:
    """``K̂ = Σ_c F_cᵀ F_c`` batch-first (N, n, n); constant blocks are summed once."""
    K_last = np.zeros((n, n, 1))
    varying = []
    for b in blocks:
        if b.shape[-1] == 1:
            K_last += (b[:, :, 0].T @ b[:, :, 0])[:, :, None]
        else:
            varying.append(b)
    if not varying:
        return np.ascontiguousarray(np.broadcast_to(K_last[:, :, 0], (n_cfg, n, n)))
    F = np.concatenate(varying, axis=0) if len(varying) > 1 else varying[0]
    Fb = np.ascontiguousarray(np.moveaxis(F, -1, 0))                      # (N, R_v, n)
    K = np.matmul(np.swapaxes(Fb, 1, 2), Fb)
    K += K_last[:, :, 0]
    return K


def whitened_stiffness(kernel: Kernel, state: State, factor: bool = False) -> tuple[np.ndarray, np.ndarray]:
    r"""``(K̂, L)``: the whitened reduced stiffness ``L⁻¹ K_r L⁻ᵀ`` (N, n, n) and the mass Cholesky
    factor ``M̃ = L Lᵀ`` ((N|1, n, n); leading size 1 when the mass is the same for all configurations).

    With ``factor=True`` the first item is instead the factor ``F`` (N, R, n), ``K̂ = Fᵀ F``.
    """
    blocks, Lc = _factor_blocks(kernel, state)
    n_cfg, n = state.size, kernel.dof
    if factor:
        return _factor_rows(blocks, n, np.arange(n_cfg)), Lc
    return _gram(blocks, n, n_cfg), Lc


def _first(state: State) -> State:
    return replace(state, scale=state.scale[:1], mass=state.mass[:1], inertia=state.inertia[:1],
                   centre=state.centre[:1])


def _first_all(state: State) -> State:
    """The first configuration of ``state`` (every array sliced to size 1)."""
    return State(*(getattr(state, f)[:1] for f in state.__dataclass_fields__))


def _singular_values(F: np.ndarray, n: int) -> np.ndarray:
    """Singular values of a batch-first factor (N, R, n), padded with zeros to n, descending."""
    sv = np.linalg.svd(F, compute_uv=False) if F.shape[1] else np.zeros((F.shape[0], 0))
    p = np.zeros((F.shape[0], n))
    m = min(n, sv.shape[1])
    p[:, :m] = sv[:, :m]
    return p


def ill_conditioned(p: np.ndarray, mechanism_dof: int, tol: float = EIGH_TOL) -> np.ndarray:
    r"""Rows whose ``eigh`` eigenpulsations may miss ``tol`` relative accuracy, shape (N,) bool.

    A symmetric eigensolver errs by about ``ε ‖K̂‖ = ε p_max²`` in ``p²``, i.e. ``ε (p_max/p_min)²``
    relative in the lowest ``p`` (measured: 0.1–0.4 of that bound); the mechanism modes (exact zeros)
    do not count.
    """
    n = p.shape[1] - mechanism_dof
    if n <= 0:
        return np.zeros(p.shape[0], dtype=bool)
    pmax, pmin = p[:, 0], p[:, n - 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        return ~(np.finfo(float).eps * (pmax / pmin) ** 2 <= tol)


def eigenpulsations(kernel: Kernel, state: State, vectors: bool = False,
                    solver: str = "auto") -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenpulsations (1/s) of every configuration of ``state``, descending per row, like ``modes()``.

    Parameters
    ----------
    kernel : Kernel
    state : State
        N configurations (arrays with leading axis N, or 1 to broadcast).
    vectors : bool
        Also return the mass-normalised mode shapes as platform displacements ``Δ`` (rad, m) and the
        screw mass matrices ``ηM``, for mode tracking.
    solver : {"auto", "svd", "eigh"}
        ``"eigh"``: eigenvalues of ``K̂`` (errors ``ε p_max²`` in ``p²``); ``"svd"``: singular values
        of the factor ``F`` (``K̂ = Fᵀ F``), accurate to ``ε p_max`` absolutely in ``p``, about twice
        the cost; ``"auto"`` (default): ``eigh``, then ``svd`` for the rows :func:`ill_conditioned`
        flags, so every row keeps ``EIGH_TOL`` relative accuracy at nearly the cost of ``eigh``.
        Shapes always come from ``eigh``.

    Returns
    -------
    p : ndarray (N, n)
        Eigenpulsations, descending; the ``mechanism_dof`` lowest are exactly 0 (eqs. 17–19, 25).
    shapes : ndarray (N, 6, n), only if ``vectors``
    eta_M : ndarray (N, 6, 6), only if ``vectors``
    """
    if solver not in ("auto", "svd", "eigh"):
        raise ValueError(f"solver must be 'auto', 'svd' or 'eigh', got {solver!r}")
    n, k = kernel.dof, kernel.mechanism_dof
    n_cfg = state.size
    blocks, Lc = _factor_blocks(kernel, state)
    if solver == "svd" and not vectors:
        p = _singular_values(_factor_rows(blocks, n, np.arange(n_cfg)), n)
    else:
        K = _gram(blocks, n, n_cfg)
        lam = np.linalg.eigvalsh(K)             # the values of both paths: bit-identical with and without shapes
        if vectors:
            psi = np.linalg.eigh(K)[1]
        if k:
            lam[:, :k] = 0.0
        p = np.sqrt(np.clip(lam, 0.0, None))[:, ::-1]
        redo = np.ones(n_cfg, dtype=bool) if solver == "svd" else (
            ill_conditioned(p, k) if solver == "auto" else np.zeros(n_cfg, dtype=bool))
        if redo.any():
            p[redo] = _singular_values(_factor_rows(blocks, n, np.flatnonzero(redo)), n)
    if k:
        p[:, n - k:] = 0.0
    if not vectors:
        return p
    phi = np.linalg.solve(np.swapaxes(Lc, -1, -2), psi)[:, :, ::-1]       # L⁻ᵀ ψ, descending
    s = np.broadcast_to(state.scale, (n_cfg,))
    delta = kernel.U @ phi                                                  # U q̃
    delta = np.concatenate([delta[:, :3], delta[:, 3:] * s[:, None, None]], axis=1)   # D_s U q̃
    eta_M = scaled_mass(replace(state, scale=np.ones_like(state.scale)), np.eye(6))
    return p, delta, np.broadcast_to(eta_M, (n_cfg, 6, 6))
