"""Studies: contact events from the peak tables, the grid, and many cases in one call."""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from numpy.testing import assert_allclose

import vbi
import vbi.io
from vbi import study
from vbi.simulation import VbiWarning, run_validated


def test_contact_events_list_exactly_the_cases_whose_tyres_left_the_road(tmp_path, load):
    overrides = {"hop": ["motion.acceleration=-7.5", "vehicle.cg_height=2.0", "motion.speed=30"], "calm": []}
    rows = []
    for name, extra in overrides.items():
        for contact in ("unilateral", "linear"):
            run = run_validated(load("section4-bridge", *extra, f"tyres.contact={contact}"))
            rows.append({"case_id": f"{name}-{contact}", "contact_model": contact, **study.peaks(run)})
    table = tmp_path / "peaks.csv"
    pd.DataFrame(rows).to_csv(table, index=False)
    events = study.contact_events({"demo": table})
    assert list(events.case_id) == ["hop-unilateral", "hop-linear"]
    assert list(events.parameters) == ["contact_model=unilateral", "contact_model=linear"]
    # the unilateral tyre flies (and so carries no load), the linear one is glued and pulls
    unilateral, linear = events.itertuples(index=False)
    assert unilateral.max_airborne_time > 0.0 and unilateral.min_contact_load_ratio >= 0.0
    assert linear.max_airborne_time == 0.0 and linear.min_contact_load_ratio < 0.0
    flown = vbi.simulate(load("section4-bridge", *overrides["hop"]))
    assert_allclose(unilateral.max_airborne_time, np.max(flown.attrs["airborne_time"]))


def test_a_batch_reports_each_cases_warnings_in_its_log_and_its_peak_table(tmp_path, capsys):
    hop = ["motion.acceleration=-7.5", "vehicle.cg_height=2.0", "motion.speed=30"]
    cases_dir = str(Path(__file__).resolve().parents[1] / "config" / "cases")
    spec = {"base": "section4-bridge.yaml", "vary": {"vehicle.cg_height": [0.5, 2.0]},
            "set": dict(item.split("=") for item in hop if not item.startswith("vehicle"))}  # fmt: skip
    cases = study.expand("flags", spec, cases_dir)
    table = study.run_batch(cases, str(tmp_path), str(tmp_path / "peaks.csv"))
    log = capsys.readouterr().err
    written = pd.read_csv(tmp_path / "peaks.csv")
    assert list(written.warnings) == list(table.warnings)
    calm, hopping = table.itertuples(index=False)
    assert "tyre lift-off" not in calm.warnings and not calm.any_lift_off
    assert "tyre lift-off" in hopping.warnings and hopping.any_lift_off
    assert f"{hopping.case_id}: warning: tyre lift-off" in log and f"{calm.case_id}: warning: tyre" not in log
    # the study dataset carries them too, on the grid: each case's peak-table text
    config = {"cases_dir": cases_dir, "studies": {"flags": spec}}
    outputs = str(tmp_path / "flags.nc"), str(tmp_path / "flags.csv")
    dataset = study.write_study(config, "flags", [str(tmp_path / "peaks.csv")], [], *outputs)
    with xr.open_dataset(tmp_path / "flags.nc") as stored:
        assert list(stored.warnings.values) == list(table.warnings) == list(dataset.warnings.values)
        assert stored.warnings.dims == ("cg_height",) and stored.warnings.attrs["long_name"]


def test_a_grid_builds_each_case_as_expand_does_and_knows_each_batchs_roads():
    import yaml

    root = Path(__file__).resolve().parents[1]
    sweep = yaml.safe_load((root / "config" / "sweep.yaml").read_text())["studies"]["sweep"]
    grid = study.Grid("sweep", sweep, str(root / "config" / "cases"))
    every = study.expand("sweep", sweep, str(root / "config" / "cases"))
    assert len(grid) == len(every) == 8052  # 5 x 15 x 132 less the smooth road's 14 x 132 repeats
    for index in (0, 1, 131, 132, 4321, 8051, -1):
        assert grid[index] == every[index]
    assert grid[98:103] == every[98:103]
    for batch in (0, 1, 7, 80):  # from the grid indices alone, as the planning uses them
        expected = sorted({case.road_file("r") for case in grid.batch(batch, 100) if case.road})
        assert grid.batch_road_files("r", batch, 100) == expected
    assert grid.road_files("r") == sorted({case.road_file("r") for case in every if case.road})
    assert grid.batch_count(100) == 81 and len(grid.batch(80, 100)) == 52


