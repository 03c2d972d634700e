"""The orchestrator: one validated case in, one self-describing ``xarray.Dataset`` out.

Data flows one way: case -> bridge, vehicle, motion and road objects -> the
time grid and contact kinematics -> the coupled solver (``vbi.solver``) -> the longitudinal
tyre forces (``vbi.tyres``) and the axial pass -> section forces and support reactions
(``vbi.bridge``) -> the dataset (``vbi.io``).
Positions are measured along the road with the deck from ``x = 0`` to ``x = L`` (the deck
length, the sum of the spans); ``t = 0``
is the front axle's entry. The run starts at ``t <= 0`` (the approach) with the vehicle in
static equilibrium on the road under its wheels and the bridge at rest.

Problems the run reveals are not hidden: a tyre whose compressive load goes negative
(it has left the deck or road: the linear contact of the paper would then pull the deck
up) and a wheel at its friction limit emit a :class:`VbiWarning` and are recorded in the
result's attributes (``lift_off``, ``saturation``) and variables (``saturated``).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import sys
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numba import njit

from vbi import io, solver, traffic
from vbi.bridge import Bridge, DeckLoads, bridge_from_case, section_responses, support_reactions
from vbi.case import fingerprint, load_case
from vbi.road import Road, VbiWarning, build_road
from vbi.traffic import Traffic

__all__ = [
    "Run", "VbiWarning", "friction_limits", "prepare_bridge", "run", "run_many", "run_many_positioned",
    "run_validated", "simulate",
]  # fmt: skip


@dataclass(frozen=True)
class PreparedBridge:
    """What a bridge and a time step fix for every run: factored systems, modes, static rows."""

    bridge: Bridge
    bending: solver.NewmarkSystem
    axial: solver.ModalSystem
    axial_ends: tuple  # deck length and the axial nodal weights of a unit load at each end
    axial_read: np.ndarray  # free axial DOFs the support reactions read
    midspan: np.ndarray  # weights of the bending DOFs giving the deflection at midspan of span 1
    static_dofs: np.ndarray  # free bending DOFs the outputs read (midspan, sections, reactions), increasing
    static_rows: np.ndarray  # rows of K^-1 at those DOFs [m/N]
    modes: tuple


@functools.lru_cache(maxsize=32)
def prepare_bridge(bridge: Bridge, dt: float) -> PreparedBridge:
    """Factor the bridge's Newmark systems once for all runs that share ``bridge`` and ``dt``."""
    bending, axial = bridge.bending, bridge.axial
    first_mid = bridge.output_sections[0].x  # sections start with span 1's midspan
    index, values, _ = bridge.interpolation(np.array([first_mid]))
    midspan = np.zeros(bending.stiffness.shape[0])
    midspan[index[0][index[0] >= 0]] = values[0][index[0] >= 0]
    stiffness_factor = solver.band_cholesky(bending.band(bending.stiffness))
    to_free = bending.to_free
    read = [2 * section.element + np.arange(4) for section in bridge.output_sections]
    for x in bridge.support_x:
        row = 2 * bridge.node_at(x)
        read.append(np.flatnonzero(bending.full_stiffness[row]))
    read.append(np.flatnonzero(midspan))  # free DOFs already
    static_dofs = np.unique(np.concatenate([to_free[np.concatenate(read[:-1])], read[-1]]))
    static_dofs = static_dofs[static_dofs >= 0]
    rows = np.zeros((static_dofs.size, bending.free.size))
    for r, dof in enumerate(static_dofs):
        unit = np.zeros(bending.free.size)
        unit[dof] = 1.0
        rows[r] = solver.band_solve(stiffness_factor, unit)  # K^-1 is symmetric
    return PreparedBridge(
        bridge=bridge,
        bending=solver.NewmarkSystem.from_matrices(
            bending.mass, bending.damping, bending.stiffness, bending.bandwidth, dt
        ),
        axial=solver.ModalSystem.from_matrices(axial.mass, axial.stiffness, bridge.rayleigh, dt),
        axial_ends=(bridge.length, *_end_weights(bridge)),
        axial_read=_read_dofs(bridge.recovery.supports["axial"][0]),
        midspan=midspan,
        static_dofs=static_dofs,
        static_rows=rows,
        modes=tuple(bridge.modes(6)),
    )


def _read_dofs(reader) -> np.ndarray:
    """The free DOFs a :class:`vbi.bridge.Reader` reads (its held entries read none), increasing."""
    return np.unique(reader.columns[~reader.held])


def _end_weights(bridge: Bridge) -> tuple[np.ndarray, np.ndarray]:
    """Free axial DOF weights (nb,) of a unit load at ``x = 0`` and at ``x = L``."""
    index, values, _ = bridge.interpolation(np.array([0.0, bridge.length]), "axial")
    out = np.zeros((2, bridge.axial.free.size))
    for end in range(2):
        valid = index[end] >= 0
        np.add.at(out[end], index[end][valid], values[end][valid])
    return out[0], out[1]


def _contacts(weights: tuple, road: Road, velocity: np.ndarray) -> solver.Contacts:
    """:class:`vbi.solver.Contacts` of free DOF ``weights`` (index, values, slopes) on ``road``."""
    return solver.Contacts(
        *(np.ascontiguousarray(a) for a in weights),
        np.ascontiguousarray(road.elevation),
        np.ascontiguousarray(road.slope),
        np.ascontiguousarray(velocity),
    )


def _first_event(mask: np.ndarray, time: np.ndarray, labels, what: str) -> str:
    if not mask.any():
        return "none"
    step, contact = np.unravel_index(np.argmax(mask.reshape(-1)), mask.shape)
    count = int(mask.any(axis=0).sum())
    return f"{what} first at {labels[contact]} at t = {time[step]:.4f} s ({count} contact(s) affected)"


@dataclass(frozen=True)
class Run:
    """The raw outcome of one case: arrays named as in :data:`vbi.io.RESULT_VARIABLES` and attributes."""

    data: dict
    attrs: dict
    variable_attrs: dict = dataclasses.field(default_factory=dict)

    def to_dataset(self) -> xr.Dataset:
        """The result dataset (what :func:`simulate` returns and the result file holds)."""
        return io.build_dataset(dict(self.data), dict(self.attrs), RESULT_COORDS, self.variable_attrs)


RESULT_COORDS = (
    "time", "x_front", "x_over_L", "contact_label", "contact_vehicle", "vehicle_label", "section_x",
    "section_label", "support_x", "support_label",
)  # fmt: skip


def simulate(case: dict | str) -> xr.Dataset:
    """Run one case and return its result dataset (exactly the content of the result file).

    Parameters
    ----------
    case : dict or path
        A case (validated or not) or a case file.

    Returns
    -------
    xarray.Dataset
        Variables of :data:`vbi.io.RESULT_VARIABLES` on ``time`` (and ``contact``,
        ``section``, ``support``), with the full validated case as the ``case`` attribute.
    """
    return run(case).to_dataset()


