"""NetCDF files of vbi: the variable registry, the dataset builder and the atomic writer.

Every file vbi writes (case results, road profiles, study aggregates) goes through
:func:`write_dataset`: it writes to a temporary name beside the target and renames it
into place, so an interrupted or failed run never leaves a file that looks valid.
Variables carry CF-1.10 attributes (``units`` in UDUNITS spelling, ``long_name``); every
name vbi writes is declared once in :data:`VARIABLES`, the glossary of the project, used by
the writers, the tests and the figure labels. It is the union of the groups below, whose
names are disjoint:

* :data:`RESULT_VARIABLES`: the time histories of one case and their coordinates (on
  ``time``, ``contact``, ``section`` and ``support``);
* :data:`PEAK_VARIABLES`: the peak quantities of one case (dims ``()``: one value per case,
  on the study's grid dimensions in a study dataset);
* :data:`PROFILE_VARIABLES`: the variables and coordinates of a road-profile file;
* :data:`PROFILE_PARAMETERS`: the generation parameters of a road profile, stored as global
  attributes of its file (their units in the attribute ``parameter_units``);
* :data:`RESULT_ATTRIBUTES`: numeric global attributes of a case's result (with the
  :data:`CASE_PROPERTIES` of the same names: :data:`ATTRIBUTE_NAMES`; their units in the
  attribute ``attribute_units``);
* :data:`STUDY_VARIABLES`: what a study dataset keeps of each case from its peak table besides
  the peaks (its ``warnings``);
* :data:`DRIVE_BY_VARIABLES`: the labels of each pass of a drive-by dataset and the
  coordinates of its signals (:data:`PASS_LABELS` and :data:`SIGNAL_COORDINATES` name them;
  a pass's ``road_class`` is the profile parameter's).

In a study dataset a variable's registry dimensions follow the study's own (its varied keys,
or ``pass``): ``()`` is one value per case.

Conventions: SI units, ``z`` positive up, ``x`` along the direction of travel.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import enum
import json
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from vbi import __version__

REFERENCES = (
    "Yu H, Wang B, Li Y, Zhang Y, Zhang W (2018). Road vehicle-bridge interaction "
    "considering varied vehicle speed based on convenient combination of Simulink and "
    "ANSYS. Shock and Vibration 2018:1389628. doi:10.1155/2018/1389628"
)


@dataclass(frozen=True)
class Variable:
    """One entry of the output glossary.

    Parameters
    ----------
    dims : tuple of str
        Dimension names, in order; ``()`` for one value per case (a peak quantity) or a
        global attribute (a road-profile parameter).
    units : str
        UDUNITS spelling (``"1"`` for dimensionless; ``""`` for a text-valued attribute,
        which has none).
    long_name : str
        Human-readable name used on axis labels.
    comment : str
        Sign convention or method, where the name does not say it.
    """

    dims: tuple[str, ...]
    units: str
    long_name: str
    comment: str = ""

    @property
    def attrs(self) -> dict[str, str]:
        """The variable's CF attributes."""
        attrs = {"units": self.units, "long_name": self.long_name}
        if self.comment:
            attrs["comment"] = self.comment
        return attrs


class ModeKind(enum.StrEnum):
    """What a natural mode of the deck is (:mod:`vbi.bridge`); the value is the name results
    store (``natural_frequency_kinds``) and ``vbi modes`` prints. Kept here, with the other
    names results store, so that reading a result's modes needs no solver."""

    BENDING = "vertical bending"
    AXIAL = "axial"


