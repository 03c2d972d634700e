"""Time stepping: Newmark for the bridge and the coupled system, RK4 for the vehicle alone.

Three coupled solvers, which must agree:

``direct``
    Vehicle and bridge advanced together each step with one Newmark scheme (average
    acceleration, ``gamma = 1/2``, ``beta = 1/4``). Stacking the bridge bending DOFs and the
    vehicle DOFs as ``y``, each step solves ``(A + P Q^T) y = b``: ``A`` is block-diagonal
    and constant (the bridge's effective matrix ``K + 4/dt^2 M + 2/dt C``, Cholesky-factored
    once in band storage, and the vehicle's small effective matrix, inverted once), and
    ``P Q^T`` is the rank-``n_contact`` contact term whose vectors move with the contacts
    (``p_i = [N_i(x); -g_i]``, ``q_i = (k_i + 2 c_i / dt) p_i + c_i V [N_i'(x); 0]``, with
    ``N_i`` the element's Hermite shape functions). The Sherman-Morrison-Woodbury identity
    solves it with one back-substitution on the constant factor, the columns ``A^-1 p_i``
    (four weighted rows of ``A^-1``, formed once per deck and step size, or on large meshes a
    back-substitution each) and one ``n_contact x n_contact`` system: the bridge matrix is
    never re-factored.
    With unilateral tyres a flying contact drops out of the rank term for that step
    (:func:`coupled_kernel`).

``inter_history``
    The paper's iteration (section 3.1, after Zhang & Xia): the whole vehicle history is
    integrated by classical RK4 on the current deck profile (as Simulink does), then the
    whole bridge history by Newmark under those tyre loads, until the tyre loads of two
    iterations differ by less than a tolerance. Unilateral tyres are cut at zero load at
    every RK4 stage (:func:`rk4_kernel`).

``modal`` (:class:`BendingModes`)
    As ``direct``, with the bridge's bending field in its lowest modes instead of its
    finite-element DOFs: each mode stepped exactly under a force linear in the step (no
    Newmark period error), coupled to the vehicle's Newmark step by the same Woodbury solve
    (:func:`bridge_predict`, :func:`bridge_advance`), with the static response of the
    left-out modes added to the section forces (the mode-acceleration method).

The axial (longitudinal) motion of a straight beam is uncoupled from its bending, and it
does not feed back into the vertical problem, so it is solved afterwards under the
longitudinal tyre forces, which depend on the vertical loads: exactly, in its modes
(:class:`ModalSystem`), because its modes reach far beyond what the bending step resolves.

Conventions: z up; loads ``N_i`` compressive (pressing the deck down); SI units.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit

from vbi.bridge import lower_band


class ConvergenceError(RuntimeError):
    """The inter-history iteration did not converge."""


class ContactError(RuntimeError):
    """A step's set of unilateral contacts in touch did not settle."""


@njit(cache=True)
def band_cholesky(band):
    """Cholesky factor of a symmetric positive-definite matrix in lower band storage.

    ``band[k, i] = A[i, i - k]``; returns ``L`` (``A = L L^T``) in the same storage, except
    that row 0 holds the reciprocals ``1 / L[i, i]``: the substitutions then multiply
    instead of divide, which halves their latency-bound cost.
    """
    bw = band.shape[0] - 1
    n = band.shape[1]
    lower = np.zeros_like(band)
    for j in range(n):
        s = band[0, j]
        for k in range(1, min(bw, j) + 1):
            s -= lower[k, j] ** 2
        if s <= 0.0:
            raise ValueError("matrix is not positive definite")
        d = np.sqrt(s)
        lower[0, j] = d
        for i in range(j + 1, min(n, j + bw + 1)):
            s = band[i - j, i]
            for p in range(max(0, i - bw), j):
                s -= lower[i - p, i] * lower[j - p, j]
            lower[i - j, i] = s / d
    for j in range(n):
        lower[0, j] = 1.0 / lower[0, j]
    return lower


@njit(cache=True)
def band_solve(lower, rhs):
    """Solve ``L L^T x = rhs`` with the factor of :func:`band_cholesky`."""
    x = np.empty((1, rhs.size))
    band_solve_into(lower, rhs, x, 0)
    return x[0]


@njit(cache=True, inline="always")
def band_solve_into(lower, rhs, out, row):
    """:func:`band_solve` writing the solution into ``out[row]`` (which may hold ``rhs``).

    The kernels index whole arrays (the row a parameter, not a view: :func:`coupled_kernel`). For
    the beam's bandwidth 3 the three latest values are carried as scalars: the substitutions
    are chains, each row waiting on the one before; carried in registers instead of stored and
    read back, and with the term on the value just solved taken last, each row waits on one
    multiply-add and one multiply (about half the time of the general loop).
    """
    bw = lower.shape[0] - 1
    n = lower.shape[1]
    if bw == 3 and n >= 3:
        a = rhs[0] * lower[0, 0]
        b = (rhs[1] - lower[1, 1] * a) * lower[0, 1]
        c = (rhs[2] - lower[2, 2] * a - lower[1, 2] * b) * lower[0, 2]
        out[row, 0], out[row, 1], out[row, 2] = a, b, c
        for i in range(3, n):
            value = (rhs[i] - lower[3, i] * a - lower[2, i] * b - lower[1, i] * c) * lower[0, i]
            out[row, i] = value
            a, b, c = b, c, value
        c = out[row, n - 1] * lower[0, n - 1]
        b = (out[row, n - 2] - lower[1, n - 1] * c) * lower[0, n - 2]
        a = (out[row, n - 3] - lower[2, n - 1] * c - lower[1, n - 2] * b) * lower[0, n - 3]
        out[row, n - 1], out[row, n - 2], out[row, n - 3] = c, b, a
        for i in range(n - 4, -1, -1):
            value = out[row, i] - lower[3, i + 3] * c - lower[2, i + 2] * b - lower[1, i + 1] * a
            value *= lower[0, i]
            out[row, i] = value
            c, b, a = b, a, value
        return
    for i in range(n):
        s = rhs[i]
        for k in range(min(bw, i), 0, -1):
            s -= lower[k, i] * out[row, i - k]
        out[row, i] = s * lower[0, i]
    for i in range(n - 1, -1, -1):
        s = out[row, i]
        for k in range(min(bw, n - 1 - i), 0, -1):
            s -= lower[k, i + k] * out[row, i + k]
        out[row, i] = s * lower[0, i]


@njit(cache=True, inline="always")
def _dot(a, b):
    s = 0.0
    for i in range(a.size):
        s += a[i] * b[i]
    return s


@njit(cache=True, inline="always")
def band_combination(mass_band, damping_band, d, v, a, a0, a1, a2, out, combined, stride=1):
    """``out = M (a0 d + a2 v + a) + C (a1 d + v)`` with ``M, C`` in lower band storage.

    ``combined`` (2, n) is scratch for the two bracketed vectors, formed once. With a
    ``stride``, the vectors hold ``stride`` interleaved systems (entry ``i stride + c`` of system
    ``c``) and the bands each entry once a system (:func:`vbi.ensemble.coupled_kernel_lanes`):
    band ``k`` is then a shift by ``k stride``.
    """
    n = d.size
    bw = mass_band.shape[0] - 1
    u, w = combined[0], combined[1]
    for i in range(n):
        u[i] = a0 * d[i] + a2 * v[i] + a[i]
        w[i] = a1 * d[i] + v[i]
    m0, c0 = mass_band[0], damping_band[0]
    for i in range(n):
        out[i] = m0[i] * u[i] + c0[i] * w[i]
    # below and above the diagonal in separate sweeps over 1-D slices, which the compiler
    # vectorises (indexing the 2-D bands inside the loop kept it scalar: 3x slower)
    for k in range(1, bw + 1):
        shift = k * stride
        m, c = mass_band[k, shift:], damping_band[k, shift:]
        below, above = out[shift:], out[: n - shift]
        u_below, w_below, u_above, w_above = u[: n - shift], w[: n - shift], u[shift:], w[shift:]
        for i in range(n - shift):
            below[i] += m[i] * u_below[i] + c[i] * w_below[i]
        for i in range(n - shift):
            above[i] += m[i] * u_above[i] + c[i] * w_above[i]


@njit(cache=True, inline="always")
def add_contact_loads(index, values, load, rhs):
    """``rhs -= sum_i N_i(x_i) load_i``: downward contact loads on the bridge DOFs."""
    for i in range(load.size):
        for j in range(index.shape[1]):
            if index[i, j] >= 0:
                rhs[index[i, j]] -= values[i, j] * load[i]


@njit(cache=True, inline="always")
def newmark_update(y, d, v, a, a0, a1, a2, out_d, out_v, out_a):
    """Average-acceleration update: the new displacement ``y`` gives velocity and acceleration."""
    for j in range(y.size):
        out_d[j] = y[j]
        out_v[j] = a1 * (y[j] - d[j]) - v[j]
        out_a[j] = a0 * (y[j] - d[j]) - a2 * v[j] - a[j]


