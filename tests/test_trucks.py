"""The planar trucks (half_car, truck, tractor_semitrailer): statics, frequencies, the reduction
of the articulated truck, the varied-speed pitch terms and bad input.

Conventions (docs/conventions.md): z up; pitch nose-down positive, so an upward force ``F`` a
distance ``d`` behind a body's centre of mass pitches it by ``+d F`` and a forward force ``F``
a height ``e`` above it by ``+e F``. Every reference below is written from the free bodies,
not read from the code.
"""

import numpy as np
import pytest
from data import SECTION4_DECK, TRUCK, preset_keys
from numpy.testing import assert_allclose

import vbi
from vbi.vehicle import GRAVITY, half_car, tractor_semitrailer, truck

g = GRAVITY

HALF_CAR = {
    "body_mass": 10000.0,
    "pitch_inertia": 20000.0,
    "wheel_mass": [800.0, 1000.0],
    "front_axle_distance": 1.5,
    "rear_axle_distance": 2.5,
    "suspension_stiffness": [8.0e5, 1.0e6],
    "tyre_stiffness": [1.5e6, 2.0e6],
    "suspension_damping": 1.0e4,
    "tyre_damping": [1.0e4, 2.0e4],
    "cg_height": 1.0,
}
# VBI-2D's Vehicle_2A3 with the preset's assumed heights: the preset's own keys
SEMITRAILER = preset_keys("vbi2d_tractor_semitrailer")


def series(suspension, tyre):
    """Suspension and tyre in series [N/m]."""
    suspension, tyre = np.asarray(suspension, dtype=float), np.asarray(tyre, dtype=float)
    return suspension * tyre / (suspension + tyre)


def steady_tyre_load_change(model, acceleration, drag=0.0):
    """Change of each tyre's compressive load in the steady state under a constant ``ax`` and
    drag on a flat rigid road [N], and the steady ``q``."""
    forcing = model.forcing(np.array([acceleration]), np.array([drag]))[0]
    q = model.static_response(np.zeros(model.n_contact), forcing)
    return -model.contact_stiffness * (model.contact_vectors @ q), q


def semitrailer_statics(p):
    """The articulated truck at rest on a flat rigid road, from the two bodies' equilibrium.

    Unknowns ``z1, theta1, theta2`` and the kingpin load ``P`` (up on the trailer, down on the
    tractor), with ``z2 = z1 + b1 theta1 + a2 theta2`` (the hinge). Each axle is its suspension
    and tyre in series ``ke``; its wheel's weight loads the tyre alone, so the suspension force
    at a body point that sits at ``y`` is ``S = -ke (y + m_w g / k_t)``. Equilibrium:
    tractor ``sum S = m1 g + P``, ``sum d S - b1 P = 0``; trailer ``sum S + P = m2 g``,
    ``sum d S - a2 P = 0``. Returns the tyre loads ``W = S + m_w g`` and ``P`` [N].
    """
    ks, kt, mw = (
        np.array(p[key], dtype=float) for key in ("suspension_stiffness", "tyre_stiffness", "wheel_mass")
    )
    ke = series(ks, kt)
    b1, a2 = p["fifth_wheel_tractor_distance"], p["fifth_wheel_trailer_distance"]
    d_t, d_s = np.array(p["tractor_axle_distances"]), np.array(p["trailer_axle_distances"])
    n_t = d_t.size
    # y of each axle's body point over (z1, theta1, theta2)
    y = np.zeros((ke.size, 3))
    y[:n_t] = np.column_stack([np.ones(n_t), d_t, np.zeros(n_t)])
    y[n_t:] = np.column_stack([np.ones(d_s.size), np.full(d_s.size, b1), a2 + d_s])
    offset = mw * g / kt
    s_of_q, s_0 = -ke[:, None] * y, -ke * offset  # S = s_of_q (z1, theta1, theta2) + s_0
    tractor, trailer = slice(0, n_t), slice(n_t, None)
    d = np.concatenate([d_t, d_s])
    equations = [  # coefficients over (z1, theta1, theta2, P), right-hand side
        (np.append(s_of_q[tractor].sum(0), -1.0), p["tractor_mass"] * g - s_0[tractor].sum()),
        (np.append(d[tractor] @ s_of_q[tractor], -b1), -d[tractor] @ s_0[tractor]),
        (np.append(s_of_q[trailer].sum(0), 1.0), p["trailer_mass"] * g - s_0[trailer].sum()),
        (np.append(d[trailer] @ s_of_q[trailer], -a2), -d[trailer] @ s_0[trailer]),
    ]
    system, rhs = np.array([row for row, _ in equations]), np.array([value for _, value in equations])
    solution = np.linalg.solve(system, rhs)
    suspension = s_of_q @ solution[:3] + s_0
    return suspension + mw * g, float(solution[3])


