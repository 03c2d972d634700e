"""The finite-element bridge: a straight deck of plane-frame elements (paper eq. 9).

The deck is one or several spans following one another from ``x = 0``, each with its own
``E``, ``I``, ``m`` and ``A``, on a support at every span end: ``pinned`` (``u = w = 0``),
``roller`` (``w = 0``), ``fixed`` (``u = w = theta = 0``) or a bearing (springs to ground
``k_v, k_h, k_r`` [N/m, N/m, N m/rad]). Damage zones lose a fraction of ``E I`` over
``[start, end]``. The mesh has ``elements`` equal elements a span, plus a node at every
damage-zone boundary and requested output section.

Each node carries three DOFs: axial displacement ``u`` (+ direction of travel), vertical
displacement ``w`` (+ up) and rotation ``theta = dw/dx``. Elements are Euler-Bernoulli in
bending and linear in tension/compression, with consistent mass matrices. For a straight
beam loaded on its axis the axial and bending fields are uncoupled, so the model keeps them
as two banded systems (bending: ``w, theta`` interleaved per node; axial: ``u`` per node),
which is the same frame assembled and partitioned. Rayleigh damping ``C = alpha M + beta K``
(``K`` with the bearing springs) is fitted to the first two vertical bending modes of the
deck as built.

This module also owns what is recovered from the deck's histories: section forces from
element equilibrium and support reactions from the restrained rows of the unconstrained
equations (docs/conventions.md). Sign conventions: bending moment sagging
positive (tension at the bottom fibre); shear force ``V = dM/dx``, positive when the part
left of the section pushes the part right of it up; reactions are the support's force on
the deck, vertical + up, horizontal + along ``x``.

All quantities are SI: m, kg, N, s, Pa.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.linalg
from numba import njit

from vbi.io import ModeKind

#: Rigid restraints of each support kind: (u, w, theta) held.
SUPPORT_KINDS: dict[str, tuple[bool, bool, bool]] = {
    "pinned": (True, True, False),
    "roller": (False, True, False),
    "fixed": (True, True, True),
}

#: Spring keys of a bearing, in (u, w, theta) order of the DOFs they act on.
BEARING_KEYS = ("horizontal_stiffness", "vertical_stiffness", "rotational_stiffness")

#: Per-span deck properties (a value or one per span).
PER_SPAN = ("elastic_modulus", "second_moment_of_area", "mass_per_length", "area")


class BridgeError(ValueError):
    """A deck that cannot be built; the message starts with the case key at fault."""


def bending_element_stiffness(
    elastic_modulus: float, second_moment_of_area: float, length: float
) -> np.ndarray:
    """Euler-Bernoulli stiffness of one element, DOFs ``[w1, theta1, w2, theta2]`` [N/m]."""
    ell = length
    return (elastic_modulus * second_moment_of_area / ell**3) * np.array(
        [
            [12.0, 6 * ell, -12.0, 6 * ell],
            [6 * ell, 4 * ell**2, -6 * ell, 2 * ell**2],
            [-12.0, -6 * ell, 12.0, -6 * ell],
            [6 * ell, 2 * ell**2, -6 * ell, 4 * ell**2],
        ]
    )


def bending_element_mass(mass_per_length: float, length: float) -> np.ndarray:
    """Consistent translational mass of one bending element, DOFs ``[w1, theta1, w2, theta2]`` [kg]."""
    ell = length
    return (mass_per_length * ell / 420.0) * np.array(
        [
            [156.0, 22 * ell, 54.0, -13 * ell],
            [22 * ell, 4 * ell**2, 13 * ell, -3 * ell**2],
            [54.0, 13 * ell, 156.0, -22 * ell],
            [-13 * ell, -3 * ell**2, -22 * ell, 4 * ell**2],
        ]
    )


def axial_element_stiffness(elastic_modulus: float, area: float, length: float) -> np.ndarray:
    """Bar stiffness of one element, DOFs ``[u1, u2]`` [N/m]."""
    return (elastic_modulus * area / length) * np.array([[1.0, -1.0], [-1.0, 1.0]])


def axial_element_mass(mass_per_length: float, length: float) -> np.ndarray:
    """Consistent mass of one bar element, DOFs ``[u1, u2]`` [kg]."""
    return (mass_per_length * length / 6.0) * np.array([[2.0, 1.0], [1.0, 2.0]])


@njit(cache=True)
def _field_weights(x, nodes, lengths, bending_to_free, axial_to_free):
    """:meth:`Bridge.field_weights` of positions ``x`` (n_rows, n_columns): for each field its
    global DOFs, weights and slopes (n, 4) and the on-deck mask (n,), then its free DOFs (-1:
    held, unused or off the deck), weights and slopes, the bending field's first.

    A position on a node belongs to the element right of it (the last node to the last
    element); the weights are the Hermite (bending) and linear (axial: the last two 0) element's.
    Each position's element is found by a walk from the one before it in its column (a
    contact's positions move little a step), which gives what a search of ``nodes`` would.
    """
    rows, columns = x.shape
    n, last = rows * columns, nodes.size - 2
    on_deck = np.zeros(n, dtype=np.bool_)
    index = np.zeros((2, n, 4), dtype=np.int64)
    values, slopes = np.zeros((2, n, 4)), np.zeros((2, n, 4))
    free_index = np.full((2, n, 4), -1, dtype=np.int64)
    free_values, free_slopes = np.zeros((2, n, 4)), np.zeros((2, n, 4))
    element = 0
    for column in range(columns):
        for row in range(rows):
            p, position = row * columns + column, x[row, column]
            while element < last and nodes[element + 1] <= position:
                element += 1
            while element > 0 and nodes[element] > position:
                element -= 1
            on_deck[p] = position >= 0.0 and position <= nodes[-1]
            at = element if on_deck[p] else 0
            for j in range(4):
                index[0, p, j] = 2 * at + j
            index[1, p, 0] = at
            index[1, p, 1] = index[1, p, 2] = index[1, p, 3] = at + 1
            if not on_deck[p]:
                continue
            length = lengths[at]
            xi = (position - nodes[at]) / length
            xi2, xi3 = xi * xi, xi * xi * xi
            values[0, p, 0] = 1 - 3 * xi2 + 2 * xi3
            values[0, p, 1] = length * (xi - 2 * xi2 + xi3)
            values[0, p, 2] = 3 * xi2 - 2 * xi3
            values[0, p, 3] = length * (xi3 - xi2)
            slopes[0, p, 0] = (6 * xi2 - 6 * xi) / length
            slopes[0, p, 1] = 1 - 4 * xi + 3 * xi2
            slopes[0, p, 2] = (6 * xi - 6 * xi2) / length
            slopes[0, p, 3] = 3 * xi2 - 2 * xi
            values[1, p, 0], values[1, p, 1] = 1 - xi, xi
            for f in range(2):
                to_free = bending_to_free if f == 0 else axial_to_free
                for j in range(4 if f == 0 else 2):  # the axial field's last two weights are 0
                    dof = to_free[index[f, p, j]]
                    if dof >= 0:
                        free_index[f, p, j] = dof
                        free_values[f, p, j] = values[f, p, j]
                        free_slopes[f, p, j] = slopes[f, p, j]
    return index, values, slopes, on_deck, free_index, free_values, free_slopes


def hermite_shape_functions(xi: np.ndarray, length) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite shape functions and their x-derivatives at local coordinates ``xi``.

    Parameters
    ----------
    xi : array_like
        Local coordinate ``(x - x_start) / length`` in [0, 1] [1].
    length : float or array_like
        Element length, scalar or of the shape of ``xi`` [m].

    Returns
    -------
    values, slopes : ndarray, shape (..., 4)
        ``w(x) = values @ [w1, theta1, w2, theta2]`` and ``dw/dx = slopes @ ...``.
    """
    xi = np.asarray(xi, dtype=float)
    xi2, xi3 = xi * xi, xi * xi * xi
    values = np.stack(
        [
            1 - 3 * xi2 + 2 * xi3,
            length * (xi - 2 * xi2 + xi3),
            3 * xi2 - 2 * xi3,
            length * (xi3 - xi2),
        ],
        axis=-1,
    )
    slopes = np.stack(
        [
            (6 * xi2 - 6 * xi) / length,
            1 - 4 * xi + 3 * xi2,
            (6 * xi - 6 * xi2) / length,
            3 * xi2 - 2 * xi,
        ],
        axis=-1,
    )
    return values, slopes


