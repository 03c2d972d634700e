"""The workflow's configuration (workflow/schemas/config.schema.yaml, config/*.yaml): each default
written once, and studies that expand to distinct cases in grid order."""

import itertools
import json

import pytest
import yaml
from data import CASES, ROOT
from snakemake.utils import validate

import vbi
from vbi import study
from vbi.case import load_case, road_defaults

SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"

#: The roughness keys the workflow shares with a case's road section -> the profile's attribute.
ROAD_KEYS = {"waviness": "waviness", "band": "band", "coherence": "rho_r", "track_spacing": "track_spacing",
             "dx": "dx"}  # fmt: skip


def validated(config: dict) -> dict:
    """``config`` as the workflow reads it: checked against its schema, defaults filled in (Snakefile)."""
    validate(config, str(SCHEMA))
    return config


def read_config(name: str) -> dict:
    return yaml.safe_load((ROOT / "config" / name).read_text())


def test_the_workflow_s_roughness_defaults_are_the_case_schema_s(tmp_path):
    properties = yaml.safe_load(SCHEMA.read_text())["properties"]["roughness"]["properties"]
    assert [key for key in ROAD_KEYS if "default" in properties[key]] == []  # written once: the case schema
    defaults = road_defaults()
    config = validated({"studies": {"s": {"base": "section4-bridge.yaml"}}})  # no roughness given
    profile = study.write_roughness("A", 1, config["roughness"], tmp_path / "A-1.nc")  # the workflow's job
    for key, attribute in ROAD_KEYS.items():
        expected = tuple(defaults[key]) if key == "band" else defaults[key]
        assert profile.attrs[attribute] == expected, key
    for name in ("config.yaml", "sweep.yaml"):  # the assumed band: the case schema's
        settings = validated(read_config(name))["roughness"]
        assert "band" not in settings, name
        profile = study.write_roughness("A", 1, settings, tmp_path / f"{name}.nc")
        assert profile.attrs["band"] == tuple(defaults["band"]), name


def test_a_study_s_batch_size_is_its_own_else_the_config_s_else_the_schema_s():
    default = yaml.safe_load(SCHEMA.read_text())["properties"]["batch_size"]["default"]
    studies = {
        "plain": {"base": "section4-bridge.yaml"},
        "own": {"base": "section4-bridge.yaml", "batch_size": 5},
    }
    config = validated({"studies": studies})
    assert study.batch_size_of(config, "plain") == default and study.batch_size_of(config, "own") == 5
    assert study.batch_size_of(validated({"studies": studies, "batch_size": 7}), "plain") == 7
    main = read_config("config.yaml")
    assert "batch_size" not in main  # the reproduction runs the schema's default, written there only
    assert study.batch_size_of(validated(main), "speed") == default


def test_no_two_cases_of_the_sweep_are_the_same_case():
    """The smooth road has no realisations: the sweep runs it once per other combination, at
    the first seed, and every rough class at each of its 15 seeds."""
    spec = read_config("sweep.yaml")["studies"]["sweep"]
    grid = study.Grid("sweep", spec, str(CASES))
    # what a case runs: its base, overrides and shared road realisation
    runs = {(case.base, frozenset(case.overrides), case.road) for case in grid}
    others = 11 * 4 * 3  # speeds x accelerations x damping ratios
    assert len(runs) == len(grid) == (1 + 4 * 15) * others == 8052
    smooth = [case for case in grid if case.coords["road_class"] == "smooth"]
    assert len(smooth) == others and {case.coords["realisation"] for case in smooth} == {1}
    # the validated cases of the small sweep of .test, whole
    small = yaml.safe_load((ROOT / ".test" / "config" / "sweep.yaml").read_text())["studies"]["sweep"]
    cases = study.Grid("sweep", small, str(CASES))
    ran = {
        (json.dumps(load_case(case.base, list(case.overrides)), sort_keys=True), case.road) for case in cases
    }
    assert len(ran) == len(cases) == (1 + 2) * 5 * 2


VARY_ORDERS = [
    {"road.class": ["smooth", "A", "B"], "road.seed": [1, 2, 3], "motion.speed": [10.0, 20.0]},
    {"motion.speed": [10.0, 20.0], "road.class": ["A", "smooth", "C"], "motion.acceleration": [0.0, 1.0],
     "road.seed": {"first": 4, "count": 3}},
    {"road.seed": [1, 2, 3], "motion.speed": [10.0, 20.0], "road.class": ["smooth", "A"]},
    {"road.class": ["A", "B"], "road.seed": [1, 2], "motion.speed": [10.0, 20.0]},
]  # fmt: skip


