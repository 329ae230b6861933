"""Streaming metrics against the whole-record evaluation: chunked filters, shems-rms on the case's log."""

import numpy as np
import pytest

from shems_analysis.iso2631 import weighted
from shems_analysis.metrics import signal_metrics
from shems_analysis.report import evaluate
from shems_analysis.streaming import RunMetrics, StreamingWeighted
from shems_msgs_py.contract import DAMPING_CMD, MOUNT_STATE
from shems_msgs_py.log import read_log
from shems_sim.runner import simulate
from shems_study.engine import Case, make_case_law, run_cases

FS = 1000.0


def _signals(n=3, steps=3700, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(steps) / FS
    x = rng.normal(size=(n, steps)) + 3.0 * np.sin(2 * np.pi * (1.0 + np.arange(n))[:, None] * t)
    x[1, 2000:2050] += 40.0  # a shock: MTVV and crest factor differ from the r.m.s.
    return x


@pytest.mark.parametrize("weighting", ["Wk", "We"])
def test_chunked_channels_equal_the_whole_record(weighting):
    x = _signals()
    meter = StreamingWeighted(weighting, FS, x.shape[0])
    edges = [0, 1, 8, 300, 301, 1500, 2999, x.shape[1]]  # chunks shorter and longer than the 1-s window
    for lo, hi in zip(edges[:-1], edges[1:]):
        meter.update(x[:, lo:hi])
    for c in range(x.shape[0]):
        ref = signal_metrics(weighted(x[c], weighting, FS), FS)
        got = (meter.rms()[c], meter.vdv()[c], meter.mtvv()[c], meter.crest_factor()[c])
        np.testing.assert_allclose(got, (ref.rms, ref.vdv, ref.mtvv, ref.crest_factor), rtol=1e-12)
    assert meter.mtvv()[1] > 1.5 * meter.rms()[1]  # the shock is seen by the running r.m.s.


def test_run_metrics_do_not_depend_on_the_chunking():
    rng = np.random.default_rng(1)
    n, steps = 2, 2500
    body = rng.normal(size=(n, 3, steps))
    z, v = rng.normal(scale=1e-3, size=(n, 4, steps)), rng.normal(scale=0.03, size=(n, 4, steps))
    c = np.clip(rng.normal(800, 700, size=(n, 4, steps)), 0.0, 2000.0)
    args = (FS, np.array([1.5e5, 2e5]), np.array([400.0, 100.0]), np.zeros(2), np.full(2, 2000.0))
    whole, pieces = RunMetrics(*args), RunMetrics(*args)
    whole.update(body, z, v, c)
    for lo, hi in ((0, 999), (999, 1000), (1000, 2500)):
        pieces.update(body[..., lo:hi], z[..., lo:hi], v[..., lo:hi], c[..., lo:hi])
    for a, b in zip(whole.rows(), pieces.rows()):
        assert a.keys() == b.keys()
        np.testing.assert_allclose(list(a.values()), list(b.values()), rtol=1e-12)


@pytest.fixture(scope="module")
def logged(tmp_path_factory, params):
    short = params.replace(simulation={"duration": 1.5})
    cases = [
        Case(short, "fuzzy9", {}, {}, "fuzzy9"),
        Case(
            short.replace(simulation={"seed": 4}, road={"road_class": "D"}),
            "skyhook",
            {"skyhook_mode": "on-off", "c_max": 1600.0},
            {},
            "skyhook",
        ),
    ]
    out = tmp_path_factory.mktemp("logs")
    return cases, run_cases(cases, keep_logs=out), out


def _body_figures(ev):
    m = ev.metrics
    return {
        "a_wb_m_s2": m["a_wb"].rms,
        "a_wphi_rad_s2": m["a_wphi"].rms,
        "a_wtheta_rad_s2": m["a_wtheta"].rms,
        "a_v_m_s2": ev.a_v,
        "vdv_b_m_s1_75": m["a_wb"].vdv,
        "vdv_phi_rad_s1_75": m["a_wphi"].vdv,
        "vdv_theta_rad_s1_75": m["a_wtheta"].vdv,
        "mtvv_b_m_s2": m["a_wb"].mtvv,
        "mtvv_phi_rad_s2": m["a_wphi"].mtvv,
        "mtvv_theta_rad_s2": m["a_wtheta"].mtvv,
        "crest_b": m["a_wb"].crest_factor,
        "crest_phi": m["a_wphi"].crest_factor,
        "crest_theta": m["a_wtheta"].crest_factor,
    }


def test_rows_equal_shems_rms_on_the_case_log_and_on_shems_sim(logged, tmp_path):
    cases, rows, out = logged
    for case, row in zip(cases, rows):
        for log in (out / f"{case.name}.mcap", simulate(case.params, make_case_law(case), tmp_path / "sim.mcap").log):
            ref = _body_figures(evaluate(log))
            np.testing.assert_allclose([row[k] for k in ref], list(ref.values()), rtol=1e-9)


def test_mount_and_damping_figures_from_the_log(logged):
    cases, rows, out = logged
    for case, row in zip(cases, rows):
        content = read_log(out / f"{case.name}.mcap", [MOUNT_STATE, DAMPING_CMD])
        z = np.array([s.z_rel for s in content.samples[MOUNT_STATE]])
        v = np.array([s.zdot_rel for s in content.samples[MOUNT_STATE]])
        c = np.array([s.c_semi for s in content.samples[DAMPING_CMD]])
        m = case.params.mounts
        force = m.k_en * z + (m.c_en + c) * v  # eq. (11), deviation from the static mount force
        law = make_case_law(case)
        expected = {
            **{f"stroke_rms_{n + 1}_m": np.sqrt(np.mean(z[:, n] ** 2)) for n in range(4)},
            **{f"stroke_peak_{n + 1}_m": np.abs(z[:, n]).max() for n in range(4)},
            **{f"force_rms_{n + 1}_N": np.sqrt(np.mean(force[:, n] ** 2)) for n in range(4)},
            "c_semi_mean_N_s_m": c.mean(),
            "c_min_fraction": np.mean(c == law.c_min),
            "c_max_fraction": np.mean(c == law.c_max),
        }
        np.testing.assert_allclose([row[k] for k in expected], list(expected.values()), rtol=1e-9)
        assert row["fail_safe_steps"] == 0
    on_off = rows[1]
    assert on_off["c_min_fraction"] + on_off["c_max_fraction"] == pytest.approx(1.0)  # on-off: only the limits
    assert 0.2 < on_off["c_max_fraction"] < 0.8
    assert rows[0]["c_min_fraction"] == rows[0]["c_max_fraction"] == 0.0  # a centroid never reaches the ends
