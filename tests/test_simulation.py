"""The orchestrator's own functions (vbi.simulation): back-calculation, noise, convergence."""

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from vbi import simulation
from vbi.study import peaks
from vbi.vehicle import sprung_mass


def test_contact_point_response_recovers_a_harmonic_profile_from_the_steady_response():
    """A sprung mass on the profile u = A sin(w t): its steady response y is the closed form of
    the base-excited oscillator; back from y alone the profile's acceleration -A w^2 sin(w t)."""
    m, k, c, amplitude, omega = 1220.0, 5.0e5, 3.0e3, 0.01, 2 * np.pi * 2.0
    time = np.arange(0.0, 10.0, 0.002)
    receptance = (k + 1j * c * omega) / (k - m * omega**2 + 1j * c * omega)  # y / u
    phasor = amplitude * receptance * np.exp(1j * omega * time)
    y = np.imag(phasor)
    states = np.stack([y, np.imag(1j * omega * phasor), np.imag(-(omega**2) * phasor)])[:, :, None]
    response = simulation.contact_point_response(sprung_mass(m, k, c), states, np.zeros((time.size, 1)), time)
    expected = -amplitude * omega**2 * np.sin(omega * time)
    # the start u = r / k (a static start) decays at k / c = 167 1/s; the last sample's
    # derivative is one-sided
    settled = (time > 0.1) & (time < time[-2])
    assert_allclose(response[settled, 0], expected[settled], atol=2e-3 * amplitude * omega**2)


def test_measured_copies_keep_nan_signals_and_scale_with_each_column_s_rms():
    rng = np.random.default_rng(0)
    data = {
        "body_acceleration": rng.standard_normal(4000),
        "wheel_displacement": np.full((4000, 2), np.nan),
        "wheel_acceleration": np.column_stack([rng.standard_normal(4000), 100 * rng.standard_normal(4000)]),
        "contact_point_response": np.zeros((4000, 2)),
    }
    out = simulation.measured(data, {"noise": 0.1, "seed": 5})
    assert np.isnan(out["measured_wheel_displacement"]).all()
    noise = out["measured_wheel_acceleration"] - data["wheel_acceleration"]
    rms = np.sqrt(np.mean(data["wheel_acceleration"] ** 2, axis=0))
    assert_allclose(np.std(noise, axis=0) / rms, 0.1, rtol=0.05)
    assert (out["measured_contact_point_response"] == 0.0).all()  # no signal, no noise


def test_convergence_reports_the_largest_relative_change_of_each_peak():
    time = np.linspace(0.0, 1.0, 5)
    fine = {"time": time, "midspan_displacement": np.array([0, -1.0, -2.0, -1.0, 0]),
            "contact_force": np.array([[1.0, 2.0]] * 5), "x_front": time}  # fmt: skip
    coarse = {"time": time, "midspan_displacement": np.array([0, -1.0, -2.1, -1.0, 0]),
              "contact_force": np.array([[1.0, 2.0]] * 4 + [[1.03, 2.0]]), "x_front": 2 * time}  # fmt: skip
    changes = simulation.convergence(coarse, fine)
    assert changes["midspan_displacement"] == pytest.approx(0.05)
    assert changes["contact_force"] == pytest.approx(0.03)
    assert "x_front" not in changes  # kinematics are not responses


def test_a_coarse_time_step_is_warned_about_and_the_paper_s_is_not(load):
    import warnings

    import vbi
    from vbi.road import VbiWarning

    with pytest.warns(
        VbiWarning, match=r"time_step = 0.1 s is coarse: 2.1 steps a period of the deck's first"
    ):
        vbi.simulate(load("section4-bridge", "solver.time_step=0.1"))  # f1 = 4.78 Hz
    # the car's wheel hop, about sqrt((Kt + Ks) / mw) / 2 pi = 12.73 Hz (12.8 with the body's
    # coupling): 7.8 steps a period at 10 ms
    with pytest.warns(VbiWarning, match=r"7.8 steps a period of the vehicle's highest mode \(12.8 Hz\)"):
        vbi.simulate(load("section4-bridge", "solver.time_step=0.01"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", VbiWarning)
        vbi.simulate(load("section4-bridge"))  # the paper's 5 ms


# --- what a run keeps: the DOFs the outputs read, and only the peaks' inputs for a peak table ---


def _cases(load):
    yield load("section4-bridge")
    yield load("section4-bridge-moving-force")
    yield load("section4-bridge", "solver.method=modal")
    yield load(
        "section4-bridge", "motion.acceleration=2.5", "road.profile=iso8608", "road.class=C", "road.seed=108"
    )
    yield load("section4-continuous")
    yield load("traffic-continuous")


def test_a_runs_deck_history_holds_the_dofs_its_outputs_read_and_equals_the_full_one(load):
    """The kernel keeps the history of ``prepared.static_dofs`` only (memory grows with what the
    result holds, not with every DOF at every step); those columns are the full history's, and
    the deck under the contacts computed in the kernel is the full history's interpolation."""
    for case in _cases(load):
        setup = simulation.prepare_run(simulation.with_time_step(case))
        system, prepared = setup.prepared.bending, setup.prepared
        args = (system, setup.vehicle, setup.contacts, setup.forcing, setup.unilateral)
        compact = simulation.solver.solve_direct(*args, prepared.static_dofs)
        full = simulation.solver.solve_direct(*args)
        assert compact.bridge.shape == (3, setup.motion.time.size, prepared.static_dofs.size)
        assert prepared.static_dofs.size < full.bridge.shape[2] / 4
        np.testing.assert_array_equal(compact.bridge, full.bridge[:, :, prepared.static_dofs])
        np.testing.assert_array_equal(compact.deck, full.deck)
        assert_allclose(full.deck, setup.contacts.deck(full.bridge[0]), rtol=1e-14, atol=1e-18)


def test_a_peaks_only_run_gives_the_peaks_of_the_full_run_exactly(load):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", simulation.VbiWarning)
        for case in _cases(load):
            full, lite = simulation.run_validated(case), simulation.run_validated(case, peaks_only=True)
            assert set(lite.data) < set(full.data)
            expected, got = peaks(full), peaks(lite)
            assert got.keys() == expected.keys()
            for key, value in expected.items():
                assert got[key] == value or (value != value and got[key] != got[key]), key
