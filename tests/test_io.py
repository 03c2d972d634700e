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


@pytest.mark.parametrize(
    "overrides",
    [["solver.check_convergence=true"], ["solver.method=modal"], ["solver.method=inter_history"]],
)
def test_every_numeric_global_attribute_of_a_result_has_its_units_in_the_file(tmp_path, load, overrides):
    """A number in a file says what it is measured in: ``attribute_units`` (JSON) lists the units
    of every global attribute that is not text, as ``parameter_units`` does in a road profile."""
    output = tmp_path / "out.nc"
    write_dataset(vbi.simulate(load("section4-bridge", *overrides)), output)
    with xr.open_dataset(output) as ds:
        units = json.loads(ds.attrs["attribute_units"])
        numeric = {name for name, value in ds.attrs.items() if not isinstance(value, str)}
        assert numeric <= set(units), numeric - set(units)
        assert {name: VARIABLES[name].units for name in units} == units
        assert units["natural_frequencies"] == "Hz" and units["static_midspan_deflection"] == "m"
        if "convergence" in ds.attrs:  # JSON text, its values relative changes
            assert units["convergence"] == "1"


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
    study.write_peaks_units(config, "s", tmp_path / "s.csv", tmp_path / "s_units.csv")
    _assert_units_of_every_column(tmp_path / "s.csv", tmp_path / "s_units.csv")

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


def _assert_units_of_every_column(peaks, units) -> None:
    """The peak table is one header row (its peaks read as numbers) and its sidecar gives each of
    its columns, in order, units and a long_name: the registry's for the peaks."""
    table, sidecar = pd.read_csv(peaks), pd.read_csv(units, dtype=str, keep_default_na=False)
    assert list(sidecar.columns) == ["column", "units", "long_name"]
    assert list(sidecar.column) == list(table.columns)
    assert (sidecar.units != "").all() and (sidecar.long_name != "").all()
    rows = sidecar.set_index("column")
    for name, variable in io.PEAK_VARIABLES.items():
        assert table[name].dtype.kind in "fb", name  # no units row in the table
        assert (rows.units[name], rows.long_name[name]) == (variable.units, variable.long_name), name


DRIVE_BY = yaml.safe_load((ROOT / ".test" / "config" / "config.yaml").read_text())["studies"][
    "drive_by_damage"
]


def test_a_drive_by_dataset_writes_the_registry_s_names_and_units(tmp_path):
    """The labels of each pass and the signals' coordinates are registry entries (one glossary:
    a pass's road_class is a road profile's), written with their units; the signals keep their
    result variables' names and units; the peak table of passes has every column's units."""
    assert all(
        entry is VARIABLES[name] for name, entry in {**io.PASS_LABELS, **io.SIGNAL_COORDINATES}.items()
    )
    assert (
        study.PASS_LABELS is io.PASS_LABELS
        and io.PASS_LABELS["road_class"] is PROFILE_PARAMETERS["road_class"]
    )
    spec = {
        **DRIVE_BY,
        "sample": {**DRIVE_BY["sample"], "count": 1},
        "signals": {**DRIVE_BY["signals"], "positions": 8},
    }
    config = {"cases_dir": str(ROOT / "config" / "cases"), "studies": {"drive": spec}}
    cases = study.expand("drive", spec, config["cases_dir"])
    table, signals = str(tmp_path / "batch.csv"), str(tmp_path / "batch.nc")
    study.run_batch(cases, str(tmp_path), table, None, spec["signals"], signals)
    paths = {name: str(tmp_path / name) for name in ("drive.nc", "drive_peaks.csv", "drive_peaks_units.csv")}
    study.write_study(config, "drive", [table], [], paths["drive.nc"], paths["drive_peaks.csv"], [signals])
    study.write_peaks_units(config, "drive", paths["drive_peaks.csv"], paths["drive_peaks_units.csv"])
    varied = {study.pass_coordinate_name(key) for key in spec["vary"]}  # the study's own coordinates
    with xr.open_dataset(paths["drive.nc"]) as ds:
        for name in spec["signals"]["variables"]:
            assert ds[name].dims == ("pass", "position") and ds[name].attrs == RESULT_VARIABLES[name].attrs
        for name in {*io.PASS_LABELS, *io.SIGNAL_COORDINATES}:
            assert ds[name].attrs["units"] == VARIABLES[name].units, name
            assert ds[name].dims in (VARIABLES[name].dims, ("pass", *VARIABLES[name].dims)), name
        for name in set(ds.variables) - set(spec["signals"]["variables"]) - varied - {"pass"}:
            assert ds[name].attrs["units"] == VARIABLES[name].units, name
    _assert_units_of_every_column(paths["drive_peaks.csv"], paths["drive_peaks_units.csv"])
    units = pd.read_csv(paths["drive_peaks_units.csv"]).set_index("column").units
    assert (units["entry_speed"], units["road_seed"], units["damage"]) == ("m s-1", "1", "1")


