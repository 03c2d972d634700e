"""ISO 8608 road profiles: displacement PSD, lateral coherence and multi-track realisations.

This module owns the road roughness of vbi (paper section 2.2, eqs. (10)-(12)): the ISO 8608
displacement power spectral density ``Gd(n)``, the exponential coherence between parallel
wheel tracks recommended by Bogsjö, the generation of correlated multi-track realisations
by the spectral representation method of Shinozuka and Deodatis, and :class:`RoadProfile`,
which holds one realisation, interpolates it, and round-trips through NetCDF.
Conventions: spatial frequency ``n`` in cycles/m as in ISO 8608 (the paper's ``Omega`` is
read as cycles/m; :func:`cycles_to_angular` and :func:`psd_cycles_to_angular` convert to
rad/m explicitly); PSDs are one-sided, in m^3 (m^2 per cycle/m); elevation in m, positive
up; ``x`` in m along the direction of travel (negative ``x`` is the approach before the
deck at ``x = 0``); lateral track offsets in m, positive to the left; arrays are ordered
(track, x). The paper gives no cut-off frequencies: the default band 0.01-4 cycles/m is
*assumed* (docs/assumed-values.md). A realisation is a function of its parameters and its seed.

References
----------
.. [1] ISO 8608:2016. Mechanical vibration - Road surface profiles - Reporting of
   measured data. International Organization for Standardization, Geneva.
.. [2] Bogsjö K (2008). Coherence of road roughness in left and right wheel-path.
   Vehicle System Dynamics 46(S1):599-609. doi:10.1080/00423110802018289
.. [3] Shinozuka M, Deodatis G (1991). Simulation of stochastic processes by spectral
   representation. Applied Mechanics Reviews 44(4):191-204. doi:10.1115/1.3119501
.. [4] Deodatis G (1996). Simulation of ergodic multivariate stochastic processes.
   Journal of Engineering Mechanics 122(8):778-787.
   doi:10.1061/(ASCE)0733-9399(1996)122:8(778)
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numba import njit
from numpy.typing import ArrayLike

from vbi.case import road_defaults
from vbi.io import PROFILE_PARAMETERS, PROFILE_VARIABLES, standard_attributes, write_dataset

#: The case schema's road defaults (class, waviness, band, coherence, track_spacing, dx).
DEFAULTS = road_defaults()

#: Reference spatial frequency n0 of ISO 8608 [cycles/m] (paper eq. (12): Omega0 = 0.1).
N0 = 0.1

#: ISO 8608 road classes: class -> geometric mean of the class's Gd(n0) [m^3], with
#: n0 = 0.1 cycles/m and waviness 2. Source: ISO 8608:2016 table of road classes
#: (A 16e-6, B 64e-6, C 256e-6 m^3; each class 4 times the one before).
ISO8608_CLASSES: dict[str, float] = {name: 16e-6 * 4.0**index for index, name in enumerate("ABCDEFGH")}

#: The FFT period holds at least this many wavelengths of the lower cut-off n1, so the
#: frequency spacing is at most n1/5 whatever the profile length (assumed; with the
#: defaults the period is 655 m, and a 2^16-point inverse FFT stays in cache).
_PERIOD_WAVELENGTHS = 5

#: Upper bound of the number of (x, frequency) pairs per block of the direct cosine sum.
_SUM_BLOCK = 1 << 22

_METHODS = ("fft", "sum")


class RoadProfileError(ValueError):
    """Invalid input to a road-profile function: names the parameter, its value and what
    was expected."""


def _number(name: str, value: Any, lower: float = -math.inf, *, inclusive: bool = True) -> float:
    """``value`` as a finite float >= ``lower`` (> ``lower`` unless ``inclusive``), or
    RoadProfileError naming ``name``, the value and the expected range."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if math.isfinite(number) and (number >= lower if inclusive else number > lower):
        return number
    bound = "" if lower == -math.inf else f" {'>=' if inclusive else '>'} {lower:g}"
    raise RoadProfileError(f"{name}={value!r}: expected a finite number{bound}")


def _summary(values: ArrayLike) -> str:
    """``repr`` of a scalar, or a short summary of an array, for error messages."""
    array = np.asarray(values)
    if array.ndim == 0:
        return repr(array.item())
    return f"array of shape {array.shape} with minimum {float(np.min(array))!r}"


