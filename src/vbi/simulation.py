"""The orchestrator: one validated case in, one self-describing ``xarray.Dataset`` out.

Data flows one way (style.md): case -> bridge, vehicle, motion and road objects -> the
time grid and contact kinematics -> the coupled solver (``vbi.solver``) -> the longitudinal
tyre forces (``vbi.tyres``) and the axial pass -> the dataset (``vbi.io``).
Positions are measured along the road with the deck from ``x = 0`` to ``x = L``; ``t = 0``
is the front axle's entry. The run starts at ``t <= 0`` (the approach) with the vehicle in
static equilibrium on the road under its wheels and the bridge at rest.

Problems the run reveals are not hidden: a tyre whose compressive load goes negative
(it has left the deck or road: the linear contact of the paper would then pull the deck
up) and a wheel at its friction limit emit a :class:`VbiWarning` and are recorded in the
result's attributes (``lift_off``, ``saturation``) and variables (``saturated``).
"""

from __future__ import annotations

import functools
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from vbi import io, roughness, solver, tyres
from vbi.bridge import Bridge, bridge_from_case
from vbi.case import CaseError, load_case
from vbi.motion import Motion
from vbi.vehicle import VehicleModel, vehicle_from_case


@dataclass(frozen=True)
class PreparedBridge:
    """What a bridge and a time step fix for every run: factored systems, modes, influence line."""

    bending: solver.NewmarkSystem
    axial: solver.NewmarkSystem
    midspan: np.ndarray  # weights of the bending DOFs giving the midspan deflection
    influence: np.ndarray  # static midspan deflection per unit load at each bending DOF [m/N]
    modes: tuple


@functools.lru_cache(maxsize=32)
def prepare_bridge(bridge: Bridge, dt: float) -> PreparedBridge:
    """Factor the bridge's Newmark systems once for all runs that share ``bridge`` and ``dt``."""
    bending, axial = bridge.bending, bridge.axial
    index, values, _ = bridge.interpolation(np.array([bridge.span / 2.0]))
    midspan = np.zeros(bending.stiffness.shape[0])
    midspan[index[0][index[0] >= 0]] = values[0][index[0] >= 0]
    stiffness_factor = solver.band_cholesky(bending.band(bending.stiffness))
    return PreparedBridge(
        bending=solver.NewmarkSystem.from_matrices(
            bending.mass, bending.damping, bending.stiffness, bending.bandwidth, dt
        ),
        axial=solver.NewmarkSystem.from_matrices(
            axial.mass, axial.damping, axial.stiffness, axial.bandwidth, dt
        ),
        midspan=midspan,
        influence=solver.band_solve(stiffness_factor, midspan),
        modes=tuple(bridge.modes(6)),
    )


class VbiWarning(UserWarning):
    """Something in a run an engineer must know about (lift-off, friction saturation)."""


@dataclass(frozen=True)
class Road:
    """Elevation and slope of the road under each contact (nt, nc) [m], [1]."""

    elevation: np.ndarray
    slope: np.ndarray
    description: str


def _road_extent(vehicle: VehicleModel, x_front: np.ndarray) -> tuple[float, float]:
    """Road range that the run covers, rounded out so that cases of a study share it [m]."""
    start = float(x_front[0] + vehicle.axle_offsets.min())
    end = float(x_front[-1])
    return 10.0 * np.floor(start / 10.0 - 0.5), 50.0 * np.ceil(end / 50.0 + 0.1)


@functools.lru_cache(maxsize=8)
def _read_profile(path: str, modified: int) -> roughness.RoadProfile:
    """A profile file, read once per batch of cases that share it (keyed by its mtime too)."""
    return roughness.read_profile(path)


