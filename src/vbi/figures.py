"""Figures of the studies: the paper's, those beyond it, and generic ones for any study.

One registry, :data:`FIGURES`, names every figure ("fig03" ... "fig19" after the paper's
numbering; beyond it "spread_*", "contact_models", "continuous_moment",
"continuous_amplification", "damage", "traffic", "code_vehicles", the drive-by
"drive_by_spectra" and "drive_by_damage", and "sweep_*"); :func:`figure_spec` adds the
generic figures every study can draw, "peaks_<dimension>" (its peak responses against one
varied parameter) and "histories" (the histories of a few of its cases). Each entry says
which study dataset it is drawn from by default (``vbi.study``: varied parameters as
dimensions, ``time``, per-case ``x_over_L`` and :data:`vbi.study.CASE_PROPERTIES`; a figure
comparing studies names the others in ``also``), the quantity it shows, what it needs of a
study (:class:`Needs`, checked before anything runs by :func:`check_figures`) and how it is
drawn. :func:`render` draws one from any study and writes it to every output path
atomically (PNG at :data:`DPI`, PDF, by suffix); drawn from another study than its own, a
figure is titled by that study. :data:`TABLES` builds a study's own tables (the design-code
comparison of a sweep, :mod:`vbi.verification`; the bridge frequency identified from a
passing vehicle).

Figures only read their datasets: the axle events come from the stored wheelbase and deck
length, the marked frequencies from the stored modes, and the cases a run flagged
(:data:`vbi.verification.FLAGS`) are marked where the flag first rises (:data:`FLAG_MARKS`)
and counted in the legend.

Conventions: the datasets are SI with ``z`` up (deflections under load are negative) and
the figures keep that sign; they show displacements in mm, accelerations in m/s^2 and
reactions in kN, against ``V t / L`` (Figs. 3-4) or the front axle position ``x / L``.
Figures are built with :class:`matplotlib.figure.Figure` directly (no pyplot, so no global
figure state and no interactive backend); nothing here prints.

References
----------
Yu H, Wang B, Li Y, Zhang Y, Zhang W (2018). Road vehicle-bridge interaction considering
varied vehicle speed based on convenient combination of Simulink and ANSYS. Shock and
Vibration 2018:1389628. doi:10.1155/2018/1389628

Yang YB, Wu YS (2001). A versatile element for analyzing vehicle-bridge interaction
response. Engineering Structures 23(5):452-469. doi:10.1016/S0141-0296(00)00065-1

Yang YB, Lin CW, Yau JD (2004). Extracting bridge frequencies from the dynamic response of a
passing vehicle. Journal of Sound and Vibration 272(3-5):471-493. doi:10.1016/j.jsv.2003.03.003
"""

from __future__ import annotations

import itertools
import json
import os
import re
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import xarray as xr

from vbi.io import RESULT_VARIABLES, atomic_path
from vbi.presets import PRESETS
from vbi.study import dimension_name, pass_coordinate_name
from vbi.traffic import entries
from vbi.verification import (
    FLAGS,
    PUBLISHED,
    cases,
    code_amplifications_of,
    code_comparison,
    flag_counts,
    time_over_span,
)

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn: the workflow plans without it
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

#: Resolution of the PNG files [dots per inch].
DPI = 150

#: Output formats by file suffix.
FORMATS = {".png": "png", ".pdf": "pdf"}

#: Matplotlib settings of every figure (applied with ``matplotlib.rc_context``).
STYLE = {
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "figure.titlesize": 9.5,
    "legend.fontsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.2,
    "savefig.bbox": "tight",
}

#: The quantiles of the bands the figures shade over realisations, passes or cases [1].
BAND = (0.05, 0.95)


@dataclass(frozen=True)
class Quantity:
    """How a dataset variable is shown.

    Parameters
    ----------
    units : str
        Units the dataset must carry (UDUNITS spelling).
    display_units : str
        Units on the axis.
    scale : float
        Factor from ``units`` to ``display_units``.
    label : str, optional
        Axis label without units; the variable's ``long_name`` (capitalised) when omitted.
    """

    units: str
    display_units: str
    scale: float
    label: str | None = None

    def axis_label(self, variable: xr.DataArray) -> str:
        """Axis label ``name [units]`` of ``variable`` (checks its units)."""
        if variable.attrs.get("units") != self.units:
            raise ValueError(
                f"{variable.name}: units {variable.attrs.get('units')!r}, expected {self.units!r}"
            )
        name = self.label or variable.attrs.get("long_name", str(variable.name))
        return f"{name[0].upper()}{name[1:]} [{self.display_units}]"


#: The quantities the figures show: variable name -> display.
QUANTITIES: dict[str, Quantity] = {
    "midspan_displacement": Quantity("m", "mm", 1e3),
    "midspan_acceleration": Quantity("m s-2", "m/s²", 1.0),
    "body_acceleration": Quantity("m s-2", "m/s²", 1.0),
    "measured_contact_point_response": Quantity("m s-2", "m/s²", 1.0),
    "hinge_horizontal_reaction": Quantity("N", "kN", 1e-3, "Hinge horizontal reaction (+ travel)"),
    "dynamic_amplification": Quantity("1", "-", 1.0, "Dynamic amplification of midspan displacement"),
    "bending_moment": Quantity("N m", "kN m", 1e-3, "Bending moment (sagging positive)"),
    "max_abs_midspan_displacement": Quantity("m", "mm", 1e3),
    "max_abs_midspan_acceleration": Quantity("m s-2", "m/s²", 1.0),
    "max_abs_body_acceleration": Quantity("m s-2", "m/s²", 1.0),
    "max_hinge_reaction": Quantity("N", "kN", 1e-3),
    "min_contact_load_ratio": Quantity("1", "-", 1.0),
}

#: The responses whose dynamic amplification a continuous deck's figure compares: name ->
#: (variable, section or support label, sign of the extreme that matters). The
#: amplification of each is its largest ``sign * value`` over the run divided by that of the
#: static response to the static axle loads at the same positions (``static_<variable>``).
CONTINUOUS_RESPONSES: dict[str, tuple[str, str, float]] = {
    "deflection at midspan of span 2": ("section_displacement", "span2_mid", -1.0),
    "sagging moment at midspan of span 2": ("bending_moment", "span2_mid", 1.0),
    "hogging moment at support 2": ("bending_moment", "support2", -1.0),
    "reaction at support 2": ("support_vertical_reaction", "support2", 1.0),
}

#: Reference values at which a sweep figure holds the parameters it does not plot:
#: the paper's section-4 standard case (60 km/h, constant speed, damping 0.025).
SWEEP_REFERENCE = {"entry_speed": 60 / 3.6, "acceleration": 0.0, "damping_ratio": 0.025}

#: Axis words of the sweep figures' abscissae: dimension -> (label, scale to display units).
SWEEP_AXES = {
    "entry_speed": ("Entry speed [km/h]", 3.6),
    "acceleration": ("Longitudinal acceleration [m/s²]", 1.0),
    "damping_ratio": ("Bridge damping ratio [-]", 1.0),
}


def _signed(text: str) -> str:
    return text.replace("-", "\N{MINUS SIGN}")


def _acceleration_label(value: float) -> str:
    return "0 m/s²" if value == 0 else _signed(f"{value:+.1f} m/s²")


#: Legend entry of each varied parameter's value.
CASE_LABELS: dict[str, Callable[[object], str]] = {
    "entry_speed": lambda value: f"{float(value) * 3.6:.0f} km/h",
    "acceleration": lambda value: _acceleration_label(float(value)),
    "road_class": lambda value: f"Class {value}",
    "damping_ratio": lambda value: f"ξ = {float(value):g}",
    "contact_model": lambda value: f"{value} tyre",
    "preset": lambda name: PRESETS[str(name)].description if str(name) in PRESETS else str(name),
    "pitch_coupling": lambda value: (
        "Present case 1 (pitch coupling)" if bool(value) else "Present case 2 (Yang & Wu model)"
    ),
}


@dataclass(frozen=True)
class Needs:
    """What a figure needs of the study it is drawn from, all known before any case runs
    (:class:`StudyOutline`, :func:`missing_needs`).

    Parameters
    ----------
    dims : tuple of str
        The varied parameters it draws along: each must be a dimension of the study (or, of a
        sampled study, a coordinate along ``pass``).
    others : tuple of str or None
        The further dimensions the study may have: ``()`` none, ``None`` any (pooled or
        held at a reference value).
    histories : bool
        It reads per-case time histories (the study keeps them, ``keep_histories``).
    sections : tuple of str
        Section or support labels of the deck it reads (``span2_mid``, ``support2``).
    vehicles : tuple of str
        Vehicle labels of the ``vehicles`` list it reads.
    """

    dims: tuple[str, ...] = ()
    others: tuple[str, ...] | None = ()
    histories: bool = True
    sections: tuple[str, ...] = ()
    vehicles: tuple[str, ...] = ()


@dataclass(frozen=True)
class FigureSpec:
    """One figure: the study dataset it is drawn from, what it shows, needs and how it is drawn.

    Parameters
    ----------
    study : str or None
        The study in ``config/config.yaml`` it is drawn from by default (its own); ``None``
        for a generic figure, drawn from whichever study lists it.
    title : str
        Title on the figure (after ``Fig. <number>:`` for a paper figure).
    quantity : str
        Variable of the study dataset shown (a key of :data:`QUANTITIES`).
    draw : callable
        ``draw(spec, dataset, *also) -> matplotlib.figure.Figure``: the dataset of ``study``,
        then those of ``also`` in order.
    also : tuple of str
        Further studies whose datasets the figure reads (a figure that compares studies).
    needs : Needs
        What it needs of the study (and of each of ``also``).
    number : int, optional
        The paper's figure number.
    caption : str, optional
        Name of its caption ``workflow/report/<caption>.rst`` (by default the figure's name).
    """

    study: str | None
    title: str
    quantity: str
    draw: Callable[..., Figure] = field(repr=False)
    also: tuple[str, ...] = ()
    needs: Needs = Needs()
    number: int | None = None
    caption: str | None = None

    @property
    def studies(self) -> tuple[str, ...]:
        """Every study whose dataset the figure reads: ``study``, then ``also``."""
        return (self.study, *self.also)

    @property
    def heading(self) -> str:
        """The title on the figure: ``Fig. <number>: <title>`` for a paper figure."""
        return f"Fig. {self.number}: {self.title}" if self.number else self.title

    def drawn_from(self, study: str) -> FigureSpec:
        """The figure drawn from ``study``: itself from its own study, else titled by ``study``
        (a paper figure drawn from another study is not the paper's figure)."""
        if study == self.study:
            return self
        return replace(self, study=study, number=None, title=f"{study}: {self.title}")


