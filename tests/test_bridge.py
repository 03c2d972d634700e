"""The finite-element bridge against closed forms: Fryba, static deflection, frequencies, damping."""

import numpy as np
import pytest
from data import SECTION4_DECK as SECTION4
from numpy.testing import assert_allclose, assert_array_equal

import vbi
from vbi.bridge import Bridge, ModeKind
from vbi.solver import NewmarkSystem, bridge_kernel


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
    axial = [mode.frequency for mode in bridge.modes(6) if mode.kind == ModeKind.AXIAL]
    exact = np.sqrt(2.87e9 * 0.9212 / 2303.0) / (4 * bridge.span)
    assert_allclose(axial[0], exact, rtol=0.005)


def test_mode_kinds_are_the_enum_whose_values_results_store():
    """Each mode's kind is a :class:`ModeKind`, compared by member; files and ``vbi modes`` keep
    the values' words (tests/test_io.py reads them from a result)."""
    modes = Bridge(**SECTION4).modes(6)
    assert all(type(mode.kind) is ModeKind for mode in modes)
    assert {mode.kind for mode in modes} == set(ModeKind)
    assert [kind.value for kind in ModeKind] == ["vertical bending", "axial"]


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
    bending_modes = [m for m in bridge.modes(8) if m.kind == ModeKind.BENDING]
    mode = bending_modes[mode_number - 1]
    # the n-th vertical bending mode of the simply supported beam, not a rigid or axial mode:
    # f_n = (n pi / L)^2 sqrt(EI / m) / (2 pi), within the 0.5 % of the 50-element mesh
    exact = (mode_number * np.pi / bridge.span) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi)
    assert_allclose(mode.frequency, exact, rtol=0.005)
    shape = mode.shape[sub.free]
    nt = int(6 / mode.frequency / dt)
    initial = np.zeros((3, shape.size))
    initial[0] = shape
    initial[2] = np.linalg.solve(sub.mass, -sub.stiffness @ shape)
    no_load = np.zeros((nt, 0))
    bridge_history = bridge_kernel(
        dt,
        system.kernel_arguments,
        np.full((nt, 0, 4), -1, dtype=np.int64),
        np.zeros((nt, 0, 4)),
        no_load,
        initial,
        np.arange(shape.size),
        np.zeros((0, 0)),
    )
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


def test_each_position_gets_the_element_a_search_of_the_nodes_gives_whatever_the_order():
    # field_weights walks from a column's previous position: positions in any order, on
    # nodes, off either end and NaN must land where np.searchsorted puts them
    bridge = Bridge(**SECTION4, elements=10, sections=[3.3, 17.0])
    nodes, rng = bridge.nodes, np.random.default_rng(3)
    x = rng.uniform(-5.0, 30.0, (60, 3))
    x[::7, 0] = rng.choice(nodes, x[::7, 0].size)
    x[5, 1], x[6, 1], x[7, 2] = np.nan, 0.0, bridge.length
    found, free = bridge.field_weights(x)
    on_deck = (x >= 0.0) & (x <= bridge.length)
    element = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
    element = np.where(on_deck, element, 0)
    assert_array_equal(found["bending"][3], on_deck)
    assert_array_equal(found["bending"][0][..., 0], 2 * element)
    assert_array_equal(found["axial"][0][..., :2], np.stack([element, element + 1], axis=-1))
    xi = np.where(on_deck, (x - nodes[element]) / bridge.element_lengths[element], 0.0)
    assert_allclose(found["axial"][1][..., 1], xi, rtol=0, atol=0)
    for field, used in (("bending", 4), ("axial", 2)):  # a held DOF (the pinned end's) has no free weight
        index, values = free[field][:2]
        is_free = np.isin(found[field][0], getattr(bridge, field).free) & on_deck[..., None]
        assert_array_equal(index >= 0, is_free & (np.arange(4) < used))
        assert_array_equal(values, np.where(index >= 0, found[field][1], 0.0))
    for empty in (np.zeros(0), np.zeros((3, 0))):  # no positions: no weights, of the positions' shape
        assert bridge.field_weights(empty)[1]["bending"][0].shape == empty.shape + (4,)