@njit(cache=True, inline="always")
def _contact_rate(
    index, values, slopes, k, i, rate_factor, g, rows_b, rows_v, row, stiffness, damping, kq, cv
):
    """``k N_i.y_b + c N_i.(r y_b) + c V N_i'.y_b - kq g_i.y_v`` for ``y = (rows_b[row],
    rows_v[row])`` (``stiffness`` ``k``, ``damping`` ``c``, ``kq = k + 2 c / dt``, ``cv = c V``):
    the unknown part of contact ``i``'s force at step ``k``, ``r`` (``rate_factor``) the
    bridge's ``dv / dy``, ``g`` the contacts' vectors ``g_i`` (nc, nv)."""
    deflection, rate = 0.0, 0.0
    for j in range(index.shape[2]):
        dof = index[k, i, j]
        if dof >= 0:
            deflection += values[k, i, j] * rows_b[row, dof]
            rate += values[k, i, j] * rate_factor[dof] * rows_b[row, dof]
    vehicle_part = 0.0
    for m in range(rows_v.shape[1]):
        vehicle_part += g[i, m] * rows_v[row, m]
    slope = 0.0
    for j in range(index.shape[2]):
        if index[k, i, j] >= 0:
            slope += slopes[k, i, j] * rows_b[row, index[k, i, j]]
    return stiffness * deflection + damping * rate - kq * vehicle_part + cv * slope


@njit(cache=True, inline="always")
def small_solve(matrix, rhs):
    """Solve the small dense system ``matrix x = rhs`` in place (``x`` into ``rhs``; ``matrix`` is
    overwritten) by Gaussian elimination with partial pivoting, as LAPACK's ``gesv`` does, but
    without its call overhead and copies: measured in :func:`coupled_kernel`, 0.45 of its
    5.8 us a step went to ``np.linalg.solve`` allocating and calling LAPACK for a 4 x 4 system."""
    n = rhs.size
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(matrix[row, col]) > abs(matrix[pivot, col]):
                pivot = row
        if pivot != col:
            for j in range(n):
                matrix[col, j], matrix[pivot, j] = matrix[pivot, j], matrix[col, j]
            rhs[col], rhs[pivot] = rhs[pivot], rhs[col]
        inverse = 1.0 / matrix[col, col]
        for row in range(col + 1, n):
            factor = matrix[row, col] * inverse
            if factor != 0.0:
                for j in range(col + 1, n):
                    matrix[row, j] -= factor * matrix[col, j]
                rhs[row] -= factor * rhs[col]
    for row in range(n - 1, -1, -1):
        s = rhs[row]
        for j in range(row + 1, n):
            s -= matrix[row, j] * rhs[j]
        rhs[row] = s / matrix[row, row]


@njit(cache=True, inline="always")
def bridge_rate_factor(bridge_system, a1):
    """``r = dv / dy`` of each bridge DOF in a step: ``2 / dt`` (Newmark) or ``H1 / H0`` (exact modes)."""
    steps = bridge_system[4]
    nb = bridge_system[1].shape[1]
    if steps.shape[0] == 0:
        return np.full(nb, a1)
    return steps[:, 1, 3] / steps[:, 0, 3]


@njit(cache=True, inline="always")
def bridge_predict(bridge_system, state, force, rate_factor, a0, a1, a2, base, offset, known, combined):
    """The known parts of the bridge's step from its ``state`` (3, nb: displacement, velocity,
    acceleration): ``A y = base + f_new`` and ``v_new = r y + offset`` (``r``: :func:`bridge_rate_factor`).

    Newmark (average acceleration) on the banded system, or, for a system with exact modal
    steps (:class:`BendingModes`), each mode's exact step under a force linear in the step,
    ``y = known + H0 (p_new - p)`` from the step's start force ``p`` (``force``), so
    ``A = diag(1 / H0)`` and ``base = known / H0``. ``combined`` (2, nb) is scratch.
    """
    _, mass_band, damping_band, _, steps, _ = bridge_system
    d, v, a = state[0], state[1], state[2]
    if steps.shape[0] == 0:
        band_combination(mass_band, damping_band, d, v, a, a0, a1, a2, base, combined)
        for j in range(d.size):
            offset[j] = -(a1 * d[j] + v[j])
        return
    for m in range(d.size):
        step = steps[m]
        c = step[0, 0] * d[m] + step[0, 1] * v[m] + (step[0, 2] - step[0, 3]) * force[m]
        known[m] = c
        base[m] = c / step[0, 3]
        offset[m] = (
            step[1, 0] * d[m] + step[1, 1] * v[m] + (step[1, 2] - step[1, 3]) * force[m] - rate_factor[m] * c
        )


@njit(cache=True, inline="always")
def bridge_advance(bridge_system, y, state, new, force, rate_factor, a0, a1, a2, known, offset):
    """The ``new`` state (3, nb) after ``state`` from the solved ``y`` (:func:`bridge_predict`); an
    exact modal system also updates ``force`` to the new step's modal force."""
    _, _, damping_band, stiffness_band, steps, _ = bridge_system
    d, v, a = state[0], state[1], state[2]
    out_d, out_v, out_a = new[0], new[1], new[2]
    if steps.shape[0] == 0:
        newmark_update(y, d, v, a, a0, a1, a2, out_d, out_v, out_a)
        return
    for m in range(y.size):
        out_d[m] = y[m]
        out_v[m] = rate_factor[m] * y[m] + offset[m]
        force[m] = (y[m] - known[m]) / steps[m, 0, 3]
        out_a[m] = force[m] - damping_band[0, m] * out_v[m] - stiffness_band[0, m] * y[m]


#: Passes of the unilateral contact's active-set iteration within one step before giving up.
MAX_CONTACT_PASSES = 8


@njit(cache=True)
def bridge_kernel(dt, bridge_system, index, values, load, initial, keep, deck):
    """Newmark (average acceleration) march of the bridge alone under prescribed loads.

    Parameters
    ----------
    dt : float
        Time step [s].
    bridge_system : tuple
        :attr:`NewmarkSystem.kernel_arguments`: ``(factor, mass_band, damping_band,
        stiffness_band, exact_steps, effective_inverse)``, the band Cholesky factor of the effective matrix
        ``K + 4/dt^2 M + 2/dt C`` and ``M``, ``C``, ``K`` in lower band storage (Newmark), or
        for modes stepped exactly (``exact_steps`` not empty) the factor of ``diag(1 / H0)``
        (:func:`bridge_predict`).
    index, values : ndarray, shape (nt, nc, 4)
        Free bridge DOFs under each load at each step and their shape-function weights.
    load : ndarray, shape (nt, nc)
        Loads pressing the deck down (along ``-z``, or ``-x`` for the axial field) [N].
    initial : ndarray, shape (3, nb)
        Displacement, velocity, acceleration at the first step.
    keep : ndarray of int
        The DOFs whose histories are returned (all of them, or those the outputs read).
    deck : ndarray, shape (nt, nc) or (0, nc)
        Filled with the deck's displacement under each contact (0 off the deck), unless empty.

    Returns
    -------
    ndarray, shape (3, nt, keep.size)
        Displacement, velocity and acceleration histories of the DOFs ``keep``.
    """
    factor = bridge_system[0]
    nt = load.shape[0]
    nb = factor.shape[1]
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt
    bridge = np.zeros((3, nt, keep.size))
    state, new = initial.copy(), np.zeros((3, nb))
    keep_state(state, keep, bridge, 0)
    under = deck.shape[0] > 0
    if under:
        deck_at_contacts(index[0], values[0], state[0], deck[0])
    rhs, offset, known = np.zeros(nb), np.zeros(nb), np.zeros(nb)
    solution = np.zeros((1, nb))  # band_solve_into's row form
    y = solution[0]
    force = initial[2].copy()  # exact modes: the modal force at rest is the acceleration
    rate_factor = bridge_rate_factor(bridge_system, a1)
    combined = np.zeros((2, nb))
    for n in range(nt - 1):
        k = n + 1
        bridge_predict(bridge_system, state, force, rate_factor, a0, a1, a2, rhs, offset, known, combined)
        add_contact_loads(index[k], values[k], load[k], rhs)
        band_solve_into(factor, rhs, solution, 0)
        bridge_advance(bridge_system, y, state, new, force, rate_factor, a0, a1, a2, known, offset)
        state, new = new, state
        keep_state(state, keep, bridge, k)
        if under:
            deck_at_contacts(index[k], values[k], state[0], deck[k])
    return bridge


@njit(cache=True, inline="always")
def keep_state(state, keep, history, k):
    """Store the DOFs ``keep`` of ``state`` (3, nb) as step ``k`` of ``history`` (3, nt, keep.size)."""
    for r in range(3):
        for j in range(keep.size):
            history[r, k, j] = state[r, keep[j]]


@njit(cache=True, inline="always")
def deck_at_contacts(index, values, displacement, out):
    """``out[i] = N_i . displacement``: the deck under each contact (0 off the deck)."""
    for i in range(out.size):
        s = 0.0
        for j in range(index.shape[1]):
            if index[i, j] >= 0:
                s += values[i, j] * displacement[index[i, j]]
        out[i] = s


