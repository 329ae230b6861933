"""Summary of a study in the paper's layout: per condition, passive, Table 1 (fuzzy3), Table 2 (fuzzy9),
the decrease of Table 2 against Table 1 and against passive; each a mean over the seeds with its 95 %
confidence interval.

A condition is one combination of the study's axes other than the law and the seed. A row whose
law has no setting of a ``law.*`` axis (empty label) belongs to every condition that agrees on the
other axes: the one passive run serves each z_scale value of the fuzzy laws.

Confidence intervals: Student t over the seeds, ``mean +- t(0.975, n - 1) s / sqrt(n)`` with the sample
standard deviation s of the n seeds. A decrease is the per-seed paired decrease
``100 (reference - law) / reference`` of the seeds both laws ran (as the paper's "Decrease (%)",
positive = lower = better), then its mean and interval over those seeds: pairing removes the road's
seed-to-seed spread, which a decrease of the means would keep.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from .results import ID_COLUMN
from .spec import LAW_COLUMN, LAW_PREFIX, SEED_COLUMN

#: The paper's Table 3 quantities (body bounce, pitch, roll), with a_v of ISO 2631-1 as the total.
PAPER_METRICS = ("a_wb", "a_wphi", "a_wtheta", "a_v")
#: Law rows in the paper's order; other laws follow in the order of the study.
PAPER_LAWS = ("passive", "fuzzy3", "fuzzy9")
LAW_LABELS = {"passive": "PHEMs (passive)", "fuzzy3": "SHEMs (Table 1)", "fuzzy9": "improved SHEMs (Table 2)"}


@dataclass(frozen=True)
class Estimate:
    """Mean over seeds and the half-width of its 95 % confidence interval (NaN for one seed)."""

    mean: float
    half_width: float
    n: int

    def format(self, decimals: int) -> str:
        """``mean ± half-width`` with ``decimals`` decimals (the mean alone for one seed, ``-`` for none)."""
        if self.n == 0:
            return "-"
        if not np.isfinite(self.half_width):
            return f"{self.mean:.{decimals}f}"
        return f"{self.mean:.{decimals}f} ± {self.half_width:.{decimals}f}"


def estimate(values: Sequence[float]) -> Estimate:
    """Mean and 95 % Student-t confidence half-width of ``values`` (one per seed)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return Estimate(float("nan"), float("nan"), 0)
    if x.size == 1:
        return Estimate(float(x[0]), float("nan"), 1)
    half = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return Estimate(float(x.mean()), float(half), int(x.size))


def metric_column(name: str, columns: Sequence[str]) -> str:
    """The column of metric ``name``: ``name`` itself or ``name_UNIT`` (the shortest such column, so
    ``a_wb`` is ``a_wb_m_s2`` rather than ``a_wb_vdv_m_s1_75``); KeyError naming the metrics."""
    found = sorted((c for c in columns if c == name or c.startswith(name + "_")), key=len)
    if not found:
        raise KeyError(f"no metric column {name!r} (columns: {', '.join(columns)})")
    return found[0]


def condition_axes(header: Sequence[str], metrics: Sequence[str]) -> list[str]:
    """The axes of a results header (every column but the id, law, seed and metrics)."""
    return [c for c in header if c not in (ID_COLUMN, LAW_COLUMN, SEED_COLUMN) and c not in metrics]


def conditions(
    rows: Sequence[Mapping[str, Any]], axes: Sequence[str]
) -> list[tuple[dict[str, Any], list[Mapping[str, Any]]]]:
    """(condition, its rows) in the order of first appearance; a row with an empty ``law.*`` label joins
    every condition that agrees on its other labels."""
    keys: list[tuple] = []
    for r in rows:
        key = tuple(r.get(a) for a in axes)
        if None not in key and key not in keys:
            keys.append(key)
    for r in rows:  # rows that match no complete condition form their own
        key = tuple(r.get(a) for a in axes)
        if not any(_matches(r, axes, k) for k in keys):
            keys.append(key)
    return [(dict(zip(axes, k)), [r for r in rows if _matches(r, axes, k)]) for k in keys]