#: Result variables of one case (time histories and their coordinates): name -> dims, units,
#: long_name.
RESULT_VARIABLES: dict[str, Variable] = {
    "time": Variable(("time",), "s", "time since the front axle reached the deck"),
    "x_front": Variable(("time",), "m", "front axle position along the bridge"),
    "x_over_L": Variable(("time",), "1", "front axle position over the deck length"),
    "speed": Variable(("time",), "m s-1", "vehicle speed"),
    "longitudinal_acceleration": Variable(("time",), "m s-2", "prescribed longitudinal acceleration"),
    "midspan_displacement": Variable(("time",), "m", "vertical midspan displacement (up)"),
    "midspan_velocity": Variable(("time",), "m s-1", "vertical midspan velocity (up)"),
    "midspan_acceleration": Variable(("time",), "m s-2", "vertical midspan acceleration (up)"),
    "body_displacement": Variable(("time",), "m", "vertical body displacement at centre of mass"),
    "body_acceleration": Variable(("time",), "m s-2", "vertical body acceleration at centre of mass"),
    "body_pitch": Variable(("time",), "rad", "body pitch (nose down positive)"),
    "body_roll": Variable(("time",), "rad", "body roll (left side up positive)"),
    "trailer_displacement": Variable(
        ("time",), "m", "vertical semitrailer displacement at its centre of mass"
    ),
    "trailer_acceleration": Variable(
        ("time",), "m s-2", "vertical semitrailer acceleration at its centre of mass"
    ),
    "trailer_pitch": Variable(("time",), "rad", "semitrailer pitch (nose down positive)"),
    "fifth_wheel_force": Variable(
        ("time",), "N", "vertical fifth-wheel force on the semitrailer (+ up), static part included"
    ),
    "vehicle_label": Variable(("vehicle",), "1", "vehicle name"),
    "hinge_horizontal_reaction": Variable(
        ("time",), "N", "horizontal reaction of the supports on the deck, summed (+ along x)"
    ),
    "contact_position": Variable(("time", "contact"), "m", "contact position along the bridge"),
    "contact_force": Variable(
        ("time", "contact"), "N", "compressive contact load on the deck (static + dynamic)"
    ),
    "contact_longitudinal_force": Variable(
        ("time", "contact"), "N", "longitudinal tyre force on the vehicle (+ forward)"
    ),
    "on_deck": Variable(("time", "contact"), "1", "contact is on the deck"),
    "saturated": Variable(("time", "contact"), "1", "tyre longitudinal force at the friction limit"),
    "airborne": Variable(
        ("time", "contact"),
        "1",
        "tyre out of touch with the deck or road (wheel hop)",
        "unilateral contact: the compressive load would be negative, so the tyre carries "
        "nothing until it is compressed again; always false with the linear tyre",
    ),
    "static_contact_force": Variable(("contact",), "N", "static contact load"),
    "wheel_displacement": Variable(
        ("time", "contact"),
        "m",
        "vertical displacement of the wheel above the contact (up)",
        "the unsprung mass, as an accelerometer on the axle measures it; NaN where the contact spring "
        "attaches to a body (sprung_mass, rigid_beam) or to nothing (moving_force)",
    ),
    "wheel_acceleration": Variable(
        ("time", "contact"),
        "m s-2",
        "vertical acceleration of the wheel above the contact (up)",
        "NaN where the vehicle has no wheel mass at the contact",
    ),
    "contact_deck_displacement": Variable(
        ("time", "contact"),
        "m",
        "deck displacement under the contact (up, 0 off the deck)",
        "the ground truth of the contact-point response; with solver.method modal, the modes'",
    ),
    "contact_point_response": Variable(
        ("time", "contact"),
        "m s-2",
        "contact-point acceleration back-calculated from the vehicle's response",
        "the tyre force from the vehicle's equations and its measured response, the contact spring and "
        "damper under it solved for the profile it rode, differentiated twice (central differences); on a "
        "smooth road the deck's acceleration along the moving contact, without the vehicle's frequencies",
    ),
    "measured_body_acceleration": Variable(
        ("time",),
        "m s-2",
        "body_acceleration with measurement noise",
        "white Gaussian noise of standard deviation measurement.noise times the signal's RMS over the run",
    ),
    "measured_wheel_displacement": Variable(
        ("time", "contact"), "m", "wheel_displacement with measurement noise", "as measured_body_acceleration"
    ),
    "measured_wheel_acceleration": Variable(
        ("time", "contact"),
        "m s-2",
        "wheel_acceleration with measurement noise",
        "as measured_body_acceleration",
    ),
    "measured_contact_point_response": Variable(
        ("time", "contact"),
        "m s-2",
        "contact_point_response with measurement noise",
        "as measured_body_acceleration",
    ),
    "contact_label": Variable(("contact",), "1", "contact name (<vehicle>.<contact> with several vehicles)"),
    "contact_vehicle": Variable(("contact",), "1", "vehicle of the contact"),
    "section_x": Variable(("section",), "m", "output section position along the deck"),
    "section_label": Variable(("section",), "1", "output section name"),
    "section_displacement": Variable(
        ("time", "section"), "m", "vertical deck displacement at the section (up)"
    ),
    "section_acceleration": Variable(
        ("time", "section"), "m s-2", "vertical deck acceleration at the section (up)"
    ),
    "bending_moment": Variable(
        ("time", "section"),
        "N m",
        "bending moment at the section (sagging positive)",
        "from element equilibrium with inertia, damping and the loads on the element; "
        "sagging (tension at the bottom fibre) positive",
    ),
    "shear_force": Variable(
        ("time", "section"),
        "N",
        "shear force at the section (V = dM/dx)",
        "positive when the part left of the section pushes the part right of it up (V = dM/dx "
        "with sagging moments positive); the shear just right of the section (x+), loads and "
        "reactions at the section included, and at the deck's last node just left of it (x-)",
    ),
    "support_x": Variable(("support",), "m", "support position along the deck"),
    "support_label": Variable(("support",), "1", "support name"),
    "support_vertical_reaction": Variable(
        ("time", "support"), "N", "vertical force of the support on the deck (+ up)"
    ),
    "support_horizontal_reaction": Variable(
        ("time", "support"), "N", "horizontal force of the support on the deck (+ along x)"
    ),
    "static_section_displacement": Variable(
        ("time", "section"), "m", "static deck displacement at the section under the static axle loads (up)"
    ),
    "static_bending_moment": Variable(
        ("time", "section"), "N m", "static bending moment at the section under the static axle loads"
    ),
    "static_shear_force": Variable(
        ("time", "section"), "N", "static shear force at the section under the static axle loads"
    ),
    "static_support_vertical_reaction": Variable(
        ("time", "support"), "N", "static vertical support reaction under the static axle loads (+ up)"
    ),
}