@njit(cache=True)
def coupled_kernel(
    dt,
    bridge_system,
    vehicle,
    contacts,
    load,
    vehicle_force,
    bridge_initial,
    vehicle_initial,
    unilateral,
    keep,
):
    """Newmark march of the bridge and a vehicle coupled through contact springs (``direct``).

    A tyre with ``unilateral`` contact (one flag per contact) that would pull
    (``N_i = W_i + Ft_i < 0``) flies: each step starts from the previous step's contacts in
    touch, solves, and drops the contacts that pull and takes back those compressed again,
    until the set settles (at most :data:`MAX_CONTACT_PASSES` passes).

    Parameters
    ----------
    dt : float
        Time step [s].
    bridge_system : tuple
        As in :func:`bridge_kernel`.
    vehicle : tuple
        ``(mass, damping, effective_inverse, contact_vectors, contact_stiffness,
        contact_damping)``: ``M``, ``C`` (nv, nv), the inverse of ``K + 4/dt^2 M + 2/dt C``,
        ``g_i`` (nc, nv) and the contact springs ``k_i``, ``c_i`` (nc,).
    contacts : tuple
        ``(index, values, slopes, speed, road, road_slope)``: free bridge DOFs and Hermite
        weights (nt, nc, 4), each contact's velocity along x (nt, nc) [m/s], roughness and
        its slope (nt, nc) [m, 1].
    load : ndarray, shape (nt, nc)
        Static load ``W_i`` pressing the deck down at each contact besides the contact springs [N].
    vehicle_force : ndarray, shape (nt, nv)
    bridge_initial : ndarray, shape (3, nb)
    vehicle_initial : ndarray, shape (3, nv)
    keep : ndarray of int
        The bridge DOFs whose histories are returned: all, or those the outputs read, so that
        memory grows with what the result holds, not with every DOF at every step.

    Returns
    -------
    bridge : ndarray, shape (3, nt, keep.size)
    vehicle : ndarray, shape (3, nt, nv)
    spring_force : ndarray, shape (nt, nc)
        Contact spring force ``Ft_i`` (up on the vehicle) [N]; ``-W_i`` while flying.
    airborne : ndarray of bool, shape (nt, nc)
        Contacts out of touch at each step.
    deck : ndarray, shape (nt, nc)
        The deck's displacement under each contact (0 off the deck) [m].
    failed_step : int
        The step whose contact set did not settle (``-1``: none; the march stops there).
    """
    factor, mass_band, damping_band, stiffness_band, exact, inverse = bridge_system
    mass, damping, effective_inverse, contact_vectors, stiffness, contact_damping = vehicle
    index, values, slopes, speed, road, road_slope = contacts
    nt, nc = load.shape
    nb = factor.shape[1]
    nv = mass.shape[0]
    width = index.shape[2]
    newmark = exact.shape[0] == 0
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt
    bridge = np.zeros((3, nt, keep.size))
    states = np.zeros((3, nt, nv))
    spring = np.zeros((nt, nc))
    airborne = np.zeros((nt, nc), dtype=np.bool_)
    deck = np.zeros((nt, nc))
    # The step is written out whole, every array indexed with its step, slot or row as a number:
    # in compiled code each array view, each swap of two array variables and each array a helper
    # hands on to another helper costs atomic reference counts, which numba leaves in the loop.
    # Its parts are those of bridge_kernel's helpers (bridge_predict, bridge_advance,
    # add_contact_loads, keep_state, deck_at_contacts), with the same operations in the same order.
    slots = np.zeros((2, 3, nb))  # the deck's state at step n in slot n % 2: no arrays swapped
    for r in range(3):
        for j in range(nb):
            slots[0, r, j] = bridge_initial[r, j]
    keep_state(slots[0], keep, bridge, 0)  # before the loop, views cost nothing
    deck_at_contacts(index[0], values[0], slots[0, 0], deck[0])
    active = np.ones(nc, dtype=np.bool_)
    for r in range(3):
        for j in range(nv):
            states[r, 0, j] = vehicle_initial[r, j]
    gv = np.zeros((nc, nv))  # -(A_v^-1 g_i), constant
    for i in range(nc):
        for m in range(nv):
            s = 0.0
            for j in range(nv):
                s += effective_inverse[m, j] * contact_vectors[i, j]
            gv[i, m] = -s
    base_b, rhs_b = np.zeros(nb), np.zeros(nb)
    offset, known, force = np.zeros(nb), np.zeros(nb), bridge_initial[2].copy()
    rate_factor = bridge_rate_factor(bridge_system, a1)
    rhs_v, base_v, combined = np.zeros(nv), np.zeros(nv), np.zeros((2, nv))
    s_vec, rate, weights = np.zeros(nc), np.zeros(nc), np.zeros(nc)
    # rows 0 to nc - 1: each contact's column A^-1 p_i (bridge, vehicle); row nc: the solution
    rows_b, rows_v = np.zeros((nc + 1, nb)), np.zeros((nc + 1, nv))
    solution = nc
    small, unit, bridge_combined = np.zeros((nc, nc)), np.zeros(nb), np.zeros((2, nb))
    failed = -1
    for n in range(nt - 1):
        k = n + 1
        now, new = n % 2, k % 2
        # the deck's known parts, A y = base + f_new and v_new = r y + offset (bridge_predict)
        if newmark:
            band_combination(
                mass_band, damping_band, slots[now, 0], slots[now, 1], slots[now, 2], a0, a1, a2,
                base_b, bridge_combined,
            )  # fmt: skip
            for j in range(nb):
                offset[j] = -(a1 * slots[now, 0, j] + slots[now, 1, j])
        else:
            for m in range(nb):
                d, v = slots[now, 0, m], slots[now, 1, m]
                c = exact[m, 0, 0] * d + exact[m, 0, 1] * v + (exact[m, 0, 2] - exact[m, 0, 3]) * force[m]
                known[m] = c
                base_b[m] = c / exact[m, 0, 3]
                offset[m] = (
                    exact[m, 1, 0] * d + exact[m, 1, 1] * v + (exact[m, 1, 2] - exact[m, 1, 3]) * force[m]
                    - rate_factor[m] * c
                )  # fmt: skip
        # the vehicle's: M (a0 d + a2 v + a) + C (a1 d + v) + its forces
        for j in range(nv):
            combined[0, j] = a0 * states[0, n, j] + a2 * states[1, n, j] + states[2, n, j]
            combined[1, j] = a1 * states[0, n, j] + states[1, n, j]
        for i in range(nv):
            s = vehicle_force[k, i]
            for j in range(nv):
                s += mass[i, j] * combined[0, j] + damping[i, j] * combined[1, j]
            base_v[i] = s
        # the static contact loads pressing the deck down (add_contact_loads)
        for i in range(nc):
            for j in range(width):
                if index[k, i, j] >= 0:
                    base_b[index[k, i, j]] -= values[k, i, j] * load[k, i]
        # the known part s_i of each contact spring force: eq. (13) with the new velocities (the
        # deck's v = r y_b + offset, the vehicle's Newmark one); it collects the road and step n
        for i in range(nc):
            p_h = 0.0
            for j in range(width):
                dof = index[k, i, j]
                if dof >= 0:
                    p_h -= values[k, i, j] * offset[dof]
            for j in range(nv):
                p_h -= contact_vectors[i, j] * (a1 * states[0, n, j] + states[1, n, j])
            s_vec[i] = (
                stiffness[i] * road[k, i] + contact_damping[i] * speed[k, i] * road_slope[k, i]
                - contact_damping[i] * p_h
            )  # fmt: skip
        # the columns A^-1 p_i: four weighted rows of A^-1 (symmetric) if it is stored, else a
        # back-substitution; the wheels of an axle share a position, and one column serves both
        for i in range(nc):
            for m in range(nv):
                rows_v[i, m] = gv[i, m]
            twin = -1
            for j in range(i):
                same = True
                for m in range(width):
                    if index[k, i, m] != index[k, j, m] or values[k, i, m] != values[k, j, m]:
                        same = False
                if same:
                    twin = j
                    break
            if twin >= 0:
                for m in range(nb):
                    rows_b[i, m] = rows_b[twin, m]
            elif inverse.shape[0] > 0:
                for m in range(nb):
                    rows_b[i, m] = 0.0
                for j in range(width):
                    dof = index[k, i, j]
                    if dof >= 0:
                        weight = values[k, i, j]
                        for m in range(nb):
                            rows_b[i, m] += weight * inverse[dof, m]
            else:
                unit[:] = 0.0
                for j in range(width):
                    if index[k, i, j] >= 0:
                        unit[index[k, i, j]] = values[k, i, j]
                band_solve_into(factor, unit, rows_b, i)
        settled = False
        for _ in range(MAX_CONTACT_PASSES):
            for j in range(nb):
                rhs_b[j] = base_b[j]
            for j in range(nv):
                rhs_v[j] = base_v[j]
            # the known contact forces on both sides: s_i in touch, Ft_i = -W_i flying (no load
            # on the deck: it cancels the static load there)
            for i in range(nc):
                known_force = s_vec[i] if active[i] else -load[k, i]
                for j in range(width):
                    if index[k, i, j] >= 0:
                        rhs_b[index[k, i, j]] -= values[k, i, j] * known_force
                for j in range(nv):
                    rhs_v[j] += contact_vectors[i, j] * known_force
            # the uncoupled solution, then Sherman-Morrison-Woodbury (module docstring) for the
            # contacts in touch: a flying contact has no spring (its row of the small system is
            # the identity)
            band_solve_into(factor, rhs_b, rows_b, solution)
            for i in range(nv):
                s = 0.0
                for j in range(nv):
                    s += effective_inverse[i, j] * rhs_v[j]
                rows_v[solution, i] = s
            for i in range(nc):
                on = 1.0 if active[i] else 0.0
                k_i, c_i = on * stiffness[i], on * contact_damping[i]
                kq, cv = k_i + a1 * c_i, c_i * speed[k, i]
                for r in range(nc + 1):
                    term = _contact_rate(
                        index, values, slopes, k, i, rate_factor, contact_vectors, rows_b, rows_v, r,
                        k_i, c_i, kq, cv,
                    )  # fmt: skip
                    if r == solution:
                        weights[i] = term
                    else:
                        small[i, r] = (1.0 if i == r else 0.0) + term
            small_solve(small, weights)  # the Woodbury weights
            for j in range(nc):
                for m in range(nb):
                    rows_b[solution, m] -= weights[j] * rows_b[j, m]
                for m in range(nv):
                    rows_v[solution, m] -= weights[j] * rows_v[j, m]
            for i in range(nc):  # the unknown part of each contact's linear spring force
                k_i, c_i = stiffness[i], contact_damping[i]
                rate[i] = _contact_rate(
                    index, values, slopes, k, i, rate_factor, contact_vectors, rows_b, rows_v, solution,
                    k_i, c_i, k_i + a1 * c_i, c_i * speed[k, i],
                )  # fmt: skip
            settled = True
            for i in range(nc):
                if unilateral[i]:
                    touching = load[k, i] + rate[i] + s_vec[i] > 0.0
                    if touching != active[i]:
                        active[i] = touching
                        settled = False
            if settled:
                break
        if not settled:
            failed = k
            break
        for i in range(nc):
            spring[k, i] = rate[i] + s_vec[i] if active[i] else -load[k, i]
            airborne[k, i] = not active[i]
        # the deck's new state (bridge_advance), kept (keep_state) and under the contacts
        if newmark:
            for j in range(nb):
                y, change = rows_b[solution, j], rows_b[solution, j] - slots[now, 0, j]
                slots[new, 0, j] = y
                slots[new, 1, j] = a1 * change - slots[now, 1, j]
                slots[new, 2, j] = a0 * change - a2 * slots[now, 1, j] - slots[now, 2, j]
        else:
            for m in range(nb):
                y = rows_b[solution, m]
                slots[new, 0, m] = y
                slots[new, 1, m] = rate_factor[m] * y + offset[m]
                force[m] = (y - known[m]) / exact[m, 0, 3]
                slots[new, 2, m] = force[m] - damping_band[0, m] * slots[new, 1, m] - stiffness_band[0, m] * y
        for r in range(3):
            for j in range(keep.size):
                bridge[r, k, j] = slots[new, r, keep[j]]
        for i in range(nc):
            s = 0.0
            for j in range(width):
                if index[k, i, j] >= 0:
                    s += values[k, i, j] * slots[new, 0, index[k, i, j]]
            deck[k, i] = s
        # the vehicle's new state (newmark_update)
        for j in range(nv):
            change = rows_v[solution, j] - states[0, n, j]
            states[0, k, j] = rows_v[solution, j]
            states[1, k, j] = a1 * change - states[1, n, j]
            states[2, k, j] = a0 * change - a2 * states[1, n, j] - states[2, n, j]
    return bridge, states, spring, airborne, deck, failed