def test_off_deck_positions_have_no_weights():
    bridge = Bridge(**SECTION4)
    index, values, slopes = bridge.interpolation(np.array([-1.0, 30.0]))
    assert np.all(index == -1) and not values.any() and not slopes.any()


def test_cli_modes_lists_frequencies_and_kinds(capsys, case_path):
    import json

    from vbi.cli import main

    assert main(["modes", str(case_path("section4-bridge-moving-force")), "--json", "--count", "4"]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert [m["kind"] for m in modes] == [ModeKind.BENDING, ModeKind.AXIAL] * 2
    exact = (np.pi / 25.0) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi)
    assert_allclose(modes[0]["frequency_hz"], exact, rtol=0.005)
    assert main(["validate", str(case_path("section4-bridge-moving-force"))]) == 0
    assert "valid" in capsys.readouterr().out


# --- continuous decks, supports, bearings and damage (docs/verification.md) -------------

DECK = {key: value for key, value in SECTION4.items() if key != "span"}  # the section-4 deck's properties


def one_span_f1(span):
    """``f_1 = (pi / L)^2 sqrt(EI / m) / 2 pi`` of a simply supported span [Hz]."""
    return (np.pi / span) ** 2 * np.sqrt(2.87e9 * 2.90 / 2303.0) / (2 * np.pi)


@pytest.mark.parametrize("elements", [10, 20, 40])
def test_two_equal_spans_have_the_one_span_f1_and_f2_over_f1_1_5622(elements):
    frequencies = Bridge(spans=(20.0, 20.0), **DECK, elements=elements).bending_frequencies(2)
    assert_allclose(frequencies[0], one_span_f1(20.0), rtol=0.005)
    assert_allclose(frequencies[1] / frequencies[0], (3.9266 / np.pi) ** 2, rtol=0.005)


def test_three_equal_spans_have_frequency_ratios_1_1_2815_1_8713():
    frequencies = Bridge(spans=(20.0, 20.0, 20.0), **DECK, elements=20).bending_frequencies(3)
    assert_allclose(frequencies / frequencies[0], [1.0, 1.2815, 1.8713], rtol=0.005)
    assert_allclose(frequencies[0], one_span_f1(20.0), rtol=0.005)


@pytest.mark.parametrize(
    ("supports", "root"),
    [(("fixed", "fixed"), 4.7300), (("fixed", "roller"), 3.9266), (("pinned", "fixed"), 3.9266)],
)
def test_fixed_ends_raise_f1_by_the_clamped_beam_roots(supports, root):
    frequency = Bridge(span=25.0, **DECK, supports=supports).bending_frequencies(1)[0]
    assert_allclose(frequency, (root / np.pi) ** 2 * one_span_f1(25.0), rtol=0.005)


def test_frequency_errors_of_a_continuous_deck_fall_with_mesh_refinement():
    exact = (4.2975 / np.pi) ** 2 * one_span_f1(20.0)  # third mode of three equal spans
    errors = [
        abs(Bridge(spans=(20.0, 20.0, 20.0), **DECK, elements=n).bending_frequencies(3)[2] - exact)
        for n in (2, 4, 8)
    ]
    assert all(later < earlier / 4 for earlier, later in zip(errors, errors[1:], strict=False)), errors


def test_stiff_deck_on_two_vertical_bearings_bounces_at_sqrt_2k_over_mL():
    k, span = 2.0e7, 25.0
    stiff = {**DECK, "second_moment_of_area": 2.90e4}  # bending modes far above the bearing modes
    supports = (
        {"vertical_stiffness": k, "horizontal_stiffness": 1.0e9},
        {"vertical_stiffness": k},
    )
    bridge = Bridge(span=span, **stiff, supports=supports)
    bounce = np.sqrt(2 * k / (2303.0 * span)) / (2 * np.pi)
    pitch = np.sqrt(6 * k / (2303.0 * span)) / (2 * np.pi)  # rigid rotation: k L^2 / 2 over m L^3 / 12
    assert_allclose(bridge.bending_frequencies(2), [bounce, pitch], rtol=0.005)