def run(case: dict | str) -> Run:
    """Run one case and return its arrays and attributes without building a dataset.

    For batches that keep only peak values (sweeps); :func:`simulate` is ``run(case).to_dataset()``.
    """
    return run_validated(load_case(case))


def default_cutoff(bridge: Bridge) -> float:
    """``solver.cutoff_frequency``'s default [Hz]: :data:`CUTOFF_FACTOR` times the deck's
    acceleration band (:func:`acceleration_band`)."""
    return CUTOFF_FACTOR * acceleration_band(bridge)


@functools.lru_cache(maxsize=32)
def prepare_modes(bridge: Bridge, dt: float, count: int | None, cutoff: float) -> solver.BendingModes:
    """The bending modes ``solver.method: modal`` keeps: ``count`` of them, or all up to ``cutoff`` [Hz]."""
    bending = bridge.bending
    return solver.BendingModes.from_matrices(
        bending.mass, bending.damping, bending.stiffness, dt, count, cutoff
    )


#: How far above the code's acceleration band the modal solver keeps modes (measured: issue 11 note).
CUTOFF_FACTOR = 4.0


def _modes_of(case: dict, bridge: Bridge) -> solver.BendingModes:
    settings = case["solver"]
    cutoff = settings["cutoff_frequency"]
    cutoff = default_cutoff(bridge) if cutoff is None else float(cutoff)
    return prepare_modes(bridge, settings["time_step"], settings["modes"], cutoff)


def _solve_vertical(case: dict, prepared, vehicle, contacts, forcing, unilateral) -> solver.CoupledResult:
    """The coupled solution, its bridge history at the DOFs the outputs read
    (``prepared.static_dofs``; every DOF for ``inter_history``), and its ``deck``: the deck's
    displacement under each contact the vehicle rode (with ``modal``, the modes', before the
    outputs' static correction)."""
    settings = case["solver"]
    system = prepared.bending
    if settings["method"] == "modal":
        modes = _modes_of(case, prepared.bridge)
        modal_contacts = modes.project(contacts)
        result = solver.solve_direct(modes.system, vehicle, modal_contacts, forcing, unilateral)
        load = vehicle.static_loads + result.spring_force
        physical = modes.physical(result.bridge, contacts, load, prepared.static_dofs, prepared.static_rows)
        return dataclasses.replace(result, bridge=physical, dofs=prepared.static_dofs)
    if settings["method"] == "direct":
        return solver.solve_direct(system, vehicle, contacts, forcing, unilateral, prepared.static_dofs)
    return solver.solve_inter_history(
        system, vehicle, contacts, forcing, settings["tolerance"], settings["max_iterations"], unilateral
    )


def static_responses(prepared: PreparedBridge, contacts: solver.Contacts, loads: DeckLoads) -> dict:
    """Section and support responses of the static deck under ``loads`` at every step.

    ``u = K^-1 f`` at the DOFs the section forces and reactions read (by the symmetry of
    ``K^-1``, one row per DOF), then the same recovery as the dynamic outputs with no
    velocity or acceleration.
    """
    bridge = prepared.bridge
    dofs = prepared.static_dofs
    displacement = solver.influence_sum(
        prepared.static_rows, contacts.index, contacts.values, np.ascontiguousarray(loads.vertical)
    )[None]
    out = section_responses(bridge, displacement, loads, dofs)
    out.update(support_reactions(bridge, {"bending": displacement}, loads, {"bending": dofs}))
    return {f"static_{name}": out[name] for name in STATIC_VARIABLES}


STATIC_VARIABLES = ("section_displacement", "bending_moment", "shear_force", "support_vertical_reaction")


def _body_outputs(traffic: Traffic, result: solver.CoupledResult, nt: int, only: str | None = None) -> dict:
    """Body responses of each vehicle (nt, n_vehicles); NaN where a model has no such response.

    ``body_*`` are at the (tractor's) centre of mass; ``trailer_*`` and ``fifth_wheel_force``
    exist only if a vehicle is articulated. With ``only`` (a ``body_*`` name), that one alone.
    """
    names = {
        "body_displacement": ("bounce", 0), "body_pitch": ("pitch", 0), "body_roll": ("roll", 0),
        "body_acceleration": ("bounce", 2), "trailer_displacement": ("trailer_bounce", 0),
        "trailer_pitch": ("trailer_pitch", 0), "trailer_acceleration": ("trailer_bounce", 2),
    }  # fmt: skip
    articulated = only is None and any(p.model.fifth_wheel is not None for p in traffic.participants)
    if not articulated:
        names = {name: kind for name, kind in names.items() if not name.startswith("trailer_")}
    if only is not None:
        names = {only: names[only]}
    out = {name: np.full((nt, len(traffic.participants)), np.nan) for name in names}
    if articulated:
        out["fifth_wheel_force"] = np.full((nt, len(traffic.participants)), np.nan)
    for j, p in enumerate(traffic.participants):
        rows = p.model.response_rows()
        own = result.vehicle[:, :, p.dofs]
        for name, (kind, order) in names.items():
            if kind in rows:
                out[name][:, j] = own[order] @ rows[kind]
        if articulated and p.model.fifth_wheel is not None:
            k_row, c_row, m_row, static = p.model.fifth_wheel
            out["fifth_wheel_force"][:, j] = own[0] @ k_row + own[1] @ c_row + own[2] @ m_row + static
    return out


def vehicle_side_outputs(vehicle, result: solver.CoupledResult, forcing, time, deck_under) -> dict:
    """What an instrumented vehicle measures, and the deck under it (issue 12, drive-by).

    - ``wheel_displacement``, ``wheel_acceleration`` (nt, nc): the unsprung mass right above each
      contact (NaN where the contact spring attaches to a body, or to nothing);
    - ``contact_deck_displacement`` (nt, nc): the deck's deflection under each contact (0 off
      the deck), the ground truth of the contact-point response;
    - ``contact_point_response`` (nt, nc): the contact point's acceleration back-calculated from
      the vehicle's response (:func:`contact_point_response`).
    """
    wheels = vehicle.wheel_dofs()
    nt, nc = deck_under.shape
    wheel = np.full((2, nt, nc), np.nan)
    has = wheels >= 0
    if has.any():
        wheel[0][:, has] = result.vehicle[0][:, wheels[has]]
        wheel[1][:, has] = result.vehicle[2][:, wheels[has]]
    return {
        "wheel_displacement": wheel[0],
        "wheel_acceleration": wheel[1],
        "contact_deck_displacement": deck_under,
        "contact_point_response": contact_point_response(vehicle, result.vehicle, forcing.history, time),
    }


#: What an instrumented vehicle measures: the variables that get ``measured_`` copies, in the
#: order their noise is drawn.
MEASURED = ("body_acceleration", "wheel_displacement", "wheel_acceleration", "contact_point_response")