MIXED = [
    ["motion.speed=11.1111111", "bridge.damping_ratio=0.0"],
    ["motion.acceleration=-1.5", "bridge.damping_ratio=0.05"],
    ["motion.acceleration=2.5", "road.profile=iso8608", "road.class=C", "road.seed=7"],
    ["motion.speed=22.2222222", "road.profile=iso8608", "road.class=B", "road.seed=3", "solver.method=modal"],
]


def test_simulate_many_returns_what_one_simulate_each_returns_in_input_order(load):
    cases = [load("section4-bridge", "bridge.elements=20", *overrides) for overrides in MIXED]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VbiWarning)
        singles = [vbi.simulate(case) for case in cases]
        batch = vbi.simulate_many(cases)
        table = vbi.simulate_many(cases, histories=False)
    assert len(batch) == len(cases)
    for single, many in zip(singles, batch, strict=True):
        del single.attrs["history"], many.attrs["history"]  # the time each was made
        xr.testing.assert_identical(single, many)
    assert list(table.columns) == [*study.peaks(singles[0]), "warnings"]
    for row, single in zip(table.to_dict("records"), singles, strict=True):
        expected = study.peaks(single)
        assert {key: row[key] for key in expected} == pytest.approx(expected, rel=0, abs=0, nan_ok=True)
    # the class-C case at +2.5 m/s^2 is the benchmark's wheel hop: its warning is in its row
    assert "lift-off" in table["warnings"][2] and table["warnings"][0] == "none"


def test_simulate_many_refuses_a_bad_case_before_running_any(load):
    good = load("section4-bridge")
    with pytest.raises(vbi.CaseError, match="motion.speed"):
        vbi.simulate_many([good, {**good, "motion": {**good["motion"], "speed": -1.0}}], histories=False)


ROOT = Path(__file__).resolve().parents[1]


def test_a_study_varying_the_vehicle_keeps_each_cases_contacts_padded_to_the_longest(tmp_path):
    spec = {"base": "code-vehicles-span.yaml", "set": {"bridge.elements": 10, "solver.time_step": 0.01},
            "vary": {"vehicle.preset": ["en1991_lm1_tandem", "vbi2d_tractor_semitrailer"]}}  # fmt: skip
    cases = study.expand("vehicles", spec, str(ROOT / "config" / "cases"))
    files = [str(tmp_path / f"{case.case_id}.nc") for case in cases]
    study.run_batch(cases, str(tmp_path), str(tmp_path / "peaks.csv"), files)
    dataset = study.aggregate_histories(cases, files, {"title": "vehicles"})
    assert dataset.sizes["contact"] == 5  # the tractor-semitrailer's five axles; the tandem has two
    assert dataset.contact_label.dims == ("preset", "contact")
    for index, path in enumerate(files):
        with xr.open_dataset(path) as case:
            own = case.sizes["contact"]
            stored = dataset.isel(preset=index).dropna("time", subset=["midspan_displacement"])
            assert list(stored.contact_label.values[:own]) == list(case.contact_label.values)
            assert list(stored.contact_label.values[own:]) == [""] * (5 - own)
            assert_allclose(stored.contact_force.values[:, :own], case.contact_force.values, rtol=0, atol=0)
            assert np.isnan(stored.contact_force.values[:, own:]).all()
            assert_allclose(stored.static_contact_force.values[:own], case.static_contact_force.values)
    written = tmp_path / "vehicles.nc"
    vbi.io.write_dataset(dataset, written)  # per-case text labels are written and read back
    with xr.open_dataset(written) as back:
        assert list(back.contact_label.values[0][:2]) == ["axle_1", "axle_2"]


def test_a_traffic_study_is_refused_when_a_varied_vehicle_never_reaches_its_end():
    # each value alone is fine (check_study's probes); braking from 5 m/s at -1 m/s^2 stops after
    # 12.5 m, short of the end at 1.25 x 65 m
    vary = {"vehicles.0.motion.speed": [16.6666667, 5.0], "vehicles.0.motion.acceleration": [0.0, -1.0]}
    spec = {"base": "traffic-continuous.yaml", "vary": vary}
    cases = study.expand("braking", spec, str(ROOT / "config" / "cases"))
    with pytest.raises(
        vbi.CaseError, match=r"vehicles\.0\.motion\.end_position: the vehicle stops after 12\.500 m"
    ):
        study.check_study("braking", spec, cases)
    spec["vary"]["vehicles.0.motion.acceleration"] = [0.0, 1.0]
    study.check_study("braking", spec, study.expand("braking", spec, str(ROOT / "config" / "cases")))


