"""Traffic: several vehicles on one deck, in either direction (docs/conventions.md).

A case carries one vehicle (``vehicle`` + ``motion``, the shorthand) or a list
``vehicles`` of labelled entries, each with its own vehicle, motion, tyres and air. Every
vehicle keeps its own equations (:mod:`vbi.vehicle`); on the deck they only meet through
the bridge, so the coupled system is one vehicle whose matrices are the vehicles' blocks on
the diagonal (:func:`combine`) and whose contacts are all the vehicles' contacts, labelled
``<vehicle>.<contact>`` (bare contact labels for the shorthand).

Kinematics: each vehicle's front axle moves by :class:`vbi.motion.Motion` along its own
direction, from the deck end where it enters: a ``forward`` vehicle is at ``x = s``, a
``backward`` one at ``x = L - s`` (its contacts behind it at larger ``x``). A contact moves
along ``x`` at ``+V`` or ``-V``: that signed velocity is what the contact's rate terms
``V dw/dx`` and ``V dr/dx`` use (:class:`vbi.solver.Contacts`). The run starts when the
first vehicle is ``road.approach_length`` before its entry (and at ``t <= 0``: a vehicle
given a start position on the deck at ``t = 0`` entered it before, at constant speed, and the
run starts before that, so every vehicle starts off the deck, in static equilibrium on the
road, with the deck at rest) and ends at
``solver.end_time`` or when every vehicle has reached its ``end_position``. Units: m, s.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vbi import tyres
from vbi.case import CaseError, fingerprint
from vbi.motion import Motion
from vbi.vehicle import VehicleModel, vehicle_from_case

if TYPE_CHECKING:
    from vbi import solver


@dataclass(frozen=True)
class Participant:
    """One vehicle of the traffic: its model, motion and where its DOFs and contacts sit."""

    label: str
    model: VehicleModel
    motion: Motion
    direction: float  # +1 forward (towards x = L), -1 backward
    entry: dict  # the validated entry: vehicle, motion, tyres, air
    dofs: slice
    contacts: slice
    end: float  # front axle position s where its run ends [m] (end_position times the deck length)


@dataclass(frozen=True)
class Traffic:
    """The vehicles of a case and the one coupled vehicle they form."""

    participants: tuple[Participant, ...]
    vehicle: VehicleModel
    labelled: bool  # the case used the ``vehicles`` list (contact labels carry the vehicle's)

    @property
    def labels(self) -> tuple[str, ...]:
        """Vehicle labels in case order."""
        return tuple(p.label for p in self.participants)

    @property
    def contact_vehicle(self) -> np.ndarray:
        """Label of the vehicle of each contact (nc,)."""
        return np.array([p.label for p in self.participants for _ in range(p.model.n_contact)], dtype=str)


def per_contact(traffic: Traffic, key: str) -> np.ndarray:
    """Each contact's ``tyres.<key>``, from its vehicle's tyres (nc,)."""
    return np.concatenate([[p.entry["tyres"][key]] * p.model.n_contact for p in traffic.participants])


def entries(case: dict) -> list[dict]:
    """The case's vehicles as entries ``{label, vehicle, motion, tyres, air}``: the ``vehicles``
    list, or the shorthand as one entry labelled ``vehicle``."""
    if "vehicles" in case:
        return case["vehicles"]
    return [
        {"label": "vehicle", "vehicle": case["vehicle"], "motion": case["motion"], "tyres": case["tyres"],
         "air": case["air"]}
    ]  # fmt: skip


def combine(models: list[VehicleModel], labels: list[str] | None = None, lateral=None) -> VehicleModel:
    """One vehicle made of ``models`` side by side: block-diagonal matrices, all their contacts.

    The result's longitudinal forcing vectors are zero: each vehicle has its own
    acceleration and drag (:func:`forcing`); its ``body_dofs`` are every model's, their names
    prefixed as the contacts' (so :meth:`~vbi.vehicle.VehicleModel.wheel_dofs` tells bodies
    from wheels). ``lateral`` (one per model) shifts each model's
    contacts sideways [m]; ``labels`` prefix its contact labels (``<label>.<contact>``).
    """
    if len(models) == 1 and labels is None and (lateral is None or lateral[0] == 0.0):
        return models[0]
    n = sum(m.n_dof for m in models)
    lateral = [0.0] * len(models) if lateral is None else lateral

    def block(name):
        out = np.zeros((n, n))
        start = 0
        for m in models:
            out[start : start + m.n_dof, start : start + m.n_dof] = getattr(m, name)
            start += m.n_dof
        return out

    vectors = np.zeros((sum(m.n_contact for m in models), n))
    row = col = 0
    axles = []
    for m in models:
        vectors[row : row + m.n_contact, col : col + m.n_dof] = m.contact_vectors
        axles.append(m.axle + (max(a.max() for a in axles) + 1 if axles else 0))
        row, col = row + m.n_contact, col + m.n_dof
    names = [f"{label}." if labels else "" for label in (labels or [""] * len(models))]
    starts = np.cumsum([0] + [m.n_dof for m in models[:-1]])
    return VehicleModel(
        name="traffic",
        dof_names=tuple(f"{prefix}{d}" for prefix, m in zip(names, models, strict=True) for d in m.dof_names),
        mass=block("mass"),
        damping=block("damping"),
        stiffness=block("stiffness"),
        contact_vectors=vectors,
        contact_stiffness=np.concatenate([m.contact_stiffness for m in models]),
        contact_damping=np.concatenate([m.contact_damping for m in models]),
        static_loads=np.concatenate([m.static_loads for m in models]),
        axle_offsets=np.concatenate([m.axle_offsets for m in models]),
        lateral_offsets=np.concatenate([m.lateral_offsets + y for m, y in zip(models, lateral, strict=True)]),
        axle=np.concatenate(axles),
        driven=np.concatenate([m.driven for m in models]),
        labels=tuple(f"{prefix}{c}" for prefix, m in zip(names, models, strict=True) for c in m.labels),
        accel_forcing=np.zeros(n),
        drag_forcing=np.zeros(n),
        total_mass=float(sum(m.total_mass for m in models)),
        body_dofs={
            f"{prefix}{name}": start + dof
            for prefix, start, m in zip(names, starts, models, strict=True)
            for name, dof in m.body_dofs.items()
        },  # fmt: skip
    )


def traffic_from_case(case: dict, length: float) -> Traffic:
    """The vehicles of a validated case on a deck of ``length`` [m].

    The vehicle models and the coupled model they form are kept by their sections' content
    (:func:`vbi.case.fingerprint`; at most :data:`MEMO_SIZE` each): the runs of a sweep share
    their vehicles and differ in motion, and building a model (matrices, static loads) is a
    tenth of a millisecond a run. The models are frozen, so what is computed from one alone
    (frequencies, friction shares, the Newmark inverse) is kept on it. Treat the entries as
    read-only.
    """
    participants, texts = [], []
    dof = contact = 0
    for entry in entries(case):
        texts.append(fingerprint(entry["vehicle"]))
        model = _model(texts[-1], entry)
        motion = entry["motion"]
        participants.append(
            Participant(
                entry["label"],
                model,
                Motion(motion["speed"], motion["acceleration"], motion["start_position"]),
                1.0 if motion["direction"] == "forward" else -1.0,
                entry,
                slice(dof, dof + model.n_dof),
                slice(contact, contact + model.n_contact),
                motion["end_position"] * length,
            )
        )
        dof, contact = dof + model.n_dof, contact + model.n_contact
    labelled = is_labelled(case)
    # a backward vehicle's left wheels are on the road's right: its lateral offsets turn over
    lateral = tuple(p.entry["motion"]["lateral_offset"] for p in participants)
    labels = tuple(p.label for p in participants) if labelled else None
    key = (tuple(zip(texts, (p.direction for p in participants), strict=True)), labels, lateral)
    vehicle = _memo(_COMBINED, key, lambda: _combined(participants, labels, lateral))
    return Traffic(tuple(participants), vehicle, labelled)


def is_labelled(case: dict) -> bool:
    """Whether a validated case's vehicles go by their labels (a ``vehicles`` list) rather than
    as the one vehicle of the first wave's ``vehicle`` section."""
    return "vehicles" in case


