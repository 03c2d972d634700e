"""Unilateral tyre contact (wheel hop) against an independent modal solution.

A quarter car and the 7-DOF car cross a cosine bump on a single simply supported span,
high enough that tyres leave the deck and land again. The second method, written here
from the model description and sharing nothing with vbi but the case conventions (z up,
displacements from static equilibrium on a flat road, pitch nose-down positive, roll
positive with the left side up, wheels front-left, front-right, rear-left, rear-right,
front axle at ``x = 0`` at ``t = 0``, the static loads ``W_i`` of :data:`GRAVITY`):

* the deck in its own modes ``phi_n = sin(n pi x / L)``, ``M_n = m L / 2``,
  ``omega_n = (n pi / L)^2 sqrt(EI / m)``, loaded downwards by each tyre on the deck:
  ``q_n'' + omega_n^2 q_n = -sum_i N_i phi_n(x_i) / M_n``;
* the vehicle's own equations (body, suspensions, wheels), each wheel ``i`` driven by its
  tyre's compressive load cut at zero,
  ``N_i = max(0, W_i + k_t (Zg_i - z_i) + c_t (dZg_i - z_i'))``, with
  ``Zg = w(x_i) + r(x_i)`` the deck deflection plus the road under the tyre and
  ``dZg = w_t(x_i) + V (w_x(x_i) + r'(x_i))`` its rate along the moving contact;
* :func:`scipy.integrate.solve_ivp` with steps of at most 0.1 ms (the cut makes the
  right-hand side non-smooth where a tyre lifts off or lands).

vbi runs both coupled solvers (``direct`` and ``inter_history``) at ``dt = 0.5 ms``.
Compared: the peak midspan deflection (1.5 %), the peak vertical body acceleration (5 %),
each tyre's airborne time (10 %), each lift-off and landing instant (two vbi steps) and,
for the 7-DOF car, the signed peaks of pitch and roll (5 %, which a flipped sign
convention fails); the two solvers against each other (0.5 %). A last test checks that
the bump makes the linear tyre of the paper pull on the deck, which the unilateral tyre
never does, and that it misses the reference's deflection peak: the cut matters here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from data import SECTION4_DECK, case_section, peak, signed_peak
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

import vbi
from vbi import roughness
from vbi.presets import PRESETS
from vbi.road import VbiWarning
from vbi.vehicle import GRAVITY  # the convention of the static loads W_i

# The deck of config/cases/section4-bridge.yaml, undamped: L [m], m [kg/m], E I [N m^2].
SPAN, MASS_PER_LENGTH = SECTION4_DECK["span"], SECTION4_DECK["mass_per_length"]
BENDING_STIFFNESS = SECTION4_DECK["elastic_modulus"] * SECTION4_DECK["second_moment_of_area"]
N_MODES = 12  # up to 690 Hz; 20 modes and 50 us steps change the peaks by < 0.001 %

# The vehicles of config/cases/quarter-car.yaml and of the paper (the preset yu2018_car, the car
# of config/cases/section4-bridge.yaml).
QUARTER_CAR = case_section("quarter-car", "vehicle")
FULL_CAR = dict(PRESETS["yu2018_car"].section)


@dataclass(frozen=True)
class Bump:
    """A cosine bump ``z = h (1 - cos(2 pi (x - start) / length)) / 2`` on ``[start, start + length]``.

    Attributes
    ----------
    height, start, length : float
        ``h``, where it starts and its length [m].
    """

    height: float
    start: float
    length: float

    def profile(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Elevation [m] and slope [1] at positions ``x`` [m] (zero off the bump)."""
        inside = (x >= self.start) & (x <= self.start + self.length)
        angle = 2.0 * np.pi * (x - self.start) / self.length
        elevation = np.where(inside, 0.5 * self.height * (1.0 - np.cos(angle)), 0.0)
        slope = np.where(inside, np.pi * self.height / self.length * np.sin(angle), 0.0)
        return elevation, slope


@dataclass(frozen=True)
class Scenario:
    """One vehicle crossing one bump.

    Attributes
    ----------
    vehicle : dict
        The case's ``vehicle`` section.
    speed : float
        Constant speed [m/s].
    bump : Bump
        Lies on the left wheel track (the only track of a single-track vehicle).
    """

    vehicle: dict
    speed: float
    bump: Bump


