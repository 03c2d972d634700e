"""The two coupled solvers: direct Newmark and the paper's inter-history iteration agree."""

import dataclasses
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

import vbi
from vbi.cli import main
from vbi.simulation import VbiWarning, prepare_run, with_time_step
from vbi.solver import (
    ConvergenceError,
    _interpolated,
    band_cholesky,
    band_combination,
    band_inverse,
    band_solve,
    rk4_growth,
    rk4_stable_step,
    small_solve,
    solve_direct,
)


def _peaks(result):
    return np.array(
        [
            np.abs(result.midspan_displacement).max(),
            np.abs(result.body_acceleration).max(),
            result.hinge_horizontal_reaction.max(),
            -result.hinge_horizontal_reaction.min(),
        ]
    )


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("yang-wu-constant-speed", []),
        ("yang-wu-braking", []),
        ("yang-wu-braking", ["vehicle.pitch_coupling=false"]),
        ("section4-bridge", ["motion.acceleration=1.5"]),
        ("section4-bridge", ["motion.acceleration=-3.0"]),
        ("section4-bridge", ["motion.acceleration=3.0"]),
    ],
)
def test_direct_and_inter_history_agree(load, name, overrides):
    direct = vbi.simulate(load(name, *overrides))
    iterated = vbi.simulate(load(name, *overrides, "solver.method=inter_history"))
    assert iterated.attrs["solver_iterations"] > 1
    assert iterated.attrs["solver_residual"] < 1e-4
    peaks_direct, peaks_iter = _peaks(direct), _peaks(iterated)
    mask = peaks_direct > 1e-9  # the hinge carries nothing with longitudinal forces off
    # issue contract: peaks within 0.5%
    assert_allclose(peaks_iter[mask], peaks_direct[mask], rtol=0.005)


def test_yang_wu_midspan_peak_is_7_88_mm_near_0_91(load):
    result = vbi.simulate(load("yang-wu-constant-speed"))
    step = int(np.argmin(result.midspan_displacement.values))
    position = result.time.values[step] * 27.78 / 30.0
    # published (Yang & Wu 2001; paper Fig. 3): 7.88 mm near V t / L = 0.91
    assert_allclose(-result.midspan_displacement.min(), 7.88e-3, rtol=0.01)
    assert abs(position - 0.91) < 0.03
    # Fig. 4: the body acceleration stays within +-0.65 m/s^2 and swings by more than 1 m/s^2
    acceleration = result.body_acceleration.values
    assert np.abs(acceleration).max() <= 0.65
    assert np.ptp(acceleration) > 1.0


def test_inter_history_that_cannot_converge_is_an_error(load, tmp_path, capsys, case_path):
    with pytest.raises(ConvergenceError, match="did not converge in 2 iterations"):
        vbi.simulate(load("section4-bridge", "solver.method=inter_history", "solver.max_iterations=2"))
    output = tmp_path / "out.nc"
    argv = [
        "run",
        str(case_path("section4-bridge")),
        "-o",
        str(output),
        "--set",
        "solver.method=inter_history",
    ]
    assert main([*argv, "--set", "solver.max_iterations=2"]) == 1
    assert "did not converge" in capsys.readouterr().err
    assert not output.exists()


def test_rk4_stable_step_of_an_undamped_mode_is_two_root_two_over_omega():
    """RK4 on ``x'' = -w^2 x`` is stable for ``w dt <= 2 sqrt(2)`` (``|R(i y)|^2 = 1 - y^6/72 +
    y^8/576``), and damping widens the step it takes."""
    omega = 2 * np.pi * 11.3
    undamped = np.linalg.eigvals(np.array([[0.0, 1.0], [-(omega**2), 0.0]]))
    limit = rk4_stable_step(undamped, 0.1)
    assert_allclose(limit, 2 * np.sqrt(2) / omega, rtol=1e-6)
    assert rk4_growth(undamped, 0.99 * limit) <= 1.0 < rk4_growth(undamped, 1.01 * limit)
    damped = np.linalg.eigvals(np.array([[0.0, 1.0], [-(omega**2), -2 * 0.2 * omega]]))
    assert rk4_stable_step(damped, 0.1) > limit
    assert rk4_stable_step(undamped, 0.01) == 0.01  # a stable step is kept


