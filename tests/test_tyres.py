"""Longitudinal tyre forces, friction limits and the hinge reaction they cause."""

import json

import numpy as np
from numpy.testing import assert_allclose

import vbi
from vbi.cli import main
from vbi.tyres import longitudinal_forces


def test_section4_friction_limits_at_60_kmh(load, capsys, case_path):
    case = load("section4-bridge")
    assert_allclose(case["motion"]["speed"] * 3.6, 60.0, rtol=1e-7)
    assert main(["limits", str(case_path("section4-bridge")), "--json"]) == 0
    limits = json.loads(capsys.readouterr().out)
    # paper section 4: 2.8 m/s^2 accelerating (eq. 25) and 8.0 m/s^2 braking (eq. 21)
    assert round(limits["acceleration"], 2) == 2.80
    assert round(limits["braking"], 2) == 8.00
    result = vbi.simulate(case)
    assert_allclose(result.attrs["friction_limit_acceleration"], limits["acceleration"])
    assert_allclose(result.attrs["friction_limit_braking"], limits["braking"])


def test_braking_split_and_rolling_resistance_follow_section_2_3():
    normal = np.array([[17000.0, 17000.0, 11000.0, 11000.0]] * 2)
    front = np.array([True, True, False, False])
    mass, drag = 5750.0, np.array([800.0, 800.0])
    force, saturated = longitudinal_forces(
        "model", normal, front, np.array([16.0, 16.0]), np.array([-2.0, 1.0]), drag, mass, 0.8, 0.64, 0.014
    )
    braking_total = mass * -2.0 + 800.0
    assert_allclose(force[0, :2], 0.64 * braking_total / 2)  # eq. (16a)
    assert_allclose(force[0, 2:], 0.36 * braking_total / 2)  # eq. (16b)
    f_r = 0.014 * (1 + (16.0 * 3.6) ** 2 / 19400)  # eq. (18)
    assert_allclose(force[1, :2], -f_r * 17000.0)  # eq. (17)
    assert_allclose(force[1, 2:], (mass * 1.0 + 800.0 + 2 * f_r * 17000.0) / 2)  # eq. (19)
    assert_allclose(force.sum(axis=1), mass * np.array([-2.0, 1.0]) + drag)  # the balance holds
    assert not saturated.any()


def test_friction_caps_each_wheel_and_flags_it():
    normal = np.array([[17000.0, 17000.0, 1000.0, 11000.0]])
    force, saturated = longitudinal_forces(
        "model", normal, np.array([True, True, False, False]), np.array([16.0]), np.array([2.0]),
        np.array([0.0]), 5750.0, 0.8, 0.64, 0.014,
    )  # fmt: skip
    assert force[0, 2] == 0.8 * 1000.0 and saturated[0, 2] and not saturated[0, 3]


def test_saturated_braking_puts_every_wheel_at_mu_n(load):
    result = vbi.simulate(load("yang-wu-braking"))
    moving = result.speed > 0
    assert_allclose(
        result.contact_longitudinal_force.where(moving, drop=True),
        -0.3 * result.contact_force.where(moving, drop=True),
        rtol=1e-12,
    )
    assert result.hinge_horizontal_reaction.min() < 0  # braking on the deck pulls the hinge back


def test_slow_acceleration_reaction_balances_deck_forces(load):
    case = load(
        "section4-bridge", "motion.speed=1.0", "motion.acceleration=0.05", "bridge.damping_ratio=0.05",
        "motion.end_position=1.2", "solver.time_step=0.01",
    )  # fmt: skip
    result = vbi.simulate(case)
    on = result.on_deck.values
    deck_force = -(result.contact_longitudinal_force.values * on).sum(axis=1)
    steady = (result.x_over_L > 0.3).values & (result.x_over_L < 0.9).values
    # quasi-static: the hinge carries minus the sum of the longitudinal forces on the deck
    assert_allclose(result.hinge_horizontal_reaction.values[steady], -deck_force[steady], rtol=0.01)
    assert result.hinge_horizontal_reaction.values[steady].min() > 0  # accelerating pushes it forward


def test_hinge_reaction_reaches_order_of_20_kn_at_3_m_s2(load):
    result = vbi.simulate(load("section4-bridge", "motion.acceleration=3.0"))
    # paper section 4.2, Fig. 13: about 20 kN
    assert 10e3 < result.hinge_horizontal_reaction.max() < 40e3


def test_saturation_is_reported_with_wheel_and_time(load, tmp_path, capsys, case_path):
    args = ["--set", "motion.acceleration=3.0", "--set", "vehicle.pitch_coupling=false"]
    output = tmp_path / "out.nc"
    assert main(["run", str(case_path("section4-bridge")), "-o", str(output), *args]) == 0
    err = capsys.readouterr().err
    assert "warning: wheel saturation" in err and "rear_left" in err
    result = vbi.simulate(load("section4-bridge", "motion.acceleration=3.0", "vehicle.pitch_coupling=false"))
    assert result.saturated.sel(contact=2).any() and not result.saturated.sel(contact=0).any()
    assert result.attrs["saturation"].startswith("friction limit reached first at rear_left at t = ")


def test_lift_off_is_detected_and_reported(load, tmp_path, capsys, case_path):
    overrides = ["motion.acceleration=-7.5", "vehicle.cg_height=2.0", "motion.speed=30"]
    result = vbi.simulate(load("section4-bridge", *overrides))
    assert (result.contact_force.values < 0).any()
    assert "rear" in result.attrs["lift_off"] and "t = " in result.attrs["lift_off"]
    argv = ["run", str(case_path("section4-bridge")), "-o", str(tmp_path / "o.nc")]
    for item in overrides:
        argv += ["--set", item]
    assert main(argv) == 0
    assert "warning: tyre lift-off" in capsys.readouterr().err