def models_of(case: dict) -> list[tuple[str, VehicleModel]]:
    """Each vehicle's label and model, as :func:`traffic_from_case` gives them (kept by their
    section's content), without the motions and the coupled model."""
    return [(entry["label"], _model(fingerprint(entry["vehicle"]), entry)) for entry in entries(case)]


def _model(text: bytes, entry: dict) -> VehicleModel:
    """The model of ``entry``'s vehicle section, whose fingerprint is ``text`` (:data:`_MODELS`)."""
    return _memo(_MODELS, text, lambda: vehicle_from_case(entry["vehicle"]))


def _combined(participants, labels, lateral) -> VehicleModel:
    turned = [p.model if p.direction > 0 else _turned(p.model) for p in participants]
    return combine(turned, list(labels) if labels else None, list(lateral))


def _memo(store: dict, key, build):
    """``store[key]``, built by ``build()`` the first time; the oldest entry goes beyond
    :data:`MEMO_SIZE`."""
    if key not in store:
        if len(store) >= MEMO_SIZE:
            store.pop(next(iter(store)))
        store[key] = build()
    return store[key]


#: Vehicle models by their section's fingerprint, and coupled models by their parts
#: (:func:`traffic_from_case`).
_MODELS: dict[bytes, VehicleModel] = {}
_COMBINED: dict[tuple, VehicleModel] = {}
MEMO_SIZE = 64