@njit(cache=True, inline="always")
def _modal_forces(columns, index, values, load, k, out, slot):
    """Every mode's force at step ``k`` into row ``slot`` of ``out`` (2, nm), ``out[slot, m] =
    -sum_{c, j} columns[index[k, c, j], m] values[k, c, j] load[k, c]`` (``columns`` (nb, nm): the
    modes by DOF), in :func:`influence_sum`'s order. The step's arrays are indexed in full, not
    through views of the step, which cost a reference count each in compiled code."""
    nm = out.shape[1]
    for m in range(nm):
        out[slot, m] = 0.0
    for c in range(index.shape[1]):
        for j in range(index.shape[2]):
            dof = index[k, c, j]
            if dof >= 0:
                weight = values[k, c, j] * load[k, c]
                for m in range(nm):  # indexed, not a row view (a view costs a reference count)
                    out[slot, m] -= columns[dof, m] * weight


@njit(cache=True)
def modal_kernel(
    transition, load_weights, omega, zeta, shapes, index, values, load, jump_step, jump_before, jump_after,
    jump_steps, shapes_out,
):  # fmt: skip
    """Exact march of uncoupled modes under modal forces linear between steps, with jumps.

    Each mode ``q'' + 2 zeta w q' + w^2 q = p(t)`` advances by
    ``[q, q']_{k+1} = E [q, q']_k + G p_k + H (p_{k+1} - p_k)`` (``transition`` E (nm, 2, 2),
    ``load_weights`` [G, H] (nm, 2, 2)): the matrix exponential of the mode and its force,
    so no frequency, however high or damped, is misrepresented by the step. The modal force
    ``p`` of each step is that of the contact loads ``load`` (nt, nc) at ``index, values``
    (nt, nc, 4) on the modes ``shapes`` (nb, nm) (:func:`influence_sum`), formed as the march
    goes. In step ``jump_step[j]`` the force jumps (a load leaving or entering the deck): it
    runs linearly from ``p_k`` to ``jump_before[j]`` in a first part and from
    ``jump_after[j]`` to ``p_{k+1}`` in the rest, with that step's own matrices
    ``jump_steps[j]`` (2, nm, 2, 4): ``[E, G, H]`` of each part.

    Returns ``shapes_out @ (q, q', q'')`` (3, nt, n_out) from rest: the field at the DOFs of the
    rows of ``shapes_out`` (n_out, nm), never the whole modal history (memory grows with the
    DOFs read, not with every mode at every step).
    """
    nt = load.shape[0]
    nm = transition.shape[0]
    n_out = shapes_out.shape[0]
    out = np.zeros((3, nt, n_out))
    q, v, acceleration = np.zeros(nm), np.zeros(nm), np.zeros(nm)
    p = np.zeros((2, nm))  # the modal force at step n in row n % 2 (no arrays swapped)
    # each coefficient of the step as a vector over the modes (the loop over them vectorises)
    e00, e01 = transition[:, 0, 0].copy(), transition[:, 0, 1].copy()
    e10, e11 = transition[:, 1, 0].copy(), transition[:, 1, 1].copy()
    g0, h0 = load_weights[:, 0, 0].copy(), load_weights[:, 0, 1].copy()
    g1, h1 = load_weights[:, 1, 0].copy(), load_weights[:, 1, 1].copy()
    damping, stiffness = 2 * zeta * omega, omega**2
    _modal_forces(shapes, index, values, load, 0, p, 0)
    for c in range(n_out):  # before the march, views cost nothing
        out[2, 0, c] = _dot(shapes_out[c], p[0])
    jump = 0
    for k in range(nt - 1):
        now, nxt = k % 2, 1 - k % 2
        _modal_forces(shapes, index, values, load, k + 1, p, nxt)
        jumping = jump < jump_step.size and jump_step[jump] == k
        for m in range(nm if jumping else 0):
            for part in range(2):
                mat = jump_steps[jump, part, m]
                if part == 0:
                    p0, slope = p[now, m], jump_before[jump, m] - p[now, m]
                else:
                    p0, slope = jump_after[jump, m], p[nxt, m] - jump_after[jump, m]
                q[m], v[m] = (
                    mat[0, 0] * q[m] + mat[0, 1] * v[m] + mat[0, 2] * p0 + mat[0, 3] * slope,
                    mat[1, 0] * q[m] + mat[1, 1] * v[m] + mat[1, 2] * p0 + mat[1, 3] * slope,
                )
        if not jumping:
            for m in range(nm):
                p0, slope = p[now, m], p[nxt, m] - p[now, m]
                q[m], v[m] = (
                    e00[m] * q[m] + e01[m] * v[m] + g0[m] * p0 + h0[m] * slope,
                    e10[m] * q[m] + e11[m] * v[m] + g1[m] * p0 + h1[m] * slope,
                )
        for m in range(nm):
            acceleration[m] = p[nxt, m] - damping[m] * v[m] - stiffness[m] * q[m]
        if jumping:
            jump += 1
        for c in range(n_out):
            displacement = velocity = accel = 0.0
            for m in range(nm):
                displacement += shapes_out[c, m] * q[m]
                velocity += shapes_out[c, m] * v[m]
                accel += shapes_out[c, m] * acceleration[m]
            out[0, k + 1, c], out[1, k + 1, c], out[2, k + 1, c] = displacement, velocity, accel
    return out


