"""The finite-element solver on a continuous two-span deck against analytical modal superposition.

A second, independent method: the deck (two equal spans ``L``, pinned-roller-roller,
Euler-Bernoulli, undamped) is expanded in its own analytical modes, and the modal
equations are integrated with :func:`scipy.integrate.solve_ivp`. Nothing of vbi's bridge
matrices or solver is used; only the case conventions (z up, sagging moments positive,
front axle at ``x = 0`` at ``t = 0``, a sprung mass starting in static equilibrium) are
shared.

Modes of two equal simply supported spans (``x`` from the first support, ``0 <= x <= 2L``):

* antisymmetric: ``sin(n pi x / L)`` in each span, opposite signs about the middle support
  (the single-span frequencies);
* symmetric: ``sin(lambda x) - (sin(lambda L) / sinh(lambda L)) sinh(lambda x)`` in span 1,
  mirrored about ``x = L``, with ``tan(lambda L) = tanh(lambda L)`` (zero slope over the
  middle support; first root ``lambda L = 3.9266``).

Both kinds have ``omega = lambda^2 sqrt(EI / m)``. The modal masses are integrated
numerically. With ``w = sum q_n phi_n`` (z up) and a downward load ``F`` at ``x_F(t)``,

    ``q_n'' + omega_n^2 q_n = -F(t) phi_n(x_F(t)) / M_n``,

and the sagging moment is ``M = +EI w''`` (z up: a sagging deck is concave up).

The terms of the plain modal series of ``M`` fall only like ``1 / n^2``, so at the load
point (where the moment has a kink) it converges like ``1 / n``: 16 modes miss the peak
midspan moment by about 5 %. The moments are therefore recovered by the mode-acceleration
method: the exact static moment of the continuous beam (three-moment equation) plus the
modal series of the dynamic part ``q_n - q_n,static``, whose terms fall at least like
``1 / n^3``. The terms of the displacement series fall like ``1 / n^4``; it is used as it is.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import vbi
from vbi.vehicle import GRAVITY  # the convention of the sprung mass's static load m g

SPAN = 20.0  # [m], each of the two spans
ELASTIC_MODULUS = 2.87e9  # [Pa]
SECOND_MOMENT = 2.90  # [m^4]
MASS_PER_LENGTH = 2303.0  # [kg/m]
BENDING_STIFFNESS = ELASTIC_MODULUS * SECOND_MOMENT  # [N m^2]
SPEED = 25.0  # [m/s]: speed parameter v pi / (omega_1 L) = 0.08, about 5 % dynamic amplification
AXLE_LOAD = 100e3  # [N]
SPRUNG = {"mass": 20e3, "stiffness": 7.1e6, "damping": 5e4}  # 3.0 Hz, 6.6 % damped, 43 % of a span's mass
N_MODES = 16  # 8 antisymmetric + 8 symmetric, up to 508 Hz
SECTIONS = {"span1_mid": 0.5 * SPAN, "support2": SPAN, "span2_mid": 1.5 * SPAN}

# Tolerances of the peaks (the issue's): displacement 1 %, bending moment 3 %. Measured at
# dt = 0.001 s and 40 elements per span, vbi is within 0.15 % and 0.5 % (the remainder is
# Newmark period elongation, shrinking with dt); the modal reference is converged to about
# 0.05 % (displacement) and 0.1 % (moment, mode-acceleration) at 16 modes.
DISPLACEMENT_RTOL = 0.01
MOMENT_RTOL = 0.03


@dataclass(frozen=True)
class TwoSpanModes:
    """Analytical bending modes of two equal simply supported spans.

    Attributes
    ----------
    span : float
        Length ``L`` of each span [m].
    parity : ndarray, shape (n_modes,)
        +1 for a symmetric mode, -1 for an antisymmetric one (about ``x = L``).
    wavenumber : ndarray, shape (n_modes,)
        ``lambda_n`` [1/m].
    omega : ndarray, shape (n_modes,)
        Circular frequencies ``lambda_n^2 sqrt(EI / m)`` [rad/s].
    modal_mass : ndarray, shape (n_modes,)
        ``M_n = integral of m phi_n^2 over the deck`` [kg], for the shapes of
        :meth:`shapes` (sine coefficient 1).
    """

    span: float
    parity: np.ndarray
    wavenumber: np.ndarray
    omega: np.ndarray
    modal_mass: np.ndarray

    def shapes(self, x, derivative: int = 0) -> np.ndarray:
        """Mode shapes or their ``x``-derivatives at positions ``x``.

        Parameters
        ----------
        x : array_like, shape (n_x,)
            Positions from the first support [m]; zero off the deck.
        derivative : {0, 1, 2}
            ``phi``, ``phi'`` [1/m] or ``phi''`` [1/m^2].

        Returns
        -------
        ndarray, shape (n_modes, n_x)
        """
        length = self.span
        x = np.atleast_1d(np.asarray(x, dtype=float))[None, :]
        lam = self.wavenumber[:, None]
        parity = self.parity[:, None]
        ratio = np.where(parity > 0, np.sin(lam * length) / np.sinh(lam * length), 0.0)
        s = np.where(x <= length, x, 2.0 * length - x)  # span 2 is span 1 mirrored
        if derivative == 0:
            span1 = np.sin(lam * s) - ratio * np.sinh(lam * s)
        elif derivative == 1:
            span1 = lam * (np.cos(lam * s) - ratio * np.cosh(lam * s))
        elif derivative == 2:
            span1 = -(lam**2) * (np.sin(lam * s) + ratio * np.sinh(lam * s))
        else:
            raise ValueError(f"derivative: got {derivative}, expected 0, 1 or 2")
        # phi(x) = p phi_1(2L - x) on span 2, so each x-derivative flips the sign once more
        sign = np.where(x <= length, 1.0, parity * (-1.0) ** derivative)
        return np.where((x >= 0.0) & (x <= 2.0 * length), sign * span1, 0.0)


def two_span_modes(n_modes: int, span: float = SPAN, grid_points: int = 20001) -> TwoSpanModes:
    """The first ``n_modes`` analytical modes of the two-span deck, in order of frequency.

    Parameters
    ----------
    n_modes : int
        Number of modes.
    span : float
        Length of each span [m].
    grid_points : int
        Points of the trapezoidal rule for the modal masses.
    """
    families = n_modes // 2 + 1
    parity, wavenumber = [], []
    for k in range(1, families + 1):
        parity.append(-1.0)
        wavenumber.append(k * np.pi / span)
        # tan z = tanh z has one root in each (k pi, k pi + pi/2), at k pi + pi/4 - (tiny)
        root = brentq(lambda z: np.tan(z) - np.tanh(z), k * np.pi + 0.1, k * np.pi + 0.5 * np.pi - 0.1)
        parity.append(1.0)
        wavenumber.append(root / span)
    order = np.argsort(wavenumber)[:n_modes]
    lam = np.asarray(wavenumber)[order]
    omega = lam**2 * np.sqrt(BENDING_STIFFNESS / MASS_PER_LENGTH)
    unnormalised = TwoSpanModes(span, np.asarray(parity)[order], lam, omega, modal_mass=np.ones(n_modes))
    x = np.linspace(0.0, 2.0 * span, grid_points)
    mass = MASS_PER_LENGTH * np.trapezoid(unnormalised.shapes(x) ** 2, x, axis=1)
    return dataclasses.replace(unnormalised, modal_mass=mass)


def static_moment(x, load_x, load, span: float = SPAN) -> np.ndarray:
    """Exact static sagging moment of the two equal spans under a downward point load.

    Three-moment equation: a load ``P`` at ``a`` in span 1 gives the support moment
    ``M_B = -P a (L^2 - a^2) / (4 L^2)``; a load in span 2 is its mirror image.

    Parameters
    ----------
    x, load_x, load : array_like, broadcastable
        Section position [m], load position [m] (no moment off the deck) and load [N].

    Returns
    -------
    ndarray
        Bending moment, sagging positive [N m].
    """
    x, load_x, load = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, load_x, load)))
    mirrored = load_x > span
    a = np.where(mirrored, 2.0 * span - load_x, load_x)
    xs = np.where(mirrored, 2.0 * span - x, x)
    support = -load * a * (span**2 - a**2) / (4.0 * span**2)
    reaction = load * (span - a) / span + support / span  # at x = 0
    loaded_span = reaction * xs - load * np.maximum(xs - a, 0.0)
    other_span = support * (2.0 * span - xs) / span
    on_deck = (a >= 0.0) & (a <= span)
    return np.where(on_deck, np.where(xs <= span, loaded_span, other_span), 0.0)


def modal_response(modes: TwoSpanModes, times: np.ndarray, sprung: dict | None = None) -> dict:
    """Modal-superposition response of the deck to a load entering at ``x = 0`` at ``t = 0``.

    Parameters
    ----------
    modes : TwoSpanModes
    times : ndarray, shape (nt,)
        Output times from 0 [s]; the load runs at :data:`SPEED`.
    sprung : dict, optional
        ``mass`` [kg], ``stiffness`` [N/m] and ``damping`` [N s/m] of a sprung mass on a
        smooth road, its DOF ``z`` (up, from static equilibrium) coupled to the modal
        coordinates through the contact load ``N = m g + k (w_c - z) + c (dw_c/dt - z')``,
        with ``dw_c/dt = w_t + V w_x`` at the moving contact. Default: a constant
        :data:`AXLE_LOAD`.

    Returns
    -------
    dict of ndarray
        ``displacement`` and ``moment`` at :data:`SECTIONS` (nt, 3) [m, N m],
        ``static_displacement`` (nt, 3) [m] of the same load at rest, and
        ``contact_force`` (nt,) [N].
    """
    n = modes.omega.size
    omega2, modal_mass = modes.omega**2, modes.modal_mass

    def contact_load(y, phi, slope):
        """Load on the deck and spring-damper force on the body [N] (None for a force) from ``y``."""
        if sprung is None:
            return np.full(np.shape(phi)[1:], AXLE_LOAD), None
        q, dq, z, dz = y[:n], y[n : 2 * n], y[2 * n], y[2 * n + 1]
        deck = np.einsum("n...,n...->...", phi, q)  # w at the contact
        rate = np.einsum("n...,n...->...", phi, dq) + SPEED * np.einsum("n...,n...->...", slope, q)
        spring = sprung["stiffness"] * (deck - z) + sprung["damping"] * (rate - dz)
        return sprung["mass"] * GRAVITY + spring, spring

    def rhs(t, y):
        x = SPEED * t
        phi = modes.shapes(x)[:, 0]
        load, spring = contact_load(y, phi, modes.shapes(x, 1)[:, 0])
        body = [] if sprung is None else [y[2 * n + 1], spring / sprung["mass"]]
        return np.concatenate([y[n : 2 * n], -omega2 * y[:n] - load * phi / modal_mass, body])

    solution = solve_ivp(
        rhs,
        (0.0, times[-1]),
        np.zeros(2 * n + (0 if sprung is None else 2)),  # deck at rest, body in static equilibrium
        method="DOP853",
        t_eval=times,
        rtol=1e-9,
        atol=1e-10,  # [m, m/s]: q peaks at ~3e-3 m; peaks change by < 1e-6 from atol = 1e-13
        max_step=0.25 * 2.0 * np.pi / modes.omega.max(),
    )
    assert solution.success, solution.message
    x_load = SPEED * times
    phi_load = modes.shapes(x_load)
    load, _ = contact_load(solution.y, phi_load, modes.shapes(x_load, 1))
    x_out = np.array(list(SECTIONS.values()))
    q = solution.y[:n]
    q_static = -load * phi_load / (modal_mass * omega2)[:, None]
    dynamic_moment = BENDING_STIFFNESS * modes.shapes(x_out, 2).T @ (q - q_static)
    return {
        "displacement": (modes.shapes(x_out).T @ q).T,
        "static_displacement": (modes.shapes(x_out).T @ q_static).T,
        "moment": static_moment(x_out[None, :], x_load[:, None], load[:, None]) + dynamic_moment.T,
        "contact_force": load,
    }


def signed_peak(history: np.ndarray) -> np.ndarray:
    """The value of largest magnitude of each column, with its sign.

    Comparing signed peaks (not ``max |.|``) makes a flipped sign convention fail.
    """
    history = np.asarray(history)
    index = np.argmax(np.abs(history), axis=0)
    return np.take_along_axis(history, index[None, ...], axis=0)[0]


def two_span_case(vehicle: dict) -> dict:
    """The vbi case of the deck with ``vehicle`` at :data:`SPEED` up to the front axle's exit."""
    return {
        "bridge": {
            "spans": [SPAN, SPAN],
            "elastic_modulus": ELASTIC_MODULUS,
            "second_moment_of_area": SECOND_MOMENT,
            "mass_per_length": MASS_PER_LENGTH,
            "area": 0.9212,
            "damping_ratio": 0.0,
            "elements": 40,
            "supports": ["pinned", "roller", "roller"],
        },
        "vehicle": vehicle,
        "motion": {"speed": SPEED, "acceleration": 0.0, "end_position": 1.0},
        "solver": {"time_step": 0.001},
        "tyres": {"longitudinal_forces": "off"},
    }


def vbi_sections(ds) -> list[int]:
    """Indices of :data:`SECTIONS` in ``ds``'s section dimension (checking their positions)."""
    labels = list(ds.section_label.values)
    index = [labels.index(label) for label in SECTIONS]
    assert_allclose(ds.section_x.values[index], list(SECTIONS.values()), atol=1e-9)
    return index


@pytest.fixture(scope="module")
def modes():
    """The reference modes."""
    return two_span_modes(N_MODES)


def assert_peaks_match(ds, reference: dict) -> None:
    """Signed peaks of vbi's section displacements and moments against the modal reference."""
    index = vbi_sections(ds)
    displacement = ds.section_displacement.values[:, index]
    moment = ds.bending_moment.values[:, index]
    span_mids = [0, 2]  # the support's displacement is zero in both
    # 1 %: the tolerance for displacement peaks (both methods converge to < 0.15 %)
    assert_allclose(
        signed_peak(displacement[:, span_mids]),
        signed_peak(reference["displacement"][:, span_mids]),
        rtol=DISPLACEMENT_RTOL,
    )
    assert_allclose(
        signed_peak(ds.midspan_displacement.values),
        signed_peak(reference["displacement"][:, 0]),
        rtol=DISPLACEMENT_RTOL,
    )
    # 3 %: the tolerance for moment peaks, looser than for displacement because the
    # modal moment converges more slowly in the number of modes (measured within 0.5 %)
    assert_allclose(signed_peak(moment), signed_peak(reference["moment"]), rtol=MOMENT_RTOL)
    # the run must be dynamic enough that a static solution would fail the 1 % above
    amplification = signed_peak(reference["displacement"][:, span_mids]) / signed_peak(
        reference["static_displacement"][:, span_mids]
    )
    assert np.all(np.abs(amplification - 1.0) > 2.0 * DISPLACEMENT_RTOL), amplification


def test_reference_modes_are_mass_orthogonal_and_reproduce_the_static_moment():
    """Self-check of the reference: orthogonal modes whose static series gives the three-moment result."""
    many = two_span_modes(120)
    x = np.linspace(0.0, 2.0 * SPAN, 20001)
    first = two_span_modes(N_MODES)
    shapes = first.shapes(x)
    gram = MASS_PER_LENGTH * np.trapezoid(shapes[:, None, :] * shapes[None, :, :], x, axis=2)
    normalised = gram / np.sqrt(np.outer(np.diag(gram), np.diag(gram)))
    assert_allclose(normalised, np.eye(N_MODES), atol=1e-6)
    assert_allclose(first.omega[:2] / first.omega[0], [1.0, (3.926602 / np.pi) ** 2], rtol=1e-6)
    # static unit load at a in span 1, moments at sections away from the load (fast convergence)
    load_x = np.array([3.0, 7.5, 14.0, 33.0])
    sections = np.array([10.0, 20.0, 30.0])
    stiffness = many.modal_mass * many.omega**2
    series = BENDING_STIFFNESS * (many.shapes(sections, 2).T * (-1.0 / stiffness)) @ many.shapes(load_x)
    exact = static_moment(sections[:, None], load_x[None, :], 1.0)
    assert_allclose(series, exact, rtol=5e-3, atol=5e-3 * np.abs(exact).max())


def test_two_span_moving_force_matches_modal_superposition(modes):
    """A 100 kN force at 25 m/s: vbi's midspan deflections and moments equal the modal solution's."""
    ds = vbi.simulate(two_span_case({"model": "moving_force", "axle_loads": [AXLE_LOAD]}))
    reference = modal_response(modes, ds.time.values)
    assert_peaks_match(ds, reference)


def test_two_span_sprung_mass_matches_modal_superposition(modes):
    """A damped sprung mass at 25 m/s: vbi's deck and contact load equal the coupled modal solution's."""
    ds = vbi.simulate(two_span_case({"model": "sprung_mass", **SPRUNG}))
    reference = modal_response(modes, ds.time.values, SPRUNG)
    assert_peaks_match(ds, reference)
    static_load = SPRUNG["mass"] * GRAVITY
    # 1 %: the dynamic part of the contact load follows the deck displacement under the
    # wheel, so it has the displacement tolerance (measured within 0.3 %)
    assert_allclose(
        signed_peak(ds.contact_force.values[:, 0] - static_load),
        signed_peak(reference["contact_force"] - static_load),
        rtol=DISPLACEMENT_RTOL,
    )