def measured(data: dict, measurement: dict) -> dict:
    """``measured_<name>`` copies of :data:`MEASURED` with white Gaussian noise.

    Each signal (each column: contact or vehicle) gets noise of standard deviation
    ``measurement.noise`` times its own RMS over the run, drawn from ``numpy``'s PCG64 seeded
    with ``measurement.seed`` (independent of the road's seed), variable by variable in the
    order of :data:`MEASURED`. NaN signals stay NaN; the clean signals are kept.
    """
    rng = np.random.default_rng(measurement["seed"])
    out = {}
    for name in MEASURED:
        clean = np.asarray(data[name], dtype=float)
        squares = np.where(np.isfinite(clean), clean**2, 0.0)
        rms = np.sqrt(squares.sum(axis=0) / np.maximum(np.isfinite(clean).sum(axis=0), 1))
        out[f"measured_{name}"] = clean + rng.standard_normal(clean.shape) * measurement["noise"] * rms
    return out


def contact_point_response(vehicle, states: np.ndarray, forcing: np.ndarray, time: np.ndarray) -> np.ndarray:
    """The contact-point acceleration back-calculated from the vehicle's measured response [m s-2].

    As from axle measurements (Yang et al. 2018, and for a sprung mass Yang & Lin 2005; both
    in docs/references.md): the tyre force follows from the vehicle's own equations,
    ``Ft = (G^T)^+ (M q'' + C q' + K q - f)``, and the contact spring under it turns it into
    the profile the tyre rode, ``k u + c u' = Ft + k y + c y'`` with ``y = g.q`` the point
    above the contact, integrated exactly for a right-hand side linear in each step (``u = (Ft
    + k y) / k`` without damping). On a smooth road ``u`` is the deck under the contact; its
    second time derivative (central differences) is returned. NaN for contacts without a
    vehicle DOF (moving forces) or without a spring.
    """
    nt, nc = states.shape[1], vehicle.n_contact
    out = np.full((nt, nc), np.nan)
    if vehicle.n_dof == 0 or nt < 3:
        return out
    nv = vehicle.n_dof
    stacked = np.empty((nt, 4 * nv))  # [q, q', q'', f] side by side
    for part, values in enumerate((*states, forcing)):
        stacked[:, part * nv : (part + 1) * nv] = values
    rhs = np.ascontiguousarray(stacked @ _tyre_operator(vehicle).T)
    return _contact_profile_acceleration(rhs, vehicle.contact_stiffness, vehicle.contact_damping, time)


def _tyre_operator(vehicle) -> np.ndarray:
    """The right-hand side ``Ft + k y + c y'`` of each contact as rows on ``[q, q', q'', f]``
    (nc, 4 nv): ``Ft = (G^T)^+ (M q'' + C q' + K q - f)`` by least squares, ``y = g.q``. Formed
    once per (frozen) vehicle model."""

    def form():
        g = vehicle.contact_vectors
        pseudo = np.linalg.pinv(g.T)  # (nc, nv)
        k, c = vehicle.contact_stiffness, vehicle.contact_damping
        operator = np.hstack(
            [pseudo @ vehicle.stiffness + k[:, None] * g, pseudo @ vehicle.damping + c[:, None] * g,
             pseudo @ vehicle.mass, -pseudo]
        )  # fmt: skip
        operator.flags.writeable = False
        return operator

    return vehicle.kept("tyre_operator", form)


@njit(cache=True)
def _contact_profile_acceleration(rhs, stiffness, damping, time):
    """The second time derivative of the profile ``u`` with ``c u' + k u = rhs`` under each contact.

    ``u`` by the trapezoidal rule (the velocity-displacement relation of the solver's own
    average-acceleration Newmark step) from the static start ``u = rhs / k``, as the recursion
    ``u[n+1] = a u[n] + b (rhs[n] + rhs[n+1])`` on the run's uniform step (``u = rhs / k``
    without damping); then central differences twice, one-sided at the ends (as
    ``numpy.gradient``). NaN for a contact without a spring.
    """
    nt, nc = rhs.shape
    out = np.full((nt, nc), np.nan)
    profile, rate = np.empty(nt), np.empty(nt)
    half = 0.5 * (time[1] - time[0])
    weights = _gradient_weights(time)
    for i in range(nc):
        k, c = stiffness[i], damping[i]
        if k <= 0.0:
            continue
        if c == 0.0:
            for n in range(nt):
                profile[n] = rhs[n, i] / k
        else:
            b = half / (c + half * k)
            decay = (c - half * k) / (c + half * k)
            profile[0] = rhs[0, i] / k
            for n in range(nt - 1):
                profile[n + 1] = decay * profile[n] + b * (rhs[n, i] + rhs[n + 1, i])
        _gradient(profile, time, weights, rate)
        _gradient(rate, time, weights, profile)
        for n in range(nt):  # not out[:, i] = profile: that compiles a shape check (seconds)
            out[n, i] = profile[n]
    return out


@njit(cache=True)
def _gradient_weights(t):
    """The weights of ``numpy.gradient`` on the grid ``t`` (n,) inside it, (3, n): those of
    ``f[i - 1]``, ``f[i]``, ``f[i + 1]`` (second-order central differences), formed once for
    every history :func:`_gradient` takes on that grid."""
    n = t.size
    out = np.zeros((3, n))
    for i in range(1, n - 1):
        h1, h2 = t[i] - t[i - 1], t[i + 1] - t[i]
        out[0, i] = -h2 / (h1 * (h1 + h2))
        out[1, i] = (h2 - h1) / (h1 * h2)
        out[2, i] = h1 / (h2 * (h1 + h2))
    return out


@njit(cache=True, inline="always")
def _gradient(f, t, weights, out):
    """``numpy.gradient(f, t)`` (second-order central inside, first-order at the ends) with the
    grid's :func:`_gradient_weights`."""
    n = f.size
    out[0] = (f[1] - f[0]) / (t[1] - t[0])
    out[n - 1] = (f[n - 1] - f[n - 2]) / (t[n - 1] - t[n - 2])
    for i in range(1, n - 1):
        out[i] = weights[0, i] * f[i - 1] + weights[1, i] * f[i] + weights[2, i] * f[i + 1]


