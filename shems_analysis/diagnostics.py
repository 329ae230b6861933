"""Law diagnostics from a log: what the damping law did and why, per mount.

From ``/shems/mount_state`` (the law's inputs) and ``/shems/damping_cmd`` (its outputs), paired by step:
c_semi of step k is the damping *commanded* for the state of step k. It is also the damping *applied*
from t_k on in a batch or lockstep run without fail-safe steps. In a real-time run the plant applies the
latest command received (zero-order hold), so the command answering step k usually acts one or more
steps later; on a fail-safe step the plant applied its fail-safe damping whatever was commanded. Then
the figures below describe the commanded damping (the law's decisions), the force is an estimate, and
:func:`pairing_notes` says so in :attr:`LawDiagnostics.notes`. From the log:

- the distribution of c_semi (histogram over [c_min, c_max]), the time fraction at c_min and at c_max,
  the mean c_semi;
- the mount stroke z_rel (relative displacement engine side minus body side, the deviation from static
  equilibrium) r.m.s. and peak;
- the r.m.s. of the dynamic force the mount transmits to the body,
  F = k_en z_rel + (c_en + c_semi) zdot_rel (the static share of the engine weight is not included,
  because z_rel is measured from static equilibrium);
- for the fuzzy laws, the share of the total firing strength per rule (which of the 9 / 81 rules act)
  and the fraction of inputs beyond the saturation scales (|z_rel| > z_scale, |zdot_rel| > v_scale),
  where the engine clips the input and the outer set keeps full membership.

The firing strengths are computed here from the public rule base data with the engine's own
membership function and clipping (inputs clipped to [-1, 1], AND = min), not by the engine.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shems_controller.fuzzy import RuleBase, triangles
from shems_controller.rulebases import RULEBASES
from shems_msgs_py.values import finite

#: Histogram bins of c_semi over [c_min, c_max]: 20 bins of 5 % of the range (100 N s/m with the
#: default 0 .. 2000 N s/m), fine enough to show where a law sits, coarse enough to read.
HISTOGRAM_BINS = 20
#: c_semi counts as "at" a limit within this fraction of the range (1e-3: 2 N s/m by default). The laws
#: clip exactly to the limits, so this only absorbs rounding; a fuzzy centroid that merely comes close
#: (its outer output set is a half triangle, so it never reaches the limit) does not count.
AT_LIMIT_TOLERANCE = 1e-3
#: A rule "acts" when it carries at least this share of the total firing strength (0.1 %).
ACTING_SHARE = 1e-3
#: Run modes in which the command answering step k is the damping applied from t_k on (unless fail-safe).
LOCKSTEP_MODES = ("batch", "lockstep")


class DiagnosticsError(ValueError):
    """Nothing to diagnose (no paired samples, no damping range); the message says why."""


@dataclass(frozen=True)
class RuleFiring:
    """Firing strength shares of a fuzzy law's rules over a run.

    Attributes:
        rulebase: the rule base.
        share: (4, n, n) share of each mount's total firing strength, ``share[m, i, j]`` for the rule
            'if zdot is set i and z is set j' (the table's layout); each mount's shares sum to 1.
        total: (n, n) share over all four mounts.
        beyond_z, beyond_v, beyond_any: (4,) fraction of the steps with |z_rel| > z_scale,
            |zdot_rel| > v_scale, either.
    """

    rulebase: RuleBase
    share: np.ndarray
    total: np.ndarray
    beyond_z: np.ndarray
    beyond_v: np.ndarray
    beyond_any: np.ndarray

    def acting(self, threshold: float = ACTING_SHARE) -> list[tuple[str, float]]:
        """The rules carrying at least ``threshold`` of the total firing, largest first, as
        ``('zdot <set> & z <set> -> <output>', share)``."""
        labels = self.rulebase.input_labels
        order = np.argsort(self.total, axis=None)[::-1]
        out = []
        for flat in order:
            i, j = divmod(int(flat), len(labels))
            if self.total[i, j] < threshold:
                break
            out.append((f"zdot {labels[i]} & z {labels[j]} -> {self.rulebase.table[i][j]}", float(self.total[i, j])))
        return out


@dataclass(frozen=True)
class LawDiagnostics:
    """Diagnostics of one run; arrays are per mount (4,) unless said otherwise.

    Attributes:
        law: law name.
        c_min, c_max: damping range, N s/m.
        steps: number of paired samples evaluated.
        bin_edges: (HISTOGRAM_BINS + 1,) edges of the c_semi histogram, N s/m.
        histogram: (4, HISTOGRAM_BINS) fraction of the steps per bin.
        at_min, at_max: fraction of the steps at c_min / c_max.
        c_semi_mean: mean c_semi, N s/m.
        stroke_rms, stroke_peak: r.m.s. and peak |z_rel|, m.
        force_rms: r.m.s. of the dynamic transmitted force, N (None without k_en / c_en).
        rules: rule firing of a fuzzy law (None for the others).
        notes: what could not be computed and why, and whether c_semi is only the commanded damping.
        applied: True when c_semi is known to be the applied damping too (batch or lockstep run without
            fail-safe steps); False when it is the commanded one only (see the notes).
    """

    law: str
    c_min: float
    c_max: float
    steps: int
    bin_edges: np.ndarray
    histogram: np.ndarray
    at_min: np.ndarray
    at_max: np.ndarray
    c_semi_mean: np.ndarray
    stroke_rms: np.ndarray
    stroke_peak: np.ndarray
    force_rms: np.ndarray | None
    rules: RuleFiring | None
    notes: list[str] = field(default_factory=list)
    applied: bool = True

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (lists per mount)."""
        out: dict[str, Any] = {
            "law": self.law,
            "c_min": self.c_min,
            "c_max": self.c_max,
            "steps": self.steps,
            "c_semi_bin_edges": self.bin_edges.tolist(),
            "c_semi_histogram": self.histogram.tolist(),
            "fraction_at_c_min": self.at_min.tolist(),
            "fraction_at_c_max": self.at_max.tolist(),
            "c_semi_mean": self.c_semi_mean.tolist(),
            "stroke_rms": self.stroke_rms.tolist(),
            "stroke_peak": self.stroke_peak.tolist(),
            "force_rms": None if self.force_rms is None else self.force_rms.tolist(),
            "notes": self.notes,
            "c_semi_applied": self.applied,
        }
        if self.rules is not None:
            r = self.rules
            out["rules"] = {
                "zdot_sets": list(r.rulebase.input_labels),
                "z_sets": list(r.rulebase.input_labels),
                "share_total": r.total.tolist(),
                "share_per_mount": r.share.tolist(),
                "acting": [{"rule": name, "share": share} for name, share in r.acting()],
                "fraction_beyond_z_scale": r.beyond_z.tolist(),
                "fraction_beyond_v_scale": r.beyond_v.tolist(),
                "fraction_beyond_either": r.beyond_any.tolist(),
            }
        return out

    def summary(self) -> dict[str, float | bool]:
        """Scalar figures, averaged over the four mounts, and whether c_semi is the applied damping (for
        CSV columns)."""
        out: dict[str, float | bool] = {
            "c_semi_applied": self.applied,
            "c_semi_mean": float(self.c_semi_mean.mean()),
            "fraction_at_c_min": float(self.at_min.mean()),
            "fraction_at_c_max": float(self.at_max.mean()),
            "stroke_rms": float(self.stroke_rms.mean()),
            "stroke_peak": float(self.stroke_peak.max()),
        }
        if self.force_rms is not None:
            out["force_rms"] = float(self.force_rms.mean())
        if self.rules is not None:
            out["rules_acting"] = len(self.rules.acting())
            out["fraction_beyond_either"] = float(self.rules.beyond_any.mean())
        return out

    def text(self) -> str:
        """A readable block for the terminal."""
        mounts = "  ".join(f"{m:>9d}" for m in range(1, 5))
        rows = [
            ("mean c_semi (N s/m)", self.c_semi_mean, ".1f"),
            ("time at c_min", self.at_min, ".3f"),
            ("time at c_max", self.at_max, ".3f"),
            ("stroke r.m.s. (mm)", 1e3 * self.stroke_rms, ".4f"),
            ("stroke peak (mm)", 1e3 * self.stroke_peak, ".4f"),
        ]
        if self.force_rms is not None:
            rows.append(("force r.m.s. (N)", self.force_rms, ".1f"))
        if self.rules is not None:
            rows += [("beyond z_scale", self.rules.beyond_z, ".3f"), ("beyond v_scale", self.rules.beyond_v, ".3f")]
        kind = "applied" if self.applied else "commanded (see the notes)"
        lines = [
            f"{self.law}: {self.steps} steps, {kind} c_semi in [{self.c_min:g}, {self.c_max:g}] N s/m",
            f"  {'mount':24s}{mounts}",
        ]
        lines += [f"  {name:24s}" + "  ".join(f"{v:9{fmt}}" for v in values) for name, values, fmt in rows]
        if self.rules is not None:
            acting = self.rules.acting()
            n = len(self.rules.rulebase.input_labels) ** 2
            lines.append(f"  rules acting (>= {100 * ACTING_SHARE:g} % of the firing): {len(acting)} of {n}")
            lines += [f"    {100 * share:6.2f} %  {name}" for name, share in acting[:12]]
            if len(acting) > 12:
                lines.append(f"    ... and {len(acting) - 12} more")
        lines += [f"  note: {note}" for note in self.notes]
        return "\n".join(lines)


def rule_firing(rulebase: RuleBase, z: np.ndarray, zdot: np.ndarray) -> np.ndarray:
    """Firing strength (..., n, n) of every rule for normalised inputs ``z`` and ``zdot`` (any shape).

    Same membership functions and clipping as :class:`shems_controller.fuzzy.MamdaniEngine`: inputs
    clipped to [-1, 1], uniform triangles centred on [-1, 1], AND = min; ``[..., i, j]`` is the rule
    'if zdot is set i and z is set j'.
    """
    n = len(rulebase.input_labels)
    centres, half = np.linspace(-1.0, 1.0, n), 2.0 / (n - 1)
    mu_z = triangles(np.clip(np.asarray(z, dtype=float), -1.0, 1.0), centres, half)
    mu_v = triangles(np.clip(np.asarray(zdot, dtype=float), -1.0, 1.0), centres, half)
    return np.minimum(mu_v[..., :, None], mu_z[..., None, :])


def pairing_notes(mode: str, failsafe_steps: int = 0, command_ages: Mapping[int, int] | None = None) -> list[str]:
    """Notes on what the paired c_semi is, from the run's mode (``run_info["mode"]``), its fail-safe
    step count and, for a real-time run, the plant's count of steps per command age (steps between the
    state a command answers and the step it was applied at); empty when c_semi is the applied damping."""
    notes = []
    if mode not in LOCKSTEP_MODES:
        how = (
            "the plant applied the latest command received (zero-order hold)"
            if mode == "realtime"
            else f"mode {mode!r}: the plant's use of the commands is not known"
        )
        notes.append(
            f"c_semi is the damping commanded for each step's state, not the one applied from it on: {how}; "
            "the force r.m.s. is computed with the commanded c_semi"
        )
        if command_ages:
            total = sum(command_ages.values())
            ages = ", ".join(f"{age}: {100 * count / total:.1f} %" for age, count in sorted(command_ages.items()))
            notes.append(f"age of the commands applied, in steps after the state they answer: {ages}")
    if failsafe_steps > 0:
        notes.append(
            f"{failsafe_steps} fail-safe steps: the plant applied its fail-safe damping there; a command "
            "recorded for such a step (late or rejected) is counted as commanded, steps without one are left out"
        )
    return notes


def diagnose(
    law: str,
    settings: dict[str, Any],
    z_rel: np.ndarray,
    zdot_rel: np.ndarray,
    c_semi: np.ndarray,
    k_en: float | None = None,
    c_en: float | None = None,
    pairing: Sequence[str] = (),
) -> LawDiagnostics:
    """Diagnostics of a run from paired samples.

    Args:
        law: the law's name (fuzzy3 / fuzzy9 get the rule firing).
        settings: the law settings of the run information (c_min, c_max; z_scale, v_scale for fuzzy laws).
        z_rel, zdot_rel: (steps, 4) mount relative displacement (m, from static equilibrium) and velocity (m/s).
        c_semi: (steps, 4) damping commanded for those steps' states, N s/m.
        k_en, c_en: mount stiffness (N/m) and passive damping (N s/m) for the transmitted force.
        pairing: :func:`pairing_notes` of the run; none (the default) means c_semi is the applied damping.

    Raises:
        DiagnosticsError: no samples, or no valid damping range in the settings.
    """
    z_rel, zdot_rel, c_semi = (np.asarray(a, dtype=float) for a in (z_rel, zdot_rel, c_semi))
    if z_rel.ndim != 2 or z_rel.shape[0] == 0 or not z_rel.shape == zdot_rel.shape == c_semi.shape:
        raise DiagnosticsError(f"need matching (steps, 4) arrays, got {z_rel.shape}, {zdot_rel.shape}, {c_semi.shape}")
    notes = list(pairing)
    c_min, c_max = finite(settings.get("c_min")), finite(settings.get("c_max"))
    if c_min is None or c_max is None or c_max < c_min:
        raise DiagnosticsError(
            f"{law}: no valid damping range in the law settings (c_min={settings.get('c_min')!r}, "
            f"c_max={settings.get('c_max')!r})"
        )
    steps = z_rel.shape[0]
    width = max(c_max - c_min, 1e-12)  # a zero range (c_min = c_max) still gets one bin of finite width
    edges = np.linspace(c_min, c_min + width, HISTOGRAM_BINS + 1)
    inside = np.clip(c_semi, c_min, c_min + width)
    bins = np.minimum(((inside - c_min) / width * HISTOGRAM_BINS).astype(int), HISTOGRAM_BINS - 1)
    histogram = np.stack([np.bincount(bins[:, m], minlength=HISTOGRAM_BINS) for m in range(4)]) / steps
    tolerance = AT_LIMIT_TOLERANCE * width
    force = None
    if k_en is None or c_en is None:
        notes.append("no mounts.k_en / mounts.c_en in the run information: transmitted force not computed")
    else:
        force = np.sqrt(np.mean(np.square(k_en * z_rel + (c_en + c_semi) * zdot_rel), axis=0))
    rules = None
    if law in RULEBASES:
        z_scale, v_scale = finite(settings.get("z_scale")), finite(settings.get("v_scale"))
        if z_scale is None or v_scale is None or z_scale <= 0 or v_scale <= 0:
            notes.append("no valid z_scale / v_scale in the law settings: rule firing not computed")
        else:
            rules = _rules(RULEBASES[law], z_rel / z_scale, zdot_rel / v_scale)
    return LawDiagnostics(
        law,
        c_min,
        c_max,
        steps,
        edges,
        histogram,
        np.mean(c_semi <= c_min + tolerance, axis=0),
        np.mean(c_semi >= c_max - tolerance, axis=0),
        c_semi.mean(axis=0),
        np.sqrt(np.mean(np.square(z_rel), axis=0)),
        np.max(np.abs(z_rel), axis=0),
        force,
        rules,
        notes,
        applied=not pairing,
    )


def _rules(rulebase: RuleBase, z_n: np.ndarray, zdot_n: np.ndarray) -> RuleFiring:
    """Firing shares and saturation fractions from normalised inputs (steps, 4)."""
    firing = rule_firing(rulebase, z_n, zdot_n).sum(axis=0)  # (4, n, n)
    # Uniform triangles of half-width = spacing form a partition of unity on [-1, 1], so each input's
    # memberships sum to 1 and at least one rule fires at every step: the totals are never zero.
    share = firing / firing.sum(axis=(1, 2), keepdims=True)
    total = firing.sum(axis=0) / firing.sum()
    beyond_z, beyond_v = np.abs(z_n) > 1.0, np.abs(zdot_n) > 1.0
    return RuleFiring(
        rulebase, share, total, beyond_z.mean(axis=0), beyond_v.mean(axis=0), (beyond_z | beyond_v).mean(axis=0)
    )
