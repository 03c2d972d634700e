"""Several vehicles on one deck (vbi.traffic): linearity, the shorthand, direction, bad input."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import vbi
import vbi.simulation
from vbi.cli import main
from vbi.road import VbiWarning

ROOT_CASES = Path(__file__).resolve().parents[1] / "config" / "cases"

FORCE_CASE = {
    "bridge": {"span": 25.0, "elastic_modulus": 2.87e9, "second_moment_of_area": 2.9,
               "mass_per_length": 2303.0, "damping_ratio": 0.025},
    "tyres": {"longitudinal_forces": "off"},
    "solver": {"time_step": 0.005, "end_time": 3.0},
}  # fmt: skip
HL93 = {
    "label": "hl93",
    "vehicle": {"preset": "aashto_hl93_truck"},
    "motion": {"speed": 20.0, "start_position": -3.0},
}
TANDEM = {
    "label": "tandem",
    "vehicle": {"preset": "en1991_lm1_tandem"},
    "motion": {"speed": 15.0, "acceleration": 1.0, "direction": "backward", "start_position": -5.0},
}


def _without_vehicles(case):
    return {key: value for key, value in case.items() if key not in ("vehicle", "motion")}


def _traffic(*entries, **sections):
    return {**FORCE_CASE, **sections, "vehicles": list(entries)}


@pytest.mark.parametrize("second", [TANDEM, {**TANDEM, "motion": {"speed": 15.0, "start_position": -20.0}}])
def test_two_moving_forces_on_the_deck_equal_the_sum_of_their_separate_runs(second):
    both = vbi.simulate(_traffic(HL93, second))
    alone = [vbi.simulate(_traffic(entry)) for entry in (HL93, second)]
    assert both.time.size == alone[0].time.size == alone[1].time.size  # end_time fixes the grid
    for name in (
        "midspan_displacement",
        "midspan_acceleration",
        "support_vertical_reaction",
        "bending_moment",
    ):
        total = alone[0][name].values + alone[1][name].values
        peak = np.max(np.abs(both[name].values))
        assert np.max(np.abs(both[name].values - total)) <= 1e-9 * peak, name
    # the two vehicles meet on the deck: each one's loads are on it at some common step
    on = both.on_deck.values
    assert (on[:, :3].any(axis=1) & on[:, 3:].any(axis=1)).any()


def test_one_vehicle_in_the_list_equals_the_shorthand(load):
    shorthand = load("section4-bridge", "motion.acceleration=2.5")
    listed = _without_vehicles(shorthand)
    listed["vehicles"] = [
        {"label": "car", "vehicle": {"preset": "yu2018_car"}, "motion": shorthand["motion"]}
    ]
    a, b = vbi.simulate(shorthand), vbi.simulate(listed)
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        assert_array_equal(a[name].values, b[name].values, err_msg=name)
        assert a[name].dims == b[name].dims
    assert list(b.contact_label.values) == [f"car.{label}" for label in a.contact_label.values]
    assert list(b.contact_vehicle.values) == ["car"] * 4
    assert b.attrs["vehicle_model"] == "car: full_car"


def test_a_backward_vehicle_mirrors_the_forward_run_on_a_symmetric_deck(load):
    forward = vbi.simulate(load("section4-bridge", "motion.acceleration=2.5"))
    backward = vbi.simulate(load("section4-bridge", "motion.acceleration=2.5", "motion.direction=backward"))
    for name in ("midspan_displacement", "midspan_acceleration", "body_acceleration", "body_pitch"):
        peak = np.max(np.abs(forward[name].values))
        assert np.max(np.abs(forward[name].values - backward[name].values)) <= 1e-8 * peak, name
    reactions = forward.support_vertical_reaction.values
    assert_allclose(
        backward.support_vertical_reaction.values, reactions[:, ::-1], atol=1e-9 * np.abs(reactions).max()
    )
    assert_allclose(backward.x_front.values, 25.0 - forward.x_front.values, atol=1e-12)
    # entering at x = L, its rear axle is behind it at larger x
    assert_allclose(backward.contact_position.values[0], 25.0 + 3.35 * np.array([0, 0, 1, 1]), atol=1e-12)
    # the deck is pushed along +x by a car accelerating towards x = 0: the hinge at x = 0 pulls back
    steady = (backward.x_over_L.values < 0.7) & (backward.x_over_L.values > 0.3)
    assert (
        np.median(backward.hinge_horizontal_reaction.values[steady])
        < 0
        < np.median(
            forward.hinge_horizontal_reaction.values[
                (forward.x_over_L.values > 0.3) & (forward.x_over_L.values < 0.7)
            ]
        )
    )


def test_several_vehicles_gain_a_vehicle_dimension_and_name_themselves():
    result = vbi.simulate(_traffic(HL93, TANDEM))
    assert list(result.vehicle_label.values) == ["hl93", "tandem"]
    assert result.body_acceleration.dims == ("time", "vehicle")
    assert result.x_front.dims == ("time", "vehicle")
    assert list(result.contact_vehicle.values) == ["hl93"] * 3 + ["tandem"] * 2
    assert result.contact_label.values[3] == "tandem.axle_1"
    assert np.isnan(result.body_acceleration.values).all()  # moving forces have no body
    limits = json.loads(result.attrs["friction_limits"])
    assert set(limits) == {"hl93", "tandem"} and len(result.attrs["friction_limit_braking"]) == 2
    # each front axle starts where its motion says, along its own direction
    t0 = np.flatnonzero(result.time.values == 0.0)[0]
    assert_allclose(result.x_front.values[t0], [-3.0, 25.0 + 5.0])
    assert_allclose(result.speed.values[-1], [20.0, 15.0 + 1.0 * 3.0])


def test_the_run_ends_when_every_vehicle_has_reached_its_end_position():
    slow = {**HL93, "label": "slow", "motion": {"speed": 10.0, "end_position": 1.2, "start_position": -20.0}}
    result = vbi.simulate({**_traffic(HL93, slow), "solver": {"time_step": 0.005}})
    end = (1.2 * 25.0 + 20.0) / 10.0  # the slower vehicle decides
    assert result.time.values[-1] == pytest.approx(end, abs=0.005)


def test_a_vehicle_already_on_the_deck_at_t_0_started_before_it():
    on_deck = {**HL93, "motion": {"speed": 20.0, "start_position": 12.0}}
    with warnings.catch_warnings():
        warnings.simplefilter("error", VbiWarning)
        result = vbi.simulate(_traffic(on_deck, road={"profile": "smooth", "approach_length": 4.0}))
    # the run starts with the vehicle approach_length before the deck: at t = -(12 + 4) / 20
    assert result.time.values[0] == pytest.approx(-0.8)
    assert result.x_front.values[0] == pytest.approx(-4.0)
    assert not result.on_deck.values[0].any()


@pytest.mark.parametrize(
    ("entries", "message"),
    [
        ([HL93, HL93], "vehicles: label(s) hl93 used more than once"),
        (
            [{**HL93, "vehicle": {"preset": "no_such_truck"}}],
            "vehicles.0.vehicle.preset: got 'no_such_truck'",
        ),
        (
            [{**HL93, "vehicle": {"preset": "aashto_hl93_truck", "body_mass": 1.0}}],
            "unknown key(s) body_mass",
        ),
        (
            [HL93, {**HL93, "label": "second", "motion": {"speed": 20.0, "start_position": -5.0}}],
            "overlaps vehicle hl93",
        ),
        ([{**HL93, "tyres": {"braking_split": [0.5, 0.5]}}], "expected 3 share(s)"),
    ],
)
def test_bad_traffic_is_refused_with_the_key_exit_2_and_no_output(tmp_path, capsys, entries, message):
    case = _traffic(*entries)
    with pytest.raises(vbi.CaseError) as error:
        vbi.load_case(case)
    assert message in str(error.value)
    path = tmp_path / "case.yaml"
    path.write_text(json.dumps(case))  # JSON is YAML
    out = tmp_path / "out.nc"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["run", str(path), "-o", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == [path]


def test_vehicles_and_the_shorthand_together_are_refused(load):
    case = load("section4-bridge")
    case["vehicles"] = [HL93]
    with pytest.raises(vbi.CaseError, match="either vehicles .* or vehicle and motion"):
        vbi.load_case(case)


def test_each_vehicle_has_its_own_tyres_and_air(load):
    base = load("section4-bridge", "motion.acceleration=2.5")
    car = {"label": "car", "vehicle": {"preset": "yu2018_car"}, "motion": base["motion"]}
    grippy = {**car, "label": "grippy", "tyres": {"friction_coefficient": 1.2}, "motion": {**base["motion"],
              "lateral_offset": -3.5}}  # fmt: skip
    result = vbi.simulate({**_without_vehicles(base), "vehicles": [car, grippy]})
    limits = json.loads(result.attrs["friction_limits"])
    assert limits["grippy"]["acceleration"] > limits["car"]["acceleration"]
    case = json.loads(result.attrs["case"])
    assert case["vehicles"][1]["tyres"]["friction_coefficient"] == 1.2
    assert case["vehicles"][1]["tyres"]["braking_split"] == 0.64  # the case-level value under its own
    # the same car on two lanes of a smooth road: the same forces
    force = result.contact_force.values
    assert_allclose(force[:, :4], force[:, 4:], rtol=1e-12)


def test_limits_of_a_vehicles_list_are_given_per_vehicle(tmp_path, capsys, load):
    base = load("section4-bridge")
    car = {"label": "car", "vehicle": {"preset": "yu2018_car"}, "motion": base["motion"]}
    truck = {"label": "truck", "vehicle": {"preset": "vbi2d_tractor_semitrailer"},
             "motion": {"speed": 25.0, "direction": "backward", "lateral_offset": -3.5}}  # fmt: skip
    path = tmp_path / "traffic.yaml"
    path.write_text(json.dumps({**_without_vehicles(base), "vehicles": [car, truck]}))
    assert main(["limits", str(path), "--json"]) == 0
    limits = json.loads(capsys.readouterr().out)
    assert set(limits) == {"car", "truck"}
    assert limits["car"]["braking"] == pytest.approx(vbi.simulation.friction_limits(base)["braking"])
    assert limits["truck"]["speed"] == 25.0


def test_runs_that_share_vehicles_share_their_models_and_a_changed_vehicle_is_rebuilt():
    """traffic_from_case keeps vehicle models by the text of their sections: cases with the same
    vehicles share the (frozen) models, whatever their motion; a changed vehicle is built anew;
    what is kept on a model or participant is handed out as copies."""
    from vbi import traffic

    case = vbi.load_case(ROOT_CASES / "section4-bridge.yaml")
    same = vbi.load_case(ROOT_CASES / "section4-bridge.yaml", ["bridge.damping_ratio=0.05"])
    heavier = vbi.load_case(ROOT_CASES / "section4-bridge.yaml", ["vehicle.body_mass=6000"])
    faster = vbi.load_case(ROOT_CASES / "section4-bridge.yaml", ["motion.speed=20"])
    first, second, third = (traffic.traffic_from_case(c, 25.0) for c in (case, same, faster))
    assert first.vehicle is second.vehicle is third.vehicle
    assert first.participants[0].model is third.participants[0].model
    assert third.participants[0].motion.speed == 20.0  # the motion is each case's own
    other = traffic.traffic_from_case(heavier, 25.0)
    assert other.vehicle is not first.vehicle and other.vehicle.total_mass > first.vehicle.total_mass
    limits = traffic.friction_limits(first.participants[0])
    limits["braking"] = 0.0
    assert traffic.friction_limits(first.participants[0])["braking"] > 0.0
    frequencies = first.participants[0].model.natural_frequencies()
    frequencies[:] = 0.0
    assert first.participants[0].model.natural_frequencies().min() > 0.0


def test_a_run_too_long_to_fit_in_memory_is_refused_before_anything_is_allocated(load, tmp_path, capsys):
    """1.5 s at 1e-9 s is 1.5e9 steps, 1.4 TB at the floor of 1 kB a step: the run was killed by
    the system at 24 GB, taking the machine's memory with it. Now it is refused up front."""
    with pytest.raises(vbi.case.CaseError, match=r"solver.time_step = 1e-09 s .* 1,500,000,000 steps"):
        vbi.simulate(load("quarter-car", "solver.time_step=1e-9"))
    with pytest.raises(vbi.case.CaseError, match="exceeds this machine's"):
        vbi.simulate(load("quarter-car", "solver.end_time=1e9"))
    output = tmp_path / "out.nc"
    quarter_car = Path(__file__).resolve().parents[1] / "config" / "cases" / "quarter-car.yaml"
    assert main(["run", str(quarter_car), "-o", str(output), "--set", "solver.time_step=1e-9"]) == 2
    assert "choose a larger solver.time_step" in capsys.readouterr().err and not output.exists()