def _turned(model: VehicleModel) -> VehicleModel:
    from dataclasses import replace

    return replace(model, lateral_offsets=-model.lateral_offsets)


@dataclass(frozen=True)
class Kinematics:
    """The time grid and where the vehicles are.

    ``x_front``, ``speed``, ``acceleration``, ``drag`` are (nt, n_vehicles): each front axle's
    position along the deck's ``x``, its speed and acceleration along its own direction and its
    drag; ``positions`` and ``velocity`` (nt, nc) are each contact's ``x`` and ``dx/dt``.
    """

    time: np.ndarray
    x_front: np.ndarray
    speed: np.ndarray
    acceleration: np.ndarray
    drag: np.ndarray
    positions: np.ndarray
    velocity: np.ndarray


def time_grid(traffic: Traffic, time_step: float, approach_length: float, end_time: float | None):
    """Common time steps of a run [s]: ``t = 0`` exactly, the start rounded out to whole steps."""
    starts = [p.motion.time_to_reach(-approach_length) for p in traffic.participants]
    start = min(0.0, min(starts))
    end = (
        end_time if end_time is not None else max(p.motion.time_to_reach(p.end) for p in traffic.participants)
    )
    n_before = int(np.ceil(-start / time_step - 1e-9))
    n_after = int(np.ceil(end / time_step - 1e-9))
    steps, memory = n_before + n_after, physical_memory()
    if steps * BYTES_PER_STEP > memory:
        raise CaseError(
            f"solver.time_step = {time_step:g} s over the run's {end - start:.4g} s is {steps:,} steps: "
            f"at {BYTES_PER_STEP // 1024} kB a step or more (what a run keeps of each) that exceeds this "
            f"machine's {memory / 2**30:.3g} GiB of memory; choose a larger solver.time_step "
            "(or a shorter solver.end_time)"
        )
    return time_step * np.arange(-n_before, n_after + 1, dtype=float)


#: Memory a run holds per time step, at least [bytes]: a floor of what was measured (1.7 kB a step
#: for the section-4 car at dt 1e-5 s, ``python -m vbi.bench``; more with more contacts and
#: sections), so that a run refused by :func:`time_grid` could never have fitted in memory.
BYTES_PER_STEP = 1024


