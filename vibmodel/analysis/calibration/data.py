r"""Measured data for model updating: frequency responses (CSV, UFF dataset 58) and natural frequencies.

Formats (docs/calibration.md, "Data formats"):

* **FRF CSV** — a header ``frequency_hz,<output>/<input>.re,<output>/<input>.im,…`` (or ``omega_rad_s``
  first), the names being the model's signal names (``delta_Z/F_Z.re``); a column may carry its unit in
  brackets, ``delta_Z/F_Z.re [m/N]``, which must then be the channel's SI unit. Lines starting with ``#``
  and blank lines are skipped. Frequencies strictly increasing and ≥ 0; every value finite.
* **UFF dataset 58** (read with ``pyuff``) — one record per channel, function type 4 (FRF), abscissa in
  Hz; the response node/direction and the reference node/direction map to signals (:data:`UFF_DIRECTIONS`):
  direction ±1, ±2, ±3 → ``delta_X|Y|Z`` / ``F_X|Y|Z``, ±4, ±5, ±6 → ``theta_X|Y|Z`` / ``M_X|Y|Z`` (a negative
  direction flips the sign), the ordinate type 8 / 11 / 12 (displacement, velocity, acceleration) gives
  the output's suffix ``""``, ``_dot``, ``_ddot``; only the nodes named (default response 1, reference 1:
  the platform's reference point O) are read.
* **Modes CSV** — ``mode,frequency_hz[,<displacement signal>…]``: measured natural frequencies, with
  optional shape components (``theta_X … delta_Z``, any subset) used to pair them with model modes by MAC.

Every error is one :class:`~vibmodel.errors.InputError` naming ``measured`` (or ``modes``) and the line.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...config.reading import read_input_file
from ...errors import InputError, quote
from ...mechanics.screws import DELTA_LABELS, DELTA_UNITS, WRENCH_LABELS, WRENCH_UNITS

#: most bytes of one measured-data file (a 6 × 6 FRF on 10⁵ frequencies in CSV is ~50 MB)
MAX_DATA_BYTES = 256 * 2**20
#: UFF direction code → (output stem, input name)
UFF_DIRECTIONS = {1: ("delta_X", "F_X"), 2: ("delta_Y", "F_Y"), 3: ("delta_Z", "F_Z"),
                  4: ("theta_X", "M_X"), 5: ("theta_Y", "M_Y"), 6: ("theta_Z", "M_Z")}
#: UFF ordinate data type → output suffix (8 displacement, 11 velocity, 12 acceleration)
UFF_ORDINATES = {8: "", 11: "_dot", 12: "_ddot"}
#: frequency columns and their factor to a pulsation (1/s)
FREQUENCY_COLUMNS = {"frequency_hz": 2 * math.pi, "omega_rad_s": 1.0}


@dataclass(frozen=True)
class MeasuredFRF:
    """Measured frequency responses.

    Attributes
    ----------
    omega : ndarray
        Pulsations (1/s), strictly increasing, ≥ 0.
    channels : tuple of (str, str)
        ``(output, input)`` signal names of each column of ``H``.
    H : ndarray, complex, shape ``(len(omega), len(channels))``
        Output per input in SI units.
    source : str
        Where the data came from (for messages and the report).
    """

    omega: np.ndarray
    channels: tuple[tuple[str, str], ...]
    H: np.ndarray
    source: str = "measured"


@dataclass(frozen=True)
class MeasuredModes:
    """Measured natural frequencies, optionally with shape components.

    Attributes
    ----------
    omega : ndarray
        Natural pulsations (1/s), one per measured mode.
    labels : tuple of str
        The ``mode`` column.
    shape_signals : tuple of str
        Displacement signals the shape components are given for (may be empty).
    shapes : ndarray, shape ``(len(omega), len(shape_signals))``
    source : str
    """

    omega: np.ndarray
    labels: tuple[str, ...]
    shape_signals: tuple[str, ...] = ()
    shapes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    source: str = "modes"


def channel_unit(output: str, inp: str) -> str | None:
    """SI unit ``out/in`` of a motion channel in the ASCII form of the CSV header (``m/N``, ``rad/s2/N.m``);
    ``None`` for outputs whose unit is not a platform motion's (joints, chain wrenches)."""
    units = dict(zip(DELTA_LABELS, DELTA_UNITS, strict=True))
    stem, suffix = output, ""
    for s, t in (("_ddot", "/s2"), ("_dot", "/s")):
        if output.endswith(s):
            stem, suffix = output[: -len(s)], t
            break
    ins = dict(zip(WRENCH_LABELS, WRENCH_UNITS, strict=True))
    if stem not in units or inp not in ins:
        return None
    return f"{units[stem]}{suffix}/{ins[inp]}"


