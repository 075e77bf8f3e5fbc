r"""Mode shapes you can see: the platform and its chains, undeformed and displaced, in 3D.

A mode's platform displacement ``Δ = [θ; δ]`` (rad, m; a screw at O, mode shape ``U_r φ``) moves a
platform point ``r`` by ``δ + θ × r``. Along a chain the motion is built up from the clamped base
end (eqs. 10–12, 24): with the chain's wrench ``F = K_chain Δ`` (eq. 12), each bar deforms by its
compliance, ``C_bar η F`` (eq. 9), and each released joint moves by ``U_J ξ_J`` with ``ξ = `` the
joint motions of eq. 24; the displacement screw at a point of the chain is the sum of the bar
deformations and joint motions between that point and the base, so that the sum over the whole
chain is ``Δ`` (``Δ = C η F + U ξ``). Bars are drawn straight between their displaced ends (their
bending curvature is not drawn).

Every mode is drawn at the same scale rule: its largest point displacement is
:data:`DRAWN_FRACTION` of the structure's size (the largest distance between two of its points).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .style import esc

#: largest drawn displacement of every mode, as a fraction of the structure's size
DRAWN_FRACTION = 0.15
#: view direction of the static pictures: azimuth and elevation, degrees
VIEW = (-55.0, 22.0)
#: share of a mode's kinetic energy above which a coordinate is named as dominant
DOMINANT_SHARE = 0.10


@dataclass(frozen=True)
class Segment:
    """A straight line of the drawing: undeformed ends ``a``, ``b`` (m) and their displacements per unit
    modal amplitude ``ua``, ``ub`` (m); ``kind`` is ``"platform"``, ``"bar"`` or ``"rigid-bar"``."""

    a: np.ndarray
    b: np.ndarray
    ua: np.ndarray
    ub: np.ndarray
    kind: str


def point_displacement(screw: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Displacement ``δ + θ × r`` (m) of the point ``r`` (m) under the displacement screw ``[θ; δ]`` at O."""
    return screw[3:] + np.cross(screw[:3], r)


def _joint_nodes(chain: Any) -> list[int]:
    """Index of the chain node (0 = platform end, k = start of bar k, N = base end) nearest each joint."""
    nodes = [np.asarray(b.start, dtype=float) for b in chain.bars] + [np.asarray(chain.bars[-1].end, dtype=float)]
    return [int(np.argmin([np.linalg.norm(np.asarray(j.at, dtype=float) - n) for n in nodes])) for j in chain.joints]


def chain_segments(chain: Any, delta: np.ndarray) -> list[Segment]:
    """The chain's bars with their end displacements under the platform displacement ``delta`` (eq. 24)."""
    n_bars = len(chain.bars)
    if chain.rigid:
        eta_f = np.zeros(6)
    else:
        eta_f = chain.stiffness() @ delta          # η F, with F = K_chain Δ (eq. 12)
    xi = chain.joint_motion_matrix() @ delta if chain.joints else np.zeros(0)
    contrib = [np.zeros(6) for _ in range(n_bars + 1)]    # joint motion screw sitting at each node
    col = 0
    for joint, node in zip(chain.joints, _joint_nodes(chain), strict=True):
        U = joint.screws()
        contrib[node] = contrib[node] + U @ xi[col:col + U.shape[1]]
        col += U.shape[1]
    bar_def = [b.compliance() @ eta_f for b in chain.bars]
    segs = []
    # the compliances carry η (C = K⁻¹ η), so C_bar (η F) is the bar's deformation screw
    below = contrib[n_bars].copy()                 # joints at the base end move the last bar
    for k in range(n_bars - 1, -1, -1):
        end_screw = below
        start_screw = end_screw + bar_def[k]
        bar = chain.bars[k]
        a, b = np.asarray(bar.start, dtype=float), np.asarray(bar.end, dtype=float)
        segs.append(Segment(a, b, point_displacement(start_screw, a), point_displacement(end_screw, b),
                            "rigid-bar" if chain.rigid or bar.rigid else "bar"))
        below = start_screw + contrib[k]
    return segs[::-1]


def platform_points(platform: Any) -> np.ndarray:
    """The chains' platform-side points (m), ordered by angle about their centroid (a closed outline)."""
    pts = np.array([np.asarray(c.bars[0].start, dtype=float) for c in platform.chains])
    c = pts.mean(axis=0)
    ang = np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0])
    return pts[np.argsort(ang)]


def mode_segments(platform: Any, delta: np.ndarray) -> list[Segment]:
    """Every segment of the drawing (platform outline, then each chain's bars) for the displacement ``delta``."""
    pts = platform_points(platform)
    segs = [Segment(pts[i], pts[(i + 1) % len(pts)], point_displacement(delta, pts[i]),
                    point_displacement(delta, pts[(i + 1) % len(pts)]), "platform")
            for i in range(len(pts))] if len(pts) > 1 else []
    for chain in platform.chains:
        segs += chain_segments(chain, delta)
    return segs