def _track_of(profile: roughness.RoadProfile, vehicle: VehicleModel) -> list[int]:
    """The track each contact rides: the nearest in lateral offset (warns if it is off by > 1 cm)."""
    tracks = [profile.nearest_track(offset) for offset in vehicle.lateral_offsets]
    offsets = np.asarray(profile.track_offset)[tracks]
    worst = int(np.argmax(np.abs(offsets - vehicle.lateral_offsets)))
    if abs(offsets[worst] - vehicle.lateral_offsets[worst]) > 0.01 and np.ptp(vehicle.lateral_offsets) > 0:
        warnings.warn(
            f"contact {vehicle.labels[worst]} at lateral offset {vehicle.lateral_offsets[worst]:g} m "
            f"rides the road track at {offsets[worst]:g} m "
            "(set road.track_spacing to the vehicle's wheel spacing)",
            VbiWarning,
            stacklevel=3,
        )
    return tracks


def build_road(section: dict, vehicle: VehicleModel, positions: np.ndarray, x_front: np.ndarray) -> Road:
    """Road elevation and slope under every contact at every step.

    ``smooth`` is flat; ``iso8608`` generates the realisation of the case's seed over a
    range rounded to whole 10 m / 50 m so cases of a study see the same road; ``file``
    reads a profile written by ``vbi roughness``. Each contact rides the track nearest its
    lateral offset.
    """
    if section["profile"] == "smooth":
        zero = np.zeros_like(positions)
        return Road(zero, zero, "smooth")
    if section["profile"] == "file":
        try:
            profile = _read_profile(section["path"], Path(section["path"]).stat().st_mtime_ns)
        except FileNotFoundError:
            raise CaseError(
                f"road.path: got {section['path']!r}, expected an existing profile file"
            ) from None
        description = f"file {section['path']}"
    else:
        start, end = _road_extent(vehicle, x_front)
        n_tracks = 2 if np.ptp(vehicle.lateral_offsets) > 0 else 1
        profile = roughness.profile_from_settings(
            section, x_start=start, length=end - start, n_tracks=n_tracks
        )
        label = "custom" if section["gd_n0"] is not None else section["class"]
        description = f"ISO 8608 class {label}, seed {section['seed']}"
    elevation = np.zeros_like(positions)
    slope = np.zeros_like(positions)
    try:
        for contact, track in enumerate(_track_of(profile, vehicle)):
            elevation[:, contact], slope[:, contact] = profile.evaluate(track, positions[:, contact])
    except roughness.RoadProfileError as error:
        raise CaseError(f"road: {error}") from None
    return Road(elevation, slope, description)


def _contacts(bridge: Bridge, positions: np.ndarray, road: Road, speed: np.ndarray, field: str):
    index, values, slopes = bridge.interpolation(positions, field)
    return solver.Contacts(
        np.ascontiguousarray(index),
        np.ascontiguousarray(values),
        np.ascontiguousarray(slopes),
        np.ascontiguousarray(road.elevation),
        np.ascontiguousarray(road.slope),
        np.ascontiguousarray(speed),
    )


def _hinge_reaction(bridge: Bridge, axial_history: np.ndarray, positions, deck_force) -> np.ndarray:
    """Horizontal force of the hinge on the beam, + direction of travel [N].

    From the hinge row of the unconstrained axial equations, ``R = M_0. a + C_0. v + K_0. u - f_0``,
    with ``f_0`` the share of the deck loads on the hinge node.
    """
    sub = bridge.axial
    u, v, a = (np.concatenate([np.zeros((h.shape[0], 1)), h], axis=1) for h in axial_history)
    reaction = a @ sub.full_mass[0] + v @ sub.full_damping[0] + u @ sub.full_stiffness[0]
    element, xi, on_deck = bridge.locate(positions)
    share = np.where(on_deck & (element == 0), 1.0 - xi, 0.0)
    return reaction - np.sum(share * deck_force, axis=1)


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

    def to_dataset(self) -> xr.Dataset:
        """The result dataset (what :func:`simulate` returns and the result file holds)."""
        return io.build_dataset(dict(self.data), dict(self.attrs), coords=RESULT_COORDS)


