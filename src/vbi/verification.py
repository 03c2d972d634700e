"""What the studies are checked against, and the tables that say how they fare.

- :data:`PUBLISHED`: the values the paper and its sources publish, and
  :func:`verification_table`, the studies against them (``results/verification.csv``);
- :func:`code_comparison`: where a sweep's dynamic amplification exceeds the design codes'
  allowances (:mod:`vbi.codes`);
- :data:`FLAGS`, :func:`flagged_cases` and :func:`flag_counts`: the cases a run flagged
  (a tyre out of touch, a wheel at its friction limit), from the studies' peak tables and
  datasets;
- :func:`html_table`: any of these tables as an HTML page, which the Snakemake report shows
  in place (a CSV it only offers for download).

Everything here reads the study datasets (``vbi.study``: varied parameters as dimensions,
the per-case ``deck_length``, friction limits and histories) and peak tables; nothing is
re-derived from the cases, nothing printed. Values are SI in the datasets; the verification
table shows them in the units of its ``unit`` column (:data:`TABLE_UNITS`).

The published values are Yu et al. (2018) and Yang & Wu (2001), cited in docs/references.md.
"""

from __future__ import annotations

import html
import json
import os
from collections.abc import Mapping

import numpy as np
import pandas as pd
import xarray as xr

from vbi.codes import code_amplifications
from vbi.study import cases_of_tables
from vbi.traffic import entries

#: Published values the figures mark and :func:`verification_table` compares with, in SI
#: units: name -> (value, source).
PUBLISHED: dict[str, tuple[float, str]] = {
    "yang_wu_peak_midspan_displacement": (7.88e-3, "Yang & Wu (2001), paper Fig. 3 [m]"),
    "yang_wu_peak_position": (0.91, "Yang & Wu (2001), paper Fig. 3: V t / L of the peak [1]"),
    "yang_wu_body_acceleration_amplitude": (0.65, "Yang & Wu (2001), paper Fig. 4 [m s-2]"),
    "section4_midspan_deflection": (2.2e-3, "paper section 4.1, Fig. 8: about 2.2 mm [m]"),
    "section4_hinge_reaction_at_3": (20e3, "paper section 4.2, Fig. 13(a): about 20 kN at +3 m/s^2 [N]"),
    "friction_limit_acceleration": (2.8, "paper section 4: 2.8 m/s^2 at 60 km/h [m s-2]"),
    "friction_limit_braking": (8.0, "paper section 4: 8.0 m/s^2 at 60 km/h [m s-2]"),
}

#: Studies :func:`verification_table` reads.
VERIFICATION_STUDIES = ("yang_wu_constant", "speed", "acceleration")

#: Factor from SI to each unit of :func:`verification_table`.
TABLE_UNITS = {"mm": 1e3, "-": 1.0, "m/s²": 1.0, "kN": 1e-3}

#: The entry speed of the paper's section-4 cases, at which it gives the friction limits [m s-1].
SECTION4_ENTRY_SPEED = 60.0 / 3.6


def cases(ds: xr.Dataset) -> list[dict]:
    """The full validated cases of a study dataset (its ``cases`` attribute), in grid order."""
    return json.loads(ds.attrs["cases"])


def time_over_span(ds: xr.Dataset) -> xr.DataArray:
    """``V t / L`` of a single constant-speed case: its entry speed (from its case) times
    ``time`` over the dataset's ``deck_length`` [1]."""
    (case,) = cases(ds)
    (entry,) = entries(case)
    return ds.time * entry["motion"]["speed"] / float(ds.deck_length)


def _row(check: str, reference_key: str, value: float, unit: str) -> dict:
    """A row of the verification table from an SI ``value`` and a :data:`PUBLISHED` key."""
    scale = TABLE_UNITS[unit]
    reference = scale * PUBLISHED[reference_key][0]
    return {
        "check": check,
        "reference": reference,
        "value": scale * value,
        "difference": scale * value - reference,
        "unit": unit,
    }


