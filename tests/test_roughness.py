"""Tests of vbi.roughness: ISO 8608 PSD, Bogsjö coherence and the profile generator.

The statistical tests average moderate ensembles; their tolerances are several standard
deviations of the estimate (checked by running the file with many values of the
environment variable ``VBI_TEST_BASE_SEED``, which shifts every seed used here).
"""

import os

import numpy as np
import pytest
import xarray as xr
from numpy.testing import assert_allclose, assert_array_equal
from scipy.signal import csd, welch

from vbi import roughness
from vbi.roughness import (
    ISO8608_CLASSES,
    N0,
    RoadProfile,
    RoadProfileError,
    angular_to_cycles,
    coherence,
    cycles_to_angular,
    displacement_psd,
    generate_profile,
    psd_cycles_to_angular,
    read_profile,
    write_profile,
)

BASE_SEED = int(os.environ.get("VBI_TEST_BASE_SEED", "2018"))

#: Log-spaced bands of n well inside the default band (0.01, 4) cycles/m: from 5 n1 up to
#: n2 / 1.6, where Welch's window leakage and the few bins per band do not bias the check.
CHECK_EDGES = np.geomspace(0.05, 2.5, 9)


def _band_means(frequency, values, edges=CHECK_EDGES):
    """Mean of ``values`` over the frequency bins inside each band ``[edges[i], edges[i+1])``."""
    return np.array(
        [
            values[..., (frequency >= lo) & (frequency < hi)].mean(axis=-1)
            for lo, hi in zip(edges[:-1], edges[1:], strict=True)
        ]
    ).T


def _ensemble_spectra(n_realisations, nperseg, cross, **parameters):
    """Frequencies and the ensemble mean of the spectra of the tracks: the cross-spectral
    matrix S[j, l, n] if ``cross``, else the one-sided PSD P[j, n] of each track."""
    total = 0.0
    for seed in range(BASE_SEED, BASE_SEED + n_realisations):
        profile = generate_profile(seed=seed, **parameters)
        elevation, fs = profile.elevation, 1.0 / profile.dx
        if cross:
            frequency, spectra = csd(elevation[:, None, :], elevation[None, :, :], fs=fs, nperseg=nperseg)
        else:
            frequency, spectra = welch(elevation, fs=fs, nperseg=nperseg)
        total = total + spectra
    return frequency, total / n_realisations


# --- the PSD, the coherence and the conversions ---------------------------------------


def test_iso8608_classes_are_geometric_means_four_times_apart():
    assert list(ISO8608_CLASSES) == list("ABCDEFGH")
    assert_allclose([ISO8608_CLASSES[name] for name in "ABC"], [16e-6, 64e-6, 256e-6], rtol=1e-15)
    values = np.array(list(ISO8608_CLASSES.values()))
    assert_array_equal(values[1:] / values[:-1], 4.0)  # exact: a power of two apart


def test_displacement_psd_is_gd_n0_at_n0_and_falls_with_waviness():
    assert_allclose(displacement_psd(N0, 64e-6), 64e-6, rtol=1e-15)
    # a decade up in n, w = 2 gives 1/100 and w = 3 gives 1/1000 (rounding only)
    assert_allclose(displacement_psd(10 * N0, 64e-6), 64e-8, rtol=1e-12)
    assert_allclose(displacement_psd(10 * N0, 64e-6, waviness=3.0), 64e-9, rtol=1e-12)


def test_angular_conversions_invert_and_keep_the_variance():
    n = np.geomspace(0.01, 4.0, 2001)
    assert_allclose(angular_to_cycles(cycles_to_angular(n)), n, rtol=1e-15)
    psd = displacement_psd(n, 16e-6)
    variance_cycles = np.trapezoid(psd, n)
    variance_angular = np.trapezoid(psd_cycles_to_angular(psd), cycles_to_angular(n))
    assert_allclose(variance_angular, variance_cycles, rtol=1e-12)  # same quadrature, scaled


def test_coherence_is_one_at_zero_distance_and_decays_exponentially():
    n = np.array([0.0, 0.1, 1.0])
    assert_array_equal(coherence(n, 0.0), 1.0)
    assert_allclose(coherence(n, 1.8), np.exp(-4.0 * 1.8 * n), rtol=1e-15)


# --- statistics of the generated profiles --------------------------------------------