def _norm_unit(u: str) -> str:
    return u.replace(" ", "").replace("(", "").replace(")", "").replace("·", ".").replace("*", ".") \
        .replace("^2", "2").replace("²", "2")


def _lines(path: str | os.PathLike[str], field: str) -> list[tuple[int, str]]:
    """Numbered non-blank, non-comment lines of a text file."""
    raw = read_input_file(path, MAX_DATA_BYTES, "data file")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(field, f"not UTF-8 text (byte {e.start})") from None
    out = [(k + 1, s.strip()) for k, s in enumerate(text.splitlines())]
    out = [(k, s) for k, s in out if s and not s.startswith("#")]
    if not out:
        raise InputError(field, "the file is empty (no header, no data)")
    return out


def _column(name: str, line: int, field: str) -> tuple[str, str, str, str | None]:
    """``(output, input, part, unit)`` of a header entry ``out/in.re [unit]``."""
    head, unit = name, None
    if "[" in name:
        head, _, rest = name.partition("[")
        if not rest.endswith("]"):
            raise InputError(field, f"line {line}: column {quote(name)}: a unit is written [unit]")
        unit = rest[:-1].strip()
    head = head.strip()
    chan, dot, part = head.rpartition(".")
    out, slash, inp = chan.partition("/")
    if not (dot and slash and out and inp and part in ("re", "im")):
        raise InputError(field, f"line {line}: column {quote(name)} is not <output>/<input>.re or .im")
    if unit is not None:
        want = channel_unit(out, inp)
        if want is None or _norm_unit(unit) != _norm_unit(want):
            expected = f"the SI unit {want!r}" if want else "no unit (only platform-motion channels carry one)"
            raise InputError(field, f"line {line}: column {quote(name)}: unit {unit!r}, expected {expected}; "
                                    "values are read in SI, not converted")
    return out, inp, part, unit


def _header(names: list[str], line: int, field: str) -> tuple[float, list[tuple[str, str]], list[tuple[int, int]]]:
    """Frequency factor, channels and, per channel, the column indices of its real and imaginary parts."""
    first = names[0].strip()
    if first not in FREQUENCY_COLUMNS:
        raise InputError(field, f"line {line}: first column {quote(first)}: expected one of "
                                f"{list(FREQUENCY_COLUMNS)} (SI: Hz or 1/s)")
    parts: dict[tuple[str, str], dict[str, int]] = {}
    for j, name in enumerate(names[1:], start=1):
        out, inp, part, _ = _column(name, line, field)
        slot = parts.setdefault((out, inp), {})
        if part in slot:
            raise InputError(field, f"line {line}: column {quote(name)} appears twice")
        slot[part] = j
    if not parts:
        raise InputError(field, f"line {line}: no channel columns after {first!r}")
    for ch, slot in parts.items():
        if len(slot) != 2:
            missing = "im" if "re" in slot else "re"
            raise InputError(field, f"line {line}: channel {ch[0]}/{ch[1]} has no .{missing} column")
    return FREQUENCY_COLUMNS[first], list(parts), [(s["re"], s["im"]) for s in parts.values()]


def _row(text: str, line: int, names: list[str], field: str) -> list[float]:
    cells = text.split(",")
    if len(cells) != len(names):
        raise InputError(field, f"line {line}: {len(cells)} values, the header has {len(names)} columns")
    vals = []
    for c, name in zip(cells, names, strict=True):
        try:
            v = float(c)
        except ValueError:
            raise InputError(field, f"line {line}: column {quote(name.strip())}: not a number, got {quote(c)}") from None
        if not math.isfinite(v):
            raise InputError(field, f"line {line}: column {quote(name.strip())}: not a finite number, got {quote(c)}")
        vals.append(v)
    return vals