#: Peak quantities of one case (:func:`vbi.study.peaks`): name -> units, long_name. In a
#: study dataset each has one value per case, on the study's grid dimensions.
PEAK_VARIABLES: dict[str, Variable] = {
    "max_abs_midspan_displacement": Variable((), "m", "maximum absolute midspan displacement"),
    "dynamic_amplification": Variable(
        (), "1", "max |midspan displacement| over the static midspan deflection"
    ),
    "max_abs_midspan_acceleration": Variable((), "m s-2", "maximum absolute midspan acceleration"),
    "max_abs_body_acceleration": Variable(
        (), "m s-2", "maximum absolute vertical body acceleration (of any vehicle of the case)"
    ),
    "max_hinge_reaction": Variable((), "N", "maximum hinge horizontal reaction"),
    "min_hinge_reaction": Variable((), "N", "minimum hinge horizontal reaction"),
    "min_contact_load_ratio": Variable((), "1", "minimum on-deck contact load over its static load"),
    "any_lift_off": Variable(
        (), "1", "a tyre left the deck or road (unilateral: flew; linear: its load went below zero)"
    ),
    "max_airborne_time": Variable((), "s", "longest total time a tyre was out of touch"),
    "any_saturation": Variable((), "1", "a wheel reached its friction limit"),
    "first_bending_frequency": Variable((), "Hz", "first vertical bending frequency of the bridge"),
}

#: Variables and coordinates of a road-profile file (:meth:`vbi.roughness.RoadProfile.to_dataset`).
PROFILE_VARIABLES: dict[str, Variable] = {
    "elevation": Variable(("track", "x"), "m", "road profile elevation (up)"),
    "x": Variable(("x",), "m", "position along the road"),
    "track": Variable(("track",), "1", "track index"),
    "track_offset": Variable(("track",), "m", "lateral offset of the track (left positive)"),
}