def test_half_car_static_axle_loads_follow_the_lever_rule():
    p = HALF_CAR
    a, b, mb = p["front_axle_distance"], p["rear_axle_distance"], p["body_mass"]
    front = mb * g * b / (a + b) + p["wheel_mass"][0] * g
    rear = mb * g * a / (a + b) + p["wheel_mass"][1] * g
    # a linear solve of the springs: exact but for rounding
    assert_allclose(half_car(**p).static_loads, [front, rear], rtol=1e-12)


@pytest.mark.parametrize("pitch_coupling", [False, True])
def test_half_car_on_rigid_tyres_bounces_and_pitches_on_its_suspensions(pitch_coupling):
    """With rigid tyres the wheels stand still: the body (m, I) on two springs ``kf`` at ``a``
    ahead and ``kr`` at ``b`` behind, stiffness ``[[kf + kr, -kf a + kr b], [., kf a^2 + kr b^2 -
    m g h]]`` (the last term with pitch coupling), has ``omega^2`` the roots of
    ``m I w^4 - (m K_tt + I K_zz) w^2 + K_zz K_tt - K_zt^2 = 0``."""
    p = {**HALF_CAR, "tyre_stiffness": 1e12, "pitch_coupling": pitch_coupling}
    m, inertia, a, b, h = p["body_mass"], p["pitch_inertia"], 1.5, 2.5, p["cg_height"]
    kf, kr = p["suspension_stiffness"]
    k_zz, k_zt = kf + kr, -kf * a + kr * b
    k_tt = kf * a**2 + kr * b**2 - (m * g * h if pitch_coupling else 0.0)
    sum_, product = (m * k_tt + inertia * k_zz) / (m * inertia), (k_zz * k_tt - k_zt**2) / (m * inertia)
    roots = np.sort(
        [(sum_ - np.sqrt(sum_**2 - 4 * product)) / 2, (sum_ + np.sqrt(sum_**2 - 4 * product)) / 2]
    )
    model = half_car(**p)
    stiffness, _ = model.coupled_matrices()
    omega2 = np.sort(np.linalg.eigvals(np.linalg.solve(model.mass, stiffness)).real)[:2]
    # tyres 1e6 times stiffer than the suspensions: the springs in series and the wheel masses
    # shift the body frequencies by ~ ks / kt = 1e-6
    assert_allclose(omega2, roots, rtol=1e-5)


def test_a_two_axle_truck_is_the_half_car():
    p = HALF_CAR
    two = truck(
        p["body_mass"], p["pitch_inertia"], [-p["front_axle_distance"], p["rear_axle_distance"]],
        p["suspension_stiffness"], p["tyre_stiffness"], p["wheel_mass"], p["suspension_damping"],
        p["tyre_damping"], p["cg_height"],
    )  # fmt: skip
    car = half_car(**p)
    names = ("mass", "damping", "stiffness", "contact_vectors", "contact_stiffness", "contact_damping",
             "static_loads", "axle_offsets", "accel_forcing", "drag_forcing", "driven", "axle")  # fmt: skip
    for name in names:
        assert_allclose(getattr(two, name), getattr(car, name), rtol=1e-14, atol=0, err_msg=name)
    assert two.total_mass == car.total_mass == 10000.0 + 1800.0
    assert list(car.driven) == [False, True]  # the rear axle drives, as the car's (section 2.3)
    assert_allclose(car.axle_offsets, [0.0, -4.0])


def test_three_axle_truck_static_loads_follow_the_rigid_body_on_springs():
    """The body at rest: each axle's point ``z + d theta`` sits on its suspension and tyre in
    series ``ke``, the wheel's weight on the tyre alone: ``S = -ke (z + d theta + m_w g / k_t)``;
    ``sum S = mb g`` and ``sum d S = 0`` give ``(z, theta)`` (2 x 2), and ``W = S + m_w g``."""
    p = TRUCK
    ke = series(p["suspension_stiffness"], p["tyre_stiffness"])
    d, mw, kt = np.array(p["axle_distances"]), np.array(p["wheel_mass"]), np.array(p["tyre_stiffness"])
    offset = mw * g / kt
    system = -np.array([[ke.sum(), ke @ d], [ke @ d, ke @ d**2]])
    rhs = np.array([p["body_mass"] * g + ke @ offset, ke @ (d * offset)])
    z, theta = np.linalg.solve(system, rhs)
    loads = -ke * (z + d * theta + offset) + mw * g
    model = truck(**p)
    assert_allclose(model.static_loads, loads, rtol=1e-10)
    assert_allclose(model.static_loads.sum(), (p["body_mass"] + mw.sum()) * g, rtol=1e-12)
    assert model.n_dof == 5 and list(model.driven) == [False, True, True]
    assert_allclose(model.axle_offsets, [0.0, -4.0, -5.4])