@pytest.mark.parametrize(
    "spectrum",
    [
        {"road_class": "A"},
        {"road_class": "C"},
        {"gd_n0": 1e-6, "waviness": 3.0},
    ],
    ids=["A-w2", "C-w2", "custom-w3"],
)
def test_welch_psd_of_each_track_matches_iso8608_within_10_percent(spectrum):
    frequency, psd = _ensemble_spectra(
        20, nperseg=4096, cross=False, length=4000.0, dx=0.1, n_tracks=2, **spectrum
    )
    frequency, psd = frequency[1:], psd[:, 1:]
    gd_n0 = spectrum.get("gd_n0") or ISO8608_CLASSES[spectrum["road_class"]]
    target = displacement_psd(frequency, gd_n0, spectrum.get("waviness", 2.0))
    # 20 realisations x 4 km, averaged over the bins of each band: the estimate's standard
    # deviation is ~1-2 %, so 10 % also leaves room for the Welch window's bias at low n
    assert_allclose(
        _band_means(frequency, psd),
        np.broadcast_to(_band_means(frequency, target), (2, CHECK_EDGES.size - 1)),
        rtol=0.10,
    )


def test_variance_equals_integral_of_psd_over_band():
    n1, n2 = 0.01, 4.0
    expected = ISO8608_CLASSES["A"] * N0**2 * (1.0 / n1 - 1.0 / n2)  # eq. (12) integrated, w = 2
    variances = [
        np.mean(generate_profile(road_class="A", seed=seed, length=5000.0, dx=0.1).elevation ** 2)
        for seed in range(BASE_SEED, BASE_SEED + 20)
    ]
    # mean square about the process mean 0; its ensemble mean over 20 realisations of 5 km
    # scatters by ~1 %, so 5 % only fails for a wrong amplitude factor
    assert_allclose(np.mean(variances), expected, rtol=0.05)


@pytest.mark.parametrize("track_spacing", [1.8, 0.5])
def test_coherence_between_tracks_matches_bogsjo_within_0_1(track_spacing):
    frequency, spectra = _ensemble_spectra(
        10,
        nperseg=1024,
        cross=True,
        road_class="B",
        length=4000.0,
        dx=0.1,
        track_spacing=track_spacing,
    )
    # sqrt of the magnitude-squared coherence (what scipy.signal.coherence returns) of the
    # ensemble-averaged spectra: coherence() of a single realisation is biased up by
    # ~1/(number of segments) where the true coherence is ~0 (n > 0.5 cycles/m at 1.8 m),
    # ~0.15 after the square root; pooling 10 realisations brings that below ~0.04
    estimate = np.abs(spectra[0, 1]) / np.sqrt(spectra[0, 0].real * spectra[1, 1].real)
    expected = coherence(frequency, track_spacing)
    assert_allclose(_band_means(frequency, estimate), _band_means(frequency, expected), rtol=0, atol=0.1)


def test_coherence_factor_of_eq_11c_is_the_cholesky_factor():
    n = np.geomspace(0.01, 4.0, 7)
    offsets = np.array([2.7, 0.9, -0.9, -2.7])  # four tracks 1.8 m apart
    matrix = coherence(n[:, None, None], np.abs(offsets[:, None] - offsets[None, :]))
    factor = roughness._coherence_factor(coherence(n, 1.8), offsets.size)
    # the closed form and LAPACK's factorisation differ by round-off only
    assert_allclose(factor.transpose(2, 0, 1), np.linalg.cholesky(matrix), rtol=0, atol=1e-14)


def test_coincident_tracks_are_identical():
    # zero spacing: coherence 1 and a singular coherence matrix, still factored by eq. (11c)
    profile = generate_profile(road_class="B", seed=BASE_SEED, length=100.0, track_spacing=0.0)
    assert_array_equal(profile.elevation[1], profile.elevation[0])


# --- seeds and methods ---------------------------------------------------------------


def test_same_seed_gives_bitwise_identical_profile():
    first = generate_profile(road_class="C", seed=BASE_SEED, length=200.0)
    second = generate_profile(road_class="C", seed=BASE_SEED, length=200.0)
    assert_array_equal(first.elevation, second.elevation)
    assert np.array_equal(first.x, second.x)


