"""The batched ensemble kernel: cases in lanes give what each gives alone, bit for bit."""

import warnings

import numpy as np
import pytest
import xarray as xr

import vbi
from vbi import ensemble, simulation, solver
from vbi.simulation import VbiWarning

#: A mixed batch on the section-4 deck (one damping: one deck, so one lane group of 11 cases,
#: more than LANES and of different lengths): speeds, accelerations, rough roads (two with wheel
#: hop), the paper's linear tyre, other vehicle parameters.
MIXED = [
    [],
    ["motion.speed=11.1111111"],
    ["motion.acceleration=-3.0"],
    ["motion.acceleration=3.0", "motion.speed=25.0"],
    ["motion.acceleration=2.5", "road.profile=iso8608", "road.class=C", "road.seed=108"],
    ["motion.acceleration=-7.5", "vehicle.cg_height=2.0", "motion.speed=30"],
    ["road.profile=iso8608", "road.class=B", "road.seed=3", "tyres.contact=linear"],
    ["vehicle.tyre_stiffness=2.0e6", "vehicle.suspension_damping=3.0e4"],
    ["vehicle.body_mass=8000.0", "motion.speed=30.0"],
    ["tyres.contact=linear", "motion.acceleration=1.5"],
    ["road.profile=iso8608", "road.class=D", "road.seed=11", "motion.speed=20.0"],
]


def _setups(load, batch):
    return [simulation.prepare_run(load("section4-bridge", *overrides)) for overrides in batch]


def test_lanes_give_each_case_what_the_one_case_kernel_gives_it_bit_for_bit(load):
    setups = _setups(load, MIXED)
    system, keep = setups[0].prepared.bending, setups[0].prepared.static_dofs
    assert all(s.prepared.bending is system for s in setups) and ensemble.lanes_apply(system)
    assert len(setups) > ensemble.LANES and len({s.motion.time.size for s in setups}) > 1
    problems = [(s.vehicle, s.contacts, s.forcing, s.unilateral) for s in setups]
    many = ensemble.solve_direct_many(system, problems, keep)
    flown = 0
    for problem, laned in zip(problems, many, strict=True):
        alone = solver.solve_direct(system, *problem, keep)
        for name in ("bridge", "vehicle", "spring_force", "airborne", "deck", "dofs"):
            np.testing.assert_array_equal(getattr(laned, name), getattr(alone, name), err_msg=name)
        flown += bool(alone.airborne.any())
    assert flown >= 2  # the unilateral contact's passes ran in lanes, per case


def test_a_short_batch_fills_its_lanes_and_keeps_only_its_own_cases(load):
    setups = _setups(load, MIXED[:3])
    system, keep = setups[0].prepared.bending, setups[0].prepared.static_dofs
    problems = [(s.vehicle, s.contacts, s.forcing, s.unilateral) for s in setups]
    many = ensemble.solve_direct_many(system, problems, keep)
    assert len(many) == 3
    for problem, laned in zip(problems, many, strict=True):
        alone = solver.solve_direct(system, *problem, keep)
        for name in ("bridge", "vehicle", "spring_force", "airborne", "deck", "dofs"):
            np.testing.assert_array_equal(getattr(laned, name), getattr(alone, name), err_msg=name)


def test_simulate_many_runs_direct_cases_in_lanes_and_returns_each_simulate_exactly(load, monkeypatch):
    cases = [load("section4-bridge", *overrides) for overrides in MIXED]
    cases += [
        load("section4-bridge", "bridge.damping_ratio=0.05"),  # another deck: its own group
        load("section4-bridge", "solver.method=modal"),  # not in lanes
        load("section4-bridge", "solver.time_step=null"),  # the automatic step
        load("traffic-continuous", "bridge.elements=10"),  # two vehicles, one block model
        load("section4-bridge-moving-force"),  # no vehicle DOFs: not in lanes
    ]
    laned, alone = [], []
    real, real_alone = ensemble.solve_direct_many, simulation._solve_vertical
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VbiWarning)
        singles = [vbi.simulate(case) for case in cases]
        monkeypatch.setattr(ensemble, "solve_direct_many", lambda *a: laned.append(len(a[1])) or real(*a))
        monkeypatch.setattr(simulation, "_solve_vertical", lambda *a: alone.append(a[0]) or real_alone(*a))
        batch = vbi.simulate_many(cases)
        table = vbi.simulate_many(cases, histories=False)
    assert sorted(laned) == sorted([1, 1, 1, 11] * 2)  # two passes over: 14 cases in lanes each
    # and the moving force; the peaks-only pass runs them in simulation.fastest_order
    assert sorted(case["solver"]["method"] for case in alone) == ["direct", "direct", "modal", "modal"]
    for single, many in zip(singles, batch, strict=True):
        del single.attrs["history"], many.attrs["history"]  # the time each was made
        xr.testing.assert_identical(single, many)
    for row, single in zip(table.to_dict("records"), singles, strict=True):
        expected = vbi.study.peaks(single)
        assert {key: row[key] for key in expected} == pytest.approx(expected, rel=0, abs=0, nan_ok=True)
    assert "lift-off" in table["warnings"][4] and table["warnings"][0] == "none"