def check_frequencies(omega: np.ndarray, lines: list[int], field: str) -> None:
    """Pulsations ≥ 0 and strictly increasing, else an error naming the first offending line."""
    bad = np.flatnonzero(omega < 0)
    if bad.size:
        raise InputError(field, f"line {lines[bad[0]]}: frequency must be >= 0, got {omega[bad[0]]:g}")
    step = np.flatnonzero(np.diff(omega) <= 0)
    if step.size:
        k = step[0] + 1
        raise InputError(field, f"line {lines[k]}: frequencies must increase strictly, got {omega[k]:g} after "
                                f"{omega[k - 1]:g} (as pulsations, 1/s)")


def read_frf_csv(path: str | os.PathLike[str], field: str = "measured") -> MeasuredFRF:
    """Read measured FRFs from a CSV file (module documentation); raises :class:`InputError` naming ``field``."""
    lines = _lines(path, field)
    (hline, htext), rows = lines[0], lines[1:]
    names = htext.split(",")
    factor, channels, cols = _header(names, hline, field)
    if not rows:
        raise InputError(field, f"line {hline}: a header and no data rows")
    data = np.array([_row(t, k, names, field) for k, t in rows])
    omega = data[:, 0] * factor
    check_frequencies(omega, [k for k, _ in rows], field)
    H = np.column_stack([data[:, r] + 1j * data[:, i] for r, i in cols])
    return MeasuredFRF(omega, tuple(channels), H, str(path))


def write_frf_csv(data: MeasuredFRF) -> str:
    """The CSV text of :func:`read_frf_csv` (frequencies in Hz, 17 significant digits)."""
    head = ["frequency_hz"] + [f"{o}/{i}.{p}" for o, i in data.channels for p in ("re", "im")]
    out = [",".join(head)]
    f = data.omega / (2 * math.pi)
    for k in range(f.size):
        vals = [f[k]] + [x for h in data.H[k] for x in (h.real, h.imag)]
        out.append(",".join(f"{float(v):.17g}" for v in vals))
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ UFF dataset 58
def _uff_sets(path: str | os.PathLike[str], field: str) -> list[dict]:
    read_input_file(path, MAX_DATA_BYTES, "data file")          # regular, bounded, readable: named errors
    import pyuff  # deliberately lazy: only UFF input needs it
    try:
        sets = pyuff.UFF(os.fspath(path)).read_sets()
    except Exception as e:  # noqa: BLE001 - any parse failure of the third-party reader is one line
        raise InputError(field, f"cannot read as UFF: {type(e).__name__}: {str(e)[:120]}") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    frf = [s for s in sets if s.get("type") == 58]
    if not frf:
        raise InputError(field, "the UFF file holds no dataset 58 (function at nodal DOF)")
    return frf


def _label(s: dict, key: str) -> str:
    """A UFF axis-units label; ``NONE`` (pyuff's default) and blanks count as absent."""
    text = str(s.get(key, "") or "").strip()
    return "" if text.upper() == "NONE" else text


def _uff_channel(s: dict, k: int, nodes: tuple[int, int], field: str) -> tuple[str, str, float]:
    """``(output, input, sign)`` of record ``k``."""
    where = f"record {k + 1}"
    if int(s.get("func_type", 0)) != 4:
        raise InputError(field, f"{where}: function type {s.get('func_type')} is not 4 (frequency response)")
    if int(s.get("abscissa_spec_data_type", 18)) != 18:
        raise InputError(field, f"{where}: abscissa type {s.get('abscissa_spec_data_type')} is not 18 (frequency)")
    unit = _label(s, "abscissa_axis_units_lab")
    if unit and unit.lower() != "hz":
        raise InputError(field, f"{where}: abscissa unit {unit!r}, expected 'Hz'")
    for key, node in (("rsp_node", nodes[0]), ("ref_node", nodes[1])):
        if int(s.get(key, -1)) != node:
            raise InputError(field, f"{where}: {key} {s.get(key)} is not mapped (--uff-nodes {nodes[0]},{nodes[1]})")
    rd, fd = int(s.get("rsp_dir", 0)), int(s.get("ref_dir", 0))
    if abs(rd) not in UFF_DIRECTIONS or abs(fd) not in UFF_DIRECTIONS:
        raise InputError(field, f"{where}: directions {rd}, {fd} must be ±1…±6")
    kind = int(s.get("ordinate_spec_data_type", 8))
    if kind not in UFF_ORDINATES:
        raise InputError(field, f"{where}: ordinate type {kind} is not 8, 11 or 12 (displacement, velocity, "
                                "acceleration)")
    out = UFF_DIRECTIONS[abs(rd)][0] + UFF_ORDINATES[kind]
    inp = UFF_DIRECTIONS[abs(fd)][1]
    ounit = _label(s, "ordinate_axis_units_lab")
    want = channel_unit(out, inp)
    if ounit and want and _norm_unit(ounit) != _norm_unit(want):
        raise InputError(field, f"{where}: ordinate unit {ounit!r}, expected the SI unit {want!r} of {out}/{inp}")
    return out, inp, float(np.sign(rd) * np.sign(fd))


