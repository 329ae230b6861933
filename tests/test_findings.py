"""The findings report (``shems-report --quick``): every number in FINDINGS.md's tables is re-computed
here from the public APIs (batch runs evaluated from their logs, the spectral prediction, the band
comparison, a Student-t interval over seeds computed with scipy), the main finding follows the signs of
the computed effects, the figures are real PNGs, and bad input exits 2 with a message."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from shems_analysis.report import decrease_percent, evaluate
from shems_analysis.spectral import band_comparison, predict_ride
from shems_controller.laws import make_law
from shems_sim.runner import simulate
from shems_study.findings import main
from shems_study.findings.config import NAMES, ReportConfig, damping_values
from shems_study.findings.format import nominal
from shems_study.findings.sections.main_finding import main_finding

from .test_cli_fuzz import call

#: Wall-clock bound of the quick report: it needs ~12 s of CPU (about 15 s on an idle 2-core machine);
#: the bound leaves room for a machine shared with other jobs.
QUICK_TIMEOUT = 120


def run_report(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "shems_study.findings", *argv], capture_output=True, text=True, timeout=QUICK_TIMEOUT
    )


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The quick report: (output directory, FINDINGS.md text, findings.json content, stdout)."""
    out = tmp_path_factory.mktemp("findings")
    run = run_report("--quick", "--out", str(out))
    assert run.returncode == 0, run.stderr
    return out, (out / "FINDINGS.md").read_text(), json.loads((out / "findings.json").read_text()), run.stdout


def table(markdown: str, header_start: str) -> list[list[str]]:
    """Body rows (cells) of the markdown table whose header's first cell starts with ``header_start``."""
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {header_start}"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


def by_label(rows: list[list[str]]) -> dict[str, list[str]]:
    return {row[0]: row[1:] for row in rows}


@pytest.fixture(scope="module")
def fresh(params, tmp_path_factory):
    """Fresh batch runs of the default scenario for the quick duration, evaluated from their logs."""
    out = tmp_path_factory.mktemp("fresh")
    p = params.replace(simulation={"duration": ReportConfig.quick().duration})
    lo, hi = p.mounts.c_semi_min, p.mounts.c_semi_max
    runs = {}
    for law in ("passive", "fuzzy3", "fuzzy9"):
        simulate(p, make_law(law, lo, hi), out / f"{law}.mcap")
        runs[law] = evaluate(out / f"{law}.mcap")
    return {law: [e.metrics[n].rms for n in NAMES] for law, e in runs.items()}


def test_table3_equals_fresh_batch_runs(report, fresh):
    rows = by_label(table(report[1], "Change control law"))
    for label, law in (
        ("SHEMs[11] (Table 1)", "fuzzy3"),
        ("Improved SHEMs (Table 2)", "fuzzy9"),
        ("PHEMs (passive)", "passive"),
    ):
        assert rows[label][:3] == [f"{v:.4f}" for v in fresh[law]]
    t1, t2, passive = fresh["fuzzy3"], fresh["fuzzy9"], fresh["passive"]
    assert rows["Decrease (%)"][:3] == [f"{decrease_percent(a, b):.2f}" for a, b in zip(t1, t2)]
    assert rows["Decrease vs passive, Table 1 (%)"][:3] == [
        f"{decrease_percent(p, a):.2f}" for p, a in zip(passive, t1)
    ]
    assert rows["Decrease vs passive, Table 2 (%)"][:3] == [
        f"{decrease_percent(p, b):.2f}" for p, b in zip(passive, t2)
    ]


def test_spectral_rows_equal_predict_ride(report, params):
    rows = table(report[1], "c_semi (N s/m)")
    dampings = damping_values(params, ReportConfig.quick().dampings)
    assert [float(r[0]) for r in rows] == dampings
    reference = predict_ride(params, dampings[0])
    for row, c in zip(rows, dampings):
        p = predict_ride(params, c)
        share = 100 * p.engine_mean_square[0] / p.mean_square[0]
        change = 100 * (p.rms["a_wb"] - reference.rms["a_wb"]) / reference.rms["a_wb"]
        expected = [*(f"{p.rms[n]:.4f}" for n in NAMES), f"{p.a_v:.4f}", f"{change:.2f}", f"{share:.3f}"]
        assert row[1:] == expected