def _events(vehicles: Traffic, time, normal_load, saturated, airborne, unilateral) -> dict:
    """Lift-off and friction saturation: warned about and recorded, never hidden.

    ``lift_off`` names the first tyre out of touch: with the unilateral tyre (``unilateral``,
    a flag per contact), one flying (``airborne``, with its landing); with the linear tyre, one
    whose load went below zero (glued to the road from there on). ``airborne_time`` is each
    contact's total time out of touch [s]. Each vehicle's own ``tyres`` decide; labels name the
    vehicle with several.
    """
    labels = vehicles.vehicle.labels
    dt = float(time[1] - time[0]) if time.size > 1 else 0.0
    kinds = {p.entry["tyres"]["contact"] for p in vehicles.participants}
    if unilateral.all():
        what, out_of_touch = "tyre airborne (wheel hop)", airborne
    elif not unilateral.any():
        what, out_of_touch = "compressive tyre load below zero", normal_load < 0.0
    else:
        what = "tyre out of touch (unilateral: airborne; linear: load below zero)"
        out_of_touch = np.where(unilateral, airborne, normal_load < 0.0)
    lift_off = _first_event(out_of_touch, time, labels, what)
    if lift_off != "none":
        step, contact = np.unravel_index(np.argmax(out_of_touch.reshape(-1)), out_of_touch.shape)
        if unilateral[contact]:
            landed = np.flatnonzero(~airborne[step:, contact])
            lift_off += f", landing at t = {time[step + landed[0]]:.4f} s" if landed.size else ", not landed"
    saturation = _first_event(saturated, time, labels, "friction limit reached")
    if lift_off != "none":
        warnings.warn(f"tyre lift-off: {lift_off}", VbiWarning, stacklevel=3)
    if saturation != "none":
        modelled = traffic.per_contact(vehicles, "longitudinal_forces") == "model"
        if (saturated & modelled).any():
            warnings.warn(f"wheel saturation: {saturation}", VbiWarning, stacklevel=3)
    if len(kinds) == 1:
        (contact_model,) = kinds
    else:
        contact_model = ", ".join(f"{p.label}: {p.entry['tyres']['contact']}" for p in vehicles.participants)
    return {
        "lift_off": lift_off,
        "saturation": saturation,
        "contact_model": contact_model,
        "airborne_time": airborne.sum(axis=0) * dt if airborne.any() else np.zeros(airborne.shape[1]),
    }


#: Relative change of a peak at half the time step above which a run is flagged.
CONVERGENCE_TOLERANCE = 0.01


#: Steps per period of the highest frequency the outputs carry, for :func:`automatic_time_step`:
#: Newmark (``direct``, ``inter_history``) shortens a period by ~(pi^2 / 12)(dt / T)^2, so 20
#: steps keep it within 0.2 %; ``modal`` steps the modes exactly and needs only the vehicle's.
STEPS_PER_PERIOD = {"direct": 20, "inter_history": 20, "modal": 10}


def automatic_time_step(case: dict) -> float:
    """The default ``solver.time_step`` [s]: the largest of 5, 2, 1 ms x 10^-k that resolves,
    with :data:`STEPS_PER_PERIOD` steps a period, the frequencies the outputs carry.

    Those are the deck's acceleration band, ``max(30 Hz, 1.5 f1, f3)`` (EN 1990 A2.4.4.2.1(4),
    :func:`acceleration_band`), and on a road generated in the run (``road.profile: iso8608``)
    what the tyres feel, ``v_max n2`` (the highest speed of any vehicle over the run times the
    profile's upper cut-off ``road.band[1]``); a profile file adds no term (the workflow's shared
    realisations: the sweep's roughest corners measured converged at the deck's step). Never
    above the paper's 5 ms. Measured (issue 11 note): every output of
    the paper's damped cases within 1 % of dt -> 0 at the default.
    """
    bridge = bridge_from_case(case["bridge"])
    frequency = acceleration_band(bridge)
    road = case["road"]
    if road["profile"] == "iso8608":
        top_speed = 0.0
        for entry in traffic.entries(case):
            motion = entry["motion"]
            travel = (
                motion["end_position"] * bridge.length + road["approach_length"] - motion["start_position"]
            )
            top_speed = max(
                top_speed,
                np.sqrt(motion["speed"] ** 2 + 2 * max(motion["acceleration"], 0.0) * max(travel, 0.0)),
            )
        frequency = max(frequency, top_speed * road["band"][1])
    limit = min(0.005, 1.0 / (STEPS_PER_PERIOD[case["solver"]["method"]] * frequency))
    decade = 10.0 ** np.floor(np.log10(limit))
    return float(max(m * decade for m in (1, 2, 5) if m * decade <= limit * (1 + 1e-9)))


@functools.lru_cache(maxsize=32)
def bending_frequencies(bridge: Bridge) -> np.ndarray:
    """The deck's first three vertical bending frequencies [Hz], solved once per bridge."""
    return bridge.bending_frequencies(3)


def acceleration_band(bridge: Bridge) -> float:
    """The deck's acceleration band [Hz]: the larger of 30 Hz, 1.5 f1 and f3 (EN 1990 A2.4.4.2.1(4))."""
    f = bending_frequencies(bridge)
    return float(max(30.0, 1.5 * f[0], f[-1]))


#: Fewer steps than this a period of the deck's first bending mode or of the vehicles' highest
#: mode (on a rigid road) and a given ``solver.time_step`` is warned about as coarse.
COARSE_STEPS_PER_PERIOD = 10


def warn_coarse_time_step(case: dict) -> None:
    """Warn when ``solver.time_step`` gives fewer than :data:`COARSE_STEPS_PER_PERIOD` steps a
    period of the deck's first bending mode or of the vehicles' highest natural frequency."""
    dt = case["solver"]["time_step"]
    bridge = bridge_from_case(case["bridge"])
    checks = [("the deck's first bending mode", float(bending_frequencies(bridge)[0]))]
    for label, model in traffic.models_of(case):
        if model.n_dof:
            name = f"{label}'s highest mode" if traffic.is_labelled(case) else "the vehicle's highest mode"
            checks.append((name, float(model.natural_frequencies()[-1])))
    for name, frequency in checks:
        steps = 1.0 / (dt * frequency)
        if steps < COARSE_STEPS_PER_PERIOD:
            warnings.warn(
                f"solver.time_step = {dt:g} s is coarse: {steps:.1f} steps a period of {name} "
                f"({frequency:.3g} Hz), fewer than {COARSE_STEPS_PER_PERIOD}; the results are not "
                "converged (leave solver.time_step out to have it chosen)",
                VbiWarning,
                stacklevel=4,
            )


def with_time_step(case: dict) -> dict:
    """The case with its ``solver.time_step`` chosen (:func:`automatic_time_step`) if left at null."""
    if case["solver"]["time_step"] is not None:
        return case
    chosen = dict(case, solver=dict(case["solver"]))
    chosen["solver"]["time_step"] = automatic_time_step(case)
    return chosen


