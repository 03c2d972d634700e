"""Longitudinal tyre forces under acceleration and braking (paper section 2.3, eqs. 4, 14-25).

Forces on the vehicle are positive forward (direction of travel). The tyres must supply
``F = m ax + Fd`` with ``m = mb + 4 mw`` the total mass and ``Fd`` the air drag (eq. 4).
- Braking (``F < 0``): the front axle takes ``beta F`` and the rear ``(1 - beta) F``
  (eqs. 14-16), split between the wheels of an axle by their static loads (equally on the
  car). On more axles (docs/assumed-values.md) ``braking_split`` is the front axle's ``beta`` with the
  axles behind it sharing ``1 - beta`` by their static loads, one share per axle, or
  ``None``: every axle by its static load (:func:`braking_shares`).
- Driving (``F >= 0``): the wheels that do not drive (the car's front wheels) carry the
  rolling resistance ``-fR N_i`` with ``fR = f0 (1 + V_kmh^2 / 19400)`` (eqs. 17-18); the
  driving wheels (the car's rear axle, a truck's ``driven_axles``) supply
  ``F + sum fR N_rolling`` (eq. 19), shared by their static loads (equally on the car).
- Each wheel is limited by static friction ``|Fx_i| <= mu N_i`` (eqs. 20-25); a wheel
  whose commanded force exceeds it saturates at the limit and is flagged. A wheel out of
  touch (``N_i = 0``, unilateral contact) transmits nothing and is not flagged.
Eq. (15) ``m ax = Fwxf + Fwxr + Fd`` is written with braking magnitudes (forces and
drag both opposing the motion); in the signed convention used here it is
``m ax = sum Fx - Fd``, which is what eqs. (16), (19), (21) and (25) give.
A vehicle with a single axle (sprung mass, quarter car) has one driving and braking contact.
Units: N, m/s, m/s^2.
"""

from __future__ import annotations

import functools

import numpy as np

KMH = 3.6  # km/h per m/s

#: The front axle's braking share beta of the paper's section 4 [1], the default on two axles.
PAPER_BRAKING_SPLIT = 0.64


def drag_force(speed: np.ndarray, density: float, drag_coefficient: float, frontal_area: float):
    """Air drag ``Fd = rho Cd Ax V^2 / 2`` (eq. 4), acting against the motion [N]."""
    return 0.5 * density * drag_coefficient * frontal_area * np.asarray(speed) ** 2


def rolling_resistance_coefficient(speed: np.ndarray, f0: float) -> np.ndarray:
    """``fR = f0 (1 + V^2 / 19400)`` with V in km/h (eq. 18) [1]; ``speed`` in m/s."""
    return f0 * (1.0 + (np.asarray(speed) * KMH) ** 2 / 19400.0)


def braking_shares(static_load, axle, braking_split) -> np.ndarray:
    """Share of the braking force each contact takes, summing to 1 [1].

    Parameters
    ----------
    static_load : ndarray, shape (n_contact,)
        ``W_i`` [N].
    axle : ndarray of int, shape (n_contact,)
        Axle of each contact from the front (0).
    braking_split : float, sequence of float, None or "auto"
        ``beta``: the front axle's share (eq. 16), the axles behind it sharing ``1 - beta`` by
        their static loads; one share per axle; ``None``: by the static axle loads; ``"auto"``
        (the case default): :data:`PAPER_BRAKING_SPLIT` on two axles, by static load on more
        (a truck's steer axle does not take the car's 64 %). A single-axle vehicle takes
        everything on its axle. Within an axle the wheels share by their static loads.
    """
    static_load = np.asarray(static_load, dtype=float)
    axle = np.asarray(axle)
    n_axles = int(axle.max()) + 1
    axle_load = np.bincount(axle, weights=static_load, minlength=n_axles)
    if isinstance(braking_split, str):  # "auto"
        braking_split = PAPER_BRAKING_SPLIT if n_axles == 2 else None
    if braking_split is None or n_axles == 1:
        per_axle = axle_load / axle_load.sum()
    elif np.ndim(braking_split) == 0:
        rest = axle_load[1:] / axle_load[1:].sum()
        per_axle = np.concatenate([[braking_split], (1.0 - braking_split) * rest])
    else:
        per_axle = np.asarray(braking_split, dtype=float)
    return per_axle[axle] * static_load / axle_load[axle]


def traction_shares(static_load, driven) -> np.ndarray:
    """Share of the traction each driving contact supplies (by static load; 0 elsewhere) [1]."""
    weights = np.where(driven, np.asarray(static_load, dtype=float), 0.0)
    return weights / weights.sum()