# Studies of many passes (issue 12): sampled case keys, grids over list entries, drive-by datasets.

SAMPLE = {
    "count": 2000,
    "seed": 3,
    "keys": {
        "vehicle.body_mass": {"distribution": "normal", "mean": 5000.0, "std": 250.0},
        "motion.speed": {"distribution": "uniform", "low": 8.0, "high": 12.0},
        "measurement.seed": {"distribution": "uniform_integer", "low": 1, "high": 6},
        "road.seed": {"distribution": "sequence", "first": 101},
    },
}


def test_sample_draws_follow_their_distributions_from_the_documented_streams():
    n = SAMPLE["count"]
    draws = study.sample_values("demo", SAMPLE, n)
    mass, speed, noise, road = draws.values()
    # 2000 draws: the mean within 4 standard errors, the std within 4 of its own (sigma / sqrt(2 n))
    assert abs(mass.mean() - 5000.0) < 4 * 250.0 / np.sqrt(n)
    assert abs(mass.std() - 250.0) < 4 * 250.0 / np.sqrt(2 * n)
    assert 8.0 <= speed.min() and speed.max() < 12.0
    assert abs(speed.mean() - 10.0) < 4 * (4.0 / np.sqrt(12)) / np.sqrt(n)
    assert noise.dtype.kind == "i" and set(noise) == {1, 2, 3, 4, 5, 6}  # both ends included
    assert list(road[:3]) == [101, 102, 103] and len(set(road)) == n  # a new seed each pass
    # key i draws from its own PCG64 stream, the i-th child of SeedSequence(seed) (README)
    stream = np.random.default_rng(np.random.SeedSequence(3, spawn_key=(1,)))
    assert_allclose(speed, stream.uniform(8.0, 12.0, n), rtol=0, atol=0)


def test_sample_draws_are_reproducible_and_kept_when_keys_or_passes_are_added():
    first = study.sample_values("demo", SAMPLE, 100)
    again = study.sample_values("demo", SAMPLE, 100)
    for key in SAMPLE["keys"]:
        assert np.array_equal(first[key], again[key])
    other = study.sample_values("demo", {**SAMPLE, "seed": 4}, 100)
    assert not np.allclose(other["motion.speed"], first["motion.speed"])
    more = study.sample_values("demo", SAMPLE, 250)  # more passes: the first 100 draws stay
    wheel = {"distribution": "normal", "mean": 187.5, "std": 5.0}
    extra = {**SAMPLE, "keys": {**SAMPLE["keys"], "vehicle.wheel_mass": wheel}}
    added = study.sample_values("demo", extra, 100)  # a key added after the others: the same draws
    for key in SAMPLE["keys"]:
        assert np.array_equal(more[key][:100], first[key]) and np.array_equal(added[key], first[key])


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"distribution": "gauss", "mean": 1.0}, r"motion\.speed: got .*expected a distribution"),
        ({"distribution": "uniform", "low": 8.0}, r"motion\.speed: distribution uniform takes low, high"),
        ({"distribution": "uniform", "low": 8.0, "high": 4.0}, r"motion\.speed: .*expected low < high"),
        ({"distribution": "normal", "mean": 8.0, "std": -1.0}, r"motion\.speed\.std: got -1\.0"),
    ],
)
def test_a_bad_sample_is_refused_naming_the_key(spec, message):
    with pytest.raises(vbi.CaseError, match=rf"studies\.demo\.sample\.keys\.{message}"):
        study.sample_values("demo", {"count": 3, "keys": {"motion.speed": spec}}, 3)


DAMAGE_STATES = [[], [{"start": 12.0, "end": 13.0, "stiffness_loss": 0.3}]]