def test_a_deck_no_support_holds_is_refused():
    from vbi.bridge import BridgeError

    with pytest.raises(BridgeError, match="bridge.supports: no support holds the deck horizontally"):
        Bridge(span=25.0, **DECK, supports=("roller", "roller"))
    with pytest.raises(BridgeError, match="mechanism vertically"):
        Bridge(spans=(10.0, 10.0), **DECK, supports=("pinned", {"horizontal_stiffness": 1e9}, {}))
    Bridge(spans=(10.0, 10.0), **DECK, supports=("pinned", {"rotational_stiffness": 1e9}, {}))  # held


def _force_crossing(bridge: dict, speed: float, load: float = 100e3) -> dict:
    """A case: one downward force crossing the deck ``bridge`` (DECK plus these keys) at
    ``speed`` [m/s], dt 0.02 s, no longitudinal forces."""
    return {
        "bridge": {**DECK, **bridge},
        "vehicle": {"model": "moving_force", "axle_loads": [load]},
        "motion": {"speed": speed, "end_position": 1.0},
        "solver": {"time_step": 0.02},
        "tyres": {"longitudinal_forces": "off"},
    }


def _static_run(spans, position, load=100e3):
    """The static solution (``static_*`` outputs) of one downward force at ``position`` [m]."""
    length = sum(spans)
    bridge = {"spans": list(spans), "elements": 24, "sections": [position]}
    ds = vbi.simulate(_force_crossing(bridge, 2.5, load))  # 0.05 m a step: it passes every position read
    step = int(np.argmin(np.abs(ds.x_front.values - position)))
    assert_allclose(ds.x_front.values[step], position, atol=1e-9)  # the grid hits the position
    assert length > position
    return ds, step


def test_two_span_static_reactions_and_support_moment_match_the_closed_form():
    span, load = 20.0, 100e3
    ds, step = _static_run((span, span), span / 2)
    reactions = ds.static_support_vertical_reaction.values[step]
    # load at midspan of span 1: R_A = 13P/32, R_B = 11P/16, R_C = -3P/32 (down), M_B = -3PL/32
    assert_allclose(reactions, [13 * load / 32, 11 * load / 16, -3 * load / 32], rtol=1e-6)
    support = list(ds.section_label.values).index("support2")
    assert_allclose(ds.static_bending_moment.values[step, support], -3 * load * span / 32, rtol=1e-6)
    # reactions balance the load at every step the force is on the deck
    on = ds.on_deck.values[:, 0]
    assert_allclose(ds.static_support_vertical_reaction.values[on].sum(axis=1), load, rtol=1e-9)


def test_slow_heavily_damped_force_on_two_spans_gives_the_static_closed_forms():
    span, load = 20.0, 100e3
    bridge = {"spans": [span, span], "elements": 24, "damping_ratio": 0.6, "sections": [span / np.sqrt(3)]}
    ds = vbi.simulate(_force_crossing(bridge, 0.5, load))
    labels = list(ds.section_label.values)
    at_mid = int(np.argmin(np.abs(ds.x_front.values - span / 2)))
    reaction = ds.support_vertical_reaction.values[:, 1]
    assert_allclose(reaction[at_mid], 11 * load / 16, rtol=0.01)
    # most negative moment at the interior support: -0.0962 P L with the force at L / sqrt(3)
    moment = ds.bending_moment.values[:, labels.index("support2")]
    assert_allclose(moment.min(), -0.0962 * load * span, rtol=0.01)
    assert_allclose(ds.x_front.values[np.argmin(moment)], span / np.sqrt(3), atol=0.02 * span)
    on = ds.on_deck.values[:, 0]
    assert_allclose(ds.support_vertical_reaction.values[on].sum(axis=1), load, rtol=0.01)