#: Generation parameters of a road profile (:func:`vbi.roughness.generate_profile`), kept in
#: ``RoadProfile.attrs`` and stored as global attributes of its file; units ``""`` for the
#: text-valued ones.
PROFILE_PARAMETERS: dict[str, Variable] = {
    "road_class": Variable(
        (),
        "1",
        "ISO 8608 road class",
        "A to H; custom: a given Gd(n0); smooth: the smooth road; file: a profile file of the case's "
        "own. The same in a road profile's attributes, a study's road_class dimension and the label "
        "of a drive-by pass",
    ),
    "gd_n0": Variable((), "m3", "displacement PSD at the reference spatial frequency, Gd(n0)"),
    "waviness": Variable((), "1", "exponent w of the displacement PSD (waviness)"),
    "n0": Variable((), "m-1", "reference spatial frequency of the displacement PSD"),
    "band": Variable((), "m-1", "cut-off spatial frequencies (n1, n2) of the displacement PSD"),
    "rho_r": Variable((), "1", "decay parameter of the coherence between tracks"),
    "n_tracks": Variable((), "1", "number of tracks"),
    "track_spacing": Variable((), "m", "lateral distance between neighbouring tracks"),
    "x_start": Variable((), "m", "first position of the profile"),
    "length": Variable((), "m", "length covered by the profile"),
    "dx": Variable((), "m", "sample spacing of the profile"),
    "seed": Variable(
        (),
        "1",
        "seed of the random phases (numpy PCG64)",
        "the seed coordinate of a study (on its realisation dimension) means the same",
    ),
    "method": Variable((), "", "evaluation method of the spectral sum (fft or sum)"),
    "frequency_spacing": Variable((), "m-1", "spacing of the spatial frequency grid"),
    "n_frequencies": Variable((), "1", "number of spatial frequencies in the band"),
}


#: What a study dataset keeps of each case from its peak table besides the peaks
#: (:func:`vbi.study.aggregate_peaks`).
STUDY_VARIABLES: dict[str, Variable] = {
    "warnings": Variable(
        (), "1", "warnings the case raised",
        "their messages, '; '-separated (lift-off, saturation, a coarse time step, ...); none: it "
        "raised none; empty: the case did not run. The peak table's warnings column",
    ),
}  # fmt: skip


#: The numeric global attributes of a case's result besides those a study keeps of each case
#: (:data:`CASE_PROPERTIES`); :data:`ATTRIBUTE_NAMES` lists them all.
RESULT_ATTRIBUTES: dict[str, Variable] = {
    "spans": Variable((), "m", "span lengths, from x = 0"),
    "natural_frequencies": Variable(
        (), "Hz", "natural frequencies of the deck", "their kinds in natural_frequency_kinds"
    ),
    "static_midspan_deflection": Variable(
        (), "m", "largest downward midspan deflection of the static axle loads over the run", "span 1"
    ),
    "airborne_time": Variable((), "s", "time each tyre was out of touch over the run", "one per contact"),
    "friction_limit_speed": Variable(
        (), "m s-1", "speed above which rolling resistance alone exceeds friction on the rolling wheels "
        "(eq. 23)", "NaN: every wheel drives",
    ),
    "solver_iterations": Variable(
        (), "1", "iterations of the solver", "inter_history; 1 for direct and modal"
    ),
    "solver_residual": Variable(
        (), "1", "relative change of the tyre loads in the solver's last iteration",
        "inter_history; 0 otherwise",
    ),
    "solver_modes": Variable((), "1", "bending modes of the modal solver"),
    "solver_highest_mode_frequency": Variable(
        (), "Hz", "frequency of the modal solver's highest bending mode"
    ),
    "convergence": Variable(
        (), "1", "relative change of each response's peak at half the time step",
        "JSON: response -> change (solver.check_convergence)",
    ),
}  # fmt: skip


