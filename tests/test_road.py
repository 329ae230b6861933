"""ISO 8608 road: spectrum, variance, rear delay, the chirp-z sampler against the exact sum, engine excitation."""

import dataclasses
from fractions import Fraction

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
import scipy.special

from shems_plant import excitation
from shems_plant.excitation import EngineExcitation, RoadProfile, iso8608_band_power, iso8608_psd, road_profile
from shems_plant.params import TRACK_COHERENCES, ParameterError
from shems_plant.plausibility import LENGTH, MAX_HARMONICS, SPATIAL_FREQUENCY, SPEED_KMH, STEPS_PER_PERIOD


def _eq12_direct(profile, t):
    """Eq. (12) summed directly in float64, harmonic by harmonic (accurate to ~omega t u: small t only)."""
    angle = profile.omega[None, None, :] * (t[:, None, None] - profile.delay[None, :, None]) + profile.phase[None]
    heights = (profile.amplitude * np.cos(angle)).sum(axis=2)
    rates = (-profile.amplitude * profile.omega * np.sin(angle)).sum(axis=2)
    return heights, rates


def _eq12_exact(profile, t0, h, js):
    """Eq. (12) at ``t_j = t0 + j h`` for the indices ``js``, with every phase ``f_k (t_j - delay_w)`` reduced
    modulo one turn in exact rational arithmetic (the floats t0, h, delay and the grid f_k = f_0 + k df
    as exact binary fractions), so the reference holds at any t0; the cosines and the sum are float64."""
    n = profile.omega.size
    k = np.arange(n, dtype=object)
    f_first, f_step = Fraction(profile.frequency_first), Fraction(profile.frequency_step)
    omega = 2 * np.pi * np.array([float(f_first + i * f_step) for i in range(n)])
    heights, rates = np.zeros((len(js), 4)), np.zeros((len(js), 4))
    for row, j in enumerate(js):
        for wheel in range(4):
            t = Fraction(t0) + j * Fraction(h) - Fraction(profile.delay[wheel])
            a, b = f_first * t, f_step * t  # f_k t = a + k b, denominators powers of two
            d = max(a.denominator, b.denominator)
            numerators = (a.numerator * (d // a.denominator) + k * (b.numerator * (d // b.denominator))) % d
            turns = np.array([int(x) / d for x in numerators])  # correctly rounded, in [0, 1)
            angle = 2 * np.pi * turns + profile.phase[wheel]
            heights[row, wheel] = np.sum(profile.amplitude * np.cos(angle))
            rates[row, wheel] = -np.sum(profile.amplitude * omega * np.sin(angle))
    return heights, rates


def _check_against_exact(profile, t0, h, count, indices=None):
    """sample() against the exact sum within 1e-12 of sum_k A_k (heights) and of sum_k A_k omega_k (rates)."""
    js = range(count) if indices is None else indices
    js = sorted({j for j in js if 0 <= j < count})
    heights, rates = profile.sample(t0, h, count)
    assert heights.shape == rates.shape == (count, 4)
    ref_h, ref_r = _eq12_exact(profile, t0, h, js)
    np.testing.assert_allclose(heights[js], ref_h, rtol=0, atol=1e-12 * profile.amplitude.sum())
    np.testing.assert_allclose(rates[js], ref_r, rtol=0, atol=1e-12 * (profile.amplitude * profile.omega).sum())
    heights_only, zeros = profile.sample(t0, h, count, rates=False)
    np.testing.assert_allclose(heights_only, heights, rtol=0, atol=1e-12 * profile.amplitude.sum())
    np.testing.assert_array_equal(zeros, 0.0)


def _spread(count):
    """First and last samples and every 37th: all segments of the chirp-z and their edges are hit."""
    return [0, 1, 2, *range(3, count, 37), count - 2, count - 1]


@pytest.mark.parametrize(
    ("t0", "h", "count", "speed_kmh"),
    [
        (0.0, 5e-4, 1, 76.6),
        (0.123, 5e-4, 2, 76.6),
        (3600.0, 5e-4, 7, 76.6),
        (3600.0, 5e-4, 8192, 76.6),  # an hour into a run, the plant's chunk
        (3600.0, 5e-4, 8193, 76.6),
        (1e5 + 0.3, 1e-3, 8192, 76.6),
        (47.0, 1e-3 / np.pi, 8193, 53.71),  # dOmega h an irrational-looking fraction of a turn
        (3600.0, 3.7e-4 * np.e, 777, 113.3),
    ],
)
def test_sampler_equals_exact_sum(params, t0, h, count, speed_kmh):
    profile = RoadProfile(params.replace(road={"speed_kmh": speed_kmh}).road, 2.6, seed=4)
    _check_against_exact(profile, t0, h, count, _spread(count))


def test_sampler_equals_direct_sum_at_every_sample(params):
    """Every sample of two chunks' worth against the float64 direct sum, accurate to ~2e-13 rad for t < 5 s."""
    profile = RoadProfile(params.road, 2.6, seed=4)
    heights, rates = profile.sample(0.123, 5e-4, 8193)
    ref_h, ref_r = _eq12_direct(profile, 0.123 + 5e-4 * np.arange(8193))
    np.testing.assert_allclose(heights, ref_h, rtol=0, atol=1e-12 * profile.amplitude.sum())
    np.testing.assert_allclose(rates, ref_r, rtol=0, atol=1e-12 * (profile.amplitude * profile.omega).sum())


def _largest_plausible_n_harmonics(params):
    """The largest road.n_harmonics the parameter checks accept (bisection on their verdict)."""
    low, high = params.road.n_harmonics, 10**9  # accepted, refused
    while high - low > 1:
        mid = (low + high) // 2
        try:
            params.replace(road={"n_harmonics": mid})
            low = mid
        except ParameterError:
            high = mid
    return low


def test_sampler_equals_exact_sum_at_the_largest_plausible_n_harmonics(params):
    n = _largest_plausible_n_harmonics(params)
    assert n == MAX_HARMONICS  # the cap, not the memory limit, bounds it
    profile = RoadProfile(params.replace(road={"n_harmonics": n}).road, 2.6, seed=3)
    _check_against_exact(profile, 3600.0, 5e-4, 8192, [0, 1, 4095, 4096, 8191])


@pytest.mark.parametrize("n_harmonics", [1, 2, 7])
@pytest.mark.parametrize(
    ("speed_kmh", "n_min", "n_max"),
    [
        (SPEED_KMH.low, SPATIAL_FREQUENCY.low, SPATIAL_FREQUENCY.high),
        (SPEED_KMH.high, SPATIAL_FREQUENCY.low, SPATIAL_FREQUENCY.high),
        (SPEED_KMH.high, 0.5 * SPATIAL_FREQUENCY.high, SPATIAL_FREQUENCY.high),
        (SPEED_KMH.low, SPATIAL_FREQUENCY.low, 2 * SPATIAL_FREQUENCY.low),
    ],
)
def test_sampler_equals_exact_sum_at_the_envelope_corners(params, n_harmonics, speed_kmh, n_min, n_max):
    """Speeds and bands at the plausibility envelope's ends, the longest wheelbase (rear delays of up to
    2 pi n_max (a + b) = 1.3e6 rad of phase), the step at the coarsest the checks allow for the band."""
    road = dataclasses.replace(params.road, speed_kmh=speed_kmh, n_min=n_min, n_max=n_max, n_harmonics=n_harmonics)
    profile = RoadProfile(road, 2 * LENGTH.high, seed=n_harmonics)
    h = min(5e-4, 1.0 / (STEPS_PER_PERIOD * n_max * road.speed))
    _check_against_exact(profile, 1234.5, h, 1000, _spread(1000))


def test_sample_depends_on_its_arguments_only(params):
    """The cached chirps do not carry state from one call or profile to the next."""
    profile = RoadProfile(params.road, 2.6, seed=5)
    first = profile.sample(12.5, 5e-4, 8192)
    RoadProfile(params.road, 2.6, seed=6).sample(0.0, 5e-4, 8192)  # same grid, other phases
    profile.sample(3.0, 1e-3, 100)
    excitation._chirp_plan.cache_clear()
    again = profile.sample(12.5, 5e-4, 8192)
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a, b)


def test_sample_refuses_a_count_beyond_exact_squares(params):
    profile = RoadProfile(params.road, 2.6, seed=5)
    with pytest.raises(ValueError, match="split the request"):
        profile.sample(0.0, 5e-4, 2**27)


@pytest.mark.parametrize("road_class", ["B", "D"])
def test_psd_and_variance_match_iso8608(params, road_class):
    road = params.replace(road={"road_class": road_class}).road
    profile = RoadProfile(road, 2.6, seed=11)
    dx = 0.05  # m, spatial sampling
    dt = dx / road.speed
    n = 2**18  # 13 km of road
    heights, _ = profile.sample(0.0, dt, n)
    left = heights[:, 0]
    # variance against the analytic integral of the PSD over the band
    analytic = float(iso8608_band_power(np.array(road.n_min), np.array(road.n_max), road))
    assert np.var(left) == pytest.approx(analytic, rel=0.02)
    n_freq, psd = scipy.signal.welch(left, fs=1.0 / dx, nperseg=2**15)  # resolution 6e-4 cycle/m
    edges = road.n_min * 2.0 ** np.arange(1, 8)  # whole octave bands inside the generated band
    edges = edges[edges <= road.n_max]
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (n_freq >= lo) & (n_freq < hi)
        measured = np.mean(psd[band])
        expected = np.mean(iso8608_psd(n_freq[band], road))
        assert abs(10 * np.log10(measured / expected)) < 1.0, (lo, hi)


@pytest.mark.parametrize("coherence", TRACK_COHERENCES)
def test_rear_wheels_see_front_profile_delayed(params, coherence):
    params = params.replace(road={"track_coherence": coherence})
    profile = road_profile(params, seed=2)
    tau = (params.geometry.a + params.geometry.b) / params.road.speed
    h = 1e-3
    heights, _ = profile.sample(0.0, h, 1000)
    later, _ = profile.sample(tau, h, 1000)
    np.testing.assert_allclose(later[:, 2], heights[:, 0], atol=1e-12)  # RL(t + tau) = FL(t)
    np.testing.assert_allclose(later[:, 3], heights[:, 1], atol=1e-12)  # RR(t + tau) = FR(t)
    assert not np.allclose(later[:, 0], heights[:, 0])  # the front has moved on
    left_right = np.corrcoef(heights[:, 0], heights[:, 1])[0, 1]
    if coherence == "identical":
        np.testing.assert_allclose(heights[:, 1], heights[:, 0], rtol=0, atol=1e-15 * np.abs(heights).max())
    elif coherence == "independent":
        assert left_right < 0.5  # left and right independent
    else:  # (1 s of road, 21 m: its height is the long wavelengths, which the isotropic surface shares)
        assert left_right > 0.5


@pytest.mark.parametrize("w", [1.6, 2.0, 2.5, 3.0])
def test_isotropic_coherence_is_the_integral_over_the_lateral_wavenumber(params, w):
    """rho(n) of the isotropic surface against its definition, by quadrature: the 2-D spectrum ~ kappa^-(w+1)
    integrated over the lateral wavenumber m, with ``cos(2 pi m B)`` (the cross-spectrum of two lines B apart)
    and without (the profile's PSD); for w = 2 also Dodds and Robson's closed form ``x K_1(x)``."""
    road = params.replace(road={"track_coherence": "isotropic", "w": w}).road
    track = 1.5
    n = np.array([0.002, 0.01, 0.05, 0.15, 0.4, 1.0]) / track  # n B from long to short wavelengths
    rho = excitation.track_coherence(n, road, track)
    spectrum = lambda u: (1.0 + u * u) ** (-(w + 1) / 2)  # the 2-D spectrum along m = n u
    psd = scipy.integrate.quad(spectrum, 0.0, np.inf)[0]
    for nb, value in zip(n * track, rho):
        cross = scipy.integrate.quad(spectrum, 0.0, np.inf, weight="cos", wvar=2 * np.pi * nb)[0]
        assert value == pytest.approx(cross / psd, rel=1e-6, abs=1e-9), nb
    assert np.all(np.diff(rho) < 0) and rho[0] > 0.95 and rho[-1] < 0.05
    if w == 2.0:
        x = 2 * np.pi * n * track
        np.testing.assert_allclose(rho, x * scipy.special.k1(x), rtol=1e-12)
    independent = params.replace(road={"track_coherence": "independent"}).road
    identical = params.replace(road={"track_coherence": "identical"}).road
    assert not excitation.track_coherence(n, independent, track).any()
    assert (excitation.track_coherence(n, identical, track) == 1).all()


def test_tracks_cross_power_is_the_coherence_over_seeds(params):
    """Over 1000 seeds, each harmonic's right track keeps the power of the left (A_k^2) and their mean
    cross-power is rho_k A_k^2: within 5 standard errors of the mean (Re(u_L conj u_R) has variance
    (1 - rho^2) / 2, |u_R|^2 has 2 rho^2 (1 - rho^2), for u = phasor / A_k), at every one of the 400 harmonics."""
    params = params.replace(road={"track_coherence": "isotropic"})
    seeds = 1000
    profiles = [road_profile(params, seed) for seed in range(seeds)]
    rho = excitation.track_coherence(profiles[0].n, params.road, profiles[0].track)
    assert rho.max() > 0.9 and rho.min() < 1e-3  # the band spans coherent and incoherent wavelengths
    u = np.array([p.phasors()[:2] / p.amplitude for p in profiles])  # (seeds, FL | FR, N), front: no delay
    cross = np.mean(np.real(u[:, 0] * np.conj(u[:, 1])), axis=0)
    power = np.mean(np.abs(u) ** 2, axis=0)
    np.testing.assert_allclose(power[0], 1.0, rtol=1e-12)  # the left track: unit phasors
    assert np.all(np.abs(cross - rho) <= 5 * np.sqrt((1 - rho**2) / (2 * seeds)) + 1e-12)
    assert np.all(np.abs(power[1] - 1) <= 5 * np.sqrt(2 * rho**2 * (1 - rho**2) / seeds) + 1e-12)


def test_isotropic_road_needs_the_track_width(params):
    road = params.replace(road={"track_coherence": "isotropic"}).road
    with pytest.raises(ValueError, match="track width"):
        RoadProfile(road, 2.6, seed=1)


def test_different_seed_gives_different_road(params):
    a, _ = RoadProfile(params.road, 2.6, seed=1).sample(0.0, 1e-3, 100)
    b, _ = RoadProfile(params.road, 2.6, seed=2).sample(0.0, 1e-3, 100)
    c, _ = RoadProfile(params.road, 2.6, seed=1).sample(0.0, 1e-3, 100)
    assert not np.allclose(a, b)
    np.testing.assert_array_equal(a, c)


def test_engine_excitation_amplitudes_and_frequency(params):
    e = params.excitation
    ex = EngineExcitation(e)
    omega0 = 2 * np.pi * e.rpm / 60
    period = np.pi / omega0  # of the second engine order
    t = np.arange(200000) * (100 * period / 200000)  # exactly 100 periods
    F_ez, M_ex, M_ey = ex.sample(t).T
    assert F_ez.max() == pytest.approx(4 * e.m_c * e.r * e.lam * omega0**2, rel=1e-6)
    assert M_ex.mean() == pytest.approx(e.M_e, rel=1e-3)
    assert M_ex.max() == pytest.approx(2.3 * e.M_e, rel=1e-6)
    np.testing.assert_allclose(M_ey, F_ez * e.l)
    crossings = np.count_nonzero(np.diff(np.sign(F_ez)) != 0)
    assert crossings == 200  # 100 periods of 2 omega0 (second engine order, 59.3 Hz at 1780 rpm)