def test_different_seeds_are_uncorrelated():
    # band from 0.2 cycles/m so that 4 km hold many independent wavelengths: the sample
    # correlation of two independent profiles then scatters by ~0.015, and 0.1 is ~7 times that
    profiles = [
        generate_profile(road_class="C", seed=seed, length=4000.0, dx=0.1, band=(0.2, 4.0))
        for seed in range(BASE_SEED, BASE_SEED + 4)
    ]
    left = np.array([profile.elevation[0] for profile in profiles])
    correlation = np.corrcoef(left)
    off_diagonal = correlation[~np.eye(len(profiles), dtype=bool)]
    assert np.all(np.abs(off_diagonal) < 0.1)


def test_class_b_has_four_times_the_variance_of_class_a():
    # same seed: only the amplitude scale changes, by exactly 2 (a power of two)
    a = generate_profile(road_class="A", seed=BASE_SEED, length=200.0)
    b = generate_profile(road_class="B", seed=BASE_SEED, length=200.0)
    assert_array_equal(b.elevation, 2.0 * a.elevation)
    assert_allclose(b.elevation.var(), 4.0 * a.elevation.var(), rtol=1e-14)
    # independent ensembles of 20 x 3 km: each mean variance scatters by ~1.5 %
    variance = {
        name: np.mean(
            [
                generate_profile(road_class=name, seed=seed, length=3000.0, dx=0.1).elevation.var()
                for seed in range(start, start + 20)
            ]
        )
        for name, start in (("A", BASE_SEED), ("B", BASE_SEED + 1000))
    }
    assert_allclose(variance["B"] / variance["A"], 4.0, rtol=0.1)


@pytest.mark.parametrize("x_start", [0.0, -12.345])
def test_fft_and_direct_sum_agree(x_start):
    parameters = dict(road_class="C", seed=BASE_SEED, x_start=x_start, length=5.0, n_tracks=3)
    fft = generate_profile(method="fft", **parameters)
    direct = generate_profile(method="sum", **parameters)
    assert_array_equal(fft.x, direct.x)
    # the same harmonic sum evaluated two ways: only round-off (~1e-16 m) differs
    assert_allclose(fft.elevation, direct.elevation, rtol=0, atol=1e-10 * fft.elevation.std())


# --- geometry of the profile ---------------------------------------------------------


def test_track_offsets_are_centred_with_track_0_on_the_left():
    assert_allclose(generate_profile(road_class="A", seed=1, length=10.0).track_offset, [0.9, -0.9])
    three = generate_profile(road_class="A", seed=1, length=10.0, n_tracks=3, track_spacing=1.0)
    assert_allclose(three.track_offset, [1.0, 0.0, -1.0])
    assert three.nearest_track(0.8) == 0
    assert three.nearest_track(-0.2) == 1
    assert three.nearest_track(-5.0) == 2


def test_profile_covers_the_requested_range_and_grid():
    profile = generate_profile(road_class="A", seed=1, x_start=-30.0, length=230.0, dx=0.02)
    assert profile.x[0] == -30.0
    assert_allclose(profile.x[-1], 200.0, rtol=1e-14)
    assert profile.elevation.shape == (2, 11501)
    assert_allclose(np.diff(profile.x), 0.02, rtol=1e-9)


def test_no_artificial_step_at_x_zero():
    profile = generate_profile(road_class="C", seed=BASE_SEED, x_start=-50.0, length=100.0)
    at_zero = int(np.argmin(np.abs(profile.x)))
    assert profile.x[0] == -50.0
    assert profile.x[at_zero] == pytest.approx(0.0, abs=1e-12)
    assert np.all(profile.elevation[:, at_zero] != 0.0)  # not forced to zero
    jumps = np.diff(profile.elevation, axis=1)
    around_zero = np.abs(jumps[:, at_zero - 1 : at_zero + 1])
    # the jumps are dx times a Gaussian slope: the two steps at x = 0 stay below 6 times
    # their rms (chance ~1e-8), while a step of the size of the elevation std would be ~60
    rms = np.sqrt(np.mean(jumps**2, axis=1, keepdims=True))
    assert np.all(around_zero < 6.0 * rms)


def test_realisation_is_a_function_of_absolute_position():
    # same seed and frequency grid, different windows: identical where they overlap
    approach = generate_profile(road_class="B", seed=BASE_SEED, x_start=-20.0, length=120.0)
    deck = generate_profile(road_class="B", seed=BASE_SEED, x_start=0.0, length=100.0)
    assert approach.attrs["frequency_spacing"] == deck.attrs["frequency_spacing"]
    overlap = approach.x >= -1e-9
    assert_allclose(approach.elevation[:, overlap], deck.elevation, rtol=0, atol=1e-10 * deck.elevation.std())