@dataclass(frozen=True)
class StudyOutline:
    """What a study's dataset will hold, from its configuration and first case alone.

    Parameters
    ----------
    name : str
        The study.
    dims : tuple of str
        Its dimensions: the varied keys' names (:func:`vbi.study.dimension_name`), or ``pass``.
    coordinates : tuple of str
        The varied and drawn values along ``pass`` of a sampled study.
    histories : bool
        It keeps per-case time histories.
    signals : tuple of str
        The variables a drive-by dataset keeps (``signals``).
    models : tuple of str
        The vehicle model of each vehicle of its first case.
    vehicles : tuple of str
        Their labels.
    sections : tuple of str
        The section and support labels of its first case's deck (every midspan, every support).
    """

    name: str
    dims: tuple[str, ...]
    coordinates: tuple[str, ...]
    histories: bool
    signals: tuple[str, ...]
    models: tuple[str, ...]
    vehicles: tuple[str, ...]
    sections: tuple[str, ...]


def study_outline(name: str, spec: dict, case: dict) -> StudyOutline:
    """The :class:`StudyOutline` of study ``name`` from its configuration ``spec`` (a study of
    the workflow config) and its first validated ``case``."""
    varied = list(spec.get("vary") or {})
    sample = spec.get("sample")
    drawn = list(sample["keys"]) if sample else []
    bridge = case["bridge"]
    spans = len(bridge["spans"]) if bridge.get("spans") else 1
    listed = entries(case)
    return StudyOutline(
        name=name,
        dims=("pass",) if sample else tuple(dimension_name(key) for key in varied),
        coordinates=tuple(pass_coordinate_name(key) for key in [*varied, *drawn]) if sample else (),
        histories=bool(spec.get("keep_histories", True)),
        signals=tuple((spec.get("signals") or {}).get("variables", ())),
        models=tuple(entry["vehicle"]["model"] for entry in listed),
        vehicles=tuple(entry["label"] for entry in listed),
        sections=tuple(f"span{i}_mid" for i in range(1, spans + 1))
        + tuple(f"support{j}" for j in range(1, spans + 2)),
    )


#: Vehicle models without a body: their body responses are NaN.
BODILESS_MODELS = ("moving_force",)


def missing_needs(spec: FigureSpec, outline: StudyOutline) -> list[str]:
    """What the study of ``outline`` lacks for the figure ``spec`` (:class:`Needs`, and its
    quantity: a history the study keeps, a drive-by signal, a body the vehicle has), in words;
    empty if it can be drawn."""
    needs = spec.needs
    have = ", ".join(outline.dims) or "none"
    reasons = [
        f"it draws along {dim!r}, which the study does not vary (its dimensions: {have})"
        for dim in needs.dims
        if dim not in outline.dims + outline.coordinates
    ]
    extra = [dim for dim in outline.dims if dim not in needs.dims and dim not in (needs.others or ())]
    if needs.others is not None and extra:
        reasons.append(f"it has no place for the study's further dimension(s) {', '.join(extra)}")
    if needs.histories and not outline.histories:
        reasons.append("it reads time histories, which the study does not keep (keep_histories: false)")
    if spec.quantity in RESULT_VARIABLES and not needs.histories and spec.quantity not in outline.signals:
        reasons.append(f"it shows the signal {spec.quantity}, which is not among the study's signals")
    if "body" in spec.quantity and all(model in BODILESS_MODELS for model in outline.models):
        models = ", ".join(sorted(set(outline.models)))
        reasons.append(f"it shows {spec.quantity}, and the study's vehicles ({models}) have no body")
    reasons += [
        f"it reads the section {label!r}, which the study's deck has not ({', '.join(outline.sections)})"
        for label in needs.sections
        if label not in outline.sections
    ]
    reasons += [
        f"it reads the vehicle {label!r}, which the study's cases have not (they have "
        f"{', '.join(outline.vehicles)})"
        for label in needs.vehicles
        if label not in outline.vehicles
    ]
    return reasons


def check_figures(study: str, names: Sequence[str], outlines: Mapping[str, StudyOutline]) -> None:
    """Refuse, before anything runs, a figure of ``names`` that study ``study`` (or a study it
    compares with, ``also``) cannot give what it needs (:func:`missing_needs`).

    Raises
    ------
    ValueError
        Naming the study, the figure and what is missing.
    """
    for name in names:
        try:
            spec = figure_spec(name)
        except KeyError as error:
            raise ValueError(f"studies.{study}.figures: {error.args[0]}") from None
        for other in (study, *spec.also):
            if other not in outlines:
                raise ValueError(
                    f"studies.{study}.figures: figure {name} also reads the study {other!r}, "
                    "which the config does not declare"
                )
            reasons = missing_needs(spec, outlines[other])
            if reasons:
                whose = "" if other == study else f" (it compares study {study} with study {other})"
                raise ValueError(
                    f"studies.{study}.figures: figure {name} cannot be drawn from study {other}{whose}: "
                    + "; ".join(reasons)
                )


def generic_figures(outline: StudyOutline) -> list[str]:
    """The generic figures of a study that lists none: its peak responses against each of its
    varied parameters (``peaks_<dimension>``; a sampled study's values along ``pass``), and
    the histories of a few cases when it keeps them."""
    along = outline.coordinates or outline.dims
    return [f"peaks_{dim}" for dim in along] + (["histories"] if outline.histories else [])


def vehicle_entry(case: dict, label: str | None = None) -> dict:
    """The entry ``{label, vehicle, motion, ...}`` of vehicle ``label`` of a validated case
    (:func:`vbi.traffic.entries`); ``label`` may be left out when the case has one vehicle."""
    listed = entries(case)
    labels = [entry["label"] for entry in listed]
    if label is None:
        if len(listed) != 1:
            raise ValueError(f"the case has the vehicles {labels}: name the one meant")
        return listed[0]
    if label not in labels:
        raise ValueError(f"the case has no vehicle {label!r}; its vehicles are {labels}")
    return listed[labels.index(label)]


def _shared(values: list, what: str):
    """The one value all of ``values`` share (floats: within a relative 1e-9, the roundoff of
    the same quantity computed in different cases)."""
    if values and all(isinstance(value, float) for value in values):
        if not np.allclose(values, values[0], rtol=1e-9, atol=0.0):
            raise ValueError(f"the cases of this dataset differ in {what}: {sorted(set(values))}")
        return values[0]
    distinct = sorted(set(values))
    if len(distinct) != 1:
        raise ValueError(f"the cases of this dataset differ in {what}: {distinct}")
    return distinct[0]


def _per_case(values: xr.DataArray) -> list[float]:
    """The values of a per-case variable of the cases that ran (NaN elsewhere)."""
    flat = np.asarray(values.values, dtype=float).ravel()
    return [float(value) for value in flat[np.isfinite(flat)]]


def deck_length(ds: xr.Dataset) -> float:
    """The deck length all cases of ``ds`` share (its ``deck_length``) [m]."""
    return _shared(_per_case(ds.deck_length), "deck length")


def _of_vehicle(values: xr.DataArray, ds: xr.Dataset, vehicle: str | None) -> xr.DataArray:
    """``values`` of vehicle ``vehicle`` (its ``vehicle_label``) where they are per vehicle."""
    if "vehicle" not in values.dims:
        return values
    labels = [str(label) for label in ds.vehicle_label.values]
    if vehicle is None:
        raise ValueError(f"the case has the vehicles {labels}: name the one meant")
    return values.isel(vehicle=_label_index(ds, "vehicle", vehicle))


def axle_marks(ds: xr.Dataset, vehicle: str | None = None) -> dict[str, float]:
    """Front axle positions ``x / L`` of one vehicle's axle events, from the cases of ``ds``.

    ``P1``: the rear axle enters the deck; ``P2``: the front axle leaves; ``P3``: the rear
    axle leaves. Forward (entering at ``x = 0``) they are at ``x_front`` = wheelbase, ``L``
    and ``L`` + wheelbase; backward (entering at ``x = L``) at ``L`` - wheelbase, 0 and
    -wheelbase. The wheelbase (front to rearmost contact) and ``L`` are the dataset's
    ``wheelbase`` and ``deck_length``, the direction the case's; all cases must agree.

    Parameters
    ----------
    ds : xarray.Dataset
        A study dataset.
    vehicle : str, optional
        Label of the vehicle of a ``vehicles`` list; may be left out when there is one.

    Returns
    -------
    dict
        ``{"P1": ..., "P2": ..., "P3": ...}`` [1].
    """
    wheelbase = _shared(_per_case(_of_vehicle(ds.wheelbase, ds, vehicle)), "vehicle wheelbase")
    directions = [vehicle_entry(case, vehicle)["motion"].get("direction") for case in cases(ds)]
    sign = -1.0 if _shared(directions, "vehicle direction") == "backward" else 1.0
    span = deck_length(ds)
    entered, left = (0.0, 1.0) if sign > 0 else (1.0, 0.0)  # x / L of the deck end it enters and leaves
    return {"P1": entered + sign * wheelbase / span, "P2": left, "P3": left + sign * wheelbase / span}


def _varied(ds: xr.Dataset) -> list[str]:
    """The varied-parameter dimensions of a study dataset: those of its peak quantities."""
    return list(ds["max_abs_midspan_displacement"].dims)


def _each_case(ds: xr.Dataset, dimension: str) -> Iterator[tuple[object, xr.Dataset]]:
    others = [dim for dim in _varied(ds) if dim != dimension]
    if dimension not in ds.dims or others:
        raise ValueError(f"expected a dataset varied along {dimension!r} only, got dimensions {_varied(ds)}")
    for value in ds[dimension].values:
        yield value.item(), ds.sel({dimension: value})


#: How the figures mark where a flagged case's flag (:data:`vbi.verification.FLAGS`) first
#: rises: flag -> (the case's time of it, :data:`vbi.study.CASE_PROPERTIES`; marker style).
FLAG_MARKS: dict[str, tuple[str, dict]] = {
    "lift_off": ("lift_off_time", {"marker": "v", "ms": 7.0}),
    "saturation": ("saturation_time", {"marker": "s", "ms": 5.5}),
}


