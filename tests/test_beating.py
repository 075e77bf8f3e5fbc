"""Beating: synthetic signals with known beat periods, negatives, and the paper's seven load cases."""
import numpy as np
import pytest

from vibmodel.analysis.beating import compare, detect_beats, predict_beats
from vibmodel.analysis.response import closed_form
from vibmodel.errors import InputError
from vibmodel.presets.paper import paper_case
from vibmodel.system import InputLoad, Loads, Sinusoid

FS = 400.0


def tgrid(T):
    return np.arange(0, T, 1 / FS)


SUITE = [
    # (description, signal builder, expected beat period or None)
    ("two tones 40/42", lambda t: np.sin(40 * t) + 0.6 * np.sin(42 * t + 1), 2 * np.pi / 2),
    ("two tones 100/104 + DC", lambda t: 3 + 0.5 * np.sin(100 * t) + 0.45 * np.cos(104 * t), 2 * np.pi / 4),
    ("slow beat 10/10.5", lambda t: np.sin(10 * t) + np.sin(10.5 * t + 0.3), 2 * np.pi / 0.5),
    ("damped pair", lambda t: np.exp(-0.02 * t) * (np.sin(60 * t) + 0.8 * np.sin(63 * t)), 2 * np.pi / 3),
    ("pair + far tone + noise", lambda t: np.sin(30 * t) + 0.3 * np.sin(31.5 * t) + 2 * np.sin(90 * t)
     + 0.01 * np.random.default_rng(0).normal(size=t.size), 2 * np.pi / 1.5),
]


@pytest.mark.parametrize("desc,build,period", SUITE, ids=[s[0] for s in SUITE])
def test_synthetic_known_beats(desc, build, period):
    t = tgrid(max(40.0, 4 * period))
    rep = detect_beats(t, build(t), ["y"])
    assert len(rep.beats) == 1, rep.beats
    b = rep.beats[0]
    assert b.period == pytest.approx(period, rel=0.02)
    assert b.envelope_period == pytest.approx(period, rel=0.02)
    assert rep.beating and rep.outputs() == ("y",)


NEGATIVES = [
    ("well separated two-tone", lambda t: np.sin(40 * t) + np.sin(60 * t)),
    ("single decaying mode", lambda t: np.exp(-0.5 * t) * np.sin(30 * t + 0.2)),
    ("single lightly decaying mode", lambda t: np.exp(-0.05 * t) * np.sin(80 * t)),
    ("close pair, negligible partner", lambda t: np.sin(40 * t) + 0.03 * np.sin(41 * t)),
    ("pure tone + DC", lambda t: 2 + np.sin(50 * t)),
]


@pytest.mark.parametrize("desc,build", NEGATIVES, ids=[s[0] for s in NEGATIVES])
def test_synthetic_not_flagged(desc, build):
    t = tgrid(40.0)
    assert detect_beats(t, build(t)).beats == ()


def test_predicted_two_mode_sdof_model_matches_formula():
    """Near-resonant undamped forcing: free component at p and forced at ω beat with 2π/|ω − p|."""
    pc = paper_case(1)
    model = pc.platform().model()
    p = model.modes().eigenpulsations
    pz = p[3]                                   # the δZ mode (alone in its block)
    w = pz * 1.04
    loads = Loads((InputLoad("F_Z", 0.0, (Sinusoid(1.0, w),)),))
    rep = predict_beats(model, loads, window=60)
    dz = [b for b in rep.beats if b.output == "delta_Z"]
    assert len(dz) == 1 and dz[0].period == pytest.approx(2 * np.pi / (w - pz), rel=1e-9)
    # from rest: free amplitude (ω/p)·|X| vs forced |X| → depth p/ω
    assert dz[0].depth == pytest.approx(pz / w, rel=1e-9)
    t = tgrid(60)
    r = closed_form(model, loads, t)
    det = detect_beats(t, r.outputs, r.output_names)
    c = compare(rep, det)
    assert not c["missed"] and not c["spurious"]


@pytest.mark.parametrize("reading", ["consistent", "published"])
def test_paper_seven_cases_predicted_equals_detected(reading):
    W = 60.0
    n_beating = 0
    for case in range(1, 8):
        pc = paper_case(case)
        for rigid in (None, 1):
            model = pc.platform(rigid_chain=rigid, reading=reading).model()
            outs = ("displacement",) if rigid is None else ("coordinates",)
            pred = predict_beats(model, pc.loads, outputs=outs, window=W)
            t = np.arange(0, W, np.pi / (4 * max(model.modes().eigenpulsations.max(), 50 * np.pi)))
            r = closed_form(model, pc.loads, t, outputs=outs)
            det = detect_beats(t, r.outputs, r.output_names)
            c = compare(pred, det)
            assert not c["missed"] and not c["spurious"], (case, rigid, c)
            # every predicted period is 2π/|Δ| of two members of {forcing} ∪ {eigenpulsations}
            cand = np.r_[pc.loads.frequencies, model.modes().eigenpulsations]
            diffs = np.abs(cand[:, None] - cand[None, :])
            for b in pred.beats:
                assert np.min(np.abs(2 * np.pi / diffs[diffs > 0] - b.period)) < 1e-6 * b.period
            n_beating += pred.beating
    assert n_beating >= 1


def test_report_object_and_errors():
    pc = paper_case(5)
    rep = predict_beats(pc.platform().model(), pc.loads, window=60)
    d = rep.to_dict()
    assert d["method"] == "predicted" and d["beating"] and d["beats"][0]["period"] > 0
    assert "| output |" in rep.to_markdown()
    import matplotlib
    matplotlib.use("Agg")
    assert rep.plot() is not None
    with pytest.raises(InputError, match="rel_gap"):
        predict_beats(pc.platform().model(), pc.loads, rel_gap=-0.1)
    with pytest.raises(InputError, match="^t"):
        detect_beats(np.r_[0.0, 0.1, 0.3, np.arange(1, 30)], np.zeros(32))
    with pytest.raises(InputError, match="names"):
        detect_beats(tgrid(1), np.zeros((2, int(FS))), ["a"])
