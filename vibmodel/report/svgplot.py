"""Bode diagrams as inline SVG: magnitude in dB with the channel's unit, phase in degrees, pulsation
(1/s) on the bottom axis and frequency (Hz) on the top axis, resonances marked and labelled.

Inline SVG keeps the report one self-contained file whose axes and labels are text (searchable,
sharp at any zoom), and lets a channel selector show any of the 36 input→output pairs cheaply.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .style import esc

#: colours of the curves, in order (colour-blind safe palette)
PALETTE = ("#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442")


@dataclass(frozen=True)
class Curve:
    """One frequency response to draw: ``H`` (complex, output unit per input unit) on the plot's grid."""

    label: str
    H: np.ndarray
    color: str = PALETTE[0]


@dataclass(frozen=True)
class Marker:
    """A resonance: vertical line at ``omega`` (1/s) labelled ``label``; a peak marker at ``gain`` (|H|) if given."""

    omega: float
    label: str
    gain: float | None = None
    color: str = "#555"


def magnitude_db(H: np.ndarray) -> np.ndarray:
    """``20 log10 |H|`` (dB re 1 unit); ``-inf`` where ``H = 0``."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(np.abs(H))


def phase_deg(H: np.ndarray) -> np.ndarray:
    """Phase of ``H`` in degrees, wrapped to (−180°, 180°]."""
    return np.degrees(np.angle(H))


def _nice_step(span: float, target: int = 6) -> float:
    raw = span / max(target, 1)
    mag = 10.0 ** math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if raw <= m * mag:
            return m * mag
    return 10 * mag


def db_range(curves: Sequence[Curve], floor_span: float = 140.0) -> tuple[float, float]:
    """Magnitude axis limits (dB): the data's range, at most ``floor_span`` dB below the top, in 10 dB steps."""
    vals = np.concatenate([magnitude_db(c.H) for c in curves]) if curves else np.zeros(1)
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return -20.0, 0.0
    hi = math.ceil(float(vals.max()) / 10.0) * 10.0 + 10.0
    lo = max(math.floor(float(vals.min()) / 10.0) * 10.0, hi - floor_span)
    return (lo, hi) if hi > lo else (hi - 20.0, hi)


def _polyline(xs: np.ndarray, ys: np.ndarray, color: str, jump: float | None = None) -> str:
    """SVG polylines through finite points; a new polyline wherever ``|Δy| > jump`` (phase wraps)."""
    out: list[list[str]] = []
    pts: list[str] = []
    last = None
    for x, y in zip(xs, ys, strict=True):
        if not (math.isfinite(x) and math.isfinite(y)):
            last = None
            if pts:
                out.append(pts)
            pts = []
            continue
        if jump is not None and last is not None and abs(y - last) > jump and pts:
            out.append(pts)
            pts = []
        pts.append(f"{x:.1f},{y:.1f}")
        last = y
    if pts:
        out.append(pts)
    return "".join(f"<polyline fill='none' stroke='{color}' stroke-width='1.4' points='{' '.join(p)}'/>"
                   for p in out if len(p) > 1)


@dataclass(frozen=True)
class _Frame:
    """Pixel geometry of the two panels and the data ranges they show."""

    w0: float
    w1: float
    lo: float
    hi: float
    width: int
    left: int = 72
    right: int = 20
    top: int = 58
    gap: int = 46
    hm: int = 250
    hp: int = 150

    @property
    def pw(self) -> int:
        return self.width - self.left - self.right

    @property
    def yp0(self) -> int:
        return self.top + self.hm + self.gap

    @property
    def height(self) -> int:
        return self.yp0 + self.hp + 46

    def x(self, v: Any) -> Any:
        """Pixel x of pulsation(s) ``v`` (1/s), log scale."""
        l0, l1 = math.log10(self.w0), math.log10(self.w1)
        return self.left + (np.log10(v) - l0) / (l1 - l0) * self.pw

    def ym(self, db: Any) -> Any:
        """Pixel y of magnitude(s) in dB (clipped to the panel)."""
        return self.top + (self.hi - np.clip(db, self.lo, self.hi)) / (self.hi - self.lo) * self.hm

    def yp(self, deg: Any) -> Any:
        """Pixel y of phase(s) in degrees."""
        return self.yp0 + (180.0 - np.asarray(deg)) / 360.0 * self.hp


