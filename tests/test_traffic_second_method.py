"""The planar trucks (``half_car``, ``truck``, ``tractor_semitrailer``) against an independent modal solution.

Each truck crosses a single simply supported span at constant speed on a smooth road, with
the linear tyre and no longitudinal tyre forces, so only the vertical model is compared.
The second method, written here from the physical description of docs/conventions.md and
sharing nothing with vbi but the conventions (z up, pitch nose-down positive: a point a
distance ``s`` behind a body's centre of mass moves by ``z + s theta``; the front axle at
``x = 0`` at ``t = 0``; ``g`` = :data:`GRAVITY`):

* the vehicle in absolute coordinates measured from its unloaded springs, gravity included:
  rigid bodies ``(z_b, theta_b)`` with ``m_b z_b'' = sum_j Fs_j - m_b g`` and
  ``I_b theta_b'' = sum_j s_j Fs_j`` over the axles ``j`` hung at ``s_j`` behind the body's
  centre of mass, each suspension force (up on the body)
  ``Fs_j = k_s (z_wj - z_b - s_j theta_b) + c_s (rates)``, each wheel
  ``m_w z_wj'' = N_j - Fs_j - m_w g`` on its tyre load ``N_j = k_t (w_j - z_wj) + c_t (w_j' - z_wj')``,
  with ``w_j`` the deck deflection under the tyre (0 off the deck) and
  ``w_j' = w_t + V w_x`` its rate along the moving contact. ``N_j`` is the compressive load on
  the deck, ``W_j + Ft_j`` of vbi: its static part comes from the static solution below;
* the semitrailer's fifth wheel as a Lagrange multiplier (vbi uses reduced coordinates): the
  hinge force ``F`` (up on the trailer, down on the tractor) keeps
  ``J q = z_1 + b_1 theta_1 - z_2 + a_2 theta_2 = 0``, from ``J q'' = 0`` at every instant;
* the static state: the same equations with zero rates on a rigid road, ``f(q) = J^T F`` and
  ``J q = 0``, solved as one linear system (the 3-axle truck and the trailer are statically
  indeterminate, so their axle loads depend on the springs);
* the deck in its own modes ``phi_n = sin(n pi x / L)``, ``M_n = m L / 2``,
  ``omega_n = (n pi / L)^2 sqrt(EI / m)``, with the Rayleigh damping of vbi's
  ``bridge.damping_ratio`` (``alpha M + beta K`` fitted to modes 1 and 2, so that
  ``zeta_n = alpha / (2 omega_n) + beta omega_n / 2``), loaded downwards by the tyres on it:
  ``q_n'' + 2 zeta_n omega_n q_n' + omega_n^2 q_n = -sum_j N_j phi_n(x_j) / M_n``;
* :func:`scipy.integrate.solve_ivp` (Radau: the damped high modes are stiff) from vbi's first
  instant, in pieces between the instants an axle enters or leaves the deck (the tyre's
  damper sees the jump of ``V w_x`` there), evaluated on vbi's time grid.

Compared: the signed peak of the midspan deflection, the peaks of the body (and trailer)
acceleration, of each axle's compressive load and of its dynamic part, and of the
fifth-wheel force (static part included), each within 1 %; the static axle loads and
fifth-wheel load within 1e-6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from data import SECTION4_DECK, TRUCK, peak, signed_peak
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

import vbi
from vbi.presets import PRESETS
from vbi.vehicle import GRAVITY  # the convention of the static loads

# The deck of config/cases/section4-bridge.yaml: L [m], m [kg/m], E I [N m^2].
SPAN, MASS_PER_LENGTH = SECTION4_DECK["span"], SECTION4_DECK["mass_per_length"]
BENDING_STIFFNESS = SECTION4_DECK["elastic_modulus"] * SECTION4_DECK["second_moment_of_area"]
DAMPING_RATIO = 0.025  # [1], Rayleigh on bending modes 1 and 2 (vbi's bridge.damping_ratio)
N_MODES = 16  # up to 1.2 kHz; 32 modes change the peaks by < 0.02 % (measured), 8 modes by 0.05 %

SPEED = 20.0  # [m/s]
APPROACH = 5.0  # [m] of road before the deck (road.approach_length): the run starts at t = -0.25 s
TIME_STEP = 0.001  # [s], vbi's
ELEMENTS = 50  # vbi's elements of the span

# Tolerances (the issue's): every peak within 1 %. Measured at dt = 1 ms and 50 elements, vbi
# is within 0.1 % of this reference (worst: the half car's rear dynamic axle load, -0.09 %; the
# deflection, accelerations, total axle loads and fifth-wheel force within 0.025 %), and within
# 0.033 % at dt = 0.5 ms: the remainder is vbi's Newmark period error, (omega dt)^2 / 12 = 1e-4
# for the deck's first mode (4.8 Hz) and 5e-4 for the stiffest wheel hop (12 Hz). The
# reference's own error (modes, solver tolerances) is < 0.02 %. The statics are one linear
# solve in both methods: equal to rounding.
PEAK_RTOL = 0.01
STATIC_RTOL = 1e-6

HALF_CAR = {
    "model": "half_car",
    "body_mass": 10000.0,
    "pitch_inertia": 20000.0,
    "front_axle_distance": 1.5,
    "rear_axle_distance": 2.5,
    "suspension_stiffness": [8.0e5, 1.0e6],
    "suspension_damping": 1.0e4,
    "wheel_mass": [800.0, 1000.0],
    "tyre_stiffness": [1.5e6, 2.0e6],
    "tyre_damping": 1.0e4,
    "cg_height": 1.0,
    "pitch_coupling": False,
}
# VBI-2D's Vehicle_2A3 (docs/references.md, the preset); the heights are unused here
TRACTOR_SEMITRAILER = {**PRESETS["vbi2d_tractor_semitrailer"].section, "pitch_coupling": False}
VEHICLES = {
    "half_car": HALF_CAR,
    "truck": {"model": "truck", **TRUCK, "pitch_coupling": False},
    "tractor_semitrailer": TRACTOR_SEMITRAILER,
}
END_POSITION = {"half_car": 1.5, "truck": 1.5, "tractor_semitrailer": 2.0}  # every axle leaves the deck


@dataclass(frozen=True)
class Planar:
    """A planar vehicle of the second method: rigid bodies on axles, maybe joined by a fifth wheel.

    The DOFs ``q`` are ``[z_0, theta_0, (z_1, theta_1,) z_w0, z_w1, ...]``: each body's bounce
    (up) [m] and pitch (nose-down) [rad] at its centre of mass, then each axle's wheel (up) [m],
    measured from the unloaded springs.

    Attributes
    ----------
    masses, pitch_inertias : ndarray, shape (n_body,)
        [kg], [kg m^2].
    body : ndarray of int, shape (n_axle,)
        The body each axle hangs from.
    lever : ndarray, shape (n_axle,)
        Axle position behind its body's centre of mass [m].
    road_offset : ndarray, shape (n_axle,)
        Axle position behind the front axle along the road [m].
    suspension_stiffness, suspension_damping, wheel_mass, tyre_stiffness, tyre_damping : ndarray
        Per axle [N/m, N s/m, kg, N/m, N s/m].
    hinge : ndarray or None, shape (n_dof,)
        ``J`` of the fifth wheel's constraint ``J q = 0`` (body 0 the tractor, 1 the trailer).
    """

    masses: np.ndarray
    pitch_inertias: np.ndarray
    body: np.ndarray
    lever: np.ndarray
    road_offset: np.ndarray
    suspension_stiffness: np.ndarray
    suspension_damping: np.ndarray
    wheel_mass: np.ndarray
    tyre_stiffness: np.ndarray
    tyre_damping: np.ndarray
    hinge: np.ndarray | None

    @property
    def n_body(self) -> int:
        return self.masses.size

    @property
    def n_dof(self) -> int:
        return 2 * self.n_body + self.body.size

    @property
    def inertia(self) -> np.ndarray:
        """The diagonal mass matrix, shape (n_dof,) [kg, kg m^2]."""
        bodies = np.column_stack([self.masses, self.pitch_inertias]).ravel()
        return np.concatenate([bodies, self.wheel_mass])

    def forces(self, q, dq, profile, profile_rate):
        """Generalised forces of the springs, dampers and gravity, shape (n_dof, m), without the
        hinge; and each tyre's compressive load ``N`` (n_axle, m) [N].

        ``q, dq`` (n_dof, m); ``profile, profile_rate`` (n_axle, m): deck deflection under
        each tyre [m] and its rate along the contact [m/s].
        """
        nb = 2 * self.n_body
        lever = self.lever[:, None]
        above = q[2 * self.body] + lever * q[2 * self.body + 1]  # body point over the axle
        above_rate = dq[2 * self.body] + lever * dq[2 * self.body + 1]
        wheel, wheel_rate = q[nb:], dq[nb:]
        k_s, c_s = self.suspension_stiffness[:, None], self.suspension_damping[:, None]
        k_t, c_t = self.tyre_stiffness[:, None], self.tyre_damping[:, None]
        suspension = k_s * (wheel - above) + c_s * (wheel_rate - above_rate)  # up on the body
        tyre = k_t * (profile - wheel) + c_t * (
            profile_rate - wheel_rate
        )  # up on the wheel, down on the deck
        out = np.zeros(np.shape(q))
        for b in range(self.n_body):
            mine = self.body == b
            out[2 * b] = suspension[mine].sum(axis=0) - self.masses[b] * GRAVITY
            out[2 * b + 1] = (lever[mine] * suspension[mine]).sum(axis=0)
        out[nb:] = tyre - suspension - self.wheel_mass[:, None] * GRAVITY  # on the wheels
        return out, tyre

    def accelerations(self, q, dq, profile, profile_rate):
        """``q''`` (n_dof, m), the tyre loads ``N`` (n_axle, m) and the fifth-wheel force (m,)
        (+ up on the trailer) [N]."""
        force, tyre = self.forces(q, dq, profile, profile_rate)
        inverse = 1.0 / self.inertia[:, None]
        if self.hinge is None:
            return force * inverse, tyre, np.zeros(force.shape[1])
        j = self.hinge[:, None]
        # M q'' = f - J^T F with J q'' = 0
        hinge = np.sum(j * inverse * force, axis=0) / np.sum(j * j * inverse, axis=0)
        return (force - j * hinge) * inverse, tyre, hinge

    def static_state(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Static ``q`` on a rigid flat road, the tyre loads ``W`` [N] and the fifth-wheel load [N]."""
        n, na = self.n_dof, self.body.size
        flat = np.zeros((na, 1))

        def force(q):
            return self.forces(q[:, None], np.zeros((n, 1)), flat, flat)[0][:, 0]

        gravity = force(np.zeros(n))
        stiffness = np.column_stack([gravity - force(unit) for unit in np.eye(n)])  # f(q) = gravity - K q
        if self.hinge is None:
            q = np.linalg.solve(stiffness, gravity)
            hinge = 0.0
        else:  # K q + J^T F = gravity, J q = 0
            system = np.block([[stiffness, self.hinge[:, None]], [self.hinge[None, :], np.zeros((1, 1))]])
            solution = np.linalg.solve(system, np.append(gravity, 0.0))
            q, hinge = solution[:n], float(solution[n])
        _, loads = self.forces(q[:, None], np.zeros((n, 1)), flat, flat)
        return q, loads[:, 0], hinge