# Both bumps throw the wheels that cross them clear of the deck for 25-90 ms.
SCENARIOS = {
    "quarter_car": Scenario(QUARTER_CAR, 25.0, Bump(0.08, 8.0, 1.0)),
    "full_car": Scenario(FULL_CAR, 20.0, Bump(0.06, 8.0, 1.0)),
}
TIME_STEP = 0.0005  # [s], vbi's
SAMPLE_STEP = 2e-5  # [s], the reference's output grid (its airborne times are counted on it)
MAX_STEP = 1e-4  # [s], the reference's largest integration step

# Tolerances of the issue. Measured (both vehicles, both solvers): deflection peaks within
# 0.025 %, body acceleration 0.045 %, airborne times 0.35 % (vbi counts whole steps), pitch
# and roll 0.03 %, lift-offs and landings within one step; direct against inter_history
# within 0.01 % and the same airborne times.
DEFLECTION_RTOL = 0.015
ACCELERATION_RTOL = 0.05
AIRBORNE_RTOL = 0.10
ANGLE_RTOL = 0.05
SOLVERS_RTOL = 0.005  # direct against inter_history


@dataclass(frozen=True)
class ReferenceCar:
    """A vehicle of the second method: its DOFs, contacts and equations of motion.

    Attributes
    ----------
    n_dof : int
        Number of DOFs ``q`` (up, from static equilibrium).
    outputs : dict
        Index in ``q`` of ``bounce`` (and ``pitch``, ``roll``).
    wheels : ndarray of int, shape (n_contact,)
        DOF of the wheel above each tyre.
    axle_offsets : ndarray, shape (n_contact,)
        Position of each tyre behind the front axle (<= 0) [m].
    bumped : ndarray of bool, shape (n_contact,)
        The tyre rides the bumped (left) track.
    static_loads : ndarray, shape (n_contact,)
        ``W_i`` [N].
    tyre_stiffness, tyre_damping : float
        ``k_t`` [N/m], ``c_t`` [N s/m].
    accelerations : callable
        ``(q, q', F) -> q''`` with ``q, q'`` (n_dof, m) and ``F`` (n_contact, m) the tyre
        forces on the wheels beyond the static loads (up) [N].
    """

    n_dof: int
    outputs: dict
    wheels: np.ndarray
    axle_offsets: np.ndarray
    bumped: np.ndarray
    static_loads: np.ndarray
    tyre_stiffness: float
    tyre_damping: float
    accelerations: Callable


def reference_quarter_car(p: dict) -> ReferenceCar:
    """Body (DOF 0) on a suspension on a wheel (DOF 1) on a tyre."""
    body, wheel = p["body_mass"], p["wheel_mass"]

    def accelerations(q, dq, tyre):
        suspension = p["suspension_stiffness"] * (q[1] - q[0]) + p["suspension_damping"] * (dq[1] - dq[0])
        return np.stack([suspension / body, (tyre[0] - suspension) / wheel])

    return ReferenceCar(
        n_dof=2,
        outputs={"bounce": 0},
        wheels=np.array([1]),
        axle_offsets=np.zeros(1),
        bumped=np.ones(1, dtype=bool),
        static_loads=np.array([(body + wheel) * GRAVITY]),
        tyre_stiffness=p["tyre_stiffness"],
        tyre_damping=p["tyre_damping"],
        accelerations=accelerations,
    )