def test_band_rows_equal_band_comparison(report, params):
    rows = table(report[1], "band (Hz)")
    dampings = damping_values(params, ReportConfig.quick().dampings)
    bands = {nominal(b["centre_hz"]): b for b in band_comparison([predict_ride(params, c) for c in dampings], "a_wb")}
    listed = [r for r in rows if r[0] != "other bands"]
    assert listed, "no band listed"
    for row in listed:
        band = bands[float(row[0])]
        assert row[1] == f"{band['share_percent'][0]:.2f}"
        assert row[2 : 2 + len(dampings) - 1] == [f"{v:.2f}" for v in band["change_percent"][1:]]
    # the listed bands and the rest add up to the whole mean square at c_min
    other = by_label(rows)["other bands"]
    assert sum(float(r[1]) for r in listed) + float(other[0]) == pytest.approx(100.0, abs=0.01 * len(rows))


def test_study_cells_equal_runs_over_seeds(report, params, tmp_path):
    """The default condition's Table 2 vs Table 1 cell: paired per-seed decreases of fresh batch runs,
    mean and Student-t 95 % half-width (scipy), and the verdict from the interval's sign."""
    config = ReportConfig.quick()
    decreases = []
    for seed in config.seeds:
        p = params.replace(simulation={"duration": config.study_duration, "seed": seed})
        a_wb = []
        for law in ("fuzzy3", "fuzzy9"):
            path = tmp_path / f"{law}_{seed}.mcap"
            simulate(p, make_law(law, p.mounts.c_semi_min, p.mounts.c_semi_max), path)
            a_wb.append(evaluate(path).metrics["a_wb"].rms)
        decreases.append(100 * (a_wb[0] - a_wb[1]) / a_wb[0])
    x = np.array(decreases)
    half = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    row = by_label(table(report[1], "condition"))["default"]
    assert row[1] == f"{x.mean():.2f} ± {half:.2f}"
    assert row[2] == ("lower" if x.mean() - half > 0 else "higher" if x.mean() + half < 0 else "open")


def test_scale_sweep_cells_equal_runs_over_seeds(report, params, tmp_path):
    """The input-scale sweep's x 1/6 row: paired decreases of fresh batch runs with both scales / 6, mean and
    Student-t half-width (scipy), and the spectral decrease from the runs' mean dampings."""
    from shems_controller.laws import V_SCALE_DEFAULT, Z_SCALE_DEFAULT

    config = ReportConfig.quick()
    decreases, c_mean = [], {"fuzzy3": [], "fuzzy9": []}
    for seed in config.sweep_seeds:
        p = params.replace(simulation={"duration": config.study_duration, "seed": seed})
        a_wb = []
        for law in ("fuzzy3", "fuzzy9"):
            path = tmp_path / f"{law}_{seed}.mcap"
            scales = {"z_scale": Z_SCALE_DEFAULT / 6, "v_scale": V_SCALE_DEFAULT / 6}
            simulate(p, make_law(law, p.mounts.c_semi_min, p.mounts.c_semi_max, **scales), path)
            e = evaluate(path)
            a_wb.append(e.metrics["a_wb"].rms)
            c_mean[law].append(float(np.mean(e.diagnostics.c_semi_mean)))
        decreases.append(100 * (a_wb[0] - a_wb[1]) / a_wb[0])
    x = np.array(decreases)
    half = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    row = by_label(table(report[1], "scales x"))["1/6"]
    assert row[0] == f"{1e3 * Z_SCALE_DEFAULT / 6:.2g} / {V_SCALE_DEFAULT / 6:.2g}"
    assert row[1] == f"{np.mean(c_mean['fuzzy3']):.0f} / {np.mean(c_mean['fuzzy9']):.0f}"
    assert row[2] == f"{x.mean():.2f} ± {half:.2f}"
    assert row[3] == ("lower" if x.mean() - half > 0 else "higher" if x.mean() + half < 0 else "open")
    expected = [predict_ride(params, np.mean(c_mean[law])).rms["a_wb"] for law in ("fuzzy3", "fuzzy9")]
    assert row[4] == f"{decrease_percent(*expected):.2f}"