#: The labels of each pass of a drive-by dataset (a study with ``signals``,
#: :func:`vbi.study.pass_labels`), read from the case that ran, and the coordinates of its
#: signals (:func:`vbi.study.pass_signals`); ``road_class`` is in :data:`PROFILE_PARAMETERS`.
DRIVE_BY_VARIABLES: dict[str, Variable] = {
    "damage_location": Variable(
        (), "1", "centre of the damaged zone over the deck length", "NaN: the healthy deck"
    ),
    "damage_length": Variable((), "m", "length of the damaged zone", "0: the healthy deck"),
    "damage_severity": Variable(
        (), "1", "share of the bending stiffness E I lost in the damaged zone", "0: the healthy deck"
    ),
    "entry_speed": Variable((), "m s-1", "vehicle speed at entry"),
    "road_seed": Variable((), "1", "seed of the road realisation (numpy PCG64)", "-1: the smooth road"),
    "noise_seed": Variable(
        (), "1", "seed of the measurement noise (numpy PCG64)", "-1: no measurement noise"
    ),
    "position": Variable(
        ("position",),
        "1",
        "contact position over the deck length at which the signals are sampled",
        "the centres (i + 1/2) / n of n equal parts of the deck, along the direction of travel",
    ),
    "sample_time": Variable(
        ("position",),
        "s",
        "time of the step sampled at the position (t = 0: the front axle reaches the deck)",
        "each sample is the time step whose contact position is nearest to the position, so every "
        "value is one the vehicle measured (the noise keeps its level); that step's contact position "
        "is within half a step's travel (speed x time step / 2) of it",
    ),
}


#: What a study dataset keeps of each case besides its histories, for the figures and tables
#: (:func:`vbi.study.aggregate_histories`): dims after the study's (the per-vehicle ones gain
#: ``vehicle`` last with several vehicles).
CASE_PROPERTIES: dict[str, Variable] = {
    "deck_length": Variable((), "m", "deck length (the sum of the spans)"),
    "wheelbase": Variable((), "m", "distance from the vehicle's front contact to its rearmost one"),
    "friction_limit_acceleration": Variable(
        (), "m s-2", "largest acceleration the friction of the driven wheels allows (eq. 25)",
        "from the static wheel loads at the entry speed",
    ),
    "friction_limit_braking": Variable(
        (), "m s-2", "largest braking deceleration the friction of the wheels allows (eq. 21)",
        "a magnitude; from the static wheel loads at the entry speed",
    ),
    "bending_frequency": Variable(
        ("bending_mode",), "Hz", "vertical bending natural frequency of the bridge",
        "ascending, the modes the run computed; NaN beyond a case's own",
    ),
    "vehicle_frequency": Variable(
        ("vehicle_mode",), "Hz", "undamped natural frequency of the vehicle on a rigid road",
        "ascending; NaN beyond a vehicle's own modes (a moving force has none)",
    ),
    "lift_off_time": Variable(
        (), "s", "time a tyre first left the deck or road",
        "unilateral tyre: airborne; linear tyre: its compressive load below zero; NaN: never",
    ),
    "saturation_time": Variable((), "s", "time a wheel first reached its friction limit", "NaN: never"),
}  # fmt: skip


def _glossary(*groups: dict[str, Variable]) -> dict[str, Variable]:
    """The union of ``groups``; a name in two of them is an error (one name, one meaning)."""
    merged: dict[str, Variable] = {}
    for group in groups:
        repeated = merged.keys() & group.keys()
        if repeated:
            raise ValueError(f"variables declared twice in the registry: {sorted(repeated)}")
        merged.update(group)
    return merged


#: The glossary of the project: every name vbi writes -> dims, units, long_name.
VARIABLES: dict[str, Variable] = _glossary(
    RESULT_VARIABLES,
    PEAK_VARIABLES,
    PROFILE_VARIABLES,
    PROFILE_PARAMETERS,
    RESULT_ATTRIBUTES,
    STUDY_VARIABLES,
    DRIVE_BY_VARIABLES,
    CASE_PROPERTIES,
)

#: The numeric global attributes of a case's result: :func:`build_dataset` lists the units of
#: those a result has in its attribute ``attribute_units`` (its text attributes need none).
ATTRIBUTE_NAMES = (*RESULT_ATTRIBUTES, "deck_length", "friction_limit_acceleration", "friction_limit_braking")