@njit(cache=True)
def modal_response(
    transition, load_weights, omega, zeta, shapes, dt, index, values, load, on_deck, positions, at_start,
    at_length, length, columns,
):  # fmt: skip
    """:meth:`ModalSystem.response` in one compiled call: the loads acting while on the deck,
    the steps they cross a deck end in (:func:`_crossings`), those steps' own matrices
    (:func:`_mode_steps` of the parts before and after the crossing) and the march
    (:func:`modal_kernel`) of the free DOFs ``columns``; zero if no load acts. One call from
    Python instead of three and the numpy between them."""
    nt, nc = load.shape
    nm = omega.size
    acting = np.empty((nt, nc))
    loaded = False
    for k in range(nt):
        for i in range(nc):
            acting[k, i] = load[k, i] if on_deck[k, i] else 0.0
            loaded = loaded or acting[k, i] != 0.0
    if not loaded:
        return np.zeros((3, nt, columns.size))
    steps, fractions, before, after = _crossings(
        on_deck, positions, load, acting, index, values, shapes, at_start, at_length, length
    )
    durations = np.empty(2 * steps.size)
    for j in range(steps.size):
        durations[2 * j] = fractions[j] * dt
        durations[2 * j + 1] = (1 - fractions[j]) * dt
    matrices = _mode_steps(omega, zeta, durations).reshape((steps.size, 2, nm, 2, 4))
    shapes_out = np.empty((columns.size, nm))
    for c in range(columns.size):
        for m in range(nm):
            shapes_out[c, m] = shapes[columns[c], m]
    return modal_kernel(
        transition, load_weights, omega, zeta, shapes, index, values, acting, steps, before, after, matrices,
        shapes_out,
    )  # fmt: skip


@njit(cache=True)
def _crossings(on_deck, positions, load, acting, index, values, shapes, at_start, at_length, length):
    """The steps in which contact loads leave or enter the deck, for :func:`modal_kernel`'s jumps.

    In each such step ``k`` the crossing contacts pass a deck end at the fraction of the step
    found by linear interpolation of their ``positions`` (the mean over them); the modal force
    runs linearly to its value just before the crossing (the leaving loads still on, at the
    crossing instant, at the end's nodal weights ``at_start`` or ``at_length``) and from its
    value just after (the entering ones). A crossing at a held end moves no mode and is left
    out. Returns ``(steps, fractions, before, after)``: (n,), (n,), (n, nm), (n, nm).
    """
    nt, nc = on_deck.shape
    nb, nm = shapes.shape
    count = 0
    for k in range(nt - 1):
        for i in range(nc):
            if on_deck[k + 1, i] != on_deck[k, i]:
                count += 1
                break
    steps = np.zeros(count, dtype=np.int64)
    fractions = np.zeros(count)
    before, after = np.zeros((count, nm)), np.zeros((count, nm))
    # the crossing loads just inside the deck at the crossing instant, on each end's nodal
    # weights, apart for the leaving ones (row 0) and the entering ones (row 1)
    nodal, inside = np.zeros((2, nb)), np.zeros((2, nm))
    found = 0
    for k in range(nt - 1):
        total, crossing = 0.0, 0
        for i in range(nc):
            if on_deck[k + 1, i] != on_deck[k, i]:
                start, travel = positions[k, i], positions[k + 1, i] - positions[k, i]
                far = (start - length) * (start + travel - length) <= 0.0  # the end it passes
                total += min(max(((length if far else 0.0) - start) / travel, 0.0), 1.0)
                crossing += 1
        if crossing == 0:
            continue
        fraction = total / crossing
        nodal[:] = 0.0
        for i in range(nc):
            if on_deck[k + 1, i] != on_deck[k, i]:
                start, travel = positions[k, i], positions[k + 1, i] - positions[k, i]
                far = (start - length) * (start + travel - length) <= 0.0
                force = (1 - fraction) * load[k, i] + fraction * load[k + 1, i]
                weights, row = (at_length if far else at_start), (0 if on_deck[k, i] else 1)
                for d in range(nb):
                    nodal[row, d] += weights[d] * force
        moved = False
        for m in range(nm):
            for row in range(2):
                inside[row, m] = -_dot(nodal[row], shapes[:, m])
                moved = moved or inside[row, m] != 0.0
        if not moved:  # crossing at a held end (the pinned support): no jump
            continue
        for m in range(nm):  # the other contacts' force, linear over the step
            others0, others1 = 0.0, 0.0
            for i in range(nc):
                if on_deck[k + 1, i] != on_deck[k, i]:
                    continue
                for j in range(index.shape[2]):
                    if index[k, i, j] >= 0:
                        others0 -= shapes[index[k, i, j], m] * (values[k, i, j] * acting[k, i])
                    if index[k + 1, i, j] >= 0:
                        others1 -= shapes[index[k + 1, i, j], m] * (values[k + 1, i, j] * acting[k + 1, i])
            others = (1 - fraction) * others0 + fraction * others1
            before[found, m] = others + inside[0, m]  # the leaving loads act until the crossing,
            after[found, m] = others + inside[1, m]  # the entering ones from it on
        steps[found], fractions[found] = k, fraction
        found += 1
    return steps[:found], fractions[:found], before[:found], after[:found]


@njit(cache=True)
def influence_sum(rows, index, values, load):
    """``out[t, d] = -sum_{c, j} rows[d, index[t, c, j]] values[t, c, j] load[t, c]``.

    With ``rows`` the rows of ``K^-1`` at some DOFs, the static displacement there under
    downward contact loads (``index`` -1: no DOF, skipped). Returns shape (nt, n_rows).
    """
    nt, nc, width = index.shape
    n_rows = rows.shape[0]
    out = np.zeros((nt, n_rows))
    if n_rows <= 4:  # a few rows (the static midspan deflection): a row at a time, each sum in a
        for d in range(n_rows):  # register (a loop over the rows innermost costs more than its work)
            for t in range(nt):
                s = 0.0
                for c in range(nc):
                    for j in range(width):
                        dof = index[t, c, j]
                        if dof >= 0:
                            s -= rows[d, dof] * (values[t, c, j] * load[t, c])
                out[t, d] = s
        return out
    for t in range(nt):
        for c in range(nc):
            for j in range(width):
                dof = index[t, c, j]
                if dof >= 0:
                    weight = values[t, c, j] * load[t, c]
                    for d in range(n_rows):
                        out[t, d] -= rows[d, dof] * weight
    return out


@njit(cache=True, inline="always")
def _rate(state_matrix, x, forced, contact_state, contact_forced, floor, lift, out):
    """``out = A x + B u`` (``forced``) plus, for each contact whose linear force
    ``F_i = C_i x + D_i u`` (``D_i u``: ``contact_forced``) is below ``floor_i``, the cut
    ``(floor_i - F_i) lift_i`` that holds it there. Written into ``out``: an array expression
    allocates in compiled code, and four rates a step made the allocations most of the step."""
    np.dot(state_matrix, x, out)
    for j in range(out.size):
        out[j] = out[j] + forced[j]
    for i in range(floor.size):
        force = np.dot(contact_state[i], x) + contact_forced[i]
        if force < floor[i]:
            cut = floor[i] - force
            for j in range(out.size):
                out[j] += cut * lift[i, j]


@njit(cache=True)
def rk4_kernel(dt, state_matrix, forced, initial, contact_state, contact_forced, floor, lift):
    """Classical RK4 of ``dX/dt = A X + B U`` with ``U`` linear between steps, and contact cuts.

    ``forced`` (nt, n_state) is ``B U`` at the steps. A unilateral tyre's spring force
    ``Ft_i = C_i X + D_i U`` (``contact_forced`` (nt, nc): ``D_i U``) cannot fall below
    ``-W_i`` (``floor``; ``-inf`` for the linear tyre): below it the wheel flies and the force
    stays at ``-W_i``, which adds ``(floor_i - Ft_i) lift_i`` to the rate
    (``lift_i = [0; M^-1 g_i]``). Returns the state history, shape (nt, n_state).
    """
    nt, ns, nc = forced.shape[0], initial.size, contact_forced.shape[1]
    states = np.zeros((nt, ns))
    states[0] = initial
    k1, k2, k3, k4, y, fm = np.empty(ns), np.empty(ns), np.empty(ns), np.empty(ns), np.empty(ns), np.empty(ns)
    cm = np.empty(nc)
    half, sixth = 0.5 * dt, dt / 6.0
    for n in range(nt - 1):
        x = states[n]
        for j in range(ns):  # the input at mid-step
            fm[j] = 0.5 * (forced[n, j] + forced[n + 1, j])
        for i in range(nc):
            cm[i] = 0.5 * (contact_forced[n, i] + contact_forced[n + 1, i])
        _rate(state_matrix, x, forced[n], contact_state, contact_forced[n], floor, lift, k1)
        for j in range(ns):
            y[j] = x[j] + half * k1[j]
        _rate(state_matrix, y, fm, contact_state, cm, floor, lift, k2)
        for j in range(ns):
            y[j] = x[j] + half * k2[j]
        _rate(state_matrix, y, fm, contact_state, cm, floor, lift, k3)
        for j in range(ns):
            y[j] = x[j] + dt * k3[j]
        _rate(state_matrix, y, forced[n + 1], contact_state, contact_forced[n + 1], floor, lift, k4)
        for j in range(ns):
            states[n + 1, j] = x[j] + sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return states