def test_simulate_many_shows_each_cases_warnings_as_simulate_does(load):
    hop = load("section4-bridge", "motion.acceleration=-7.5", "vehicle.cg_height=2.0", "motion.speed=30")
    with pytest.warns(VbiWarning, match="lift-off"):
        vbi.simulate_many([load("section4-bridge"), hop])


def test_a_case_that_fails_is_raised_in_its_turn_after_the_cases_before_it(load, monkeypatch):
    cases = [load("section4-bridge"), load("section4-bridge", "motion.speed=20.0")]
    real = ensemble.solve_direct_many

    def second_fails(system, problems, keep):
        results = real(system, problems, keep)
        return [results[0], solver.ContactError("did not settle")]

    monkeypatch.setattr(ensemble, "solve_direct_many", second_fails)
    runs = simulation.run_many(cases)
    first, _ = next(runs)
    assert first.attrs["time_step_choice"].startswith("given")
    with pytest.raises(solver.ContactError, match="did not settle"):
        next(runs)


def test_a_group_whose_batched_solve_raises_or_warns_runs_one_by_one_with_the_same_numbers(load, monkeypatch):
    cases = [load("section4-bridge", *overrides) for overrides in MIXED[:4]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VbiWarning)
        singles = [vbi.simulate(case) for case in cases]

    def raises(*arguments):
        raise ZeroDivisionError("float division by zero")  # as a compiled kernel reports it

    def warns(*arguments):
        warnings.warn("overflow encountered", RuntimeWarning, stacklevel=2)
        return [None] * len(arguments[1])  # never read: the warning sends the group one by one

    for failing in (raises, warns):
        monkeypatch.setattr(ensemble, "solve_direct_many", failing)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            batch = vbi.simulate_many(cases)
        assert not [w for w in caught if w.category is RuntimeWarning]  # the group ran again alone
        for single, many in zip(singles, batch, strict=True):
            single.attrs.pop("history", None), many.attrs.pop("history")  # the time each was made
            xr.testing.assert_identical(single, many)


def test_peaks_only_cases_of_one_motion_share_its_setup_and_each_keeps_its_warnings(load, monkeypatch):
    # two motions, each on two roads and two deck dampings: run deck by deck and motion by motion
    # (simulation.fastest_order), the motion set-up is computed once per deck and motion
    # (simulation.MotionCache), and every case still gets what it gets alone, warnings included
    motions = [["motion.acceleration=2.5"], ["motion.speed=20.0"]]
    roads = [[], ["road.profile=iso8608", "road.class=C", "road.seed=108"]]
    cases = [
        load("section4-bridge", *motion, *road, f"bridge.damping_ratio={damping}")
        for motion in motions
        for road in roads
        for damping in (0.0, 0.05)
    ]
    computed = []
    real_moving, real_kinematics = simulation._moving, simulation.traffic.kinematics

    def counted(case, bridge):
        computed.append(case["motion"]["speed"])
        return real_moving(case, bridge)

    def warning(case, *arguments):
        warnings.warn(f"kinematics at {case['motion']['speed']:g} m/s", VbiWarning, stacklevel=2)
        return real_kinematics(case, *arguments)

    monkeypatch.setattr(simulation, "_moving", counted)
    monkeypatch.setattr(simulation.traffic, "kinematics", warning)
    table = vbi.simulate_many(cases, histories=False)
    assert len(computed) == 2 * len(motions)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        expected = [vbi.study.peaks(vbi.simulate(case)) for case in cases]
    assert len(computed) == 2 * len(motions) + len(cases)  # simulate alone shares nothing
    for row, peaks in zip(table.to_dict("records"), expected, strict=True):
        assert {key: row[key] for key in peaks} == pytest.approx(peaks, rel=0, abs=0, nan_ok=True)
    for flags, case in zip(table["warnings"], cases, strict=True):
        assert f"kinematics at {case['motion']['speed']:g} m/s" in flags
    assert sum("kinematics at" in str(w.message) for w in caught) == len(cases)