def verification_table(datasets: Mapping[str, xr.Dataset]) -> pd.DataFrame:
    """The studies against the values the paper publishes (:data:`PUBLISHED`).

    Rows: Yang & Wu's midspan peak and its position ``V t / L`` (Fig. 3) and the body
    acceleration amplitude (Fig. 4); the section-4 peak midspan deflection at each
    constant speed (Fig. 8); at +3 m/s^2 the peak hinge reaction and its mean while every
    contact is on the deck (``on_deck``: from P1, the rear axle entering, to P2, the front
    axle leaving; Fig. 13); the friction limits of the section-4 vehicle entering at
    60 km/h, as its run recorded them (``friction_limit_acceleration`` and
    ``friction_limit_braking``, eqs. 25 and 21).

    Parameters
    ----------
    datasets : mapping
        Study name -> study dataset; must hold :data:`VERIFICATION_STUDIES`.

    Returns
    -------
    pandas.DataFrame
        Columns ``check``, ``reference``, ``value``, ``difference`` (value - reference) and
        ``unit`` (one of :data:`TABLE_UNITS`).
    """
    missing = [name for name in VERIFICATION_STUDIES if name not in datasets]
    if missing:
        raise KeyError(f"the verification table needs the studies {missing}; got {sorted(datasets)}")
    constant = datasets["yang_wu_constant"]
    deflection = constant.midspan_displacement.values
    lowest = int(np.nanargmin(deflection))
    rows = [
        _row(
            "Fig. 3: Yang & Wu peak midspan deflection",
            "yang_wu_peak_midspan_displacement",
            -deflection[lowest],
            "mm",
        ),
        _row(
            "Fig. 3: position of that peak, V t / L",
            "yang_wu_peak_position",
            float(time_over_span(constant)[lowest]),
            "-",
        ),
        _row(
            "Fig. 4: Yang & Wu body acceleration amplitude",
            "yang_wu_body_acceleration_amplitude",
            float(np.nanmax(np.abs(constant.body_acceleration.values))),
            "m/s²",
        ),
    ]
    speed = datasets["speed"]
    for value in speed.entry_speed.values:
        rows.append(
            _row(
                f"Fig. 8: peak midspan deflection at {float(value) * 3.6:.0f} km/h",
                "section4_midspan_deflection",
                float(speed.max_abs_midspan_displacement.sel(entry_speed=value)),
                "mm",
            )
        )
    acceleration = datasets["acceleration"]
    fastest = acceleration.sel(acceleration=3.0)
    every_contact_on = (fastest.on_deck == 1.0).all("contact")
    rows += [
        _row(
            "Fig. 13: peak hinge reaction at +3 m/s²",
            "section4_hinge_reaction_at_3",
            float(fastest.max_hinge_reaction),
            "kN",
        ),
        _row(
            "Fig. 13: mean hinge reaction at +3 m/s², both axles on the deck (P1-P2)",
            "section4_hinge_reaction_at_3",
            float(fastest.hinge_horizontal_reaction.where(every_contact_on).mean()),
            "kN",
        ),
    ]
    entering = [
        index
        for index, case in enumerate(cases(acceleration))
        if abs(entries(case)[0]["motion"]["speed"] - SECTION4_ENTRY_SPEED) < 0.01 / 3.6
    ]
    if not entering:
        raise ValueError("the acceleration study has no case entering at 60 km/h")
    at = {"acceleration": entering[0]}
    rows += [
        _row(
            "Section 4: friction limit, acceleration",
            "friction_limit_acceleration",
            float(acceleration.friction_limit_acceleration.isel(at)),
            "m/s²",
        ),
        _row(
            "Section 4: friction limit, braking",
            "friction_limit_braking",
            float(acceleration.friction_limit_braking.isel(at)),
            "m/s²",
        ),
    ]
    return pd.DataFrame(rows, columns=["check", "reference", "value", "difference", "unit"])


def code_amplifications_of(ds: xr.Dataset) -> dict[str, float]:
    """Design-code amplifications (:mod:`vbi.codes`) for the study's first bending frequency
    (the median of its cases' ``first_bending_frequency``)."""
    frequency = float(np.nanmedian(ds["first_bending_frequency"].values))
    return code_amplifications(frequency)


