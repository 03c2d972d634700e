"""Longitudinal tyre forces under acceleration and braking (paper section 2.3, eqs. 4, 14-25).

Forces on the vehicle are positive forward (direction of travel). The tyres must supply
``F = m ax + Fd`` with ``m = mb + 4 mw`` the total mass and ``Fd`` the air drag (eq. 4).
- Braking (``F < 0``): the front axle takes ``beta F`` and the rear ``(1 - beta) F``
  (eqs. 14-16), split equally between the wheels of an axle.
- Driving (``F >= 0``): the front (driven) wheels carry the rolling resistance
  ``-fR N_i`` with ``fR = f0 (1 + V_kmh^2 / 19400)`` (eqs. 17-18); the rear (driving)
  axle supplies ``F + sum fR N_front`` (eq. 19), split equally.
- Each wheel is limited by static friction ``|Fx_i| <= mu N_i`` (eqs. 20-25); a wheel
  whose commanded force exceeds it saturates at the limit and is flagged. A wheel out of
  touch (``N_i = 0``, unilateral contact) transmits nothing and is not flagged.
Eq. (15) ``m ax = Fwxf + Fwxr + Fd`` is written with braking magnitudes (forces and
drag both opposing the motion); in the signed convention used here it is
``m ax = sum Fx - Fd``, which is what eqs. (16), (19), (21) and (25) give.
A vehicle with a single axle (sprung mass, quarter car) has only a "rear" (driving and
braking) contact. Units: N, m/s, m/s^2.
"""

from __future__ import annotations

import numpy as np

KMH = 3.6  # km/h per m/s


def drag_force(speed: np.ndarray, density: float, drag_coefficient: float, frontal_area: float):
    """Air drag ``Fd = rho Cd Ax V^2 / 2`` (eq. 4), acting against the motion [N]."""
    return 0.5 * density * drag_coefficient * frontal_area * np.asarray(speed) ** 2


def rolling_resistance_coefficient(speed: np.ndarray, f0: float) -> np.ndarray:
    """``fR = f0 (1 + V^2 / 19400)`` with V in km/h (eq. 18) [1]; ``speed`` in m/s."""
    return f0 * (1.0 + (np.asarray(speed) * KMH) ** 2 / 19400.0)


def longitudinal_forces(
    mode: str,
    normal_load: np.ndarray,
    front: np.ndarray,
    speed: np.ndarray,
    acceleration: np.ndarray,
    drag: np.ndarray,
    total_mass: float,
    friction_coefficient: float,
    braking_split: float,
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
    front : ndarray of bool, shape (n_contact,)
        True for the front (driven) axle.
    speed, acceleration, drag : ndarray, shape (n_time,)
        ``V`` [m/s], ``ax`` [m/s^2], ``Fd`` [N].
    total_mass : float
        ``m`` [kg].
    friction_coefficient, braking_split, rolling_resistance : float
        ``mu`` [1], ``beta`` [1], ``f0`` [1].

    Returns
    -------
    force : ndarray, shape (n_time, n_contact)
        ``Fx_i`` on the vehicle, + forward [N].
    saturated : ndarray of bool, shape (n_time, n_contact)
        True where the wheel is at its friction limit.
    """
    normal_load = np.asarray(normal_load, dtype=float)
    front = np.asarray(front, dtype=bool)
    rear = ~front
    cap = friction_coefficient * np.maximum(normal_load, 0.0)
    moving = (np.asarray(speed) > 0.0)[:, None]
    if mode == "off":
        zero = np.zeros_like(normal_load)
        return zero, zero.astype(bool)
    if mode == "saturated":
        force = np.where(moving, -cap, 0.0)
        return force, np.broadcast_to(moving, force.shape).copy()

    required = total_mass * np.asarray(acceleration) + np.asarray(drag)  # eq. (15), signed
    n_front, n_rear = int(front.sum()), int(rear.sum())
    front_share = braking_split if n_front else 0.0
    braking = np.zeros_like(normal_load)
    if n_front:
        braking[:, front] = (front_share * required / n_front)[:, None]  # eq. (16a)
    braking[:, rear] = ((1.0 - front_share) * required / n_rear)[:, None]  # eq. (16b)

    f_r = rolling_resistance_coefficient(speed, rolling_resistance)[:, None]
    driving = np.zeros_like(normal_load)
    resistance = f_r * normal_load
    driving[:, front] = -resistance[:, front]  # eq. (17)
    driving[:, rear] = ((required + resistance[:, front].sum(axis=1)) / n_rear)[:, None]  # eq. (19)

    commanded = np.where((required < 0.0)[:, None], braking, driving)
    commanded = np.where(moving, commanded, 0.0)
    force = np.clip(commanded, -cap, cap)  # eqs. (20), (22), (24)
    saturated = (np.abs(commanded) > cap) & (normal_load > 0.0)  # a flying wheel is not at its limit
    return force, saturated


def friction_limits(
    static_load: np.ndarray,
    front: np.ndarray,
    speed: float,
    total_mass: float,
    drag: float,
    friction_coefficient: float,
    braking_split: float,
    rolling_resistance: float,
) -> dict[str, float]:
    """Friction limits from the static wheel loads (eqs. 21, 23, 25).

    Returns
    -------
    dict
        ``braking`` [m/s^2]: largest deceleration magnitude (eq. 21);
        ``acceleration`` [m/s^2]: largest acceleration (eq. 25);
        ``front_wheel_speed`` [m/s]: speed above which rolling resistance alone exceeds
        friction on the front wheels (eq. 23; ``nan`` without front wheels).
    """
    static_load = np.asarray(static_load, dtype=float)
    front = np.asarray(front, dtype=bool)
    rear = ~front
    mu, beta, m = friction_coefficient, braking_split, total_mass
    n_front, n_rear = int(front.sum()), int(rear.sum())
    candidates = []
    if n_front:
        candidates.append((n_front * mu / beta * static_load[front].min() + drag) / m)  # eq. (21)
        rear_share = 1.0 - beta
    else:
        rear_share = 1.0
    candidates.append((n_rear * mu / rear_share * static_load[rear].min() + drag) / m)  # eq. (21)
    f_r = float(rolling_resistance_coefficient(speed, rolling_resistance))
    resistance = f_r * static_load[front].sum()
    accel = (n_rear * mu * static_load[rear].min() - drag - resistance) / m  # eq. (25)
    if n_front and mu > rolling_resistance:
        v_limit = np.sqrt(19400.0 * (mu / rolling_resistance - 1.0)) / KMH  # eq. (23)
    else:
        v_limit = np.nan
    return {
        "braking": float(min(candidates)),
        "acceleration": float(accel),
        "front_wheel_speed": float(v_limit),
    }