def structure_size(segments: list[Segment]) -> float:
    """Largest distance between two points of the drawing, m."""
    P = np.array([s.a for s in segments] + [s.b for s in segments])
    return float(max(np.ptp(P, axis=0).max(), 1e-9))


def scaled(segments: list[Segment], size: float) -> list[Segment]:
    """The segments with displacements scaled so the largest is ``DRAWN_FRACTION · size``."""
    umax = max(max(np.linalg.norm(s.ua), np.linalg.norm(s.ub)) for s in segments)
    k = DRAWN_FRACTION * size / umax if umax > 0 else 0.0
    return [Segment(s.a, s.b, k * s.ua, k * s.ub, s.kind) for s in segments]


def dominant_coordinates(shape: np.ndarray, mass: np.ndarray, names: tuple) -> list[tuple[str, float]]:
    """Coordinates holding at least :data:`DOMINANT_SHARE` of the mode's kinetic energy, largest first.

    The share of coordinate ``i`` is ``φ_i (M φ)_i / φᵀ M φ`` (they sum to 1; with a diagonal ``M``
    each is non-negative).
    """
    e = shape * (mass @ shape)
    e = e / e.sum() if e.sum() != 0 else e
    order = np.argsort(-np.abs(e))
    return [(names[i], float(e[i])) for i in order if abs(e[i]) >= DOMINANT_SHARE]


def project(p: np.ndarray, view: tuple[float, float] = VIEW) -> np.ndarray:
    """Orthographic screen coordinates ``(x right, y up)`` of 3D points ``p`` (…, 3), ``Z`` up."""
    az, el = math.radians(view[0]), math.radians(view[1])
    x = -math.sin(az) * p[..., 0] + math.cos(az) * p[..., 1]
    y = math.cos(el) * p[..., 2] - math.sin(el) * (math.cos(az) * p[..., 0] + math.sin(az) * p[..., 1])
    return np.stack([x, y], axis=-1)


_STYLE = {"platform": ("#1f5fa8", 2.6), "bar": ("#d55e00", 2.0), "rigid-bar": ("#444", 3.0)}


def shape_svg(segments: list[Segment], box: tuple[float, float, float, float], mode: int, width: int = 340,
              height: int = 280) -> str:
    """Static 3D picture (SVG) of one mode: undeformed ghost (grey, dashed) and displaced structure.

    ``box`` = ``(xmin, xmax, ymin, ymax)`` of the projected drawing, shared by every mode so all
    pictures have one scale.
    """
    xmin, xmax, ymin, ymax = box
    sc = min((width - 20) / (xmax - xmin), (height - 20) / (ymax - ymin))

    def to_px(q: np.ndarray) -> tuple[float, float]:
        return (10 + (q[0] - xmin) * sc, height - 10 - (q[1] - ymin) * sc)

    ghost, live, base = [], [], []
    for s in segments:
        (ax, ay), (bx, by) = to_px(project(s.a)), to_px(project(s.b))
        ghost.append(f"<line x1='{ax:.1f}' y1='{ay:.1f}' x2='{bx:.1f}' y2='{by:.1f}'/>")
        (cx, cy), (dx, dy) = to_px(project(s.a + s.ua)), to_px(project(s.b + s.ub))
        col, wd = _STYLE[s.kind]
        live.append(f"<line x1='{cx:.1f}' y1='{cy:.1f}' x2='{dx:.1f}' y2='{dy:.1f}' stroke='{col}' "
                    f"stroke-width='{wd}' stroke-linecap='round'/>")
    for s in segments:
        if s.kind != "platform" and np.allclose(s.ub, 0) and not any(np.allclose(s.b, t.a) for t in segments):
            x, y = to_px(project(s.b))
            base.append(f"<rect x='{x - 4:.1f}' y='{y - 2:.1f}' width='8' height='5' fill='#777'/>")
    return (f"<svg class='mode-svg' data-mode='{mode}' width='{width}' height='{height}' viewBox='0 0 {width} {height}' "
            f"role='img' aria-label='mode {mode} shape'><g class='ghost' stroke='#aab' stroke-dasharray='4,3' "
            f"stroke-width='1.2'>{''.join(ghost)}</g><g class='live'>{''.join(live)}</g>{''.join(base)}</svg>")


def drawing_box(all_segments: list[list[Segment]]) -> tuple[float, float, float, float]:
    """Projected bounding box of the undeformed and every displaced drawing (one scale for all modes)."""
    pts = []
    for segs in all_segments:
        for s in segs:
            pts += [s.a, s.b, s.a + s.ua, s.b + s.ub, s.a - s.ua, s.b - s.ub]
    q = project(np.array(pts))
    (x0, y0), (x1, y1) = q.min(axis=0), q.max(axis=0)
    pad = 0.05 * max(x1 - x0, y1 - y0, 1e-9)
    return (float(x0 - pad), float(x1 + pad), float(y0 - pad), float(y1 + pad))