def code_comparison(ds: xr.Dataset) -> pd.DataFrame:
    """Where the simulated dynamic amplification exceeds the design-code values.

    One row per road class and entry speed (other swept parameters pooled): the number of
    cases, the median and 95th percentile of their dynamic amplification, each code's
    amplification (:func:`code_amplifications_of`), and the share of cases above it. Cases
    not run (NaN) are left out.
    """
    codes = code_amplifications_of(ds)
    frame = ds["dynamic_amplification"].to_dataframe().reset_index()
    rows = []
    for (road_class, speed), group in frame.groupby(["road_class", "entry_speed"], sort=False):
        values = group["dynamic_amplification"].dropna().to_numpy()
        row = {
            "road_class": road_class,
            "entry_speed_kmh": round(float(speed) * 3.6, 3),
            "cases": values.size,
            "median_amplification": float(np.median(values)),
            "p95_amplification": float(np.quantile(values, 0.95)),
        }
        for code, value in codes.items():
            row[f"{code}: value"] = value
            row[f"{code}: share of cases above"] = float(np.mean(values > value))
        rows.append(row)
    return pd.DataFrame(rows)


#: The physics flags of a case, each a peak-table column (:data:`vbi.io.PEAK_VARIABLES`):
#: flag -> (column, words).
FLAGS: dict[str, tuple[str, str]] = {
    "lift_off": ("any_lift_off", "tyre lift-off"),
    "saturation": ("any_saturation", "friction limit reached"),
}

#: Columns of :func:`flagged_cases`.
FLAGGED_COLUMNS = ["study", "case_id", "parameters", *FLAGS, "warnings"]


def _flags_of(frame: pd.DataFrame) -> pd.DataFrame:
    """The :data:`FLAGS` of each row of a peak table, as booleans."""
    return pd.DataFrame({flag: frame[column].astype(bool) for flag, (column, _) in FLAGS.items()})


def flagged_cases(tables: Mapping[str, str | os.PathLike[str]]) -> pd.DataFrame:
    """Every case a run flagged (:data:`FLAGS`), from the studies' peak tables.

    Parameters
    ----------
    tables : mapping
        Study name -> its ``<study>_peaks.csv``.

    Returns
    -------
    pandas.DataFrame
        One row per flagged case (:data:`FLAGGED_COLUMNS`): ``study``, ``case_id``, its varied
        parameters (``parameters``, ``key=value`` text), a boolean column per flag and the
        warnings the case raised (``warnings``, their first times and contacts).
    """
    table = cases_of_tables(
        tables,
        lambda frame: _flags_of(frame).any(axis=1),
        lambda frame: pd.concat([_flags_of(frame), frame[["warnings"]]], axis=1),
    )
    return table.reindex(columns=FLAGGED_COLUMNS)


def flag_counts(ds: xr.Dataset) -> pd.DataFrame:
    """How many cases of a study each flag of :data:`FLAGS` marks, from its dataset's peak
    flags (the peak table's columns, on the study's grid).

    Returns
    -------
    pandas.DataFrame
        One row per flag: ``flag`` (its words), ``cases flagged`` and ``cases`` (that ran).
    """
    ran = np.isfinite(ds["max_abs_midspan_displacement"].values)
    return pd.DataFrame(
        {
            "flag": [words for _, words in FLAGS.values()],
            "cases flagged": [int(((ds[column].values == 1.0) & ran).sum()) for column, _ in FLAGS.values()],
            "cases": int(ran.sum()),
        }
    )


def html_table(frame: pd.DataFrame, title: str) -> str:
    """``frame`` as a self-contained HTML page titled ``title`` (floats to 6 significant digits;
    an empty table says so)."""
    body = (
        frame.to_html(index=False, float_format=lambda value: f"{value:.6g}", border=0, na_rep="")
        if len(frame)
        else "<p>No rows.</p>"
    )
    style = (
        "body{font-family:sans-serif;font-size:0.9em;margin:1em}"
        "table{border-collapse:collapse}th,td{padding:0.25em 0.6em;border-bottom:1px solid #ccc}"
        "td{text-align:right}th{text-align:left}"
    )
    heading = html.escape(title)
    return (
        f'<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>{heading}</title>'
        f"<style>{style}</style></head>\n<body><h3>{heading}</h3>\n{body}\n</body></html>\n"
    )