@pytest.mark.parametrize("vary", VARY_ORDERS)
def test_a_grid_lists_its_cases_in_grid_order_with_the_smooth_road_at_its_first_seed(vary):
    """Whatever the order of the varied keys: the product of their values in order (the last
    fastest), less the smooth road's positions at any seed but the first; each batch's roads and
    the probes of check_study (each value's first case) found from the indices alone."""
    grid = study.Grid("demo", {"base": "section4-bridge.yaml", "vary": vary}, str(CASES))
    values = {key: study.grid_values(key, spec) for key, spec in vary.items()}
    first_seed = values["road.seed"][0]
    expected = [
        {study.dimension_name(key): value for key, value in zip(values, combination, strict=True)}
        for combination in itertools.product(*values.values())
    ]
    expected = [c for c in expected if c["road_class"] != "smooth" or c["realisation"] == first_seed]
    cases = list(grid)
    assert [case.coords for case in cases] == expected
    assert [case.case_id for case in cases] == [f"demo-{index:04d}" for index in range(len(expected))]
    for batch in range(grid.batch_count(4)):
        roads = sorted({case.road_file("r") for case in grid.batch(batch, 4) if case.road})
        assert grid.batch_road_files("r", batch, 4) == roads
    layout = grid.layout
    for axis, (key, options) in enumerate(values.items()):
        for index, value in enumerate(options):
            first = next(i for i, c in enumerate(expected) if c[study.dimension_name(key)] == value)
            assert layout.first_with(axis, index) == first


def test_varying_the_seed_of_the_smooth_road_alone_is_refused():
    spec = {"base": "section4-bridge.yaml", "set": {"road.class": "smooth"}, "vary": {"road.seed": [1, 2]}}
    with pytest.raises(
        vbi.CaseError, match=r"studies\.demo\.vary\.road\.seed: the smooth road has no realisations"
    ):
        study.Grid("demo", spec, str(CASES))


@pytest.mark.parametrize(("road_class", "damping"), [("C", 0.025), ("D", 0.05)])
def test_the_sweep_s_peaks_are_converged_at_its_settings_on_its_hardest_corner(tmp_path, road_class, damping):
    """The sweep runs at the automatic time step (1 ms). At 120 km/h and +3 m/s^2 on the
    roughest roads every peak of its table is within 1 % of a run at a tenth of the step on
    twice the mesh (the hinge reaction, as the issue asks, within 2 %), but the deck's
    acceleration, within 1.5 % (the road's dynamic forces reach above the deck's acceleration
    band). At the case file's 5 ms the deck acceleration is more than 15 % off here."""
    import numpy as np

    config = validated(read_config("sweep.yaml"))
    grid = study.Grid("sweep", config["studies"]["sweep"], str(CASES))
    corner = next(
        case
        for case in grid
        if case.coords["road_class"] == road_class
        and case.coords["entry_speed"] == max(c.coords["entry_speed"] for c in grid[:200])
        and (case.coords["acceleration"], case.coords["damping_ratio"]) == (3.0, damping)
    )
    study.write_roughness(*corner.road, config["roughness"], corner.road_file(str(tmp_path)))
    case = study.case_of(corner, str(tmp_path))
    default = vbi.simulate(case)
    assert json.loads(default.attrs["case"])["solver"]["time_step"] == 0.001
    fine = vbi.simulate(vbi.load_case(case, ["solver.time_step=0.0001", "bridge.elements=100"]))
    coarse = vbi.simulate(vbi.load_case(case, ["solver.time_step=0.005"]))
    at_default, converged, at_5ms = (study.peaks(run) for run in (default, fine, coarse))
    tolerances = {
        "max_abs_midspan_acceleration": 0.015,
        "max_hinge_reaction": 0.02,
        "min_hinge_reaction": 0.02,
    }
    for name, value in converged.items():
        if isinstance(value, bool):
            assert at_default[name] == value, name
        else:
            # the airborne time counts whole steps: within one at each end of a hop
            atol = 2 * 0.001 if name == "max_airborne_time" else 1e-9
            np.testing.assert_allclose(
                at_default[name], value, rtol=tolerances.get(name, 0.01), atol=atol, err_msg=name
            )
    acceleration = "max_abs_midspan_acceleration"
    assert abs(at_5ms[acceleration] / converged[acceleration] - 1) > 0.15  # what the 5 ms gave