def test_a_sampled_study_has_count_passes_of_each_grid_point_with_their_own_draws():
    keys = {
        "motion.speed": SAMPLE["keys"]["motion.speed"],
        "road.seed": {"distribution": "sequence", "first": 11},
    }
    sample = {"count": 3, "seed": 1, "keys": keys}
    spec = {"base": "drive-by-damage.yaml", "vary": {"bridge.damage": DAMAGE_STATES}, "sample": sample}
    grid = study.Grid("passes", spec, str(ROOT / "config" / "cases"))
    assert len(grid) == 6 and grid.points == 2
    speeds = study.sample_values("passes", sample, 6)["motion.speed"]
    for index, case in enumerate(grid):
        assert case.coords == {"pass": index}  # the one dimension
        assert case.labels == {"damage": index % 2, "entry_speed": speeds[index], "road_seed": 11 + index}
        assert f"motion.speed={float(speeds[index])!r}" in case.overrides
        # a drawn road seed: the pass generates its own road, no shared realisation file
        assert case.road is None and "road.seed=" + str(11 + index) in case.overrides
    assert grid.road_files("r") == []
    longer = study.Grid("passes", {**spec, "sample": {**sample, "count": 5}}, str(ROOT / "config" / "cases"))
    assert longer[:6] == list(grid)  # more passes keep the earlier ones, ids and draws
    with pytest.raises(vbi.CaseError, match=r"motion\.speed both varied and drawn"):
        study.Grid("passes", {**spec, "vary": {"motion.speed": [9.0]}}, str(ROOT / "config" / "cases"))


def _case_attribute(path) -> dict:
    import json

    with xr.open_dataset(path) as result:
        return json.loads(result.attrs["case"])


def test_each_case_ran_with_the_values_its_study_dataset_stores(tmp_path):
    """A grid over list entries and a sampled study: the varied and drawn values stored for each
    case (its peak row, the study dataset's coordinates) are those in its result's case attribute."""
    coarse = {"bridge.elements": 10, "road.approach_length": 0.0, "solver.time_step": 0.005}
    grid_spec = {
        "base": "drive-by-damage.yaml",
        "set": {**coarse, "bridge.damage": [DAMAGE_STATES[1][0]]},
        "vary": {"bridge.damage.0.start": [5.0, 12.0], "bridge.damage.0.stiffness_loss": [0.0, 0.3]},
    }
    sampled_spec = {"base": "drive-by-damage.yaml", "set": coarse, "sample": {"count": 3, "seed": 5, "keys": {
        "vehicle.body_mass": {"distribution": "normal", "mean": 1600.0, "std": 100.0},
        "motion.speed": {"distribution": "uniform", "low": 8.0, "high": 12.0},
        "road.seed": {"distribution": "sequence", "first": 21},
        "measurement.seed": {"distribution": "uniform_integer", "low": 0, "high": 1000}}}}  # fmt: skip
    for name, spec in {"grid": grid_spec, "sampled": sampled_spec}.items():
        cases = study.expand(name, spec, str(ROOT / "config" / "cases"))
        files = [str(tmp_path / f"{case.case_id}.nc") for case in cases]
        table = study.run_batch(cases, str(tmp_path), str(tmp_path / f"{name}.csv"), files)
        dataset = study.aggregate_histories(cases, files, {"title": name})
        for case, path, row in zip(cases, files, table.to_dict("records"), strict=True):
            ran = _case_attribute(path)
            if name == "grid":
                stored = dataset.sel(start=case.coords["start"], stiffness_loss=case.coords["stiffness_loss"])
                zone = ran["bridge"]["damage"][0]
                assert zone["start"] == case.coords["start"] == row["start"] == float(stored.start)
                assert zone["stiffness_loss"] == case.coords["stiffness_loss"] == float(stored.stiffness_loss)
                # each axis says what it is, with the case schema's units of the key it varies
                assert dataset.start.attrs == {"units": "m", "long_name": "varied bridge.damage.0.start"}
                assert dataset.stiffness_loss.attrs["units"] == "1"
            else:
                stored = dataset.sel({"pass": case.coords["pass"]})
                expected = {
                    "body_mass": ran["vehicle"]["body_mass"],
                    "entry_speed": ran["motion"]["speed"],
                    "road_seed": ran["road"]["seed"],
                    "noise_seed": ran["measurement"]["seed"],
                }
                assert case.labels == expected
                assert {key: stored[key].item() for key in expected} == expected
                assert {key: row[key] for key in expected} == pytest.approx(expected, rel=1e-15)