def reference_full_car(p: dict) -> ReferenceCar:
    """The 7-DOF car: roll, pitch, bounce of the body (DOFs 0-2) and four wheels (DOFs 3-6).

    The body point above wheel ``i`` moves by ``bounce - s_i pitch + l_i roll`` with
    ``s = (a, a, -b, -b)`` ahead of the centre of mass and ``l = (tw, -tw, tw, -tw)`` to
    its left. The suspension force ``F_i`` (up on the body, down on the wheel) gives
    ``mb bounce'' = sum F_i``, ``Iy pitch'' = -sum s_i F_i + mb h g pitch`` and
    ``Ix roll'' = sum l_i F_i + mb h g roll`` (the centre of mass ``h`` above the wheel
    centres tilts with the body).
    """
    a, b, tw, h = p["front_axle_distance"], p["rear_axle_distance"], p["half_track"], p["cg_height"]
    body, wheel = p["body_mass"], p["wheel_mass"]
    ahead = np.array([a, a, -b, -b])[:, None]
    left = np.array([tw, -tw, tw, -tw])[:, None]
    tilt = body * h * GRAVITY if p["pitch_coupling"] else 0.0

    def accelerations(q, dq, tyre):
        above = q[2] - ahead * q[1] + left * q[0]
        rate = dq[2] - ahead * dq[1] + left * dq[0]
        suspension = p["suspension_stiffness"] * (q[3:] - above) + p["suspension_damping"] * (dq[3:] - rate)
        roll = (np.sum(left * suspension, axis=0) + tilt * q[0]) / p["roll_inertia"]
        pitch = (-np.sum(ahead * suspension, axis=0) + tilt * q[1]) / p["pitch_inertia"]
        bounce = np.sum(suspension, axis=0) / body
        return np.vstack([roll, pitch, bounce, (tyre - suspension) / wheel])

    front = wheel * GRAVITY + 0.5 * body * GRAVITY * b / (a + b)  # lever rule
    rear = wheel * GRAVITY + 0.5 * body * GRAVITY * a / (a + b)
    return ReferenceCar(
        n_dof=7,
        outputs={"roll": 0, "pitch": 1, "bounce": 2},
        wheels=np.arange(3, 7),
        axle_offsets=np.array([0.0, 0.0, -(a + b), -(a + b)]),
        bumped=left[:, 0] > 0.0,
        static_loads=np.array([front, front, rear, rear]),
        tyre_stiffness=p["tyre_stiffness"],
        tyre_damping=p["tyre_damping"],
        accelerations=accelerations,
    )


REFERENCE_CARS = {"quarter_car": reference_quarter_car, "full_car": reference_full_car}


def modal_reference(scenario: Scenario, duration: float) -> dict:
    """The second method's response from ``t = 0`` to ``duration`` [s] (module docstring).

    The vehicle starts at rest in static equilibrium on the flat road (the bump lies
    ahead), the deck at rest and undeformed.

    Returns
    -------
    dict of ndarray
        On the grid ``time`` of :data:`SAMPLE_STEP`: ``midspan`` deflection (up) [m],
        ``bounce_acceleration`` [m/s^2], ``pitch`` and ``roll`` [rad] where the car has
        them, the tyres' ``linear_load`` ``W + Ft`` (time, contact) and ``contact_load``
        (cut at zero) [N].
    """
    car = REFERENCE_CARS[scenario.vehicle["model"]](scenario.vehicle)
    nv, nm = car.n_dof, N_MODES
    wavenumber = np.arange(1, nm + 1) * np.pi / SPAN
    omega2 = wavenumber**4 * BENDING_STIFFNESS / MASS_PER_LENGTH
    modal_mass = 0.5 * MASS_PER_LENGTH * SPAN
    speed, bump = scenario.speed, scenario.bump

    def tyres(t, y):
        """Linear tyre loads ``W + Ft`` (nc, m) and the deck's modes under the tyres (nm, nc, m)."""
        q, dq = y[:nv], y[nv : 2 * nv]
        deck, deck_rate = y[2 * nv : 2 * nv + nm], y[2 * nv + nm :]
        x = speed * t[None, :] + car.axle_offsets[:, None]
        on_deck = (x >= 0.0) & (x <= SPAN)
        angle = wavenumber[:, None, None] * x[None]
        phi = np.where(on_deck, np.sin(angle), 0.0)
        dphi = np.where(on_deck, wavenumber[:, None, None] * np.cos(angle), 0.0)
        road, road_slope = bump.profile(x)
        road, road_slope = road * car.bumped[:, None], road_slope * car.bumped[:, None]
        profile = np.einsum("nt,nct->ct", deck, phi) + road
        rate = np.einsum("nt,nct->ct", deck_rate, phi) + speed * (
            np.einsum("nt,nct->ct", deck, dphi) + road_slope
        )
        wheel, wheel_rate = q[car.wheels], dq[car.wheels]
        linear = (
            car.static_loads[:, None]
            + car.tyre_stiffness * (profile - wheel)
            + car.tyre_damping * (rate - wheel_rate)
        )
        return linear, phi

    def rates(t, y):
        """``dy/dt`` for states ``y`` (n_state, m) at times ``t`` (m,)."""
        linear, phi = tyres(t, y)
        load = np.maximum(linear, 0.0)  # the unilateral tyre
        vehicle = car.accelerations(y[:nv], y[nv : 2 * nv], load - car.static_loads[:, None])
        deck = -omega2[:, None] * y[2 * nv : 2 * nv + nm] - np.einsum("nct,ct->nt", phi, load) / modal_mass
        return np.vstack([y[nv : 2 * nv], vehicle, y[2 * nv + nm :], deck])

    solution = solve_ivp(
        lambda t, y: rates(np.array([t]), y[:, None])[:, 0],
        (0.0, duration),
        np.zeros(2 * nv + 2 * nm),
        method="RK45",
        rtol=1e-8,
        atol=1e-11,  # [m, m/s, rad]: deflections ~ 1e-3 m, bump ~ 1e-1 m
        max_step=MAX_STEP,
        dense_output=True,
    )
    assert solution.success, solution.message
    time = np.arange(0.0, duration, SAMPLE_STEP)
    y = solution.sol(time)
    linear, _ = tyres(time, y)
    acceleration = rates(time, y)[nv : 2 * nv]
    midspan = np.sin(0.5 * wavenumber * SPAN) @ y[2 * nv : 2 * nv + nm]
    out = {
        "time": time,
        "midspan": midspan,
        "bounce_acceleration": acceleration[car.outputs["bounce"]],
        "linear_load": linear.T,
        "contact_load": np.maximum(linear, 0.0).T,
        "axle_offsets": car.axle_offsets,
    }
    for angle in ("pitch", "roll"):
        if angle in car.outputs:
            out[angle] = y[car.outputs[angle]]
    return out


