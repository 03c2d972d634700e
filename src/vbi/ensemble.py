"""The batched ensemble kernel: many ``direct`` cases on one deck advanced together.

A sweep runs thousands of cases that share a deck and a time step and differ in speed,
acceleration, road or vehicle parameters. :func:`coupled_kernel_lanes` advances a batch of
them in one compiled loop with the cases along the inner (last, contiguous) axis of every
bridge and vehicle array, so that the work on the deck's DOFs runs over the cases as
vectors. Its step is :func:`vbi.solver.coupled_kernel`'s (the module docstring of
:mod:`vbi.solver`) with each case's operations in the same order, so that every case gets
bit for bit what the one-case kernel gives it (``tests/test_ensemble.py``).

What runs in lanes is the work on the deck's DOFs: the Newmark right-hand side, the band
substitution and the update, with the cases as the inner loop (the substitution is a chain of
dependent rows; eight independent chains overlap). On the section-4 deck a case costs about
what it costs in the one-case kernel, whose step is written out whole: what a batch saves is
the shared set-up and the peaks-only outputs (:func:`vbi.simulation.run_many`). What each
contact touches (its DOFs, weights and road, the columns ``A^-1 p_i`` and the small Woodbury
system, solved with partial pivoting in every lane) is per case; two wheels at one position
(an axle's two tracks) share their columns and terms. Cases of different lengths share a
batch: a case that has ended is stepped on (its contact inputs held at their last step, its
vehicle forces zero) until the longest has; it takes no part in the contact-set passes, and
nothing after its end is kept. In compiled loops an array view costs a reference count, so
the per-case loops index whole arrays rather than slicing them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vbi.solver import MAX_CONTACT_PASSES, band_combination

#: Cases a lane batch advances together (:func:`solve_direct_many`): enough to fill the band
#: substitution's chain of dependent rows, few enough that the state stays in the L1 cache.
LANES = 8


@njit(cache=True, inline="always")
def _band_solve_lanes(lower, rhs, x):
    """``L L^T x = rhs`` for every case at once (``rhs``, ``x`` (nb, LANES); ``x`` may be ``rhs``),
    each case's operations in :func:`vbi.solver.band_solve_into`'s order (bit-identical): for
    the beam's bandwidth 3 one row of every case at a time, the three latest rows as its three
    terms (the one-case kernel carries them as scalars, in the same order)."""
    bw = lower.shape[0] - 1
    n = rhs.shape[0]
    if bw == 3 and n >= 3:
        for c in range(LANES):
            x[0, c] = rhs[0, c] * lower[0, 0]
        for c in range(LANES):
            x[1, c] = (rhs[1, c] - lower[1, 1] * x[0, c]) * lower[0, 1]
        for c in range(LANES):
            x[2, c] = (rhs[2, c] - lower[2, 2] * x[0, c] - lower[1, 2] * x[1, c]) * lower[0, 2]
        for i in range(3, n):
            w3, w2, w1, di = lower[3, i], lower[2, i], lower[1, i], lower[0, i]
            for c in range(LANES):
                x[i, c] = (rhs[i, c] - w3 * x[i - 3, c] - w2 * x[i - 2, c] - w1 * x[i - 1, c]) * di
        for c in range(LANES):
            x[n - 1, c] = x[n - 1, c] * lower[0, n - 1]
        for c in range(LANES):
            x[n - 2, c] = (x[n - 2, c] - lower[1, n - 1] * x[n - 1, c]) * lower[0, n - 2]
        for c in range(LANES):
            x[n - 3, c] = (
                x[n - 3, c] - lower[2, n - 1] * x[n - 1, c] - lower[1, n - 2] * x[n - 2, c]
            ) * lower[0, n - 3]
        for i in range(n - 4, -1, -1):
            w3, w2, w1, di = lower[3, i + 3], lower[2, i + 2], lower[1, i + 1], lower[0, i]
            for c in range(LANES):
                x[i, c] = (x[i, c] - w3 * x[i + 3, c] - w2 * x[i + 2, c] - w1 * x[i + 1, c]) * di
        return
    for i in range(n):
        for c in range(LANES):
            s = rhs[i, c]
            for k in range(min(bw, i), 0, -1):
                s -= lower[k, i] * x[i - k, c]
            x[i, c] = s * lower[0, i]
    for i in range(n - 1, -1, -1):
        for c in range(LANES):
            s = x[i, c]
            for k in range(min(bw, n - 1 - i), 0, -1):
                s -= lower[k, i + k] * x[i + k, c]
            x[i, c] = s * lower[0, i]


@njit(cache=True, inline="always")
def _lanes_band(band):
    """A band (bw + 1, nb) with each entry repeated for every case, (bw + 1, nb LANES)."""
    out = np.empty((band.shape[0], band.shape[1] * LANES))
    for k in range(band.shape[0]):
        for i in range(band.shape[1]):
            for c in range(LANES):
                out[k, i * LANES + c] = band[k, i]
    return out


@njit(cache=True, inline="always")
def _newmark_update_lanes(y, state, now, a0, a1, a2):
    """:func:`vbi.solver.newmark_update` of every case: the new displacements ``y`` (n, LANES)
    give the state in slot ``1 - now`` of ``state`` (2, 3, n, LANES) from slot ``now``."""
    new = 1 - now
    for j in range(y.shape[0]):
        for c in range(LANES):
            change = y[j, c] - state[now, 0, j, c]
            state[new, 0, j, c] = y[j, c]
            state[new, 1, j, c] = a1 * change - state[now, 1, j, c]
            state[new, 2, j, c] = a0 * change - a2 * state[now, 1, j, c] - state[now, 2, j, c]


@njit(cache=True, inline="always")
def _vehicle_combination_lanes(mass, damping, state, now, a0, a1, a2, force, k, combined, out):
    """The vehicle's Newmark right-hand side in :func:`vbi.solver.coupled_kernel` for every case
    (matrices (nv, nv, LANES), ``out`` (nv, LANES)) from slot ``now`` of ``state`` (2, 3, nv,
    LANES) and step ``k`` of ``force`` (nt, nv, LANES); ``combined`` (2, nv, LANES) is scratch."""
    nv = out.shape[0]
    for j in range(nv):
        for c in range(LANES):
            combined[0, j, c] = a0 * state[now, 0, j, c] + a2 * state[now, 1, j, c] + state[now, 2, j, c]
            combined[1, j, c] = a1 * state[now, 0, j, c] + state[now, 1, j, c]
    for i in range(nv):
        for c in range(LANES):
            out[i, c] = force[k, i, c]
        for j in range(nv):
            for c in range(LANES):
                out[i, c] += mass[i, j, c] * combined[0, j, c] + damping[i, j, c] * combined[1, j, c]


@njit(cache=True, inline="always")
def _matvec_lanes(matrix, x, out):
    """``out = matrix @ x`` for every case (``matrix`` (n, m, LANES), ``x`` (m, LANES), ``out``
    (n, LANES)): the vehicle's effective inverse, and ``g_i . y_v`` of each contact."""
    for i in range(out.shape[0]):
        for c in range(LANES):
            out[i, c] = 0.0
        for j in range(x.shape[0]):
            for c in range(LANES):
                out[i, c] += matrix[i, j, c] * x[j, c]