def _plot_history(
    axes: Axes,
    position: xr.DataArray,
    variable: xr.DataArray,
    quantity: Quantity,
    case: xr.Dataset | None = None,
    **style,
):
    """One case's history against ``position``; with its ``case`` dataset, a marker (in the
    line's colour, :data:`FLAG_MARKS`) where each of its flags first rose."""
    running = np.isfinite(position.values)  # NaN once a case has ended
    lines = axes.plot(
        position.values[running], quantity.scale * variable.values[running], gid="case", **style
    )
    for flag, (time_name, marker) in FLAG_MARKS.items():
        if case is None or time_name not in case or not np.isfinite(when := float(case[time_name])):
            continue
        step = int(np.argmin(np.abs(position.time.values - when)))
        axes.plot(position.values[step], quantity.scale * variable.values[step], ls="none", mec="k",
                  color=lines[0].get_color(), zorder=5, gid=f"flag:{flag}", **marker)  # fmt: skip
    return lines


def _figure(**kwargs) -> Figure:
    """A :class:`matplotlib.figure.Figure` of ``kwargs`` (matplotlib imported here, not with the module)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def _line(*args, **kwargs) -> Line2D:
    """A :class:`matplotlib.lines.Line2D` (a legend entry) of ``args`` and ``kwargs``."""
    from matplotlib.lines import Line2D

    return Line2D(*args, **kwargs)


def _flag_handles(counts: Mapping[str, int], total: int) -> list[Line2D]:
    """Legend entries of the flags ``counts`` (flag -> cases flagged) of ``total`` cases shown."""
    return [
        _line(
            [],
            [],
            ls="none",
            mfc="w",
            mec="k",
            **FLAG_MARKS[flag][1],
            label=f"{FLAGS[flag][1]} (first): {count} of {total} cases",
        )  # fmt: skip
        for flag, count in counts.items()
        if count
    ]


def _legend_handles(axes: Axes) -> list:
    """The legend entries of the axes, with one per flag marked on it counting its cases."""
    shown = sum(line.get_gid() == "case" for line in axes.lines)
    counts = {flag: sum(line.get_gid() == f"flag:{flag}" for line in axes.lines) for flag in FLAG_MARKS}
    return axes.get_legend_handles_labels()[0] + _flag_handles(counts, shown)


def _legend(axes: Axes, **kwargs) -> None:
    """The axes' legend (:func:`_legend_handles`)."""
    axes.legend(handles=_legend_handles(axes), **{"loc": "best", **kwargs})


def flagged(ds: xr.Dataset) -> dict[str, xr.DataArray]:
    """Whether each case of a study dataset raised each flag of :data:`vbi.verification.FLAGS`
    (its peak flag, ``any_*``), on the study's grid."""
    return {flag: ds[column] == 1.0 for flag, (column, _) in FLAGS.items()}


def _mark_points(axes: Axes, x, y, flags: Mapping[str, np.ndarray]) -> None:
    """An open marker (:data:`FLAG_MARKS`) around each point ``(x, y)`` of a flagged case."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    for flag, mask in flags.items():
        mask = np.asarray(mask, dtype=bool) & np.isfinite(y)
        if mask.any():
            style = {**FLAG_MARKS[flag][1], "ms": 1.6 * FLAG_MARKS[flag][1]["ms"]}
            axes.plot(x[mask], y[mask], ls="none", mfc="none", mec="k", mew=1.0, zorder=5, gid=f"flag:{flag}",
                      **style)  # fmt: skip


def _flag_counts(ds: xr.Dataset) -> tuple[dict[str, int], int]:
    """The number of cases of ``ds`` each flag marks, and of the cases that ran
    (:func:`vbi.verification.flag_counts`)."""
    table = flag_counts(ds)
    return dict(zip(FLAGS, table["cases flagged"].tolist(), strict=True)), int(table["cases"].iloc[0])


def _decorate(axes: Axes, x_label: str, x_max: float, y_label: str) -> None:
    axes.axhline(0.0, color="0.4", lw=0.6, zorder=0)
    axes.set_xlim(0.0, x_max)
    axes.set_xlabel(x_label)
    axes.set_ylabel(y_label)


#: Names of the vehicle models on the figures.
VEHICLE_NAMES = {
    "rigid_beam": "Yang & Wu rigid beam",
    "full_car": "7-DOF vehicle",
    "moving_force": "moving forces",
    "tractor_semitrailer": "tractor-semitrailer",
}


def _speed_label(speed: float) -> str:
    return f"{speed:.4g} m/s ({speed * 3.6:.0f} km/h)"


#: What :func:`case_summary` tells of a shared value of the deck and road, then of each
#: vehicle entry (:func:`vbi.traffic.entries`): (section, key, words; empty words say nothing).
_SUMMARY = (
    (
        ("bridge", "span", lambda span: f"L = {span:g} m"),
        ("bridge", "spans", lambda spans: f"spans {' + '.join(f'{span:g}' for span in spans)} m"),
        ("bridge", "damping_ratio", CASE_LABELS["damping_ratio"]),
        ("road", "profile", lambda profile: "smooth road" if profile == "smooth" else "rough road"),
    ),
    (
        ("vehicle", "model", lambda model: VEHICLE_NAMES.get(model, model.replace("_", " "))),
        ("motion", "speed", lambda speed: f"entering at {_speed_label(speed)}"),
        (
            "motion",
            "acceleration",
            lambda value: "constant speed" if value == 0 else _acceleration_label(value),
        ),
        ("motion", "direction", lambda direction: "from x = L" if direction == "backward" else ""),
    ),
)


def summary_of_cases(every: list[dict], separator: str = "; ", vehicles: bool = True) -> str:
    """The parameters all of the validated cases ``every`` share, in words: the bridge and road,
    then (if ``vehicles``) each vehicle and its motion (``<label>: ...`` for several vehicles),
    the groups joined by ``separator``; the parameters that differ are left to the legend."""

    def common(value_of: Callable[[dict], object]) -> object | None:
        values = {json.dumps(value_of(case)) for case in every}
        return json.loads(values.pop()) if len(values) == 1 else None

    def words(group: tuple, section_of: Callable[[dict], dict]) -> str:
        said = []
        for section, key, describe in group:
            value = common(lambda case, section=section, key=key: section_of(case)[section].get(key))
            if value is not None and (text := describe(value)):
                said.append(text)
        return ", ".join(said)

    deck, vehicle = _SUMMARY
    groups = [words(deck, lambda case: case)]
    labels = (common(lambda case: [entry["label"] for entry in entries(case)]) or []) if vehicles else []
    if len(labels) == 1:
        groups.append(words(vehicle, lambda case: entries(case)[0]))
    for index, label in enumerate(labels if len(labels) > 1 else []):
        groups.append(f"{label}: {words(vehicle, lambda case, index=index: entries(case)[index])}")
    return separator.join(group for group in groups if group)


def case_summary(ds: xr.Dataset) -> str:
    """The parameters all cases of ``ds`` share, in words (:func:`summary_of_cases`); of a
    dataset of peaks only (no ``cases``), its base case and fixed keys."""
    if "cases" not in ds.attrs:
        return f"{ds.attrs.get('base_case', 'the base case')} with {ds.attrs.get('fixed', '{}')}"
    return summary_of_cases(cases(ds))


def _new_figure(
    spec: FigureSpec, ds: xr.Dataset, columns: int = 1, rows: int = 1
) -> tuple[Figure, list[Axes]]:
    """A figure titled after ``spec`` and :func:`case_summary` with ``rows`` x ``columns``
    panels (rows share x and y)."""
    size = (6.4 if columns == 1 else 10.5, 4.2 if rows == 1 else 1.4 + 2.1 * rows)
    figure = _figure(figsize=size, layout="constrained")
    shared = rows > 1
    axes = figure.subplots(rows, columns, squeeze=False, sharex=shared, sharey=shared)
    figure.suptitle(f"{spec.heading}\n{case_summary(ds)}")
    return figure, list(axes.ravel())


def _draw_yang_wu_constant(spec: FigureSpec, ds: xr.Dataset, x_max: float = 2.0) -> Figure:
    """Figs. 3-4: the single constant-speed case against ``V t / L``, with Yang & Wu's values."""
    quantity = QUANTITIES[spec.quantity]
    variable = ds[spec.quantity]
    position = time_over_span(ds)
    figure, (axes,) = _new_figure(spec, ds)
    _plot_history(axes, position, variable, quantity, ds, color="C0", label="Present")
    if spec.quantity == "midspan_displacement":
        peak, _ = PUBLISHED["yang_wu_peak_midspan_displacement"]
        where, _ = PUBLISHED["yang_wu_peak_position"]
        axes.plot(
            where,
            -quantity.scale * peak,
            "kx",
            ms=8,
            mew=1.5,
            label=f"Yang & Wu peak ({1e3 * peak:.2f} mm at {where:.2f})",
        )
        lowest = int(np.nanargmin(variable.values))
        axes.plot(
            position.values[lowest],
            quantity.scale * variable.values[lowest],
            "o",
            mfc="none",
            mec="C3",
            label=f"Present peak ({-quantity.scale * variable.values[lowest]:.2f} mm at "
            f"{position.values[lowest]:.3f})",
        )
    else:
        amplitude, _ = PUBLISHED["yang_wu_body_acceleration_amplitude"]
        for sign in (1.0, -1.0):
            axes.axhline(
                sign * amplitude,
                color="k",
                ls=":",
                lw=1.0,
                label=f"Yang & Wu amplitude ±{amplitude:.2f} m/s²" if sign > 0 else None,
            )
    _decorate(axes, "V t / L [-]", x_max, quantity.axis_label(variable))
    _legend(axes)
    return figure


def _draw_comparison(spec: FigureSpec, ds: xr.Dataset, dimension: str, x_max: float) -> Figure:
    """One line per value of ``dimension`` against the front axle position ``x / L``."""
    quantity = QUANTITIES[spec.quantity]
    figure, (axes,) = _new_figure(spec, ds)
    for index, (value, case) in enumerate(_each_case(ds, dimension)):
        _plot_history(
            axes,
            case.x_over_L,
            case[spec.quantity],
            quantity,
            case,
            color=f"C{index}",
            label=CASE_LABELS[dimension](value),
        )
    _decorate(axes, "x / L [-]", x_max, quantity.axis_label(ds[spec.quantity]))
    _legend(axes)
    return figure


def _mark_axle_events(axes: Axes, marks: dict[str, float]) -> None:
    for name, position in marks.items():
        axes.axvline(position, color="0.3", ls="--", lw=0.8, zorder=1)
        axes.annotate(
            name,
            (position, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, -10),
            textcoords="offset points",
            fontsize=8,
            color="0.2",
        )