def test_the_units_of_varied_keys_are_the_case_schema_s():
    """A varied key's column gets the units its description in the case schema gives (list items
    and vehicles by index too), UDUNITS-spelt; text and flags 1."""
    vary = {"vehicles.1.motion.start_position": [-5.0], "bridge.damage.0.stiffness_loss": [0.1],
            "bridge.damage.0.start": [7.0], "motion.speed": [10.0], "motion.acceleration": [0.0],
            "vehicles.0.vehicle.suspension_damping": [1e4], "tyres.contact": ["linear"],
            "road.seed": [1]}  # fmt: skip
    grid = study.Grid(
        "units", {"base": "traffic-continuous.yaml", "vary": vary}, str(ROOT / "config" / "cases")
    )
    columns = ["case_id", *grid[0].coords, *io.PEAK_VARIABLES, "warnings"]
    units = study.peaks_units(grid, columns).set_index("column").units
    expected = {"start_position": "m", "stiffness_loss": "1", "start": "m", "entry_speed": "m s-1",
                "acceleration": "m s-2", "suspension_damping": "N s m-1", "contact_model": "1",
                "realisation": "1"}  # fmt: skip
    assert {name: units[name] for name in expected} == expected
    with pytest.raises(ValueError, match=r"columns \['extra'\] have no units"):
        study.peaks_units(grid, [*columns, "extra"])


def test_registry_groups_are_disjoint_and_name_the_figure_quantities():
    groups = (io.RESULT_VARIABLES, io.PEAK_VARIABLES, io.PROFILE_VARIABLES, io.PROFILE_PARAMETERS,
              io.RESULT_ATTRIBUTES, io.STUDY_VARIABLES, io.DRIVE_BY_VARIABLES,
              io.CASE_PROPERTIES)  # fmt: skip
    assert sum(len(group) for group in groups) == len(VARIABLES)
    with pytest.raises(ValueError, match="declared twice"):
        io._glossary(io.RESULT_VARIABLES, {"time": io.Variable(("time",), "s", "another time")})
    for name, quantity in figures.QUANTITIES.items():
        assert quantity.units == VARIABLES[name].units, name


def test_a_result_dataset_is_the_one_the_public_constructor_builds(monkeypatch):
    """:func:`vbi.io.build_dataset` assembles the dataset without xarray's merge; the result is
    identical (values, attributes, coordinates, indexes and variable order) to ``xr.Dataset``'s."""
    from vbi import simulation

    run = simulation.run(vbi.load_case(ROOT / "config" / "cases" / "traffic-continuous.yaml"))
    fast = run.to_dataset()
    monkeypatch.setattr(
        io, "_assembled", lambda data, coords, attrs: xr.Dataset(data, coords=coords, attrs=attrs)
    )
    public = run.to_dataset()
    for ds in (fast, public):
        ds.attrs.pop("history")  # the creation time
    xr.testing.assert_identical(fast, public)
    assert list(fast.variables) == list(public.variables)
    assert list(fast.indexes) == list(public.indexes) == ["time"]


def test_the_direct_assembly_falls_back_where_it_would_differ_from_xarrays():
    """``io._assembled`` keeps a string dimension coordinate's dtype, and a data variable named
    like its dimension (which ``xr.Dataset`` turns into an indexed coordinate) takes the
    public constructor."""
    label = xr.Variable(("case",), np.array(["a", "bb"]))
    data = {"value": xr.Variable(("case",), np.array([1.0, 2.0]))}
    fast = io._assembled(data, {"case": label}, {})
    assert fast.case.dtype == xr.Dataset(data, coords={"case": label}).case.dtype
    xr.testing.assert_identical(fast, xr.Dataset(data, coords={"case": label}))
    like_a_dimension = {"time": xr.Variable(("time",), np.arange(3.0))}
    assert list(io._assembled(like_a_dimension, {}, {}).indexes) == ["time"]