@njit(cache=True, inline="always")
def _positions(index, values, slopes, c, k, rep):
    """``rep[c, i]``: the first contact at contact ``i``'s position in case ``c`` at step ``k`` (the
    same DOFs, weights and slopes: an axle's two wheels), whose column and deck terms serve both.

    The per-case helpers index the case's arrays in full (``index[c, k, i, j]``) rather than
    through views, which cost a reference count each in compiled code.
    """
    nc, width = index.shape[2], index.shape[3]
    for i in range(nc):
        rep[c, i] = i
        for j in range(i):
            same = True
            for m in range(width):
                if (
                    index[c, k, i, m] != index[c, k, j, m]
                    or values[c, k, i, m] != values[c, k, j, m]
                    or slopes[c, k, i, m] != slopes[c, k, j, m]
                ):
                    same = False
            if same:
                rep[c, i] = j
                break


@njit(cache=True, inline="always")
def _columns_case(inverse, index, values, c, k, rep, columns):
    """Case ``c``'s columns ``A^-1 p_j`` into ``columns[c]`` (nc, nb), as
    :func:`vbi.solver.coupled_kernel` forms them (four weighted rows of ``A^-1``); a wheel at
    another's position copies its column."""
    nb = inverse.shape[0]
    for j in range(index.shape[2]):
        r = rep[c, j]
        if r != j:
            for m in range(nb):
                columns[c, j, m] = columns[c, r, m]
            continue
        for m in range(nb):
            columns[c, j, m] = 0.0
        for b in range(index.shape[3]):
            dof = index[c, k, j, b]
            if dof >= 0:
                weight = values[c, k, j, b]
                for m in range(nb):
                    columns[c, j, m] += weight * inverse[dof, m]