def test_tractor_semitrailer_static_loads_follow_the_two_bodies_and_the_fifth_wheel():
    p = SEMITRAILER
    loads, kingpin = semitrailer_statics(p)
    model = tractor_semitrailer(**p)
    weight = (p["tractor_mass"] + p["trailer_mass"] + sum(p["wheel_mass"])) * g
    assert_allclose(loads.sum(), weight, rtol=1e-12)  # the reference carries the whole weight
    assert_allclose(model.static_loads, loads, rtol=1e-10)
    assert_allclose(model.static_loads.sum(), weight, rtol=1e-12)
    assert_allclose(model.fifth_wheel[3], kingpin, rtol=1e-10)
    # the trailer's weight is split between the fifth wheel and its axles
    trailer_axles = loads[2:] - np.array(p["wheel_mass"][2:]) * g
    assert_allclose(kingpin + trailer_axles.sum(), p["trailer_mass"] * g, rtol=1e-12)
    assert 0.0 < kingpin < p["trailer_mass"] * g


def _semitrailer_rows(p):
    """``z2``'s row over ``q = [z1, theta1, theta2, w_1..w_5]`` and each axle's body point."""
    b1, a2 = p["fifth_wheel_tractor_distance"], p["fifth_wheel_trailer_distance"]
    z2 = np.array([1.0, b1, a2, 0, 0, 0, 0, 0])
    theta2 = np.eye(8)[2]
    points = [np.eye(8)[0] + d * np.eye(8)[1] for d in p["tractor_axle_distances"]]
    points += [z2 + d * theta2 for d in p["trailer_axle_distances"]]
    return z2, theta2, np.array(points)


def test_semitrailer_mass_and_stiffness_keep_the_two_bodies_energies():
    """``T^T M T``: the kinetic energy of any velocity is the two bodies' and the wheels' own,
    with ``z2' = z1' + b1 theta1' + a2 theta2'``; and (no pitch coupling) the strain energy of
    any displacement is the suspensions' and tyres' on a rigid road."""
    p = {**SEMITRAILER, "pitch_coupling": False}
    model = tractor_semitrailer(**p)
    z2, theta2, points = _semitrailer_rows(p)
    ks, kt, mw = (np.array(p[key]) for key in ("suspension_stiffness", "tyre_stiffness", "wheel_mass"))
    rng = np.random.default_rng(7)
    for v in rng.normal(size=(5, 8)):
        bodies = (p["tractor_mass"] * v[0] ** 2 + p["tractor_pitch_inertia"] * v[1] ** 2
                  + p["trailer_mass"] * (z2 @ v) ** 2 + p["trailer_pitch_inertia"] * v[2] ** 2)  # fmt: skip
        assert_allclose(0.5 * v @ model.mass @ v, 0.5 * (bodies + mw @ v[3:] ** 2), rtol=1e-12)
        stiffness, _ = model.coupled_matrices()
        springs = ks @ (v[3:] - points @ v) ** 2 + kt @ v[3:] ** 2
        assert_allclose(0.5 * v @ stiffness @ v, 0.5 * springs, rtol=1e-12)
    assert_allclose(model.responses["trailer_bounce"], z2)
    assert_allclose(model.responses["trailer_pitch"], theta2)


