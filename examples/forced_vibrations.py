"""Reproduce the paper's forced-vibration time histories (Figs. 11-17, Section 6.9) for the seven load
cases: θ and δ with all chains elastic, the rigid-chain coordinates with chain 1 rigid.

    python examples/forced_vibrations.py [OUT_DIR] [--reading consistent|published] [--t-end 1]

Writes ``case<N>_elastic.png`` and ``case<N>_rigid.png`` (closed-form response, from rest).
"""
import argparse
import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from vibmodel.analysis.response import closed_form  # noqa: E402
from vibmodel.io import atomic_write_bytes  # noqa: E402
from vibmodel.presets.paper import paper_case  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="out/forced_vibrations")
    ap.add_argument("--reading", choices=("consistent", "published"), default="published")
    ap.add_argument("--t-end", type=float, default=1.0)
    a = ap.parse_args(argv)
    out = Path(a.out)
    t = np.linspace(0.0, a.t_end, 4001)
    for case in range(1, 8):
        pc = paper_case(case)
        for rigid, tag, outs in ((None, "elastic", ("displacement",)), (1, "rigid", ("coordinates",))):
            model = pc.platform(rigid_chain=rigid, reading=a.reading).model()
            r = closed_form(model, pc.loads, t, outputs=outs)
            axes = r.plot(title=f"load case {case} ({pc.source}) — {model.situation}, {a.reading} reading")
            buf = io.BytesIO()
            axes[0].figure.savefig(buf, format="png", dpi=100, bbox_inches="tight")
            atomic_write_bytes(out / f"case{case}_{tag}.png", buf.getvalue())
            print(f"case {case} {tag}: " + ", ".join(f"{n} {np.max(np.abs(r.outputs[i])):.3g}"
                                                    for i, n in enumerate(r.output_names)))


if __name__ == "__main__":
    main()