def test_constant_runs_use_the_fuzzy_runs_mean_damping(report):
    """study.csv: each constant@fuzzy row runs at the mean c_semi its fuzzy row measured (same road)."""
    import csv

    with open(report[0] / "study.csv") as f:
        rows = list(csv.DictReader(f))
    for law in ("fuzzy3", "fuzzy9"):
        fuzzy = {(r["condition"], r["seed"]): float(r["c_semi_mean_N_s_m"]) for r in rows if r["law"] == law}
        constant = {
            (r["condition"], r["seed"]): float(r["c_semi_mean_N_s_m"]) for r in rows if r["law"] == f"constant@{law}"
        }
        assert fuzzy and fuzzy.keys() == constant.keys()
        for key, c in fuzzy.items():
            assert constant[key] == pytest.approx(c, rel=1e-12)
            assert 0.0 < c < 2000.0  # a fuzzy law's centroid never sits on a limit


def test_main_finding_follows_the_signs(report, fresh):
    _, markdown, numbers, stdout = report
    sentence = numbers["main_finding"]
    assert sentence in markdown and sentence == stdout.strip()
    assert f"## Summary\n\n{numbers['summary']}\n" in markdown
    assert sentence.count(". ") == 1 and sentence.endswith(".")  # two sentences
    d21 = decrease_percent(fresh["fuzzy3"][0], fresh["fuzzy9"][0])
    assert (f"Table 2 lowers a_wb by {abs(d21):.1f} %" in sentence) == (d21 > 0)
    assert (f"Table 2 raises a_wb by {abs(d21):.1f} %" in sentence) == (d21 <= 0)
    rises = numbers["spectral"][-1]["a_wb"] > numbers["spectral"][0]["a_wb"]
    assert ("expected a_wb rises" in sentence) == rises
    # the same numbers with the effects' signs flipped give the opposite words
    flipped = json.loads(json.dumps(numbers))
    t3 = flipped["table3"]
    t3["fuzzy3"], t3["fuzzy9"] = t3["fuzzy9"], t3["fuzzy3"]
    t3["decrease_t2_vs_t1"] = [-v for v in t3["decrease_t2_vs_t1"]]
    flipped["spectral"] = flipped["spectral"][::-1]
    other = main_finding(flipped)
    assert ("Table 2 lowers a_wb" in other) == (d21 <= 0)
    assert ("expected a_wb rises" in other) == (not rises)


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_figures_exist_and_are_pngs(report):
    out, markdown, numbers, _ = report
    assert numbers["figures"]
    for name in numbers["figures"]:
        assert f"`{name}`" in markdown
        width, height = png_size(out / name)
        assert width > 100 and height > 100 and (out / name).stat().st_size > 5000
    for link in ("decrease_vs_paper.png", "damping_sweep.png", "band_change.png", "study_decrease.png"):
        assert f"]({link})" in markdown and link in numbers["figures"]


@pytest.mark.parametrize(
    "argv, names",
    [
        (["--params", "/nonexistent/vehicle.yaml"], "--params"),
        (["--bogus"], "--bogus"),
        (["--out", "{file}/out"], "--out"),
    ],
)
def test_bad_input_exits_2_with_a_message(argv, names, tmp_path):
    (tmp_path / "file").write_text("a file, not a directory")
    argv = [a.format(file=tmp_path / "file") for a in argv]
    code, _, err = call(main, [*argv, *([] if "--out" in argv else ["--out", str(tmp_path / "out")])])
    assert code == 2 and names in err
    assert not (tmp_path / "out" / "FINDINGS.md").exists()