def run_validated(case: dict, peaks_only: bool = False) -> Run:
    """:func:`run` for a case that :func:`vbi.load_case` has already validated and completed.

    A ``solver.time_step`` left at null is chosen first (:func:`automatic_time_step`; the
    ``case`` attribute then holds the chosen value and ``time_step_choice`` says so). With
    ``solver.check_convergence`` the case is run again at half the time step and the
    largest relative change of each response's peak is recorded (:func:`convergence`).
    ``peaks_only`` (:func:`finish_run`) does not apply to a case that checks its convergence.
    """
    automatic, case = _stepped(case)
    result = _run_once(case, peaks_only and not case["solver"]["check_convergence"])
    result.attrs["time_step_choice"] = time_step_choice(automatic)
    if case["solver"]["check_convergence"]:
        finer = json.loads(json.dumps(case))
        finer["solver"].update(time_step=case["solver"]["time_step"] / 2, check_convergence=False)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", VbiWarning)  # the same events, reported once
            changes = convergence(result.data, _run_once(finer).data)
        worst = max(changes, key=changes.get)
        result.attrs["convergence"] = json.dumps(changes, sort_keys=True)
        result.attrs["convergence_worst"] = f"{worst}: {100 * changes[worst]:.3g} %"
        if changes[worst] > CONVERGENCE_TOLERANCE:
            warnings.warn(
                f"not converged at solver.time_step = {case['solver']['time_step']:g} s: the peak of "
                f"{worst} changes by {100 * changes[worst]:.3g} % at half the step "
                f"({sum(v > CONVERGENCE_TOLERANCE for v in changes.values())} response(s) above 1 %)",
                VbiWarning,
                stacklevel=2,
            )
    return result


def _stepped(case: dict) -> tuple[bool, dict]:
    """Whether the case's time step is to be chosen, and the case with it chosen (a given
    step is checked against the outputs' frequencies, :func:`warn_coarse_time_step`)."""
    automatic = case["solver"]["time_step"] is None
    case = with_time_step(case)
    if not automatic:
        warn_coarse_time_step(case)
    return automatic, case


#: Cases :func:`run_many` prepares at a time: their set-ups are held until their lanes have run.
WINDOW = 64


def run_many(cases: Iterable[dict], peaks_only: bool = False) -> Iterator[tuple[Run, list]]:
    """:func:`run_validated` of each validated case, in input order, with the warnings it raised.

    Yields ``(run, caught)``: the :class:`Run` and the warnings (``warnings.WarningMessage``)
    raised while it ran, recorded rather than shown. Cases that share a deck and a time step
    and that the batched kernel takes (``direct`` with a vehicle that has DOFs, a Newmark deck
    of at most :data:`vbi.solver.INVERSE_DOFS` DOFs, no ``check_convergence``) are advanced
    :data:`vbi.ensemble.LANES` at a time (:func:`vbi.ensemble.solve_direct_many`), the others
    one by one; either way each run is bit for bit what :func:`run_validated` returns. A group
    whose batched solve raises an error or a warning is run one by one instead, so that both
    reach the case they belong to. An error of a case (a contact set that does not settle,
    say) is raised when its turn comes, after the warnings it raised before it are shown.
    With ``peaks_only``, consecutive cases that differ only in their road and deck damping
    share their kinematics and shape weights (:class:`MotionCache`; :func:`fastest_order`
    puts them together).
    """
    cases = iter(cases)
    shared = MotionCache() if peaks_only else None  # no run's arrays reach a user's dataset
    while window := list(itertools.islice(cases, WINDOW)):
        prepared = [_prepared(case, shared) for case in window]
        solved = _solved_in_lanes(prepared, peaks_only)
        for case, entry, result in zip(window, prepared, solved, strict=True):
            if entry is None:  # modal, inter_history, check_convergence: run_validated's own path
                yield _recorded(run_validated, case, peaks_only)
                continue
            if isinstance(entry, _Failed):
                show(entry.caught)
                raise entry.error
            caught = entry.caught
            if result is None:
                result, solving = _recorded(_solved, entry.setup, shown=caught)
                caught = caught + solving
            elif isinstance(result, BaseException):
                show(caught)
                raise result
            run, finishing = _recorded(finish_run, entry.setup, result, peaks_only, shown=caught)
            run.attrs["time_step_choice"] = time_step_choice(entry.automatic)
            yield run, caught + finishing


def _solved_in_lanes(prepared: list, peaks_only: bool = False) -> list:
    """The batched solutions of the window's cases that run in lanes, ``None`` for the others:
    a :class:`vbi.solver.CoupledResult` or the case's :class:`vbi.solver.ContactError`. With
    ``peaks_only`` the deck's histories are kept at the DOFs of the midspan deflection alone,
    all that :func:`_peak_inputs` reads of them (the solution is the same)."""
    from vbi import ensemble

    groups: dict = {}
    for position, entry in enumerate(prepared):
        if isinstance(entry, _Prepared) and entry.laned:
            setup = entry.setup
            key = (id(setup.prepared.bending), setup.vehicle.n_dof, setup.vehicle.n_contact)
            groups.setdefault(key, []).append(position)
    solved: list = [None] * len(prepared)
    for positions in groups.values():
        setups = [prepared[p].setup for p in positions]
        problems = [(s.vehicle, s.contacts, s.forcing, s.unilateral) for s in setups]
        deck = setups[0].prepared
        keep = np.flatnonzero(deck.midspan) if peaks_only else deck.static_dofs
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # a warning here could not be told to its case
                results = ensemble.solve_direct_many(deck.bending, problems, keep)
        except Exception:  # the group runs one by one: each case's error and warnings its own
            continue
        for position, result in zip(positions, results, strict=True):
            solved[position] = result
    return solved


@dataclass(frozen=True)
class _Prepared:
    """A direct case :func:`run_many` has prepared: its set-up, whether its step was chosen,
    the warnings its preparation raised, and whether the batched kernel takes it."""

    setup: Setup
    automatic: bool
    caught: list
    laned: bool


@dataclass(frozen=True)
class _Failed:
    """A case whose preparation raised ``error``, after the warnings ``caught``."""

    error: Exception
    caught: list


def fastest_order(cases: list[dict]) -> list[int]:
    """The order in which :func:`run_many` runs the validated ``cases`` fastest with
    ``peaks_only``: those on one deck (damping included) together, and on each deck those of
    one motion (:meth:`MotionCache.key`) together, decks and motions in the order they first
    come. Each lane group then holds cases of one length (no lane idles while a longer case
    runs on; a study's neighbouring motions are close in length) and each motion's set-up is
    computed once per deck. The numbers do not depend on the order; a caller puts the results
    back in its own."""
    decks: dict = {}
    motions: dict = {}
    keys = [
        (
            decks.setdefault(fingerprint(case["bridge"]), len(decks)),
            motions.setdefault(MotionCache.key(case), len(motions)),
        )
        for case in cases
    ]
    return sorted(range(len(cases)), key=keys.__getitem__)


def run_many_positioned(cases: list[dict], peaks_only: bool = False) -> Iterator[tuple[int, Run, list]]:
    """:func:`run_many` of the validated ``cases``, yielding ``(position in cases, run, caught)``:
    with ``peaks_only`` in :func:`fastest_order`, else in input order. For callers that keep a
    small row per case and put the rows back in input order themselves."""
    order = fastest_order(cases) if peaks_only else list(range(len(cases)))
    runs = run_many([cases[i] for i in order], peaks_only=peaks_only)
    for position, (run, caught) in zip(order, runs, strict=True):
        yield position, run, caught