RESULT_COORDS = ("time", "x_front", "x_over_L", "contact_label")


def simulate(case: dict | str) -> xr.Dataset:
    """Run one case and return its result dataset (exactly the content of the result file).

    Parameters
    ----------
    case : dict or path
        A case (validated or not) or a case file.

    Returns
    -------
    xarray.Dataset
        Variables of :data:`vbi.io.RESULT_VARIABLES` on ``time`` (and ``contact``), with the
        full validated case as the ``case`` attribute.
    """
    return run(case).to_dataset()


def run(case: dict | str) -> Run:
    """Run one case and return its arrays and attributes without building a dataset.

    For batches that keep only peak values (sweeps); :func:`simulate` is ``run(case).to_dataset()``.
    """
    return run_validated(load_case(case))


def run_validated(case: dict) -> Run:
    """:func:`run` for a case that :func:`vbi.load_case` has already validated and completed."""
    bridge = bridge_from_case(case["bridge"])
    vehicle = vehicle_from_case(case["vehicle"])
    motion = Motion(case["motion"]["speed"], case["motion"]["acceleration"])
    span = bridge.span
    dt = case["solver"]["time_step"]
    time = motion.time_grid(case["motion"]["end_position"] * span, dt, case["road"]["approach_length"])
    x_front = motion.position(time)
    speed = motion.velocity(time)
    accel = motion.longitudinal_acceleration(time)
    air = case["air"]
    drag = tyres.drag_force(speed, air["density"], air["drag_coefficient"], air["frontal_area"])
    positions = x_front[:, None] + vehicle.axle_offsets[None, :]
    road = build_road(case["road"], vehicle, positions, x_front)

    prepared = prepare_bridge(bridge, dt)
    system = prepared.bending
    contacts = _contacts(bridge, positions, road, speed, "bending")
    motion_inputs = np.column_stack([accel, drag])
    settings = case["solver"]
    if settings["method"] == "direct":
        result = solver.solve_direct(system, vehicle, contacts, motion_inputs)
    else:
        result = solver.solve_inter_history(
            system,
            vehicle,
            contacts,
            motion_inputs,
            settings["tolerance"],
            settings["max_iterations"],
        )
    normal_load = vehicle.static_loads + result.spring_force
    on_deck = (positions >= 0.0) & (positions <= span)

    tyre = case["tyres"]
    longitudinal, saturated = tyres.longitudinal_forces(
        tyre["longitudinal_forces"],
        normal_load,
        vehicle.front,
        speed,
        accel,
        drag,
        vehicle.total_mass,
        tyre["friction_coefficient"],
        tyre["braking_split"],
        tyre["rolling_resistance"],
    )
    deck_longitudinal = np.where(on_deck, -longitudinal, 0.0)  # the deck carries the opposite
    axial_system = prepared.axial
    axial_contacts = _contacts(bridge, positions, road, speed, "axial")
    axial_history = solver.bridge_under_loads(
        axial_system, axial_contacts, np.where(on_deck, longitudinal, 0.0)
    )
    reaction = _hinge_reaction(bridge, axial_history, positions, deck_longitudinal)

    midspan = [history @ prepared.midspan for history in result.bridge]
    body = {}
    for name, kind in (
        ("body_displacement", "bounce"),
        ("body_pitch", "pitch"),
        ("body_roll", "roll"),
    ):
        dof = vehicle.body_dofs.get(kind)
        body[name] = result.vehicle[0][:, dof] if dof is not None else np.full(time.size, np.nan)
    bounce = vehicle.body_dofs.get("bounce")
    body["body_acceleration"] = (
        result.vehicle[2][:, bounce] if bounce is not None else np.full(time.size, np.nan)
    )

    limits = friction_limits(case, vehicle)
    lift_off = _first_event(normal_load < 0.0, time, vehicle.labels, "compressive tyre load below zero")
    saturation = _first_event(saturated, time, vehicle.labels, "friction limit reached")
    if lift_off != "none":
        warnings.warn(f"tyre lift-off: {lift_off}", VbiWarning, stacklevel=2)
    if saturation != "none" and tyre["longitudinal_forces"] == "model":
        warnings.warn(f"wheel saturation: {saturation}", VbiWarning, stacklevel=2)

    static = static_midspan_deflection(prepared, contacts, vehicle)
    modes = prepared.modes
    data = {
        "time": time,
        "x_front": x_front,
        "x_over_L": x_front / span,
        "speed": speed,
        "longitudinal_acceleration": accel,
        "midspan_displacement": midspan[0],
        "midspan_velocity": midspan[1],
        "midspan_acceleration": midspan[2],
        **body,
        "hinge_horizontal_reaction": reaction,
        "contact_position": positions,
        "contact_force": normal_load,
        "contact_longitudinal_force": longitudinal,
        "on_deck": on_deck,
        "saturated": saturated,
        "static_contact_force": vehicle.static_loads,
        "contact_label": np.array(vehicle.labels, dtype=object),
    }
    attrs = {
        "title": case.get("title") or f"vbi {vehicle.name} on a {span:g} m span",
        "case": json.dumps(case, sort_keys=True),
        "vehicle_model": vehicle.name,
        "road": road.description,
        "solver_method": settings["method"],
        "solver_iterations": int(result.iterations),
        "solver_residual": float(result.residual),
        "natural_frequencies": np.array([mode.frequency for mode in modes]),
        "natural_frequency_kinds": [mode.kind for mode in modes],
        "static_midspan_deflection": static,
        "friction_limit_acceleration": limits["acceleration"],
        "friction_limit_braking": limits["braking"],
        "friction_limit_speed": limits["front_wheel_speed"],
        "lift_off": lift_off,
        "saturation": saturation,
        "comment": (
            "z up (deflections under load are negative); x along travel from the hinge; "
            "t = 0 when the front axle reaches the deck; static_midspan_deflection [m] is the "
            "largest downward midspan deflection of the static axle loads over the run; "
            "friction limits [m s-2] from the static wheel loads at the entry speed (eqs. 21, 25), "
            "friction_limit_speed [m s-1] (eq. 23)"
        ),
    }
    return Run(data, attrs)