def _matches(row: Mapping[str, Any], axes: Sequence[str], key: tuple) -> bool:
    return all(row.get(a) == v or (row.get(a) is None and a.startswith(LAW_PREFIX)) for a, v in zip(axes, key))


def per_seed(rows: Sequence[Mapping[str, Any]], law: str, column: str) -> dict[int, float]:
    """Seed -> value of ``column`` of ``law``'s rows."""
    return {r[SEED_COLUMN]: float(r[column]) for r in rows if r[LAW_COLUMN] == law}


def paired_decrease(rows: Sequence[Mapping[str, Any]], reference: str, law: str, column: str) -> Estimate:
    """Per-seed decrease of ``law`` against ``reference`` in %, over the seeds both ran whose reference figure is
    not 0 (a decrease of nothing is undefined; a figure of 0 once ended the summary in a ZeroDivisionError)."""
    ref, val = per_seed(rows, reference, column), per_seed(rows, law, column)
    seeds = sorted(s for s in set(ref) & set(val) if ref[s] != 0.0)
    return estimate([100.0 * (ref[s] - val[s]) / ref[s] for s in seeds])


def laws_in(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The laws of ``rows``: the paper's first, then the others in order of appearance."""
    present = list(dict.fromkeys(r[LAW_COLUMN] for r in rows))
    return [law for law in PAPER_LAWS if law in present] + [law for law in present if law not in PAPER_LAWS]


def paper_comparisons(laws: Sequence[str]) -> list[tuple[str, str, str]]:
    """(label, reference, law) of the paper's decreases: Table 2 vs Table 1, then each law vs passive."""
    names = {"fuzzy3": "Table 1", "fuzzy9": "Table 2"}
    out = []
    if "fuzzy3" in laws and "fuzzy9" in laws:
        out.append(("Decrease (%) Table 2 vs Table 1", "fuzzy3", "fuzzy9"))
    if "passive" in laws:
        out += [(f"Decrease (%) {names.get(law, law)} vs passive", "passive", law) for law in laws if law != "passive"]
    return out


def condition_table(
    condition: Mapping[str, Any],
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    comparisons: Sequence[tuple[str, str, str]] | None = None,
) -> str:
    """The paper's table for one condition: a row per law, then the paired decreases ``comparisons``
    ((label, reference law, law); default :func:`paper_comparisons`) of the metric ``columns``."""
    title = ", ".join(f"{k}={v}" for k, v in condition.items() if v is not None) or "all cases"
    seeds = sorted({r[SEED_COLUMN] for r in rows})
    widths = [max(len(c), 20) for c in columns]
    head = f"{'':34s} " + " ".join(f"{c:>{w}s}" for c, w in zip(columns, widths))
    lines = [f"{title}  ({len(seeds)} seeds)", head, "-" * len(head)]
    laws = laws_in(rows)
    for law in laws:
        cells = [estimate(list(per_seed(rows, law, c).values())).format(4) for c in columns]  # as the paper
        lines.append(f"{LAW_LABELS.get(law, law):34s} " + " ".join(f"{s:>{w}s}" for s, w in zip(cells, widths)))
    for label, ref, law in paper_comparisons(laws) if comparisons is None else comparisons:
        cells = [paired_decrease(rows, ref, law, c).format(2) for c in columns]
        lines.append(f"{label:34s} " + " ".join(f"{s:>{w}s}" for s, w in zip(cells, widths)))
    return "\n".join(lines)


def summary(header: Sequence[str], rows: Sequence[Mapping[str, Any]], metrics: Sequence[str]) -> str:
    """Every condition's table, with the convention in a closing note."""
    shown = [metric_column(m, metrics) for m in PAPER_METRICS if any(c == m or c.startswith(m + "_") for c in metrics)]
    axes = condition_axes(header, metrics)
    blocks = [condition_table(cond, members, shown) for cond, members in conditions(rows, axes)]
    note = (
        "mean ± half-width of the 95 % confidence interval over the seeds (Student t); Decrease (%) = "
        "100 (reference - law) / reference per seed, paired by seed, positive = lower = better"
    )
    return "\n\n".join(blocks + [note])