def bump_case(scenario: Scenario, path, method: str = "direct", contact: str = "unilateral") -> dict:
    """The vbi case of ``scenario`` on the profile file ``path``, up to the front axle's exit."""
    return {
        "bridge": {**SECTION4_DECK, "damping_ratio": 0.0, "elements": 50},
        "vehicle": scenario.vehicle,
        "motion": {"speed": scenario.speed, "acceleration": 0.0, "end_position": 1.0},
        "tyres": {"longitudinal_forces": "off", "contact": contact},
        "road": {"profile": "file", "path": str(path)},
        "solver": {"time_step": TIME_STEP, "method": method, "tolerance": 1e-6, "max_iterations": 200},
    }


def write_bump(scenario: Scenario, path) -> None:
    """Write the bump as a road profile file: the left track bumped, the right one flat."""
    x = np.arange(-10000, 40001) * 1e-3  # [m], from behind the rear axle's start to beyond the deck
    elevation, _ = scenario.bump.profile(x)
    two_tracks = scenario.vehicle["model"] == "full_car"
    half_track = scenario.vehicle.get("half_track", 0.0)
    profile = roughness.RoadProfile(
        x=x,
        elevation=np.vstack([elevation, np.zeros_like(x)]) if two_tracks else elevation[None, :],
        track_offset=np.array([half_track, -half_track]) if two_tracks else np.zeros(1),
        attrs={},
    )
    roughness.write_profile(profile, path)


def simulate_lifting_off(case: dict):
    """``vbi.simulate(case)``, which must warn that a tyre left the deck."""
    with pytest.warns(VbiWarning, match="lift-off"):
        return vbi.simulate(case)


def switches(time: np.ndarray, airborne: np.ndarray) -> list[np.ndarray]:
    """Per contact, the times [s] of the first sample after each lift-off and each landing."""
    flips = np.diff(airborne.astype(int), axis=0) != 0
    return [time[1:][flips[:, i]] for i in range(airborne.shape[1])]