def per_axle(value, n: int) -> np.ndarray:
    """A number for every axle, or one value per axle."""
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()


def planar(p: dict) -> Planar:
    """The second method's vehicle of a ``vehicle`` section (the contract of the case schema)."""
    if p["model"] == "half_car":
        masses, inertias = [p["body_mass"]], [p["pitch_inertia"]]
        body, lever = [0, 0], [-p["front_axle_distance"], p["rear_axle_distance"]]
        centres, hinge = [p["front_axle_distance"]], None  # behind the front axle
    elif p["model"] == "truck":
        masses, inertias = [p["body_mass"]], [p["pitch_inertia"]]
        lever = list(p["axle_distances"])
        body, centres, hinge = [0] * len(lever), [-lever[0]], None
    else:
        masses = [p["tractor_mass"], p["trailer_mass"]]
        inertias = [p["tractor_pitch_inertia"], p["trailer_pitch_inertia"]]
        tractor, trailer = list(p["tractor_axle_distances"]), list(p["trailer_axle_distances"])
        b1, a2 = p["fifth_wheel_tractor_distance"], p["fifth_wheel_trailer_distance"]
        body, lever = [0] * len(tractor) + [1] * len(trailer), tractor + trailer
        centres = [-tractor[0], -tractor[0] + b1 + a2]
        hinge = np.zeros(4 + len(lever))
        hinge[:4] = [1.0, b1, -1.0, a2]  # z1 + b1 theta1 - (z2 - a2 theta2) = 0
    body, lever = np.array(body), np.array(lever, dtype=float)
    n = body.size
    return Planar(
        masses=np.array(masses, dtype=float),
        pitch_inertias=np.array(inertias, dtype=float),
        body=body,
        lever=lever,
        road_offset=np.array(centres)[body] + lever,
        suspension_stiffness=per_axle(p["suspension_stiffness"], n),
        suspension_damping=per_axle(p["suspension_damping"], n),
        wheel_mass=per_axle(p["wheel_mass"], n),
        tyre_stiffness=per_axle(p["tyre_stiffness"], n),
        tyre_damping=per_axle(p["tyre_damping"], n),
        hinge=hinge,
    )