def rayleigh_coefficients(omega1: float, omega2: float, ratio: float) -> tuple[float, float]:
    """Rayleigh ``alpha, beta`` giving damping ``ratio`` at circular frequencies ``omega1, omega2``.

    ``zeta(omega) = alpha / (2 omega) + beta omega / 2``; equal at both frequencies.
    Returns ``alpha`` [1/s] and ``beta`` [s].
    """
    alpha = 2.0 * ratio * omega1 * omega2 / (omega1 + omega2)
    beta = 2.0 * ratio / (omega1 + omega2)
    return alpha, beta


def lower_band(matrix: np.ndarray, bandwidth: int) -> np.ndarray:
    """Lower band storage ``band[k, i] = matrix[i, i - k]`` for ``k = 0..bandwidth``."""
    n = matrix.shape[0]
    band = np.zeros((bandwidth + 1, n))
    for k in range(bandwidth + 1):
        band[k, k:] = np.diagonal(matrix, -k)
    return band


@dataclass(frozen=True)
class Support:
    """A support at a span end.

    Attributes
    ----------
    kind : {"pinned", "roller", "fixed", "bearing"}
    horizontal_stiffness, vertical_stiffness, rotational_stiffness : float
        A bearing's springs to ground [N/m, N/m, N m/rad]; zero for the rigid kinds.
    """

    kind: str
    horizontal_stiffness: float = 0.0
    vertical_stiffness: float = 0.0
    rotational_stiffness: float = 0.0

    @property
    def rigid(self) -> tuple[bool, bool, bool]:
        """Whether ``u, w, theta`` are held rigidly."""
        return SUPPORT_KINDS.get(self.kind, (False, False, False))

    @property
    def springs(self) -> tuple[float, float, float]:
        """Spring stiffness on ``u, w, theta``."""
        return self.horizontal_stiffness, self.vertical_stiffness, self.rotational_stiffness

    def holds(self, direction: int) -> bool:
        """Whether the support acts on DOF ``direction`` (0: u, 1: w, 2: theta)."""
        return self.rigid[direction] or self.springs[direction] > 0.0


def support_from_spec(spec: str | dict) -> Support:
    """A :class:`Support` from a case entry: a kind name or a bearing's stiffness mapping."""
    if isinstance(spec, str):
        return Support(spec)
    return Support("bearing", **{key: float(spec.get(key, 0.0)) for key in BEARING_KEYS})


@dataclass(frozen=True)
class DamageZone:
    """A zone ``[start, end]`` [m] whose ``E I`` is reduced by ``stiffness_loss`` [1]."""

    start: float
    end: float
    stiffness_loss: float


@dataclass(frozen=True)
class Section:
    """An output section: a mesh node, read from the element on one side of it.

    ``element`` is the element whose end forces give the section forces, ``end`` 0 if the
    section is that element's left node (the forces just right of ``x``), 1 if its right node.
    """

    x: float
    label: str
    node: int
    element: int
    end: int