def _prepared(case: dict, shared: MotionCache | None = None):
    """A :class:`_Prepared` direct case, ``None`` for a case :func:`run_validated` runs, or the
    :class:`_Failed` preparation (its motion set-up from ``shared``, :func:`prepare_run`)."""
    from vbi import ensemble

    settings = case["solver"]
    if settings["method"] != "direct" or settings["check_convergence"]:
        return None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            automatic, stepped = _stepped(case)
            setup = prepare_run(stepped, shared)
        except Exception as error:  # raised in its turn, after the cases before it
            return _Failed(error, list(caught))
    laned = setup.vehicle.n_dof > 0 and ensemble.lanes_apply(setup.prepared.bending)
    return _Prepared(setup, automatic, list(caught), laned)


def _recorded(function, *args, shown: list = ()):
    """``(function(*args), the warnings it raised)``, recorded; if it raises, the warnings
    ``shown`` and those it raised are shown first, then its error propagates."""
    error = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            return function(*args), list(caught)
        except Exception as raised:
            error = raised
    show([*shown, *caught])
    raise error


def show(caught: list) -> None:
    """Show recorded warnings as :func:`warnings.warn` showed them where they were raised:
    under their module's name and warning registry, so that filters by module and "once per
    place" apply to them as to a run's own warnings."""
    for warning in caught:
        module = _module_of(warning.filename)
        registry = vars(sys.modules[module]).setdefault("__warningregistry__", {}) if module else None
        warnings.warn_explicit(
            warning.message, warning.category, warning.filename, warning.lineno, module, registry
        )


@functools.lru_cache(maxsize=64)
def _module_of(filename: str) -> str | None:
    """The name of the loaded module whose file is ``filename``, ``None`` if none is."""
    for name, module in list(sys.modules.items()):
        if getattr(module, "__file__", None) == filename:
            return name
    return None


def time_step_choice(automatic: bool) -> str:
    """The ``time_step_choice`` attribute: whether ``solver.time_step`` was chosen or given."""
    return "automatic (vbi.simulation.automatic_time_step)" if automatic else "given (solver.time_step)"


def convergence(coarse: dict, fine: dict) -> dict[str, float]:
    """Largest relative change of each response's peak between two runs of a case [1].

    Every float history on ``time`` except the kinematics and the static responses is
    compared by ``max |x|`` over the run, per contact, section or support, relative to the
    finer run's peak; responses whose peak is below 1e-12 (SI units: zero but for round-off)
    are left out.
    """
    # kinematics are given, not computed; the contact-point response has a spike where a
    # contact crosses a deck end (the deck's slope makes its velocity jump) whose height grows
    # as 1 / dt, so its peak converges to no value; the noisy copies follow their signals
    skip = {"time", "x_front", "x_over_L", "speed", "longitudinal_acceleration", "contact_position",
            "contact_point_response"}  # fmt: skip
    changes = {}
    for name, values in fine.items():
        dims = io.RESULT_VARIABLES[name].dims
        if name in skip or name.startswith(("static_", "measured_")) or dims[:1] != ("time",):
            continue
        if np.asarray(values).dtype.kind != "f":
            continue
        reference = np.nanmax(np.abs(np.asarray(values, dtype=float)), axis=0)
        peak = np.nanmax(np.abs(np.asarray(coarse[name], dtype=float)), axis=0)
        # a response that is zero but for round-off (roll on a symmetric road) has no peak to converge
        change = np.abs(peak - reference) / np.where(reference > 1e-12, reference, np.nan)
        if np.isfinite(change).any():
            changes[name] = float(np.nanmax(change))
    return changes


@dataclass(frozen=True)
class Setup:
    """A validated case made ready for its solver: the models, the kinematics and the solver's inputs.

    :func:`prepare_run` builds it; :func:`_solve_vertical` solves it; :func:`finish_run` turns
    the solution into a :class:`Run`.
    """

    case: dict
    bridge: Bridge
    vehicles: Traffic
    motion: traffic.Kinematics
    road: Road
    prepared: PreparedBridge
    weights: dict
    contacts: solver.Contacts
    unilateral: np.ndarray
    forcing: solver.VehicleForcing
    axial_weights: tuple  # free axial DOFs and weights of the contacts (:meth:`Bridge.field_weights`)

    @property
    def vehicle(self):
        """The vehicles as one block-diagonal model (:func:`vbi.traffic.combine`)."""
        return self.vehicles.vehicle


def prepare_run(case: dict, shared: MotionCache | None = None) -> Setup:
    """The models, kinematics, road and solver inputs of a validated case at its time step.

    With ``shared``, the part of the set-up its motion alone fixes (:class:`Moving`) is taken
    from there when the case before had the same (:class:`MotionCache`).
    """
    bridge = bridge_from_case(case["bridge"])
    moving = shared.moving(case, bridge) if shared is not None else _moving(case, bridge)
    vehicles, motion = moving.vehicles, moving.motion
    road = build_road(case["road"], vehicles.vehicle, motion.positions, moving.footprint, moving.groups)
    return Setup(
        case=case,
        bridge=bridge,
        vehicles=vehicles,
        motion=motion,
        road=road,
        prepared=prepare_bridge(bridge, case["solver"]["time_step"]),
        weights=moving.weights,
        contacts=_contacts(moving.bending_weights, road, motion.velocity),
        unilateral=moving.unilateral,
        forcing=moving.forcing,
        axial_weights=moving.axial_weights,
    )


@dataclass(frozen=True)
class Moving:
    """What a case's vehicles, motion, time step and deck geometry fix, whatever its road and
    deck damping: the kinematics, each contact's shape weights on both fields, the vehicles'
    forcing. :func:`prepare_run` reads it; the peaks-only cases of a sweep share it."""

    vehicles: Traffic
    motion: traffic.Kinematics
    footprint: np.ndarray
    groups: list
    weights: dict  # global DOFs, weights, slopes and on-deck mask by field (:meth:`Bridge.field_weights`)
    bending_weights: tuple  # free bending DOFs, weights and slopes (:meth:`Bridge.field_weights`)
    axial_weights: tuple
    unilateral: np.ndarray
    forcing: solver.VehicleForcing


def _moving(case: dict, bridge: Bridge) -> Moving:
    """The :class:`Moving` of a validated case (at its time step) on its deck ``bridge``."""
    vehicles = traffic.traffic_from_case(case, bridge.length)
    motion = traffic.kinematics(case, vehicles, bridge.length)
    weights, free = bridge.field_weights(motion.positions)
    return Moving(
        vehicles=vehicles,
        motion=motion,
        footprint=traffic.per_contact(vehicles, "footprint_length").astype(float),
        groups=[p.contacts for p in vehicles.participants],
        weights=weights,
        bending_weights=free["bending"],
        axial_weights=free["axial"],
        unilateral=traffic.per_contact(vehicles, "contact") == "unilateral",
        forcing=traffic.forcing(vehicles, motion),
    )