def _integer(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int, or RoadProfileError if it is not an integer in range."""
    in_range = (
        isinstance(value, numbers.Integral)
        and not isinstance(value, bool | np.bool_)
        and value >= minimum
        and (maximum is None or value <= maximum)
    )
    if not in_range:
        bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise RoadProfileError(f"{name}={value!r}: expected an integer {bound}")
    return int(value)


def _band(band: tuple[float, float]) -> tuple[float, float]:
    """The cut-offs ``(n1, n2)`` as floats, or RoadProfileError unless 0 < n1 < n2."""
    try:
        lower, upper = (float(value) for value in band)
    except (TypeError, ValueError) as error:
        raise RoadProfileError(
            f"band={band!r}: expected two cut-off frequencies (n1, n2) [cycles/m]"
        ) from error
    if not (math.isfinite(upper) and 0.0 < lower < upper):
        raise RoadProfileError(f"band={band!r}: expected 0 < n1 < n2 < inf [cycles/m]")
    return lower, upper


def displacement_psd(n: ArrayLike, gd_n0: float, waviness: float = 2.0, n0: float = N0) -> np.ndarray:
    """ISO 8608 displacement PSD ``Gd(n) = Gd(n0) (n / n0)^-w``, paper eq. (12).

    Parameters
    ----------
    n : array_like
        Spatial frequency, > 0 [cycles/m].
    gd_n0 : float
        ``Gd(n0)``, the PSD at the reference frequency, e.g. ``ISO8608_CLASSES["B"]`` [m^3].
    waviness : float, default 2.0
        Exponent ``w`` (ISO 8608 and the paper: 2) [-].
    n0 : float, default 0.1
        Reference spatial frequency (ISO 8608, paper eq. (12)) [cycles/m].

    Returns
    -------
    numpy.ndarray
        One-sided displacement PSD at ``n`` [m^3]. The cut-offs of eq. (12) are not
        applied here; :func:`generate_profile` applies them.
    """
    frequency = np.asarray(n, dtype=float)
    if not np.all(frequency > 0.0):
        raise RoadProfileError(f"n={_summary(n)}: expected spatial frequencies > 0 [cycles/m]")
    gd_n0 = _number("gd_n0", gd_n0, 0.0, inclusive=False)
    waviness = _number("waviness", waviness)
    n0 = _number("n0", n0, 0.0, inclusive=False)
    return gd_n0 * (frequency / n0) ** -waviness  # eq. (12)


def angular_to_cycles(omega: ArrayLike) -> np.ndarray:
    """Angular spatial frequency ``Omega`` [rad/m] to spatial frequency ``n = Omega/(2 pi)``
    [cycles/m]."""
    return np.asarray(omega, dtype=float) / (2.0 * np.pi)


def cycles_to_angular(n: ArrayLike) -> np.ndarray:
    """Spatial frequency ``n`` [cycles/m] to angular spatial frequency ``Omega = 2 pi n``
    [rad/m]."""
    return 2.0 * np.pi * np.asarray(n, dtype=float)


def psd_cycles_to_angular(psd: ArrayLike) -> np.ndarray:
    """A PSD per cycle/m, ``G(n)`` [m^3], to the same PSD per rad/m, ``G(Omega)`` [m^3/rad].

    ``G(Omega) = G(n) / (2 pi)`` at ``Omega = 2 pi n`` (ISO 8608), so that both integrate
    to the same variance.
    """
    return np.asarray(psd, dtype=float) / (2.0 * np.pi)


def coherence(n: ArrayLike, distance: ArrayLike, rho_r: float = 4.0) -> np.ndarray:
    """Coherence of two parallel tracks, ``exp(-rho_r d n)`` (Bogsjö), paper eq. (10).

    It is the cross-spectral density of the two tracks divided by ``Gd(n)`` (a real,
    non-negative coherency); its square is the magnitude-squared coherence that
    ``scipy.signal.coherence`` estimates.

    Parameters
    ----------
    n : array_like
        Spatial frequency, >= 0 [cycles/m].
    distance : array_like
        Lateral distance between the tracks, >= 0 [m]; broadcast against ``n``.
    rho_r : float, default 4.0
        Decay parameter (the paper, after Bogsjö: 4) [-]. The paper gives it for its
        ``Omega``, read here in cycles/m like the PSD.

    Returns
    -------
    numpy.ndarray
        Coherence in [0, 1] [-].
    """
    frequency = np.asarray(n, dtype=float)
    separation = np.asarray(distance, dtype=float)
    if not np.all(frequency >= 0.0):
        raise RoadProfileError(f"n={_summary(n)}: expected spatial frequencies >= 0 [cycles/m]")
    if not np.all(separation >= 0.0):
        raise RoadProfileError(f"distance={_summary(distance)}: expected distances >= 0 [m]")
    rho_r = _number("rho_r", rho_r, 0.0)
    return np.exp(-rho_r * separation * frequency)  # eq. (10)


def _psd_integral(
    lower: np.ndarray, upper: np.ndarray, gd_n0: float, waviness: float, n0: float
) -> np.ndarray:
    """Integral of ``Gd(n)`` from ``lower`` to ``upper`` (both > 0) [m^2], in closed form.

    Written with ``log1p``/``expm1`` so that narrow intervals keep their relative precision.
    """
    log_ratio = np.log1p((upper - lower) / lower)
    scale = gd_n0 * n0 * (lower / n0) ** (1.0 - waviness)
    if waviness == 1.0:
        return scale * log_ratio
    return scale * np.expm1((1.0 - waviness) * log_ratio) / (1.0 - waviness)


@njit(cache=True)
def _evaluate_tracks(elevation, tracks, position, x_first, dx):
    """:meth:`RoadProfile.evaluate_tracks` on range-checked positions (nt, nc): the arithmetic of
    :meth:`RoadProfile.evaluate` (:meth:`RoadProfile._segments`), in its order."""
    nt, nc = position.shape
    n = elevation.shape[1]
    height, slope = np.empty((nt, nc)), np.empty((nt, nc))
    for k in range(nt):
        for c in range(nc):
            track = tracks[c]
            relative = min(max((position[k, c] - x_first) / dx, 0.0), n - 1.0)
            segment = min(int(np.floor(relative)), n - 2)
            rise = elevation[track, segment + 1] - elevation[track, segment]
            height[k, c] = elevation[track, segment] + rise * (relative - segment)
            slope[k, c] = rise / dx
    return height, slope


@dataclass(frozen=True, eq=False)
class RoadProfile:
    """One realisation of a multi-track road profile on a uniform grid.

    Parameters
    ----------
    x : numpy.ndarray
        Positions along the road, uniformly spaced, increasing, at least 2; may start at a
        negative ``x`` (the approach) [m].
    elevation : numpy.ndarray
        Elevation of each track at ``x``, shape (n_tracks, n_x), positive up [m].
    track_offset : numpy.ndarray
        Lateral offset of each track, shape (n_tracks,), positive to the left [m].
    attrs : dict
        Generation parameters: ``road_class`` (ISO 8608 class or ``"custom"``), ``gd_n0``
        [m^3], ``waviness`` [-], ``n0`` [cycles/m], ``band`` (n1, n2) [cycles/m],
        ``rho_r`` [-], ``n_tracks``, ``track_spacing`` [m], ``x_start`` [m], ``length``
        [m], ``dx`` [m], ``seed``, ``method``, ``frequency_spacing`` [cycles/m] and
        ``n_frequencies``. Empty for a profile that was not generated.

    Notes
    -----
    The arrays are stored as read-only copies.
    """

    x: np.ndarray
    elevation: np.ndarray
    track_offset: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=float)
        elevation = np.array(self.elevation, dtype=float)
        track_offset = np.array(self.track_offset, dtype=float)
        if x.ndim != 1 or x.size < 2:
            raise RoadProfileError(f"x of shape {x.shape}: expected a 1-D array of >= 2 points")
        steps = np.diff(x)
        if not (np.all(steps > 0.0) and np.allclose(steps, steps[0], rtol=1e-9, atol=0.0)):
            raise RoadProfileError(
                f"x with steps in [{float(steps.min())!r}, {float(steps.max())!r}] m: "
                "expected uniformly spaced, increasing positions"
            )
        if track_offset.ndim != 1 or track_offset.size < 1:
            raise RoadProfileError(
                f"track_offset of shape {track_offset.shape}: expected a 1-D array of >= 1 offset"
            )
        expected_shape = (track_offset.size, x.size)
        if elevation.shape != expected_shape:
            raise RoadProfileError(
                f"elevation of shape {elevation.shape}: expected (n_tracks, n_x) = {expected_shape}"
            )
        for array in (x, elevation, track_offset):
            array.setflags(write=False)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "elevation", elevation)
        object.__setattr__(self, "track_offset", track_offset)
        object.__setattr__(self, "attrs", dict(self.attrs))

    @property
    def dx(self) -> float:
        """Spacing of ``x`` [m]."""
        return float((self.x[-1] - self.x[0]) / (self.x.size - 1))

    @property
    def n_tracks(self) -> int:
        """Number of tracks."""
        return int(self.track_offset.size)

    def evaluate(self, track: int, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Elevation and slope of one track at positions ``x``, by linear interpolation.

        Parameters
        ----------
        track : int
            Track index, 0 to n_tracks - 1 (see :meth:`nearest_track`).
        x : array_like
            Positions within ``[x[0], x[-1]]`` (a round-off of 1e-6 dx beyond either end
            is accepted and clamped) [m].

        Returns
        -------
        elevation : numpy.ndarray
            Linearly interpolated elevation, shape of ``x`` [m].
        slope : numpy.ndarray
            ``d(elevation)/dx`` of the interpolating segment, shape of ``x`` [-], so that
            the slope integrates exactly to the elevation. At a grid point it is the slope
            of the segment that starts there (of the last segment at ``x[-1]``).

        Raises
        ------
        RoadProfileError
            If ``track`` is not a track index or any ``x`` is outside the profile.
        """
        track = _integer("track", track, 0, self.n_tracks - 1)
        segment, fraction = self._segments(x)
        heights = self.elevation[track]
        rise = heights[segment + 1] - heights[segment]
        return heights[segment] + rise * fraction, rise / self.dx

    def evaluate_tracks(self, tracks: ArrayLike, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`evaluate` of many contacts at once: column ``c`` of ``x`` (nt, nc) on track
        ``tracks[c]``, bit for bit what :meth:`evaluate` gives it, in one compiled pass (a run's
        road is read at every step of every contact)."""
        position = np.ascontiguousarray(x, dtype=float)
        tracks = np.asarray(tracks, dtype=np.int64)
        for track in dict.fromkeys(tracks.tolist()):
            _integer("track", track, 0, self.n_tracks - 1)
        self._check_range(position)
        return _evaluate_tracks(self.elevation, tracks, position, float(self.x[0]), self.dx)

    def _check_range(self, position: np.ndarray) -> None:
        x_first, dx = self.x[0], self.dx
        tolerance = 1e-6 * dx
        outside = ~((position >= x_first - tolerance) & (position <= self.x[-1] + tolerance))
        if np.any(outside):
            raise RoadProfileError(
                f"x={position[outside].ravel()[:5].tolist()} (first of "
                f"{np.count_nonzero(outside)} outside): expected positions in the profile's range "
                f"[{float(x_first)!r}, {float(self.x[-1])!r}] m"
            )

    def _segments(self, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Grid segment of each position and the position's fraction along it (range checked)."""
        position = np.asarray(x, dtype=float)
        x_first, dx = self.x[0], self.dx
        self._check_range(position)
        relative = np.clip((position - x_first) / dx, 0.0, self.x.size - 1)
        segment = np.minimum(np.floor(relative).astype(np.intp), self.x.size - 2)
        return segment, relative - segment

    def evaluate_averaged(self, track: int, x: ArrayLike, length: float) -> tuple[np.ndarray, np.ndarray]:
        """Elevation and slope seen by a tyre of contact length ``length`` centred at ``x``.

        The moving average of the interpolated profile over ``[x - a/2, x + a/2]``, integrated
        exactly, and its x-derivative ``(z(x + a/2) - z(x - a/2)) / a``: a harmonic of
        wavelength ``lambda`` is attenuated by ``sin(pi a / lambda) / (pi a / lambda)``.
        ``length`` 0 is :meth:`evaluate`, bit for bit.

        Parameters
        ----------
        track : int
            Track index.
        x : array_like
            Positions of the contact centres; ``x +- length / 2`` must lie in the profile [m].
        length : float
            Contact (footprint) length ``a`` [m].
        """
        if length == 0.0:
            return self.evaluate(track, x)
        track = _integer("track", track, 0, self.n_tracks - 1)
        heights = self.elevation[track]
        running = np.concatenate([[0.0], np.cumsum(0.5 * (heights[1:] + heights[:-1]) * self.dx)])
        position = np.asarray(x, dtype=float)
        ahead, ahead_height = self._integral(heights, running, position + length / 2)
        behind, behind_height = self._integral(heights, running, position - length / 2)
        return (ahead - behind) / length, (ahead_height - behind_height) / length

    def _integral(
        self, heights: np.ndarray, running: np.ndarray, x: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``int_{x[0]}^{x} z ds`` of the interpolated profile ``heights`` (``running``: its
        integral at the grid points), and ``z(x)``, its derivative."""
        segment, fraction = self._segments(x)
        rise = heights[segment + 1] - heights[segment]
        into = fraction * self.dx
        integral = running[segment] + heights[segment] * into + 0.5 * rise / self.dx * into**2
        return integral, heights[segment] + rise * fraction

    def nearest_track(self, offset: float) -> int:
        """Index of the track whose lateral offset is nearest to ``offset`` [m] (left
        positive); ties go to the lower index."""
        return int(np.argmin(np.abs(self.track_offset - float(offset))))

    def to_dataset(self) -> xr.Dataset:
        """The profile as a CF dataset.

        Returns
        -------
        xarray.Dataset
            Dimensions ``track`` and ``x``; variable ``elevation`` (track, x) [m];
            coordinates ``x`` [m], ``track`` (index) and ``track_offset`` (track) [m];
            global CF attributes (:func:`vbi.io.standard_attributes`), every generation
            parameter of ``attrs`` and ``parameter_units`` (JSON: parameter -> units). Names,
            dimensions and attributes are those of :data:`vbi.io.PROFILE_VARIABLES` and
            :data:`vbi.io.PROFILE_PARAMETERS`.
        """
        attributes = {
            "title": "vbi road profile",
            **self.attrs,
            "parameter_units": {
                key: PROFILE_PARAMETERS[key].units
                for key in self.attrs
                if key in PROFILE_PARAMETERS and PROFILE_PARAMETERS[key].units
            },
        }
        values = {
            "elevation": self.elevation,
            "x": self.x,
            "track": np.arange(self.n_tracks),
            "track_offset": self.track_offset,
        }
        variables = {
            name: xr.Variable(PROFILE_VARIABLES[name].dims, array, PROFILE_VARIABLES[name].attrs)
            for name, array in values.items()
        }
        elevation = variables.pop("elevation")
        return xr.Dataset({"elevation": elevation}, coords=variables, attrs=standard_attributes(attributes))

    @classmethod
    def from_dataset(cls, ds: xr.Dataset) -> RoadProfile:
        """The profile stored in a dataset written by :meth:`to_dataset`.

        Parameters
        ----------
        ds : xarray.Dataset
            With ``elevation`` on (track, x) [m] and the coordinate ``track_offset`` [m].

        Returns
        -------
        RoadProfile
            With the generation parameters found in the global attributes.
        """
        attrs: dict[str, Any] = {}
        for key in PROFILE_PARAMETERS:
            if key not in ds.attrs:
                continue
            value = ds.attrs[key]
            if key == "band":
                attrs[key] = tuple(float(bound) for bound in np.atleast_1d(value))
            elif isinstance(value, np.generic):
                attrs[key] = value.item()
            else:
                attrs[key] = value
        return cls(
            x=ds["x"].values,
            elevation=ds["elevation"].transpose("track", "x").values,
            track_offset=ds["track_offset"].values,
            attrs=attrs,
        )


def write_profile(profile: RoadProfile, path: str | os.PathLike[str]) -> Path:
    """Write ``profile`` to a NetCDF file atomically (:func:`vbi.io.write_dataset`).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return write_dataset(profile.to_dataset(), path)


def read_profile(path: str | os.PathLike[str]) -> RoadProfile:
    """Read a profile written by :func:`write_profile` (the file is closed on return)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return RoadProfile.from_dataset(ds.load())


def _track_offsets(n_tracks: int, track_spacing: float) -> np.ndarray:
    """Lateral offsets of ``n_tracks`` tracks ``track_spacing`` apart, centred on 0, from the
    left (positive) to the right [m]."""
    return track_spacing * ((n_tracks - 1) / 2.0 - np.arange(n_tracks))


def _fft_size(n_x: int, dx: float, lower_cutoff: float) -> int:
    """The FFT length: the power of two >= ``n_x`` samples whose period holds at least
    ``_PERIOD_WAVELENGTHS`` wavelengths of the lower cut-off."""
    needed = max(n_x, math.ceil(_PERIOD_WAVELENGTHS / (lower_cutoff * dx)))
    return 1 << (needed - 1).bit_length()


def _coherence_factor(neighbour_coherence: np.ndarray, n_tracks: int) -> np.ndarray:
    """Cholesky factor ``H[j, l, k]`` of the coherence matrix of equally spaced tracks, eq. (11c).

    With ``gamma_k`` the coherence of neighbouring tracks at ``n_k``, eq. (10) gives the
    coherence ``gamma_k^|j - i|`` between tracks j and i; its lower-triangular factor is, in
    closed form, ``H[j, 0] = gamma^j`` and ``H[j, l] = gamma^(j - l) sqrt(1 - gamma^2)`` for
    ``1 <= l <= j`` (the paper's ``R``). It stays a valid factor at ``gamma = 1`` (coincident
    tracks), where the matrix is singular and a numerical Cholesky factorisation would fail,
    so no eigen-decomposition fallback is needed.
    """
    complement = np.sqrt(np.clip(1.0 - neighbour_coherence**2, 0.0, None))
    factor = np.zeros((n_tracks, n_tracks, neighbour_coherence.size))
    for j in range(n_tracks):
        factor[j, 0] = neighbour_coherence**j
        for source in range(1, j + 1):
            factor[j, source] = neighbour_coherence ** (j - source) * complement
    return factor


def generate_profile(
    *,
    gd_n0: float | None = None,
    road_class: str | None = None,
    seed: int,
    x_start: float = 0.0,
    length: float,
    dx: float = DEFAULTS["dx"],
    waviness: float = DEFAULTS["waviness"],
    band: tuple[float, float] = tuple(DEFAULTS["band"]),
    n_tracks: int = 2,
    track_spacing: float = DEFAULTS["track_spacing"],
    rho_r: float = DEFAULTS["coherence"],
    method: str = "fft",
) -> RoadProfile:
    """A random multi-track road profile with the ISO 8608 PSD and Bogsjö's coherence.

    Multivariate spectral representation, paper eq. (11) [3]_ [4]_: track ``j`` is

    ``r_j(x) = sum_l sum_k H_jl(n_k) sqrt(2 dn Gd_k) cos(2 pi n_k x + phi_lk)``

    where ``H(n_k)`` is the Cholesky factor of the coherence matrix
    ``exp(-rho_r |y_j - y_l| n_k)`` of eq. (10), for equally spaced tracks in the closed form
    of eq. (11c) (valid also when the matrix is singular, e.g. coincident tracks), and the
    phases ``phi_lk`` are independent and uniform in [0, 2 pi). Each track then has the
    one-sided PSD ``Gd(n)`` of eq. (12) inside ``band`` and zero outside, with variance
    ``integral of Gd over band``, and two tracks have the cross-spectral density
    ``Gd(n) exp(-rho_r d n)``.

    Parameters
    ----------
    gd_n0 : float, optional
        ``Gd(n0)`` for a custom road [m^3]. Give exactly one of ``gd_n0`` and
        ``road_class``.
    road_class : str, optional
        ISO 8608 class ``"A"`` to ``"H"`` (:data:`ISO8608_CLASSES`; the paper uses A, B, C).
    seed : int
        Seed of ``numpy.random.PCG64``, 0 <= seed < 2**63 (stored in the NetCDF file).
    x_start : float, default 0.0
        First position of the profile; negative to include an approach [m].
    length : float
        Length covered, > 0: the profile has ``ceil(length/dx) + 1`` points from
        ``x_start`` (so it reaches ``x_start + length`` exactly when ``length`` is a
        multiple of ``dx``) [m].
    dx : float, default: the case schema's (:func:`vbi.case.road_defaults`)
        Sample spacing, <= 1/(2 n2) (Nyquist) (assumed, fine enough for the 0.01 s
        vehicle steps) [m].
    waviness : float, default: the case schema's
        PSD exponent ``w`` (ISO 8608 and paper eq. (12)) [-].
    band : tuple of float, default: the case schema's
        Cut-off frequencies ``(n1, n2)`` of eq. (12) (assumed, the paper gives none, see
        docs/assumed-values.md) [cycles/m].
    n_tracks : int, default 2
        Number of parallel tracks, >= 1.
    track_spacing : float, default: the case schema's
        Lateral distance between neighbouring tracks (the paper's vehicle: wheel paths
        1.8 m apart) [m]. The offsets are centred on 0, track 0 on the left (positive).
    rho_r : float, default 4.0
        Coherence decay parameter of eq. (10) (paper section 2.2, after Bogsjö) [-].
    method : {"fft", "sum"}, default "fft"
        ``"fft"`` evaluates the sum on the grid with one inverse real FFT per track;
        ``"sum"`` evaluates the cosine sum directly (slow, for checking), with the same
        frequencies and phases: both agree to round-off.

    Returns
    -------
    RoadProfile
        With ``attrs`` holding every generation parameter.

    Raises
    ------
    RoadProfileError
        For any invalid parameter; the message names it, its value and what was expected.

    Notes
    -----
    Frequencies: ``n_k = k dn`` with ``dn = 1/(N dx)``, ``N`` the smallest power of two
    that holds the profile and five wavelengths of ``n1`` (so ``dn <= n1/5``); all ``k``
    whose cell ``[n_k - dn/2, n_k + dn/2]`` overlaps the band. Departing from eq. (11a),
    ``Gd_k`` is the mean of ``Gd`` over the part of that cell inside the band rather than
    ``Gd(n_k)``: the variance is then exactly the integral of ``Gd`` over the band, and the
    cut-offs need not fall on the grid. All tracks share the grid (eq. (11b) shifts it per
    track, for ergodicity of each realisation's cross-correlation [4]_; the ensemble
    statistics are the same, and one grid is what lets one FFT evaluate the sum).

    Randomness: one call ``Generator(PCG64(seed)).uniform(0, 2 pi, size=(n_tracks,
    n_frequencies))`` draws ``phi[l, k]`` (row l the independent source of eq. (11a),
    column k ascending frequency). Phases refer to ``x = 0``: the realisation is a function
    of absolute position, so profiles with the same seed and frequency grid but different
    ``x_start`` agree where they overlap; it is periodic with period ``N dx`` and not
    forced to any value anywhere (no step at ``x = 0``). A shorter profile with the same
    seed is not in general a prefix of a longer one (the grid depends on ``N``).
    """
    if (gd_n0 is None) == (road_class is None):
        raise RoadProfileError(f"gd_n0={gd_n0!r}, road_class={road_class!r}: expected exactly one of them")
    if road_class is not None:
        class_name = str(road_class).upper()
        if class_name not in ISO8608_CLASSES:
            raise RoadProfileError(
                f"road_class={road_class!r}: expected an ISO 8608 class, one of {', '.join(ISO8608_CLASSES)}"
            )
        gd_n0 = ISO8608_CLASSES[class_name]
    else:
        class_name = "custom"
    gd_n0 = _number("gd_n0", gd_n0, 0.0, inclusive=False)
    seed = _integer("seed", seed, 0, 2**63 - 1)
    x_start = _number("x_start", x_start)
    length = _number("length", length, 0.0, inclusive=False)
    dx = _number("dx", dx, 0.0, inclusive=False)
    waviness = _number("waviness", waviness)
    lower_cutoff, upper_cutoff = _band(band)
    if dx > (1.0 + 1e-12) / (2.0 * upper_cutoff):
        raise RoadProfileError(
            f"dx={dx!r} m is too coarse for the upper cut-off n2={upper_cutoff!r} cycles/m: "
            f"expected dx <= 1/(2 n2) = {1.0 / (2.0 * upper_cutoff)!r} m (Nyquist)"
        )
    n_tracks = _integer("n_tracks", n_tracks, 1)
    track_spacing = _number("track_spacing", track_spacing, 0.0)
    rho_r = _number("rho_r", rho_r, 0.0)
    if method not in _METHODS:
        raise RoadProfileError(f"method={method!r}: expected one of {', '.join(_METHODS)}")

    n_x = math.ceil(length / dx - 1e-9) + 1
    n_fft = _fft_size(n_x, dx, lower_cutoff)
    frequency_spacing = 1.0 / (n_fft * dx)
    index = np.arange(
        math.floor(lower_cutoff / frequency_spacing + 0.5),
        math.floor(upper_cutoff / frequency_spacing + 0.5) + 1,
    )
    cell_lower = np.maximum((index - 0.5) * frequency_spacing, lower_cutoff)
    cell_upper = np.minimum((index + 0.5) * frequency_spacing, upper_cutoff)
    keep = cell_upper > cell_lower
    index, cell_lower, cell_upper = index[keep], cell_lower[keep], cell_upper[keep]
    frequency = index * frequency_spacing
    cell_psd = (  # eq. (12), averaged over each frequency cell
        _psd_integral(cell_lower, cell_upper, gd_n0, waviness, N0) / frequency_spacing
    )

    generator = np.random.Generator(np.random.PCG64(seed))
    phases = generator.uniform(0.0, 2.0 * np.pi, size=(n_tracks, index.size))
    track_offset = _track_offsets(n_tracks, track_spacing)
    factor = _coherence_factor(coherence(frequency, track_spacing, rho_r), n_tracks)
    weight = np.sqrt(2.0 * cell_psd * frequency_spacing)  # eq. (11a): sqrt(2 G dOmega)
    unit_phasor = np.exp(1j * phases)
    # amplitude[j, k] = c_jk: track j is sum_k Re(c_jk exp(2i pi n_k x)), eq. (11a)
    amplitude = weight * sum(factor[:, source] * unit_phasor[source] for source in range(n_tracks))

    x = x_start + dx * np.arange(n_x)
    if method == "fft":
        # Sample i of the grid is x_start + i dx: 2 pi n_k x = 2 pi k i / N + 2 pi n_k x_start.
        # With norm="forward" the inverse FFT is sum_k X_k exp(2i pi k i / N) over the full
        # (Hermitian) spectrum, so X_k = c_k / 2 below Nyquist; the Nyquist bin appears once
        # and only its real part counts, as cos(pi i + phi) = cos(phi) (-1)^i on the grid.
        spectrum = np.zeros((n_tracks, n_fft // 2 + 1), dtype=complex)
        half = np.where(index < n_fft // 2, 0.5, 1.0)
        spectrum[:, index] = half * amplitude * np.exp(2j * np.pi * frequency * x_start)
        elevation = np.fft.irfft(spectrum, n=n_fft, axis=-1, norm="forward")[:, :n_x]
    else:
        elevation = np.empty((n_tracks, n_x))
        block = max(1, _SUM_BLOCK // index.size)
        for start in range(0, n_x, block):
            angle = 2.0 * np.pi * np.multiply.outer(x[start : start + block], frequency)
            elevation[:, start : start + block] = (  # eq. (11a)
                amplitude.real @ np.cos(angle).T - amplitude.imag @ np.sin(angle).T
            )

    attrs = {
        "road_class": class_name,
        "gd_n0": gd_n0,
        "waviness": waviness,
        "n0": N0,
        "band": (lower_cutoff, upper_cutoff),
        "rho_r": rho_r,
        "n_tracks": n_tracks,
        "track_spacing": track_spacing,
        "x_start": x_start,
        "length": length,
        "dx": dx,
        "seed": seed,
        "method": method,
        "frequency_spacing": frequency_spacing,
        "n_frequencies": int(index.size),
    }
    return RoadProfile(x=x, elevation=elevation, track_offset=track_offset, attrs=attrs)


def profile_from_settings(settings: dict, *, x_start: float, length: float, n_tracks: int) -> RoadProfile:
    """:func:`generate_profile` from a case's ``road`` section vocabulary.

    ``settings`` may hold ``class``, ``gd_n0`` (overrides the class), ``seed``, ``waviness``,
    ``band``, ``coherence`` (``rho_r``), ``track_spacing`` and ``dx``; missing keys take the
    defaults of :func:`generate_profile` (class A). Used by cases, the workflow's shared
    realisations and ``vbi roughness``, so the three name the parameters alike.
    """
    gd_n0 = settings.get("gd_n0")
    return generate_profile(
        road_class=None if gd_n0 is not None else settings.get("class", DEFAULTS["class"]),
        gd_n0=gd_n0,
        seed=settings["seed"],
        x_start=x_start,
        length=length,
        dx=settings.get("dx", DEFAULTS["dx"]),
        waviness=settings.get("waviness", DEFAULTS["waviness"]),
        band=tuple(settings.get("band", DEFAULTS["band"])),
        n_tracks=n_tracks,
        track_spacing=settings.get("track_spacing", DEFAULTS["track_spacing"]),
        rho_r=settings.get("coherence", DEFAULTS["coherence"]),
    )