#: The labels of each pass of a drive-by dataset, in the order they are written.
PASS_LABELS: dict[str, Variable] = {
    name: VARIABLES[name]
    for name in (
        "damage_location", "damage_length", "damage_severity", "entry_speed", "road_class", "road_seed",
        "noise_seed",
    )
}  # fmt: skip

#: The coordinates of the signals of a drive-by dataset.
SIGNAL_COORDINATES: dict[str, Variable] = {name: VARIABLES[name] for name in ("position", "sample_time")}

#: The dimensions of one case's result; a study adds its varied parameters to these.
RESULT_DIMENSIONS = ("time", "contact", "section", "support", "vehicle")

#: Variables on ``time`` that gain the ``vehicle`` dimension when a case has several vehicles
#: (with one vehicle they keep the shape of their registry entry).
PER_VEHICLE = (
    "x_front", "x_over_L", "speed", "longitudinal_acceleration", "body_displacement", "body_acceleration",
    "body_pitch", "body_roll", "trailer_displacement", "trailer_acceleration", "trailer_pitch",
    "fifth_wheel_force", "measured_body_acceleration",
)  # fmt: skip

_BOOL_VARIABLES = {"on_deck", "saturated", "airborne"}


def build_dataset(
    data: dict[str, np.ndarray],
    attrs: dict[str, Any],
    coords: tuple[str, ...] = ("time", "x_front", "x_over_L"),
    variable_attrs: dict[str, dict[str, str]] | None = None,
) -> xr.Dataset:
    """Build a result dataset from arrays named in :data:`RESULT_VARIABLES`.

    Parameters
    ----------
    data : dict
        Variable name -> array with the registry's dimensions.
    attrs : dict
        Global attributes beyond the CF ones this function sets.
    coords : tuple of str
        Names in ``data`` that become coordinates.
    variable_attrs : dict, optional
        Variable name -> attributes that replace the registry's for this dataset (e.g. a
        ``long_name`` that says which span ``midspan`` means).

    Returns
    -------
    xarray.Dataset
    """
    variables = {}
    for name, values in data.items():
        spec = RESULT_VARIABLES[name]
        var_attrs = {**spec.attrs, **(variable_attrs or {}).get(name, {})}
        values = np.asarray(values)
        dims = spec.dims + ("vehicle",) if name in PER_VEHICLE and values.ndim == 2 else spec.dims
        # fastpath (a third of the time) skips only the conversion of object and datetime arrays
        fast = values.ndim > 0 and values.dtype.kind not in "OMm"
        variables[name] = xr.Variable(dims, values, var_attrs, fastpath=fast)
    coord_vars = {name: variables.pop(name) for name in coords if name in variables}
    units = {name: VARIABLES[name].units for name in attrs if name in ATTRIBUTE_NAMES}
    if units:
        attrs = {**attrs, "attribute_units": units}
    return _assembled(variables, coord_vars, standard_attributes(attrs))


def _assembled(data_vars: dict, coord_vars: dict, attrs: dict) -> xr.Dataset:
    """``xr.Dataset(data_vars, coords=coord_vars, attrs=attrs)`` without its merge.

    The variables of a result already agree (one registry gives their dimensions), so the
    general merge that ``xr.Dataset`` runs to align them (0.4 of the 0.65 ms a result's
    dataset took) is skipped: the dataset is assembled directly, the dimension coordinates
    indexed as xarray indexes them. ``Dataset._construct_direct`` is xarray's own internal
    constructor; if a future xarray lacks it, the public constructor is used. The two are
    identical (``tests/test_io.py``).
    """
    construct = getattr(xr.Dataset, "_construct_direct", None)
    named_like_a_dimension = any(name in variable.dims for name, variable in data_vars.items())
    if construct is None or not hasattr(xr.indexes, "PandasIndex") or named_like_a_dimension:
        return xr.Dataset(data_vars, coords=coord_vars, attrs=attrs)
    variables, indexes = dict(data_vars), {}
    for name, variable in coord_vars.items():
        if variable.dims == (name,):
            index = xr.indexes.PandasIndex(pd.Index(variable.values), name, coord_dtype=variable.dtype)
            variable = index.create_variables({name: variable})[name]
            indexes[name] = index
        variables[name] = variable
    return construct(variables, set(coord_vars), attrs=attrs, indexes=indexes)