@njit(cache=True, inline="always")
def _position_terms(index, values, slopes, c, k, i, a1, field, lane, vector):
    """``(N_i . x, N_i . (a1 x), N_i' . x)`` of contact ``i`` of case ``c`` at step ``k`` on the
    bridge vector ``x = field[lane, :, vector]``: the bridge's part of
    :func:`vbi.solver._contact_rate`, in its order."""
    deflection, rate, slope = 0.0, 0.0, 0.0
    for j in range(index.shape[3]):
        dof = index[c, k, i, j]
        if dof >= 0:
            deflection += values[c, k, i, j] * field[lane, dof, vector]
            rate += values[c, k, i, j] * a1 * field[lane, dof, vector]
    for j in range(index.shape[3]):
        dof = index[c, k, i, j]
        if dof >= 0:
            slope += slopes[c, k, i, j] * field[lane, dof, vector]
    return deflection, rate, slope


@njit(cache=True, inline="always")
def _deck_lanes(index, values, slopes, c, k, rep, a1, yb, out):
    """The bridge's part of each contact's rate on case ``c`` (:func:`_position_terms` once a
    position) into ``out`` (3, nc, LANES), of the lane vectors ``yb`` (1, nb, LANES)."""
    for i in range(index.shape[2]):
        r = rep[c, i]
        if r == i:
            out[0, i, c], out[1, i, c], out[2, i, c] = _position_terms(
                index, values, slopes, c, k, i, a1, yb, 0, c
            )
        else:
            out[0, i, c], out[1, i, c], out[2, i, c] = out[0, r, c], out[1, r, c], out[2, r, c]


@njit(cache=True, inline="always")
def _contact_rates(active, stiffness, damping, speed, a1, deck, vehicle, everyone, out):
    """Each contact's :func:`vbi.solver._contact_rate` on every case, from its bridge part
    ``deck`` (3, nc, LANES) and vehicle part ``g_i . y_v`` (nc, LANES): of the springs in touch, or with
    ``everyone`` of every spring."""
    for i in range(out.shape[0]):
        for c in range(LANES):
            on = 1.0 if (everyone or active[i, c]) else 0.0
            k, damp = on * stiffness[i, c], on * damping[i, c]
            kq, cv = k + a1 * damp, damp * speed[i, c]
            out[i, c] = k * deck[0, i, c] + damp * deck[1, i, c] - kq * vehicle[i, c] + cv * deck[2, i, c]


@njit(cache=True, inline="always")
def _small_system(active, stiffness, damping, speed, a1, pair, gg, small):
    """The small Woodbury system of :func:`vbi.solver.coupled_kernel` for every case, ``small``
    (nc, nc, LANES); its right-hand side is the rates of the uncoupled solution
    (:func:`_contact_rates`)."""
    nc = small.shape[0]
    for i in range(nc):
        for c in range(LANES):
            on = 1.0 if active[i, c] else 0.0
            k, damp = on * stiffness[i, c], on * damping[i, c]
            kq, cv = k + a1 * damp, damp * speed[i, c]
            for j in range(nc):
                small[i, j, c] = (1.0 if i == j else 0.0) + (
                    k * pair[0, i, j, c] + damp * pair[1, i, j, c] - kq * gg[i, j, c] + cv * pair[2, i, j, c]
                )