class MotionCache:
    """The :class:`Moving` set-up of the last motion run, by what fixes it: the case without its
    road (but for the approach length, which sets the time grid) and without the deck's
    damping ratio.

    Cases run in :func:`fastest_order` come motion by motion, so a sweep over roads and
    dampings at a few speeds and accelerations computes each motion's kinematics and shape
    weights once per deck. The cases that share the set-up share its arrays, which nothing
    downstream writes into; the warnings its computation raised are raised again for every
    case that reads it.
    """

    def __init__(self):
        self._key: bytes | None = None
        self._entry: tuple = ()

    @staticmethod
    def key(case: dict) -> bytes:
        """What the motion set-up of ``case`` depends on (:func:`vbi.case.fingerprint`)."""
        bridge = {k: v for k, v in case["bridge"].items() if k != "damping_ratio"}
        fixed = {k: v for k, v in case.items() if k not in ("road", "bridge")}
        return fingerprint([fixed, bridge, case["road"]["approach_length"]])

    def moving(self, case: dict, bridge: Bridge) -> Moving:
        """The :class:`Moving` of ``case`` on ``bridge``, computed unless the last case gave it."""
        key = self.key(case)
        if key != self._key:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    moving = _moving(case, bridge)
                except Exception:
                    show(caught)
                    raise
            self._key, self._entry = key, (moving, list(caught))
        show(self._entry[1])  # as where they were first raised (module filters apply)
        return self._entry[0]


def _run_once(case: dict, peaks_only: bool = False) -> Run:
    """One run of a validated case at its time step (:func:`run_validated`'s body)."""
    setup = prepare_run(case)
    return finish_run(setup, _solved(setup), peaks_only)


def _solved(setup: Setup) -> solver.CoupledResult:
    """The coupled solution of a prepared case, one case alone (:func:`_solve_vertical`)."""
    return _solve_vertical(
        setup.case, setup.prepared, setup.vehicle, setup.contacts, setup.forcing, setup.unilateral
    )


def finish_run(setup: Setup, result: solver.CoupledResult, peaks_only: bool = False) -> Run:
    """The :class:`Run` of a solved :class:`Setup`: tyre forces, the axial pass, every output.

    With ``peaks_only`` the run holds only what a study's peak table reads
    (:func:`vbi.study.peaks`; :data:`PEAK_INPUTS`), computed as for the full run, so its peaks
    are the same numbers: sweeps that keep no histories skip the rest.
    """
    case, bridge, vehicles, motion, road = setup.case, setup.bridge, setup.vehicles, setup.motion, setup.road
    vehicle, prepared, weights, contacts = setup.vehicle, setup.prepared, setup.weights, setup.contacts
    loads_on_vehicle = setup.forcing
    normal_load = vehicle.static_loads + result.spring_force
    longitudinal, saturated = traffic.longitudinal(vehicles, motion, normal_load)
    along_x = longitudinal * np.concatenate(  # on the vehicle, + along x
        [np.full(p.model.n_contact, p.direction) for p in vehicles.participants]
    )
    axial_contacts = _contacts(setup.axial_weights, road, motion.velocity)
    on_deck = weights["bending"][3]
    # the deck carries the opposite of the tyres' force on the vehicle; its axial modes are
    # integrated exactly (their exit transient is too fast for Newmark at the bending step)
    axial_history = prepared.axial.response(
        axial_contacts, along_x, on_deck, motion.positions, prepared.axial_ends, prepared.axial_read
    )
    loads = DeckLoads(normal_load, -along_x, *weights["bending"][:2], *weights["axial"][:2])
    if peaks_only:  # of the vehicles' histories the peak table reads the body's acceleration
        per_vehicle = _body_outputs(vehicles, result, motion.time.size, only="body_acceleration")
    else:
        per_vehicle = {
            "x_front": motion.x_front,
            "x_over_L": motion.x_front / bridge.length,
            "speed": motion.speed,
            "longitudinal_acceleration": motion.acceleration,
            **_body_outputs(vehicles, result, motion.time.size),
        }
    if len(vehicles.participants) == 1:  # one vehicle keeps the shapes of the first wave
        per_vehicle = {name: values[:, 0] for name, values in per_vehicle.items()}
    else:
        per_vehicle["vehicle_label"] = np.array(vehicles.labels, dtype=str)
    events = _events(vehicles, motion.time, normal_load, saturated, result.airborne, setup.unilateral)
    if peaks_only:
        return _peak_inputs(setup, result, axial_history, loads, per_vehicle, normal_load, saturated, events)
    labels = {"contact_vehicle": vehicles.contact_vehicle} if vehicles.labelled else {}
    data = {
        "time": motion.time,
        **per_vehicle,
        "contact_position": motion.positions,
        "contact_force": normal_load,
        "contact_longitudinal_force": longitudinal,
        "on_deck": on_deck,
        "saturated": saturated,
        "airborne": result.airborne,
        "static_contact_force": vehicle.static_loads,
        **vehicle_side_outputs(vehicle, result, loads_on_vehicle, motion.time, result.deck),
        "contact_label": np.array(vehicle.labels, dtype=str),
        **labels,
        **_deck_outputs(prepared, contacts, result, axial_history, loads, vehicle.static_loads),
    }
    attrs = {
        **_attributes(case, bridge, vehicles, prepared, road, result),
        "static_midspan_deflection": float(np.max(-data["static_section_displacement"][:, 0])),
        **events,
    }
    if "measurement" in case:
        data.update(measured(data, case["measurement"]))
        attrs["measurement"] = json.dumps(case["measurement"], sort_keys=True)
    return Run(data, attrs, _midspan_names(bridge.span_lengths.size))


#: What :func:`finish_run` keeps with ``peaks_only``: the variables and attributes the peak
#: table reads (:func:`vbi.study.peaks`).
PEAK_INPUTS = (
    "midspan_displacement", "midspan_acceleration", "body_acceleration", "hinge_horizontal_reaction",
    "contact_force", "static_contact_force", "on_deck", "saturated",
)  # fmt: skip


def _peak_inputs(
    setup: Setup, result, axial_history, loads, per_vehicle, normal_load, saturated, events
) -> Run:
    """:func:`finish_run`'s ``peaks_only`` run: :data:`PEAK_INPUTS` and the attributes peaks read."""
    prepared, bridge = setup.prepared, setup.bridge
    reactions = support_reactions(bridge, {"axial": axial_history}, loads, {"axial": prepared.axial_read})
    data = {
        "time": setup.motion.time,
        "midspan_displacement": result.bridge[0] @ prepared.midspan[result.dofs],
        "midspan_acceleration": result.bridge[2] @ prepared.midspan[result.dofs],
        "body_acceleration": per_vehicle["body_acceleration"],
        "hinge_horizontal_reaction": reactions["support_horizontal_reaction"].sum(axis=1),
        "contact_force": normal_load,
        "static_contact_force": setup.vehicle.static_loads,
        "on_deck": setup.weights["bending"][3],
        "saturated": saturated,
    }
    attrs = {
        "static_midspan_deflection": largest_static_midspan_deflection(
            prepared, setup.contacts, setup.vehicle.static_loads
        ),
        "natural_frequencies": np.array([mode.frequency for mode in prepared.modes]),
        "natural_frequency_kinds": [mode.kind for mode in prepared.modes],
        **events,
    }
    return Run(data, attrs)