@dataclass(frozen=True)
class Subsystem:
    """One banded, constrained part of the bridge (bending or axial).

    Attributes
    ----------
    mass, damping, stiffness : ndarray
        Dense free-DOF matrices, bearing springs included [kg, N s/m, N/m].
    bandwidth : int
        Half bandwidth of the matrices.
    free : ndarray of int
        Global (unconstrained) DOF index of each free DOF.
    n_global : int
        Number of unconstrained DOFs.
    full_mass, full_damping, full_stiffness : ndarray
        Unconstrained matrices of the deck's elements alone (no bearing springs): the rows
        of a supported DOF give the support's force on the deck.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    bandwidth: int
    free: np.ndarray
    n_global: int
    full_mass: np.ndarray = field(repr=False)
    full_damping: np.ndarray = field(repr=False)
    full_stiffness: np.ndarray = field(repr=False)

    def band(self, matrix: np.ndarray) -> np.ndarray:
        """Lower band storage of a free-DOF matrix of this subsystem."""
        return lower_band(matrix, self.bandwidth)

    def global_to_free(self) -> np.ndarray:
        """Map global DOF index -> free index, ``-1`` for constrained DOFs."""
        mapping = -np.ones(self.n_global, dtype=np.int64)
        mapping[self.free] = np.arange(self.free.size)
        return mapping

    @cached_property
    def to_free(self) -> np.ndarray:
        """:meth:`global_to_free`, computed once (read-only)."""
        mapping = self.global_to_free()
        mapping.flags.writeable = False
        return mapping


@dataclass(frozen=True)
class Mode:
    """A natural mode of the bridge.

    Parameters
    ----------
    frequency : float
        Natural frequency [Hz].
    kind : ModeKind
        Vertical bending (the ``w, theta`` field) or axial (the ``u`` field).
    shape : numpy.ndarray
        Mass-normalised global DOF vector of its field.
    """

    frequency: float
    kind: ModeKind
    shape: np.ndarray = field(repr=False)


def _per_span(value, n_spans: int, name: str) -> np.ndarray:
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if values.size == 1:
        return np.full(n_spans, values[0])
    if values.size != n_spans:
        raise BridgeError(
            f"bridge.{name}: got {values.size} values, expected one value or one per span ({n_spans})"
        )
    return values


@dataclass(frozen=True, kw_only=True)
class Bridge:
    """A straight deck of plane-frame elements over one or several spans (module docstring).

    Parameters
    ----------
    span : float, optional
        Length of a single span [m] (the one-span shorthand of ``spans``).
    spans : tuple of float, optional
        Span lengths from ``x = 0`` [m]; exactly one of ``span`` and ``spans``.
    elastic_modulus : float or tuple
        Young's modulus E, one value or one per span [Pa].
    second_moment_of_area : float or tuple
        Second moment of area I about the horizontal axis [m^4].
    mass_per_length : float or tuple
        Mass per unit length m [kg/m].
    area : float or tuple
        Cross-section area A, for the axial stiffness [m^2].
    damping_ratio : float
        Rayleigh damping ratio of the first two vertical bending modes [1].
    elements : int
        Equal elements per span (before the nodes of damage zones and sections).
    supports : tuple of str or Support
        One per span end from ``x = 0``; default pinned, then rollers (the paper's deck).
    damage : tuple of DamageZone
        Zones of lost bending stiffness; they may not overlap.
    sections : tuple of float
        Output positions [m] beyond every midspan and interior support.
    """

    span: float | None = None
    spans: tuple[float, ...] | None = None
    elastic_modulus: float | tuple[float, ...]
    second_moment_of_area: float | tuple[float, ...]
    mass_per_length: float | tuple[float, ...]
    area: float | tuple[float, ...]
    damping_ratio: float = 0.0
    elements: int = 50
    supports: tuple = ()
    damage: tuple[DamageZone, ...] = ()
    sections: tuple[float, ...] = ()

    def __post_init__(self):
        if (self.span is None) == (self.spans is None):
            raise BridgeError("bridge: give exactly one of span (one span) and spans (a list)")
        lengths = self.span_lengths
        for name in PER_SPAN:
            _per_span(getattr(self, name), lengths.size, name)
        self._check_supports()
        self._check_damage()
        for x in self.sections:
            if not 0.0 <= x <= self.length:
                raise BridgeError(
                    f"bridge.sections: got {x!r}, expected a position on the deck [0, {self.length:g}] m"
                )

    def _check_supports(self) -> None:
        supports = self.support_list
        expected = self.span_lengths.size + 1
        if len(supports) != expected:
            raise BridgeError(
                f"bridge.supports: got {len(supports)} supports, expected {expected} (one per span end)"
            )
        for support in supports:
            if support.kind not in (*SUPPORT_KINDS, "bearing"):
                raise BridgeError(
                    f"bridge.supports: got {support.kind!r}, expected pinned, roller, fixed or a bearing"
                )
        if not any(s.holds(0) for s in supports):
            raise BridgeError(
                "bridge.supports: no support holds the deck horizontally "
                "(expected a pinned or fixed support, or a bearing with horizontal_stiffness > 0)"
            )
        vertical = sum(s.holds(1) for s in supports)
        rotational = sum(s.holds(2) for s in supports)
        if vertical < 1 or vertical + rotational < 2:  # w = a + b x must be prevented
            raise BridgeError(
                "bridge.supports: the deck is a mechanism vertically (expected two vertical "
                "restraints, or one with a rotational restraint: fixed, or bearings with stiffness)"
            )

    def _check_damage(self) -> None:
        zones = sorted(self.damage, key=lambda zone: zone.start)
        for zone in zones:
            if not 0.0 <= zone.start < zone.end <= self.length:
                raise BridgeError(
                    f"bridge.damage: zone [{zone.start:g}, {zone.end:g}] m, expected "
                    f"0 <= start < end <= {self.length:g} m (on the deck)"
                )
            if not 0.0 <= zone.stiffness_loss < 1.0:
                raise BridgeError(
                    f"bridge.damage: stiffness_loss {zone.stiffness_loss!r}, expected 0 <= loss < 1"
                )
        for first, second in zip(zones, zones[1:], strict=False):
            if second.start < first.end:
                raise BridgeError(
                    f"bridge.damage: zones [{first.start:g}, {first.end:g}] and "
                    f"[{second.start:g}, {second.end:g}] m overlap"
                )

    @cached_property
    def span_lengths(self) -> np.ndarray:
        """Span lengths [m]."""
        return np.atleast_1d(np.asarray(self.spans if self.spans is not None else self.span, dtype=float))

    @cached_property
    def length(self) -> float:
        """Deck length, the sum of the spans [m]."""
        return float(self.span_lengths.sum())

    @cached_property
    def support_x(self) -> np.ndarray:
        """Support positions [m]."""
        return np.concatenate([[0.0], np.cumsum(self.span_lengths)])

    @cached_property
    def support_list(self) -> tuple[Support, ...]:
        """The supports as :class:`Support`, defaults filled."""
        if not self.supports:
            return (Support("pinned"),) + (Support("roller"),) * self.span_lengths.size
        return tuple(s if isinstance(s, Support) else support_from_spec(s) for s in self.supports)

    @cached_property
    def nodes(self) -> np.ndarray:
        """Node positions [m]: equal elements a span, plus damage-zone ends and sections.

        A zone without loss adds no nodes, so it is the healthy deck exactly."""
        points = [
            np.linspace(start, start + span, self.elements + 1)
            for start, span in zip(self.support_x[:-1], self.span_lengths, strict=True)
        ]
        damaged = [zone for zone in self.damage if zone.stiffness_loss > 0.0]  # a zero loss is healthy
        extra = [zone.start for zone in damaged] + [zone.end for zone in damaged]
        extra += [s.x for s in self.output_positions]
        nodes = np.unique(np.concatenate(points + [np.asarray(extra, dtype=float)]))
        keep = np.concatenate([[True], np.diff(nodes) > 1e-9 * self.length])
        return nodes[keep]

    @cached_property
    def element_lengths(self) -> np.ndarray:
        """Length of each element [m]."""
        return np.diff(self.nodes)

    def node_at(self, x: float) -> int:
        """Index of the node at position ``x`` [m] (the nearest)."""
        return int(np.argmin(np.abs(self.nodes - x)))

    @cached_property
    def element_properties(self) -> dict[str, np.ndarray]:
        """Per element: ``bending_stiffness`` E I (damage applied) [N m^2], ``axial_stiffness``
        E A [N] and ``mass_per_length`` [kg/m]."""
        middle = 0.5 * (self.nodes[1:] + self.nodes[:-1])
        n_spans = self.span_lengths.size
        span_of = np.clip(np.searchsorted(self.support_x, middle, side="right") - 1, 0, n_spans - 1)
        props = {name: _per_span(getattr(self, name), n_spans, name)[span_of] for name in PER_SPAN}
        factor = np.ones_like(middle)
        for zone in self.damage:
            factor[(middle > zone.start) & (middle < zone.end)] *= 1.0 - zone.stiffness_loss
        return {
            "bending_stiffness": props["elastic_modulus"] * props["second_moment_of_area"] * factor,
            "axial_stiffness": props["elastic_modulus"] * props["area"],
            "mass_per_length": props["mass_per_length"],
        }

    def element_matrices(self, element: int, field_name: str = "bending") -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and mass of one element of the ``bending`` or ``axial`` field."""
        props, ell = self.element_properties, self.element_lengths[element]
        if field_name == "bending":
            return (
                bending_element_stiffness(props["bending_stiffness"][element], 1.0, ell),
                bending_element_mass(props["mass_per_length"][element], ell),
            )
        return (
            axial_element_stiffness(props["axial_stiffness"][element], 1.0, ell),
            axial_element_mass(props["mass_per_length"][element], ell),
        )

    def _assemble(self, field_name: str, dofs_per_node: int):
        n_global = dofs_per_node * self.nodes.size
        stiffness = np.zeros((n_global, n_global))
        mass = np.zeros((n_global, n_global))
        for e in range(self.element_lengths.size):
            element_k, element_m = self.element_matrices(e, field_name)
            idx = slice(dofs_per_node * e, dofs_per_node * e + element_k.shape[0])
            stiffness[idx, idx] += element_k
            mass[idx, idx] += element_m
        return stiffness, mass

    @cached_property
    def _undamped(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Per field: element-only K and M, K with bearing springs, free DOFs."""
        out = {}
        for name, dofs_per_node, directions in (("bending", 2, (1, 2)), ("axial", 1, (0,))):
            k_elements, mass = self._assemble(name, dofs_per_node)
            k_total = k_elements.copy()
            held = []
            for x, support in zip(self.support_x, self.support_list, strict=True):
                node = self.node_at(x)
                for offset, direction in enumerate(directions):
                    dof = dofs_per_node * node + offset
                    k_total[dof, dof] += support.springs[direction]
                    if support.rigid[direction]:
                        held.append(dof)
            free = np.setdiff1d(np.arange(k_total.shape[0]), held)
            out[name] = (k_elements, mass, k_total, free)
        return out

    @cached_property
    def rayleigh(self) -> tuple[float, float]:
        """Rayleigh coefficients ``(alpha [1/s], beta [s])`` fitted to bending modes 1 and 2."""
        if self.damping_ratio == 0.0:
            return 0.0, 0.0
        omega = 2 * np.pi * self._frequencies("bending", 2)[0]
        return rayleigh_coefficients(omega[0], omega[1], self.damping_ratio)

    def _subsystem(self, name: str, bandwidth: int) -> Subsystem:
        k_elements, mass, k_total, free = self._undamped[name]
        alpha, beta = self.rayleigh
        ix = np.ix_(free, free)
        return Subsystem(
            mass=mass[ix],
            damping=(alpha * mass + beta * k_total)[ix],
            stiffness=k_total[ix],
            bandwidth=bandwidth,
            free=free,
            n_global=k_total.shape[0],
            full_mass=mass,
            full_damping=alpha * mass + beta * k_elements,
            full_stiffness=k_elements,
        )

    @cached_property
    def bending(self) -> Subsystem:
        """Vertical bending subsystem (DOFs ``w, theta`` per node, held ones removed)."""
        return self._subsystem("bending", 3)

    @cached_property
    def axial(self) -> Subsystem:
        """Axial subsystem (DOF ``u`` per node, held ones removed)."""
        return self._subsystem("axial", 1)

    def _frequencies(self, name: str, count: int) -> tuple[np.ndarray, np.ndarray]:
        _, mass, k_total, free = self._undamped[name]
        ix = np.ix_(free, free)
        count = min(count, free.size)
        eigenvalues, vectors = scipy.linalg.eigh(k_total[ix], mass[ix], subset_by_index=(0, count - 1))
        return np.sqrt(np.maximum(eigenvalues, 0.0)) / (2 * np.pi), vectors

    def modes(self, count: int = 6) -> list[Mode]:
        """The lowest ``count`` natural modes, bending and axial, sorted by frequency.

        Each mode's ``shape`` is the global DOF vector of its subsystem (bending: ``w, theta``
        per node; axial: ``u`` per node), mass-normalised.
        """
        modes = []
        for name, kind in (("bending", ModeKind.BENDING), ("axial", ModeKind.AXIAL)):
            frequencies, vectors = self._frequencies(name, count)
            sub = self._undamped[name]
            for f, vector in zip(frequencies, vectors.T, strict=True):
                shape = np.zeros(sub[0].shape[0])
                shape[sub[3]] = vector
                modes.append(Mode(float(f), kind, shape))
        modes.sort(key=lambda mode: mode.frequency)
        return modes[:count]

    def bending_frequencies(self, count: int = 3) -> np.ndarray:
        """The lowest ``count`` vertical bending frequencies [Hz]."""
        return self._frequencies("bending", count)[0]

    def locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element index, local coordinate and on-deck mask of positions ``x`` [m].

        A position on a node belongs to the element right of it (the last node to the last
        element). Positions outside ``[0, length]`` get element ``-1`` and ``xi = 0``.
        """
        x = np.asarray(x, dtype=float)
        nodes = self.nodes
        on_deck = (x >= 0.0) & (x <= nodes[-1])
        element = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
        xi = np.where(on_deck, (x - nodes[element]) / self.element_lengths[element], 0.0)
        return np.where(on_deck, element, -1), xi, on_deck

    def field_weights(self, x: np.ndarray) -> tuple[dict, dict]:
        """Each deck field's DOFs and shape-function weights at positions ``x`` (any shape ``S``),
        both fields in one pass.

        Returns ``(global, free)``, dicts by field (``bending``, ``axial``):
        ``global[field]`` is :meth:`shape_weights`' ``(global_index, values, slopes, on_deck)``
        and ``free[field]`` :meth:`interpolation`'s ``(index, values, slopes)``.
        """
        x = np.asarray(x, dtype=float)
        columns = x.shape[-1] if x.ndim and x.shape[-1] else 1  # positions without a last axis: one column
        flat = _field_weights(
            np.ascontiguousarray(x).reshape(-1, columns), self.nodes, self.element_lengths,
            self.bending.to_free, self.axial.to_free,
        )  # fmt: skip
        index, values, slopes, on_deck, free_index, free_values, free_slopes = flat
        shape = x.shape + (4,)
        out: tuple[dict, dict] = ({}, {})
        for f, name in enumerate(("bending", "axial")):
            out[0][name] = (*(a[f].reshape(shape) for a in (index, values, slopes)), on_deck.reshape(x.shape))
            out[1][name] = tuple(a[f].reshape(shape) for a in (free_index, free_values, free_slopes))
        return out

    def shape_weights(self, x: np.ndarray, field_name: str = "bending"):
        """Global DOF indices and shape-function weights of the deck field at positions ``x``.

        Returns ``(global_index, values, slopes, on_deck)``; ``global_index``, ``values``
        and ``slopes`` have shape ``x.shape + (4,)`` (axial: the last two weights are 0).
        """
        return self.field_weights(x)[0][field_name]

    def interpolation(self, x: np.ndarray, field_name: str = "bending"):
        """Free-DOF indices and weights that interpolate the deck field at positions ``x``.

        Parameters
        ----------
        x : array_like
            Positions along the deck [m], any shape ``S``.
        field_name : {"bending", "axial"}
            ``bending`` gives Hermite weights for ``w`` and ``dw/dx``; ``axial`` linear weights
            for ``u`` (the slope weights are then zero).

        Returns
        -------
        index : ndarray of int, shape S + (4,)
            Free DOF indices, ``-1`` where a DOF is constrained or the point is off the deck.
        values, slopes : ndarray, shape S + (4,)
            Weights of the field and of its x-derivative (zero off the deck).
        """
        return self.field_weights(x)[1][field_name]

    @property
    def output_positions(self) -> tuple[Section, ...]:
        """Positions and labels of the output sections (nodes and elements left unset)."""
        starts, lengths = self.support_x[:-1], self.span_lengths
        labelled = [
            (s + 0.5 * ell, f"span{i + 1}_mid")
            for i, (s, ell) in enumerate(zip(starts, lengths, strict=True))
        ]
        labelled += [(x, f"support{j + 1}") for j, x in enumerate(self.support_x[1:-1], start=1)]
        labelled.sort()
        known = [x for x, _ in labelled]
        for x in self.sections:
            if not any(abs(x - k) <= 1e-9 * self.length for k in known):
                labelled.append((float(x), f"x={x:g}"))
                known.append(x)
        return tuple(Section(float(x), label, -1, -1, 0) for x, label in labelled)

    @cached_property
    def output_sections(self) -> tuple[Section, ...]:
        """The output sections: every midspan and interior support in order along the deck
        (span 1's midspan first), then ``sections``."""
        last = self.element_lengths.size - 1
        out = []
        for position in self.output_positions:
            node = self.node_at(position.x)
            element, end = (node, 0) if node <= last else (last, 1)
            out.append(Section(position.x, position.label, node, element, end))
        return tuple(out)

    @cached_property
    def recovery(self) -> RecoveryPlan:
        """What section forces and reactions read (:func:`recovery_plan`)."""
        return recovery_plan(self)

    def static_midspan_deflection(self, load: float) -> float:
        """``P L^3 / 48 EI`` of a uniform simple span under a midspan point load [m], down positive."""
        if self.span_lengths.size != 1:
            raise ValueError("the closed form holds for one span only")
        ei = (
            _per_span(self.elastic_modulus, 1, "elastic_modulus")[0]
            * _per_span(self.second_moment_of_area, 1, "second_moment_of_area")[0]
        )
        return load * self.length**3 / (48.0 * ei)


@dataclass(frozen=True)
class DeckLoads:
    """Contact loads on the deck and where they act: what section forces and reactions subtract.

    ``vertical`` (nt, nc) presses the deck down [N], ``axial`` (nt, nc) pushes it along
    ``x`` [N]; ``bending_index``/``bending_values`` and ``axial_index``/``axial_values``
    (nt, nc, 4) are the global DOFs and shape-function weights of each contact (zero off
    the deck), from :meth:`Bridge.shape_weights`.
    """

    vertical: np.ndarray
    axial: np.ndarray
    bending_index: np.ndarray
    bending_values: np.ndarray
    axial_index: np.ndarray
    axial_values: np.ndarray


@dataclass(frozen=True)
class Reader:
    """Linear read-outs of free-DOF histories: read-out ``i``, row ``q`` at step ``t`` is
    ``sum_{k, j} coefficients[k, i, q, j] history[k, t, columns[i, j]]`` (:func:`_read_out`).

    ``columns`` (n, width) are free-DOF indices; ``held`` marks the entries of held DOFs
    (read as zero); ``coefficients`` (3, n, rows, width) weigh the displacement, velocity
    and acceleration.
    """

    columns: np.ndarray
    held: np.ndarray
    coefficients: np.ndarray

    @classmethod
    def of(cls, sub: Subsystem, dofs: np.ndarray, coefficients: np.ndarray) -> Reader:
        """A reader of global ``dofs`` (n, width) of the subsystem ``sub``."""
        free = sub.to_free[dofs]
        return cls(np.maximum(free, 0), free < 0, np.ascontiguousarray(coefficients))


def compact_index(dofs: np.ndarray, columns: np.ndarray, held: np.ndarray | None = None) -> np.ndarray:
    """Where the free DOFs ``columns`` are in ``dofs`` (increasing): the columns of a history kept
    for ``dofs`` only. Entries marked ``held`` are not read (given 0); any other DOF missing
    from ``dofs`` is an error, not a silent zero.

    A run reads the same few (deck, kept DOFs) pairs many times, so the answers are kept
    (:data:`_COMPACT`, by value): the array returned is shared, and must not be written to.
    """
    held = np.zeros(columns.shape, bool) if held is None else held
    key = (dofs.dtype.str, dofs.tobytes(), columns.dtype.str, columns.shape, columns.tobytes())
    key += (held.tobytes(),)
    index = _COMPACT.get(key)
    if index is None:
        index = _compact_index(dofs, columns, held)
        if len(_COMPACT) >= 256:
            _COMPACT.clear()
        _COMPACT[key] = index
    return index


#: :func:`compact_index`'s answers by the bytes of its arguments (at most 256).
_COMPACT: dict[tuple, np.ndarray] = {}


def _compact_index(dofs: np.ndarray, columns: np.ndarray, held: np.ndarray) -> np.ndarray:
    if dofs.size == 0:
        dofs = np.array([-1])  # nothing kept: every read DOF is missing unless held
    position = np.searchsorted(dofs, columns)
    found = (position < dofs.size) & (dofs[np.minimum(position, dofs.size - 1)] == columns)
    if not np.all(found | held):
        raise ValueError(
            f"free DOFs {np.unique(columns[~(found | held)]).tolist()} are not in the kept history"
        )
    return np.where(found, position, 0)


@dataclass(frozen=True)
class RecoveryPlan:
    """What section forces and reactions read, fixed by the deck: built once per bridge.

    ``sections`` reads the four DOFs of each section's element with coefficient sets
    ``K_e, C_e, M_e`` (row ``i`` of each: end force ``i``) and ``section_w`` is the free
    index of each section's ``w`` (-1 if held); ``supports`` holds, per field, a reader of
    the row of each support's DOF in the deck's unconstrained ``K, C, M``, the support nodes
    and whether each support acts in that field's direction (one that does not reads nothing:
    its entries are held, so that a history need not keep its DOFs).
    """

    sections: Reader
    section_w: np.ndarray
    elements: np.ndarray
    ends: np.ndarray
    supports: dict[str, tuple[Reader, np.ndarray, np.ndarray]]


def recovery_plan(bridge: Bridge) -> RecoveryPlan:
    """The :class:`RecoveryPlan` of ``bridge`` (cached on it as :attr:`Bridge.recovery`)."""
    alpha, beta = bridge.rayleigh
    sections = bridge.output_sections
    elements = np.array([section.element for section in sections])
    ends = np.array([section.end for section in sections])
    matrices = []
    for element in elements:
        stiffness, mass = bridge.element_matrices(int(element))
        matrices.append((stiffness, alpha * mass + beta * stiffness, mass))
    coefficients = np.array(matrices).transpose(1, 0, 2, 3)  # (3, n, 4 end forces, 4 DOFs)
    dofs = 2 * elements[:, None] + np.arange(4)
    section_w = bridge.bending.to_free[2 * (elements + ends)]
    supports = {}
    nodes = np.array([bridge.node_at(x) for x in bridge.support_x])
    for field_name, sub, per_node, direction in (
        ("bending", bridge.bending, 2, 1),
        ("axial", bridge.axial, 1, 0),
    ):
        rows = per_node * nodes
        columns = np.clip(rows[:, None] + np.arange(-per_node, 2 * per_node), 0, sub.n_global - 1)
        unique = np.diff(columns, axis=1, prepend=-1) > 0  # the clipped repeats at the deck's ends read 0
        matrices = (sub.full_stiffness, sub.full_damping, sub.full_mass)
        coefficient_sets = np.array([np.where(unique, m[rows[:, None], columns], 0.0) for m in matrices])
        active = np.array([support.holds(direction) for support in bridge.support_list])
        reader = Reader.of(sub, columns, coefficient_sets[:, :, None, :])
        # a support that does not act in this direction has no reaction in it: nothing to read
        reader = replace(reader, held=reader.held | ~active[:, None])
        supports[field_name] = (reader, nodes, active)
    return RecoveryPlan(Reader.of(bridge.bending, dofs, coefficients), section_w, elements, ends, supports)


SECTION_VARIABLES = ("section_displacement", "section_acceleration", "bending_moment", "shear_force")


def section_responses(
    bridge: Bridge, history: np.ndarray, loads: DeckLoads, dofs: np.ndarray | None = None
) -> dict:
    """Displacement, acceleration, bending moment and shear force at the output sections.

    From element equilibrium including inertia, damping and the loads on the element:
    ``f_e = K_e u_e + C_e v_e + M_e a_e - f_loads`` (docs/conventions.md), read
    at the section's end of its element.

    Parameters
    ----------
    bridge : Bridge
    history : ndarray, shape (3, nt, n_free) or (1, nt, n_free)
        Displacement, velocity and acceleration of the free bending DOFs, or the
        displacement alone (a static deck); of the free DOFs ``dofs`` only if given.
    loads : DeckLoads
        The contact loads on the deck.
    dofs : ndarray of int, optional
        The free DOFs ``history`` holds (increasing), if not all.

    Returns
    -------
    dict of ndarray, shape (nt, n_section)
        ``section_displacement`` [m], ``section_acceleration`` [m s-2], ``bending_moment``
        [N m] (sagging positive), ``shear_force`` [N] (``V = dM/dx``).
    """
    plan = bridge.recovery
    reader = plan.sections
    held = plan.section_w < 0
    w = np.maximum(plan.section_w, 0)
    if dofs is not None:
        w = compact_index(dofs, w, held)
    columns = reader.columns if dofs is None else compact_index(dofs, reader.columns, reader.held)
    fields = _section_kernel(
        np.ascontiguousarray(history), columns, reader.held, reader.coefficients, loads.bending_index,
        loads.bending_values, np.ascontiguousarray(loads.vertical), plan.elements, plan.ends, w, held,
    )  # fmt: skip
    return dict(zip(SECTION_VARIABLES, fields, strict=True))


@njit(cache=True, inline="always")
def _read_out(history, columns, held, coefficients, fields, i, q, t):
    """Row ``q`` of :class:`Reader` read-out ``i`` at step ``t`` from the first ``fields`` of
    ``history``: ``sum_{k, j} coefficients[k, i, q, j] history[k, t, columns[i, j]]``, held
    entries skipped."""
    read = 0.0
    for k in range(fields):
        for j in range(columns.shape[1]):
            if not held[i, j]:
                read += coefficients[k, i, q, j] * history[k, t, columns[i, j]]
    return read


@njit(cache=True)
def _section_kernel(history, columns, held, coefficients, index, values, vertical, elements, ends, w, w_held):
    """:func:`section_responses` in one pass: the end forces of each section's element,
    ``f_e = K_e u_e + C_e v_e + M_e a_e - f_loads`` (the :class:`Reader` of the first ``fields``
    of ``history``), with ``f_loads`` the consistent loads of the contacts on the element, + up
    (``-N(x) P``), and the displacement and acceleration at the section's ``w`` (``w_held``: 0).
    A contact exactly on the element's node ``ends[i]`` (0: left, 1: right) counts as a load at
    that node, outside the element: the end forces are then those of the section on the far
    side of the load (just right of a left node, just left of a right one)."""
    fields, nt = history.shape[0], history.shape[1]
    n, nc = coefficients.shape[1], index.shape[1]
    displacement, acceleration = np.empty((nt, n)), np.empty((nt, n))
    moment, shear = np.empty((nt, n)), np.empty((nt, n))
    forces = np.empty(4)
    for i in range(n):
        first_dof, end_weight = 2 * elements[i], 2 * ends[i]
        for t in range(nt):
            for q in range(4):
                read = _read_out(history, columns, held, coefficients, fields, i, q, t)
                load = 0.0  # N(x) P of the contacts on the element, not on its node ends[i]
                for c in range(nc):
                    if index[t, c, 0] == first_dof and values[t, c, end_weight] != 1.0:
                        load += values[t, c, q] * vertical[t, c]
                forces[q] = read - -load
            moment[t, i] = -forces[1] if ends[i] == 0 else forces[3]
            shear[t, i] = forces[0] if ends[i] == 0 else -forces[2]
            displacement[t, i] = 0.0 if w_held[i] else history[0, t, w[i]]
            acceleration[t, i] = 0.0 if w_held[i] or fields < 3 else history[2, t, w[i]]
    return displacement, acceleration, moment, shear


#: The reaction variable of each field.
REACTIONS = {"bending": "support_vertical_reaction", "axial": "support_horizontal_reaction"}


def support_reactions(
    bridge: Bridge, histories: dict[str, np.ndarray], loads: DeckLoads, dofs: dict | None = None
) -> dict:
    """Force of each support on the deck, histories (nt, n_support) [N], for each field given.

    From the support's row of the unconstrained equations, ``R = M a + C v + K u - f`` (deck
    elements only, so a bearing's row gives its spring and damper force); zero in a
    direction the support does not act on.

    Parameters
    ----------
    histories : dict
        ``"bending"`` and/or ``"axial"`` -> free-DOF history (3, nt, n_free), or the
        displacement alone (1, nt, n_free) of a static deck.
    loads : DeckLoads
        The contact loads on the deck.
    dofs : dict, optional
        Field -> the free DOFs its history holds (increasing), for histories not of all DOFs.

    Returns
    -------
    dict
        ``support_vertical_reaction`` (+ up) and/or ``support_horizontal_reaction`` (+ along x).
    """
    out = {}
    for field_name, history in histories.items():
        reader, nodes, active = bridge.recovery.supports[field_name]
        kept = (dofs or {}).get(field_name)
        columns = reader.columns if kept is None else compact_index(kept, reader.columns, reader.held)
        bending = field_name == "bending"
        index, values, load = (
            (loads.bending_index, loads.bending_values, loads.vertical)
            if bending
            else (loads.axial_index, loads.axial_values, loads.axial)
        )
        out[REACTIONS[field_name]] = _reaction_kernel(
            np.ascontiguousarray(history), columns, reader.held, reader.coefficients, index, values,
            np.ascontiguousarray(load), 2 * nodes if bending else nodes, bending, active,
        )  # fmt: skip
    return out


@njit(cache=True)
def _reaction_kernel(history, columns, held, coefficients, index, values, load, dofs, downward, active):
    """:func:`support_reactions` of one field in one pass: each support's row of the
    unconstrained ``M a + C v + K u`` (the :class:`Reader` of the first ``fields`` of
    ``history``) less the contacts' consistent nodal force at its DOF ``dofs[i]``, ``sum N(x)
    F`` (``downward``: the vertical loads press the bending field, so the force is minus
    that); 0 where the support does not act (``active``)."""
    fields, nt = history.shape[0], history.shape[1]
    n = coefficients.shape[1]
    nc, weights = index.shape[1], index.shape[2]
    out = np.zeros((nt, n))
    for i in range(n):
        if not active[i]:  # a support free in this direction (a roller's horizontal) gives 0
            continue
        for t in range(nt):
            read = _read_out(history, columns, held, coefficients, fields, i, 0, t)
            nodal = 0.0  # sum N(x) F of the contacts at the support's DOF
            for c in range(nc):
                for j in range(weights):
                    if index[t, c, j] == dofs[i]:
                        nodal += values[t, c, j] * load[t, c]
            out[t, i] = read - (-nodal if downward else nodal)
    return out


def deck_length(section: dict) -> float:
    """Deck length of a ``bridge`` case section: its ``span``, or the sum of its ``spans`` [m]."""
    return float(section["span"]) if section.get("span") is not None else float(sum(section["spans"]))


def bridge_from_case(section: dict) -> Bridge:
    """Build a :class:`Bridge` from a validated ``bridge`` case section.

    Bridges are cached by their parameters, so the runs of a study share one model (its
    matrices and modes are computed once).

    Raises
    ------
    BridgeError
        If the deck cannot be built (the message names the key).
    """

    def frozen(value):
        return tuple(value) if isinstance(value, list) else value

    supports = section.get("supports")
    return _cached_bridge(
        span=section.get("span"),
        spans=frozen(section.get("spans")),
        elastic_modulus=frozen(section["elastic_modulus"]),
        second_moment_of_area=frozen(section["second_moment_of_area"]),
        mass_per_length=frozen(section["mass_per_length"]),
        area=frozen(section["area"]),
        damping_ratio=section["damping_ratio"],
        elements=section["elements"],
        supports=tuple(support_from_spec(s) for s in supports) if supports else (),
        damage=tuple(
            DamageZone(zone["start"], zone["end"], zone["stiffness_loss"])
            for zone in section.get("damage") or ()
        ),
        sections=tuple(float(x) for x in section.get("sections") or ()),
    )


@functools.lru_cache(maxsize=64)
def _cached_bridge(**parameters) -> Bridge:
    return Bridge(**parameters)
