"""Vehicle models riding the deck, all in one linear form (paper eqs. 1-8).

Every model is written about its static equilibrium as

``M q'' + C q' + K q = sum_i g_i Ft_i + f_ax ax + f_drag Fd``

with ``q`` the vehicle DOFs, and contact ``i`` a spring-damper (stiffness ``k_i``, damping
``c_i``) between the vehicle point ``g_i . q`` and the deck profile under it:
``Ft_i = k_i (Zg_i - g_i.q) + c_i (dZg_i - g_i.q')`` (eq. 13, with the roughness rate kept:
``dZg = deck velocity + V dw/dx + V dr/dx``). The compressive load on the deck is
``N_i = W_i + Ft_i`` with ``W_i`` the static load of the contact.
The same model gives the paper's state-space form ``dX/dt = A X + B U`` (eqs. 5-7) with
``X = [q, q']`` and ``U = [Zg_1..Zg_n, dZg_1..dZg_n, ax, Fd]`` (:meth:`VehicleModel.state_space`).

Conventions (docs/conventions.md): z up; pitch ``theta`` nose-down positive (the front attachment
moves by ``-a theta``); roll ``phi`` positive when the left side (wheels 1, 3) rises;
wheels 1 front-left, 2 front-right, 3 rear-left, 4 rear-right; front axle ``a`` ahead of
the centre of mass, rear axle ``b`` behind; half track ``tw``.

Pitch coupling (eq. 3): ``Iy theta'' = -sum s_i Fs_i + mb h g theta - mb h ax - Fd h``,
and in roll ``Ix phi'' = sum l_i Fs_i + mb h g phi`` (eq. 1c). The drag term follows
eq. (3), ``-Fd h``, not the ``+h Fd`` of the input matrix of eq. (6e): with eq. (3) a car
coasting on drag alone (``mb ax = -Fd``, no tyre force) feels no pitching moment, as it
must; eq. (6e)'s sign would pitch it by ``2 Fd h``.
Units: kg, kg m^2, N/m, N s/m, m, rad.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

GRAVITY = 9.81  # m/s^2, as used for the paper's static loads


@dataclass(frozen=True)
class VehicleModel:
    """A linear vehicle in the common form of this module.

    Attributes
    ----------
    name : str
        Model name (the case's ``vehicle.model``).
    dof_names : tuple of str
        Names of the DOFs of ``q``.
    mass, damping, stiffness : ndarray, shape (n_dof, n_dof)
        Internal matrices (suspension and pitch-coupling terms) [kg, N s/m, N/m].
    contact_vectors : ndarray, shape (n_contact, n_dof)
        Rows ``g_i``: the vehicle point each contact spring attaches to [1 or m].
    contact_stiffness, contact_damping : ndarray, shape (n_contact,)
        ``k_i`` [N/m] and ``c_i`` [N s/m] of the contact springs (tyres, or suspensions
        for massless wheels in rigid contact).
    static_loads : ndarray, shape (n_contact,)
        ``W_i`` [N].
    axle_offsets : ndarray, shape (n_contact,)
        Position of each contact behind the front axle (0 or negative) [m].
    lateral_offsets : ndarray, shape (n_contact,)
        Lateral position of each contact, left positive [m].
    axle : ndarray of int, shape (n_contact,)
        Axle of each contact, numbered from the front (0); the wheels of an axle share it.
    driven : ndarray of bool, shape (n_contact,)
        True for the wheels that supply traction (the car's rear wheels, section 2.3); the
        others carry rolling resistance (:func:`vbi.tyres.longitudinal_forces`).
    labels : tuple of str
        Contact names.
    accel_forcing, drag_forcing : ndarray, shape (n_dof,)
        ``f_ax`` [N s^2/m] and ``f_drag`` [1 or m]: generalised force per unit ``ax`` and ``Fd``.
    total_mass : float
        ``m`` for the longitudinal force balance [kg].
    body_dofs : dict
        Index in ``q`` of ``bounce``, ``pitch``, ``roll`` where the model has them.
    responses : dict
        Further body responses as rows over ``q`` (n_dof,): ``trailer_bounce`` and
        ``trailer_pitch`` of an articulated vehicle, whose trailer is not a DOF of its own.
    fifth_wheel : tuple or None
        ``(stiffness_row, damping_row, mass_row, static)``: the coupling force of an
        articulated vehicle (+ up on the trailer) is ``k.q + c.q' + m.q'' + static`` [N].
    """

    name: str
    dof_names: tuple[str, ...]
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    contact_vectors: np.ndarray
    contact_stiffness: np.ndarray
    contact_damping: np.ndarray
    static_loads: np.ndarray
    axle_offsets: np.ndarray
    lateral_offsets: np.ndarray
    axle: np.ndarray
    driven: np.ndarray
    labels: tuple[str, ...]
    accel_forcing: np.ndarray
    drag_forcing: np.ndarray
    total_mass: float
    body_dofs: dict[str, int] = field(default_factory=dict)
    responses: dict[str, np.ndarray] = field(default_factory=dict)
    fifth_wheel: tuple | None = None

    @property
    def n_dof(self) -> int:
        """Number of vehicle DOFs."""
        return len(self.dof_names)

    @property
    def n_contact(self) -> int:
        """Number of contacts with the deck."""
        return len(self.labels)

    @property
    def wheelbase(self) -> float:
        """Distance from the front to the rear axle [m] (0 for one axle)."""
        return float(-self.axle_offsets.min()) if self.axle_offsets.size else 0.0

    def kept(self, key, build):
        """``build()``, computed once for this model and kept under ``key`` (hashable): the model
        is frozen, so what follows from it alone (and ``key``) never changes. Kept arrays are
        handed out read-only or copied by the caller."""
        store = self.__dict__.setdefault("_kept", {})
        if key not in store:
            store[key] = build()
        return store[key]

    def wheel_dofs(self) -> np.ndarray:
        """The unsprung mass right above each contact: its DOF index, or -1 where the contact
        spring attaches to a body (sprung mass, rigid beam) or to nothing (moving force)."""

        def find():
            out = np.full(self.n_contact, -1)
            bodies = set(self.body_dofs.values())
            for i, row in enumerate(self.contact_vectors):
                nonzero = np.flatnonzero(row)
                if nonzero.size == 1 and row[nonzero[0]] == 1.0 and nonzero[0] not in bodies:
                    out[i] = nonzero[0]
            return out

        return self.kept("wheel_dofs", find).copy()

    def response_rows(self) -> dict[str, np.ndarray]:
        """Every body response as a row over ``q``: ``bounce``, ``pitch``, ``roll`` (where the
        model has them) and :attr:`responses`."""
        rows = {}
        for name, dof in self.body_dofs.items():
            rows[name] = np.zeros(self.n_dof)
            rows[name][dof] = 1.0
        return {**rows, **self.responses}

    def forcing(self, acceleration: np.ndarray, drag: np.ndarray) -> np.ndarray:
        """External generalised force history ``f_ax ax + f_drag Fd``, shape (n_time, n_dof)."""
        acceleration, drag = np.ravel(acceleration), np.ravel(drag)  # np.outer's product, broadcast
        # formed along time (the long axis innermost: numpy's broadcast over a short last axis
        # costs twice as much) and returned transposed, the same numbers
        return (self.accel_forcing[:, None] * acceleration + self.drag_forcing[:, None] * drag).T

    def coupled_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and damping including the contact springs on a rigid, fixed road (formed
        once: the model is frozen; read-only arrays)."""

        def form():
            g = self.contact_vectors
            k = self.stiffness + g.T @ (self.contact_stiffness[:, None] * g)
            c = self.damping + g.T @ (self.contact_damping[:, None] * g)
            k.flags.writeable = c.flags.writeable = False
            return k, c

        return self.kept("coupled_matrices", form)

    def newmark_inverse(self, dt: float) -> np.ndarray:
        """``(K + 4/dt^2 M + 2/dt C)^-1``, the vehicle's effective matrix of the Newmark step
        ``dt`` inverted (kept per step size; read-only)."""

        def invert():
            inverse = np.linalg.inv(self.stiffness + 4.0 / dt**2 * self.mass + 2.0 / dt * self.damping)
            inverse.flags.writeable = False
            return inverse

        return self.kept(("newmark_inverse", dt), invert)

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies on a rigid, fixed road (its contact springs to ground),
        ascending [Hz]; none for a model without DOFs."""
        if self.n_dof == 0:
            return np.zeros(0)

        def solve():
            stiffness, _ = self.coupled_matrices()
            eigenvalues = np.linalg.eigvals(np.linalg.solve(self.mass, stiffness)).real
            return np.sort(np.sqrt(np.clip(eigenvalues, 0.0, None))) / (2 * np.pi)

        return self.kept("natural_frequencies", solve).copy()

    def static_response(self, road: np.ndarray, forcing: np.ndarray) -> np.ndarray:
        """Static displacement ``q`` on a rigid road of heights ``road`` under ``forcing``."""
        if self.n_dof == 0:
            return np.zeros(0)
        k, _ = self.coupled_matrices()
        rhs = forcing + self.contact_vectors.T @ (self.contact_stiffness * road)
        return np.linalg.solve(k, rhs)

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """The paper's ``dX/dt = A X + B U`` (eqs. 5-7).

        ``X = [q, q']``; ``U = [Zg_1..Zg_n, dZg_1..dZg_n, ax, Fd]`` with ``Zg`` the deck
        profile (deck displacement + roughness) under each contact [m] and ``dZg`` its rate
        along the moving contact [m/s].

        Returns
        -------
        A : ndarray, shape (2 n_dof, 2 n_dof)
        B : ndarray, shape (2 n_dof, 2 n_contact + 2)
        """
        n = self.n_dof
        k, c = self.coupled_matrices()
        m_inv = np.linalg.inv(self.mass)
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -m_inv @ k
        a[n:, n:] = -m_inv @ c
        g = self.contact_vectors
        inputs = np.hstack(
            [
                g.T * self.contact_stiffness,
                g.T * self.contact_damping,
                self.accel_forcing[:, None],
                self.drag_forcing[:, None],
            ]
        )
        b = np.zeros((2 * n, inputs.shape[1]))
        b[n:] = m_inv @ inputs
        return a, b


def _contacts_from_axles(axle_spacings) -> np.ndarray:
    return -np.concatenate([[0.0], np.cumsum(np.asarray(axle_spacings, dtype=float))])


def moving_force(axle_loads, axle_spacings) -> VehicleModel:
    """Constant axle loads with spacings front to rear (no DOFs).

    Parameters
    ----------
    axle_loads : sequence of float
        Load of each axle, front first [N].
    axle_spacings : sequence of float
        Distance between consecutive axles [m] (one fewer than the loads).
    """
    loads = np.asarray(axle_loads, dtype=float)
    n = loads.size
    driven = np.ones(n, dtype=bool)
    driven[0] = n == 1  # as the car: the front axle rolls, the ones behind it drive
    return VehicleModel(
        name="moving_force",
        dof_names=(),
        mass=np.zeros((0, 0)),
        damping=np.zeros((0, 0)),
        stiffness=np.zeros((0, 0)),
        contact_vectors=np.zeros((n, 0)),
        contact_stiffness=np.zeros(n),
        contact_damping=np.zeros(n),
        static_loads=loads,
        axle_offsets=_contacts_from_axles(axle_spacings),
        lateral_offsets=np.zeros(n),
        axle=np.arange(n),
        driven=driven,
        labels=tuple(f"axle_{i + 1}" for i in range(n)),
        accel_forcing=np.zeros(0),
        drag_forcing=np.zeros(0),
        total_mass=float(loads.sum() / GRAVITY),
    )


def sprung_mass(mass: float, stiffness: float, damping: float) -> VehicleModel:
    """One mass on one spring-damper riding the deck.

    Parameters
    ----------
    mass : float
        Sprung mass [kg].
    stiffness : float
        Spring stiffness [N/m].
    damping : float
        Damper coefficient [N s/m].
    """
    return VehicleModel(
        name="sprung_mass",
        dof_names=("bounce",),
        mass=np.array([[mass]]),
        damping=np.zeros((1, 1)),
        stiffness=np.zeros((1, 1)),
        contact_vectors=np.ones((1, 1)),
        contact_stiffness=np.array([stiffness]),
        contact_damping=np.array([damping]),
        static_loads=np.array([mass * GRAVITY]),
        axle_offsets=np.zeros(1),
        lateral_offsets=np.zeros(1),
        axle=np.zeros(1, dtype=int),
        driven=np.ones(1, dtype=bool),
        labels=("contact",),
        accel_forcing=np.zeros(1),
        drag_forcing=np.zeros(1),
        total_mass=mass,
        body_dofs={"bounce": 0},
    )


def quarter_car(
    body_mass: float,
    wheel_mass: float,
    suspension_stiffness: float,
    suspension_damping: float,
    tyre_stiffness: float,
    tyre_damping: float,
) -> VehicleModel:
    """Body on a suspension on a wheel on a tyre (2 DOF: body, wheel). Units as in :func:`full_car`."""
    ks, cs = suspension_stiffness, suspension_damping
    return VehicleModel(
        name="quarter_car",
        dof_names=("bounce", "wheel"),
        mass=np.diag([body_mass, wheel_mass]),
        damping=cs * np.array([[1.0, -1.0], [-1.0, 1.0]]),
        stiffness=ks * np.array([[1.0, -1.0], [-1.0, 1.0]]),
        contact_vectors=np.array([[0.0, 1.0]]),
        contact_stiffness=np.array([tyre_stiffness]),
        contact_damping=np.array([tyre_damping]),
        static_loads=np.array([(body_mass + wheel_mass) * GRAVITY]),
        axle_offsets=np.zeros(1),
        lateral_offsets=np.zeros(1),
        axle=np.zeros(1, dtype=int),
        driven=np.ones(1, dtype=bool),
        labels=("wheel",),
        accel_forcing=np.zeros(2),
        drag_forcing=np.zeros(2),
        total_mass=body_mass + wheel_mass,
        body_dofs={"bounce": 0},
    )


def rigid_beam(
    mass: float,
    pitch_inertia: float,
    axle_spacing: float,
    suspension_stiffness: float,
    suspension_damping: float,
    cg_height: float = 0.0,
    pitch_coupling: bool = False,
) -> VehicleModel:
    """Yang & Wu's suspended rigid beam: bounce and pitch on two suspensions, massless wheels.

    The wheels are massless and in rigid contact with the deck, so each suspension is the
    contact spring (Yang & Wu 2001, docs/references.md). The centre of mass is midway between the axles.

    Parameters
    ----------
    mass : float
        Beam mass ``Mv`` [kg].
    pitch_inertia : float
        ``Iv`` [kg m^2].
    axle_spacing : float
        Distance between the two suspensions ``d`` [m].
    suspension_stiffness, suspension_damping : float
        Each suspension [N/m], [N s/m].
    cg_height : float
        Height ``h`` of the centre of mass above the contact level, for pitch coupling [m].
    pitch_coupling : bool
        Add eq. (3)'s ``Mv h g theta - Mv h ax - Fd h`` to the pitch equation.
    """
    half = axle_spacing / 2.0
    stiffness = np.zeros((2, 2))
    accel_forcing = np.zeros(2)
    drag_forcing = np.zeros(2)
    if pitch_coupling:
        stiffness[1, 1] = -mass * cg_height * GRAVITY  # eq. (3): + mb h g theta on the right
        accel_forcing[1] = -mass * cg_height  # eq. (3): - mb h ax
        drag_forcing[1] = -cg_height  # eq. (3): - Fd h
    return VehicleModel(
        name="rigid_beam",
        dof_names=("bounce", "pitch"),
        mass=np.diag([mass, pitch_inertia]),
        damping=np.zeros((2, 2)),
        stiffness=stiffness,
        contact_vectors=np.array([[1.0, -half], [1.0, half]]),  # Zb - s theta
        contact_stiffness=np.full(2, suspension_stiffness),
        contact_damping=np.full(2, suspension_damping),
        static_loads=np.full(2, mass * GRAVITY / 2.0),
        axle_offsets=np.array([0.0, -axle_spacing]),
        lateral_offsets=np.zeros(2),
        axle=np.array([0, 1]),
        driven=np.array([False, True]),
        labels=("front", "rear"),
        accel_forcing=accel_forcing,
        drag_forcing=drag_forcing,
        total_mass=mass,
        body_dofs={"bounce": 0, "pitch": 1},
    )


def full_car(
    body_mass: float,
    wheel_mass: float,
    pitch_inertia: float,
    roll_inertia: float,
    front_axle_distance: float,
    rear_axle_distance: float,
    half_track: float,
    cg_height: float,
    suspension_stiffness: float,
    suspension_damping: float,
    tyre_stiffness: float,
    tyre_damping: float,
    pitch_coupling: bool = True,
) -> VehicleModel:
    """The paper's 7-DOF vehicle (eqs. 1-8): DOFs ``[phi, theta, Zb, Zw1..Zw4]``.

    Parameters
    ----------
    body_mass : float
        ``mb`` [kg].
    wheel_mass : float
        ``mw``, each wheel [kg].
    pitch_inertia, roll_inertia : float
        ``Iy``, ``Ix`` [kg m^2].
    front_axle_distance, rear_axle_distance : float
        ``a``, ``b``: centre of mass to the front and rear axles [m].
    half_track : float
        ``tw``: half the distance between left and right wheels [m].
    cg_height : float
        ``h``: height of the centre of mass above the wheel centres [m].
    suspension_stiffness, suspension_damping : float
        ``Ks`` [N/m], ``Cs`` [N s/m], each suspension.
    tyre_stiffness, tyre_damping : float
        ``Kt`` [N/m], ``Ct`` [N s/m], each tyre.
    pitch_coupling : bool
        Add eq. (3)'s acceleration, braking, drag and gravity terms (and eq. 1c's roll term).
    """
    a, b, tw, h = front_axle_distance, rear_axle_distance, half_track, cg_height
    s = np.array([a, a, -b, -b])  # eq. (2): Zbi = Zb - s_i theta + l_i phi
    lat = np.array([tw, -tw, tw, -tw])
    phi, theta, bounce = 0, 1, 2
    attach = np.zeros((4, 7))  # h_i: suspension extension Zw_i - Zbi
    for i in range(4):
        attach[i, 3 + i] = 1.0
        attach[i, bounce] = -1.0
        attach[i, theta] = s[i]
        attach[i, phi] = -lat[i]
    stiffness = suspension_stiffness * attach.T @ attach
    damping = suspension_damping * attach.T @ attach
    accel_forcing = np.zeros(7)
    drag_forcing = np.zeros(7)
    if pitch_coupling:
        stiffness[theta, theta] -= body_mass * h * GRAVITY  # eq. (3): + mb h g theta
        stiffness[phi, phi] -= body_mass * h * GRAVITY  # eq. (1c): + mb h g phi
        accel_forcing[theta] = -body_mass * h  # eq. (3): - mb h ax
        drag_forcing[theta] = -h  # eq. (3): - Fd h (not eq. 6e's + h Fd, see module docstring)
    contact_vectors = np.zeros((4, 7))
    contact_vectors[np.arange(4), 3 + np.arange(4)] = 1.0
    wheelbase = a + b
    front_load = wheel_mass * GRAVITY + body_mass * GRAVITY * (b / wheelbase) / 2.0
    rear_load = wheel_mass * GRAVITY + body_mass * GRAVITY * (a / wheelbase) / 2.0
    return VehicleModel(
        name="full_car",
        dof_names=("roll", "pitch", "bounce", "wheel_1", "wheel_2", "wheel_3", "wheel_4"),
        mass=np.diag([roll_inertia, pitch_inertia, body_mass] + [wheel_mass] * 4),
        damping=damping,
        stiffness=stiffness,
        contact_vectors=contact_vectors,
        contact_stiffness=np.full(4, tyre_stiffness),
        contact_damping=np.full(4, tyre_damping),
        static_loads=np.array([front_load, front_load, rear_load, rear_load]),
        axle_offsets=np.array([0.0, 0.0, -wheelbase, -wheelbase]),
        lateral_offsets=lat,
        axle=np.array([0, 0, 1, 1]),
        driven=np.array([False, False, True, True]),
        labels=("front_left", "front_right", "rear_left", "rear_right"),
        accel_forcing=accel_forcing,
        drag_forcing=drag_forcing,
        total_mass=body_mass + 4 * wheel_mass,
        body_dofs={"bounce": bounce, "pitch": theta, "roll": phi},
    )


def _per_axle(value, n: int, key: str) -> np.ndarray:
    """A per-axle key, a number for every axle or a list of one per axle, as ``n`` values.

    Raises
    ------
    vbi.case.CaseError
        For a list whose length is not ``n`` (the schema cannot check it).
    """
    if np.ndim(value) == 0:
        return np.full(n, float(value))
    values = np.asarray(value, dtype=float)
    if values.shape != (n,):
        from vbi.case import CaseError

        raise CaseError(f"vehicle.{key}: got {values.size} values, expected {n} (one per axle)")
    return values.copy()


def _axle_values(n: int, *values) -> dict[str, np.ndarray]:
    """The per-axle keys (:data:`_PER_AXLE` order) as ``n`` values each (:func:`_per_axle`)."""
    return {key: _per_axle(value, n, key) for key, value in zip(_PER_AXLE, values, strict=True)}


_PER_AXLE = ("suspension_stiffness", "suspension_damping", "wheel_mass", "tyre_stiffness", "tyre_damping")


def _driven(driven_axles, n: int) -> np.ndarray:
    """``driven_axles`` (indices from the front) as one flag per axle."""
    indices = [int(i) for i in np.atleast_1d(driven_axles)]
    if not indices or any(i < 0 or i >= n for i in indices):
        from vbi.case import CaseError

        raise CaseError(
            f"vehicle.driven_axles: got {list(indices)!r}, expected at least one axle index from 0 "
            f"(front) to {n - 1}"
        )
    driven = np.zeros(n, dtype=bool)
    driven[indices] = True
    return driven


def _check_axle_order(positions: np.ndarray, key: str, minimum: int) -> None:
    """Axles given front first, at least ``minimum`` of them, each behind the one before."""
    from vbi.case import CaseError

    if positions.size < minimum:
        raise CaseError(f"vehicle.{key}: got {positions.size} axle(s), expected at least {minimum}")
    if np.any(np.diff(positions) <= 0.0):
        raise CaseError(
            f"vehicle.{key}: got axles at {positions.tolist()} m behind their body's centre of mass, "
            "expected them front first, each behind the one before"
        )


def _planar(
    name: str,
    bodies: list[tuple[float, float, float]],
    axle_body: np.ndarray,
    axle_distances: np.ndarray,
    axle_offsets: np.ndarray,
    per_axle: dict[str, np.ndarray],
    driven: np.ndarray,
    pitch_coupling: bool,
    hinge: tuple[float, float, float] | None = None,
) -> VehicleModel:
    """Rigid bodies on axles in one plane, maybe a tractor and semitrailer joined by a fifth wheel.

    The bodies' coordinates ``p = [z_0, theta_0, (z_1, theta_1,) w_1..w_n]`` (bounce up and pitch
    nose-down at each centre of mass, one wheel per axle) are written ``p = T q``: ``T = I``
    for one body; with a fifth wheel ``b1`` behind the tractor's centre of mass and ``a2``
    ahead of the trailer's, the hinge ``z_0 + b1 theta_0 = z_1 - a2 theta_1`` leaves
    ``q = [z_0, theta_0, theta_1, w_1..w_n]`` with ``z_1 = z_0 + b1 theta_0 + a2 theta_1``, and
    the model's matrices are ``T^T M T``, ``T^T C T``, ``T^T K T`` (no Lagrange multiplier).
    Each suspension joins wheel ``w_j`` to its body's point ``z + d_j theta`` (``d_j`` behind
    the centre of mass); each tyre joins the wheel to the deck.

    Static loads: the linear statics of the springs under gravity on a flat rigid road (no
    pitch-coupling terms), which settles the statically indeterminate cases (3 or more axles
    on one body, the trailer's axles with the hinge).

    Pitch coupling (docs/conventions.md, the trucks' eq. 3): the tyres' longitudinal forces act at road
    level and are taken shared by static axle load, ``Fx_j = F W_j / W`` with ``F = m ax + Fd``
    (what ``tyres.braking_split: null`` gives in braking); the drag is shared by mass, each
    part's share ``Fd m_i / m`` at its own centre of mass; each body's inertia ``-m_b ax`` and
    drag share act at its centre of mass, ``h_b`` above the road, each wheel's at road level
    (lumped at its contact: the wheel radius is not an input); the fifth wheel, ``h5`` above
    the road, carries the longitudinal force ``F P / W`` (``P`` the static kingpin load). All
    the horizontal forces are then ``F / (m g)`` times the static vertical ones, and each body's
    pitch moment is
    ``-G_b (ax + Fd / m) / g`` with ``G_b`` its gravity term: a body whose static vertical forces
    act ``e`` below its centre of mass has ``G_b theta`` (``sum e F``) in its pitch equation,
    ``G = m h g`` for a lone body (eq. 3's ``mb h g theta``), ``m1 h1 g + h5 P`` for the tractor
    and ``m2 h2 g - h5 P`` for the trailer. A vehicle coasting on drag alone
    (``m ax = -Fd``) therefore feels no pitch moment and its fifth wheel no longitudinal force.

    Parameters
    ----------
    bodies : list of (mass, pitch_inertia, cg_height)
        [kg], [kg m^2], [m]; the tractor first.
    axle_body : ndarray of int
        The body each axle hangs from.
    axle_distances : ndarray
        ``d_j``: each axle behind its body's centre of mass [m].
    axle_offsets : ndarray
        Each axle behind the front axle (0 or negative) [m].
    per_axle : dict
        ``suspension_stiffness``, ``suspension_damping``, ``wheel_mass``, ``tyre_stiffness``,
        ``tyre_damping``, one value per axle.
    hinge : (b1, a2, h5) or None
        The fifth wheel joining body 0 (tractor) and body 1 (trailer) [m].
    """
    n_body, n_axle = len(bodies), axle_body.size
    masses = np.array([body[0] for body in bodies])
    n_p = 2 * n_body + n_axle
    wheels = 2 * n_body + np.arange(n_axle)
    m_p = np.diag(np.concatenate([np.ravel([body[:2] for body in bodies]), per_axle["wheel_mass"]]))
    extension = np.zeros((n_axle, n_p))  # suspension extension w_j - (z + d_j theta)
    extension[np.arange(n_axle), wheels] = 1.0
    extension[np.arange(n_axle), 2 * axle_body] = -1.0
    extension[np.arange(n_axle), 2 * axle_body + 1] = -axle_distances
    if hinge is None:
        transform = np.eye(n_p)
        dof_names = ("bounce", "pitch")
    else:
        b1, a2, _ = hinge
        transform = np.delete(np.eye(n_p), 2, axis=1)  # q drops the trailer's bounce z_1 ...
        transform[2, :3] = [1.0, b1, a2]  # ... z_1 = z_0 + b1 theta_0 + a2 theta_1
        dof_names = ("bounce", "pitch", "trailer_pitch")
    reduced = extension @ transform
    stiffness = reduced.T @ (per_axle["suspension_stiffness"][:, None] * reduced)
    damping = reduced.T @ (per_axle["suspension_damping"][:, None] * reduced)
    mass = transform.T @ m_p @ transform
    contact_vectors = transform[wheels]
    tyre_stiffness = per_axle["tyre_stiffness"]

    pitch = 2 * np.arange(n_body) + 1
    gravity = -GRAVITY * np.diag(m_p).copy()
    gravity[pitch] = 0.0  # weight on the bounce and wheel DOFs only
    coupled = stiffness + contact_vectors.T @ (tyre_stiffness[:, None] * contact_vectors)
    settled = np.linalg.solve(coupled, transform.T @ gravity)
    static_loads = -tyre_stiffness * (contact_vectors @ settled)  # compressive tyre loads W_j
    suspension = per_axle["suspension_stiffness"] * (reduced @ settled)  # up on the bodies

    total_mass = float(masses.sum() + per_axle["wheel_mass"].sum())
    gravity_terms = np.array([body[0] * body[2] * GRAVITY for body in bodies])  # m h g
    fifth_wheel = None
    responses = {}
    if hinge is not None:
        _, _, h5 = hinge
        trailer = axle_body == 1
        kingpin = float(masses[1] * GRAVITY - suspension[trailer].sum())  # P, up on the trailer
        gravity_terms += np.array([h5 * kingpin, -h5 * kingpin])
        # the trailer's bounce equation m2 z_1'' = sum Fs_j + F5 read for F5 (+ up on the trailer)
        fifth_wheel = (
            -(per_axle["suspension_stiffness"][trailer] @ reduced[trailer]),
            -(per_axle["suspension_damping"][trailer] @ reduced[trailer]),
            masses[1] * transform[2],
            kingpin,
        )
        responses = {"trailer_bounce": transform[2].copy(), "trailer_pitch": transform[3].copy()}
    accel_p, drag_p = np.zeros(n_p), np.zeros(n_p)
    if pitch_coupling:
        geometric = np.zeros((n_p, n_p))
        geometric[pitch, pitch] = -gravity_terms  # + G theta on the right of each pitch equation
        stiffness = stiffness + transform.T @ geometric @ transform
        accel_p[pitch] = -gravity_terms / GRAVITY  # - G ax / g
        drag_p[pitch] = -gravity_terms / (GRAVITY * total_mass)  # - G Fd / (m g)
    return VehicleModel(
        name=name,
        dof_names=dof_names + tuple(f"wheel_{j + 1}" for j in range(n_axle)),
        mass=mass,
        damping=damping,
        stiffness=stiffness,
        contact_vectors=contact_vectors,
        contact_stiffness=tyre_stiffness.copy(),
        contact_damping=per_axle["tyre_damping"].copy(),
        static_loads=static_loads,
        axle_offsets=axle_offsets,
        lateral_offsets=np.zeros(n_axle),
        axle=np.arange(n_axle),
        driven=driven,
        labels=tuple(f"axle_{j + 1}" for j in range(n_axle)),
        accel_forcing=transform.T @ accel_p,
        drag_forcing=transform.T @ drag_p,
        total_mass=total_mass,
        body_dofs={"bounce": 0, "pitch": 1},
        responses=responses,
        fifth_wheel=fifth_wheel,
    )


def truck(
    body_mass: float,
    pitch_inertia: float,
    axle_distances,
    suspension_stiffness,
    tyre_stiffness,
    wheel_mass,
    suspension_damping=0.0,
    tyre_damping=0.0,
    cg_height: float = 0.0,
    pitch_coupling: bool = True,
    driven_axles=(1,),
) -> VehicleModel:
    """A rigid body (bounce, pitch) on ``n >= 2`` axles, one wheel mass each: ``2 + n`` DOFs.

    DOFs ``[bounce, pitch, wheel_1..wheel_n]``, contacts ``axle_1..axle_n`` front first. The
    static axle loads come from the linear statics of the springs (3 or more axles are
    statically indeterminate). Pitch coupling as eq. (3) with the tyre forces at road level:
    ``I theta'' = sum_j d_j Fs_j + mb h g theta - mb h (ax + Fd / m)``, i.e. the body's inertia
    ``-mb ax`` at its centre of mass ``h`` above the road, the wheels' longitudinal inertia at
    road level (lumped at the contact, as the car's at its reference level) and the drag shared
    by mass over the body (at its centre of mass) and the wheels (see :func:`_planar`): its
    resultant passes through the vehicle's centre of mass, so coasting on drag alone
    (``m ax = -Fd``, ``m`` the total mass) pitches nothing.

    Parameters
    ----------
    body_mass : float
        ``mb`` [kg].
    pitch_inertia : float
        ``I`` about the centre of mass [kg m^2].
    axle_distances : sequence of float
        ``d_j``: each axle's distance behind the centre of mass, front first (negative ahead),
        e.g. ``[-1.5, 2.5, 3.9]`` [m].
    suspension_stiffness, tyre_stiffness : float or sequence of float
        ``k_s``, ``k_t`` of each axle (a number for all) [N/m].
    wheel_mass : float or sequence of float
        ``m_w`` of each axle [kg].
    suspension_damping, tyre_damping : float or sequence of float
        ``c_s``, ``c_t`` of each axle [N s/m]; default 0.
    cg_height : float
        ``h``: height of the centre of mass above the road [m]; default 0.
    pitch_coupling : bool
        Add the varied-speed pitch terms above.
    driven_axles : sequence of int
        The axles (from the front, 0-based) that supply traction; default the second.

    Raises
    ------
    vbi.case.CaseError
        For fewer than 2 axles, axles out of order, a per-axle list of the wrong length or a
        driven axle that does not exist.
    """
    distances = np.atleast_1d(np.asarray(axle_distances, dtype=float))
    _check_axle_order(distances, "axle_distances", 2)
    n = distances.size
    return _planar(
        "truck",
        [(body_mass, pitch_inertia, cg_height)],
        np.zeros(n, dtype=int),
        distances,
        distances[0] - distances,
        _axle_values(n, suspension_stiffness, suspension_damping, wheel_mass, tyre_stiffness, tyre_damping),
        _driven(driven_axles, n),
        pitch_coupling,
    )


def half_car(
    body_mass: float,
    pitch_inertia: float,
    wheel_mass,
    front_axle_distance: float,
    rear_axle_distance: float,
    suspension_stiffness,
    tyre_stiffness,
    suspension_damping=0.0,
    tyre_damping=0.0,
    cg_height: float = 0.0,
    pitch_coupling: bool = True,
) -> VehicleModel:
    """A planar two-axle vehicle (VBI-2D's ``Vehicle_2``): the :func:`truck` on axles ``a`` ahead
    of and ``b`` behind the centre of mass, the rear axle driven (as the car, section 2.3).

    DOFs ``[bounce, pitch, wheel_1, wheel_2]``; static axle loads by the lever rule plus each
    wheel's weight. ``wheel_mass``, ``suspension_*`` and ``tyre_*`` are a number (both axles)
    or ``[front, rear]``; units and the pitch coupling as in :func:`truck`.

    Parameters
    ----------
    front_axle_distance, rear_axle_distance : float
        ``a``, ``b``: centre of mass to the front and rear axles [m].
    """
    model = truck(
        body_mass,
        pitch_inertia,
        [-front_axle_distance, rear_axle_distance],
        suspension_stiffness,
        tyre_stiffness,
        wheel_mass,
        suspension_damping,
        tyre_damping,
        cg_height,
        pitch_coupling,
        driven_axles=(1,),
    )
    return replace(model, name="half_car")


def tractor_semitrailer(
    tractor_mass: float,
    tractor_pitch_inertia: float,
    trailer_mass: float,
    trailer_pitch_inertia: float,
    tractor_axle_distances,
    trailer_axle_distances,
    fifth_wheel_tractor_distance: float,
    fifth_wheel_trailer_distance: float,
    suspension_stiffness,
    tyre_stiffness,
    wheel_mass,
    suspension_damping=0.0,
    tyre_damping=0.0,
    tractor_cg_height: float = 0.0,
    trailer_cg_height: float = 0.0,
    fifth_wheel_height: float = 0.0,
    pitch_coupling: bool = True,
    driven_axles=(1,),
) -> VehicleModel:
    """A tractor (``z1``, ``theta1``) and semitrailer (``z2``, ``theta2``) joined at the fifth wheel.

    The fifth wheel, ``b1`` behind the tractor's centre of mass and ``a2`` ahead of the
    trailer's, carries a vertical force and no moment: ``z1 + b1 theta1 = z2 - a2 theta2``. The
    DOFs are ``[bounce, pitch, trailer_pitch, wheel_1..wheel_n]`` (``z1``, ``theta1``,
    ``theta2``, one wheel per axle, the tractor's two first), the bodies' matrices reduced by
    ``z2 = z1 + b1 theta1 + a2 theta2`` (:func:`_planar`). ``responses`` give the trailer's
    bounce and pitch, ``fifth_wheel`` the fifth-wheel force on the trailer (+ up) from the
    trailer's bounce equation, its static part the kingpin load ``P``. The static axle loads
    come from the linear statics of the springs and the hinge.

    Pitch coupling (docs/conventions.md): each body's inertia at its centre of mass (heights ``h1``,
    ``h2`` above the road), the tyre forces at road level shared by static axle load (as
    ``tyres.braking_split: null`` in braking; a towed trailer in traction, whose axles roll,
    would load the fifth wheel with the whole trailer's inertia instead: not modelled), the
    wheels' longitudinal inertia at road level, the drag shared by mass at each part's centre
    of mass, and the fifth wheel, ``h5`` above the road, transmitting the longitudinal force
    ``F P / W`` (``F = m ax + Fd``, ``W`` the weight). The pitch equations gain
    ``G (theta - (ax + Fd / m) / g)`` with ``G = m1 h1 g + h5 P`` (tractor) and
    ``m2 h2 g - h5 P`` (trailer): the weight's and the kingpin load's moments as the bodies pitch,
    and those of the horizontal forces.

    Parameters
    ----------
    tractor_mass, trailer_mass : float
        ``m1``, ``m2`` of the bodies (without wheels) [kg].
    tractor_pitch_inertia, trailer_pitch_inertia : float
        ``I1``, ``I2`` about each body's centre of mass [kg m^2].
    tractor_axle_distances : sequence of float
        The tractor's two axles behind its centre of mass, front first (negative ahead), e.g.
        ``[-0.5, 2.5]`` [m].
    trailer_axle_distances : sequence of float
        The trailer's axles (1 or more) behind its centre of mass, front first, e.g.
        ``[1.8, 2.9, 4.0]`` [m].
    fifth_wheel_tractor_distance : float
        ``b1``: the fifth wheel behind the tractor's centre of mass [m].
    fifth_wheel_trailer_distance : float
        ``a2``: the fifth wheel (kingpin) ahead of the trailer's centre of mass [m].
    suspension_stiffness, tyre_stiffness : float or sequence of float
        ``k_s``, ``k_t`` of each axle, the tractor's first (a number for all) [N/m].
    wheel_mass : float or sequence of float
        ``m_w`` of each axle [kg].
    suspension_damping, tyre_damping : float or sequence of float
        ``c_s``, ``c_t`` of each axle [N s/m]; default 0.
    tractor_cg_height, trailer_cg_height, fifth_wheel_height : float
        ``h1``, ``h2``, ``h5`` above the road [m]; default 0.
    pitch_coupling : bool
        Add the varied-speed pitch terms above.
    driven_axles : sequence of int
        The axles (from the front, 0-based) that supply traction; default the tractor's rear axle.

    Raises
    ------
    vbi.case.CaseError
        For a tractor without exactly 2 axles, a trailer without axles, axles out of order, a
        per-axle list of the wrong length or a driven axle that does not exist.
    """
    from vbi.case import CaseError

    tractor = np.atleast_1d(np.asarray(tractor_axle_distances, dtype=float))
    trailer = np.atleast_1d(np.asarray(trailer_axle_distances, dtype=float))
    if tractor.size != 2:
        raise CaseError(f"vehicle.tractor_axle_distances: got {tractor.size} axle(s), expected 2")
    _check_axle_order(tractor, "tractor_axle_distances", 2)
    _check_axle_order(trailer, "trailer_axle_distances", 1)
    b1, a2 = fifth_wheel_tractor_distance, fifth_wheel_trailer_distance
    along = np.concatenate([tractor, b1 + a2 + trailer])  # behind the tractor's centre of mass
    if along[2] <= along[1]:
        raise CaseError(
            f"vehicle.trailer_axle_distances: got {trailer.tolist()}: the trailer's first axle is "
            f"{along[2]:g} m behind the tractor's centre of mass, expected behind its rear axle "
            f"({along[1]:g} m)"
        )
    n = along.size
    return _planar(
        "tractor_semitrailer",
        [
            (tractor_mass, tractor_pitch_inertia, tractor_cg_height),
            (trailer_mass, trailer_pitch_inertia, trailer_cg_height),
        ],
        np.repeat([0, 1], [tractor.size, trailer.size]),
        np.concatenate([tractor, trailer]),
        along[0] - along,
        _axle_values(n, suspension_stiffness, suspension_damping, wheel_mass, tyre_stiffness, tyre_damping),
        _driven(driven_axles, n),
        pitch_coupling,
        hinge=(b1, a2, fifth_wheel_height),
    )


MODELS = {
    "moving_force": moving_force,
    "sprung_mass": sprung_mass,
    "quarter_car": quarter_car,
    "rigid_beam": rigid_beam,
    "full_car": full_car,
    "half_car": half_car,
    "truck": truck,
    "tractor_semitrailer": tractor_semitrailer,
}


def vehicle_from_case(section: dict) -> VehicleModel:
    """Build the vehicle of a validated ``vehicle`` case section."""
    params = {key: value for key, value in section.items() if key not in ("model", "preset")}
    return MODELS[section["model"]](**params)