@njit(cache=True, inline="always")
def _small_solve_lanes(matrix, rhs, pivot, best):
    """:func:`vbi.solver.small_solve` of every case at once (``matrix`` (n, n, LANES), ``rhs``
    (n, LANES), solved in place): the same pivots and operations, as selects instead of branches."""
    n = rhs.shape[0]
    for col in range(n):
        for c in range(LANES):
            pivot[c] = col
            best[c] = abs(matrix[col, col, c])
        for row in range(col + 1, n):
            for c in range(LANES):
                size = abs(matrix[row, col, c])
                larger = size > best[c]
                pivot[c] = row if larger else pivot[c]
                best[c] = size if larger else best[c]
        for row in range(col + 1, n):
            for j in range(n):
                for c in range(LANES):
                    swap = pivot[c] == row
                    x, y = matrix[col, j, c], matrix[row, j, c]
                    matrix[col, j, c] = y if swap else x
                    matrix[row, j, c] = x if swap else y
            for c in range(LANES):
                swap = pivot[c] == row
                x, y = rhs[col, c], rhs[row, c]
                rhs[col, c] = y if swap else x
                rhs[row, c] = x if swap else y
        for c in range(LANES):
            best[c] = 1.0 / matrix[col, col, c]  # the pivot's inverse
        for row in range(col + 1, n):
            for c in range(LANES):
                factor = matrix[row, col, c] * best[c]
                keep = factor == 0.0  # small_solve skips the row
                for j in range(col + 1, n):
                    value = matrix[row, j, c] - factor * matrix[col, j, c]
                    matrix[row, j, c] = matrix[row, j, c] if keep else value
                value = rhs[row, c] - factor * rhs[col, c]
                rhs[row, c] = rhs[row, c] if keep else value
    for row in range(n - 1, -1, -1):
        for c in range(LANES):
            s = rhs[row, c]
            for j in range(row + 1, n):
                s -= matrix[row, j, c] * rhs[j, c]
            rhs[row, c] = s / matrix[row, row, c]


@njit(cache=True, inline="always")
def _record(k, steps, state, vehicle_state, slot, keep, index, values, bridge, states, deck):
    """Keep step ``k`` of every case, in lanes: the DOFs ``keep`` of the bridge, the vehicle, the
    deck under each contact (:func:`vbi.solver.keep_state`, :func:`vbi.solver.deck_at_contacts`).
    A case past its end keeps its last step's inputs; what it keeps there is cut off after."""
    for c in range(LANES):  # each case's histories whole (LANES, ..., nt, ...): cut out as blocks
        for r in range(3):
            for j in range(keep.size):
                bridge[c, r, k, j] = state[slot, r, keep[j], c]
            for j in range(vehicle_state.shape[2]):
                states[c, r, k, j] = vehicle_state[slot, r, j, c]
        kk = min(k, steps[c] - 1)
        for i in range(index.shape[2]):
            s = 0.0
            for j in range(index.shape[3]):
                dof = index[c, kk, i, j]
                if dof >= 0:
                    s += values[c, kk, i, j] * state[slot, 0, dof, c]
            deck[c, k, i] = s


@njit(cache=True, inline="always")
def _copy_into(source, out):
    """``out[:] = source`` for 2-D arrays of one shape, as a loop: a slice assignment of an array
    compiles numba's shape-mismatch error, seconds of every cold compile."""
    for i in range(source.shape[0]):
        for j in range(source.shape[1]):
            out[i, j] = source[i, j]