def test_inter_history_at_an_unstable_rk4_step_is_an_error_not_a_diverged_result(
    load, tmp_path, capsys, case_path
):
    """At 0.1 s the quarter car's 11.3 Hz mode grows 82x a RK4 step: the run was written with a
    body displacement of 1e10 m and reported as converged."""
    with pytest.raises(ConvergenceError, match=r"unstable at this step .* solver.time_step < 0.041 s"):
        vbi.simulate(load("quarter-car", "solver.method=inter_history", "solver.time_step=0.1"))
    output = tmp_path / "out.nc"
    argv = ["run", str(case_path("quarter-car")), "-o", str(output), "--set", "solver.method=inter_history"]
    assert main([*argv, "--set", "solver.time_step=0.1"]) == 1
    assert "(RK4) is unstable" in capsys.readouterr().err
    assert not output.exists()
    # just below the limit the same run is bounded (coarse, and warned about as coarse)
    with pytest.warns(VbiWarning, match="is coarse"):
        stable = vbi.simulate(load("quarter-car", "solver.method=inter_history", "solver.time_step=0.04"))
    assert np.abs(stable.body_displacement).max() < 0.1


def test_band_factor_and_newmark_right_hand_side_match_dense_algebra():
    rng = np.random.default_rng(0)
    n, bw = 30, 3
    dense = np.zeros((n, n))
    for k in range(bw + 1):
        values = rng.normal(size=n - k)
        dense += np.diag(values, -k) + (np.diag(values, k) if k else 0)
    dense += np.eye(n) * 20
    band = np.array([np.concatenate([np.zeros(k), np.diagonal(dense, -k)]) for k in range(bw + 1)])
    rhs = rng.normal(size=n)
    assert_allclose(band_solve(band_cholesky(band), rhs), np.linalg.solve(dense, rhs), rtol=1e-10)
    d, v, a = rng.normal(size=(3, n))
    out = np.zeros(n)
    band_combination(band, 2 * band, d, v, a, 3.0, 5.0, 7.0, out, np.zeros((2, n)))  # M = dense, C = 2 dense
    assert_allclose(out, dense @ (3 * d + 7 * v + a) + 2 * dense @ (5 * d + v), rtol=1e-12)
    inverse = band_inverse(band_cholesky(band))
    assert_allclose(inverse @ dense, np.eye(n), atol=1e-12)


@pytest.mark.parametrize("contact", ["linear", "unilateral"])
def test_contact_columns_from_the_stored_inverse_match_back_substitution(load, contact):
    # the coupled kernel forms each contact's column A^-1 p_i from four rows of the stored
    # inverse; a deck above INVERSE_DOFS has none and back-substitutes instead: a second method
    case = with_time_step(
        load("section4-bridge", "motion.acceleration=2.5", "road.profile=iso8608", "road.class=C",
             "road.seed=108", f"tyres.contact={contact}")
    )  # fmt: skip
    setup = prepare_run(case)
    stored = setup.prepared.bending
    assert stored.effective_inverse.size > 0
    solving = dataclasses.replace(stored)
    solving.__dict__["effective_inverse"] = np.zeros((0, 0))  # the cached property, left empty
    inputs = (setup.vehicle, setup.contacts, setup.forcing, setup.unilateral)
    a, b = solve_direct(stored, *inputs), solve_direct(solving, *inputs)
    if contact == "unilateral":
        assert a.airborne.any()  # the wheel hops: the contact passes run too
    for got, expected in zip([*b.bridge, *b.vehicle], [*a.bridge, *a.vehicle], strict=True):  # d, v, a each
        assert_allclose(got, expected, rtol=1e-9, atol=1e-10 * np.abs(expected).max())  # round-off
    assert_allclose(b.spring_force, a.spring_force, rtol=1e-9, atol=1e-10 * np.abs(a.spring_force).max())
    assert (b.airborne == a.airborne).all()
    assert_allclose(b.deck, a.deck, rtol=1e-9, atol=1e-10 * np.abs(a.deck).max())


def test_small_solve_matches_lapack_and_pivots():
    rng = np.random.default_rng(1)
    for n in (1, 2, 4, 9):
        matrix, rhs = rng.normal(size=(n, n)), rng.normal(size=n)
        if n > 1:
            matrix[0, 0] = 0.0  # no pivoting would divide by zero here
        expected = np.linalg.solve(matrix, rhs)
        small_solve(matrix.copy(), x := rhs.copy())
        assert_allclose(x, expected, rtol=1e-10)


# --- accuracy at the default time step ----------------------------------------------------------

#: Responses within 1 % of their converged peak at the default step on the damped paper cases,
#: and the reactions within 2 %.
WITHIN_1 = ("midspan_displacement", "section_displacement", "midspan_acceleration", "section_acceleration",
            "bending_moment", "shear_force", "body_acceleration", "contact_force",
            "contact_longitudinal_force")  # fmt: skip
WITHIN_2 = ("hinge_horizontal_reaction", "support_horizontal_reaction", "support_vertical_reaction")


