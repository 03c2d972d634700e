"""Longitudinal tyre forces, friction limits and the hinge reaction they cause."""

import json

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal

import vbi
from vbi.cli import main
from vbi.tyres import braking_shares, longitudinal_forces, traction_shares
from vbi.vehicle import GRAVITY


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
    axle, driven = np.array([0, 0, 1, 1]), np.array([False, False, True, True])
    mass, drag = 5750.0, np.array([800.0, 800.0])
    shares = braking_shares(normal[0], axle, 0.64), traction_shares(normal[0], driven)
    force, saturated = longitudinal_forces(
        "model", normal, *shares, np.array([16.0, 16.0]), np.array([-2.0, 1.0]), drag, mass, 0.8, 0.014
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
    static = np.array([17000.0, 17000.0, 11000.0, 11000.0])
    shares = braking_shares(static, np.array([0, 0, 1, 1]), 0.64)
    shares = shares, traction_shares(static, np.array([False, False, True, True]))
    force, saturated = longitudinal_forces(
        "model", normal, *shares, np.array([16.0]), np.array([2.0]), np.array([0.0]), 5750.0, 0.8, 0.014
    )
    assert force[0, 2] == 0.8 * 1000.0 and saturated[0, 2] and not saturated[0, 3]


def test_the_compiled_law_gives_eqs_15_to_24_as_array_operations_give_them():
    # the law as whole-array numpy operations (a second implementation), on random loads,
    # speeds and accelerations that take every branch: braking, driving, rolling, capped,
    # stopped, flying (0 and -0) and pulled (negative) wheels; four contacts sum exactly
    rng = np.random.default_rng(7)
    normal = rng.normal(15e3, 12e3, (400, 4))
    normal[rng.random(normal.shape) < 0.1] = 0.0
    normal[rng.random(normal.shape) < 0.05] = -0.0
    speed = np.where(rng.random(400) < 0.1, 0.0, rng.uniform(0.0, 40.0, 400))
    acceleration, drag = rng.normal(0.0, 5.0, 400), rng.uniform(0.0, 900.0, 400)
    static = np.array([17000.0, 17000.0, 11000.0, 11000.0])
    braking = braking_shares(static, np.array([0, 0, 1, 1]), 0.64)
    traction = traction_shares(static, np.array([False, False, True, True]))
    mass, mu, f0 = 5750.0, 0.8, 0.014
    force, saturated = longitudinal_forces(
        "model", normal, braking, traction, speed, acceleration, drag, mass, mu, f0
    )
    required = (mass * acceleration + drag)[:, None]  # eq. (15)
    rolling = np.where(traction == 0.0, f0 * (1.0 + (speed * 3.6) ** 2 / 19400.0)[:, None] * normal, 0.0)
    driving = (required + rolling.sum(axis=1, keepdims=True)) * traction - rolling  # eqs. (17), (19)
    commanded = np.where(speed[:, None] > 0.0, np.where(required < 0.0, required * braking, driving), 0.0)
    cap = mu * np.maximum(normal, 0.0)
    expected = np.clip(commanded, -cap, cap)  # eqs. (20), (22), (24)
    assert np.array_equal(force, expected) and np.array_equal(np.signbit(force), np.signbit(expected))
    assert_array_equal(saturated, (np.abs(commanded) > cap) & (normal > 0.0))
    assert saturated.any() and not saturated.all()
    normal[3, 2] = np.nan  # a diverged run's load shows in its forces, as numpy's would show it
    assert np.isnan(
        longitudinal_forces("model", normal, braking, traction, speed, acceleration, drag, mass, mu, f0)[0][
            3, 2
        ]
    )


def test_braking_shares_on_more_axles_follow_the_static_axle_loads():
    static = np.array([30e3, 30e3, 60e3, 60e3, 90e3])  # a steer axle of two wheels, then three axles
    axle = np.array([0, 0, 1, 2, 3])
    by_load = braking_shares(static, axle, None)
    assert_allclose(by_load, static / static.sum())
    beta = braking_shares(static, axle, 0.2)
    assert_allclose(beta[:2], [0.1, 0.1])  # the front axle's beta, shared by its wheels
    assert_allclose(beta[2:], 0.8 * np.array([60, 60, 90]) / 210)  # the rest by static load
    assert_allclose(braking_shares(static, axle, [0.1, 0.2, 0.3, 0.4]), [0.05, 0.05, 0.2, 0.3, 0.4])
    assert_allclose(braking_shares(static, axle, "auto"), by_load)  # more than two axles: by load
    two = braking_shares(np.array([9e3, 9e3, 6e3, 6e3]), np.array([0, 0, 1, 1]), "auto")
    assert_allclose(two, [0.32, 0.32, 0.18, 0.18])  # two axles: the paper's beta = 0.64
    assert_allclose(traction_shares(static, axle >= 2), [0, 0, 0, 0.4, 0.6])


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


def test_hinge_reaction_at_3_m_s2_carries_the_vehicle_s_inertia_and_drag(load):
    result = vbi.simulate(load("section4-bridge", "motion.acceleration=3.0"))
    # paper section 4.2, Fig. 13: about 20 kN. Closed form while both axles are on the deck
    # (wheelbase a + b < x_front < L): the tyres supply F = m ax + Fd to the vehicle (eq. 15; the
    # front wheels' rolling resistance -fR N is added back by the rear, eq. 19, so it cancels),
    # the deck gets -F and the hinge, the only support that holds the deck horizontally, +F.
    mb, mw, a, b, h, mu, f0 = 5000.0, 187.5, 1.20, 2.15, 0.50, 0.823, 0.014  # section4-bridge.yaml
    v0, ax, span, m = 16.6666667, 3.0, 25.0, 5000.0 + 4 * 187.5
    t = result.time.values
    x_front, speed = v0 * t + ax * t**2 / 2, v0 + ax * t
    both = (x_front > a + b) & (x_front < span)
    drag = 0.5 * 1.225 * 0.8 * 6.0 * speed**2  # eq. (4), rho Cd Ax of section 4
    required = m * ax + drag
    # no wheel is at its friction limit there: the rear axle, loaded by the pitch balance
    # m_b h ax + Fd h = dN (a + b) of eq. (3), can give mu N_rear more than it must supply
    transfer = h * (mb * ax + drag) / (a + b)
    rear_load = 2 * mw * GRAVITY + mb * GRAVITY * a / (a + b) + transfer
    front_load = 2 * mw * GRAVITY + mb * GRAVITY * b / (a + b) - transfer
    rolling = f0 * (1 + (3.6 * speed) ** 2 / 19400)  # eq. (18)
    assert np.all((required + rolling * front_load < mu * rear_load)[both])
    assert not result.saturated.values[both].any()
    # the mean over the ~1 s window: the deck's axial vibration (first mode 10.7 Hz) that the rear
    # axle's arrival sets off averages out over its ~11 periods; the body's pitch and bounce only
    # move load between the tyres, whose longitudinal forces still sum to F: 1 % covers both
    reaction = result.hinge_horizontal_reaction.values
    assert_allclose(reaction[both].mean(), required[both].mean(), rtol=0.01)
    # a load set on a linear structure at rest gives at most twice its static response
    assert required[both].min() < reaction.max() < 2 * required[both].max()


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
    linear = vbi.simulate(load("section4-bridge", *overrides, "tyres.contact=linear"))
    assert (linear.contact_force.values < 0).any() and not linear.airborne.any()
    assert "rear" in linear.attrs["lift_off"] and "t = " in linear.attrs["lift_off"]
    result = vbi.simulate(load("section4-bridge", *overrides))  # unilateral: the rear wheels fly
    assert result.contact_force.values.min() >= 0.0
    flying = result.airborne.values
    assert flying[:, 2:].any() and not flying[:, :2].any()
    assert_allclose(result.contact_force.values[flying], 0.0, atol=1e-6)
    assert_allclose(result.contact_longitudinal_force.values[flying], 0.0, atol=1e-9)  # nothing transmitted
    dt = float(result.time[1] - result.time[0])
    assert_allclose(result.attrs["airborne_time"], flying.sum(axis=0) * dt)
    assert "rear" in result.attrs["lift_off"] and "airborne" in result.attrs["lift_off"]
    argv = ["run", str(case_path("section4-bridge")), "-o", str(tmp_path / "o.nc")]
    for item in overrides:
        argv += ["--set", item]
    assert main(argv) == 0
    assert "warning: tyre lift-off" in capsys.readouterr().err


# --- unilateral contact: wheels that leave the road and land again ---------------------------


#: The section-4 deck (config/cases/section4-bridge.yaml) without damping.
DECK = {"span": 25.0, "elastic_modulus": 2.87e9, "second_moment_of_area": 2.90, "mass_per_length": 2303.0}


def _profile_file(path, x, elevation):
    """A one-track road profile file of ``elevation`` at ``x`` [m]."""
    from vbi import roughness

    profile = roughness.RoadProfile(x=x, elevation=elevation[None, :], track_offset=np.zeros(1), attrs={})
    roughness.write_profile(profile, path)
    return str(path)


def test_a_wheel_released_above_a_rigid_road_falls_freely_and_lands_at_the_closed_form_speed(tmp_path):
    mass, stiffness, drop, speed = 1000.0, 1.0e6, 0.05, 10.0
    x = np.arange(-12.0, 40.0, 0.001)
    step = -8.0  # on the rigid approach: the road drops by 5 cm, the deck is 8 m ahead
    road = _profile_file(tmp_path / "step.nc", x, np.where(x < step, 0.0, -drop))
    case = {
        "bridge": DECK,
        "vehicle": {"model": "sprung_mass", "mass": mass, "stiffness": stiffness},
        "motion": {"speed": speed, "end_position": 0.1},
        "road": {"profile": "file", "path": road, "approach_length": 10.0},
        "tyres": {"longitudinal_forces": "off"},
        "solver": {"time_step": 0.0005},
    }  # fmt: skip
    ds = vbi.simulate(case)
    t, z, flying = ds.time.values, ds.body_displacement.values, ds.airborne.values[:, 0]
    assert ds.contact_force.values.min() >= 0.0
    release = int(np.argmax(flying))  # the road falls away under the wheel at x = -8 m
    assert_allclose(ds.x_front.values[release], step, atol=speed * 0.0005)
    landing = release + int(np.argmin(flying[release:]))  # first step back in touch
    dt = 0.0005
    # in flight the wheel falls freely: z'' = -g (Newmark's average acceleration is exact here)
    assert_allclose(np.diff(z[release : landing - 1], 2) / dt**2, -9.81, rtol=1e-6)
    static = mass * 9.81 / stiffness  # it lands once its spring is no longer stretched
    fall_time = np.sqrt(2 * (drop - static) / 9.81)
    assert_allclose(t[landing] - t[release], fall_time, atol=2 * dt)
    landing_speed = -(z[landing - 1] - z[landing - 2]) / dt - 9.81 * dt / 2
    assert_allclose(landing_speed, np.sqrt(2 * 9.81 * (drop - static)), rtol=0.01)
    # undamped, the wheel bounces back to where it left (energy is conserved), and flies again
    second = landing + int(np.argmax(flying[landing:]))
    assert flying[second] and abs(z[second:].max()) < 0.005 * drop


QUARTER = {"model": "quarter_car", "body_mass": 500.0, "wheel_mass": 50.0, "suspension_stiffness": 2.0e4,
           "suspension_damping": 1.0e3, "tyre_stiffness": 2.0e5, "tyre_damping": 0.0}  # fmt: skip


def _harmonic_case(path, amplitude, contact, speed=20.0):
    """The quarter car on a rigid road rippled at its wheel-hop frequency (approach only)."""
    hop = np.sqrt((2.0e4 + 2.0e5) / 50.0) / (2 * np.pi)  # wheel on both springs [Hz]
    x = np.arange(-41.0, 30.0, 0.005)
    ripple = amplitude * np.sin(2 * np.pi * hop * (x + 40.0) / speed) * (x < 0.0) * (x > -40.0)
    road = _profile_file(path, x, ripple)
    return {
        "bridge": DECK,
        "vehicle": QUARTER,
        "motion": {"speed": speed, "end_position": 0.2},
        "road": {"profile": "file", "path": road, "approach_length": 40.0},
        "tyres": {"longitudinal_forces": "off", "contact": contact},
        "solver": {"time_step": 0.001},
    }  # fmt: skip


def test_wheel_hop_starts_exactly_where_the_linear_tyre_load_first_reaches_zero(tmp_path):
    # the linear model's load is N = W + F0(t) + A F1(t): two runs give F0 and F1, and so the
    # smallest ripple amplitude A* at which N reaches zero
    at_zero = vbi.simulate(_harmonic_case(tmp_path / "a0.nc", 0.0, "linear")).contact_force.values[:, 0]
    unit = vbi.simulate(_harmonic_case(tmp_path / "a1.nc", 1e-3, "linear")).contact_force.values[:, 0]
    per_metre = (unit - at_zero) / 1e-3
    pulling = per_metre < 0
    threshold = np.min(at_zero[pulling] / -per_metre[pulling])
    assert 1e-3 < threshold < 0.05  # near resonance a few millimetres of ripple lift the wheel
    below = _harmonic_case(tmp_path / "below.nc", 0.98 * threshold, "unilateral")
    held = vbi.simulate(below)
    assert not held.airborne.any()
    linear = vbi.simulate({**below, "tyres": {**below["tyres"], "contact": "linear"}})
    assert_array_equal(held.contact_force.values, linear.contact_force.values)  # identical without lift-off
    assert_array_equal(held.body_acceleration.values, linear.body_acceleration.values)
    hopping = vbi.simulate(_harmonic_case(tmp_path / "above.nc", 1.02 * threshold, "unilateral"))
    assert hopping.airborne.any() and hopping.contact_force.values.min() >= 0.0
    assert "airborne" in hopping.attrs["lift_off"] and hopping.attrs["airborne_time"][0] > 0
