"""The limits of the findings: assumed data, input scales, single runs, modelling assumptions, the road."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def text(numbers: Mapping[str, Any]) -> list[str]:
    """The limits, each with the numbers that bound it."""
    s, bands, repeat = numbers["scenario"], numbers["bands"], numbers["road_repeat"]
    duration = s["duration_s"]
    return [
        "## Limits",
        "",
        "- The vehicle and mount data are our assumptions (`shems_plant/defaults.yaml`), not the paper's "
        "(its ref. [12] is not public). The mechanism above depends on where the engine modes sit relative to "
        "the road's energy and the wheel hop: another engine mass, mount stiffness or tyre moves the bands.",
        "- The fuzzy input scales (z_scale, v_scale) are ours (3 x the passive r.m.s.); the paper gives none. "
        "The study's 'fuzzy scales' lines show how much they matter.",
        f"- Single runs are {duration:g} s on one road seed: the passive run's a_wb differs from the "
        f"expectation at c_min by {numbers['passive_vs_expectation_percent']:+.1f} % "
        "(see the sweep "
        "figure); the decreases between laws on the same road are much more precise than that, since the road is "
        "shared (the study's intervals).",
        f"- Modelling assumptions: the left and right tracks are {_tracks(numbers)}; the engine's rigid-body "
        f"modes are bunched at {bands['engine_mode_hz'][0]:.1f}-"
        f"{bands['engine_mode_hz'][1]:.1f} Hz, just below wheel hop ({bands['wheel_hop_hz'][0]:.1f}-"
        f"{bands['wheel_hop_hz'][1]:.1f} Hz), which is what makes the absorber effect and its interplay with wheel "
        f"hop decisive; the engine line ({numbers['engine_line_hz']:.1f} Hz) carries "
        f"{numbers['spectral'][0]['engine_share_percent']:.3f} % of a_wb's mean square, so the laws' handling of "
        "engine vibration, the paper's purpose for the mounts, is not what these figures measure.",
        "- The spectral prediction holds for constant damping only; for the fuzzy laws it is used through their "
        "mean c_semi, which the 'vs constant' columns test.",
        f"- The eq. (12) road repeats itself: with uniform intervals all harmonics return after 1 / dn = "
        f"{repeat['length_m']:.0f} m with one common phase shift, so the road "
        f"{repeat['time_s']:.1f} s later (at {s['speed_kmh']:g} km/h) correlates with itself "
        f"by {repeat['correlation']:.2f}; a {duration:g} s run holds less than "
        f"{duration:g} s of independent road, which widens the seed-to-seed spread (not the paired "
        "decreases between laws on the same road). More harmonics (`road.n_harmonics`) lengthen it in proportion.",
    ]


def _tracks(numbers: Mapping[str, Any]) -> str:
    """The report's track coherence, and what the other choices of ``road.track_coherence`` would change."""
    words = {"independent": "fully incoherent (independent phases)", "identical": "identical"}
    iso, same = numbers["track_coherence_effect"]["isotropic"], numbers["track_coherence_effect"]["identical"]
    return (
        f"{words.get(numbers['track_coherence'], 'coherent as an isotropic surface')}; a real road's tracks are "
        "coherent at wavelengths long against the track, which shifts input from roll to bounce and pitch: with "
        "the isotropic surface's coherence (`road.track_coherence: isotropic`) the passive car's expected a_wb "
        f"changes by {iso['a_wb']:+.1f} %, a_wphi by {iso['a_wphi']:+.1f} % and a_wtheta by {iso['a_wtheta']:+.1f} "
        f"%, with identical tracks by {same['a_wb']:+.1f}, {same['a_wphi']:+.1f} and {same['a_wtheta']:+.1f} % "
        "(the calibration section fits the isotropic coherence too)"
    )