def _assert_peaks_close(result, reference, names, tolerance):
    for name in names:
        peak = np.nanmax(np.abs(result[name].values), axis=0)
        expected = np.nanmax(np.abs(reference[name].values), axis=0)
        assert_allclose(peak, expected, rtol=tolerance, atol=1e-9 * expected.max(), err_msg=name)


def test_the_automatic_time_step_resolves_the_decks_acceleration_band(load):
    # simply supported: f_n = n^2 pi / (2 L^2) sqrt(E I / m); the band is max(30 Hz, 1.5 f1, f3)
    f3 = 9 * np.pi / (2 * 25.0**2) * np.sqrt(2.87e9 * 2.90 / 2303.0)
    assert 42 < f3 < 44
    direct = vbi.simulate(load("section4-bridge", "solver.time_step=null"))
    # 20 Newmark steps a period of f3 is 1.16 ms: 1 ms on the 1-2-5 series
    assert json.loads(direct.attrs["case"])["solver"]["time_step"] == 0.001
    assert direct.attrs["time_step_choice"].startswith("automatic")
    assert_allclose(np.diff(direct.time.values), 0.001, rtol=1e-9)
    modal = vbi.simulate(load("section4-bridge", "solver.time_step=null", "solver.method=modal"))
    assert json.loads(modal.attrs["case"])["solver"]["time_step"] == 0.002  # 10 exact steps: 2.3 ms
    # on a rough road the tyres feel v n2: 16.67 m/s x 4 cycles/m = 67 Hz > f3 -> 0.5 ms
    rough = ["solver.time_step=null", "road.profile=iso8608", "road.class=A", "road.seed=1"]
    assert (
        json.loads(vbi.simulate(load("section4-bridge", *rough)).attrs["case"])["solver"]["time_step"]
        == 0.0005
    )
    given = vbi.simulate(load("section4-bridge"))
    assert given.attrs["time_step_choice"].startswith("given")


@pytest.mark.parametrize("acceleration", [3.0, -3.0])
def test_damped_paper_cases_are_converged_at_the_default_step(load, acceleration):
    # the case file gives the paper's 5 ms; null is the schema's default (chosen: 1 ms here)
    base = [f"motion.acceleration={acceleration}", "bridge.damping_ratio=0.025"]
    default = vbi.simulate(load("section4-bridge", *base, "solver.time_step=null"))
    # dt / 10 on twice the mesh
    fine = vbi.simulate(load("section4-bridge", *base, "solver.time_step=0.0001", "bridge.elements=100"))
    _assert_peaks_close(default, fine, WITHIN_1, 0.01)
    _assert_peaks_close(default, fine, WITHIN_2, 0.02)
    # the hinge reaction the paper reads at +3 m/s^2 (Fig. 13): converged, not the 5 ms artefact
    assert_allclose(default.hinge_horizontal_reaction.max(), fine.hinge_horizontal_reaction.max(), rtol=0.002)


MODAL_TOLERANCES = (
    (("midspan_displacement", "section_displacement", "body_displacement"), 0.005),
    (("midspan_acceleration", "section_acceleration", "body_acceleration", "bending_moment", "shear_force",
      "support_vertical_reaction", "hinge_horizontal_reaction", "contact_force"), 0.01),
)  # fmt: skip


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("section4-bridge", ["motion.acceleration=3.0", "bridge.damping_ratio=0.025"]),
        ("section4-bridge", ["motion.acceleration=-3.0", "bridge.damping_ratio=0.025"]),
        ("section4-continuous", ["motion.acceleration=3.0"]),
    ],
)
def test_modal_agrees_with_direct_at_their_defaults(load, name, overrides):
    direct = vbi.simulate(load(name, *overrides, "solver.time_step=null"))
    modal = vbi.simulate(load(name, *overrides, "solver.time_step=null", "solver.method=modal"))
    assert modal.attrs["solver_modes"] < 0.2 * direct.sizes["time"]  # a handful of modes
    assert modal.attrs["solver_highest_mode_frequency"] <= 4 * 43.1
    for names, tolerance in MODAL_TOLERANCES:
        _assert_peaks_close(modal, direct, names, tolerance)