def longitudinal_forces(
    mode: str,
    normal_load: np.ndarray,
    braking_share: np.ndarray,
    traction_share: np.ndarray,
    speed: np.ndarray,
    acceleration: np.ndarray,
    drag: np.ndarray,
    total_mass: float,
    friction_coefficient: float,
    rolling_resistance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Longitudinal force on the vehicle at each contact, and the saturation flags.

    Parameters
    ----------
    mode : {"model", "off", "saturated"}
        ``model``: section 2.3's law with friction caps; ``off``: no longitudinal force;
        ``saturated``: every wheel at ``mu N_i`` against the motion (braking beyond the limit).
    normal_load : ndarray, shape (n_time, n_contact)
        Compressive tyre load ``N_i`` [N].
    braking_share, traction_share : ndarray, shape (n_contact,)
        :func:`braking_shares` and :func:`traction_shares`; a contact with no traction
        share rolls (rolling resistance).
    speed, acceleration, drag : ndarray, shape (n_time,)
        ``V`` [m/s], ``ax`` [m/s^2], ``Fd`` [N].
    total_mass : float
        ``m`` [kg].
    friction_coefficient, rolling_resistance : float
        ``mu`` [1], ``f0`` [1].

    Returns
    -------
    force : ndarray, shape (n_time, n_contact)
        ``Fx_i`` on the vehicle, + forward [N].
    saturated : ndarray of bool, shape (n_time, n_contact)
        True where the wheel is at its friction limit.
    """
    normal_load = np.ascontiguousarray(normal_load, dtype=float)
    if mode == "off":
        zero = np.zeros_like(normal_load)
        return zero, zero.astype(bool)
    if mode == "saturated":
        moving = (np.asarray(speed) > 0.0)[:, None]
        force = np.where(moving, -friction_coefficient * np.maximum(normal_load, 0.0), 0.0)
        return force, np.broadcast_to(moving, force.shape).copy()
    force = np.empty_like(normal_load)
    saturated = np.empty(normal_load.shape, dtype=bool)
    f_r = rolling_resistance_coefficient(speed, rolling_resistance)
    vectors = (
        np.ascontiguousarray(a, dtype=float)
        for a in (braking_share, traction_share, speed, acceleration, drag, f_r)
    )
    _compiled_law()(normal_load, *vectors, float(total_mass), float(friction_coefficient), force, saturated)
    return force, saturated


def _model_law(
    normal_load, braking_share, traction_share, speed, acceleration, drag, f_r, total_mass, mu,
    force, saturated,
):  # fmt: skip
    """:func:`longitudinal_forces` of mode ``model`` into ``force`` and ``saturated``, one time step
    and contact at a time (compiled by :func:`_compiled_law`: a loop, not some twenty array
    operations on a run's (n_time, n_contact) arrays), with ``f_r`` the rolling resistance
    coefficient at each step (eq. 18, :func:`rolling_resistance_coefficient`). A max or a clip
    passes a NaN load on, as numpy's would, so that a diverged run shows in the forces."""
    n_time, n_contact = normal_load.shape
    resistance = np.empty(n_contact)
    for t in range(n_time):
        moving = speed[t] > 0.0
        required = total_mass * acceleration[t] + drag[t]  # eq. (15), signed
        rolling_total = 0.0
        for i in range(n_contact):
            resistance[i] = f_r[t] * normal_load[t, i] if traction_share[i] == 0.0 else 0.0
            # from the first term, as numpy's sum starts (not from 0.0: a total of -0 stays -0)
            rolling_total = resistance[i] if i == 0 else rolling_total + resistance[i]
        for i in range(n_contact):
            load = normal_load[t, i]
            if required < 0.0:
                commanded = required * braking_share[i]  # eq. (16)
            else:  # eq. (17) on the rolling wheels, eq. (19) on the driving ones
                commanded = (required + rolling_total) * traction_share[i] - resistance[i]
            if not moving:
                commanded = 0.0
            cap = mu * (0.0 if load <= 0.0 else load)  # as np.maximum: a load of -0 gives +0
            # eqs. (20), (22), (24): clipped to [-cap, cap] as numpy's clip does
            low = commanded if commanded != commanded or commanded > -cap else -cap
            force[t, i] = low if low != low or low < cap else cap
            saturated[t, i] = abs(commanded) > cap and load > 0.0  # a flying wheel is not at its limit


@functools.cache
def _compiled_law():
    """:func:`_model_law` compiled (numba, cached on disk), on first use: the tables and figures
    import this module without numba."""
    from numba import njit

    return njit(cache=True)(_model_law)


def friction_limits(
    static_load: np.ndarray,
    braking_share: np.ndarray,
    traction_share: np.ndarray,
    speed: float,
    total_mass: float,
    drag: float,
    friction_coefficient: float,
    rolling_resistance: float,
) -> dict[str, float]:
    """Friction limits from the static wheel loads (eqs. 21, 23, 25).

    Each contact caps its share of the force at ``mu W_i``; the vehicle's limit is its
    first contact to reach it. On the car this is eq. (21) per axle and eq. (25).

    Returns
    -------
    dict
        ``braking`` [m/s^2]: largest deceleration magnitude (eq. 21);
        ``acceleration`` [m/s^2]: largest acceleration (eq. 25);
        ``front_wheel_speed`` [m/s]: speed above which rolling resistance alone exceeds
        friction on the rolling wheels (eq. 23; ``nan`` if every wheel drives).
    """
    static_load = np.asarray(static_load, dtype=float)
    braking_share, traction_share = np.asarray(braking_share), np.asarray(traction_share)
    mu, m = friction_coefficient, total_mass
    braking = braking_share > 0.0
    brake = (np.min(mu * static_load[braking] / braking_share[braking]) + drag) / m  # eq. (21)
    rolling = traction_share == 0.0
    f_r = float(rolling_resistance_coefficient(speed, rolling_resistance))
    resistance = f_r * static_load[rolling].sum()
    driving = ~rolling
    traction = np.min(mu * static_load[driving] / traction_share[driving])
    accel = (traction - drag - resistance) / m  # eq. (25)
    if rolling.any() and mu > rolling_resistance:
        v_limit = np.sqrt(19400.0 * (mu / rolling_resistance - 1.0)) / KMH  # eq. (23)
    else:
        v_limit = np.nan
    return {"braking": float(brake), "acceleration": float(accel), "front_wheel_speed": float(v_limit)}