def test_a_zero_stiffness_loss_is_exactly_the_healthy_deck(load):
    """The healthy state of a damage grid may be written as a zone that lost nothing: the run
    is then the undamaged deck's, bit for bit (no extra nodes, no changed element)."""
    zone = "bridge.damage=[{start: 5.75, end: 6.75, stiffness_loss: 0.0}]"
    healthy = vbi.simulate(load("drive-by-damage"))
    zero = vbi.simulate(load("drive-by-damage", zone))
    assert zero.attrs["case"] != healthy.attrs["case"]  # the zone is recorded
    assert set(zero.variables) == set(healthy.variables)
    for name, variable in healthy.variables.items():
        assert np.array_equal(zero[name].values, variable.values, equal_nan=variable.dtype.kind == "f"), name
    damaged = vbi.simulate(load("drive-by-damage", zone.replace("0.0}", "0.1}")))
    assert not np.array_equal(damaged.midspan_displacement.values, healthy.midspan_displacement.values)


def test_pass_signals_are_the_steps_nearest_each_position_on_the_deck(load):
    from vbi.simulation import run

    result = run(load("drive-by-damage"))
    signals = {"variables": ["measured_contact_point_response", "body_acceleration"], "positions": 100}
    sampled = study.pass_signals(result, signals)
    time, x = result.data["time"], result.data["contact_position"][:, 0]
    steps = np.searchsorted(time, sampled["sample_time"])
    assert_allclose(time[steps], sampled["sample_time"], rtol=0, atol=0)
    grid = (np.arange(100) + 0.5) / 100 * 25.0
    speed, step = result.data["speed"][0], time[1] - time[0]
    assert np.abs(x[steps] - grid).max() <= speed * step / 2 + 1e-9  # within half a step's travel
    assert result.data["on_deck"][steps, 0].all()
    assert_allclose(sampled["measured_contact_point_response"],
                    result.data["measured_contact_point_response"][steps, 0], rtol=0, atol=0)  # fmt: skip
    assert_allclose(sampled["body_acceleration"], result.data["body_acceleration"][steps], rtol=0, atol=0)


DRIVE_BY = yaml.safe_load((ROOT / ".test" / "config" / "config.yaml").read_text())["studies"][
    "drive_by_damage"
]


@pytest.fixture(scope="module")
def drive_by(tmp_path_factory):
    """The .test drive-by dataset (2 deck states x 3 passes), built as the workflow builds it."""
    directory = tmp_path_factory.mktemp("drive_by")
    config = {
        "cases_dir": str(ROOT / "config" / "cases"),
        "batch_size": 12,
        "studies": {"drive_by_damage": DRIVE_BY},
    }
    grid = study.Grid("drive_by_damage", DRIVE_BY, config["cases_dir"])
    study.check_study("drive_by_damage", DRIVE_BY, grid)
    size = study.batch_size_of(config, "drive_by_damage")
    tables, signals = [], []
    for index in range(grid.batch_count(size)):
        tables.append(str(directory / f"batch-{index}.csv"))
        signals.append(str(directory / f"batch-{index}.nc"))
        cases = study.batch_of(config, "drive_by_damage", index)
        study.run_batch(cases, str(directory), tables[-1], None, DRIVE_BY["signals"], signals[-1])
    path = directory / "results" / "drive_by_damage.nc"
    study.write_study(config, "drive_by_damage", tables, [], str(path), str(directory / "peaks.csv"), signals)
    return path, list(grid)


def test_a_drive_by_dataset_is_passes_by_positions_with_the_labels_of_what_ran(drive_by):
    path, cases = drive_by
    with xr.open_dataset(path) as ds:
        positions = DRIVE_BY["signals"]["positions"]
        for name in DRIVE_BY["signals"]["variables"]:
            assert ds[name].dims == ("pass", "position") and ds[name].shape == (len(cases), positions)
            assert np.isfinite(ds[name].values).all()
        assert_allclose(ds.position.values, (np.arange(positions) + 0.5) / positions)
        for name, variable in ds.variables.items():  # every variable and coordinate says what it is
            assert variable.attrs.get("units") and variable.attrs.get("long_name"), name
        assert ds.attrs["title"] == "vbi drive-by dataset drive_by_damage" and "X = " in ds.attrs["summary"]
        for case in cases:  # the labels are those of the case that ran
            one = ds.sel({"pass": case.coords["pass"]})
            ran = study.case_of(case, "unused")
            zones = [zone for zone in ran["bridge"]["damage"] if zone["stiffness_loss"] > 0]
            assert float(one.damage_severity) == (zones[0]["stiffness_loss"] if zones else 0.0)
            if zones:
                assert float(one.damage_location) == (zones[0]["start"] + zones[0]["end"]) / 2 / 25.0
            else:
                assert np.isnan(float(one.damage_location))
            assert float(one.entry_speed) == ran["motion"]["speed"] == case.labels["entry_speed"]
            assert (
                int(one.road_seed) == ran["road"]["seed"]
                and int(one.noise_seed) == ran["measurement"]["seed"]
            )
            assert str(one.road_class.values) == ran["road"]["class"] == "A"