def test_static_midspan_moment_and_shear_of_a_simple_span():
    span, load = 25.0, 100e3
    ds, step = _static_run((span,), span / 2)
    # P L / 4 at midspan; the shear just right of the load is -P/2 (V = dM/dx)
    assert_allclose(ds.static_bending_moment.values[step, 0], load * span / 4, rtol=1e-6)
    assert_allclose(ds.static_shear_force.values[step, 0], -load / 2, rtol=1e-6)
    quarter = int(np.argmin(np.abs(ds.x_front.values - span / 4)))
    assert_allclose(ds.static_bending_moment.values[quarter, 0], load * span / 8, rtol=1e-6)
    assert_allclose(ds.static_shear_force.values[quarter, 0], -load / 4, rtol=1e-6)


def test_damaged_frequencies_converge_with_the_mesh_and_fall_with_the_loss():
    from vbi.bridge import DamageZone

    def first_three(loss, elements):
        zone = (DamageZone(7.0, 8.0, loss),)
        return Bridge(span=25.0, **DECK, elements=elements, damage=zone).bending_frequencies(3)

    healthy = Bridge(span=25.0, **DECK, elements=50)
    assert_array_equal(first_three(0.0, 50), healthy.bending_frequencies(3))
    fine = first_three(0.3, 200)
    errors = [np.abs(first_three(0.3, n) - fine).max() for n in (10, 20, 40)]
    assert all(later < earlier / 3 for earlier, later in zip(errors, errors[1:], strict=False)), errors
    drops = [first_three(loss, 50)[0] for loss in (0.0, 0.1, 0.3, 0.5)]
    assert all(later < earlier for earlier, later in zip(drops, drops[1:], strict=False)), drops


@pytest.mark.parametrize("zone", [(7.0, 8.0), (7.1, 8.3)])  # on nodes of the healthy mesh, and off them
def test_zero_loss_damage_reproduces_the_healthy_run_exactly(zone):
    base = _bridge_case(20.0)
    damage = [{"start": zone[0], "end": zone[1], "stiffness_loss": 0.0}]
    healthy, zero = vbi.simulate(base), vbi.simulate({**base, "bridge": {**base["bridge"], "damage": damage}})
    assert_array_equal(zero.midspan_displacement.values, healthy.midspan_displacement.values)
    assert_array_equal(zero.bending_moment.values, healthy.bending_moment.values)


def test_bearing_reactions_are_their_spring_forces_and_carry_the_load():
    k, load = 5.0e8, 100e3
    bridge = {
        "spans": [12.5, 12.5],
        "elements": 10,
        "supports": ["pinned", {"vertical_stiffness": k}, "roller"],
    }
    ds = vbi.simulate(_force_crossing(bridge, 2.5, load))
    support = list(ds.section_label.values).index("support2")
    spring = -k * ds.static_section_displacement.values[:, support]
    assert_allclose(ds.static_support_vertical_reaction.values[:, 1], spring, rtol=1e-9, atol=1e-6)
    on = ds.on_deck.values[:, 0]
    assert_allclose(ds.static_support_vertical_reaction.values[on].sum(axis=1), load, rtol=1e-9)
    # a yielding middle bearing carries less than a rigid support's 11P/16 (load at midspan of span 1)
    middle = int(np.argmin(np.abs(ds.x_front.values - 6.25)))
    assert 0.3 * load < ds.static_support_vertical_reaction.values[middle, 1] < 11 * load / 16


def test_cli_modes_lists_each_mode_of_a_continuous_deck_with_its_kind(capsys, tmp_path):
    import json

    import yaml

    from vbi.cli import main

    path = tmp_path / "continuous.yaml"
    case = {**_bridge_case(10.0), "bridge": {"spans": [20.0, 20.0], **DECK, "elements": 20}}
    path.write_text(yaml.safe_dump(case))
    assert main(["modes", str(path), "--json", "--count", "8"]) == 0
    modes = json.loads(capsys.readouterr().out)
    bending = [m["frequency_hz"] for m in modes if m["kind"] == ModeKind.BENDING]
    axial = [m["frequency_hz"] for m in modes if m["kind"] == ModeKind.AXIAL]
    assert_allclose(bending[:2], Bridge(spans=(20.0, 20.0), **DECK, elements=20).bending_frequencies(2))
    assert_allclose(axial[0], np.sqrt(2.87e9 * 0.9212 / 2303.0) / (4 * 40.0), rtol=0.005)  # pinned-free bar


