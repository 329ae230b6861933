"""Physical plausibility of a parameter set: the checks :func:`shems_plant.params.validate` runs.

Three kinds of check, each raising :class:`~shems_plant.params.ParameterError` naming the fields:

- :func:`check_envelope`: every value lies in a physical envelope that no road vehicle leaves by
  less than about two orders of magnitude, so that assembly and integration cannot overflow
  (``body.m_b: 1e-300`` or ``excitation.M_e: 1e300`` gave inf accelerations);
- :func:`check_resources`: the integration step count and the memory of the run are within limits
  given up front (:data:`MAX_INTEGRATION_STEPS`, :data:`MEMORY_LIMIT`), before anything is allocated;
- :func:`check_dynamics`: the assembled mass and stiffness matrices are positive definite with the
  lowest natural frequency above :data:`LOWEST_FREQUENCY` (the mounts hold the engine, the springs
  hold the car), and the excitation frequencies are resolved by the integration step
  (:data:`STEPS_PER_PERIOD`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shems_msgs_py.yaml_file import ParameterError

from .excitation import chirp_layout
from .model import COORDINATES, assemble
from .modes import modes
from .vehicle import VehicleData


@dataclass(frozen=True)
class Envelope:
    """Closed range ``[low, high]`` of a quantity; ``positive``: 0 itself is refused (low is then > 0)."""

    low: float
    high: float
    unit: str
    positive: bool = True


# Bounds far outside every road vehicle and far inside float64 overflow (the products in the matrices
# and the Newmark map stay below ~1e30). Below: defaults in brackets.
MASS = Envelope(1e-3, 1e6, "kg")  # 1 g (a piston pin) .. 1000 t (3x a loaded mining truck) [0.45 .. 1150 kg]
INERTIA = Envelope(1e-6, 1e8, "kg m^2")  # [8 .. 2000 kg m^2]
STIFFNESS = Envelope(1.0, 1e10, "N/m")  # 1 N/m (a rubber band) .. 1e10 N/m (a steel bar) [2.2e4 .. 2e5]
DAMPING = Envelope(0.0, 1e8, "N s/m", positive=False)  # [0 .. 2000 N s/m]
LENGTH = Envelope(1e-3, 100.0, "m")  # 1 mm .. 100 m, 20x the longest wheelbase [0.043 .. 1.5 m]
POSITION = Envelope(-100.0, 100.0, "m", positive=False)  # offsets from a CG, either sign
TORQUE = Envelope(-1e5, 1e5, "N m", positive=False)  # a truck's 3e3 N m x 30 [120 N m]
SPEED_RPM = Envelope(1e-3, 1e5, "1/min")  # racing engines reach 2e4 [1780]
SPEED_KMH = Envelope(1e-3, 1e3, "km/h")  # land speed record 1228 km/h, cars 450 [76.6]
SPATIAL_FREQUENCY = Envelope(1e-4, 1e3, "cycle/m")  # wavelengths 10 km .. 1 mm [0.011 .. 2.83]
WAVINESS = Envelope(1e-3, 5.0, "")  # ISO 8608 uses 2, measured roads 1.5 .. 3.5 [2]
CRANK_RATIO = Envelope(1e-3, 0.999, "")  # lambda = r / rod length < 1, else the crank cannot turn [0.29]
PERIOD = Envelope(1e-9, 1.0, "s")  # control period and step; slower than 1 s misses every ride mode

ENVELOPES: dict[str, dict[str, Envelope]] = {
    "body": {"m_b": MASS, "I_by": INERTIA, "I_bx": INERTIA},
    "geometry": {"a": LENGTH, "b": LENGTH, "B_f": LENGTH, "B_r": LENGTH},
    "unsprung": {"m_f": MASS, "m_r": MASS},
    "suspension": {"k_sf": STIFFNESS, "k_sr": STIFFNESS, "c_sf": DAMPING, "c_sr": DAMPING},
    "tyre": {"k_t": STIFFNESS, "c_t": DAMPING},
    "engine": {"m_e": MASS, "I_ey": INERTIA, "I_ex": INERTIA, "x": POSITION, "y": POSITION},
    "mounts": {
        "x": POSITION,
        "y": POSITION,
        "k_en": STIFFNESS,
        "c_en": DAMPING,
        "c_semi_min": DAMPING,
        "c_semi_max": DAMPING,
    },
    "excitation": {"m_c": MASS, "r": LENGTH, "lam": CRANK_RATIO, "l": POSITION, "M_e": TORQUE, "rpm": SPEED_RPM},
    "road": {
        "n0": SPATIAL_FREQUENCY,
        "w": WAVINESS,
        "n_min": SPATIAL_FREQUENCY,
        "n_max": SPATIAL_FREQUENCY,
        "speed_kmh": SPEED_KMH,
    },
    "simulation": {"control_period": PERIOD, "step": PERIOD, "duration": Envelope(1e-9, math.inf, "s")},
}

#: Band limit of the ISO 2631-1 weightings Wk and We of the ride figures (f2 of Annex A), Hz. Their time-domain
#: filters (``shems_analysis.iso2631``) need a sample rate above twice it, and a log has one body sample per
#: control step: a control period of ``1 / (2 WEIGHTING_BAND_LIMIT)`` = 5 ms or more gives a log that cannot be
#: evaluated. (The value, not an import: the plant stays free of scipy; tests/test_bad_inputs.py checks it
#: against ``iso2631.lowest_sample_rate``.)
WEIGHTING_BAND_LIMIT = 100.0

#: Integration steps of one run: more than a day of simulated driving at the default 0.5 ms step
#: (5e4 s), so no ride study reaches it, while a mistyped duration or step (``--duration 1e9``,
#: ``simulation.step: 1e-9``) exceeds it by orders of magnitude instead of running for days.
MAX_INTEGRATION_STEPS = 100_000_000

#: Memory a run may allocate, bytes: a quarter of an 8 GB laptop and below a 7 GB CI runner, so a run
#: never drives the machine into swap or the kernel's OOM killer. The defaults need ~40 MB (batch).
MEMORY_LIMIT = 2 * 1024**3

#: Most road harmonics (intervals N of eq. 12). The profile of N uniform intervals repeats after
#: 1 / dn = N / (n_max - n_min) m: 35 km for 1e5 over the default band, longer than any ride study drives;
#: more harmonics add cost, not realism (the literature uses 100 .. 1000).
MAX_HARMONICS = 100_000

#: Integration steps the plant samples the road and engine inputs for at once (``plant._CHUNK``).
INPUT_CHUNK = 8192

#: Lowest natural frequency, Hz: a car's body modes are 0.7 .. 3 Hz, so 0.05 Hz (a 20 s period, a
#: static sag g / omega^2 of 100 m) is an order of magnitude below any sprung vehicle; below it the
#: car or the engine is not held (a singular or nearly singular stiffness matrix).
LOWEST_FREQUENCY = 0.05

#: Integration steps per period of the highest excitation frequency, f <= 1 / (STEPS_PER_PERIOD h).
#: The trapezoidal rule (Newmark average acceleration) maps omega to (2/h) atan(omega h / 2), a period
#: elongation of (omega h / 2) / atan(omega h / 2) - 1: 3.2 % at 10 steps per period, 0.8 % at 20, and
#: at 2 (Nyquist) the line is aliased outright. 10 keeps the default (59 Hz engine line, 60 Hz road,
#: h = 0.5 ms: 34 steps per period) far inside and refuses only an unresolved excitation.
STEPS_PER_PERIOD = 10


def check_envelope(p: VehicleData) -> None:
    """ParameterError naming the first value outside its :data:`ENVELOPES` range, or a control period too
    long for the ride figures (:data:`WEIGHTING_BAND_LIMIT`)."""
    for group, limits in ENVELOPES.items():
        for name, env in limits.items():
            value = getattr(getattr(p, group), name)
            for i, v in enumerate(value if isinstance(value, tuple) else (value,)):
                where = f"{group}.{name}" + (f"[{i}]" if isinstance(value, tuple) else "")
                if env.positive and v <= 0:
                    raise ParameterError(f"{where}: must be > 0, got {v!r}")
                if not env.positive and env.low == 0 and v < 0:
                    raise ParameterError(f"{where}: must be >= 0, got {v!r}")
                if not env.low <= v <= env.high:
                    unit = f" {env.unit}" if env.unit else ""
                    raise ParameterError(
                        f"{where}: {v!r}{unit} is outside the physical envelope [{env.low:g}, {env.high:g}]{unit}"
                    )
    rate = 1.0 / p.simulation.control_period
    if not rate > 2.0 * WEIGHTING_BAND_LIMIT:
        raise ParameterError(
            f"simulation.control_period: {p.simulation.control_period:g} s is a control rate of {rate:g} Hz; the "
            f"ISO 2631-1 weightings (Wk, We) reach {WEIGHTING_BAND_LIMIT:g} Hz, so the log's samples need more than "
            f"{2 * WEIGHTING_BAND_LIMIT:g} Hz (a control period below {0.5 / WEIGHTING_BAND_LIMIT:g} s) to be evaluated"
        )


def integration_steps(p: VehicleData) -> float:
    """Integration steps of the run, duration / step (a float, so that it cannot overflow)."""
    return p.simulation.duration / p.simulation.step


def memory_estimate(p: VehicleData, bytes_per_control_step: int = 0) -> int:
    """Bytes the plant allocates, plus ``bytes_per_control_step`` per control step (a caller's records).

    The road sampler dominates: its chirp-z transform of a chunk of ``INPUT_CHUNK`` steps takes
    ``1 kB L + 110 B INPUT_CHUNK`` with the FFT length L of :func:`~shems_plant.excitation.chirp_layout`
    (measured peak 0.46-0.9 times that, tests/test_params.py); the chunk's inputs are 17 float64 per step.
    """
    length, _segments = chirp_layout(p.road.n_harmonics, INPUT_CHUNK)
    road = 1024 * length + 110 * INPUT_CHUNK
    inputs = 17 * 8 * INPUT_CHUNK
    control_steps = p.simulation.duration / p.simulation.control_period
    return int(road + inputs + bytes_per_control_step * control_steps)


def check_resources(p: VehicleData, bytes_per_control_step: int = 0) -> None:
    """ParameterError unless the step count and :func:`memory_estimate` are within the limits."""
    s = p.simulation
    steps = integration_steps(p)
    if steps > MAX_INTEGRATION_STEPS:
        raise ParameterError(
            f"simulation.duration, simulation.step: {s.duration:g} s at {s.step:g} s is {steps:.3g} integration "
            f"steps, above the limit of {MAX_INTEGRATION_STEPS:.0e}"
        )
    need = memory_estimate(p, bytes_per_control_step)
    if need > MEMORY_LIMIT:
        fields = "road.n_harmonics" + (", simulation.duration" if bytes_per_control_step else "")
        raise ParameterError(
            f"{fields}: {p.road.n_harmonics} road harmonics over {s.duration:g} s need about {need / 1e9:.3g} GB, "
            f"above the limit of {MEMORY_LIMIT / 1e9:.3g} GB"
        )


def _rotation_name(coordinate: str) -> str:
    return {"phi": "pitch", "theta": "roll", "z": "bounce"}[coordinate.split("_")[0]]


def check_dynamics(p: VehicleData) -> None:
    """ParameterError unless the model holds every coordinate and the step resolves the excitation.

    Call after :func:`check_envelope` (the matrices are then finite).
    """
    model = assemble(p)
    if np.any(np.linalg.eigvalsh(model.M) <= 0):  # diagonal of masses and inertias, > 0 by the envelope
        raise ParameterError("body, engine, unsprung: the mass matrix is not positive definite")
    loose = [m for m in modes(model) if m.frequency < LOWEST_FREQUENCY]
    engine = [m.dominant for m in loose if m.dominant.endswith("_e")]
    if engine:
        held = "/".join(dict.fromkeys(_rotation_name(c) for c in sorted(engine, key=COORDINATES.index)))
        raise ParameterError(
            f"mounts.x, mounts.y: the four mounts do not hold the engine in {held} (natural frequency "
            f"{min(m.frequency for m in loose):.3g} Hz, below {LOWEST_FREQUENCY} Hz; the mounts lie on one "
            f"line or point: the stiffness matrix is singular)"
        )
    if loose:
        m = loose[0]
        raise ParameterError(
            f"suspension.k_sf, suspension.k_sr, tyre.k_t: the car is not held on its springs: the lowest "
            f"natural frequency is {m.frequency:.3g} Hz ({m.dominant}), below {LOWEST_FREQUENCY} Hz"
        )
    limit = 1.0 / (STEPS_PER_PERIOD * p.simulation.step)
    engine_order = 2.0 * p.excitation.rpm / 60.0  # the second engine order of eqs. (13)-(15)
    if engine_order > limit:
        raise ParameterError(
            f"excitation.rpm, simulation.step: the 2nd engine order at {p.excitation.rpm:g} rpm is "
            f"{engine_order:.4g} Hz, above 1/({STEPS_PER_PERIOD} simulation.step) = {limit:.4g} Hz "
            f"(Nyquist {limit * STEPS_PER_PERIOD / 2:.4g} Hz): the step does not resolve it"
        )
    road = p.road.n_max * p.road.speed  # highest temporal frequency of the road, eq. (12)
    if road > limit:
        raise ParameterError(
            f"road.n_max, road.speed_kmh, simulation.step: the road's highest frequency n_max v = "
            f"{road:.4g} Hz is above 1/({STEPS_PER_PERIOD} simulation.step) = {limit:.4g} Hz "
            f"(Nyquist {limit * STEPS_PER_PERIOD / 2:.4g} Hz): the step does not resolve it"
        )