def read_uff(path: str | os.PathLike[str], nodes: tuple[int, int] = (1, 1), field: str = "measured") -> MeasuredFRF:
    """Read measured FRFs from UFF dataset-58 records (module documentation), all on one frequency grid."""
    sets = _uff_sets(path, field)
    channels: list[tuple[str, str]] = []
    cols = []
    omega: np.ndarray | None = None
    for k, s in enumerate(sets):
        out, inp, sign = _uff_channel(s, k, nodes, field)
        if (out, inp) in channels:
            raise InputError(field, f"record {k + 1}: channel {out}/{inp} appears twice")
        w = 2 * math.pi * np.asarray(s["x"], dtype=float)
        h = sign * np.asarray(s["data"], dtype=complex)
        if omega is None:
            omega = w
            check_frequencies(w, list(range(1, w.size + 1)), f"{field}: record {k + 1}: point")
        elif w.shape != omega.shape or not np.allclose(w, omega, rtol=1e-9, atol=0):
            raise InputError(field, f"record {k + 1}: its frequencies differ from record 1's (one grid for all)")
        if not np.all(np.isfinite(h)):
            raise InputError(field, f"record {k + 1}: point {int(np.flatnonzero(~np.isfinite(h))[0]) + 1}: "
                                    "not a finite number")
        channels.append((out, inp))
        cols.append(h)
    assert omega is not None
    return MeasuredFRF(omega, tuple(channels), np.column_stack(cols), str(path))


def read_measured(path: str | os.PathLike[str], nodes: tuple[int, int] = (1, 1), field: str = "measured") -> MeasuredFRF:
    """FRFs from ``path``: UFF when the name ends in ``.uff`` or ``.unv``, else CSV."""
    if os.fspath(path).lower().endswith((".uff", ".unv")):
        return read_uff(path, nodes, field)
    return read_frf_csv(path, field)


# ------------------------------------------------------------------ natural frequencies
def read_modes_csv(path: str | os.PathLike[str], field: str = "modes") -> MeasuredModes:
    """Measured natural frequencies (and shape components) from ``mode,frequency_hz[,signal…]``."""
    lines = _lines(path, field)
    (hline, htext), rows = lines[0], lines[1:]
    names = [s.strip() for s in htext.split(",")]
    if names[:2] != ["mode", "frequency_hz"]:
        raise InputError(field, f"line {hline}: the header must start mode,frequency_hz, got {quote(htext)}")
    signals = names[2:]
    for s in signals:
        if s not in DELTA_LABELS:
            raise InputError(field, f"line {hline}: column {quote(s)}: a shape component must be one of "
                                    f"{list(DELTA_LABELS)}")
    if len(set(signals)) != len(signals):
        raise InputError(field, f"line {hline}: a shape component appears twice")
    if not rows:
        raise InputError(field, f"line {hline}: a header and no data rows")
    labels, vals = [], []
    for k, t in rows:
        cells = t.split(",")
        if len(cells) != len(names):
            raise InputError(field, f"line {k}: {len(cells)} values, the header has {len(names)} columns")
        labels.append(cells[0].strip())
        vals.append(_row(",".join(cells[1:]), k, names[1:], field))
    v = np.array(vals)
    bad = np.flatnonzero(v[:, 0] <= 0)
    if bad.size:
        raise InputError(field, f"line {rows[bad[0]][0]}: frequency_hz must be > 0, got {v[bad[0], 0]:g}")
    return MeasuredModes(2 * math.pi * v[:, 0], tuple(labels), tuple(signals), v[:, 1:], str(path))


def as_frf(data: Any, field: str = "measured") -> MeasuredFRF:
    """``data`` as :class:`MeasuredFRF`: one already, or a path read by :func:`read_measured`."""
    if isinstance(data, MeasuredFRF):
        return data
    if isinstance(data, (str, os.PathLike)):
        return read_measured(data, field=field)
    raise InputError(field, f"must be a MeasuredFRF or a file path, got {type(data).__name__}")