def test_compact_index_answers_by_value_and_reports_a_missing_dof_every_time():
    """compact_index keeps its answers by the arguments' values: the same columns read from two
    kept sets get each its own positions, an equal array (not the same object) the kept answer,
    and a DOF missing from the kept set is an error each time it is asked, never a kept zero."""
    from vbi.bridge import compact_index

    columns = np.array([[3, 5], [7, 9]])
    kept = np.array([1, 3, 5, 7, 9])
    assert compact_index(kept, columns).tolist() == [[1, 2], [3, 4]]
    assert compact_index(np.array([3, 5, 7, 9]), columns).tolist() == [[0, 1], [2, 3]]
    assert compact_index(kept.copy(), columns.copy()).tolist() == [[1, 2], [3, 4]]
    held = np.array([[False, False], [False, True]])
    assert compact_index(np.array([3, 5, 7]), columns, held).tolist() == [[0, 1], [2, 0]]
    for _ in range(2):
        with pytest.raises(ValueError, match=r"free DOFs \[9\] are not in the kept history"):
            compact_index(np.array([3, 5, 7]), columns)


def test_reactions_read_only_the_supports_that_act_in_each_direction(load):
    """A roller has no horizontal reaction, so the axial pass reads the DOFs of the supports that
    hold the deck horizontally only (the pinned end, a bearing's horizontal spring); the rollers'
    horizontal reactions stay exactly zero, the pinned end's and the bearing's carry the load."""
    from vbi.simulation import prepare_bridge

    case = load("section4-bridge", "motion.acceleration=2.5")
    bearing = {"vertical_stiffness": 2.0e9, "horizontal_stiffness": 1.0e8}
    section = {key: value for key, value in case["bridge"].items() if key != "span"}
    case["bridge"] = {**section, "spans": [12.5, 12.5], "supports": ["pinned", "roller", bearing]}
    case = vbi.load_case(case)
    deck = vbi.bridge.bridge_from_case(case["bridge"])
    read = prepare_bridge(deck, 0.005).axial_read
    to_free = deck.axial.global_to_free()
    beside_pinned, roller, end = to_free[1], to_free[deck.node_at(12.5)], to_free[deck.node_at(25.0)]
    assert beside_pinned in read and end in read and roller not in read
    ds = vbi.simulate(case)
    horizontal = ds.support_horizontal_reaction.values
    assert np.all(horizontal[:, 1] == 0.0)
    assert np.abs(horizontal[:, 0]).max() > 1e3 and np.abs(horizontal[:, 2]).max() > 0.0


def _global(sub, history, kept):
    """A free-DOF history (fields, nt, kept.size) of the DOFs ``kept`` at every global DOF (held: 0)."""
    out = np.zeros((history.shape[0], history.shape[1], sub.n_global))
    out[..., sub.free[kept]] = history
    return out


def _sections_by_element_equilibrium(deck, history, loads, kept):
    """Section responses from each section's element, ``K_e u + C_e v + M_e a`` plus the
    consistent loads of the contacts on it (down), dense per element: the second method."""
    alpha, beta = deck.rayleigh
    field = _global(deck.bending, history, kept)
    out = {name: [] for name in vbi.bridge.SECTION_VARIABLES}
    for element, end in zip(deck.recovery.elements, deck.recovery.ends, strict=True):
        stiffness, mass = deck.element_matrices(int(element))
        u = field[:, :, 2 * element : 2 * element + 4]
        forces = u[0] @ stiffness.T
        if history.shape[0] == 3:
            forces = forces + u[1] @ (alpha * mass + beta * stiffness).T + u[2] @ mass.T
        on = (loads.bending_index[:, :, 0] == 2 * element) & (loads.bending_values[:, :, 2 * end] != 1.0)
        forces = forces + np.einsum("tcj,tc->tj", loads.bending_values * on[..., None], loads.vertical)
        w = 2 * (element + end)
        out["section_displacement"].append(field[0, :, w])
        out["section_acceleration"].append(field[2, :, w] if history.shape[0] == 3 else 0.0 * field[0, :, w])
        out["bending_moment"].append(-forces[:, 1] if end == 0 else forces[:, 3])
        out["shear_force"].append(forces[:, 0] if end == 0 else -forces[:, 2])
    return {name: np.column_stack(values) for name, values in out.items()}


