"""shems-rms --json / --csv carry the decreases of the Table 3 layout as fields, the same numbers the text
table prints: (reference - law) / reference x 100 of each figure."""

import csv
import io
import json

import pytest

from shems_analysis.cli import decrease_fields, main, table
from shems_controller.laws import make_law
from shems_sim.runner import simulate

BASE = {"road_class": "C", "speed_kmh": 76.6, "rpm": 1780.0, "duration_s": 10.0, "comfort": "", "marks": "", "log": "x"}
FIGURES = ("a_wb", "a_wphi", "a_wtheta", "a_v")


def row(law, *values):
    return {**BASE, "law": law, **dict(zip(FIGURES, values))}


def test_fields_of_the_papers_values():
    """The paper's Table 1 / Table 2 values, a passive row and a second fuzzy9 log: Table 2 against Table 1
    is the paper's "Decrease (%)" on its Table 1 basis, 0.0362 / 0.4525 = 8 %; each law against passive."""
    rows = [
        row("fuzzy3", 0.4525, 0.6816, 0.6013, 1.0),
        row("fuzzy9", 0.4163, 0.6339, 0.5592, 0.9),
        row("passive", 0.5, 0.7, 0.6, 1.2),
        row("fuzzy9", 0.45, 0.7, 0.3, 0.0),
    ]
    t1, t2, passive, other = decrease_fields(rows)
    assert t2["decrease_vs_fuzzy3_a_wb_percent"] == pytest.approx(8.0, rel=1e-12)
    assert [t2[f"decrease_vs_fuzzy3_{n}_percent"] for n in FIGURES] == pytest.approx(
        [100 * 0.0362 / 0.4525, 100 * 0.0477 / 0.6816, 100 * 0.0421 / 0.6013, 100 * 0.1 / 1.0], rel=1e-9
    )
    assert t1["decrease_vs_passive_a_wb_percent"] == pytest.approx(100 * 0.0475 / 0.5, rel=1e-12)
    assert t2["decrease_vs_passive_a_wb_percent"] == pytest.approx(100 * 0.0837 / 0.5, rel=1e-12)
    assert other["decrease_vs_passive_a_wtheta_percent"] == pytest.approx(50.0, rel=1e-12)
    assert passive == {} and set(t1) == {f"decrease_vs_passive_{n}_percent" for n in FIGURES}
    # the text table prints the same numbers
    lines = table(rows).splitlines()
    for label, fields, key in (
        ("Decrease (%)", t2, "fuzzy3"),
        ("Decrease vs passive, Table 1 (%)", t1, "passive"),
        ("Decrease vs passive, Table 2 (%)", t2, "passive"),
        ("Decrease vs passive, fuzzy9 (%)", other, "passive"),
    ):
        printed = next(line for line in lines if line.startswith(label)).removeprefix(label).split()
        assert printed == [f"{fields[f'decrease_vs_{key}_{n}_percent']:.2f}" for n in FIGURES]
    # a zero reference gives None (JSON null), not a division error
    assert (
        decrease_fields([row("passive", 1.0, 1.0, 1.0, 0.0), row("fuzzy9", 1.0, 1.0, 1.0, 1.0)])[1][
            "decrease_vs_passive_a_v_percent"
        ]
        is None
    )


def test_json_and_csv_records_carry_the_decreases(params, tmp_path, capsys):
    p = params.replace(simulation={"duration": 0.5})
    logs = []
    for law in ("passive", "fuzzy3", "fuzzy9"):
        logs.append(tmp_path / f"{law}.mcap")
        simulate(p, make_law(law, p.mounts.c_semi_min, p.mounts.c_semi_max), logs[-1])
    assert main([*map(str, logs), "--json"]) == 0
    passive, t1, t2 = json.loads(capsys.readouterr().out)
    for n in FIGURES:
        assert t2[f"decrease_vs_fuzzy3_{n}_percent"] == pytest.approx(100 * (t1[n] - t2[n]) / t1[n], rel=1e-12)
        assert t1[f"decrease_vs_passive_{n}_percent"] == pytest.approx(100 * (passive[n] - t1[n]) / passive[n])
        assert t2[f"decrease_vs_passive_{n}_percent"] == pytest.approx(100 * (passive[n] - t2[n]) / passive[n])
    assert not any(k.startswith("decrease_") for k in passive)
    assert main([*map(str, logs), "--csv"]) == 0
    records = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert [r["law"] for r in records] == ["passive", "fuzzy3", "fuzzy9"]
    assert float(records[2]["decrease_vs_fuzzy3_a_wb_percent"]) == pytest.approx(t2["decrease_vs_fuzzy3_a_wb_percent"])
    assert records[0]["decrease_vs_fuzzy3_a_wb_percent"] == ""  # passive has no decrease