def test_road_repeat_is_the_profiles_own_identity(params):
    """h(x + 1/dn) = cos(theta) h(x) - sin(theta) h~(x), h~ the same harmonics a quarter turn on: checked on
    the sampler's own road (both wheels' tracks), at the default and at another band and N."""
    import dataclasses

    from shems_plant.excitation import RoadProfile
    from shems_study.findings.numbers import road_repeat

    for road in (params.road, dataclasses.replace(params.road, n_min=0.05, n_max=3.1, n_harmonics=321)):
        p = params.replace(road=dataclasses.asdict(road))
        repeat = road_repeat(p)
        profile = RoadProfile(p.road, 2.6, seed=5)
        t = 0.37 + 5e-4 * np.arange(2000)
        # the direct sum of the profile's harmonics: now, and a quarter turn on (sin in place of cos)
        angle = profile.omega * (t[:, None, None] - profile.delay[None, :, None]) + profile.phase[None]
        now, turned = (profile.amplitude * np.cos(angle)).sum(-1), (profile.amplitude * np.sin(angle)).sum(-1)
        later, _ = profile.sample(0.37 + repeat["time_s"], 5e-4, 2000, rates=False)
        dn = (p.road.n_max - p.road.n_min) / p.road.n_harmonics
        theta = 2 * np.pi * (p.road.n_min / dn + 0.5)
        assert repeat["correlation"] == pytest.approx(np.cos(theta), abs=1e-12)
        expected = np.cos(theta) * now - np.sin(theta) * turned
        np.testing.assert_allclose(later, expected, rtol=0, atol=1e-9 * profile.amplitude.sum())
        assert repeat["length_m"] == pytest.approx(p.road.n_harmonics / (p.road.n_max - p.road.n_min))


def _estimate(mean: float, half_width: float) -> dict:
    return {"mean": mean, "half_width": half_width, "n": 6}


def _verdict(e: dict) -> str:
    """'lower' / 'higher' when the estimate's interval lies above / below zero, else 'open'."""
    lo, hi = e["mean"] - e["half_width"], e["mean"] + e["half_width"]
    return "lower" if lo > 0 else "higher" if hi < 0 else "open"


def _condition(name, t2_vs_t1, spectral, t1p, t2p, effect, constant=(0.1, 0.1)):
    """A crafted study entry: decreases (mean, half-width) on a_wb only (what the summary reads), with their
    verdicts."""
    entry = {
        "condition": name,
        "seeds": 6,
        "c_semi_mean": {"fuzzy3": _estimate(1000.0, 1.0), "fuzzy9": _estimate(720.0, 5.0)},
        "t2_vs_t1": [_estimate(*t2_vs_t1)],
        "t2_vs_t1_spectral": [spectral],
        "t1_vs_passive": [_estimate(*t1p)],
        "t2_vs_passive": [_estimate(*t2p)],
        "t1_vs_constant": [_estimate(constant[0], 0.01)],
        "t2_vs_constant": [_estimate(constant[1], 0.01)],
        "damping_effect_spectral": effect,
    }
    for key in ("t2_vs_t1", "t1_vs_passive", "t2_vs_passive", "t1_vs_constant", "t2_vs_constant"):
        entry[f"{key}_verdict"] = [_verdict(entry[key][0])]
    return entry


def _numbers(study):
    return {
        "scenario": {"road_class": "C", "speed_kmh": 76.6, "rpm": 1780.0},
        "table3": {"paper": {"decrease_over_table1": [8.0, 7.0, 7.0], "decrease": [8.69, 7.52, 7.54]}},
        "study": study,
    }