# --- evaluate() ----------------------------------------------------------------------


def test_evaluate_interpolates_the_samples_and_slope_integrates_to_elevation():
    profile = generate_profile(road_class="C", seed=BASE_SEED, length=10.0, dx=0.05)
    elevation, _ = profile.evaluate(1, profile.x)
    assert_allclose(elevation, profile.elevation[1], rtol=0, atol=1e-15)

    start, end = 1.234, 7.891
    nodes = profile.x[(profile.x > start) & (profile.x < end)]
    pieces = np.concatenate([[start], nodes, [end]])
    _, slope = profile.evaluate(1, 0.5 * (pieces[:-1] + pieces[1:]))
    elevation_at_ends, _ = profile.evaluate(1, np.array([start, end]))
    # the slope is constant on each piece, so this trapezoid sum is its exact integral
    assert_allclose(
        np.sum(slope * np.diff(pieces)),
        elevation_at_ends[1] - elevation_at_ends[0],
        rtol=1e-10,
    )


def test_evaluate_slope_is_the_local_derivative():
    profile = generate_profile(road_class="C", seed=BASE_SEED, length=10.0)
    x = np.linspace(0.003, 9.9, 97)
    step = 1e-3 * profile.dx
    elevation, slope = profile.evaluate(0, x)
    elevation_ahead, _ = profile.evaluate(0, x + step)
    # x and x + step lie in the same segment (x is never within step of a node)
    assert_allclose((elevation_ahead - elevation) / step, slope, rtol=1e-5, atol=1e-9)


def test_evaluate_outside_the_profile_raises():
    profile = generate_profile(road_class="A", seed=1, x_start=-5.0, length=10.0)
    with pytest.raises(RoadProfileError, match=r"x=.*5\.5.*\[-5\.0, 5\.0\]"):
        profile.evaluate(0, [0.0, 5.5])
    with pytest.raises(RoadProfileError, match=r"track=2"):
        profile.evaluate(2, 0.0)


def test_evaluate_tracks_is_evaluate_of_each_column_bit_for_bit():
    """The compiled pass a run's road takes (every contact at once) against evaluate, contact by
    contact: positions between samples, on samples, at both ends and a round-off beyond them."""
    profile = generate_profile(road_class="D", seed=BASE_SEED, x_start=-5.0, length=10.0, dx=0.05)
    rng = np.random.default_rng(3)
    inside = rng.uniform(-5.0, 5.0, size=(200, 4))
    inside[:3] = [[-5.0, 5.0, profile.x[7], 5.0 + 1e-7 * profile.dx]] * 3  # ends, a sample, round-off
    inside[3, 0] = -5.0 - 1e-7 * profile.dx
    tracks = [0, 1, 1, 0]
    elevation, slope = profile.evaluate_tracks(tracks, inside)
    for column, track in enumerate(tracks):
        one_by_one = profile.evaluate(track, inside[:, column])
        assert_array_equal(elevation[:, column], one_by_one[0])
        assert_array_equal(slope[:, column], one_by_one[1])
    with pytest.raises(RoadProfileError, match=r"x=.*5\.5.*\[-5\.0, 5\.0\]"):
        profile.evaluate_tracks([0], [[0.0], [5.5]])
    with pytest.raises(RoadProfileError, match=r"track=2"):
        profile.evaluate_tracks([0, 2], [[0.0, 0.0]])


# --- bad input -----------------------------------------------------------------------

VALID = dict(road_class="A", seed=1, length=10.0)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"road_class": "Z"}, r"road_class='Z'.*ISO 8608 class"),
        ({"road_class": None}, r"gd_n0=None, road_class=None.*exactly one"),
        ({"gd_n0": 1e-5}, r"gd_n0=1e-05, road_class='A'.*exactly one"),
        ({"band": (4.0, 1.0)}, r"band=\(4\.0, 1\.0\).*0 < n1 < n2"),
        ({"band": (0.0, 4.0)}, r"band=\(0\.0, 4\.0\).*0 < n1 < n2"),
        ({"dx": 0.2}, r"dx=0\.2 .*n2=4\.0.*dx <= 1/\(2 n2\) = 0\.125"),
        ({"seed": -1}, r"seed=-1.*integer"),
        ({"seed": 1.5}, r"seed=1\.5.*integer"),
        ({"n_tracks": 0}, r"n_tracks=0.*integer >= 1"),
        ({"length": -3.0}, r"length=-3\.0.*> 0"),
        ({"rho_r": -1.0}, r"rho_r=-1\.0.*>= 0"),
        ({"track_spacing": -1.8}, r"track_spacing=-1\.8.*>= 0"),
        ({"method": "ifft"}, r"method='ifft'.*fft, sum"),
    ],
)
def test_bad_input_raises_road_profile_error(change, match):
    with pytest.raises(RoadProfileError, match=match):
        generate_profile(**{**VALID, **change})