def largest_static_midspan_deflection(
    prepared: PreparedBridge, contacts: solver.Contacts, static_loads
) -> float:
    """The largest downward midspan deflection (span 1) of the static axle loads over the run [m]:
    :func:`static_responses`' first section displacement, from its one row of ``K^-1``."""
    plan = prepared.bridge.recovery
    row = int(np.searchsorted(prepared.static_dofs, plan.section_w[0]))
    load = np.empty(contacts.road.shape)
    load[:] = static_loads
    displacement = solver.influence_sum(
        prepared.static_rows[row : row + 1], contacts.index, contacts.values, load
    )
    return float(np.max(-displacement[:, 0])) if plan.section_w[0] >= 0 else 0.0


def _deck_outputs(
    prepared, contacts, result: solver.CoupledResult, axial_history, loads: DeckLoads, static_loads
) -> dict:
    """Midspan, section and support histories of the deck, and their static counterparts.

    Section ``span1_mid`` comes first (:meth:`Bridge.output_positions`), so
    ``static_section_displacement[:, 0]`` is the static midspan deflection.
    """
    bridge = prepared.bridge
    bending_history, dofs = result.bridge, result.dofs
    midspan = [history @ prepared.midspan[dofs] for history in bending_history]
    reactions = support_reactions(
        bridge,
        {"bending": bending_history, "axial": axial_history},
        loads,
        {"bending": dofs, "axial": prepared.axial_read},
    )
    static = DeckLoads(  # the static loads where the contacts are (dataclasses.replace: 10x slower)
        np.broadcast_to(static_loads, loads.vertical.shape), loads.axial, loads.bending_index,
        loads.bending_values, loads.axial_index, loads.axial_values,
    )  # fmt: skip
    sections = bridge.output_sections
    return {
        "midspan_displacement": midspan[0],
        "midspan_velocity": midspan[1],
        "midspan_acceleration": midspan[2],
        "hinge_horizontal_reaction": reactions["support_horizontal_reaction"].sum(axis=1),
        **section_responses(bridge, bending_history, loads, dofs),
        **reactions,
        **static_responses(prepared, contacts, static),
        "section_x": np.array([s.x for s in sections]),
        "section_label": np.array([s.label for s in sections], dtype=str),
        "support_x": bridge.support_x,
        "support_label": np.array([f"support{j + 1}" for j in range(bridge.support_x.size)], dtype=str),
    }


def _attributes(case: dict, bridge: Bridge, vehicles: Traffic, prepared, road: Road, result) -> dict:
    """The run's global attributes: the case, the models, the solver's outcome, the modes."""
    n_spans = bridge.span_lengths.size
    deck = f"a {bridge.length:g} m span" if n_spans == 1 else f"a {n_spans}-span {bridge.length:g} m deck"
    models = [p.model.name for p in vehicles.participants]
    if vehicles.labelled:
        names = ", ".join(f"{p.label} ({p.model.name})" for p in vehicles.participants)
        model = ", ".join(f"{p.label}: {p.model.name}" for p in vehicles.participants)
    else:
        names = model = models[0]
    return {
        "title": case.get("title") or f"vbi {names} on {deck}",
        "case": json.dumps(case, sort_keys=True),
        "vehicle_model": model,
        "road": road.description,
        "solver_method": case["solver"]["method"],
        "solver_iterations": int(result.iterations),
        "solver_residual": float(result.residual),
        **_modal_attributes(case, bridge),
        "natural_frequencies": np.array([mode.frequency for mode in prepared.modes]),
        "natural_frequency_kinds": [mode.kind for mode in prepared.modes],
        "deck_length": bridge.length,
        "spans": bridge.span_lengths,
        **_friction_attributes(vehicles),
        "comment": (
            "z up (deflections under load are negative); x along travel from the first support; "
            "t = 0 when the front axle reaches the deck; x_over_L is over the deck length (sum of the "
            "spans); midspan_* are at the midspan of span 1; static_midspan_deflection [m] is the "
            "largest downward midspan deflection of the static axle loads over the run; "
            "static_* variables are the deck's static response to the static axle loads at the "
            "same positions; friction limits [m s-2] from the static wheel loads at the entry speed "
            "(eqs. 21, 25), friction_limit_speed [m s-1] (eq. 23)"
        ),
    }


def _modal_attributes(case: dict, bridge: Bridge) -> dict:
    if case["solver"]["method"] != "modal":
        return {}
    modes = _modes_of(case, bridge)
    return {
        "solver_modes": int(modes.omega.size),
        "solver_highest_mode_frequency": float(modes.omega[-1] / (2 * np.pi)),
    }


def _midspan_names(n_spans: int) -> dict:
    """On several spans, ``midspan_*`` are at the midspan of span 1 and their long_name says so."""
    if n_spans == 1:
        return {}
    return {
        f"midspan_{quantity}": {"long_name": f"vertical {quantity} at midspan of span 1 (up)"}
        for quantity in ("displacement", "velocity", "acceleration")
    }


def _friction_attributes(vehicles: Traffic) -> dict:
    """``friction_limit_*`` of the one vehicle, or with several a list in vehicle order and
    ``friction_limits``: the same keyed by vehicle label (JSON)."""
    limits = {p.label: traffic.friction_limits(p) for p in vehicles.participants}
    keys = {"acceleration": "friction_limit_acceleration", "braking": "friction_limit_braking",
            "front_wheel_speed": "friction_limit_speed"}  # fmt: skip
    if len(limits) == 1:
        (only,) = limits.values()
        return {name: only[key] for key, name in keys.items()}
    return {
        **{name: np.array([lim[key] for lim in limits.values()]) for key, name in keys.items()},
        "friction_limits": json.dumps(limits, sort_keys=True),
    }


def friction_limits(case: dict) -> dict[str, float]:
    """Friction limits of a validated one-vehicle case from its static wheel loads at the entry speed.

    Returns eq. (25)'s ``acceleration``, eq. (21)'s ``braking`` (magnitude) [m/s^2] and
    eq. (23)'s ``front_wheel_speed`` [m/s]; see :func:`vbi.tyres.friction_limits`. For a
    case with a ``vehicles`` list, :func:`vbi.traffic.friction_limits` gives each vehicle's.
    """
    bridge = bridge_from_case(case["bridge"])
    return traffic.friction_limits(traffic.traffic_from_case(case, bridge.length).participants[0])