@njit(cache=True)
def coupled_kernel_lanes(
    dt, bridge_system, vehicle, contacts, load, vehicle_force, bridge_initial, vehicle_initial, unilateral,
    steps, keep,
):  # fmt: skip
    """:func:`vbi.solver.coupled_kernel` for :data:`LANES` cases on one deck at once (module docstring).

    Parameters
    ----------
    dt : float
        Time step [s], shared.
    bridge_system : tuple
        :attr:`vbi.solver.NewmarkSystem.kernel_arguments` of the shared deck (Newmark, with its
        ``effective_inverse``).
    vehicle : tuple
        As :func:`vbi.solver.coupled_kernel`'s, each array with the cases last: ``M``, ``C``,
        the effective inverse (nv, nv, LANES), ``g_i`` (nc, nv, LANES), ``k_i``, ``c_i`` (nc, LANES).
    contacts : tuple
        ``(index, values, slopes)`` (LANES, nt, nc, 4) and ``(speed, road, road_slope)``
        (LANES, nt, nc): each case's, padded to the longest case's ``nt``.
    load : ndarray, shape (LANES, nt, nc)
    vehicle_force : ndarray, shape (nt, nv, LANES)
    bridge_initial : ndarray, shape (3, nb, LANES)
    vehicle_initial : ndarray, shape (3, nv, LANES)
    unilateral : ndarray of bool, shape (nc, LANES)
    steps : ndarray of int, shape (LANES,)
        Each case's number of steps (its inputs beyond are not read; nothing beyond is kept).
    keep : ndarray of int
        The bridge DOFs whose histories are returned.

    Returns
    -------
    The one-case kernel's outputs for every case, the case first: bridge (LANES, 3, nt,
    keep.size), vehicle (LANES, 3, nt, nv), spring force, airborne, deck (LANES, nt, nc), and
    each case's failed step (LANES,) (``-1``: none). What a case holds after its end or its
    failed step is not its result (:func:`solve_direct_many` cuts it off).
    """
    factor, mass_band, damping_band, _, _, inverse = bridge_system
    mass, damping, effective_inverse, contact_vectors, stiffness, contact_damping = vehicle
    index, values, slopes, speed, road, road_slope = contacts
    _, nt, nc = load.shape
    nb = factor.shape[1]
    nv = mass.shape[0]
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt
    bridge = np.zeros((LANES, 3, nt, keep.size))
    states = np.zeros((LANES, 3, nt, nv))
    spring = np.zeros((LANES, nt, nc))
    airborne = np.zeros((LANES, nt, nc), dtype=np.bool_)
    deck = np.zeros((LANES, nt, nc))
    failed = np.full(LANES, -1, dtype=np.int64)
    # the deck's and the vehicles' states at step n in slot n % 2 (two arrays swapped each step
    # would cost reference counts)
    state, vehicle_state = np.zeros((2, 3, nb, LANES)), np.zeros((2, 3, nv, LANES))
    for r in range(3):
        for j in range(nb):
            for c in range(LANES):
                state[0, r, j, c] = bridge_initial[r, j, c]
        for j in range(nv):
            for c in range(LANES):
                vehicle_state[0, r, j, c] = vehicle_initial[r, j, c]
    gv = np.zeros((nc, nv, LANES))  # -(A_v^-1 g_i), constant
    gg = np.zeros((nc, nc, LANES))  # g_i . gv_j, the vehicle part of the small system
    for c in range(LANES):
        for i in range(nc):
            for m in range(nv):
                s = 0.0
                for j in range(nv):
                    s += effective_inverse[m, j, c] * contact_vectors[i, j, c]
                gv[i, m, c] = -s
        for i in range(nc):
            for j in range(nc):
                s = 0.0
                for m in range(nv):
                    s += contact_vectors[i, m, c] * gv[j, m, c]
                gg[i, j, c] = s
    _record(0, steps, state, vehicle_state, 0, keep, index, values, bridge, states, deck)
    active = np.ones((nc, LANES), dtype=np.bool_)
    base_b, rhs_b, yb = np.zeros((nb, LANES)), np.zeros((nb, LANES)), np.zeros((nb, LANES))
    mass_lanes, damping_lanes = _lanes_band(mass_band), _lanes_band(damping_band)
    combined_b = np.zeros((2, nb * LANES))
    base_v, rhs_v, yv = np.zeros((nv, LANES)), np.zeros((nv, LANES)), np.zeros((nv, LANES))
    combined = np.zeros((2, nv, LANES))
    s_vec, rate, forces = np.zeros((nc, LANES)), np.zeros((nc, LANES)), np.zeros((nc, LANES))
    weights, vehicle_part = np.zeros((nc, LANES)), np.zeros((nc, LANES))
    columns = np.zeros((LANES, nc, nb))  # each case's A^-1 p_j
    # the same by DOF, as _position_terms reads a field (a view with its strides swapped:
    # transpose compiles numba's shape checks, seconds of every cold compile)
    s0, s1, s2 = columns.strides
    columns_t = np.lib.stride_tricks.as_strided(columns, shape=(LANES, nb, nc), strides=(s0, s2, s1))
    rep = np.zeros((LANES, nc), dtype=np.int64)
    pair = np.zeros((3, nc, nc, LANES))  # bridge parts of the small system
    deck_part, speed_now = np.zeros((3, nc, LANES)), np.zeros((nc, LANES))
    small = np.zeros((nc, nc, LANES))
    yb_3d = yb.reshape(1, nb, LANES)  # yb as _position_terms reads a field
    width = index.shape[3]
    pivot, best = np.zeros(LANES, dtype=np.int64), np.zeros(LANES)
    unsettled = np.zeros(LANES, dtype=np.bool_)
    # the deck's vectors of every case as one, as band_combination sweeps them (with its stride),
    # shaped once: a reshape in the loop calls numba's reshape helper every step
    size = base_b.size
    state_flat, base_flat = state.reshape(2, 3, size), base_b.reshape(size)
    for n in range(nt - 1):
        k = n + 1
        now = n % 2
        band_combination(
            mass_lanes, damping_lanes, state_flat[now, 0], state_flat[now, 1], state_flat[now, 2],
            a0, a1, a2, base_flat, combined_b, LANES,
        )  # fmt: skip
        _vehicle_combination_lanes(
            mass, damping, vehicle_state, now, a0, a1, a2, vehicle_force, k, combined, base_v
        )
        for c in range(LANES):
            kk = min(k, steps[c] - 1)
            for i in range(nc):  # vbi.solver.add_contact_loads
                for j in range(width):
                    dof = index[c, kk, i, j]
                    if dof >= 0:
                        base_b[dof, c] -= values[c, kk, i, j] * load[c, kk, i]
            for i in range(nc):  # the known part s_i (vbi.solver.coupled_kernel), its bridge part
                p_h = 0.0
                for j in range(width):
                    dof = index[c, kk, i, j]
                    if dof >= 0:
                        p_h -= values[c, kk, i, j] * -(a1 * state[now, 0, dof, c] + state[now, 1, dof, c])
                s_vec[i, c] = p_h
                speed_now[i, c] = speed[c, kk, i]
            _positions(index, values, slopes, c, kk, rep)
            _columns_case(inverse, index, values, c, kk, rep, columns)
            for i in range(nc):
                for j in range(nc):
                    if rep[c, i] == i and rep[c, j] == j:
                        terms = _position_terms(index, values, slopes, c, kk, i, a1, columns_t, c, j)
                        pair[0, i, j, c], pair[1, i, j, c], pair[2, i, j, c] = terms
            for i in range(nc):
                for j in range(nc):
                    r, q = rep[c, i], rep[c, j]
                    if r != i or q != j:
                        pair[0, i, j, c], pair[1, i, j, c], pair[2, i, j, c] = (
                            pair[0, r, q, c],
                            pair[1, r, q, c],
                            pair[2, r, q, c],
                        )
        for i in range(nc):  # s_i, its vehicle part and the road
            for j in range(nv):
                for c in range(LANES):
                    rate_j = a1 * vehicle_state[now, 0, j, c] + vehicle_state[now, 1, j, c]
                    s_vec[i, c] -= contact_vectors[i, j, c] * rate_j
        for c in range(LANES):
            kk = min(k, steps[c] - 1)
            for i in range(nc):
                s_vec[i, c] = (
                    stiffness[i, c] * road[c, kk, i]
                    + contact_damping[i, c] * speed[c, kk, i] * road_slope[c, kk, i]
                    - contact_damping[i, c] * s_vec[i, c]
                )
        settled = False
        for _ in range(MAX_CONTACT_PASSES):
            _copy_into(base_b, rhs_b)
            _copy_into(base_v, rhs_v)
            for c in range(LANES):  # the known contact forces (vbi.solver.coupled_kernel)
                kk = min(k, steps[c] - 1)
                for i in range(nc):
                    force = s_vec[i, c] if active[i, c] else -load[c, kk, i]
                    forces[i, c] = force
                    for j in range(width):
                        dof = index[c, kk, i, j]
                        if dof >= 0:
                            rhs_b[dof, c] -= values[c, kk, i, j] * force
            for i in range(nc):
                for j in range(nv):
                    for c in range(LANES):
                        rhs_v[j, c] += contact_vectors[i, j, c] * forces[i, c]
            _band_solve_lanes(factor, rhs_b, yb)
            _matvec_lanes(effective_inverse, rhs_v, yv)
            _matvec_lanes(contact_vectors, yv, vehicle_part)
            for c in range(LANES):  # the bridge's part of each contact's rate, case by case
                kk = min(k, steps[c] - 1)
                _deck_lanes(index, values, slopes, c, kk, rep, a1, yb_3d, deck_part)
            _contact_rates(
                active, stiffness, contact_damping, speed_now, a1, deck_part, vehicle_part, False, weights
            )  # the right-hand side, the rates of the uncoupled solution
            _small_system(active, stiffness, contact_damping, speed_now, a1, pair, gg, small)
            _small_solve_lanes(small, weights, pivot, best)  # the Woodbury weights, every case
            for j in range(nc):  # y_b -= sum_j q_j A^-1 p_j, each entry in the one-case order
                for m in range(nb):
                    for c in range(LANES):
                        yb[m, c] -= weights[j, c] * columns[c, j, m]
            for j in range(nc):
                for m in range(nv):
                    for c in range(LANES):
                        yv[m, c] -= weights[j, c] * gv[j, m, c]
            _matvec_lanes(contact_vectors, yv, vehicle_part)
            for c in range(LANES):
                kk = min(k, steps[c] - 1)
                _deck_lanes(index, values, slopes, c, kk, rep, a1, yb_3d, deck_part)
            _contact_rates(
                active, stiffness, contact_damping, speed_now, a1, deck_part, vehicle_part, True, rate
            )
            settled = True
            unsettled[:] = False
            for c in range(LANES):
                kk = min(k, steps[c] - 1)
                if k >= steps[c] or failed[c] >= 0:
                    continue  # an ended case holds no one back
                for i in range(nc):
                    if unilateral[i, c]:
                        touching = load[c, kk, i] + rate[i, c] + s_vec[i, c] > 0.0
                        if touching != active[i, c]:
                            active[i, c] = touching
                            unsettled[c] = True
                            settled = False
            if settled:
                break
        if not settled:
            for c in range(LANES):
                if unsettled[c]:
                    failed[c] = k  # its last pass still changed its contact set
        _newmark_update_lanes(yb, state, now, a0, a1, a2)
        _newmark_update_lanes(yv, vehicle_state, now, a0, a1, a2)
        for c in range(LANES):
            kk = min(k, steps[c] - 1)
            for i in range(nc):
                spring[c, k, i] = rate[i, c] + s_vec[i, c] if active[i, c] else -load[c, kk, i]
                airborne[c, k, i] = not active[i, c]
        _record(k, steps, state, vehicle_state, 1 - now, keep, index, values, bridge, states, deck)
    return bridge, states, spring, airborne, deck, failed