@pytest.fixture(scope="module", params=list(SCENARIOS))
def crossing(request, tmp_path_factory):
    """A scenario's vbi runs (``direct``, ``inter_history``, linear tyre) and modal reference."""
    scenario = SCENARIOS[request.param]
    path = tmp_path_factory.mktemp(request.param) / "bump.nc"
    write_bump(scenario, path)
    runs = {
        method: simulate_lifting_off(bump_case(scenario, path, method))
        for method in ("direct", "inter_history")
    }
    runs["linear"] = simulate_lifting_off(bump_case(scenario, path, contact="linear"))
    duration = float(runs["direct"].time[-1])
    return request.param, runs, modal_reference(scenario, duration)


def test_bump_throws_a_wheel_off_the_deck(crossing):
    """The scenario tests the cut: a tyre is airborne in vbi and in the reference, on the deck."""
    _, runs, reference = crossing
    ds = runs["direct"]
    assert ds.airborne.values.any()
    assert (ds.airborne.values & ds.on_deck.values).any()
    assert (reference["linear_load"] < 0.0).any()
    # the same kinematics: the contacts are where the reference puts them
    assert_allclose(
        ds.contact_position.values,
        ds.time.values[:, None] * ds.speed.values[:, None] + reference["axle_offsets"][None, :],
        atol=1e-9,
    )


@pytest.mark.parametrize("method", ["direct", "inter_history"])
def test_peaks_and_airborne_times_match_the_modal_reference(crossing, method):
    """Peak midspan deflection within 1.5 %, body acceleration within 5 %, airborne time within 10 %."""
    name, runs, reference = crossing
    ds = runs[method]
    assert_allclose(
        signed_peak(ds.midspan_displacement), signed_peak(reference["midspan"]), rtol=DEFLECTION_RTOL
    )
    assert_allclose(
        peak(ds.body_acceleration), peak(reference["bounce_acceleration"]), rtol=ACCELERATION_RTOL
    )
    reference_airborne = np.sum(reference["linear_load"] < 0.0, axis=0) * SAMPLE_STEP
    assert_allclose(ds.attrs["airborne_time"], reference_airborne, rtol=AIRBORNE_RTOL, atol=0.0)
    # each lift-off and landing within two of vbi's steps
    reference_switches = switches(reference["time"], reference["linear_load"] < 0.0)
    for contact, (got, expected) in enumerate(
        zip(switches(ds.time.values, ds.airborne.values), reference_switches, strict=True)
    ):
        assert got.size == expected.size, (contact, got, expected)
        assert_allclose(got, expected, rtol=0.0, atol=2.0 * TIME_STEP)
    if name == "full_car":  # signed: a flipped pitch or roll convention fails
        for angle in ("pitch", "roll"):
            assert_allclose(signed_peak(ds[f"body_{angle}"]), signed_peak(reference[angle]), rtol=ANGLE_RTOL)


def test_direct_and_inter_history_solvers_agree(crossing):
    """The two coupled solvers give the same peaks within 0.5 % and the same airborne times."""
    _, runs, _ = crossing
    direct, iterated = runs["direct"], runs["inter_history"]
    for variable in ("midspan_displacement", "body_acceleration", "contact_force"):
        assert_allclose(peak(iterated[variable]), peak(direct[variable]), rtol=SOLVERS_RTOL)
    assert_allclose(iterated.attrs["airborne_time"], direct.attrs["airborne_time"], atol=2.01 * TIME_STEP)


def test_unilateral_tyre_never_pulls_and_the_linear_tyre_does(crossing):
    """On the same bump the linear tyre's load goes negative; the unilateral one stays >= 0, and
    is zero exactly while the tyre is airborne."""
    _, runs, reference = crossing
    linear = runs["linear"]
    assert linear.contact_force.values.min() < 0.0
    assert not linear.airborne.values.any()
    # the cut changes the answer: the linear tyre misses the reference's deflection peak
    error = peak(linear.midspan_displacement) / peak(reference["midspan"]) - 1.0
    assert abs(error) > 2.0 * DEFLECTION_RTOL, error
    for method in ("direct", "inter_history"):
        ds = runs[method]
        force, airborne = ds.contact_force.values, ds.airborne.values
        assert force.min() >= 0.0
        assert np.all(force[airborne] == 0.0)
        assert np.all(force[~airborne] > 0.0)