@dataclass(frozen=True)
class Deck:
    """The simply supported span in ``n_modes`` sine modes, Rayleigh-damped as vbi's bridge."""

    n_modes: int

    @property
    def wavenumber(self) -> np.ndarray:
        return np.arange(1, self.n_modes + 1) * np.pi / SPAN

    @property
    def omega(self) -> np.ndarray:
        return self.wavenumber**2 * np.sqrt(BENDING_STIFFNESS / MASS_PER_LENGTH)

    @property
    def damping(self) -> np.ndarray:
        """``2 zeta_n omega_n = alpha + beta omega_n^2`` [1/s]."""
        w1, w2 = Deck(2).omega
        alpha, beta = 2 * DAMPING_RATIO * w1 * w2 / (w1 + w2), 2 * DAMPING_RATIO / (w1 + w2)
        return alpha + beta * self.omega**2


def modal_reference(vehicle: dict, time: np.ndarray, n_modes: int = N_MODES) -> dict:
    """The second method's histories on the grid ``time`` [s] (module docstring).

    Returns
    -------
    dict of ndarray
        ``midspan`` deflection (up) [m]; ``accelerations`` (n_dof, time) [m/s^2, rad/s^2];
        ``load`` (time, axle) and ``static_load`` (axle,) [N]; ``hinge`` (time,) and
        ``static_hinge`` [N]; ``dofs``: index of ``body`` and ``trailer`` bounce in ``q``.
    """
    car, deck = planar(vehicle), Deck(n_modes)
    nv, nm = car.n_dof, n_modes
    k, omega2, damping = deck.wavenumber, deck.omega**2, deck.damping
    modal_mass = 0.5 * MASS_PER_LENGTH * SPAN
    offsets = car.road_offset[:, None]

    def evaluate(t, y):
        """``dy/dt``, the vehicle's accelerations, tyre loads and hinge force at times ``t`` (m,)."""
        q, dq = y[:nv], y[nv : 2 * nv]
        modes, mode_rates = y[2 * nv : 2 * nv + nm], y[2 * nv + nm :]
        x = SPEED * t[None, :] - offsets
        on_deck = (x >= 0.0) & (x <= SPAN)
        angle = k[:, None, None] * x[None]
        phi = np.where(on_deck, np.sin(angle), 0.0)
        slope = np.where(on_deck, k[:, None, None] * np.cos(angle), 0.0)
        profile = np.einsum("nt,nat->at", modes, phi)
        rate = np.einsum("nt,nat->at", mode_rates, phi) + SPEED * np.einsum("nt,nat->at", modes, slope)
        acceleration, load, hinge = car.accelerations(q, dq, profile, rate)
        deck_acceleration = (
            -omega2[:, None] * modes
            - damping[:, None] * mode_rates
            - np.einsum("nat,at->nt", phi, load) / modal_mass
        )
        return np.vstack([dq, acceleration, mode_rates, deck_acceleration]), acceleration, load, hinge

    q0, static_load, static_hinge = car.static_state()
    state = np.concatenate([q0, np.zeros(nv + 2 * nm)])
    # pieces between the instants an axle enters or leaves the deck
    switches = np.concatenate([car.road_offset, car.road_offset + SPAN]) / SPEED
    edges = np.unique(
        np.concatenate([[time[0], time[-1]], switches[(switches > time[0]) & (switches < time[-1])]])
    )
    y = np.empty((state.size, time.size))
    for start, end in zip(edges[:-1], edges[1:], strict=True):
        piece = solve_ivp(
            lambda t, s: evaluate(np.full(s.shape[1], t), s)[0],
            (start, end),
            state,
            vectorized=True,
            method="Radau",
            rtol=1e-5,  # 1e-8 changes the peaks by < 1e-6
            atol=1e-10,  # [m, m/s]: deflections ~ 1e-3 m, static wheel positions ~ 1e-2 m
            dense_output=True,
        )
        assert piece.success, piece.message
        inside = (time >= start) & (time <= end)
        y[:, inside] = piece.sol(time[inside])
        state = piece.y[:, -1]
    _, acceleration, load, hinge = evaluate(time, y)
    return {
        "midspan": np.sin(0.5 * k * SPAN) @ y[2 * nv : 2 * nv + nm],
        "accelerations": acceleration,
        "load": load.T,
        "static_load": static_load,
        "hinge": hinge,
        "static_hinge": static_hinge,
        "dofs": {"body": 0, "trailer": 2},
    }


