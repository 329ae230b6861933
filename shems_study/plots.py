"""Figures of a study (matplotlib, Agg): each metric against each numeric axis, one line per law with
the 95 % confidence band over the seeds; heatmaps of the Table 2 vs Table 1 decrease over two axes.

Where the study has more axes, each figure holds the others fixed (one figure per combination of
them, named after it), so no line mixes conditions.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from shems_controller.laws import law_names, law_settings
from shems_msgs_py.files import save_figure

from .spec import LAW_PREFIX
from .summary import (
    LAW_LABELS,
    PAPER_METRICS,
    condition_axes,
    conditions,
    estimate,
    laws_in,
    metric_column,
    paired_decrease,
    per_seed,
)

#: Metrics drawn against the axes: the paper's, then the mount's stroke, force and damping.
PLOT_METRICS = PAPER_METRICS + ("vdv_b", "stroke_rms_1", "force_rms_1", "c_semi_mean")
#: Unit suffixes of the metric columns (shems_study.engine.METRIC_COLUMNS) and how they read.
_UNITS = (
    ("_m_s1_75", "m/s$^{1.75}$"),
    ("_rad_s1_75", "rad/s$^{1.75}$"),
    ("_m_s2", "m/s$^2$"),
    ("_rad_s2", "rad/s$^2$"),
    ("_N_s_m", "N s/m"),
    ("_m", "m"),
    ("_N", "N"),
)


def metric_label(column: str) -> str:
    """``a_wb_m_s2`` -> ``a_wb (m/s^2)``; a column without a unit suffix is dimensionless."""
    for suffix, unit in _UNITS:
        if column.endswith(suffix):
            return f"{column[: -len(suffix)]} ({unit})"
    return f"{column} (-)"


def _parameter_units() -> dict[str, str]:
    """Units of the parameters from the comments of defaults.yaml (``speed_kmh: 76.6  # km/h, ...``)."""
    units, group = {}, ""
    for line in resources.files("shems_plant").joinpath("defaults.yaml").read_text().splitlines():
        match = re.match(r"^(\s*)(\w+):\s*([^#]*?)\s*(?:#\s*(.*))?$", line)
        if not match:
            continue
        indent, key, _value, comment = match.groups()
        if not indent:
            group = key
            continue
        unit = re.split(r"[,;]", comment or "")[0].strip()
        if unit and len(unit) <= 10 and " " not in unit.replace(" s/m", "").replace(" m^2", ""):
            units[f"{group}.{key}"] = unit
    return units


def axis_label(key: str) -> str:
    """An axis key with its unit: ``road.speed_kmh (km/h)``, ``law.z_scale (m)``."""
    if key.startswith(LAW_PREFIX):
        name = key[len(LAW_PREFIX) :]
        for law in law_names():
            for s in law_settings(law):
                if s.name == name and s.kind in (int, float):
                    unit = s.description.split("(")[0].rsplit(",", 1)[-1].strip() if "," in s.description else ""
                    return f"{key} ({unit})" if unit else key
        return key
    parameter_unit = _parameter_units().get(key)
    return f"{key} ({parameter_unit})" if parameter_unit else key


def _number(value: Any) -> float | None:
    """An axis label as a finite number (a results file holds labels as text: ``40``, ``1e-3``), else None."""
    if isinstance(value, bool):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return number if math.isfinite(number) else None


def _numeric(values: Sequence[Any]) -> bool:
    return all(_number(v) is not None for v in values if v is not None)


def _slug(condition: Mapping[str, Any]) -> str:
    text = "_".join(f"{k.split('.')[-1]}-{v}" for k, v in condition.items())
    return re.sub(r"[^A-Za-z0-9_.-]", "", text) or "all"


def plot_study(
    header: Sequence[str], rows: Sequence[Mapping[str, Any]], metrics: Sequence[str], out: Path
) -> list[Path]:
    """Write the study's figures to ``out`` (created); returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    axes = condition_axes(header, metrics)
    shown = [metric_column(m, metrics) for m in PLOT_METRICS if any(c.startswith(m) for c in metrics)]
    values = {a: list(dict.fromkeys(r[a] for r in rows if r.get(a) is not None)) for a in axes}
    varied = [a for a in axes if len(values[a]) > 1]
    written = []
    for x_axis in (a for a in varied if _numeric(values[a])):
        others = [a for a in varied if a != x_axis]
        for fixed in itertools.product(*(values[a] for a in others)):
            condition = dict(zip(others, fixed))
            subset = [r for r in rows if all(r.get(a) in (v, None) for a, v in condition.items())]
            fig, grid = plt.subplots(
                2,
                (len(shown) + 1) // 2,
                figsize=(4.2 * ((len(shown) + 1) // 2), 7.5),
                squeeze=False,
                constrained_layout=True,
            )
            for ax, column in zip(grid.flat, shown):
                _metric_panel(ax, subset, x_axis, sorted(values[x_axis], key=lambda v: _number(v) or 0.0), column)
            for ax in list(grid.flat)[len(shown) :]:
                ax.set_visible(False)
            grid.flat[0].legend(fontsize=8)
            fig.suptitle(
                f"against {x_axis}"
                + (f" at {', '.join(f'{k}={v}' for k, v in condition.items())}" if condition else "")
                + " (mean over seeds, 95 % band)"
            )
            path = out / f"metrics_vs_{x_axis.split('.')[-1]}{'_' + _slug(condition) if condition else ''}.png"
            save_figure(fig, path, dpi=90)
            plt.close(fig)
            written.append(path)
    laws = laws_in(rows)
    if len(varied) >= 2 and "fuzzy3" in laws and "fuzzy9" in laws:
        written += _heatmaps(plt, rows, axes, varied, values, metrics, out)
    return written


def _metric_panel(ax, rows: Sequence[Mapping[str, Any]], x_axis: str, xs: list, column: str) -> None:
    for law in laws_in(rows):
        means, lows, highs, used = [], [], [], []
        for x in xs:
            e = estimate(list(per_seed([r for r in rows if r.get(x_axis) in (x, None)], law, column).values()))
            if e.n:
                half = e.half_width if np.isfinite(e.half_width) else 0.0
                used.append(_number(x))
                means.append(e.mean)
                lows.append(e.mean - half)
                highs.append(e.mean + half)
        if used:
            (line,) = ax.plot(used, means, marker="o", ms=3, label=LAW_LABELS.get(law, law))
            ax.fill_between(used, lows, highs, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel(axis_label(x_axis))
    ax.set_ylabel(metric_label(column))
    ax.grid(alpha=0.3)


def _heatmaps(plt, rows, axes, varied, values, metrics, out: Path) -> list[Path]:
    """Table 2 vs Table 1 decrease (%) of the paper's body metrics over the first two varied axes."""
    y_axis, x_axis = varied[0], varied[1]
    others = varied[2:]
    columns = [metric_column(m, metrics) for m in PAPER_METRICS[:3]]
    written = []
    for fixed in itertools.product(*(values[a] for a in others)):
        condition = dict(zip(others, fixed))
        fig, panels = plt.subplots(
            1, len(columns), figsize=(4.6 * len(columns), 4.2), squeeze=False, constrained_layout=True
        )
        ys, xs = values[y_axis], values[x_axis]
        for ax, column in zip(panels[0], columns):
            table = np.full((len(ys), len(xs)), np.nan)
            for (i, y), (j, x) in itertools.product(enumerate(ys), enumerate(xs)):
                cond = {**condition, y_axis: y, x_axis: x}
                members = [r for cond2, group in conditions(rows, axes) if _agrees(cond2, cond) for r in group]
                e = paired_decrease(members, "fuzzy3", "fuzzy9", column)
                table[i, j] = e.mean if e.n else np.nan
            limit = np.nanmax(np.abs(table)) if np.isfinite(table).any() else 1.0
            image = ax.imshow(table, cmap="RdBu", vmin=-limit, vmax=limit, aspect="auto", origin="lower")
            for (i, j), v in np.ndenumerate(table):
                if np.isfinite(v):
                    ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8)
            ax.set_xticks(range(len(xs)), [str(x) for x in xs])
            ax.set_yticks(range(len(ys)), [str(y) for y in ys])
            ax.set_xlabel(axis_label(x_axis))
            ax.set_ylabel(axis_label(y_axis))
            ax.set_title(f"{column.split('_')[0]}_{column.split('_')[1]}: Table 2 vs Table 1")
            fig.colorbar(image, ax=ax, label="decrease (%)")
        fig.suptitle(
            "Decrease (%) of Table 2 (fuzzy9) against Table 1 (fuzzy3), paired per seed, mean over seeds;"
            " positive: Table 2 lower"
            + (f" at {', '.join(f'{k}={v}' for k, v in condition.items())}" if condition else "")
        )
        path = out / f"decrease_t2_vs_t1{'_' + _slug(condition) if condition else ''}.png"
        save_figure(fig, path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written


def _agrees(condition: Mapping[str, Any], wanted: Mapping[str, Any]) -> bool:
    return all(condition.get(k) == v for k, v in wanted.items())