def test_road_profile_error_is_a_value_error():
    assert issubclass(RoadProfileError, ValueError)
    with pytest.raises(RoadProfileError, match=r"distance=-1\.0"):
        coherence(0.1, -1.0)
    with pytest.raises(RoadProfileError, match=r"n=0\.0.*> 0"):
        displacement_psd(0.0, 16e-6)


# --- files and figure ----------------------------------------------------------------


def test_dataset_has_cf_attributes_and_generation_parameters():
    profile = generate_profile(road_class="B", seed=42, x_start=-10.0, length=20.0)
    ds = profile.to_dataset()
    assert ds["elevation"].dims == ("track", "x")
    assert ds["elevation"].attrs["units"] == "m"
    assert ds["x"].attrs["units"] == "m"
    assert ds["track_offset"].dims == ("track",)
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert ds.attrs["seed"] == 42
    assert ds.attrs["road_class"] == "B"
    assert ds.attrs["gd_n0"] == ISO8608_CLASSES["B"]
    assert ds.attrs["method"] == "fft"


def test_write_and_read_profile_round_trip(tmp_path):
    profile = generate_profile(road_class="C", seed=7, x_start=-10.0, length=50.0, n_tracks=3)
    path = write_profile(profile, tmp_path / "profiles" / "road.nc")
    assert path.exists()
    with xr.open_dataset(path) as ds:
        assert ds.attrs["seed"] == 7
        assert ds.attrs["road_class"] == "C"
    back = read_profile(path)
    assert_array_equal(back.x, profile.x)
    assert_array_equal(back.elevation, profile.elevation)  # zlib is lossless
    assert_array_equal(back.track_offset, profile.track_offset)
    assert back.attrs == profile.attrs
    assert_array_equal(back.evaluate(2, 3.21)[1], profile.evaluate(2, 3.21)[1])


def test_road_profile_rejects_inconsistent_arrays():
    with pytest.raises(RoadProfileError, match=r"elevation of shape \(2, 3\)"):
        RoadProfile(x=np.arange(4.0), elevation=np.zeros((2, 3)), track_offset=[0.9, -0.9])
    with pytest.raises(RoadProfileError, match=r"uniformly spaced"):
        RoadProfile(x=[0.0, 1.0, 3.0], elevation=np.zeros((1, 3)), track_offset=[0.0])


@pytest.mark.parametrize("wavelength", [0.5, 1.3, 4.0])
def test_tyre_footprint_attenuates_a_harmonic_road_by_the_sinc_of_its_length(wavelength):
    footprint, dx = 0.3, 0.002
    x = np.arange(-5.0, 25.0 + dx / 2, dx)
    profile = RoadProfile(
        x=x, elevation=np.sin(2 * np.pi * x / wavelength)[None, :], track_offset=np.zeros(1), attrs={}
    )
    where = np.linspace(0.0, 20.0, 2001)
    seen, slope = profile.evaluate_averaged(0, where, footprint)
    ratio = np.sinc(footprint / wavelength)  # numpy's sinc(u) = sin(pi u) / (pi u)
    # the averaged profile is the harmonic times the sinc, up to the O(dx^2) of linear interpolation
    assert_allclose(seen, ratio * np.sin(2 * np.pi * where / wavelength), atol=1e-4)
    assert_allclose(slope, ratio * 2 * np.pi / wavelength * np.cos(2 * np.pi * where / wavelength), atol=2e-3)
    point = profile.evaluate(0, where)
    zero = profile.evaluate_averaged(0, where, 0.0)
    assert all(
        np.array_equal(a, b) for a, b in zip(point, zero, strict=True)
    )  # 0: point contact, bit for bit