def crossing_case(name: str) -> dict:
    """The vbi case of the vehicle ``name`` crossing the deck at :data:`SPEED`."""
    return {
        "bridge": {**SECTION4_DECK, "damping_ratio": DAMPING_RATIO, "elements": ELEMENTS},
        "vehicle": VEHICLES[name],
        "motion": {"speed": SPEED, "acceleration": 0.0, "end_position": END_POSITION[name]},
        "tyres": {"longitudinal_forces": "off", "contact": "linear"},
        "road": {"profile": "smooth", "approach_length": APPROACH},
        "solver": {"time_step": TIME_STEP, "method": "direct"},
    }


@pytest.fixture(scope="module", params=list(VEHICLES))
def crossing(request):
    """A vehicle's vbi run and the modal reference on its time grid."""
    result = vbi.simulate(crossing_case(request.param))
    return request.param, result, modal_reference(VEHICLES[request.param], result.time.values)


def test_run_starts_before_the_deck_with_the_reference_kinematics(crossing):
    """vbi's run starts on the approach, and its contacts sit where the reference puts them."""
    name, ds, _ = crossing
    time = ds.time.values
    assert_allclose(time[0], -APPROACH / SPEED, atol=1e-12)
    expected = SPEED * time[:, None] - planar(VEHICLES[name]).road_offset[None, :]
    assert_allclose(ds.contact_position.values, expected, atol=1e-9)


