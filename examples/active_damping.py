"""Active damping of the paper's case (iv) platform with force actuators in the three prismatic
joints B1..B3 (issue 5).

Run: ``python examples/active_damping.py [OUT_DIR]`` (default ``active_damping_out``).

1. the plant: disturbances F1 F2 F3 (eq. 27), controls u_B1..u_B3, sensors the displacement and
   velocity of A1 A2 A3, performance the motion of A1 A2 A3 (m), 0.5 % structural damping;
2. the decentralised collocated design (joint dampers) — robust but limited to ≈ 2 % damping;
3. the robust H2 static feedback (CasADi), shell mass 5, 10, 20 kg;
4. damping table, peak reductions against the any-controller bound, Bode diagram (SVG);
5. plant FMU + controller FMU co-simulated with fmpy against the python-control closed loop.
"""
import sys
from pathlib import Path

import control
import numpy as np

import fmu
from controllers import closed_loop, design, h2_design, plant
from controllers.verify import best_achievable_reduction, cosimulate, damping_table, peak_reductions
from vibmodel import paper_platform
from vibmodel.presets.paper import eq29_loads, paper_output_points, paper_point_loads
from vibmodel.report.damping import bode_figure, frequency_grid

out = Path(sys.argv[1] if len(sys.argv) > 1 else "active_damping_out")
out.mkdir(parents=True, exist_ok=True)
PTS = paper_output_points(0.2)          # A1 A2 A3 (m)
F123 = paper_point_loads(0.2)           # eq. 27 point loads (N)
LOADS = eq29_loads(0.2)                 # eq. 29 loads on F1 F2 F3


def mk(sensors, m=10.0):
    return plant(paper_platform(0.2, (0.03, 0.01, 0.02), m=m).model(), sensors=sensors, disturbances=F123,
                 performance=("points",), points=PTS, damping=0.005)


# 2. decentralised joint-rate feedback (≡ passive joint dampers)
pj = mk(("joint_rate",))
dec = design(pj, "decentralised", "min-damping")
print(f"decentralised: gains {np.round(dec.gains['g'], 1)} N.s/m, min damping {dec.min_damping_ratio:.4f}")

# 3. robust H2 design
ps = {m: mk(("platform_point", "platform_point_rate"), m) for m in (5.0, 10.0, 20.0)}
p = ps[10.0]
d = h2_design(p, robust=[ps[5.0], ps[20.0]], min_damping=0.10, peak_reduction_db=18.0, loads=LOADS)
print(f"H2 robust: {d.solve_time:.1f} s, {d.iterations} IPOPT iterations, {d.status}")
for m, q in ps.items():
    wn, z, _ = control.damp(closed_loop(q, d.controller), doprint=False)
    print(f"  m = {m:4.1f} kg: min damping ratio {np.min(z):.4f}")

# 4. damping table and peaks
cl = closed_loop(p, d.controller)
for r in damping_table(cl):
    print(f"  pole wn = {r['wn']:8.2f} 1/s  zeta = {r['zeta']:.4f}")
ol = p.sys[list(p.performance), list(p.disturbances)]
clz = cl[list(p.performance), list(p.disturbances)]
om = p.model.modes().eigenpulsations
for r, b in zip(peak_reductions(ol, clz, om), best_achievable_reduction(p, om), strict=True):
    print(f"  resonance {r['omega']:8.2f} 1/s: {r['reduction_db']:5.1f} dB lower (any controller: <= {b['bound_db']:.1f} dB)")
(out / "bode.svg").write_text(bode_figure(p, cl, "A3_dZ", "F3", frequency_grid(list(om)), list(om)))

# 5. FMU co-simulation
K = d.controller
psys = p.sys[list(K.input_labels) + list(p.performance), list(p.disturbances) + list(p.controls)]
fmu.export(psys, out / "plant.fmu", fmi_version=2, model_name="plant")
fmu.export(K, out / "controller.fmu", fmi_version=2, model_name="controller")
r = cosimulate(out / "plant.fmu", out / "controller.fmu", psys, K, LOADS, h=1e-4, t_end=0.2)
print(f"FMU co-simulation vs python-control (c2d, same exchange): max relative error {r.max_rel_error:.2e}")
print(f"wrote {out}")