def _ticks(lo: float, hi: float) -> list[float]:
    """1-2-5 ticks of a log axis between ``lo`` and ``hi``."""
    return [m * 10.0**k for k in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
            for m in (1, 2, 5) if lo <= m * 10.0**k <= hi]


def _x_axes(f: _Frame) -> list[str]:
    """Vertical grid, bottom axis in 1/s, top axis in Hz."""
    s = []
    for v in _ticks(f.w0, f.w1):
        x = float(f.x(v))
        dash = "" if math.log10(v).is_integer() else " stroke-dasharray='2,3'"
        for y0, h in ((f.top, f.hm), (f.yp0, f.hp)):
            s.append(f"<line x1='{x:.1f}' x2='{x:.1f}' y1='{y0}' y2='{y0 + h}' stroke='#e3e6ea'{dash}/>")
        s.append(f"<text x='{x:.1f}' y='{f.yp0 + f.hp + 15}' font-size='11' text-anchor='middle'>{v:g}</text>")
    for hz in _ticks(f.w0 / (2 * math.pi), f.w1 / (2 * math.pi)):
        x = float(f.x(2 * math.pi * hz))
        s.append(f"<line x1='{x:.1f}' x2='{x:.1f}' y1='{f.top - 4}' y2='{f.top}' stroke='#555'/>"
                 f"<text x='{x:.1f}' y='{f.top - 7}' font-size='10' text-anchor='middle' fill='#555'>{hz:g}</text>")
    s.append(f"<text x='{f.left + f.pw / 2}' y='{f.top - 22}' font-size='11' text-anchor='middle' fill='#555'>"
             "frequency f (Hz)</text>")
    s.append(f"<text x='{f.left + f.pw / 2}' y='{f.yp0 + f.hp + 32}' font-size='12' text-anchor='middle'>"
             "pulsation ω (1/s)</text>")
    return s


def _y_axes(f: _Frame, unit: str) -> list[str]:
    """Horizontal grids, the dB axis (with the channel unit) and the phase axis (degrees)."""
    s = []
    step = _nice_step(f.hi - f.lo)
    v = math.ceil(f.lo / step) * step
    while v <= f.hi + 1e-9:
        y = float(f.ym(v))
        s.append(f"<line x1='{f.left}' x2='{f.left + f.pw}' y1='{y:.1f}' y2='{y:.1f}' stroke='#e3e6ea'/>"
                 f"<text x='{f.left - 5}' y='{y + 4:.1f}' font-size='11' text-anchor='end'>{v:g}</text>")
        v += step
    s.append(f"<text class='axis-label db-axis' transform='translate(16,{f.top + f.hm / 2}) rotate(-90)' "
             f"font-size='12' text-anchor='middle'>magnitude (dB re 1 {esc(unit)})</text>")
    for deg in (-180, -90, 0, 90, 180):
        y = float(f.yp(deg))
        s.append(f"<line x1='{f.left}' x2='{f.left + f.pw}' y1='{y:.1f}' y2='{y:.1f}' stroke='#e3e6ea'/>"
                 f"<text x='{f.left - 5}' y='{y + 4:.1f}' font-size='11' text-anchor='end'>{deg}</text>")
    s.append(f"<text class='axis-label phase-axis' transform='translate(16,{f.yp0 + f.hp / 2}) rotate(-90)' "
             "font-size='12' text-anchor='middle'>phase (deg)</text>")
    return s