def lanes_apply(system) -> bool:
    """Whether :func:`solve_direct_many` runs cases on ``system`` in lanes: a Newmark deck
    (not exact modes) with its stored effective inverse (:data:`vbi.solver.INVERSE_DOFS`)."""
    return system.exact_steps.shape[0] == 0 and system.effective_inverse.size > 0


def solve_direct_many(system, problems: list, keep: np.ndarray) -> list:
    """:func:`vbi.solver.solve_direct` of several coupled vehicles on one deck, ``LANES`` at a time.

    Parameters
    ----------
    system : vbi.solver.NewmarkSystem
        The shared deck at the shared time step (:func:`lanes_apply`).
    problems : list of tuple
        ``(vehicle, contacts, forcing, unilateral)`` of each case, as :func:`vbi.solver.solve_direct`
        takes them; the vehicles have DOFs and all have the same numbers of DOFs and contacts.
    keep : ndarray of int
        The bridge DOFs whose histories are kept (increasing).

    Returns
    -------
    list of vbi.solver.CoupledResult or vbi.solver.ContactError
        In input order: each case's result, or the error of a case whose contact set did not
        settle (raised by the caller when it reaches that case).
    """
    from vbi.solver import ContactError, DirectInputs

    keep = np.ascontiguousarray(keep, dtype=np.int64)
    inputs = [DirectInputs.of(system, *problem) for problem in problems]
    order = sorted(range(len(inputs)), key=lambda i: inputs[i].arguments[2].shape[0])  # by length
    out: list = [None] * len(inputs)
    for start in range(0, len(order), LANES):
        chosen = order[start : start + LANES]
        batch = [inputs[i] for i in chosen]
        batch += batch[-1:] * (LANES - len(batch))  # a short batch fills its lanes with its last case
        outputs = coupled_kernel_lanes(system.dt, system.kernel_arguments, *_stacked(batch), keep)
        for lane, i in enumerate(chosen):
            nt = batch[lane].arguments[2].shape[0]
            histories = [np.ascontiguousarray(history[lane, :, :nt]) for history in outputs[:2]]
            histories += [np.ascontiguousarray(history[lane, :nt]) for history in outputs[2:5]]
            try:
                out[i] = batch[lane].result(*histories, int(outputs[5][lane]), keep)
            except ContactError as error:
                out[i] = error
    return out