def tidy_table(ds: xr.Dataset):
    """A result's time histories as one long table (``vbi export``): a row per time step,
    variable and component, with columns ``time`` [s], ``variable``, ``component`` (the contact,
    section, support or vehicle label; empty for a single history), ``value`` (SI) and ``units``."""
    import pandas as pd

    labels = {"contact": "contact_label", "section": "section_label", "support": "support_label",
              "vehicle": "vehicle_label"}  # fmt: skip
    time = ds.time.values
    frames = []
    for name, variable in ds.data_vars.items():
        if variable.dims[:1] != ("time",) or variable.ndim > 2:
            continue
        values = np.asarray(variable.values, dtype=float).reshape(time.size, -1)
        if variable.ndim == 2:
            dim = variable.dims[1]
            components = [str(v) for v in ds[labels[dim]].values] if labels.get(dim) in ds else None
            components = components or [str(i) for i in range(values.shape[1])]
        else:
            components = [""]
        frames.append(
            pd.DataFrame(
                {
                    "time": np.repeat(time, values.shape[1]),
                    "variable": name,
                    "component": np.tile(components, time.size),
                    "value": values.ravel(),
                    "units": variable.attrs.get("units", ""),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def standard_attributes(attrs: dict[str, Any]) -> dict[str, Any]:
    """Global CF attributes of a vbi file, followed by ``attrs`` (JSON-encoding dicts)."""
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    out: dict[str, Any] = {
        "Conventions": "CF-1.10",
        "title": attrs.pop("title", "vbi result"),
        "source": f"vbi {__version__}",
        "history": f"{now} created by vbi {__version__}",
        "references": REFERENCES,
    }
    for key, value in attrs.items():
        out[key] = _netcdf_attribute(value)
    return out


def _netcdf_attribute(value: Any) -> Any:
    """Turn a Python value into something netCDF4 stores as an attribute."""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, dict):
        return json.dumps(value, sort_keys=True)
    if isinstance(value, list | tuple) and value and isinstance(value[0], str):
        return json.dumps(list(value))
    if value is None:
        return ""
    return value


def _encoding(ds: xr.Dataset) -> dict[str, dict[str, Any]]:
    """The on-disk encoding, kept apart from the data: compress floats, store flags as bytes."""
    encoding: dict[str, dict[str, Any]] = {}
    for name, var in ds.variables.items():
        if var.dtype.kind == "f":
            encoding[name] = {"zlib": True, "complevel": 1, "_FillValue": np.nan}
        elif var.dtype.kind == "b" or name in _BOOL_VARIABLES:
            encoding[name] = {"dtype": "i1"}
    return encoding


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[str]:
    """A temporary name beside ``path`` to write to; renamed to ``path`` only on success.

    The file gets the usual permissions (``0666`` less the umask, not ``mkstemp``'s
    ``0600``). On any error the temporary file is removed and nothing appears at ``path``.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    # a hidden name ending in .tmp: a file left by a killed run never looks like a result
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        yield tmp_name
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_name, 0o666 & ~umask)
        os.replace(tmp_name, target)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


def write_dataset(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write ``ds`` to ``path`` atomically (netCDF4 engine), see :func:`atomic_path`.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    with atomic_path(path) as tmp_name:
        ds.to_netcdf(tmp_name, engine="netcdf4", encoding=_encoding(ds))
    return Path(path)


def write_text(text: str, path: str | os.PathLike[str]) -> Path:
    """Write a text file (tables, JSON) atomically, like :func:`write_dataset`."""
    with atomic_path(path) as tmp_name, open(tmp_name, "w") as handle:
        handle.write(text)
    return Path(path)