def test_modal_section_forces_are_exact_on_a_quasi_static_deck_with_one_mode(load):
    # a slow force: one mode alone gives 8 / pi^2 of the midspan moment (mode-displacement),
    # the static correction of the left-out modes (mode-acceleration) gives it whole
    slow = [
        "motion.speed=1.0",
        "motion.end_position=1.0",
        "solver.time_step=0.01",
        "bridge.damping_ratio=0.05",
    ]
    direct = vbi.simulate(load("section4-bridge-moving-force", *slow))
    modal = vbi.simulate(load("section4-bridge-moving-force", *slow, "solver.method=modal", "solver.modes=1"))
    assert modal.attrs["solver_modes"] == 1
    for name in ("bending_moment", "shear_force", "support_vertical_reaction", "section_displacement"):
        scale = np.abs(direct[name]).max()
        assert_allclose(modal[name], direct[name], atol=2e-3 * scale, err_msg=name)
    # the moving force's peak midspan moment is F L / 4 (within the 1 % slow dynamics)
    assert_allclose(modal.bending_moment.sel(section=0).max(), 100e3 * 25.0 / 4, rtol=0.01)


def test_check_convergence_records_each_peak_change_and_warns_above_one_percent(load):
    import json

    # at the automatic step (1 ms here); at the case file's 5 ms the wheels' acceleration (the
    # 12.7 Hz wheel hop, 16 steps a period) changes by 1.3 % at half the step
    quiet = vbi.simulate(
        load(
            "section4-bridge",
            "motion.acceleration=3",
            "solver.check_convergence=true",
            "solver.time_step=null",
        )
    )
    assert json.loads(quiet.attrs["case"])["solver"]["time_step"] == 0.001
    changes = json.loads(quiet.attrs["convergence"])
    half = vbi.simulate(load("section4-bridge", "motion.acceleration=3", "solver.time_step=0.0005"))
    expected = (
        abs(np.abs(quiet.bending_moment).max() - np.abs(half.bending_moment).max())
        / np.abs(half.bending_moment).max()
    )
    assert_allclose(changes["bending_moment"], float(expected), rtol=1e-9)
    assert "body_roll" not in changes  # zero but for round-off on a smooth road: nothing to converge
    assert max(changes.values()) < 0.01
    with pytest.warns(
        VbiWarning, match="not converged at solver.time_step = 0.005 s: the peak of midspan_acc"
    ):
        undamped = vbi.simulate(
            load(
                "section4-bridge",
                "motion.acceleration=3",
                "bridge.damping_ratio=0",
                "solver.check_convergence=true",
            )
        )
    assert "midspan_acceleration" in undamped.attrs["convergence_worst"]


def test_a_step_in_which_one_load_leaves_and_another_enters_splits_their_forces():
    """At a free deck end (x = L, nodal weight 1 on the end DOF), contact 0 leaves and contact 1
    enters in the same step: up to the crossing the modal force holds the leaving load only,
    after it the entering one only (each at the crossing instant), never both."""
    from vbi.solver import _crossings

    length, nb = 10.0, 3
    shapes = np.eye(nb)  # the modes are the DOFs: the modal force is the nodal one
    at_start, at_length = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    on_deck = np.array([[True, False], [False, True]])
    positions = np.array([[9.9, 10.2], [10.1, 9.8]])  # 0 leaves forward, 1 enters backward at x = L
    load = np.array([[100.0, 40.0], [100.0, 40.0]])
    acting = np.where(on_deck, load, 0.0)
    index = np.full((2, 2, 4), -1)
    values = np.zeros((2, 2, 4))
    steps, fractions, before, after = _crossings(
        on_deck, positions, load, acting, index, values, shapes, at_start, at_length, length
    )
    assert steps.tolist() == [0] and fractions[0] == pytest.approx(0.5)
    assert_allclose(before[0], [0.0, 0.0, -100.0])  # pressing down: a negative modal force
    assert_allclose(after[0], [0.0, 0.0, -40.0])


def test_contacts_deck_interpolates_as_the_gathered_weighted_sum_bit_for_bit():
    # the compiled interpolation against the numpy formulation it replaced: a DOF -1 reads 0,
    # each sum runs over the weights in order; signed zeros and widely scaled values included
    rng = np.random.default_rng(3)
    nt, nb, nc = 300, 40, 4
    field = rng.standard_normal((nt, nb)) * np.exp(rng.uniform(-30, 30, (nt, nb)))
    field[rng.random((nt, nb)) < 0.2] = -0.0
    index = rng.integers(-1, nb, (nt, nc, 4))
    weights = rng.standard_normal((nt, nc, 4)) * np.exp(rng.uniform(-30, 30, (nt, nc, 4)))
    weights[rng.random((nt, nc, 4)) < 0.2] = -0.0
    padded = np.concatenate([field, np.zeros((nt, 1))], axis=1)
    expected = np.sum(padded[np.arange(nt)[:, None, None], index] * weights, axis=-1)
    got = _interpolated(field, index, weights)
    assert np.array_equal(got, expected) and np.array_equal(np.signbit(got), np.signbit(expected))