def test_semitrailer_motion_satisfies_both_bodies_with_the_fifth_wheel_force_between_them():
    """At any state on a rigid road, the reduced model's accelerations and its fifth-wheel force
    ``F`` (+ up on the trailer) satisfy each body's own equations: tractor ``m1 z1'' = sum Fs -
    F``, ``I1 theta1'' = sum d Fs - b1 F``; trailer ``m2 z2'' = sum Fs + F``,
    ``I2 theta2'' = sum d Fs - a2 F`` (suspension forces ``Fs`` up on the bodies)."""
    p = {**SEMITRAILER, "pitch_coupling": False}
    model = tractor_semitrailer(**p)
    z2, theta2, points = _semitrailer_rows(p)
    ks, cs = np.array(p["suspension_stiffness"]), np.full(5, p["suspension_damping"])
    d = np.array(p["tractor_axle_distances"] + p["trailer_axle_distances"])
    b1, a2 = p["fifth_wheel_tractor_distance"], p["fifth_wheel_trailer_distance"]
    stiffness, damping = model.coupled_matrices()
    rng = np.random.default_rng(11)
    q, dq = rng.normal(size=8) * 1e-2, rng.normal(size=8) * 1e-1
    ddq = np.linalg.solve(model.mass, -stiffness @ q - damping @ dq)
    k_row, c_row, m_row, static = model.fifth_wheel
    force = k_row @ q + c_row @ dq + m_row @ ddq  # the dynamic part (static: the kingpin load)
    fs = ks * (q[3:] - points @ q) + cs * (dq[3:] - points @ dq)
    tractor, trailer = slice(0, 2), slice(2, None)
    scale = np.abs(fs).max()
    assert_allclose(p["tractor_mass"] * ddq[0], fs[tractor].sum() - force, atol=1e-9 * scale)
    assert_allclose(p["tractor_pitch_inertia"] * ddq[1], d[tractor] @ fs[tractor] - b1 * force,
                    atol=1e-9 * scale)  # fmt: skip
    assert_allclose(p["trailer_mass"] * (z2 @ ddq), fs[trailer].sum() + force, atol=1e-9 * scale)
    assert_allclose(p["trailer_pitch_inertia"] * (theta2 @ ddq), d[trailer] @ fs[trailer] - a2 * force,
                    atol=1e-9 * scale)  # fmt: skip
    assert static == pytest.approx(semitrailer_statics(p)[1], rel=1e-10)


@pytest.mark.parametrize(
    "model",
    [half_car(**HALF_CAR), truck(**TRUCK), tractor_semitrailer(**SEMITRAILER)],
    ids=["half_car", "truck", "tractor_semitrailer"],
)
def test_coasting_on_drag_alone_gives_no_pitch_moment(model):
    """No tyre force: the whole vehicle (wheels included) decelerates at ``ax = -Fd / m``. The
    drag is shared by mass, each share at its part's centre of mass, so inertia and drag
    cancel on every body (as the car's eq. 3 with ``mb ax = -Fd``)."""
    drag = 3000.0
    coasting = model.forcing(np.array([-drag / model.total_mass]), np.array([drag]))[0]
    assert_allclose(coasting, 0.0, atol=1e-12 * drag)
    braking = model.forcing(np.array([-3.0]), np.array([0.0]))[0]
    assert braking[model.body_dofs["pitch"]] > 0.0  # braking pitches the (tractor's) nose down


def test_steady_braking_on_the_half_car_transfers_the_free_body_load_to_the_front():
    """Moments of the whole half car about its rear contact in the steady state: the body's
    inertia ``-mb ax`` acts ``h`` above the road (the tyre forces and, lumped there, the wheels'
    inertia at road level have no arm), and as the body pitches by ``theta`` its weight moves
    ``h theta`` ahead of its axles: ``dN_f L = -mb h ax + mb g h theta``. The axles' series springs
    ``ke`` give ``theta = dN_f (1 / ke_f + 1 / ke_r) / L`` (``dN_r = -dN_f``), so
    ``dN_f = -mb h ax / (L - mb g h (1 / ke_f + 1 / ke_r) / L)``: positive when braking."""
    p = HALF_CAR
    mb, h, wheelbase = p["body_mass"], p["cg_height"], 4.0
    ke = series(p["suspension_stiffness"], p["tyre_stiffness"])
    ax = -4.0
    expected = -mb * h * ax / (wheelbase - mb * g * h * (1 / ke[0] + 1 / ke[1]) / wheelbase)
    change, q = steady_tyre_load_change(half_car(**p), ax)
    assert_allclose(change, [expected, -expected], rtol=1e-10)
    assert q[1] > 0.0  # nose down
    # the gravity term is a 2 % correction here: without it the transfer is m h |ax| / L = 10 kN
    assert expected == pytest.approx(mb * h * -ax / wheelbase, rel=0.03)