@dataclass(frozen=True)
class NewmarkSystem:
    """A constant banded structural system prepared for Newmark steps of size ``dt``."""

    dt: float
    mass_band: np.ndarray
    damping_band: np.ndarray
    stiffness_band: np.ndarray
    factor: np.ndarray
    mass_factor: np.ndarray

    @classmethod
    def from_matrices(cls, mass, damping, stiffness, bandwidth, dt):
        """Band-store ``M, C, K`` and factor ``K + 4/dt^2 M + 2/dt C`` and ``M`` once."""
        bands = [lower_band(m, bandwidth) for m in (mass, damping, stiffness)]
        effective = bands[2] + 4.0 / dt**2 * bands[0] + 2.0 / dt * bands[1]
        return cls(dt, bands[0], bands[1], bands[2], band_cholesky(effective), band_cholesky(bands[0]))

    #: Exact modal steps ``[E | G, H]`` (nm, 2, 4) of :func:`_mode_steps`; empty: Newmark.
    exact_steps: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2, 4)))

    @functools.cached_property
    def effective_inverse(self) -> np.ndarray:
        """``(K + 4/dt^2 M + 2/dt C)^-1`` (nb, nb) for a Newmark system of at most
        :data:`INVERSE_DOFS` DOFs, else empty (0, 0): its rows give a contact's column
        ``A^-1 p_i`` as four weighted rows (:func:`coupled_kernel`) instead of a back-substitution."""
        nb = self.factor.shape[1]
        if self.exact_steps.shape[0] or nb > INVERSE_DOFS:
            return np.zeros((0, 0))
        return band_inverse(self.factor)

    @property
    def kernel_arguments(self) -> tuple:
        """``(factor, mass_band, damping_band, stiffness_band, exact_steps, effective_inverse)``,
        as the kernels take it."""
        return (
            self.factor, self.mass_band, self.damping_band, self.stiffness_band, self.exact_steps,
            self.effective_inverse,
        )  # fmt: skip


#: Bridge DOFs up to which :attr:`NewmarkSystem.effective_inverse` is stored (8 bytes x nb^2:
#: 2 MB at the limit, measured faster than a back-substitution a contact and step).
INVERSE_DOFS = 500


@njit(cache=True)
def band_inverse(lower):
    """The inverse of ``L L^T`` (:func:`band_cholesky`'s factor), column by column (symmetric)."""
    n = lower.shape[1]
    out = np.zeros((n, n))
    unit = np.zeros(n)
    for j in range(n):
        unit[:] = 0.0
        unit[j] = 1.0
        band_solve_into(lower, unit, out, j)
    return out


@dataclass(frozen=True)
class ModalSystem:
    """A constant structural system in its undamped modes, with Rayleigh damping, for exact steps.

    ``shapes`` (nb, nm) are the mass-normalised modes, ``omega`` (nm,) their circular
    frequencies [rad/s] and ``zeta`` their damping ratios ``alpha / 2 w + beta w / 2``;
    ``transition`` and ``load_weights`` are :func:`modal_kernel`'s step matrices for ``dt``.
    """

    dt: float
    shapes: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    transition: np.ndarray
    load_weights: np.ndarray

    @classmethod
    def from_matrices(cls, mass, stiffness, rayleigh, dt):
        """Modes of ``K, M`` and the exact step of each under a force linear within the step."""
        eigenvalues, shapes = scipy.linalg.eigh(stiffness, mass)
        omega = np.sqrt(np.maximum(eigenvalues, 0.0))
        alpha, beta = rayleigh
        zeta = alpha / (2 * np.maximum(omega, 1e-300)) + beta * omega / 2
        step = _mode_steps(omega, zeta, np.array([float(dt)]))[0]
        return cls(dt, shapes, omega, zeta, step[:, :, :2], step[:, :, 2:])

    def response(
        self,
        contacts: Contacts,
        load: np.ndarray,
        on_deck: np.ndarray,
        positions: np.ndarray,
        ends: tuple[float, np.ndarray, np.ndarray],
        columns: np.ndarray | None = None,
    ) -> np.ndarray:
        """History (3, nt, nb) under contact loads (nt, nc) (+ pressing against the field's
        positive direction) that act while ``on_deck``, from rest.

        Exact for loads linear between steps; a load that leaves (or enters) the deck within a
        step does so at the instant its contact crosses the deck's end, found by linear
        interpolation of ``positions`` (nt, nc) [m], and that step is split there. ``ends`` is
        ``(length, weights at x = 0, weights at x = length)``: the deck length [m] and the
        nodal weights (nb,) of a unit load at each end. If ``columns`` is given, only those free
        DOFs are reconstructed and returned, (3, nt, columns.size).
        """
        length, at_start, at_length = ends
        columns = np.arange(self.shapes.shape[0]) if columns is None else np.asarray(columns, dtype=np.int64)
        return modal_response(
            self.transition, self.load_weights, self.omega, self.zeta, self.shapes, self.dt,
            contacts.index, contacts.values, *(np.ascontiguousarray(a) for a in (load, on_deck, positions)),
            at_start, at_length, float(length), columns,
        )  # fmt: skip


@dataclass(frozen=True)
class BendingModes:
    """The bending field in its lowest modes, for ``solver.method: modal``.

    ``shapes`` (nb, nm) are the mass-normalised free-DOF modes, ``omega`` (nm,) their circular
    frequencies [rad/s]. In modal coordinates ``q`` the deck is ``q'' + diag(2 zeta w) q' +
    diag(w^2) q = shapes^T f`` (Rayleigh damping is diagonal in the undamped modes). Each mode
    is stepped exactly under a force linear in the step (the matrix exponential of
    :func:`_mode_steps`, as the axial field), so a mode is not slowed by the step as under
    Newmark; the kernels couple it to the vehicle's Newmark step through the same Woodbury
    solve as the banded deck (:func:`bridge_predict`), a contact's weights being its shape
    functions times the modes at its element, ``N_i(x) shapes`` (:meth:`project`). Section
    forces and reactions need the displacement
    the truncated modes miss: :meth:`physical` adds the static response of the left-out modes
    under the contact loads (the mode-acceleration method), so the static deck is exact.
    """

    shapes: np.ndarray
    omega: np.ndarray
    system: NewmarkSystem

    @classmethod
    def from_matrices(cls, mass, damping, stiffness, dt, count=None, cutoff=None):
        """The lowest ``count`` modes, or every mode up to ``cutoff`` [Hz] (at least one)."""
        n = mass.shape[0]
        if count is not None:
            values, shapes = scipy.linalg.eigh(stiffness, mass, subset_by_index=(0, min(count, n) - 1))
        else:
            limit = (2 * np.pi * cutoff) ** 2
            values, shapes = scipy.linalg.eigh(stiffness, mass, subset_by_value=(-np.inf, limit))
            if values.size == 0:
                values, shapes = scipy.linalg.eigh(stiffness, mass, subset_by_index=(0, 0))
        omega = np.sqrt(np.maximum(values, 0.0))
        modal_damping = np.einsum("im,ij,jm->m", shapes, damping, shapes)  # 2 zeta w, exact for Rayleigh
        steps = _mode_steps(omega, modal_damping / (2 * omega), np.array([float(dt)]))[0]
        ones = np.ones((1, omega.size))
        system = NewmarkSystem(
            dt,
            mass_band=ones,
            damping_band=modal_damping[None, :],
            stiffness_band=(omega**2)[None, :],
            factor=band_cholesky(1.0 / steps[None, :, 0, 3]),
            mass_factor=ones,
            exact_steps=np.ascontiguousarray(steps),
        )
        return cls(shapes, omega, system)

    def project(self, contacts: Contacts) -> Contacts:
        """The contacts' weights on the modal coordinates (nt, nc, nm); a contact off the deck has none."""
        padded = np.vstack([self.shapes, np.zeros((1, self.omega.size))])
        values = np.einsum("tcj,tcjm->tcm", contacts.values, padded[contacts.index])
        slopes = np.einsum("tcj,tcjm->tcm", contacts.slopes, padded[contacts.index])
        on = (contacts.index >= 0).any(axis=2)
        index = np.where(on[..., None], np.arange(self.omega.size), -1)
        return Contacts(
            np.ascontiguousarray(index),
            np.ascontiguousarray(values),
            np.ascontiguousarray(slopes),
            contacts.road,
            contacts.road_slope,
            contacts.speed,
        )

    def physical(self, modal, contacts: Contacts, load, static_dofs, static_rows) -> np.ndarray:
        """Free-DOF bending history (3, nt, static_dofs.size) at ``static_dofs`` from the modal one
        (3, nt, nm).

        ``static_dofs`` are the DOFs outputs read (``static_rows`` the rows of ``K^-1`` there);
        their displacement gets the static response of the left-out modes to the downward
        contact loads ``load`` (nt, nc) [N]: ``K^-1 f - shapes diag(w^-2) shapes^T f``.
        """
        load = np.ascontiguousarray(load)
        shapes = self.shapes[static_dofs]
        out = modal @ shapes.T
        flexibility = self.shapes.T / self.omega[:, None] ** 2
        rows = np.ascontiguousarray(np.vstack([static_rows, flexibility]))
        both = influence_sum(rows, contacts.index, contacts.values, load)  # one pass over the contacts
        static, modal_static = both[:, : static_rows.shape[0]], both[:, static_rows.shape[0] :]
        out[0] += static - modal_static @ shapes.T
        return out


