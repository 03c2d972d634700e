"""The finite-element bridge against closed forms: Fryba, static deflection, frequencies, damping."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import vbi
from vbi.bridge import Bridge
from vbi.solver import NewmarkSystem, newmark_kernel

SECTION4 = dict(
    span=25.0, elastic_modulus=2.87e9, second_moment_of_area=2.90, mass_per_length=2303.0, area=0.9212
)


def _bridge_case(speed, damping=0.0, end=1.5, load=100e3, dt=0.005):
    return {
        "bridge": {**SECTION4, "damping_ratio": damping},
        "vehicle": {"model": "moving_force", "axle_loads": [load]},
        "motion": {"speed": speed, "end_position": end},
        "solver": {"time_step": dt},
        "tyres": {"longitudinal_forces": "off"},
    }


def fryba_midspan(t, speed, load, bridge, modes=9):
    """Fryba's modal closed form of a simply supported beam under a moving constant force.

    Each sine mode n obeys ``q'' + 2 zeta w q' + w^2 q = -(2P / mL) sin(W t)`` while the force
    is on the span (``W = n pi v / L``), with the exact damped solution from rest, then free
    damped vibration from its state at exit. Rayleigh damping gives ``zeta_n``.
    """
    span, m = bridge.span, bridge.mass_per_length
    ei = bridge.elastic_modulus * bridge.second_moment_of_area
    alpha, beta = bridge.rayleigh
    exit_time = span / speed
    total = np.zeros_like(t)
    for n in range(1, modes + 1):
        w = (n * np.pi / span) ** 2 * np.sqrt(ei / m)
        big_w = n * np.pi * speed / span
        zeta = alpha / (2 * w) + beta * w / 2
        assert zeta < 1, "keep to underdamped modes; modes above 9 add < 1e-4 of the deflection"
        wd = w * np.sqrt(1 - zeta**2)
        f = -2 * load / (m * span)
        d = (w**2 - big_w**2) ** 2 + (2 * zeta * w * big_w) ** 2
        a = f * (w**2 - big_w**2) / d
        b = -f * 2 * zeta * w * big_w / d
        c1 = -b
        c2 = (zeta * w * c1 - a * big_w) / wd

        def forced(tt, a=a, b=b, c1=c1, c2=c2, big_w=big_w, zeta=zeta, w=w, wd=wd):
            decay = np.exp(-zeta * w * tt)
            q = (
                a * np.sin(big_w * tt)
                + b * np.cos(big_w * tt)
                + decay * (c1 * np.cos(wd * tt) + c2 * np.sin(wd * tt))
            )
            dq = (
                a * big_w * np.cos(big_w * tt)
                - b * big_w * np.sin(big_w * tt)
                - zeta * w * decay * (c1 * np.cos(wd * tt) + c2 * np.sin(wd * tt))
                + decay * wd * (-c1 * np.sin(wd * tt) + c2 * np.cos(wd * tt))
            )
            return q, dq

        q_on, _ = forced(np.minimum(t, exit_time))
        q_t, dq_t = forced(exit_time)
        tau = np.maximum(t - exit_time, 0.0)
        q_free = np.exp(-zeta * w * tau) * (
            q_t * np.cos(wd * tau) + (dq_t + zeta * w * q_t) / wd * np.sin(wd * tau)
        )
        q = np.where(t <= exit_time, q_on, q_free)
        total += q * np.sin(n * np.pi / 2)
    return total


@pytest.mark.parametrize("speed_parameter", [0.1, 0.3])
@pytest.mark.parametrize("damping", [0.0, 0.03])
def test_midspan_matches_fryba_closed_form(speed_parameter, damping):
    bridge = Bridge(**SECTION4, damping_ratio=damping)
    omega1 = (np.pi / bridge.span) ** 2 * np.sqrt(
        bridge.elastic_modulus * bridge.second_moment_of_area / 2303.0
    )
    speed = speed_parameter * omega1 * bridge.span / np.pi  # alpha = pi v / (omega_1 L)
    result = vbi.simulate(_bridge_case(speed, damping, end=2.0))
    t = result.time.values
    exact = fryba_midspan(t, speed, 100e3, bridge)
    numeric = result.midspan_displacement.values
    peak = np.abs(exact).max()
    # peak within 1% and the whole history (forced and free vibration) within 2% of the peak
    assert_allclose(np.abs(numeric).max(), peak, rtol=0.01)
    assert np.max(np.abs(numeric - exact)) < 0.02 * peak


def test_slow_force_gives_static_deflection():
    bridge = Bridge(**SECTION4)
    result = vbi.simulate(_bridge_case(0.25, end=1.0, dt=0.02))
    expected = bridge.static_midspan_deflection(100e3)
    # a force crossing at alpha ~ 0.001 is quasi-static: P L^3 / 48 EI within 0.5%
    assert_allclose(-result.midspan_displacement.min().item(), expected, rtol=0.005)
    assert_allclose(result.attrs["static_midspan_deflection"], expected, rtol=1e-6)


def test_bending_frequencies_match_simply_supported_beam():
    bridge = Bridge(**SECTION4)
    n = np.arange(1, 4)
    exact = (n * np.pi / bridge.span) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi)
    assert_allclose(bridge.bending_frequencies(3), exact, rtol=0.005)


def test_first_axial_frequency_is_fixed_free_bar():
    bridge = Bridge(**SECTION4)
    axial = [mode.frequency for mode in bridge.modes(6) if mode.kind == "axial"]
    exact = np.sqrt(2.87e9 * 0.9212 / 2303.0) / (4 * bridge.span)
    assert_allclose(axial[0], exact, rtol=0.005)


def test_frequency_error_falls_with_mesh_refinement():
    exact = (3 * np.pi / 25.0) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi)
    errors = [abs(Bridge(**SECTION4, elements=n).bending_frequencies(3)[2] - exact) for n in (4, 8, 16, 32)]
    assert all(later < earlier / 4 for earlier, later in zip(errors, errors[1:], strict=False))


@pytest.mark.parametrize("mode_number", [1, 2])
def test_rayleigh_damping_gives_requested_ratio_in_free_decay(mode_number):
    ratio = 0.02
    bridge = Bridge(**SECTION4, damping_ratio=ratio)
    sub = bridge.bending
    dt = 0.0005
    system = NewmarkSystem.from_matrices(sub.mass, sub.damping, sub.stiffness, sub.bandwidth, dt)
    mode = next(m for m in bridge.modes(6) if m.kind == "vertical bending" and m.frequency > 0)
    bending_modes = [m for m in bridge.modes(8) if m.kind == "vertical bending"]
    mode = bending_modes[mode_number - 1]
    shape = mode.shape[sub.free]
    nt = int(6 / mode.frequency / dt)
    initial = np.zeros((3, shape.size))
    initial[0] = shape
    initial[2] = np.linalg.solve(sub.mass, -sub.stiffness @ shape)
    empty = np.zeros((nt, 0))
    bridge_history, _, _ = newmark_kernel(
        dt, system.factor, system.mass_band, system.damping_band,
        np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0), np.zeros(0),
        np.full((nt, 0, 4), -1, dtype=np.int64), np.zeros((nt, 0, 4)), np.zeros((nt, 0, 4)),
        np.zeros(nt), empty, empty, empty, empty, initial, np.zeros((3, 0)),
    )  # fmt: skip
    modal = bridge_history[0] @ (sub.mass @ shape)
    peaks = [i for i in range(1, nt - 1) if modal[i] > modal[i - 1] and modal[i] >= modal[i + 1]]
    delta = np.log(modal[peaks[0]] / modal[peaks[-1]]) / (len(peaks) - 1)
    measured = delta / np.sqrt(4 * np.pi**2 + delta**2)
    # log decrement over five cycles; Newmark average acceleration adds no numerical damping
    assert_allclose(measured, ratio, rtol=0.05)


def test_undamped_bridge_has_no_damping_matrix():
    bridge = Bridge(**SECTION4)
    assert bridge.rayleigh == (0.0, 0.0)
    assert not np.any(bridge.bending.damping)


def test_interpolation_reproduces_nodal_values_and_slopes():
    bridge = Bridge(**SECTION4, elements=10)
    sub = bridge.bending
    x = np.linspace(0, bridge.span, 37)
    # a cubic field w = x (L - x)^2 is represented exactly by Hermite elements
    field = np.zeros(sub.n_global)
    nodes = bridge.nodes
    field[0::2] = nodes * (bridge.span - nodes) ** 2
    field[1::2] = (bridge.span - nodes) ** 2 - 2 * nodes * (bridge.span - nodes)
    index, values, slopes = bridge.interpolation(x)
    free = np.append(field[sub.free], 0.0)
    assert_allclose(np.sum(free[index] * values, axis=-1), x * (bridge.span - x) ** 2, atol=1e-9)
    exact_slope = (bridge.span - x) ** 2 - 2 * x * (bridge.span - x)
    # the slope at x = 0 uses the constrained w_0 (= 0 here), so it is exact too
    assert_allclose(np.sum(free[index] * slopes, axis=-1), exact_slope, atol=1e-9)


def test_off_deck_positions_have_no_weights():
    bridge = Bridge(**SECTION4)
    index, values, slopes = bridge.interpolation(np.array([-1.0, 30.0]))
    assert np.all(index == -1) and not values.any() and not slopes.any()


def test_cli_modes_lists_frequencies_and_kinds(capsys, case_path):
    import json

    from vbi.cli import main

    assert main(["modes", str(case_path("section4-bridge-moving-force")), "--json", "--count", "4"]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert [m["kind"] for m in modes] == ["vertical bending", "axial", "vertical bending", "axial"]
    exact = (np.pi / 25.0) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi)
    assert_allclose(modes[0]["frequency_hz"], exact, rtol=0.005)
    assert main(["validate", str(case_path("section4-bridge-moving-force"))]) == 0
    assert "valid" in capsys.readouterr().out