def test_static_axle_loads_match_the_reference_statics(crossing):
    """The static axle loads (and fifth-wheel load) of vbi equal those of the reference's statics,
    which carry the whole weight."""
    name, ds, reference = crossing
    car = planar(VEHICLES[name])
    weight = (car.masses.sum() + car.wheel_mass.sum()) * GRAVITY
    assert_allclose(reference["static_load"].sum(), weight, rtol=1e-12)
    assert_allclose(ds.static_contact_force.values, reference["static_load"], rtol=STATIC_RTOL)
    # before any axle reaches the deck both sit still in that state
    before = ds.time.values < 0.0
    assert_allclose(ds.contact_force.values[before], reference["load"][before], rtol=STATIC_RTOL)
    if name == "tractor_semitrailer":
        assert_allclose(ds.fifth_wheel_force.values[0], reference["static_hinge"], rtol=STATIC_RTOL)


def test_peaks_match_the_modal_reference(crossing):
    """Peaks of midspan deflection, body (trailer) acceleration, axle and fifth-wheel loads within 1 %."""
    name, ds, reference = crossing
    assert_allclose(signed_peak(ds.midspan_displacement), signed_peak(reference["midspan"]), rtol=PEAK_RTOL)
    dofs = reference["dofs"]
    assert_allclose(
        peak(ds.body_acceleration), peak(reference["accelerations"][dofs["body"]]), rtol=PEAK_RTOL
    )
    force = ds.contact_force.values
    assert_allclose(force.max(axis=0), reference["load"].max(axis=0), rtol=PEAK_RTOL)
    dynamic = force - ds.static_contact_force.values
    reference_dynamic = reference["load"] - reference["static_load"]
    assert_allclose(np.abs(dynamic).max(axis=0), np.abs(reference_dynamic).max(axis=0), rtol=PEAK_RTOL)
    if name == "tractor_semitrailer":
        assert_allclose(
            peak(ds.trailer_acceleration), peak(reference["accelerations"][dofs["trailer"]]), rtol=PEAK_RTOL
        )
        assert_allclose(signed_peak(ds.fifth_wheel_force), signed_peak(reference["hinge"]), rtol=PEAK_RTOL)
        dynamic_hinge = ds.fifth_wheel_force.values - reference["static_hinge"]
        assert_allclose(
            peak(dynamic_hinge), peak(reference["hinge"] - reference["static_hinge"]), rtol=PEAK_RTOL
        )