def _stacked(batch: list) -> tuple:
    """The lane kernel's arguments after ``dt`` and the deck from each case's
    :class:`vbi.solver.DirectInputs`: per-contact inputs padded to the longest case's steps."""
    steps = np.array([inputs.arguments[2].shape[0] for inputs in batch], dtype=np.int64)
    nt = int(steps.max())

    def padded(arrays):  # zeros after each case's end (written there only: the copy is what costs)
        first = arrays[0]
        out = np.empty((len(arrays), nt, *first.shape[1:]), dtype=first.dtype)
        for lane, array in enumerate(arrays):
            out[lane, : array.shape[0]] = array
            out[lane, array.shape[0] :] = 0
        return out

    def lanes_last(arrays):
        return np.ascontiguousarray(np.stack(arrays, axis=-1))

    vehicles = [inputs.arguments[0] for inputs in batch]
    contacts = [inputs.arguments[1] for inputs in batch]
    vehicle = tuple(lanes_last([v[part] for v in vehicles]) for part in range(6))
    contact = tuple(padded([c[part] for c in contacts]) for part in range(6))
    first = batch[0].arguments[3]
    forces = np.empty((nt, first.shape[1], len(batch)))  # (nt, nv, B): written in place, not transposed
    for lane, inputs in enumerate(batch):
        history = inputs.arguments[3]
        forces[: history.shape[0], :, lane] = history
        forces[history.shape[0] :, :, lane] = 0.0
    return (
        vehicle,
        contact,
        padded([inputs.arguments[2] for inputs in batch]),
        forces,
        lanes_last([inputs.arguments[4] for inputs in batch]),
        lanes_last([inputs.arguments[5] for inputs in batch]),
        lanes_last([inputs.arguments[6] for inputs in batch]),
        steps,
    )