def static_midspan_deflection(prepared: PreparedBridge, contacts: solver.Contacts, vehicle) -> float:
    """Largest downward static midspan deflection of the static contact loads along the run [m].

    By reciprocity the midspan influence line is the static deflection under a unit load at
    midspan (:attr:`PreparedBridge.influence`), evaluated at every contact position.
    """
    influence = np.append(prepared.influence, 0.0)  # index -1 (constrained / off deck) reads 0
    per_contact = np.sum(influence[contacts.index] * contacts.values, axis=-1)
    return float(np.max(per_contact @ vehicle.static_loads))


def friction_limits(case: dict, vehicle: VehicleModel | None = None) -> dict[str, float]:
    """Friction limits of a validated case from its static wheel loads at the entry speed.

    Returns eq. (25)'s ``acceleration``, eq. (21)'s ``braking`` (magnitude) [m/s^2] and
    eq. (23)'s ``front_wheel_speed`` [m/s]; see :func:`vbi.tyres.friction_limits`.
    """
    vehicle = vehicle_from_case(case["vehicle"]) if vehicle is None else vehicle
    air, tyre, speed = case["air"], case["tyres"], case["motion"]["speed"]
    drag = float(tyres.drag_force(speed, air["density"], air["drag_coefficient"], air["frontal_area"]))
    return tyres.friction_limits(
        vehicle.static_loads,
        vehicle.front,
        speed,
        vehicle.total_mass,
        drag,
        tyre["friction_coefficient"],
        tyre["braking_split"],
        tyre["rolling_resistance"],
    )