def test_fastest_order_puts_cases_of_one_deck_and_one_motion_together_in_input_order(load):
    # in a sweep's grid order the motions and dampings cycle fastest; run so, each lane group
    # would mix lengths (a short case idling while a long one runs on)
    grid = [
        (road, speed, damping)
        for road in ("smooth", "A", "B")
        for speed in (15.0, 25.0)
        for damping in (0.0, 0.05)
    ]
    cases = [
        load(
            "section4-bridge",
            *([] if road == "smooth" else ["road.profile=iso8608", f"road.class={road}", "road.seed=1"]),
            f"motion.speed={speed}",
            f"bridge.damping_ratio={damping}",
        )
        for road, speed, damping in grid
    ]
    order = simulation.fastest_order(cases)
    assert sorted(order) == list(range(len(cases)))
    runs = [grid[i][1:] for i in order]  # (speed, damping) in the order run
    groups = [key for i, key in enumerate(runs) if i == 0 or runs[i - 1] != key]
    assert len(groups) == len(set(runs)) == 4  # each (motion, deck) once, in one stretch
    for key in set(runs):  # each stretch keeps the input order (smooth, A, B)
        assert [grid[i][0] for i in order if grid[i][1:] == key] == ["smooth", "A", "B"]


def test_windows_keep_input_order_and_each_cases_own_warnings(load, monkeypatch):
    monkeypatch.setattr(simulation, "WINDOW", 3)  # seven cases: three windows, lanes split across them
    cases = [
        load("section4-bridge", "solver.time_step=0.01"),  # coarse: warned in its preparation
        load("section4-bridge", "solver.method=modal"),
        load("section4-bridge"),
        load("section4-bridge", *MIXED[4]),  # wheel hop
        load("section4-bridge-moving-force"),
        load("section4-bridge", "motion.speed=20.0"),
        load("section4-bridge", "solver.time_step=0.01", "motion.speed=20.0"),
    ]
    table = vbi.simulate_many(cases, histories=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VbiWarning)
        expected = [vbi.study.peaks(vbi.simulate(case)) for case in cases]
    for row, peaks in zip(table.to_dict("records"), expected, strict=True):
        assert {key: row[key] for key in peaks} == pytest.approx(peaks, rel=0, abs=0, nan_ok=True)
    flags = list(table["warnings"])
    assert "coarse" in flags[0] and "coarse" in flags[6] and "lift-off" in flags[3]
    assert all(flags[i] == "none" for i in (1, 2, 5)) and "coarse" not in flags[3]


def test_a_preparation_that_fails_is_raised_in_its_turn_after_its_warnings(load, monkeypatch):
    cases = [load("section4-bridge"), load("section4-bridge", "motion.speed=20.0")]
    real = simulation.prepare_run

    def second_fails(case, shared=None):
        if case["motion"]["speed"] == 20.0:
            warnings.warn("seen before the error", VbiWarning, stacklevel=2)
            raise ValueError("no deck for this case")
        return real(case, shared)

    monkeypatch.setattr(simulation, "prepare_run", second_fails)
    runs = simulation.run_many(cases)
    first, caught = next(runs)
    assert first.attrs["time_step_choice"].startswith("given") and caught == []
    with pytest.warns(VbiWarning, match="seen before the error"), pytest.raises(ValueError, match="no deck"):
        next(runs)


def test_simulate_many_warnings_obey_a_filter_by_module_as_simulate_s_do(load):
    hop = load("section4-bridge", *MIXED[4])
    for run in (vbi.simulate, lambda case: vbi.simulate_many([case])):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            warnings.filterwarnings("ignore", category=VbiWarning, module=r"vbi\.")
            run(hop)
        assert not [w for w in caught if issubclass(w.category, VbiWarning)]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            run(hop)
        assert any("lift-off" in str(w.message) for w in caught)
