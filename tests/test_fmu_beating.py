"""Beating detected in an FMU's co-simulated output (fmpy) agrees with the closed-form prediction.

Paper load case 4, consistent reading, all elastic: the forcing 20π and the eigenpulsation 64.34 1/s
beat with period 2π/|Δω| ≈ 4.18 s (docs/method.md §8), the pair 40π / 133.6 1/s with ≈ 0.79 s.
"""
import numpy as np
import pytest

from vibmodel.analysis.beating import compare, detect_beats, predict_beats
from vibmodel.exporting import build_platform_fmu, simulate_fmu_loads
from vibmodel.presets.paper import paper_case


@pytest.mark.timeout(300)
def test_fmu_output_beats_as_predicted(tmp_path):
    case = paper_case(4)
    plat = case.platform()
    path, sys_ = build_platform_fmu(plat, tmp_path / "case4.fmu", inputs=case.loads.point_loads,
                                    outputs=("displacement",))
    t_end, h = 20.0, 1e-3
    res = simulate_fmu_loads(path, case.loads, t_end, h)
    names = [n for n in res.dtype.names if n != "time"]
    detected = detect_beats(res["time"], np.array([res[n] for n in names]), names)
    predicted = predict_beats(plat.model(), case.loads, window=t_end)
    cmp = compare(predicted, detected, rtol=0.02)
    assert cmp["matched"], "no predicted beat was detected in the FMU output"
    assert not cmp["missed"], [(b.output, b.period) for b in cmp["missed"]]
    periods = sorted({round(b.period, 2) for b, _ in cmp["matched"]})
    p_free = 2 * np.pi / abs(64.335 - 20 * np.pi)           # ≈ 4.18 s, from the FE-checked eigenpulsation
    assert any(abs(p / p_free - 1) < 0.02 for p in periods), periods
