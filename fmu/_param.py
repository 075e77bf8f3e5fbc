"""Parametric FMUs: tunable parameters whose model build runs inside the FMU, in the C runtime.

The numeric part of the build is a CasADi SX ``Function`` of one dense column ``p`` (every parameter
flattened, row-major within each) with the outputs ``M`` (n×n), ``F`` (n×r, K = F Fᵀ), ``G`` (n×nu),
``Cq``, ``Cv``, ``Ca`` (ny×n), ``zeta``, ``alpha``, ``beta`` (1×1), ``checks`` (nc×1) and, optionally,
``D0`` (ny×nu, a direct feedthrough of its own: D = D0 + Ca M⁻¹G).  n = 0 is allowed (a static gain
y = D0 u: M, F, G, Cq, Cv, Ca are empty and the damping outputs are ignored).  Its
straight-line instruction list is written to ``resources/lti_param.bin`` in the runtime's own op
set (see ``runtime/lti_param.h``); the runtime interprets it and adds what is no fixed expression:
the Cholesky factor of M, the one-sided Jacobi SVD of L⁻¹F (eigenpulsations ω and mass-normalised
modes Φ), the modal damping ``c_k = 2ζω_k + α + βω_k²`` and the block realisation the exact step uses.
``casadi`` is imported lazily (only parametric exports need it).
"""
from __future__ import annotations

import dataclasses
import math
import struct
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ._units import parse_unit

