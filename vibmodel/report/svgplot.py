"""Bode diagrams as inline SVG: magnitude in dB with the channel's unit, phase in degrees, pulsation
(1/s) on the bottom axis and frequency (Hz) on the top axis, resonances marked and labelled.

Inline SVG keeps the report one self-contained file whose axes and labels are text (searchable,
sharp at any zoom), and lets a channel selector show any of the 36 input→output pairs cheaply.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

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
    out, pts = [], []
    last = None
    for x, y in zip(xs, ys):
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
    left, right, top, gap = 72, 20, 58, 46
    hm, hp = 250, 150
    H_total = top + hm + gap + hp + 46
    pw = width - left - right
    lx0, lx1 = math.log10(w[0]), math.log10(w[-1])

    def X(v: np.ndarray | float) -> np.ndarray:
        return left + (np.log10(v) - lx0) / (lx1 - lx0) * pw

    lo, hi = db_range(curves)
    ym0, yp0 = top, top + hm + gap

    def Ym(db: np.ndarray | float) -> np.ndarray:
        return ym0 + (hi - np.clip(db, lo, hi)) / (hi - lo) * hm

    def Yp(deg: np.ndarray | float) -> np.ndarray:
        return yp0 + (180.0 - np.asarray(deg)) / 360.0 * hp

    s = [f"<svg class='bode' width='{width}' height='{H_total}' "
         f"viewBox='0 0 {width} {H_total}' role='img' aria-label='{esc(title or 'Bode diagram')}'>",
         f"<text x='{left}' y='16' font-size='13' font-weight='bold'>{esc(title)}</text>"]
    # frames
    for y0, h in ((ym0, hm), (yp0, hp)):
        s.append(f"<rect x='{left}' y='{y0}' width='{pw}' height='{h}' fill='none' stroke='#888'/>")
    # bottom axis: decades (and 2, 5) of 1/s; top axis: decades of Hz
    for k in range(math.floor(lx0), math.ceil(lx1) + 1):
        for m in (1, 2, 5):
            v = m * 10.0**k
            if not (w[0] <= v <= w[-1]):
                continue
            x = float(X(v))
            dash = "" if m == 1 else " stroke-dasharray='2,3'"
            for y0, h in ((ym0, hm), (yp0, hp)):
                s.append(f"<line x1='{x:.1f}' x2='{x:.1f}' y1='{y0}' y2='{y0 + h}' stroke='#e3e6ea'{dash}/>")
            s.append(f"<text x='{x:.1f}' y='{yp0 + hp + 15}' font-size='11' text-anchor='middle'>{v:g}</text>")
    f0, f1 = w[0] / (2 * math.pi), w[-1] / (2 * math.pi)
    for k in range(math.floor(math.log10(f0)), math.ceil(math.log10(f1)) + 1):
        for m in (1, 2, 5):
            f = m * 10.0**k
            if f0 <= f <= f1:
                x = float(X(2 * math.pi * f))
                s.append(f"<line x1='{x:.1f}' x2='{x:.1f}' y1='{ym0 - 4}' y2='{ym0}' stroke='#555'/>"
                         f"<text x='{x:.1f}' y='{ym0 - 7}' font-size='10' text-anchor='middle' fill='#555'>{f:g}</text>")
    s.append(f"<text x='{left + pw / 2}' y='{ym0 - 22}' font-size='11' text-anchor='middle' fill='#555'>"
             "frequency f (Hz)</text>")
    s.append(f"<text x='{left + pw / 2}' y='{yp0 + hp + 32}' font-size='12' text-anchor='middle'>"
             "pulsation ω (1/s)</text>")
    # magnitude grid and labels
    step = _nice_step(hi - lo)
    v = math.ceil(lo / step) * step
    while v <= hi + 1e-9:
        y = float(Ym(v))
        s.append(f"<line x1='{left}' x2='{left + pw}' y1='{y:.1f}' y2='{y:.1f}' stroke='#e3e6ea'/>"
                 f"<text x='{left - 5}' y='{y + 4:.1f}' font-size='11' text-anchor='end'>{v:g}</text>")
        v += step
    s.append(f"<text class='axis-label db-axis' transform='translate(16,{ym0 + hm / 2}) rotate(-90)' font-size='12' "
             f"text-anchor='middle'>magnitude (dB re 1 {esc(unit)})</text>")
    for deg in (-180, -90, 0, 90, 180):
        y = float(Yp(deg))
        s.append(f"<line x1='{left}' x2='{left + pw}' y1='{y:.1f}' y2='{y:.1f}' stroke='#e3e6ea'/>"
                 f"<text x='{left - 5}' y='{y + 4:.1f}' font-size='11' text-anchor='end'>{deg}</text>")
    s.append(f"<text class='axis-label phase-axis' transform='translate(16,{yp0 + hp / 2}) rotate(-90)' "
             "font-size='12' text-anchor='middle'>phase (deg)</text>")
    # resonance markers; labels of close resonances are stacked instead of overprinted
    last_x, stack = -1e9, 0
    for mk in sorted(markers, key=lambda m: m.omega):
        if not (w[0] <= mk.omega <= w[-1]):
            continue
        x = float(X(mk.omega))
        if mk.label:
            stack = stack + 1 if x - last_x < 60 else 0
            last_x = x
        for y0, h in ((ym0, hm), (yp0, hp)):
            s.append(f"<line class='resonance' x1='{x:.1f}' x2='{x:.1f}' y1='{y0}' y2='{y0 + h}' stroke='{mk.color}' "
                     "stroke-dasharray='1,3'/>")
        if mk.gain is not None and mk.gain > 0 and math.isfinite(mk.gain):
            y = float(Ym(20 * math.log10(mk.gain)))
            s.append(f"<path d='M{x - 4:.1f},{y - 9:.1f} h8 l-4,6 z' fill='{mk.color}'/>")
        if mk.label:
            s.append(f"<text class='resonance-label' x='{x + 3:.1f}' y='{ym0 + 12 + 11 * stack}' font-size='10' "
                     f"fill='{mk.color}'>{esc(mk.label)}</text>")
    # curves, clipped to the frames
    s.append(f"<clipPath id='cm{id(curves)}'><rect x='{left}' y='{ym0}' width='{pw}' height='{hm}'/></clipPath>")
    s.append(f"<g clip-path='url(#cm{id(curves)})'>")
    xs = X(w)
    for c in curves:
        s.append(_polyline(xs, Ym(magnitude_db(c.H)), c.color))
    s.append("</g>")
    for c in curves:
        s.append(_polyline(xs, Yp(phase_deg(c.H)), c.color, jump=180.0))
    # legend
    for k, c in enumerate(curves):
        x, y = left + 8 + (k % 3) * 230, ym0 + hm + 16 + (k // 3) * 13
        s.append(f"<line x1='{x}' x2='{x + 18}' y1='{y - 4}' y2='{y - 4}' stroke='{c.color}' stroke-width='2'/>"
                 f"<text x='{x + 22}' y='{y}' font-size='11'>{esc(c.label)}</text>")
    s.append("</svg>")
    return "".join(s)