def test_the_readme_lines_give_X_and_y_as_numpy_arrays(drive_by, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Drive-by datasets", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    path, cases = drive_by
    monkeypatch.chdir(path.parents[1])  # where results/drive_by_damage.nc is
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the README's own lines
    positions = DRIVE_BY["signals"]["positions"]
    assert isinstance(namespace["X"], np.ndarray) and namespace["X"].shape == (len(cases), positions)
    assert isinstance(namespace["y"], np.ndarray) and namespace["y"].shape == (len(cases), 2)
    assert set(namespace["y"][:, 1]) == {0.0, 0.3}
    namespace["ds"].close()


def test_check_study_refuses_signals_with_histories_and_drawn_speeds_that_never_arrive():
    cases_dir = str(ROOT / "config" / "cases")
    spec = {**DRIVE_BY, "keep_histories": True}
    with pytest.raises(vbi.CaseError, match=r"drive\.signals: .*keep_histories: false"):
        study.check_study("drive", spec, study.Grid("drive", spec, cases_dir))
    spec = {**DRIVE_BY, "signals": {"variables": ["bending_moment"], "positions": 8}}
    with pytest.raises(vbi.CaseError, match=r"drive\.signals\.variables: got 'bending_moment'"):
        study.check_study("drive", spec, study.Grid("drive", spec, cases_dir))
    # braking at -2 m/s^2 from 9.9-11 m/s stops after v^2 / 4 < 25 m below 10 m/s: only the slowest
    # draws of 100 passes never arrive; the probe of the smallest draw finds it
    speed = {"distribution": "uniform", "low": 9.9, "high": 11.0}
    sample = {**DRIVE_BY["sample"], "count": 50, "keys": {"motion.speed": speed}}
    spec = {**DRIVE_BY, "set": {**DRIVE_BY["set"], "motion.acceleration": -2.0}, "sample": sample}
    grid = study.Grid("drive", spec, cases_dir)
    speeds = grid.draws["motion.speed"]
    assert speeds[0] > 10.0 and speeds.min() < 10.0
    slowest = grid[int(np.argmin(speeds))].case_id
    with pytest.raises(vbi.CaseError, match=rf"{slowest}.*motion\.end_position: .*the vehicle stops"):
        study.check_study("drive", spec, grid)


def test_shared_profiles_too_short_for_a_rough_study_are_refused_before_anything_runs():
    """The roughness study rides 20 m of approach and ends with the front axle at 1.5 x 25 m: its
    road spans at least [-20 m - the wheelbase, 37.5 m]. A section ending at x = 30 m was a job
    failing a minute in with a traceback that named ``road``; now the config's keys are named."""
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    config["cases_dir"] = str(ROOT / "config" / "cases")
    config["results_dir"] = "results"
    grids = study.grids(config)
    for name, cases in grids.items():  # the shipped sections cover every study
        study.check_roughness(config, name, cases)
    config["roughness"].update(start=-40.0, length=70.0)
    covered = r"roughness: the shared profiles cover x = \[-40, 30\] m"
    with pytest.raises(vbi.CaseError, match=covered) as error:
        study.check_roughness(config, "roughness", grids["roughness"])
    reach = str(error.value).split("reads the road at x = [")[1].split("]")[0]
    low, high = (float(value) for value in reach.split(", "))
    assert low < -20.0 - 2.0 and 37.5 <= high < 37.5 + 0.2  # a wheelbase behind; one step's travel beyond
    assert "give roughness.start <= " in str(error.value) and "roughness.length >= 38" in str(error.value)
    config["roughness"].update(start=-10.0, length=120.0)  # the approach is not covered
    with pytest.raises(vbi.CaseError, match=r"give roughness.start <= -2[0-9]"):
        study.check_roughness(config, "roughness", grids["roughness"])
    # a config of its own (README, Adding a study) has the schema's defaults alone: no dx
    config["roughness"] = {"start": -40.0, "length": 120.0, "tracks": 2}
    for name, cases in grids.items():
        study.check_roughness(config, name, cases)
