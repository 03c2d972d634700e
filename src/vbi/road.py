"""The road under the wheels: elevation and slope at every contact and step.

A case's ``road`` section selects a smooth road, an ISO 8608 realisation generated from its
seed (``vbi.roughness``) or a profile file written by ``vbi roughness``. Positions are
measured along the road with the deck from ``x = 0``; each contact rides the road track
nearest its lateral offset. Elevation is + up [m], slope ``dz/dx`` [1].
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vbi import roughness
from vbi.case import CaseError
from vbi.vehicle import VehicleModel


class VbiWarning(UserWarning):
    """Something in a run an engineer must know about (lift-off, friction saturation, a track)."""


@dataclass(frozen=True)
class Road:
    """Elevation and slope of the road under each contact (nt, nc) [m], [1]."""

    elevation: np.ndarray
    slope: np.ndarray
    description: str


def road_extent(positions: np.ndarray) -> tuple[float, float]:
    """Road range that the contacts' ``positions`` (nt, nc) cover, rounded out so that cases of
    a study share it [m]."""
    start, end = float(np.min(positions)), float(np.max(positions))
    return 10.0 * np.floor(start / 10.0 - 0.5), 50.0 * np.ceil(end / 50.0 + 0.1)


@functools.lru_cache(maxsize=128)
def read_profile(path: str, modified: int) -> roughness.RoadProfile:
    """A profile file, read once per batch of cases that share it (keyed by its mtime too): a
    peaks-only batch runs its cases motion by motion (:func:`vbi.simulation.fastest_order`),
    each motion on all of the batch's roads, so up to 128 profiles (a sweep batch's) are kept."""
    return roughness.read_profile(path)


def track_of(profile: roughness.RoadProfile, vehicle: VehicleModel, groups=None) -> list[int]:
    """The track each contact rides: the nearest in lateral offset.

    Warns if a contact is more than 1 cm off its track on a vehicle (one of ``groups``, slices
    of the contacts; default: all of them) whose wheels are side by side: a single-track
    vehicle rides the nearest track wherever it is.
    """
    tracks = [profile.nearest_track(offset) for offset in vehicle.lateral_offsets]
    offsets = np.asarray(profile.track_offset)[tracks]
    for group in groups or [slice(None)]:
        lateral, error = vehicle.lateral_offsets[group], (offsets - vehicle.lateral_offsets)[group]
        worst = int(np.argmax(np.abs(error)))
        if abs(error[worst]) > 0.01 and np.ptp(lateral) > 0:
            label = vehicle.labels[group][worst]
            warnings.warn(
                f"contact {label} at lateral offset {lateral[worst]:g} m rides the road track at "
                f"{offsets[group][worst]:g} m (set road.track_spacing to the vehicle's wheel spacing)",
                VbiWarning,
                stacklevel=3,
            )
    return tracks


def build_road(
    section: dict, vehicle: VehicleModel, positions: np.ndarray, footprint=0.0, groups=None
) -> Road:
    """Road elevation and slope under every contact at every step.

    ``smooth`` is flat; ``iso8608`` generates the realisation of the case's seed over a
    range rounded to whole 10 m / 50 m so cases of a study see the same road; ``file``
    reads a profile written by ``vbi roughness``. Each contact rides the track nearest its
    lateral offset and sees the profile averaged over its ``footprint`` length [m] (one, or
    one per contact; the tyre's enveloping; 0: point contact). The deck's deflection is not averaged. With
    several vehicles every one rides the same realisation; ``groups`` (one slice of the
    contacts per vehicle) only shapes the track warning (:func:`track_of`).
    """
    if section["profile"] == "smooth":
        zero = np.zeros_like(positions)
        return Road(zero, zero, "smooth")
    if section["profile"] == "file":
        try:
            profile = read_profile(section["path"], Path(section["path"]).stat().st_mtime_ns)
        except FileNotFoundError:
            raise CaseError(
                f"road.path: got {section['path']!r}, expected an existing profile file"
            ) from None
        except (OSError, ValueError, KeyError, roughness.RoadProfileError) as error:
            raise CaseError(
                f"road.path: {section['path']!r} is not a road profile written by vbi roughness "
                f"(a NetCDF file with elevation on (track, x)): {error}"
            ) from None
        description = f"file {section['path']}"
    else:
        start, end = road_extent(positions)
        n_tracks = 2 if np.ptp(vehicle.lateral_offsets) > 0 else 1
        profile = roughness.profile_from_settings(
            section, x_start=start, length=end - start, n_tracks=n_tracks
        )
        label = "custom" if section["gd_n0"] is not None else section["class"]
        description = f"ISO 8608 class {label}, seed {section['seed']}"
    footprint = np.broadcast_to(np.asarray(footprint, dtype=float), (positions.shape[1],))
    averaged = bool(np.any(footprint > 0.0))
    if averaged:
        lengths = ", ".join(f"{a:g}" for a in dict.fromkeys(footprint.tolist()))
        description += f", seen through a {lengths} m tyre footprint"
    try:
        tracks = track_of(profile, vehicle, groups)
        if averaged:
            elevation, slope = np.zeros_like(positions), np.zeros_like(positions)
            for contact, track in enumerate(tracks):
                elevation[:, contact], slope[:, contact] = profile.evaluate_averaged(
                    track, positions[:, contact], footprint[contact]
                )
        else:  # point contacts: every contact in one pass
            elevation, slope = profile.evaluate_tracks(tracks, positions)
    except roughness.RoadProfileError as error:
        raise CaseError(f"road: {error}") from None
    return Road(elevation, slope, description)