@njit(cache=True)
def _mode_steps(omega, zeta, durations):
    """``[E, G, H]`` (n_durations, nm, 2, 4) of each mode over each duration ``h``: the exact step
    ``[q, q'](h) = E [q, q'](0) + G p(0) + H (p(h) - p(0))`` for a force ``p`` linear in the step.

    With ``A = [[0, 1], [-w^2, -2 zeta w]]`` and ``b = [0, 1]``: ``E = exp(A h)`` by Sylvester's
    formula on the roots of ``s^2 + 2 zeta w s + w^2`` (complex when underdamped; the small
    root of an overdamped mode as ``w^2`` over the large one, without cancellation),
    ``G = A^-1 (E - I) b`` and ``H = A^-1 (A^-1 (E - I) - h I) b / h``. A mode within 1e-4 of
    critical damping, where the formula is singular, is taken 1e-4 away from it.
    """
    nm = omega.size
    out = np.zeros((durations.size, nm, 2, 4))
    for m in range(nm):
        w, z = omega[m], zeta[m]
        if abs(z - 1.0) < 1e-4:
            z = 1.0 - 1e-4 if z < 1.0 else 1.0 + 1e-4
        root = np.sqrt(complex(z * z - 1.0))
        large = -w * (z + root)
        small = w * w / large
        for d in range(durations.size):
            h = durations[d]
            if h <= 0.0:
                out[d, m, 0, 0] = 1.0
                out[d, m, 1, 1] = 1.0
                continue
            e_small, e_large = np.exp(small * h), np.exp(large * h)
            difference = small - large
            # E = (e_s (A - l I) - e_l (A - s I)) / (s - l), A = [[0, 1], [-w^2, -2 z w]]
            c1 = (e_small - e_large) / difference  # coefficient of A
            c0 = (-e_small * large + e_large * small) / difference  # coefficient of I
            e00 = (c0).real
            e01 = (c1).real
            e10 = (-w * w * c1).real
            e11 = (c0 - 2 * z * w * c1).real
            # A^-1 = [[-2 z / w, -1 / w^2], [1, 0]]; (E - I) b = [e01, e11 - 1]
            g0 = -2 * z / w * e01 - (e11 - 1.0) / (w * w)
            g1 = e01
            out[d, m, 0, 0], out[d, m, 0, 1], out[d, m, 1, 0], out[d, m, 1, 1] = e00, e01, e10, e11
            out[d, m, 0, 2], out[d, m, 1, 2] = g0, g1
            # H = A^-1 (G - h b) / h
            out[d, m, 0, 3] = (-2 * z / w * g0 - (g1 - h) / (w * w)) / h
            out[d, m, 1, 3] = g0 / h
    return out


@dataclass(frozen=True)
class Contacts:
    """Where the contacts are at each step and what lies under them.

    ``index, values, slopes`` (nt, nc, 4) interpolate the bridge field; ``road`` and
    ``road_slope`` (nt, nc) are the roughness; ``speed`` (nt, nc) each contact's velocity
    along x (the vehicle's speed, negative for a vehicle travelling towards ``x = 0``).
    """

    index: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    road: np.ndarray
    road_slope: np.ndarray
    speed: np.ndarray

    def deck(self, field: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """Interpolate a bridge history ``field`` (nt, nb) at the contacts, shape (nt, nc)."""
        weights = self.values if weights is None else weights
        return _interpolated(np.ascontiguousarray(field), self.index, np.ascontiguousarray(weights))


@njit(cache=True)
def _interpolated(field, index, weights):
    """:meth:`Contacts.deck`: :func:`deck_at_contacts` of each step, ``sum_j weights[t, c, j]
    field[t, index[t, c, j]]`` (a DOF -1 skipped), each sum from 0 in order: what numpy's sum over
    the last axis of ``field[rows, index] * weights`` (-1 reading 0) gives, bit for bit
    (``tests/test_solver.py``: from +0, adding the skipped zeros never changes a sum)."""
    out = np.empty(index.shape[:2])
    for t in range(index.shape[0]):
        deck_at_contacts(index[t], weights[t], field[t], out[t])
    return out


def bridge_under_loads(
    system: NewmarkSystem,
    contacts: Contacts,
    load: np.ndarray,
    keep: np.ndarray | None = None,
    deck: np.ndarray | None = None,
) -> np.ndarray:
    """Bridge history (3, nt, nb) under prescribed downward contact loads (nt, nc), from rest;
    with ``keep``, of those DOFs only (3, nt, keep.size). A ``deck`` array (nt, nc) is filled
    with the deck's displacement under each contact."""
    keep = all_dofs(system) if keep is None else keep
    deck = np.zeros((0, load.shape[1])) if deck is None else deck
    if not np.any(load):  # the bridge stays at rest (e.g. no longitudinal tyre forces)
        deck[:] = 0.0
        return np.zeros((3, load.shape[0], keep.size))
    load = np.ascontiguousarray(load)
    return bridge_kernel(
        system.dt,
        system.kernel_arguments,
        contacts.index,
        contacts.values,
        load,
        _bridge_initial(system, contacts, load),
        keep,
        deck,
    )


def all_dofs(system: NewmarkSystem) -> np.ndarray:
    """Every DOF of ``system``, as a ``keep`` set of the kernels."""
    return np.arange(system.factor.shape[1])


def _bridge_initial(system: NewmarkSystem, contacts: Contacts, load0: np.ndarray) -> np.ndarray:
    """Bridge at rest and undeformed; its initial acceleration balances the first loads."""
    nb = system.mass_band.shape[1]
    force = np.zeros(nb)
    add_contact_loads(contacts.index[0], contacts.values[0], load0[0], force)
    initial = np.zeros((3, nb))
    if np.any(force):
        initial[2] = band_solve(system.mass_factor, force)
    return initial


def contact_spring_force(vehicle, profile, rate, q, qdot):
    """``Ft_i = k_i (Zg_i - g_i.q) + c_i (dZg_i - g_i.q')`` (eq. 13, up on the vehicle) [N].

    Works for one step or whole histories (``profile``, ``rate`` (..., nc); ``q``, ``qdot`` (..., nv)).
    """
    g = vehicle.contact_vectors
    return vehicle.contact_stiffness * (profile - q @ g.T) + vehicle.contact_damping * (rate - qdot @ g.T)


def initial_spring_force(vehicle, contacts: Contacts, q0: np.ndarray) -> np.ndarray:
    """Contact spring forces at the first step: vehicle at rest at ``q0``, bridge undeformed."""
    rate = contacts.speed[0] * contacts.road_slope[0]
    return contact_spring_force(vehicle, contacts.road[0], rate, q0, np.zeros_like(q0))


@dataclass(frozen=True)
class VehicleForcing:
    """External generalised forces on the vehicle DOFs besides the contacts.

    ``history`` (nt, nv): ``f_ax ax + f_drag Fd`` of each vehicle at each step
    (:meth:`vbi.vehicle.VehicleModel.forcing`); ``cruising`` (nv,): the same at the first step
    without the acceleration (the drag of the entry speed alone), under which the vehicle
    starts in static equilibrium.
    """

    history: np.ndarray
    cruising: np.ndarray


def vehicle_initial_state(vehicle, contacts: Contacts, forcing: VehicleForcing) -> np.ndarray:
    """The vehicle's state at the first step: displacement, velocity, acceleration (3, nv).

    It starts in static equilibrium on the road under its wheels at its entry speed, so
    with the drag of that speed but before any acceleration; the initial acceleration then
    follows from the forces at the first step (including an acceleration that starts there).
    """
    return _initial_state_and_springs(vehicle, contacts, forcing)[0]


def _initial_state_and_springs(vehicle, contacts: Contacts, forcing: VehicleForcing):
    """:func:`vehicle_initial_state` (3, nv) and the contact spring forces (nc,) of that state."""
    q0 = vehicle.static_response(contacts.road[0], forcing.cruising)
    spring0 = initial_spring_force(vehicle, contacts, q0)
    state = np.zeros((3, q0.size))
    state[0] = q0
    state[2] = np.linalg.solve(
        vehicle.mass, forcing.history[0] + vehicle.contact_vectors.T @ spring0 - vehicle.stiffness @ q0
    )
    return state, spring0


@dataclass(frozen=True)
class CoupledResult:
    """Histories returned by the coupled solvers (all on the common time grid)."""

    bridge: np.ndarray  # (3, nt, dofs.size): displacement, velocity, acceleration of the DOFs ``dofs``
    vehicle: np.ndarray  # (3, nt, nv)
    spring_force: np.ndarray  # (nt, nc) Ft_i, up on the vehicle [N]
    iterations: int
    residual: float
    airborne: np.ndarray  # (nt, nc) bool: the tyre is out of touch
    dofs: np.ndarray  # the bridge DOFs (free bending DOFs, or modes) ``bridge`` holds, increasing
    deck: np.ndarray  # (nt, nc) the deck's displacement under each contact the vehicle rode [m]


def solve_direct(
    system,
    vehicle,
    contacts: Contacts,
    forcing: VehicleForcing,
    unilateral: bool | np.ndarray = False,
    keep: np.ndarray | None = None,
) -> CoupledResult:
    """The ``direct`` solver: vehicle and bridge in one Newmark step (module docstring).

    ``forcing`` holds the vehicle's longitudinal inputs as generalised forces;
    ``unilateral`` (one flag, or one per contact) lets tyres leave the road (:func:`coupled_kernel`);
    the bridge histories are kept for the DOFs ``keep`` (increasing; default: all).

    Raises
    ------
    ContactError
        If a step's set of contacts in touch does not settle.
    """
    nt, nc = contacts.road.shape
    keep = all_dofs(system) if keep is None else np.ascontiguousarray(keep, dtype=np.int64)
    if vehicle.n_dof == 0:
        deck = np.zeros((nt, nc))
        bridge = bridge_under_loads(
            system, contacts, np.broadcast_to(vehicle.static_loads, (nt, nc)), keep, deck
        )
        return CoupledResult(
            bridge, np.zeros((3, nt, 0)), np.zeros((nt, nc)), 1, 0.0, np.zeros((nt, nc), bool), keep, deck
        )
    inputs = DirectInputs.of(system, vehicle, contacts, forcing, unilateral)
    outputs = coupled_kernel(system.dt, system.kernel_arguments, *inputs.arguments, keep)
    return inputs.result(*outputs, keep)


@dataclass(frozen=True)
class DirectInputs:
    """A coupled vehicle's arguments to :func:`coupled_kernel` after ``dt`` and the bridge system.

    ``arguments`` is ``(vehicle, contacts, load, vehicle_force, bridge_initial,
    vehicle_initial, unilateral)`` as the kernel takes them; ``spring0`` (nc,) the contact
    spring forces at the first step.
    """

    arguments: tuple
    spring0: np.ndarray
    dt: float

    @classmethod
    def of(cls, system, vehicle, contacts: Contacts, forcing: VehicleForcing, unilateral) -> DirectInputs:
        """The kernel's inputs for ``vehicle`` (with DOFs) on ``system``: the vehicle's effective
        matrix inverted once, its static start and the bridge's initial acceleration."""
        nt, nc = contacts.road.shape
        dt = system.dt
        vehicle_initial, spring0 = _initial_state_and_springs(vehicle, contacts, forcing)
        load = np.empty((nt, nc))
        load[:] = vehicle.static_loads
        vehicle_arguments = (
            vehicle.mass,
            vehicle.damping,
            vehicle.newmark_inverse(dt),
            vehicle.contact_vectors,
            vehicle.contact_stiffness,
            vehicle.contact_damping,
        )
        contact_arguments = (
            contacts.index,
            contacts.values,
            contacts.slopes,
            contacts.speed,
            contacts.road,
            contacts.road_slope,
        )
        arguments = (
            vehicle_arguments,
            contact_arguments,
            load,
            np.ascontiguousarray(forcing.history),
            _bridge_initial(system, contacts, (load[:1] + spring0[None, :])),
            vehicle_initial,
            np.full(nc, unilateral, dtype=np.bool_),
        )
        return cls(arguments, spring0, dt)

    def result(self, bridge, states, spring, airborne, deck, failed: int, keep: np.ndarray) -> CoupledResult:
        """The :class:`CoupledResult` of the kernel's outputs (of the DOFs ``keep``); a contact set
        that did not settle at step ``failed`` (``>= 0``) raises :class:`ContactError`."""
        if failed >= 0:
            raise ContactError(
                f"solver: the set of tyres in contact did not settle at step {failed} of the run "
                f"({failed * self.dt:.4f} s after its start) in {MAX_CONTACT_PASSES} passes: "
                "reduce solver.time_step"
            )
        spring[0] = self.spring0
        return CoupledResult(bridge, states, spring, 1, 0.0, airborne, keep, deck)


def _vehicle_history(vehicle, contacts, forcing: VehicleForcing, deck, deck_rate, dt, unilateral=False):
    """RK4 vehicle history on the deck profile ``deck`` (nt, nc) with rate ``deck_rate``.

    The deck profile and its rate form the contact part of the paper's input vector ``U``;
    ``forcing`` its ``ax``, ``Fd`` part (as generalised forces, so that several vehicles with
    their own accelerations share one state space). The state space ``A, B`` of the vehicle
    is integrated, with the unilateral tyre's cut (:func:`rk4_kernel`) if asked. Returns the histories
    (3, nt, nv), the spring forces ``Ft`` (nt, nc) and where the tyres fly (nt, nc).
    """
    a, b = vehicle.state_space()
    n, nc = vehicle.n_dof, vehicle.n_contact
    profile = deck + contacts.road
    rate = deck_rate + contacts.speed * contacts.road_slope  # eq. (6c): roughness rate kept
    inputs = np.ascontiguousarray(np.hstack([profile, rate]))
    g, k, c = vehicle.contact_vectors, vehicle.contact_stiffness, vehicle.contact_damping
    contact_state = np.hstack([-k[:, None] * g, -c[:, None] * g])  # Ft_i = C_i X + D_i U (eq. 13)
    contact_input = np.hstack([np.diag(k), np.diag(c)])
    lift = np.hstack([np.zeros((nc, n)), np.linalg.solve(vehicle.mass, g.T).T])
    floor = np.where(unilateral, -vehicle.static_loads, -np.inf)
    initial = vehicle_initial_state(vehicle, contacts, forcing)
    forced = inputs @ b[:, : 2 * nc].T
    forced[:, n:] += np.linalg.solve(vehicle.mass, forcing.history.T).T  # the B columns of ax, Fd
    forced = np.ascontiguousarray(forced)
    contact_forced = np.ascontiguousarray(inputs @ contact_input.T)
    states = rk4_kernel(
        dt, a, forced, np.concatenate(initial[:2]), contact_state, contact_forced, floor, lift
    )
    linear = states @ contact_state.T + contact_forced
    spring = np.maximum(linear, floor)
    accel = (states @ a.T + forced + (spring - linear) @ lift)[:, n:]
    return np.stack([states[:, :n], states[:, n:], accel]), spring, linear < floor


def rk4_growth(eigenvalues: np.ndarray, dt: float) -> float:
    """The largest growth factor in one RK4 step of a mode of ``x' = A x`` [1]:
    ``max |R(lambda dt)|`` over the ``eigenvalues`` ``lambda`` of ``A``, ``R(z) = 1 + z + z^2/2 +
    z^3/6 + z^4/24``. Above 1 the step is unstable: that mode grows without bound."""
    z = np.asarray(eigenvalues) * dt
    return float(np.max(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)))