def test_steady_braking_on_the_semitrailer_satisfies_both_bodies_free_body_diagrams():
    """Steady braking at ``ax`` (no drag): each axle's tyre takes ``F W_j / W`` (``F = m ax``,
    shared by static load, as ``tyres.braking_split: null``), of which its wheel's inertia
    ``m_w ax`` stays at road level and the rest reaches its body there. The trailer's horizontal
    balance gives the fifth wheel's longitudinal force on it, ``H = m2 ax - sum_trailer (F W_j / W
    - m_w ax)``, acting ``h5`` above the road. Vertically the load changes ``dN`` balance with
    the kingpin's change ``dP = -sum_trailer dN`` (the tractor carries it: ``sum_tractor dN =
    dP``), and each body's moments about its centre of mass balance, with the static vertical
    forces (``S`` at road level, ``P`` at ``h5``) turning with the body: a force ``F`` acting
    ``e`` below the centre of mass adds ``e F theta``."""
    p = SEMITRAILER
    model = tractor_semitrailer(**p)
    loads, kingpin = semitrailer_statics(p)
    mw = np.array(p["wheel_mass"])
    m = p["tractor_mass"] + p["trailer_mass"] + mw.sum()
    h1, h2, h5 = p["tractor_cg_height"], p["trailer_cg_height"], p["fifth_wheel_height"]
    b1, a2 = p["fifth_wheel_tractor_distance"], p["fifth_wheel_trailer_distance"]
    ax = -4.0
    change, q = steady_tyre_load_change(model, ax)
    theta1, theta2 = q[1], q[2]
    tractor, trailer = slice(0, 2), slice(2, None)
    to_body = m * ax * loads / loads.sum() - mw * ax  # horizontal force each axle passes to its body
    horizontal = p["trailer_mass"] * ax - to_body[trailer].sum()
    suspension = loads - mw * g
    d_t, d_s = np.array(p["tractor_axle_distances"]), np.array(p["trailer_axle_distances"])
    d_p = -change[trailer].sum()
    scale = np.abs(change).max() * 10.0  # [N m]
    assert_allclose(change[tractor].sum(), d_p, atol=1e-9 * scale)
    trailer_moment = (d_s @ change[trailer] - a2 * d_p
                      - h2 * to_body[trailer].sum() + (h5 - h2) * horizontal
                      + (h2 * suspension[trailer].sum() + (h2 - h5) * kingpin) * theta2)  # fmt: skip
    tractor_moment = (d_t @ change[tractor] - b1 * d_p
                      - h1 * to_body[tractor].sum() - (h5 - h1) * horizontal
                      + (h1 * suspension[tractor].sum() - (h1 - h5) * kingpin) * theta1)  # fmt: skip
    assert_allclose([trailer_moment, tractor_moment], 0.0, atol=1e-9 * scale)
    assert change[0] > 0.0  # the steer axle loads up
    k_row, _, _, static = model.fifth_wheel
    assert_allclose(k_row @ q + static, kingpin + d_p, rtol=1e-10)


@pytest.mark.parametrize(
    ("build", "changes", "message"),
    [
        (truck, {"tyre_stiffness": [1e6, 1e6]},
         "vehicle.tyre_stiffness: got 2 values, expected 3 (one per axle)"),
        (truck, {"axle_distances": [0.5]}, "vehicle.axle_distances: got 1 axle(s), expected at least 2"),
        (truck, {"axle_distances": [-1.5, 3.9, 2.5]}, "vehicle.axle_distances: got axles at"),
        (truck, {"driven_axles": [3]}, "vehicle.driven_axles: got [3], expected at least one axle index"),
        (half_car, {"wheel_mass": [800.0, 1000.0, 900.0]}, "vehicle.wheel_mass: got 3 values, expected 2"),
        (tractor_semitrailer, {"suspension_damping": [1e3] * 4}, "vehicle.suspension_damping: got 4 values, "
                                                                 "expected 5 (one per axle)"),
        (tractor_semitrailer, {"trailer_axle_distances": [-6.0, 1.0]}, "expected behind its rear axle"),
    ],
)  # fmt: skip
def test_bad_trucks_are_refused_naming_the_key(build, changes, message):
    base = {truck: TRUCK, half_car: HALF_CAR, tractor_semitrailer: SEMITRAILER}[build]
    with pytest.raises(vbi.CaseError) as error:
        build(**{**base, **changes})
    assert message in str(error.value)


@pytest.mark.parametrize(
    ("vehicle", "message"),
    [
        ({"model": "truck", **TRUCK, "axle_distances": [0.5], "suspension_stiffness": 1e6,
          "tyre_stiffness": 1e6, "wheel_mass": 500.0, "suspension_damping": 0.0}, "vehicle.axle_distances"),
        ({"model": "tractor_semitrailer", **SEMITRAILER, "tyre_stiffness": [1e6] * 3},
         "vehicle.tyre_stiffness: got 3 values, expected 5 (one per axle)"),
    ],
)  # fmt: skip
def test_bad_trucks_in_a_case_are_refused_naming_the_key(vehicle, message):
    with pytest.raises(vbi.CaseError, match=message.replace("(", r"\(").replace(")", r"\)")):
        vbi.load_case({"bridge": SECTION4_DECK, "vehicle": vehicle, "motion": {"speed": 20.0}})
