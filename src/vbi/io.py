"""NetCDF files of vbi: the variable registry, the dataset builder and the atomic writer.

Every file vbi writes (case results, road profiles, study aggregates) goes through
:func:`write_dataset`: it writes to a temporary name beside the target and renames it
into place, so an interrupted or failed run never leaves a file that looks valid.
Variables carry CF-1.10 attributes (``units`` in UDUNITS spelling, ``long_name``); the
names, dimensions and units of the result variables are declared once in
:data:`RESULT_VARIABLES` and used by the writer, the tests and the figure labels.
Conventions: SI units, ``z`` positive up, ``x`` along the direction of travel.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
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
        Dimension names, in order.
    units : str
        UDUNITS spelling (``"1"`` for dimensionless).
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


#: The glossary of result variables: name -> dims, units, long_name.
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
    "static_contact_force": Variable(("contact",), "N", "static contact load"),
    "contact_label": Variable(("contact",), "1", "contact name"),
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

#: The dimensions of one case's result; a study adds its varied parameters to these.
RESULT_DIMENSIONS = ("time", "contact", "section", "support")

_BOOL_VARIABLES = {"on_deck", "saturated"}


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
        variables[name] = xr.Variable(spec.dims, np.asarray(values), var_attrs)
    coord_vars = {name: variables.pop(name) for name in coords if name in variables}
    return xr.Dataset(variables, coords=coord_vars, attrs=standard_attributes(attrs))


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