def _draw_acceleration_braking(spec: FigureSpec, ds: xr.Dataset, x_max: float = 1.5) -> Figure:
    """Figs. 10-13: (a) acceleration and (b) braking, each with the constant-speed case and
    the axle events P1-P3."""
    quantity = QUANTITIES[spec.quantity]
    marks = axle_marks(ds)
    figure, panels = _new_figure(spec, ds, columns=2)
    magnitudes = sorted({abs(float(value)) for value in ds.acceleration.values})
    for axes, (title, sign) in zip(panels, (("(a) Acceleration", 1.0), ("(b) Braking", -1.0)), strict=True):
        for value, case in _each_case(ds, "acceleration"):
            if value * sign < 0:
                continue
            colour = "k" if value == 0 else f"C{magnitudes.index(abs(value))}"
            _plot_history(
                axes,
                case.x_over_L,
                case[spec.quantity],
                quantity,
                case,
                color=colour,
                lw=0.9 if value == 0 else 1.2,
                label=CASE_LABELS["acceleration"](value),
            )
        _decorate(axes, "x / L [-]", x_max, quantity.axis_label(ds[spec.quantity]))
        _mark_axle_events(axes, marks)
        axes.set_title(title)
        _legend(axes)
    return figure


def _on_common_positions(ds: xr.Dataset, quantity: str, x_max: float) -> tuple[np.ndarray, xr.DataArray]:
    """``quantity`` of every case interpolated onto one ``x / L`` grid (NaN outside a case)."""
    grid = np.linspace(0.0, x_max, 601)

    def one_case(position: np.ndarray, values: np.ndarray) -> np.ndarray:
        running = np.isfinite(position)
        return np.interp(grid, position[running], values[running], left=np.nan, right=np.nan)

    values = xr.apply_ufunc(
        one_case,
        ds.x_over_L,
        ds[quantity],
        input_core_dims=[["time"], ["time"]],
        output_core_dims=[["x_over_L_grid"]],
        vectorize=True,
    )
    return grid, values


def _draw_spread_history(spec: FigureSpec, ds: xr.Dataset, x_max: float = 1.5) -> Figure:
    """Median and :data:`BAND` over the realisations of each road class against ``x / L``."""
    quantity = QUANTITIES[spec.quantity]
    grid, values = _on_common_positions(ds, spec.quantity, x_max)
    classes = values.road_class.values
    figure, panels = _new_figure(spec, ds, rows=classes.size)
    for index, (axes, road_class) in enumerate(zip(panels, classes, strict=True)):
        per_class = values.sel(road_class=road_class).transpose("realisation", "x_over_L_grid")
        band = quantity.scale * np.nanquantile(per_class.values, [BAND[0], 0.5, BAND[1]], axis=0)
        count = per_class.sizes["realisation"]
        label = CASE_LABELS["road_class"](road_class)
        axes.fill_between(
            grid, band[0], band[2], color=f"C{index}", alpha=0.3, lw=0, label=f"{label}: {_band_words()}"
        )
        axes.plot(grid, band[1], color=f"C{index}", label=f"{label}: median of {count} roads")
        _decorate(axes, "x / L [-]" if axes is panels[-1] else "", x_max, "")
        axes.legend(loc="best")
    figure.supylabel(quantity.axis_label(ds[spec.quantity]), fontsize=STYLE["font.size"])
    return figure


