"""ISO 8608 road: spectrum, variance, rear delay, analytic evaluation, engine excitation."""

import numpy as np
import pytest
import scipy.signal

from shems_plant.excitation import EngineExcitation, RoadProfile, iso8608_band_power, iso8608_psd


def _eq12_direct(profile, t):
    """Eq. (12) summed directly, harmonic by harmonic (the reference for the fast block sampler)."""
    angle = profile.omega[None, None, :] * (t[:, None, None] - profile.delay[None, :, None]) + profile.phase[None]
    heights = (profile.amplitude * np.cos(angle)).sum(axis=2)
    rates = (-profile.amplitude * profile.omega * np.sin(angle)).sum(axis=2)
    return heights, rates


def test_block_sampler_equals_direct_sum(params):
    profile = RoadProfile(params.road, 2.6, seed=4)
    heights, rates = profile.sample(0.123, 5e-4, 777)
    ref_h, ref_r = _eq12_direct(profile, 0.123 + 5e-4 * np.arange(777))
    np.testing.assert_allclose(heights, ref_h, atol=1e-12)
    np.testing.assert_allclose(rates, ref_r, atol=1e-10)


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


def test_rear_wheels_see_front_profile_delayed(params):
    profile = RoadProfile(params.road, params.geometry.a + params.geometry.b, seed=2)
    tau = (params.geometry.a + params.geometry.b) / params.road.speed
    h = 1e-3
    heights, _ = profile.sample(0.0, h, 1000)
    later, _ = profile.sample(tau, h, 1000)
    np.testing.assert_allclose(later[:, 2], heights[:, 0], atol=1e-12)  # RL(t + tau) = FL(t)
    np.testing.assert_allclose(later[:, 3], heights[:, 1], atol=1e-12)  # RR(t + tau) = FR(t)
    assert not np.allclose(later[:, 0], heights[:, 0])  # the front has moved on
    assert np.corrcoef(heights[:, 0], heights[:, 1])[0, 1] < 0.5  # left and right independent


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