def _markers(f: _Frame, markers: Sequence[Marker]) -> list[str]:
    """Resonance lines, peak triangles and labels; labels of close resonances are stacked."""
    s: list[str] = []
    last_x, stack = -1e9, 0
    for mk in sorted(markers, key=lambda m: m.omega):
        if not (f.w0 <= mk.omega <= f.w1):
            continue
        x = float(f.x(mk.omega))
        if mk.label:
            stack = stack + 1 if x - last_x < 60 else 0
            last_x = x
        for y0, h in ((f.top, f.hm), (f.yp0, f.hp)):
            s.append(f"<line class='resonance' x1='{x:.1f}' x2='{x:.1f}' y1='{y0}' y2='{y0 + h}' stroke='{mk.color}' "
                     "stroke-dasharray='1,3'/>")
        if mk.gain is not None and mk.gain > 0 and math.isfinite(mk.gain):
            y = float(f.ym(20 * math.log10(mk.gain)))
            s.append(f"<path d='M{x - 4:.1f},{y - 9:.1f} h8 l-4,6 z' fill='{mk.color}'/>")
        if mk.label:
            s.append(f"<text class='resonance-label' x='{x + 3:.1f}' y='{f.top + 12 + 11 * stack}' font-size='10' "
                     f"fill='{mk.color}'>{esc(mk.label)}</text>")
    return s


def bode_svg(omega: np.ndarray, curves: Sequence[Curve], unit: str, markers: Sequence[Marker] = (),
             title: str = "", width: int = 780) -> str:
    """A two-panel Bode diagram as an ``<svg>`` element.

    Parameters
    ----------
    omega : ndarray
        Pulsations (1/s), increasing, > 0.
    curves : sequence of Curve
        Responses on ``omega``; all in the same ``unit``.
    unit : str
        The channel unit, e.g. ``"m/N"``; the magnitude axis reads ``dB re 1 <unit>``. Curves of
        different units need separate diagrams.
    markers : sequence of Marker
        Resonances: a dotted line and a label (mode number) at each; a triangle at the peak gain.
    title : str
    width : int
        SVG width, px.
    """
    w = np.asarray(omega, dtype=float)
    lo, hi = db_range(curves)
    f = _Frame(float(w[0]), float(w[-1]), lo, hi, width)
    clip = f"cm{abs(hash((title, unit, len(curves)))) % 10**9}"
    s = [f"<svg class='bode' width='{width}' height='{f.height}' viewBox='0 0 {width} {f.height}' role='img' "
         f"aria-label='{esc(title or 'Bode diagram')}'>",
         f"<text x='{f.left}' y='16' font-size='13' font-weight='bold'>{esc(title)}</text>"]
    s += [f"<rect x='{f.left}' y='{y0}' width='{f.pw}' height='{h}' fill='none' stroke='#888'/>"
          for y0, h in ((f.top, f.hm), (f.yp0, f.hp))]
    s += _x_axes(f) + _y_axes(f, unit) + _markers(f, markers)
    s.append(f"<clipPath id='{clip}'><rect x='{f.left}' y='{f.top}' width='{f.pw}' height='{f.hm}'/></clipPath>"
             f"<g clip-path='url(#{clip})'>")
    xs = f.x(w)
    s += [_polyline(xs, f.ym(magnitude_db(c.H)), c.color) for c in curves]
    s.append("</g>")
    s += [_polyline(xs, f.yp(phase_deg(c.H)), c.color, jump=180.0) for c in curves]
    for k, c in enumerate(curves):
        x, y = f.left + 8 + (k % 3) * 230, f.top + f.hm + 16 + (k // 3) * 13
        s.append(f"<line x1='{x}' x2='{x + 18}' y1='{y - 4}' y2='{y - 4}' stroke='{c.color}' stroke-width='2'/>"
                 f"<text x='{x + 22}' y='{y}' font-size='11'>{esc(c.label)}</text>")
    s.append("</svg>")
    return "".join(s)
