"""The NetCDF result contract: self-describing, atomic, and the case round-trips to the same run."""

import json

import numpy as np
import pytest
import xarray as xr
from numpy.testing import assert_array_equal

import vbi
from vbi.cli import main
from vbi.io import RESULT_VARIABLES, write_dataset


def test_result_file_carries_the_contract(tmp_path, case_path):
    output = tmp_path / "out.nc"
    assert main(["run", str(case_path("section4-bridge-moving-force")), "-o", str(output)]) == 0
    with xr.open_dataset(output) as ds:
        assert ds.attrs["Conventions"] == "CF-1.10"
        for key in ("title", "source", "history", "references", "case", "natural_frequencies"):
            assert ds.attrs[key] is not None
        assert ds.attrs["source"].startswith("vbi ")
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