def _draw_spread_distribution(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """Distribution of a per-case peak quantity over the realisations of each road class."""
    quantity = QUANTITIES[spec.quantity]
    frame = (quantity.scale * ds[spec.quantity]).to_dataframe(name="value").reset_index()
    figure, (axes,) = _new_figure(spec, ds)
    classes = [str(road_class) for road_class in ds.road_class.values]
    boxes = axes.boxplot(
        [frame.value[frame.road_class == road_class].dropna() for road_class in classes],
        positions=range(len(classes)),
        whis=(100 * BAND[0], 100 * BAND[1]),
        showfliers=False,
        widths=0.5,
        patch_artist=True,
        medianprops={"color": "k"},
    )
    for index, box in enumerate(boxes["boxes"]):
        box.set(facecolor=f"C{index}", alpha=0.35)
    import seaborn as sns  # here: its import (scipy.stats) is about 1 s of every figure job

    sns.stripplot(
        data=frame,
        x="road_class",
        y="value",
        hue="road_class",
        order=classes,
        hue_order=classes,
        ax=axes,
        size=3.5,
        jitter=0.15,
        legend=False,
    )
    axes.set_xticks(range(len(classes)), [CASE_LABELS["road_class"](road_class) for road_class in classes])
    axes.set_xlabel("Road class (ISO 8608)")
    axes.set_ylabel(quantity.axis_label(ds[spec.quantity]))
    axes.set_title(
        f"boxes: quartiles, whiskers: {_band_words()}, {ds.sizes['realisation']} realisations per class"
    )
    return figure


def _band_words() -> str:
    """:data:`BAND` in words, e.g. ``5-95 %``."""
    return f"{100 * BAND[0]:g}-{100 * BAND[1]:g} %"


def _at_reference(da: xr.DataArray, keep: tuple[str, ...]) -> tuple[xr.DataArray, list[str]]:
    """``da`` with every grid dimension not in ``keep`` held at :data:`SWEEP_REFERENCE` (nearest)."""
    held = []
    for dim in list(da.dims):
        if dim in keep:
            continue
        target = SWEEP_REFERENCE.get(dim)
        if target is None or da[dim].dtype.kind not in "fi":
            raise ValueError(f"sweep dimension {dim!r} has no reference value to hold it at")
        da = da.sel({dim: target}, method="nearest")
        scale = SWEEP_AXES[dim][1]
        held.append(f"{dim.replace('_', ' ')} = {float(da[dim]) * scale:.4g}")
    return da, held


def _draw_sweep(spec: FigureSpec, ds: xr.Dataset, dimension: str) -> Figure:
    """Dynamic amplification against one swept parameter, per road class: the median and the
    :data:`BAND` over the realisations, with the design-code values drawn for comparison."""
    quantity = QUANTITIES[spec.quantity]
    values, held = _at_reference(ds[spec.quantity], ("road_class", "realisation", dimension))
    label, scale = SWEEP_AXES[dimension]
    figure = _figure(figsize=(6.4, 4.4), layout="constrained")
    axes = figure.subplots()
    roads = ds.sizes.get("realisation", 1)
    figure.suptitle(f"{spec.heading}\n{', '.join(held) or 'all cases'}; {roads} roads a class")
    x = ds[dimension].values * scale
    for index, road_class in enumerate(values.road_class.values):
        per_class = values.sel(road_class=road_class).transpose("realisation", dimension).values
        band = np.nanquantile(per_class, [BAND[0], 0.5, BAND[1]], axis=0)
        name = "Smooth road" if road_class == "smooth" else CASE_LABELS["road_class"](road_class)
        axes.fill_between(x, band[0], band[2], color=f"C{index}", alpha=0.25, lw=0)
        axes.plot(x, band[1], "o-", color=f"C{index}", ms=3, label=f"{name}: median, {_band_words()}")
    for (code, value), style in zip(code_amplifications_of(ds).items(), ("--", ":"), strict=True):
        axes.axhline(value, color="k", ls=style, lw=1.0, label=code)
    axes.set_xlabel(label)
    axes.set_ylabel(quantity.axis_label(ds[spec.quantity]))
    axes.legend(fontsize="small", ncols=2)
    return figure


def _at_label(da: xr.DataArray, ds: xr.Dataset, label: str) -> xr.DataArray:
    """``da`` at the section or support named ``label`` (its ``section_label``/``support_label``)."""
    for dim in ("section", "support"):
        if dim in da.dims:
            names = [str(name) for name in ds[f"{dim}_label"].values]
            if label not in names:
                raise ValueError(f"{da.name}: no {dim} {label!r}; the dataset has {names}")
            return da.isel({dim: names.index(label)})
    raise ValueError(f"{da.name} is on neither sections nor supports")


def response_amplification(ds: xr.Dataset, variable: str, label: str, sign: float) -> xr.DataArray:
    """Dynamic amplification of one section or support response, one value per case.

    ``max(sign * response) / max(sign * static response)`` over each case's run, with the
    static response ``static_<variable>`` of the static axle loads at the same positions.
    """
    dynamic = _at_label(ds[variable], ds, label)
    static = _at_label(ds[f"static_{variable}"], ds, label)
    return (sign * dynamic).max("time") / (sign * static).max("time")


def _draw_section_histories(spec: FigureSpec, ds: xr.Dataset, labels: tuple[str, ...]) -> Figure:
    """One panel per section: the quantity against ``x / L`` for each acceleration, with the
    constant-speed case in black."""
    quantity = QUANTITIES[spec.quantity]
    figure, panels = _new_figure(spec, ds, columns=len(labels))
    x_max = float(np.nanmax(ds.x_over_L.values))
    for axes, label in zip(panels, labels, strict=True):
        for index, (value, case) in enumerate(_each_case(ds, "acceleration")):
            _plot_history(
                axes,
                case.x_over_L,
                _at_label(case[spec.quantity], case, label),
                quantity,
                case,
                color="k" if value == 0 else f"C{index}",
                label=CASE_LABELS["acceleration"](value),
            )
        _decorate(axes, "x / L [-] (L: deck length)", x_max, quantity.axis_label(ds[spec.quantity]))
        x = float(_at_label(ds.section_x, ds, label)) / deck_length(ds)
        axes.axvline(x, color="0.3", ls="--", lw=0.8)
        axes.set_title(f"at {label.replace('_', ' ')} (x / L = {x:.3f})")
        _legend(axes)
    return figure


def _draw_response_amplification(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """Dynamic amplification of each of :data:`CONTINUOUS_RESPONSES` against entry speed,
    with the design-code values (:mod:`vbi.codes`) for the deck's first bending frequency."""
    figure, (axes,) = _new_figure(spec, ds)
    speed = ds.entry_speed.values * 3.6
    for index, (name, (variable, label, sign)) in enumerate(CONTINUOUS_RESPONSES.items()):
        values = response_amplification(ds, variable, label, sign)
        axes.plot(speed, values.values, "o-", ms=3, color=f"C{index}", label=name)
        _mark_points(axes, speed, values.values, {flag: mask.values for flag, mask in flagged(ds).items()})
    for (code, value), style in zip(code_amplifications_of(ds).items(), ("--", ":"), strict=True):
        axes.axhline(value, color="k", ls=style, lw=1.0, label=code)
    axes.set_xlabel(SWEEP_AXES["entry_speed"][0])
    axes.set_ylabel("Dynamic amplification (dynamic / static peak) [-]")
    handles, _ = axes.get_legend_handles_labels()
    axes.legend(handles=handles + _flag_handles(*_flag_counts(ds)), fontsize="small")
    return figure


def _draw_damage(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """(a) The first three bending frequencies of each deck (the dataset's ``bending_frequency``),
    (b) the quantity against ``x / L`` for each stiffness loss and (c) its change from the
    healthy deck (loss 0)."""
    quantity = QUANTITIES[spec.quantity]
    figure, (bars, histories, change) = _new_figure(spec, ds, columns=3)
    losses = [float(value) for value in ds.stiffness_loss.values]
    if 0.0 not in losses:
        raise ValueError("the damage study needs the healthy deck (stiffness_loss 0)")
    frequencies = [ds.bending_frequency.sel(stiffness_loss=loss).values[:3] for loss in losses]
    healthy = frequencies[losses.index(0.0)]
    width = 0.8 / len(losses)
    for index, (loss, values) in enumerate(zip(losses, frequencies, strict=True)):
        positions = np.arange(3) + (index - (len(losses) - 1) / 2) * width
        bars.bar(positions, values, width, color=f"C{index}", label=f"loss {loss:g}")
        for x, value, reference in zip(positions, values, healthy, strict=True):
            if loss != 0.0:
                bars.annotate(f"{100 * (value / reference - 1):+.2f} %", (x, value), ha="center", va="bottom",
                              fontsize=7)  # fmt: skip
    bars.set_xticks(range(3), ["mode 1", "mode 2", "mode 3"])
    bars.set_ylabel("Vertical bending frequency [Hz]")
    bars.set_title("(a) Frequencies")
    bars.legend(loc="upper left")
    x_max = float(np.nanmax(ds.x_over_L.values))
    reference = ds[spec.quantity].sel(stiffness_loss=0.0)
    for index, (loss, case) in enumerate(_each_case(ds, "stiffness_loss")):
        _plot_history(histories, case.x_over_L, case[spec.quantity], quantity, case, color=f"C{index}",
                      label=f"loss {loss:g}")  # fmt: skip
        if loss != 0.0:
            _plot_history(change, case.x_over_L, case[spec.quantity] - reference, quantity, color=f"C{index}",
                          label=f"loss {loss:g} minus healthy")  # fmt: skip
    _decorate(histories, "x / L [-]", x_max, quantity.axis_label(ds[spec.quantity]))
    histories.set_title("(b) Histories")
    _legend(histories)
    _decorate(change, "x / L [-]", x_max, f"Change from the healthy deck [{quantity.display_units}]")
    change.set_title("(c) Damaged minus healthy")
    change.legend(loc="best")
    return figure


#: What :func:`_draw_contact_models` compares: peak variable -> (display scale, axis words).
CONTACT_PEAKS = {
    "max_abs_body_acceleration": (1.0, "Peak body acceleration [m/s²]"),
    "max_abs_midspan_displacement": (1e3, "Peak midspan displacement [mm]"),
    "min_contact_load_ratio": (1.0, "Least contact load / static load [-]"),
}


def _draw_contact_models(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """Each realisation's peaks with the linear tyre against the same with the unilateral one:
    points off the diagonal are the linear tyre's error once a wheel would hop."""
    figure, panels = _new_figure(spec, ds, columns=len(CONTACT_PEAKS))
    airborne = ds["max_airborne_time"].sel(contact_model="unilateral").values
    hopped = airborne > 0.0
    for axes, (name, (scale, words)) in zip(panels, CONTACT_PEAKS.items(), strict=True):
        linear = scale * ds[name].sel(contact_model="linear").values
        unilateral = scale * ds[name].sel(contact_model="unilateral").values
        axes.scatter(linear[~hopped], unilateral[~hopped], s=14, color="C0", label="no wheel hop")
        axes.scatter(linear[hopped], unilateral[hopped], s=14, color="C3", label="a wheel hopped")
        low = min(np.nanmin(linear), np.nanmin(unilateral))
        high = max(np.nanmax(linear), np.nanmax(unilateral))
        axes.plot([low, high], [low, high], color="0.4", lw=0.8, ls="--", label="equal")
        axes.set_xlabel(f"linear tyre: {words}")
        axes.set_ylabel(f"unilateral tyre: {words}")
        axes.legend(loc="best")
    panels[0].set_title(
        f"{int(hopped.sum())} of {hopped.size} roads hop a wheel; longest flight "
        f"{1e3 * float(np.max(airborne, initial=0.0)):.0f} ms"
    )
    return figure


def _label_index(ds: xr.Dataset, dimension: str, label: str) -> int:
    """Position of ``label`` in ``<dimension>_label`` of a study dataset."""
    names = [str(name) for name in ds[f"{dimension}_label"].values]
    if label not in names:
        raise ValueError(f"no {dimension} {label!r}; the dataset has {names}")
    return names.index(label)


def peak_response(
    ds: xr.Dataset,
    variable: str,
    label: str | None = None,
    sign: float | None = None,
    vehicle: str | None = None,
) -> xr.DataArray:
    """The peak of one response over each case's run, one value per case.

    ``max |value|`` (``sign`` None) or ``max(sign * value)`` over ``time`` (NaN outside a
    case's run is skipped), at the section or support ``label`` (``section_label`` /
    ``support_label``) and of the vehicle ``vehicle`` (``vehicle_label``) where the variable
    has those dimensions.
    """
    values = ds[variable]
    if label is not None:
        values = _at_label(values, ds, label)
    if vehicle is not None:
        values = values.isel(vehicle=_label_index(ds, "vehicle", vehicle))
    return (np.abs(values) if sign is None else sign * values).max("time")


def meeting_position(ds: xr.Dataset, first: str = "car", second: str = "truck") -> xr.DataArray:
    """Where the front axles of vehicles ``first`` and ``second`` pass each other [m], per case.

    From each case's ``x_front`` histories (on ``time`` and ``vehicle``; NaN outside its run):
    the first sample at which ``x_front`` of ``first`` minus that of ``second`` has another sign
    than at the run's start, and ``first``'s position there interpolated linearly in that gap
    from the sample before. Meeting (opposite directions) and overtaking (same direction)
    alike; NaN where the two never pass.
    """

    def one_case(position: np.ndarray, other: np.ndarray) -> float:
        running = np.isfinite(position) & np.isfinite(other)
        position, gap = position[running], position[running] - other[running]
        if gap.size == 0:
            return np.nan
        if gap[0] == 0.0:
            return float(position[0])
        passed = np.flatnonzero(np.sign(gap) != np.sign(gap[0]))
        if passed.size == 0:
            return np.nan
        step = passed[0]
        share = gap[step - 1] / (gap[step - 1] - gap[step])
        return float(position[step - 1] + share * (position[step] - position[step - 1]))

    fronts = [ds.x_front.isel(vehicle=_label_index(ds, "vehicle", label)) for label in (first, second)]
    position = xr.apply_ufunc(one_case, *fronts, input_core_dims=[["time"], ["time"]], vectorize=True)
    position.attrs = {
        "units": "m",
        "long_name": f"position along the deck where the front axles of {first} and {second} pass",
    }
    return position.drop_vars("vehicle_label", errors="ignore").rename("meeting_position")


#: The panels of the traffic figure: title, how the axis shows the peaks, and the responses
#: (legend words, variable, section label, sign as in :func:`peak_response`, vehicle label).
TRAFFIC_PANELS = (
    (
        "(a) The car",
        Quantity("m s-2", "m/s²", 1.0, "peak |vertical body acceleration| of the car"),
        (("car body", "body_acceleration", None, None, "car"),),
    ),
    (
        "(b) Deck deflection",
        Quantity("m", "mm", 1e3, "peak |vertical deflection|"),
        (
            ("midspan of span 1", "section_displacement", "span1_mid", None, None),
            ("midspan of span 2", "section_displacement", "span2_mid", None, None),
        ),
    ),
    (
        "(c) Bending moment",
        Quantity("N m", "kN m", 1e-3, "peak bending moment (sagging, hogging)"),
        (
            ("sagging at midspan of span 2", "bending_moment", "span2_mid", 1.0, None),
            ("hogging at support 2", "bending_moment", "support2", -1.0, None),
        ),
    ),
)


def traffic_series(ds: xr.Dataset, first: str = "car", second: str = "truck") -> str:
    """How the two vehicles of a traffic study pass: ``meeting`` (opposite directions) or
    ``overtaking`` (the same direction), from its cases."""
    directions = [
        tuple(vehicle_entry(case, label)["motion"]["direction"] for label in (first, second))
        for case in cases(ds)
    ]
    ahead, behind = _shared(directions, f"the directions of {first} and {second}")
    return "overtaking (same direction)" if ahead == behind else "meeting (opposite directions)"


def _draw_traffic(
    spec: FigureSpec, *datasets: xr.Dataset, first: str = "car", second: str = "truck"
) -> Figure:
    """The peaks of :data:`TRAFFIC_PANELS` against where the front axles of ``first`` and
    ``second`` pass (:func:`meeting_position`), one line style per study (meeting, overtaking)."""
    every = [case for ds in datasets for case in cases(ds)]
    length = _shared([deck_length(ds) for ds in datasets], "deck length")
    figure = _figure(figsize=(10.5, 4.8), layout="constrained")
    panels = figure.subplots(1, len(TRAFFIC_PANELS))
    summary = summary_of_cases(every, separator="\n")  # a line for the deck and one for each vehicle
    figure.suptitle(f"{spec.heading}\n{summary}")
    styles = (("-", "full"), ("--", "none"), (":", "full"))
    passing = []
    counts, total = {}, 0
    for ds, (style, fill) in zip(datasets, styles, strict=False):
        series = traffic_series(ds, first, second)
        passing.append(_line([], [], color="0.3", ls=style, marker="o", ms=3.5, fillstyle=fill, label=series))
        where = meeting_position(ds, first, second)
        order = np.argsort(where.values)
        flags = {flag: mask.values[order] for flag, mask in flagged(ds).items()}
        shown, ran = _flag_counts(ds)
        counts, total = {flag: counts.get(flag, 0) + shown[flag] for flag in shown}, total + ran
        for axes, (_, quantity, responses) in zip(panels, TRAFFIC_PANELS, strict=True):
            for index, (words, variable, label, sign, vehicle) in enumerate(responses):
                quantity.axis_label(ds[variable])  # checks the units
                peak = quantity.scale * peak_response(ds, variable, label, sign, vehicle).values
                axes.plot(where.values[order], peak[order], ls=style, marker="o", ms=3.5, fillstyle=fill,
                          color=f"C{index}", label=f"{words}, {series}")  # fmt: skip
                _mark_points(axes, where.values[order], peak[order], flags)
    for axes, (title, quantity, responses) in zip(panels, TRAFFIC_PANELS, strict=True):
        for x in datasets[0].support_x.values:
            axes.axvline(float(x), color="0.5", ls=":", lw=0.8, zorder=0)
        axes.set_xlim(0.0, length)
        axes.set_xlabel(f"where the front axles of {first} and {second} pass, x [m]")
        axes.set_ylabel(quantity.axis_label(datasets[0][responses[0][1]]))
        axes.set_title(title)
        if len(responses) > 1:
            handles = [
                _line([], [], color=f"C{index}", label=words) for index, (words, *_) in enumerate(responses)
            ]
            axes.legend(handles=handles, loc="best", fontsize="small")
    handles = passing + _flag_handles(counts, total)
    figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize="small",
                  title="dotted verticals: the supports")  # fmt: skip
    return figure


def middle_span_label(ds: xr.Dataset) -> str:
    """The section label of the midspan of the deck's middle span (``span1_mid`` on one span,
    ``span2_mid`` on three), from the dataset's ``section_label``."""
    spans = sum(re.fullmatch(r"span\d+_mid", str(label)) is not None for label in ds.section_label.values)
    return f"span{spans // 2 + 1}_mid"


def _draw_code_vehicles(spec: FigureSpec, *datasets: xr.Dataset) -> Figure:
    """One panel per deck: the dynamic amplification of the deflection at the midspan of the
    middle span against speed, one line per vehicle, with the design-code values for the deck's
    first bending frequency (:func:`code_amplifications_of`)."""
    figure = _figure(figsize=(10.5, 5.0), layout="constrained")
    panels = figure.subplots(1, len(datasets), sharey=True, squeeze=False)[0]
    figure.suptitle(f"{spec.heading}\n{summary_of_cases([case for ds in datasets for case in cases(ds)])}")
    vehicles = {}
    counts, total = {}, 0
    for axes, ds in zip(panels, datasets, strict=True):
        label = middle_span_label(ds)
        speed = ds.entry_speed.values * 3.6
        amplification = response_amplification(ds, "section_displacement", label, -1.0)
        for preset in ds.preset.values:
            name = CASE_LABELS["preset"](preset)
            colour = f"C{list(vehicles).index(name) if name in vehicles else len(vehicles)}"
            (vehicles[name],) = axes.plot(speed, amplification.sel(preset=preset).values, "o-", ms=3,
                                          color=colour, label=name)  # fmt: skip
            case_flags = {flag: flags.sel(preset=preset).values for flag, flags in flagged(ds).items()}
            _mark_points(axes, speed, amplification.sel(preset=preset).values, case_flags)
        shown, ran = _flag_counts(ds)
        counts, total = {flag: counts.get(flag, 0) + shown[flag] for flag in shown}, total + ran
        codes = [
            axes.axhline(value, color="k", ls=style, lw=1.0, label=code)
            for (code, value), style in zip(code_amplifications_of(ds).items(), ("--", ":"), strict=True)
        ]
        frequency = float(np.nanmedian(ds.first_bending_frequency.values))
        deck = summary_of_cases(cases(ds), vehicles=False)
        where = label.removesuffix("_mid").replace("span", "midspan of span ")
        axes.set_title(f"{deck}\ndeflection at {where}; first bending frequency f1 = {frequency:.2f} Hz")
        axes.set_xlabel("Speed (constant) [km/h]")
        axes.legend(handles=codes, loc="center left", fontsize="small")
    panels[0].set_ylabel("Dynamic amplification (dynamic / static peak) [-]")
    handles = list(vehicles.values()) + _flag_handles(counts, total)
    figure.legend(handles=handles, loc="outside lower center", ncols=2, fontsize="small")
    return figure


def amplitude_spectrum(
    values: np.ndarray, time_step: float, padding: int = 16
) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a record sampled every ``time_step`` [s].

    ``2 |FFT| / n`` of the record less its mean (a harmonic of amplitude ``a`` that fits the
    record gives ``a``), zero-padded to ``padding`` times its length: that interpolates the
    spectrum between its bins, it does not resolve it finer than ``1 / (n time_step)``.

    Returns
    -------
    frequency : ndarray
        [Hz].
    amplitude : ndarray
        In the record's units.
    """
    values = np.asarray(values, dtype=float) - np.mean(values)
    length = padding * values.size
    return np.fft.rfftfreq(length, time_step), 2.0 * np.abs(np.fft.rfft(values, length)) / values.size


def spectral_peak(frequency: np.ndarray, amplitude: np.ndarray, near: float, width: float = 0.25) -> float:
    """The frequency of the largest amplitude within ``near (1 +- width)`` [Hz]."""
    band = (frequency >= near * (1.0 - width)) & (frequency <= near * (1.0 + width))
    return float(frequency[band][np.argmax(amplitude[band])])


def vehicle_frequencies(case: xr.Dataset) -> np.ndarray:
    """Undamped natural frequencies of the one vehicle of a case of a study dataset on a rigid
    road (its ``vehicle_frequency``, kept from :mod:`vbi.vehicle` by the aggregation) [Hz],
    ascending."""
    values = np.asarray(case.vehicle_frequency.values, dtype=float)
    return values[np.isfinite(values)]


#: The signals whose spectra the drive-by frequency figure and table compare: name -> legend words.
DRIVE_BY_SIGNALS = {
    "body_acceleration": "body acceleration",
    "contact_point_response": "contact-point response (back-calculated)",
}


def crossing_spectra(ds: xr.Dataset, entry_speed: float) -> dict:
    """The spectra of :data:`DRIVE_BY_SIGNALS` of one case of a drive-by frequency study while
    its (first) contact is on the deck, with what marks them.

    Returns
    -------
    dict
        ``spectra`` (signal -> (frequency [Hz], amplitude [m s-2])), ``f1`` (the deck's first
        bending frequency, the dataset's ``first_bending_frequency``) [Hz], ``shift`` (``v /
        2L``) [Hz], ``vehicle`` (the vehicle's frequencies, :func:`vehicle_frequencies`) [Hz] and
        ``duration`` (of the record on the deck) [s].
    """
    case_ds = ds.sel(entry_speed=entry_speed)
    (case,) = [case for case in cases(ds) if vehicle_entry(case)["motion"]["speed"] == entry_speed]
    on = case_ds.on_deck.isel(contact=0).values == 1.0
    time_step = case["solver"]["time_step"]
    spectra = {
        name: amplitude_spectrum(case_ds[name].values.reshape(case_ds.time.size, -1)[on, 0], time_step)
        for name in DRIVE_BY_SIGNALS
    }
    return {
        "spectra": spectra,
        "f1": float(case_ds.first_bending_frequency),
        "shift": entry_speed / (2.0 * float(case_ds.deck_length)),
        "vehicle": vehicle_frequencies(case_ds),
        "duration": int(on.sum()) * time_step,
    }


def identified_frequency(ds: xr.Dataset) -> pd.DataFrame:
    """The deck's first frequency read from the vehicle against its finite-element value.

    One row per entry speed of a drive-by frequency study: the record's length on the deck,
    the finite-element ``f1`` and, for each of :data:`DRIVE_BY_SIGNALS`, the spectral peak
    within ``f1`` +- 25 % (:func:`spectral_peak` of :func:`crossing_spectra`) and its
    difference from ``f1``.
    """
    rows = []
    for speed in ds.entry_speed.values:
        marks = crossing_spectra(ds, float(speed))
        row = {
            "entry_speed_m_s": float(speed),
            "record_s": marks["duration"],
            "fe_first_frequency_hz": marks["f1"],
        }
        for name, (frequency, amplitude) in marks["spectra"].items():
            peak = spectral_peak(frequency, amplitude, marks["f1"])
            row[f"{name}_peak_hz"] = peak
            row[f"{name}_difference_percent"] = 100.0 * (peak / marks["f1"] - 1.0)
        rows.append(row)
    return pd.DataFrame(rows)


def _draw_drive_by_spectra(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """One panel per entry speed: the amplitude spectra of :data:`DRIVE_BY_SIGNALS` during the
    crossing, with the deck's ``f1``, ``f1 +- v / 2L`` and the vehicle's frequencies marked."""
    speeds = [float(speed) for speed in ds.entry_speed.values]
    figure, panels = _new_figure(spec, ds, columns=len(speeds))
    for axes, speed in zip(panels, speeds, strict=True):
        marks = crossing_spectra(ds, speed)
        top = 1.6 * max(2.0 * marks["f1"], *marks["vehicle"])
        for index, (name, (frequency, amplitude)) in enumerate(marks["spectra"].items()):
            shown = (frequency > 0.0) & (frequency <= top)
            axes.semilogy(frequency[shown], amplitude[shown], color=f"C{index}", label=DRIVE_BY_SIGNALS[name])
        axes.axvline(marks["f1"], color="k", lw=1.0, label="bridge f1 (finite elements)")
        for sign in (-1.0, 1.0):
            axes.axvline(marks["f1"] + sign * marks["shift"], color="k", ls="--", lw=0.8,
                         label="f1 ± v / 2L" if sign > 0 else None)  # fmt: skip
        for number, frequency in enumerate(marks["vehicle"]):
            axes.axvline(frequency, color="C3", ls=":", lw=1.2, label="vehicle" if number == 0 else None)
        axes.set_xlim(0.0, top)
        axes.set_xlabel("Frequency [Hz]")
        axes.set_title(
            f"{_speed_label(speed)}, {marks['duration']:.1f} s on the deck\nf1 = {marks['f1']:.3f} Hz, "
            f"v / 2L = {marks['shift']:.2f} Hz, vehicle {', '.join(f'{f:.2f}' for f in marks['vehicle'])} Hz",
            fontsize="small",
        )
    panels[0].set_ylabel("Amplitude while on the deck [m/s²]")
    handles, labels = panels[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize="small")
    return figure


def damage_indicator(ds: xr.Dataset, variable: str) -> xr.DataArray:
    """A simple damage indicator of each pass of a drive-by dataset [``variable``'s units].

    The RMS over the deck's positions of the pass's ``variable`` less the mean of the healthy
    passes (``damage_severity`` 0) at each position; a healthy pass is compared with the mean
    of the other healthy passes, so that its own noise and road do not lower its value.
    """
    values = ds[variable].transpose("pass", "position").values.astype(float)
    healthy = ds.damage_severity.values == 0.0
    if healthy.sum() < 2:
        raise ValueError("the damage indicator needs at least two healthy passes (damage_severity 0)")
    total = values[healthy].sum(axis=0)
    reference = np.where(healthy[:, None], (total - values) / (healthy.sum() - 1), total / healthy.sum())
    indicator = np.sqrt(np.mean((values - reference) ** 2, axis=1))
    attrs = {"units": ds[variable].attrs["units"],
             "long_name": f"RMS over the deck of {variable} less the healthy passes' mean"}  # fmt: skip
    return xr.DataArray(indicator, coords={"pass": ds["pass"]}, dims="pass", attrs=attrs)


def _by_damage_state(ds: xr.Dataset, values: np.ndarray) -> dict[float, tuple[np.ndarray, list[np.ndarray]]]:
    """Damage location -> (its severities with the healthy 0 first, the ``values`` of the
    passes of each: the healthy passes, then those of each severity at that location)."""
    severity, location = ds.damage_severity.values, ds.damage_location.values
    healthy = values[severity == 0.0]
    out = {}
    for where in np.unique(location[np.isfinite(location)]):
        levels = sorted(set(severity[location == where]))
        groups = [healthy, *(values[(location == where) & (severity == level)] for level in levels)]
        out[float(where)] = (np.array([0.0, *levels]), groups)
    return out


def _draw_drive_by_damage(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """(a) :func:`damage_indicator` of ``spec.quantity`` against severity per damage location
    (mean and :data:`BAND` of the passes), (b) the deck's first bending frequency's change from the
    healthy deck, what a frequency-based indicator has to resolve, against what one pass can."""
    figure = _figure(figsize=(10.5, 4.8), layout="constrained")
    indicator_axes, frequency_axes = figure.subplots(1, 2)
    speeds, roads = ds.entry_speed.values, sorted(set(map(str, ds.road_class.values)))
    figure.suptitle(
        f"{spec.heading}\n{ds.sizes['pass']} passes at {speeds.min():.1f}-{speeds.max():.1f} m/s on class "
        f"{', '.join(roads)} roads, each with its own road and noise"
    )
    quantity = QUANTITIES[spec.quantity]
    indicator = _by_damage_state(ds, quantity.scale * damage_indicator(ds, spec.quantity).values)
    frequency = ds.first_bending_frequency.values
    healthy = float(np.mean(frequency[ds.damage_severity.values == 0.0]))
    change = _by_damage_state(ds, 100.0 * (frequency / healthy - 1.0))
    styles = ("o-", "s--", "^:", "D-.")
    for index, where in enumerate(indicator):
        levels, groups = indicator[where]
        x = 100.0 * levels + (index - (len(indicator) - 1) / 2) * 0.6  # side by side
        mean = np.array([np.mean(group) for group in groups])
        band = np.array([np.quantile(group, BAND) for group in groups]).T
        length = float(np.mean(ds.damage_length.values[ds.damage_location.values == where]))
        style = {"color": f"C{index}", "ms": 4, "label": f"{length:g} m zone centred at {where:g} L"}
        indicator_axes.errorbar(x, mean, yerr=np.abs(band - mean), fmt=styles[index % 4], capsize=3, **style)
        frequency_axes.plot(100.0 * levels, [np.mean(group) for group in change[where][1]], styles[index % 4],
                            **style)  # fmt: skip
    quantity.axis_label(ds[spec.quantity])  # checks the units
    indicator_axes.set_ylabel(f"RMS of the difference from the healthy mean [{quantity.display_units}]")
    indicator_axes.set_title(f"(a) {ds[spec.quantity].attrs['long_name']}:\nmean and {_band_words()} of the "
                             "passes", fontsize="small")  # fmt: skip
    duration = float(np.nanmax(ds.sample_time.max("position") - ds.sample_time.min("position")))
    frequency_axes.set_ylabel("Change of the deck's first bending frequency [%]")
    resolution = 1.0 / duration
    frequency_axes.set_title(
        f"(b) the deck's f1 = {healthy:.2f} Hz (finite elements); the longest pass ({duration:.1f} s "
        f"on the\ndeck) resolves {resolution:.2f} Hz = {100 * resolution / healthy:.0f} % of f1",
        fontsize="small",
    )
    for axes in (indicator_axes, frequency_axes):
        axes.set_xlabel("Stiffness loss of the zone [%] (0: the healthy deck)")
    handles, labels = frequency_axes.get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize="small")
    return figure


#: The peak responses the generic peak figures show, a panel each (those the study has values of).
GENERIC_PEAKS = (
    "max_abs_midspan_displacement", "dynamic_amplification", "max_abs_midspan_acceleration",
    "max_abs_body_acceleration", "max_hinge_reaction", "min_contact_load_ratio",
)  # fmt: skip

#: The histories the generic history figure shows, a panel each (those the study has values of).
GENERIC_HISTORIES = ("midspan_displacement", "body_acceleration", "hinge_horizontal_reaction")

#: The generic history figure's cases: at most this many, spread evenly over the cases that ran.
HISTORY_CASES = 4

#: A generic peak figure draws a line per combination of the other dimensions up to this many;
#: beyond, their median and :data:`BAND`.
PEAK_LINES = 6


def _value_words(dimension: str, value) -> str:
    """Legend words of one value of a varied parameter (:data:`CASE_LABELS`, else ``name value``)."""
    describe = CASE_LABELS.get(dimension)
    return describe(value) if describe else f"{dimension.replace('_', ' ')} {value}"


def _axis(ds: xr.Dataset, dimension: str) -> tuple[np.ndarray, str, list[float], list[str]]:
    """Where each value of ``ds[dimension]`` sits on an axis, the axis label, and the ticks of a
    parameter without order (text, flags: one tick per distinct value, in order of appearance)."""
    values = np.asarray(ds[dimension].values)
    units = ds[dimension].attrs.get("units", "1")
    default = dimension.replace("_", " ") + (f" [{units}]" if units != "1" else "")
    label, scale = SWEEP_AXES.get(dimension, (default, 1.0))
    if values.dtype.kind in "fiu":
        return values.astype(float) * scale, label, [], []
    distinct = list(dict.fromkeys(values.ravel().tolist()))
    positions = np.array([distinct.index(value) for value in values.ravel().tolist()], dtype=float)
    return (
        positions.reshape(values.shape),
        label,
        list(range(len(distinct))),
        [_value_words(dimension, value) for value in distinct],
    )


def _draw_peaks(spec: FigureSpec, ds: xr.Dataset, dimension: str) -> Figure:
    """Generic: each of :data:`GENERIC_PEAKS` the study has against one varied parameter, a
    line per combination of the other dimensions (beyond :data:`PEAK_LINES`, their median and
    :data:`BAND`); a sampled study's passes as points against a value along ``pass``. Open
    markers circle the flagged cases' points."""
    names = [name for name in GENERIC_PEAKS if name in ds and np.isfinite(ds[name].values).any()]
    columns = min(3, len(names))
    rows = -(-len(names) // columns)
    figure = _figure(figsize=(10.5, 1.8 + 2.6 * rows), layout="constrained")
    panels = list(figure.subplots(rows, columns, squeeze=False).ravel())
    figure.suptitle(f"{spec.heading}\n{case_summary(ds)}")
    x, label, ticks, tick_labels = _axis(ds, dimension)
    grid = _varied(ds)
    others = [dim for dim in grid if dim != dimension]
    combinations = list(itertools.product(*(range(ds.sizes[dim]) for dim in others)))
    flags = flagged(ds)
    for axes, name in zip(panels, names, strict=False):
        quantity = QUANTITIES[name]
        values = quantity.scale * ds[name]
        if dimension not in grid:  # a value along pass of a sampled study
            axes.plot(x, values.values, "o", ms=3, color="C0", label="a pass")
            _mark_points(axes, x, values.values, {flag: mask.values for flag, mask in flags.items()})
        elif len(combinations) <= PEAK_LINES:
            for index, combination in enumerate(combinations):
                at = dict(zip(others, combination, strict=True))
                line = values.isel(at).values
                words = ", ".join(_value_words(dim, ds[dim].values[i]) for dim, i in at.items())
                axes.plot(x, line, "o-", ms=3, color=f"C{index}", label=words or "every case")
                _mark_points(axes, x, line, {flag: mask.isel(at).values for flag, mask in flags.items()})
        else:
            stacked = values.transpose(dimension, *others).values.reshape(x.size, -1)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a value no case of ran
                band = np.nanquantile(stacked, [BAND[0], 0.5, BAND[1]], axis=1)
            axes.fill_between(x, band[0], band[2], color="C0", alpha=0.25, lw=0,
                              label=f"{_band_words()} over the other parameters")  # fmt: skip
            axes.plot(x, band[1], "o-", ms=3, color="C0", label="median")
            every_x = np.repeat(x[:, None], stacked.shape[1], axis=1)
            for flag, mask in flags.items():
                chosen = mask.transpose(dimension, *others).values.reshape(x.size, -1)
                _mark_points(
                    axes, every_x[chosen], stacked[chosen], {flag: np.ones(chosen.sum(), dtype=bool)}
                )
        axes.set_xlabel(label)
        axes.set_title(quantity.axis_label(ds[name]), fontsize="small")
        if ticks:
            axes.set_xticks(ticks, tick_labels, rotation=20 if len(ticks) > 3 else 0, fontsize="small")
    for axes in panels[len(names) :]:
        axes.set_visible(False)
    handles, _ = panels[0].get_legend_handles_labels()
    handles += _flag_handles(*_flag_counts(ds))
    figure.legend(handles=handles, loc="outside lower center", ncols=min(4, len(handles)), fontsize="small")
    return figure


def _draw_histories(spec: FigureSpec, ds: xr.Dataset) -> Figure:
    """Generic: the histories of :data:`GENERIC_HISTORIES` the study has, of at most
    :data:`HISTORY_CASES` of its cases spread evenly over those that ran (grid order), against
    ``x / L`` (against time with several vehicles; body responses of the first vehicle), the
    start of each flag marked."""
    grid = _varied(ds)
    ran = np.argwhere(np.isfinite(ds["max_abs_midspan_displacement"].values))
    picks = ran[np.unique(np.linspace(0, len(ran) - 1, min(HISTORY_CASES, len(ran))).round().astype(int))]
    names = [name for name in GENERIC_HISTORIES if name in ds and np.isfinite(ds[name].values).any()]
    figure = _figure(figsize=(8.0, 2.0 + 2.2 * len(names)), layout="constrained")
    panels = list(figure.subplots(len(names), 1, sharex=True, squeeze=False).ravel())
    figure.suptitle(f"{spec.heading}\n{case_summary(ds)}")
    x_label = "x / L [-]"
    for index, at in enumerate(picks):
        case = ds.isel(dict(zip(grid, at, strict=True)))
        position = case.x_over_L
        if position.dims != ("time",):  # several vehicles
            position, x_label = case.time, "time since the front axle reached the deck [s]"
        words = ", ".join(_value_words(dim, ds[dim].values[i]) for dim, i in zip(grid, at, strict=True))
        for axes, name in zip(panels, names, strict=True):
            variable = case[name].isel(vehicle=0) if "vehicle" in case[name].dims else case[name]
            _plot_history(axes, position, variable, QUANTITIES[name], case, color=f"C{index}",
                          label=words or "the case")  # fmt: skip
    for axes, name in zip(panels, names, strict=True):
        axes.axhline(0.0, color="0.4", lw=0.6, zorder=0)
        whose = f", {ds.vehicle_label.values[0]}" if "vehicle" in ds[name].dims else ""
        axes.set_title(f"{QUANTITIES[name].axis_label(ds[name])}{whose}", fontsize="small")
    panels[-1].set_xlabel(x_label)
    handles = _legend_handles(panels[0])  # the flags marked on the first panel
    figure.legend(handles=handles, loc="outside lower center", ncols=1, fontsize="small")
    return figure


def figure_spec(name: str) -> FigureSpec:
    """The figure ``name``: an entry of :data:`FIGURES`, or a generic figure that any study can
    list: ``histories`` (:func:`_draw_histories`) or ``peaks_<dimension>`` (:func:`_draw_peaks`
    along one of its dimensions, or of a sampled study's values along ``pass``).

    Raises
    ------
    KeyError
        For any other name.
    """
    if name in FIGURES:
        return FIGURES[name]
    if name == "histories":
        return FigureSpec(None, "histories of a few cases", "midspan_displacement", _draw_histories,
                          needs=Needs(others=None), caption="generic_histories")  # fmt: skip
    dimension = name.removeprefix("peaks_")
    if name.startswith("peaks_") and dimension:
        return FigureSpec(
            None,
            f"peak responses against {dimension.replace('_', ' ')}",
            "max_abs_midspan_displacement",
            partial(_draw_peaks, dimension=dimension),
            needs=Needs((dimension,), None, histories=False),
            caption="generic_peaks",
        )
    raise KeyError(f"unknown figure {name!r}; known: {', '.join(FIGURES)}, histories and peaks_<dimension>")


_BY_SPEED = partial(_draw_comparison, dimension="entry_speed", x_max=1.5)
_BY_PITCH_COUPLING = partial(_draw_comparison, dimension="pitch_coupling", x_max=2.0)
_BY_ROAD_CLASS = partial(_draw_comparison, dimension="road_class", x_max=1.5)
_BY_DAMPING = partial(_draw_comparison, dimension="damping_ratio", x_max=1.5)

#: The paper's figures: number, study, quantity, drawing, title, the dimensions it draws along.
_PAPER_FIGURES = (
    (3, "yang_wu_constant", "midspan_displacement", _draw_yang_wu_constant, "midspan displacement", ()),
    (4, "yang_wu_constant", "body_acceleration", _draw_yang_wu_constant, "body acceleration", ()),
    *(
        (
            number,
            "yang_wu_braking",
            quantity,
            _BY_PITCH_COUPLING,
            f"{words} while braking",
            ("pitch_coupling",),
        )
        for number, quantity, words in (
            (5, "midspan_displacement", "midspan displacement"),
            (6, "body_acceleration", "body acceleration"),
            (7, "hinge_horizontal_reaction", "hinge reaction"),
        )
    ),
    (8, "speed", "midspan_displacement", _BY_SPEED, "midspan displacement by speed", ("entry_speed",)),
    (9, "speed", "body_acceleration", _BY_SPEED, "body acceleration by speed", ("entry_speed",)),
    *(
        (
            number,
            "acceleration",
            quantity,
            _draw_acceleration_braking,
            f"{words}, varied speed",
            ("acceleration",),
        )
        for number, quantity, words in (
            (10, "midspan_displacement", "midspan displacement"),
            (11, "midspan_acceleration", "midspan acceleration"),
            (12, "body_acceleration", "body acceleration"),
            (13, "hinge_horizontal_reaction", "hinge reaction"),
        )
    ),
    *(
        (number, study, quantity, draw, f"{words} by {by}", (dimension,))
        for study, draw, by, dimension, first in (
            ("roughness", _BY_ROAD_CLASS, "road class", "road_class", 14),
            ("damping", _BY_DAMPING, "bridge damping", "damping_ratio", 17),
        )
        for number, quantity, words in (
            (first, "midspan_displacement", "midspan displacement"),
            (first + 1, "body_acceleration", "body acceleration"),
            (first + 2, "hinge_horizontal_reaction", "hinge reaction"),
        )
    ),
)

#: Every figure by name: "fig03" ... "fig19" (the paper's numbering); beyond the paper, the
#: road spread over many realisations per class, the contact models, the continuous deck and
#: local damage (README, Continuous decks), traffic, the code vehicles, drive-by and the
#: sweeps. :func:`figure_spec` adds the generic figures.
FIGURES: dict[str, FigureSpec] = {
    **{
        f"fig{number:02d}": FigureSpec(study, title, quantity, draw, needs=Needs(dims), number=number)
        for number, study, quantity, draw, title, dims in sorted(_PAPER_FIGURES, key=lambda row: row[0])
    },
    "spread_midspan": FigureSpec(
        "roughness_spread",
        "Midspan displacement over road realisations",
        "midspan_displacement",
        _draw_spread_history,
        needs=Needs(("road_class", "realisation")),
    ),
    "spread_body": FigureSpec(
        "roughness_spread",
        "Body acceleration over road realisations",
        "body_acceleration",
        _draw_spread_history,
        needs=Needs(("road_class", "realisation")),
    ),
    "spread_amplification": FigureSpec(
        "roughness_spread",
        "Dynamic amplification by road class",
        "dynamic_amplification",
        _draw_spread_distribution,
        needs=Needs(("road_class", "realisation"), histories=False),
    ),
    "contact_models": FigureSpec(
        "contact_models",
        "Linear against unilateral tyre over class-C road realisations",
        "max_abs_body_acceleration",
        _draw_contact_models,
        needs=Needs(("contact_model",), ("realisation",), histories=False),
    ),
    "continuous_moment": FigureSpec(
        "continuous_acceleration",
        "Continuous deck: bending moment with varied speed",
        "bending_moment",
        partial(_draw_section_histories, labels=("span2_mid", "support2")),
        needs=Needs(("acceleration",), sections=("span2_mid", "support2")),
    ),
    "continuous_amplification": FigureSpec(
        "continuous_speed",
        "Continuous deck: dynamic amplification by response",
        "bending_moment",
        _draw_response_amplification,
        needs=Needs(("entry_speed",), sections=("span2_mid", "support2")),
    ),
    "damage": FigureSpec(
        "damage",
        "Local damage: frequencies and midspan deflection",
        "midspan_displacement",
        _draw_damage,
        needs=Needs(("stiffness_loss",)),
    ),
    "traffic": FigureSpec(
        "traffic",
        "Traffic: the section-4 car and a 5-axle truck passing on the continuous deck",
        "body_acceleration",
        _draw_traffic,
        also=("traffic_following",),
        needs=Needs(
            ("start_position",), sections=("span1_mid", "span2_mid", "support2"), vehicles=("car", "truck")
        ),
    ),
    "code_vehicles": FigureSpec(
        "code_vehicles",
        "Code vehicles: dynamic amplification against speed",
        "dynamic_amplification",
        _draw_code_vehicles,
        also=("code_vehicles_continuous",),
        needs=Needs(("preset", "entry_speed")),
    ),
    "drive_by_spectra": FigureSpec(
        "drive_by_frequency",
        "Drive-by: the bridge frequency in the spectra of a passing vehicle (Yang, Lin & Yau 2004)",
        "body_acceleration",
        _draw_drive_by_spectra,
        needs=Needs(("entry_speed",)),
    ),
    "drive_by_damage": FigureSpec(
        "drive_by_damage",
        "Drive-by damage dataset: a simple indicator against the damage",
        "measured_contact_point_response",
        _draw_drive_by_damage,
        needs=Needs(("pass",), histories=False),
    ),
    **{
        f"sweep_{name}": FigureSpec(
            "sweep",
            f"Dynamic amplification against {words}",
            "dynamic_amplification",
            partial(_draw_sweep, dimension=dimension),
            needs=Needs(("road_class", "realisation", dimension), tuple(SWEEP_REFERENCE), histories=False),
        )
        for name, dimension, words in (
            ("speed", "entry_speed", "entry speed"),
            ("acceleration", "acceleration", "acceleration"),
            ("damping", "damping_ratio", "bridge damping"),
        )
    },
}


#: Tables drawn from one study dataset: name -> builder. The workflow builds ``flags`` (how many
#: cases each physics flag marks) of every study, the others where a study lists them
#: (config ``tables``).
TABLES: dict[str, Callable[[xr.Dataset], pd.DataFrame]] = {
    "flags": flag_counts,
    "code_comparison": code_comparison,
    "identified_frequency": identified_frequency,
}


def _save(figure: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``figure`` to ``path`` atomically (:func:`vbi.io.atomic_path`)."""
    target = Path(path)
    with atomic_path(target) as tmp_name:
        figure.savefig(tmp_name, format=FORMATS[target.suffix.lower()], dpi=DPI)
    return target


def render(
    name: str,
    datasets: Mapping[str, xr.Dataset],
    outputs: Sequence[str | os.PathLike[str]],
    study: str | None = None,
) -> list[Path]:
    """Draw figure ``name`` from a study dataset and write it to every path of ``outputs``.

    Parameters
    ----------
    name : str
        A figure (:func:`figure_spec`: a key of :data:`FIGURES`, ``histories`` or
        ``peaks_<dimension>``).
    datasets : mapping
        Study name -> study dataset; must hold ``study`` and the figure's ``also`` studies.
    outputs : sequence of path
        Files to write; the format follows the suffix (``.png`` at :data:`DPI`, ``.pdf``).
        Each is written atomically.
    study : str, optional
        The study it is drawn from (:meth:`FigureSpec.drawn_from`); by default its own, which
        a generic figure has not.

    Returns
    -------
    list of pathlib.Path
        The paths written.
    """
    spec = figure_spec(name)
    study = study or spec.study
    if study is None:
        raise ValueError(f"figure {name!r} is drawn from any study: name the study")
    spec = spec.drawn_from(study)
    missing = [other for other in spec.studies if other not in datasets]
    if missing:
        raise KeyError(
            f"figure {name!r} needs the {' and '.join(map(repr, missing))} study "
            f"dataset{'s' if len(missing) > 1 else ''}; got {sorted(datasets)}"
        )
    for path in outputs:
        if Path(path).suffix.lower() not in FORMATS:
            raise ValueError(f"{path}: unsupported figure format, expected one of {', '.join(FORMATS)}")
    import matplotlib

    with matplotlib.rc_context(STYLE):
        figure = spec.draw(spec, *(datasets[other] for other in spec.studies))
        return [_save(figure, path) for path in outputs]