PARAM_FILE = "lti_param.bin"
FORMAT_VERSION = 2   # 2: the optional feedthrough D0 (its ny*nu slots after checks) and n = 0 allowed
RULES = {"finite": 0, "positive": 1, "nonnegative": 2}
OUTPUTS = ("M", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta", "checks", "D0")
#: outputs the Function may omit (the tape then holds zeros for them)
OPTIONAL = ("D0",)
#: largest accepted relative difference (per matrix, Frobenius norm) between the Function's nominal model and sys
CONSISTENCY_TOL = 1e-8
#: a build is a mechanism when omega_min <= MECHANISM * omega_max (as in the runtime)
MECHANISM = 1e-8

# the runtime's op codes (runtime/lti_param.h), keyed by CasADi's OP_* names
_OPS = ("CONST", "INPUT", "OUTPUT", "ASSIGN", "ADD", "SUB", "MUL", "DIV", "NEG", "SQ", "SQRT", "POW", "CONSTPOW",
        "FABS", "INV", "TWICE", "FMIN", "FMAX", "EXP", "LOG", "SIN", "COS", "TAN", "ATAN", "ATAN2", "SIGN",
        "COPYSIGN", "LT", "LE", "EQ", "NE", "NOT", "AND", "OR", "IF_ELSE_ZERO", "HYPOT")
OP_CODES = {name: i + 1 for i, name in enumerate(_OPS)}
_BINARY = {"ADD", "SUB", "MUL", "DIV", "POW", "CONSTPOW", "FMIN", "FMAX", "ATAN2", "COPYSIGN", "LT", "LE", "EQ",
           "NE", "AND", "OR", "IF_ELSE_ZERO", "HYPOT"}


@dataclass(frozen=True)
class Parameter:
    """One tunable parameter of a parametric FMU.

    ``name`` is the FMI name root (e.g. ``body.mass``); ``shape`` ``()`` for a scalar, ``(3,)``, ``(3, 3)``;
    ``start`` the row-major values (``len == prod(shape)``); ``unit`` an FMI unit string (``kg``, ``kg.m2``,
    ``Pa``, ``1``) or None; ``rule`` ``"positive"`` (> 0), ``"nonnegative"`` (>= 0) or ``"finite"``; every
    value must also be finite.
    """

    name: str
    shape: tuple[int, ...]
    start: tuple[float, ...]
    unit: str | None = None
    description: str | None = None
    rule: str = "positive"

    @property
    def size(self) -> int:
        """Number of scalars (``prod(shape)``, 1 for a scalar)."""
        return math.prod(self.shape)

    def element_names(self) -> tuple[str, ...]:
        """FMI 2 names of the scalars: ``name`` or ``name[i]`` / ``name[i,j]`` (1-based, row-major)."""
        if self.shape == ():
            return (self.name,)
        return tuple(f"{self.name}[{','.join(str(i + 1) for i in idx)}]" for idx in np.ndindex(*self.shape))


@dataclass(frozen=True)
class ParametricModel:
    """A model build ``p → (M, F, G, Cq, Cv, Ca, zeta, alpha, beta, checks)`` as a CasADi SX Function.

    ``function`` has ONE input ``p`` (a dense column of every parameter's scalars, in the order of
    ``parameters``); ``check_labels`` gives one message per entry of the output ``checks`` (an entry must
    be finite and > 0, else the build fails with that message).
    """

    function: Any
    parameters: tuple[Parameter, ...]
    check_labels: tuple[str, ...] = ()


@dataclass(frozen=True)
class ParamVariable:
    """An FMI variable of a parametric FMU: ``kind`` ``parameter`` or ``omega``.

    ``shape`` is the FMI 3 array shape (``()`` for a scalar variable, always ``()`` in FMI 2); ``first`` the
    index of its first scalar among the parameters (or omegas); ``start`` its row-major start values.
    """

    name: str
    kind: str
    vr: int
    unit: str | None
    description: str
    shape: tuple[int, ...]
    first: int
    start: tuple[float, ...] | None


@dataclass(frozen=True)
class ParamSpec:
    """A validated parametric model: the tape file body, its variables and structural sparsity."""

    model: ParametricModel
    n: int
    r: int
    nc: int
    body: bytes                    # lti_param.bin after the token and before the CRC (see file_bytes)
    omega: tuple[float, ...]       # nominal eigenpulsations (1/s), descending
    variables: tuple[ParamVariable, ...]
    g_cols: tuple[bool, ...]       # input k acts on the model (column k of G structurally non-zero)
    cq: np.ndarray                 # ny x n structural non-zeros of Cq, Cv; rows of Ca with a non-zero
    cv: np.ndarray
    ca_rows: tuple[bool, ...]
    d0: np.ndarray                 # ny x nu structural non-zeros of the feedthrough D0

    @property
    def np_scalars(self) -> int:
        """Number of parameter scalars (the length of the Function's input ``p``)."""
        return sum(p.size for p in self.model.parameters)

    def file_bytes(self, token: bytes, dims: tuple[int, int]) -> bytes:
        """``resources/lti_param.bin`` for the model token and ``(nu, ny)``."""
        nu, ny = dims
        head = b"LTIPARAM" + struct.pack("<Q", FORMAT_VERSION)
        head += struct.pack("<9Q", self.n, nu, ny, self.r, self.nc, self.np_scalars, len(self.model.parameters),
                            *struct.unpack("<2Q", self.body[:16]))
        data = head + token + self.body[16:]
        return data + struct.pack("<Q", zlib.crc32(data))


# ---- validation ---------------------------------------------------------------------------------

def _text(field: str, value: object) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{field}: expected a non-empty string, got {value!r}")
    for ch in value:
        if ord(ch) < 0x20 or ord(ch) == 0x7F or ch in "\ufffe\uffff":
            raise ValueError(f"{field}: contains the control character {ch!r}")
    if len(value.encode("utf-8")) > 1000:
        raise ValueError(f"{field}: longer than 1000 bytes")
    return value


def _is_shape(shape: object) -> bool:
    """Whether ``shape`` is a tuple of positive integers (bools excluded)."""
    return isinstance(shape, tuple) and all(isinstance(d, int) and not isinstance(d, bool) and d >= 1 for d in shape)


def _breaks(rule: str, v: float) -> bool:
    """Whether the start value ``v`` breaks ``rule`` (every value must also be finite)."""
    return not math.isfinite(v) or (rule == "positive" and not v > 0) or (rule == "nonnegative" and not v >= 0)


def _checked_start(field: str, p: Parameter) -> tuple[float, ...]:
    """The start values of ``p`` as floats: as many as its shape holds, each within its rule."""
    start = tuple(float(v) for v in p.start)
    if len(start) != p.size:
        raise ValueError(f"{field}.start: expected {p.size} values for shape {p.shape}, got {len(start)}")
    if p.rule not in RULES:
        raise ValueError(f"{field}.rule: expected one of {sorted(RULES)}, got {p.rule!r}")
    for k, v in enumerate(start):
        if _breaks(p.rule, v):
            raise ValueError(f"{field}.start[{k}]: {v!r} breaks the rule {p.rule!r} (and must be finite)")
    return start


def _check_parameter(i: int, p: object) -> Parameter:
    field = f"parametric.parameters[{i}]"
    if not isinstance(p, Parameter):
        raise ValueError(f"{field}: expected a fmu.Parameter, got {type(p).__name__}")
    _text(f"{field}.name", p.name)
    if any(ch.isspace() for ch in p.name) or '"' in p.name:
        raise ValueError(f"{field}.name: {p.name!r} contains white space or a quote")
    if not _is_shape(p.shape):
        raise ValueError(f"{field}.shape: expected a tuple of positive integers, got {p.shape!r}")
    start = _checked_start(field, p)
    if p.unit is not None:
        try:
            parse_unit(p.unit)
        except ValueError as exc:
            raise ValueError(f"{field}.unit: {exc}") from None
    if p.description is not None:
        _text(f"{field}.description", p.description)
    return dataclasses.replace(p, start=start)   # plain floats (numpy scalars would print as np.float64(...))


def _sx_function(f: Any) -> Any:
    import casadi

    if not isinstance(f, casadi.Function):
        raise ValueError(f"parametric.function: expected a casadi.Function, got {type(f).__name__}")
    if not f.is_a("SXFunction"):
        try:
            f = f.expand()
        except RuntimeError as exc:
            raise ValueError(f"parametric.function: cannot be expanded to an SX Function ({exc})") from None
    if f.has_free():
        raise ValueError(f"parametric.function: has free symbols {f.free_sx()}")
    return f


def _check_function(f: Any, np_total: int, n: int, nu: int, ny: int, nc: int) -> int:
    """Check inputs and outputs of the Function; returns r (columns of F)."""
    if f.n_in() != 1 or f.name_in(0) != "p":
        raise ValueError(f"parametric.function: expected ONE input named 'p', got {f.name_in()}")
    if (f.size1_in(0), f.size2_in(0)) != (np_total, 1):
        raise ValueError(f"parametric.function: input 'p' must be {np_total} x 1 (the parameters' scalars), "
                         f"got {f.size1_in(0)} x {f.size2_in(0)}")
    names = list(f.name_out())
    extra = sorted(set(names) - set(OUTPUTS))
    missing = [o for o in OUTPUTS if o not in names and o not in OPTIONAL]
    if extra or missing:
        raise ValueError(f"parametric.function: outputs must be exactly {list(OUTPUTS)} ({', '.join(OPTIONAL)} optional); "
                         f"unknown {extra}, missing {missing}")
    r = f.size2_out("F") if n else 0
    want = {"M": (n, n), "F": (n, r), "G": (n, nu), "Cq": (ny, n), "Cv": (ny, n), "Ca": (ny, n),
            "zeta": (1, 1), "alpha": (1, 1), "beta": (1, 1), "checks": (nc, 1), "D0": (ny, nu)}
    for name, shape in want.items():
        if name not in names:
            continue
        got = (f.size1_out(name), f.size2_out(name))
        # an empty matrix is empty whatever its other dimension (CasADi writes 0 x 0 for 0 x k)
        if got != shape and not (0 in shape and 0 in got):
            raise ValueError(f"parametric.function: output {name!r} must be {shape[0]} x {shape[1]}, "
                             f"got {got[0]} x {got[1]}")
    return r


def _dense(f: Any, ny: int | None = None, nu: int | None = None) -> Any:
    """``f`` with dense outputs in :data:`OUTPUTS` order; an absent ``D0`` becomes ``ny x nu`` zeros (default:
    the rows of ``Cq`` and the columns of ``G``)."""
    import casadi

    p = casadi.SX.sym("p", f.size1_in(0))
    outs = f(p=p)
    if "D0" not in outs:   # no feedthrough of its own: zeros of ny x nu (Cq has ny rows, G nu columns)
        outs["D0"] = casadi.SX.zeros(f.size1_out("Cq") if ny is None else ny, f.size2_out("G") if nu is None else nu)
    return casadi.Function(f.name() + "_dense", [p], [casadi.densify(outs[o]) for o in OUTPUTS], ["p"], list(OUTPUTS))


# ---- the tape -----------------------------------------------------------------------------------

def _op_names() -> dict[int, str]:
    import casadi

    return {getattr(casadi, f"OP_{name}"): name for name in _OPS if hasattr(casadi, f"OP_{name}")} | {
        v: k[3:] for k, v in vars(casadi).items() if k.startswith("OP_") and isinstance(v, int)
        and k[3:] not in _OPS}


def tape(f: Any) -> tuple[bytes, int]:
    """Instructions of the dense SX Function ``f`` as ``(records, sz_w)``: 4 little-endian u64 per
    instruction (op, dst, a, b) in the runtime's op set; OUTPUT ``(out, nz)`` (column-major nonzero)
    becomes a flat row-major slot over all outputs.

    Raises
    ------
    ValueError
        For an op outside the runtime's set (the message names it) or an incompletely written output.
    """
    names = _op_names()
    offsets, rows, cols, off = [], [], [], 0
    for o in range(f.n_out()):
        offsets.append(off)
        rows.append(f.size1_out(o))
        cols.append(f.size2_out(o))
        off += rows[-1] * cols[-1]
    written = np.zeros(off, dtype=int)
    recs = []
    for i in range(f.n_instructions()):
        name = names.get(f.instruction_id(i), str(f.instruction_id(i)))
        if name not in OP_CODES:
            raise ValueError(f"parametric.function: operation OP_{name} is not supported by the FMU runtime "
                             f"(supported: {', '.join(_OPS[3:])})")
        ins, outs = f.instruction_input(i), f.instruction_output(i)
        code = OP_CODES[name]
        if name == "CONST":
            bits = struct.unpack("<Q", struct.pack("<d", float(f.instruction_constant(i))))[0]
            recs.append((code, outs[0], bits, 0))
        elif name == "INPUT":
            recs.append((code, outs[0], ins[1], 0))
        elif name == "OUTPUT":
            o, nz = outs
            slot = offsets[o] + (nz % rows[o]) * cols[o] + nz // rows[o]
            written[slot] += 1
            recs.append((code, slot, ins[0], 0))
        else:
            recs.append((code, outs[0], ins[0], ins[1] if name in _BINARY else 0))
    if np.any(written != 1):
        raise ValueError("parametric.function: the densified outputs are not each written once")
    return b"".join(struct.pack("<4Q", *r) for r in recs), int(f.sz_w())


def _strings(items: list[str]) -> bytes:
    out = b""
    for s in items:
        raw = s.encode("utf-8")
        out += struct.pack("<Q", len(raw)) + raw + b"\0" * (-len(raw) % 8)
    return out


# ---- the nominal build (numpy, same algebra as the runtime) ------------------------------------

@dataclass(frozen=True)
class Build:
    """``A, B, C, D`` (SI) and the eigenpulsations ``omega`` (1/s, descending) of one build."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    omega: np.ndarray


def evaluate(f: Any, p: np.ndarray, dims: tuple[int, int, int] | None = None) -> dict[str, np.ndarray]:
    """The Function's outputs at ``p`` as dense numpy arrays; with ``dims = (n, nu, ny)`` each reshaped to
    its contract shape (CasADi returns an empty matrix as 0 x 0) and ``D0`` zeros when the Function has none."""
    out = {k: np.array(v.full(), dtype=float) for k, v in f(p=np.asarray(p, dtype=float)).items()}
    if dims is None:
        return out
    n, nu, ny = dims
    shapes = {"M": (n, n), "G": (n, nu), "Cq": (ny, n), "Cv": (ny, n), "Ca": (ny, n), "D0": (ny, nu)}
    out.setdefault("D0", np.zeros((ny, nu)))
    out["F"] = out["F"].reshape(n, -1) if n else np.zeros((0, 0))
    return out | {k: out[k].reshape(s) for k, s in shapes.items()}


def build(out: dict[str, np.ndarray], check_labels: tuple[str, ...]) -> Build:
    """The state space of the Function outputs ``out``: ``x = [q; q']``,
    ``A = [[0, I], [−M⁻¹K, −M⁻¹C_d]]``, ``C = [Cq − Ca M⁻¹K, Cv − Ca M⁻¹C_d]``, ``D = D0 + Ca M⁻¹ G`` with
    ``K = F Fᵀ`` and the modal damping ``C_d = M Φ diag(c) Φᵀ M``, ``c_k = 2ζω_k + α + βω_k²``.

    Raises
    ------
    ValueError
        If a check fails, M is not positive definite or the model is a mechanism.
    """
    checks = out["checks"].ravel()
    for label, v in zip(check_labels, checks, strict=True):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{label} (check value {v!r})")
    M, F = out["M"], out["F"]
    n = M.shape[0]
    D0 = out.get("D0", np.zeros((out["Cq"].shape[0], out["G"].shape[1])))
    if n == 0:   # a static gain: no modes, y = D0 u
        z = np.zeros((0, 0))
        return Build(z, np.zeros((0, D0.shape[1])), np.zeros((D0.shape[0], 0)), D0.copy(), np.zeros(0))
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ValueError("mass matrix not positive definite") from None
    X = sla.solve_triangular(L, F, lower=True)
    U, s, _ = np.linalg.svd(X, full_matrices=True) if X.size else (np.eye(n), np.zeros(0), None)
    omega = np.zeros(n)
    omega[:s.size] = s[:n]
    if not (np.all(np.isfinite(omega)) and omega[-1] > MECHANISM * omega[0]):
        raise ValueError("the platform is a mechanism")
    Phi = sla.solve_triangular(L.T, U, lower=False)
    zeta, alpha, beta = (float(out[k][0, 0]) for k in ("zeta", "alpha", "beta"))
    c = 2 * zeta * omega + alpha + beta * omega ** 2
    PM = Phi.T @ M
    MK = Phi @ np.diag(omega ** 2) @ PM
    MC = Phi @ np.diag(c) @ PM
    MG = Phi @ (Phi.T @ out["G"])
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-MK, -MC]])
    B = np.vstack([np.zeros_like(MG), MG])
    Ca = out["Ca"]
    C = np.hstack([out["Cq"] - Ca @ MK, out["Cv"] - Ca @ MC])
    return Build(A, B, C, Ca @ MG + D0, omega)


def _consistent(nominal: Build, sys_mats: tuple[np.ndarray, ...]) -> None:
    for name, X, S in zip("ABCD", (nominal.A, nominal.B, nominal.C, nominal.D), sys_mats, strict=True):
        scale = max(float(np.linalg.norm(S)), float(np.linalg.norm(X)))
        diff = float(np.linalg.norm(X - S))
        if diff > CONSISTENCY_TOL * scale:
            raise ValueError(f"parametric: the Function at the start values gives {name} differing from sys.{name} "
                             f"by {diff / scale:.3g} relative (> {CONSISTENCY_TOL:g}): they must describe the same model")


# ---- variables ----------------------------------------------------------------------------------

def _variables(params: list[Parameter], n: int, fmi_version: int, base_vr: int) -> tuple[ParamVariable, ...]:
    out: list[ParamVariable] = []
    vr, first = base_vr, 0
    for p in params:
        desc = p.description or f"parameter {p.name}"
        if fmi_version == 2:
            for k, name in enumerate(p.element_names()):
                out.append(ParamVariable(name, "parameter", vr, p.unit, desc, (), first + k, (p.start[k],)))
                vr += 1
        else:
            out.append(ParamVariable(p.name, "parameter", vr, p.unit, desc, p.shape, first, tuple(p.start)))
            vr += 1
        first += p.size
    omega_desc = "undamped eigenpulsation of the parametric model (descending order)"
    if n == 0:   # a static gain has no modes, hence no omega variable
        pass
    elif fmi_version == 2:
        out += [ParamVariable(f"omega[{k + 1}]", "omega", vr + k, "1/s", omega_desc, (), k, None) for k in range(n)]
    else:
        out.append(ParamVariable("omega", "omega", vr, "1/s", omega_desc, (n,), 0, None))
    return tuple(out)


def _checked_fields(model: object) -> tuple[ParametricModel, list[Parameter], tuple[str, ...]]:
    """``model`` (a :class:`ParametricModel`), its checked parameters and its check labels."""
    if not isinstance(model, ParametricModel):
        raise ValueError(f"parametric: expected a fmu.ParametricModel, got {type(model).__name__}")
    if not isinstance(model.parameters, tuple | list) or not model.parameters:
        raise ValueError("parametric.parameters: expected a non-empty tuple of fmu.Parameter")
    params = [_check_parameter(i, p) for i, p in enumerate(model.parameters)]
    labels = tuple(model.check_labels)
    for i, s in enumerate(labels):
        _text(f"parametric.check_labels[{i}]", s)
    return model, params, labels


def _check_unique(params: list[Parameter], variables: tuple, taken: set[str]) -> None:
    """Refuse two parameters of one name, and a variable name used twice or by a signal of ``sys``."""
    if len({p.name for p in params}) != len(params):
        raise ValueError("parametric.parameters: names must be unique")
    seen: set[str] = set()
    for v in variables:
        if v.name in taken or v.name in seen:
            raise ValueError(f"parametric.parameters: the name {v.name!r} is used twice (or by a signal of sys)")
        seen.add(v.name)


def check_parametric(model: object, sys_mats: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
                     fmi_version: int, base_vr: int, taken: set[str]) -> ParamSpec:
    """Validate ``model`` against the nominal system matrices ``(A, B, C, D)`` of ``sys``.

    ``base_vr`` is the first free value reference, ``taken`` the names already used.

    Raises
    ------
    ValueError
        Naming the offending field (``parametric...``).
    """
    pm, params, labels = _checked_fields(model)
    A, B, C, _ = sys_mats
    nx, nu, ny = A.shape[0], B.shape[1], C.shape[0]
    if nx % 2:
        raise ValueError(f"parametric: sys must have 2n states (q then q_dot; n = 0 for a static gain), got {nx}")
    n = nx // 2
    f = _sx_function(pm.function)
    np_total = sum(p.size for p in params)
    r = _check_function(f, np_total, n, nu, ny, len(labels))
    variables = _variables(params, n, fmi_version, base_vr)
    _check_unique(params, variables, taken)
    start = np.array([v for p in params for v in p.start])
    try:
        nominal = build(evaluate(f, start, (n, nu, ny)), labels)
    except ValueError as exc:
        raise ValueError(f"parametric: the start values give no valid model: {exc}") from None
    _consistent(nominal, sys_mats)
    g, cq, cv, ca, d0 = _structure(f, np_total, (n, nu, ny))
    return ParamSpec(model=dataclasses.replace(pm, parameters=tuple(params), check_labels=labels), n=n, r=r, nc=len(labels), body=_file_body(_dense(f, ny, nu), params, start, labels),
                     omega=tuple(float(w) for w in nominal.omega), variables=variables,
                     g_cols=tuple(bool(x) for x in np.asarray(g.any(axis=0)).ravel()), cq=cq, cv=cv,
                     ca_rows=tuple(bool(x) for x in np.asarray(ca.any(axis=1)).ravel()), d0=d0)


def _file_body(dense: Any, params: list[Parameter], start: np.ndarray, labels: tuple[str, ...]) -> bytes:
    """The parameter file after the header fields n … nvar and the token (see runtime/lti_param.h):
    ``sz_w ninstr``, then rules, starts, parameter offsets and sizes, the tape, names and check labels."""
    code, sz_w = tape(dense)
    body = struct.pack("<2Q", sz_w, dense.n_instructions())
    body += struct.pack(f"<{start.size}Q", *[RULES[p.rule] for p in params for _ in range(p.size)])
    body += np.asarray(start, dtype="<f8").tobytes()
    offs = np.cumsum([0] + [p.size for p in params])[:-1]
    body += struct.pack(f"<{2 * len(params)}Q", *[int(o) for o in offs], *[p.size for p in params])
    return body + code + _strings([e for p in params for e in p.element_names()]) + _strings(list(labels))


def _structure(f: Any, np_total: int, dims: tuple[int, int, int]) -> tuple[np.ndarray, ...]:
    """Structural non-zeros of ``G``, ``Cq``, ``Cv``, ``Ca``, ``D0``: entries not symbolically zero (an
    ``SX.zeros`` matrix is dense, but its entries are exact zeros); ``dims = (n, nu, ny)``."""
    import casadi

    n, nu, ny = dims
    symbolic = f(p=casadi.SX.sym("p", np_total))
    shapes = {"G": (n, nu), "Cq": (ny, n), "Cv": (ny, n), "Ca": (ny, n), "D0": (ny, nu)}

    def nonzero(name: str) -> np.ndarray:
        if name not in symbolic or 0 in shapes[name]:   # absent or empty (CasADi's 0 x 0)
            return np.zeros(shapes[name], dtype=bool)
        e = symbolic[name]
        return np.array([[not e[i, j].is_zero() for j in range(e.size2())] for i in range(e.size1())],
                        dtype=bool).reshape(e.size1(), e.size2())

    return tuple(nonzero(k) for k in shapes)