def rk4_stable_step(eigenvalues: np.ndarray, dt: float) -> float:
    """The largest step up to ``dt`` at which RK4 is stable for ``x' = A x`` of ``eigenvalues``
    [s] (bisection of :func:`rk4_growth`; ``2 sqrt(2) / w`` for an undamped mode of circular
    frequency ``w``)."""
    if rk4_growth(eigenvalues, dt) <= 1.0 + RK4_GROWTH_TOLERANCE:
        return dt
    stable, unstable = 0.0, dt
    for _ in range(60):
        middle = 0.5 * (stable + unstable)
        if rk4_growth(eigenvalues, middle) <= 1.0 + RK4_GROWTH_TOLERANCE:
            stable = middle
        else:
            unstable = middle
    return stable


#: Growth of a mode in one RK4 step taken as no growth (round-off of the eigenvalues).
RK4_GROWTH_TOLERANCE = 1e-9


def solve_inter_history(
    system,
    vehicle,
    contacts: Contacts,
    forcing: VehicleForcing,
    tolerance: float,
    max_iterations: int,
    unilateral: bool | np.ndarray = False,
) -> CoupledResult:
    """The ``inter_history`` solver (paper section 3.1): alternate whole histories until converged.

    With ``unilateral`` contact the vehicle integration cuts each tyre's force at zero load.

    Raises
    ------
    ConvergenceError
        If the relative change of the tyre loads is still above ``tolerance`` after
        ``max_iterations`` iterations, or if the vehicle's RK4 step is unstable at the time
        step (:func:`rk4_growth`): its histories would grow without bound, and the iteration
        can settle on them.
    """
    nt, nc = contacts.road.shape
    if vehicle.n_dof == 0:
        return solve_direct(system, vehicle, contacts, forcing, unilateral)
    eigenvalues = np.linalg.eigvals(vehicle.state_space()[0])
    growth = rk4_growth(eigenvalues, system.dt)
    if growth > 1.0 + RK4_GROWTH_TOLERANCE:
        raise ConvergenceError(
            f"solver.time_step = {system.dt:g} s: the inter_history vehicle integration (RK4) is "
            f"unstable at this step (a mode grows {growth:.3g}x a step; the vehicle's highest "
            f"mode is {vehicle.natural_frequencies()[-1]:.3g} Hz): its histories would diverge. "
            f"Use solver.time_step < {rk4_stable_step(eigenvalues, system.dt):.3g} s (converged: "
            "far less), or solver.method: direct"
        )
    deck = np.zeros((nt, nc))
    deck_rate = np.zeros((nt, nc))
    previous = None
    bridge = None
    residual = np.inf
    for iteration in range(1, max_iterations + 1):
        states, spring, airborne = _vehicle_history(
            vehicle, contacts, forcing, deck, deck_rate, system.dt, unilateral
        )
        load = vehicle.static_loads + spring
        if previous is not None:
            residual = float(np.max(np.abs(load - previous)) / np.max(np.abs(load)))
            if residual < tolerance:
                dofs = all_dofs(system)
                return CoupledResult(
                    bridge, states, spring, iteration, residual, airborne, dofs, contacts.deck(bridge[0])
                )
        previous = load
        bridge = bridge_under_loads(system, contacts, load)
        deck = contacts.deck(bridge[0])
        deck_rate = contacts.deck(bridge[1]) + contacts.speed * contacts.deck(bridge[0], contacts.slopes)
    raise ConvergenceError(
        f"inter-history iteration did not converge in {max_iterations} iterations: "
        f"relative change of tyre loads {residual:.3e} > tolerance {tolerance:.1e} "
        "(raise solver.max_iterations or use solver.method: direct)"
    )