def _reactions_by_support_rows(deck, histories, loads, kept):
    """Support reactions from the supports' rows of the unconstrained ``M a + C v + K u`` less the
    contacts' consistent nodal force there (+ up, + along x): the second method."""
    out = {}
    for field_name, variable in vbi.bridge.REACTIONS.items():
        sub = getattr(deck, field_name)
        field = _global(sub, histories[field_name], kept[field_name])
        if field_name == "bending":
            index, values, force = loads.bending_index, loads.bending_values, -loads.vertical
        else:
            index, values, force = loads.axial_index, loads.axial_values, loads.axial
        _, nodes, active = deck.recovery.supports[field_name]
        rows = (2 if field_name == "bending" else 1) * nodes
        nodal = np.stack([np.einsum("tcj,tc->t", values * (index == row), force) for row in rows], axis=1)
        matrices = (sub.full_stiffness, sub.full_damping, sub.full_mass)
        reaction = sum(field[k] @ matrices[k][rows].T for k in range(3)) - nodal
        out[variable] = np.where(active, reaction, 0.0)
    return out


def test_section_forces_and_reactions_match_element_and_support_equilibrium():
    """section_responses and support_reactions (one compiled pass each, from the deck's recovery
    plan) against the equilibrium written out densely: each section's element ``K_e u + C_e v +
    M_e a`` with the loads on it, each support's row of the unconstrained ``M a + C v + K u``
    less the nodal loads. A three-span deck with a bearing and two extra sections, a car on a
    rough road, the dynamic histories of the kept DOFs, the axial field and the static deck."""
    from vbi import bench, simulation
    from vbi.bridge import DeckLoads, section_responses, support_reactions

    case = bench.cases()["continuous"]
    bearing = {"vertical_stiffness": 2e9, "horizontal_stiffness": 1e8}
    deck_section = {
        **case["bridge"],
        "sections": [3.0, 31.7],
        "supports": ["pinned", bearing, "roller", "roller"],
    }
    case = vbi.load_case(
        {**case, "bridge": deck_section}, ["road.profile=iso8608", "road.class=C", "road.seed=3"]
    )
    run = simulation.prepare_run(simulation.with_time_step(case))
    result = simulation._solved(run)
    deck, prepared, weights = run.bridge, run.prepared, run.weights
    normal = run.vehicle.static_loads + result.spring_force
    loads = DeckLoads(normal, 0.3 * normal, *weights["bending"][:2], *weights["axial"][:2])
    axial = prepared.axial.response(
        simulation._contacts(run.axial_weights, run.road, run.motion.velocity), 0.3 * normal,
        weights["bending"][3], run.motion.positions, prepared.axial_ends, prepared.axial_read,
    )  # fmt: skip
    for history in (result.bridge, result.bridge[:1]):  # moving, and a static deck's displacement
        one_pass = section_responses(deck, history, loads, result.dofs)
        dense = _sections_by_element_equilibrium(deck, history, loads, result.dofs)
        for name, values in dense.items():
            scale = np.max(np.abs(values)) if np.any(values) else 1.0
            assert_allclose(one_pass[name], values, rtol=1e-9, atol=1e-9 * scale, err_msg=name)
    histories = {"bending": result.bridge, "axial": axial}
    kept = {"bending": result.dofs, "axial": prepared.axial_read}
    one_pass = support_reactions(deck, histories, loads, kept)
    for name, values in _reactions_by_support_rows(deck, histories, loads, kept).items():
        assert np.any(values != 0.0), name
        assert_allclose(one_pass[name], values, rtol=1e-9, atol=1e-9 * np.max(np.abs(values)), err_msg=name)