def test_summary_wording_follows_the_signs():
    """The README summary on crafted values: the default's intervals, the conditions where Table 2 beats
    passive, and the exception where Table 2 wins although its mean damping predicts a loss."""
    from shems_study.findings.sections.summary import summary

    default = _condition("default", (0.97, 0.18), 1.05, (-4.89, 1.02), (-3.87, 0.84), 6.4)
    fast = _condition("90 km/h", (1.30, 0.20), -0.28, (4.63, 1.85), (5.87, 1.78), -6.3, constant=(-0.1, 1.3))
    slow = _condition("40 km/h", (-0.07, 0.19), -0.37, (2.62, 1.37), (2.56, 1.19), -3.4)
    text = summary(_numbers([default, fast, slow]))
    bullets = text.split("\n")
    assert len(bullets) == 5 and all(b.startswith("- ") and b.endswith(".") for b in bullets)
    assert "Over 6 road seeds" in text
    assert "Table 2 lowers a_wb by 0.97 ± 0.18 % against Table 1, where the paper reports 8.00 % lower" in text
    assert (
        "- Both fuzzy laws raise a_wb against passive mounts (Table 1 by 4.89 ± 1.02 %, Table 2 by 3.87 ± 0.84 %)."
        in text
    )
    assert "Table 2 beats passive in 2 of 3 study conditions (90 km/h, 40 km/h; by 2.6 to 5.9 %), exactly those" in text
    assert "within 0.5 % of it in 2 of 3 conditions" in text  # 90 km/h: Table 2 is 1.3 % off its constant
    assert "Table 2 damps less, 720 against 1000 N s/m" in text
    assert (
        "- Where Table 2 vs Table 1 is shown (2 of 3 conditions) its sign is the one the spectral prediction expects "
        "from the two mean dampings in 1" in text
    )
    assert (
        "the exception being 90 km/h, where Table 2 beats Table 1 by 1.30 ± 0.20 % while the mean dampings "
        "predict -0.28 %: there the rules' timing wins." in text
    )

    # the opposite signs: Table 2 loses to Table 1 as its mean damping predicts, the laws split against passive,
    # Table 2 beats passive where a constant damping is not expected to help
    default = _condition("default", (-0.9, 0.1), -1.5, (2.0, 0.5), (-1.0, 0.4), -5.0)
    rough = _condition("road class D", (-0.5, 0.1), -0.2, (-3.0, 0.5), (1.5, 0.4), 4.0)
    text = summary(_numbers([default, rough]))
    assert "Table 2 raises a_wb by 0.90 ± 0.10 % against Table 1" in text
    assert (
        "- Against passive mounts Table 1 lowers a_wb by 2.00 ± 0.50 % and Table 2 raises it by 1.00 ± 0.40 %." in text
    )
    assert "Table 2 beats passive in 1 of 2 study conditions (road class D; by 1.5 %), while the spectral" in text
    assert "expects a constant mount damping to help in 1 (default)" in text
    assert "in 2: the mean damping, not the rules' timing, decides which table wins." in text
    assert "exception" not in text


def test_readme_quotes_the_snapshots_summary_verbatim():
    """README's "What we found" is the generated summary of docs/findings/FINDINGS.md, word for word: its
    bullets, one block, between blank lines."""
    root = Path(__file__).resolve().parent.parent
    snapshot = (root / "docs" / "findings" / "FINDINGS.md").read_text()
    start = snapshot.index("## Summary\n\n") + len("## Summary\n\n")
    block = snapshot[start : snapshot.index("\n\n", start)]
    assert block.count("\n- ") == 4 and block.startswith("- ")
    readme = (root / "README.md").read_text()
    assert f"\n{block}\n\n" in readme


def test_the_snapshot_is_the_text_of_its_numbers():
    """docs/findings/FINDINGS.md is, byte for byte, the text the report's sections write from
    docs/findings/numbers.json (the findings.json the same run wrote): the text adds no number of its own."""
    from shems_study.findings.text import markdown

    root = Path(__file__).resolve().parent.parent / "docs" / "findings"
    numbers = json.loads((root / "numbers.json").read_text())
    assert markdown(numbers) == (root / "FINDINGS.md").read_text()


def test_the_quick_report_is_the_text_of_its_json(report):
    from shems_study.findings.text import markdown

    _, text, numbers, _ = report
    assert markdown(numbers) == text