def animation_data(segments: list[Segment]) -> dict:
    """JSON-ready segment data of one mode for the page's animation script (m, 5 significant digits)."""
    def r(v: np.ndarray) -> list[float]:
        return [float(f"{x:.5g}") for x in v]
    return {"a": [r(s.a) for s in segments], "b": [r(s.b) for s in segments],
            "ua": [r(s.ua) for s in segments], "ub": [r(s.ub) for s in segments],
            "kind": [s.kind for s in segments]}


#: page script: animates every ``svg.mode-svg`` (oscillating amplitude) and rotates the view on drag;
#: it reads the segments from the embedded report data (``mode_shapes.modes[k].anim``) into
#: ``window.vibmodelModeShapes.modes[k]``, which the live report rewrites as the model changes
ANIMATION_JS = """
(function(){
var rd=JSON.parse(document.getElementById('report-data').textContent),data={modes:{}};
window.vibmodelModeShapes=data;
rd.mode_shapes.modes.forEach(function(m){data.modes[m.mode]=m.anim;});
var view={az:%AZ%,el:%EL%},t0=performance.now(),playing=true;
var style={platform:['#1f5fa8',2.6],bar:['#d55e00',2],'rigid-bar':['#444',3]};
function proj(p){var a=view.az*Math.PI/180,e=view.el*Math.PI/180;
 return [-Math.sin(a)*p[0]+Math.cos(a)*p[1],Math.cos(e)*p[2]-Math.sin(e)*(Math.cos(a)*p[0]+Math.sin(a)*p[1])];}
function draw(){var s=Math.sin((performance.now()-t0)/1000*Math.PI);if(!playing)s=1;
 document.querySelectorAll('svg.mode-svg').forEach(function(svg){
  var m=data.modes[svg.dataset.mode];if(!m)return;var W=+svg.getAttribute('width'),H=+svg.getAttribute('height');
  var pts=[];for(var i=0;i<m.a.length;i++){[m.a[i],m.b[i]].forEach(function(p,j){var u=j?m.ub[i]:m.ua[i];
   pts.push(proj([p[0]+u[0],p[1]+u[1],p[2]+u[2]]));pts.push(proj([p[0]-u[0],p[1]-u[1],p[2]-u[2]]));});}
  var x0=1e9,x1=-1e9,y0=1e9,y1=-1e9;pts.forEach(function(q){x0=Math.min(x0,q[0]);x1=Math.max(x1,q[0]);
   y0=Math.min(y0,q[1]);y1=Math.max(y1,q[1]);});var k=Math.min((W-20)/(x1-x0),(H-20)/(y1-y0));
  function px(q){return [10+(q[0]-x0)*k,H-10-(q[1]-y0)*k];}
  var g='',l='';for(var i=0;i<m.a.length;i++){var A=px(proj(m.a[i])),B=px(proj(m.b[i]));
   g+='<line x1="'+A[0]+'" y1="'+A[1]+'" x2="'+B[0]+'" y2="'+B[1]+'"/>';
   var ua=m.ua[i],ub=m.ub[i],C=px(proj([m.a[i][0]+s*ua[0],m.a[i][1]+s*ua[1],m.a[i][2]+s*ua[2]])),
   D=px(proj([m.b[i][0]+s*ub[0],m.b[i][1]+s*ub[1],m.b[i][2]+s*ub[2]])),st=style[m.kind[i]];
   l+='<line x1="'+C[0]+'" y1="'+C[1]+'" x2="'+D[0]+'" y2="'+D[1]+'" stroke="'+st[0]+'" stroke-width="'+st[1]+
   '" stroke-linecap="round"/>';}
  svg.querySelector('g.ghost').innerHTML=g;svg.querySelector('g.live').innerHTML=l;});
 requestAnimationFrame(draw);}
document.querySelectorAll('svg.mode-svg').forEach(function(svg){var d=null;
 svg.addEventListener('pointerdown',function(e){d=[e.clientX,e.clientY,view.az,view.el];svg.setPointerCapture(e.pointerId);});
 svg.addEventListener('pointermove',function(e){if(!d)return;view.az=d[2]-(e.clientX-d[0])/2;
  view.el=Math.max(-89,Math.min(89,d[3]+(e.clientY-d[1])/2));});
 svg.addEventListener('pointerup',function(){d=null;});});
var b=document.getElementById('mode-play');if(b)b.addEventListener('click',function(){playing=!playing;
 b.textContent=playing?'pause':'play';});
requestAnimationFrame(draw);})();
""".replace("%AZ%", str(VIEW[0])).replace("%EL%", str(VIEW[1]))


def mode_caption(mode: int, p: float, dominant: list[tuple[str, float]], block: list[str] | None) -> str:
    """One line under a mode picture: number, eigenpulsation and frequency, dominant coordinates, block."""
    dom = ", ".join(f"{n} {100 * s:.0f} %" for n, s in dominant)
    blk = f"; block {{{', '.join(block)}}}" if block else ""
    return esc(f"mode {mode}: p = {p:.4g} 1/s ({p / (2 * math.pi):.4g} Hz); dominant: {dom}{blk}")