def physical_memory() -> float:
    """This machine's physical memory [bytes] (infinite where the system does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return float("inf")


def kinematics(case: dict, traffic: Traffic, length: float) -> Kinematics:
    """Time grid, speeds, accelerations, drags and contact positions of a validated case."""
    time = time_grid(
        traffic, case["solver"]["time_step"], case["road"]["approach_length"], case["solver"]["end_time"]
    )
    nt, n_vehicles, n_contacts = time.size, len(traffic.participants), traffic.vehicle.n_contact
    x_front, speed, acceleration, drag = (np.empty((nt, n_vehicles)) for _ in range(4))
    positions, velocity = np.empty((nt, n_contacts)), np.empty((nt, n_contacts))
    for j, p in enumerate(traffic.participants):
        s = p.motion.position(time)
        v = p.motion.velocity(time)
        air = p.entry["air"]
        x = s if p.direction > 0 else length - s
        x_front[:, j], speed[:, j] = x, v
        acceleration[:, j] = p.motion.longitudinal_acceleration(time)
        drag[:, j] = tyres.drag_force(v, air["density"], air["drag_coefficient"], air["frontal_area"])
        positions[:, p.contacts] = x[:, None] + p.direction * p.model.axle_offsets[None, :]
        velocity[:, p.contacts] = (p.direction * v)[:, None]
    return Kinematics(time, x_front, speed, acceleration, drag, positions, velocity)


def forcing(traffic: Traffic, motion: Kinematics) -> solver.VehicleForcing:
    """Each vehicle's ``f_ax ax + f_drag Fd`` on its own DOFs (:class:`vbi.solver.VehicleForcing`)."""
    from vbi import solver  # here, not at the top: figures and tables read entries() without numba

    nt = motion.time.size
    history = np.zeros((nt, traffic.vehicle.n_dof))
    cruising = np.zeros(traffic.vehicle.n_dof)
    for j, p in enumerate(traffic.participants):
        history[:, p.dofs] = p.model.forcing(motion.acceleration[:, j], motion.drag[:, j])
        cruising[p.dofs] = p.model.forcing(np.zeros(1), motion.drag[:1, j])[0]
    return solver.VehicleForcing(history, cruising)


def longitudinal(traffic: Traffic, motion: Kinematics, normal_load: np.ndarray):
    """Each vehicle's tyre forces (:func:`vbi.tyres.longitudinal_forces`) with its own tyres:
    force (+ forward along the vehicle's own direction) and saturation, (nt, nc)."""
    force = np.zeros_like(normal_load)
    saturated = np.zeros(normal_load.shape, dtype=bool)
    for j, p in enumerate(traffic.participants):
        tyre = p.entry["tyres"]
        force[:, p.contacts], saturated[:, p.contacts] = tyres.longitudinal_forces(
            tyre["longitudinal_forces"],
            normal_load[:, p.contacts],
            *shares(p),
            motion.speed[:, j],
            motion.acceleration[:, j],
            motion.drag[:, j],
            p.model.total_mass,
            tyre["friction_coefficient"],
            tyre["rolling_resistance"],
        )
    return force, saturated


def shares(p: Participant) -> tuple[np.ndarray, np.ndarray]:
    """The braking and traction share of each of ``p``'s contacts (:mod:`vbi.tyres`), computed
    once per model and braking split (read-only arrays)."""
    split = p.entry["tyres"]["braking_split"]

    def find():
        static = p.model.static_loads
        pair = (
            tyres.braking_shares(static, p.model.axle, split),
            tyres.traction_shares(static, p.model.driven),
        )
        for array in pair:
            array.flags.writeable = False
        return pair

    return p.model.kept(("shares", fingerprint(split)), find)


def friction_limits(p: Participant) -> dict[str, float]:
    """Friction limits of one vehicle from its static wheel loads at its entry speed (eqs. 21, 23, 25).

    Kept on the (shared, frozen) model by entry speed, tyres and air (:func:`traffic_from_case`);
    a copy is returned."""
    entry = p.entry
    key = fingerprint([entry["motion"]["speed"], entry["tyres"], entry["air"]])
    return dict(p.model.kept(("friction_limits", key), lambda: _friction_limits(p)))


def _friction_limits(p: Participant) -> dict[str, float]:
    air, tyre, speed = p.entry["air"], p.entry["tyres"], p.entry["motion"]["speed"]
    drag = float(tyres.drag_force(speed, air["density"], air["drag_coefficient"], air["frontal_area"]))
    return tyres.friction_limits(
        p.model.static_loads,
        *shares(p),
        speed,
        p.model.total_mass,
        drag,
        tyre["friction_coefficient"],
        tyre["rolling_resistance"],
    )
