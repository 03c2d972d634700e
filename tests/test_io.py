"""The NetCDF result contract: self-describing, atomic, and the case round-trips to the same run."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from numpy.testing import assert_allclose, assert_array_equal

import vbi
from vbi import figures, io, study
from vbi.cli import main
from vbi.io import PROFILE_PARAMETERS, RESULT_VARIABLES, VARIABLES, write_dataset

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())

#: Global attributes every vbi file has (:func:`vbi.io.standard_attributes`).
STANDARD_ATTRIBUTES = {"Conventions", "title", "source", "history", "references"}


def test_result_file_carries_the_contract(tmp_path, case_path):
    output = tmp_path / "out.nc"
    assert main(["run", str(case_path("section4-bridge-moving-force")), "-o", str(output)]) == 0
    with xr.open_dataset(output) as ds:
        assert ds.attrs["Conventions"] == "CF-1.10"
        assert ds.attrs["title"] == "vbi moving_force on a 25 m span"  # no title in the case file
        assert ds.attrs["source"] == f"vbi {vbi.__version__}"
        assert re.fullmatch(
            rf"\d{{4}}-\d\d-\d\dT\d\d:\d\d:\d\dZ created by vbi {re.escape(vbi.__version__)}",
            ds.attrs["history"],
        )
        assert "doi:10.1155/2018/1389628" in ds.attrs["references"]  # the paper, Yu et al. (2018)
        assert json.loads(ds.attrs["case"]) == vbi.load_case(case_path("section4-bridge-moving-force"))
        # the deck's modes in frequency order: pinned-roller beam bending
        # f = (n pi / L)^2 sqrt(EI / m) / (2 pi) and fixed-free bar axial f = (2k - 1) sqrt(EA / m) / (4 L),
        # within the 0.5 % of the 50-element mesh
        bending = [(n * np.pi / 25.0) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi) for n in (1, 2, 3)]
        axial = [(2 * k - 1) * np.sqrt(2.87e9 * 0.9212 / 2303.0) / (4 * 25.0) for k in (1, 2, 3)]
        kinds = json.loads(ds.attrs["natural_frequency_kinds"])
        assert kinds == ["vertical bending", "axial"] * 3
        interleaved = [f for pair in zip(bending, axial, strict=True) for f in pair]
        assert_allclose(ds.attrs["natural_frequencies"], interleaved, rtol=0.005)
        for name in ("time", "x_front", "x_over_L"):
            assert name in ds.coords
        for name in ("speed", "midspan_displacement", "midspan_acceleration", "contact_force", "on_deck"):
            assert name in ds.data_vars
        assert ds.contact_force.dims == ("time", "contact")
        for name, var in ds.variables.items():
            assert var.attrs.get("units") == RESULT_VARIABLES[name].units, name
            assert var.attrs.get("long_name"), name
        # z up: the deck deflects down under the load
        assert ds.midspan_displacement.min() < 0 < ds.contact_force.min()
        assert_array_equal(ds.on_deck.values[:, 0], (ds.x_front >= 0) & (ds.x_front <= 25.0))


def test_case_attribute_round_trips_to_the_same_run(tmp_path, load):
    case = load("section4-bridge", "motion.acceleration=1.5")
    first = vbi.simulate(case)
    write_dataset(first, tmp_path / "a.nc")
    with xr.open_dataset(tmp_path / "a.nc") as stored:
        again = vbi.simulate(json.loads(stored.attrs["case"]))
        assert_array_equal(stored.midspan_displacement.values, again.midspan_displacement.values)
        assert_array_equal(stored.hinge_horizontal_reaction.values, again.hinge_horizontal_reaction.values)


def test_failed_write_leaves_no_file(tmp_path, monkeypatch, load):
    result = vbi.simulate(load("section4-bridge-moving-force"))

    def broken(self, path, *args, **kwargs):
        with open(path, "wb") as handle:
            handle.write(b"CDF\x01partial")
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)
    with pytest.raises(OSError, match="disk full"):
        write_dataset(result, tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_flags_are_stored_as_booleans_readable_back(tmp_path, load):
    result = vbi.simulate(load("section4-bridge-moving-force"))
    write_dataset(result, tmp_path / "out.nc")
    with xr.open_dataset(tmp_path / "out.nc") as ds:
        assert_array_equal(ds.on_deck.values.astype(bool), result.on_deck.values)
        assert np.isnan(ds.body_acceleration).all()  # a moving force has no body


def _assert_registered(ds: xr.Dataset, grid: tuple[str, ...] = ()) -> None:
    """Every variable of ``ds`` is in the registry, with its units, long_name, comment and
    dims (after the study's ``grid`` dimensions, if any); the grid's own coordinates, named
    after the varied case keys, are the exception."""
    for name, var in ds.variables.items():
        if name in grid or (grid and name == "seed"):
            continue
        assert name in VARIABLES, f"{name} is written but not in vbi.io.VARIABLES"
        entry = VARIABLES[name]
        assert var.attrs.get("units") == entry.units, name
        assert var.attrs.get("long_name") == entry.long_name, name
        assert var.attrs.get("comment", "") == entry.comment, name
        lead = var.dims[: var.ndim - len(entry.dims)]
        assert var.ndim >= len(entry.dims) and var.dims[len(lead) :] == entry.dims, name
        assert set(lead) <= set(grid), name


def test_every_written_variable_is_the_registrys(tmp_path):
    """Case results, a study's peaks and histories, and road profiles: one glossary."""
    spec = {
        "base": "section4-bridge.yaml",
        "set": {"bridge.elements": 10, "solver.time_step": 0.01, "road.approach_length": 5.0},
        "vary": {"road.class": ["A"], "road.seed": {"first": 1, "count": 2}},
    }
    config = {"cases_dir": str(ROOT / "config" / "cases"), "studies": {"s": spec}}
    cases = study.expand("s", spec, config["cases_dir"])
    roads = tmp_path / "roughness"
    for case in cases:
        study.write_roughness(*case.road, CONFIG["roughness"], case.road_file(str(roads)))
    histories = [str(tmp_path / f"{case.case_id}.nc") for case in cases]
    table = str(tmp_path / "peaks.csv")
    study.run_batch(cases, str(roads), table, histories)
    study.write_study(config, "s", [table], histories, str(tmp_path / "s.nc"), str(tmp_path / "s.csv"))

    with xr.open_dataset(histories[0]) as ds:
        assert set(ds.variables) <= set(RESULT_VARIABLES)
        _assert_registered(ds)
    grid = tuple(cases[0].coords)
    with xr.open_dataset(tmp_path / "s.nc") as ds:
        assert set(io.PEAK_VARIABLES) <= set(ds.data_vars)
        _assert_registered(ds, grid)
    columns = set(pd.read_csv(tmp_path / "s.csv").columns)
    assert columns == {*study.CASE_COLUMNS, *grid, *io.PEAK_VARIABLES}
    with xr.open_dataset(cases[0].road_file(str(roads))) as ds:
        _assert_registered(ds)
        parameters = set(ds.attrs) - STANDARD_ATTRIBUTES - {"parameter_units"}
        assert parameters and parameters <= set(PROFILE_PARAMETERS)
        units = {name: PROFILE_PARAMETERS[name].units for name in parameters}
        assert json.loads(ds.attrs["parameter_units"]) == {k: v for k, v in units.items() if v}


def test_registry_groups_are_disjoint_and_name_the_figure_quantities():
    groups = (io.RESULT_VARIABLES, io.PEAK_VARIABLES, io.PROFILE_VARIABLES, io.PROFILE_PARAMETERS)
    assert sum(len(group) for group in groups) == len(VARIABLES)
    with pytest.raises(ValueError, match="declared twice"):
        io._glossary(io.RESULT_VARIABLES, {"time": io.Variable(("time",), "s", "another time")})
    for name, quantity in figures.QUANTITIES.items():
        assert quantity.units == VARIABLES[name].units, name
