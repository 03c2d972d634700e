"""The finite-element bridge: a straight deck of plane-frame elements (paper eq. 9).

Each node carries three DOFs: axial displacement ``u`` (+ direction of travel), vertical
displacement ``w`` (+ up) and rotation ``theta = dw/dx``. Elements are Euler-Bernoulli in
bending and linear in tension/compression, with consistent mass matrices. Supports: hinge
at ``x = 0`` (``u = w = 0``), roller at ``x = L`` (``w = 0``). For a straight beam loaded
on its axis the axial and bending fields are uncoupled, so the model keeps them as two
banded systems (bending: ``w, theta`` interleaved per node; axial: ``u`` per node), which
is the same frame assembled and partitioned. Rayleigh damping ``C = alpha M + beta K`` is
fitted to the first two vertical bending modes.

All quantities are SI: m, kg, N, s, Pa.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg


def bending_element_stiffness(elastic_modulus: float, moment: float, length: float) -> np.ndarray:
    """Euler-Bernoulli stiffness of one element, DOFs ``[w1, theta1, w2, theta2]`` [N/m]."""
    ell = length
    return (elastic_modulus * moment / ell**3) * np.array(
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


def hermite_shape_functions(xi: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite shape functions and their x-derivatives at local coordinates ``xi``.

    Parameters
    ----------
    xi : array_like
        Local coordinate ``(x - x_start) / length`` in [0, 1] [1].
    length : float
        Element length [m].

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
class Subsystem:
    """One banded, constrained part of the bridge (bending or axial).

    Attributes
    ----------
    mass, damping, stiffness : ndarray
        Dense free-DOF matrices (small: a few hundred DOFs) [kg, N s/m, N/m].
    bandwidth : int
        Half bandwidth of the matrices.
    free : ndarray of int
        Global (unconstrained) DOF index of each free DOF.
    n_global : int
        Number of unconstrained DOFs.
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


@dataclass(frozen=True)
class Mode:
    """A natural mode of the bridge."""

    frequency: float
    kind: str
    shape: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Bridge:
    """A simply supported deck (hinge at ``x = 0``, roller at ``x = L``) of plane-frame elements.

    Parameters
    ----------
    span : float
        Span length L [m].
    elastic_modulus : float
        Young's modulus E [Pa].
    second_moment_of_area : float
        Second moment of area I about the horizontal axis [m^4].
    mass_per_length : float
        Mass per unit length m [kg/m].
    area : float
        Cross-section area A, for the axial stiffness [m^2].
    damping_ratio : float
        Rayleigh damping ratio of the first two vertical bending modes [1].
    elements : int
        Number of equal elements.
    """

    span: float
    elastic_modulus: float
    second_moment_of_area: float
    mass_per_length: float
    area: float
    damping_ratio: float = 0.0
    elements: int = 50

    @property
    def element_length(self) -> float:
        """Length of one element [m]."""
        return self.span / self.elements

    @property
    def nodes(self) -> np.ndarray:
        """Node positions [m]."""
        return np.linspace(0.0, self.span, self.elements + 1)

    def _assemble(self, element_k: np.ndarray, element_m: np.ndarray, dofs_per_node: int):
        n_global = dofs_per_node * (self.elements + 1)
        size = element_k.shape[0]
        stiffness = np.zeros((n_global, n_global))
        mass = np.zeros((n_global, n_global))
        for e in range(self.elements):
            idx = slice(dofs_per_node * e, dofs_per_node * e + size)
            stiffness[idx, idx] += element_k
            mass[idx, idx] += element_m
        return stiffness, mass

    @cached_property
    def _undamped(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        ell = self.element_length
        kb, mb = self._assemble(
            bending_element_stiffness(self.elastic_modulus, self.second_moment_of_area, ell),
            bending_element_mass(self.mass_per_length, ell),
            2,
        )
        ka, ma = self._assemble(
            axial_element_stiffness(self.elastic_modulus, self.area, ell),
            axial_element_mass(self.mass_per_length, ell),
            1,
        )
        n = self.elements
        bending_free = np.setdiff1d(np.arange(2 * (n + 1)), [0, 2 * n])  # w = 0 at both ends
        axial_free = np.arange(1, n + 1)  # u = 0 at the hinge
        return {"bending": (kb, mb, bending_free), "axial": (ka, ma, axial_free)}

    @cached_property
    def rayleigh(self) -> tuple[float, float]:
        """Rayleigh coefficients ``(alpha [1/s], beta [s])`` fitted to bending modes 1 and 2."""
        if self.damping_ratio == 0.0:
            return 0.0, 0.0
        omega = 2 * np.pi * self._frequencies("bending", 2)[0]
        return rayleigh_coefficients(omega[0], omega[1], self.damping_ratio)

    def _subsystem(self, name: str, bandwidth: int) -> Subsystem:
        k_full, m_full, free = self._undamped[name]
        alpha, beta = self.rayleigh
        c_full = alpha * m_full + beta * k_full
        ix = np.ix_(free, free)
        return Subsystem(
            mass=m_full[ix],
            damping=c_full[ix],
            stiffness=k_full[ix],
            bandwidth=bandwidth,
            free=free,
            n_global=k_full.shape[0],
            full_mass=m_full,
            full_damping=c_full,
            full_stiffness=k_full,
        )

    @cached_property
    def bending(self) -> Subsystem:
        """Vertical bending subsystem (DOFs ``w, theta`` per node, ends' ``w`` removed)."""
        return self._subsystem("bending", 3)

    @cached_property
    def axial(self) -> Subsystem:
        """Axial subsystem (DOF ``u`` per node, hinge ``u`` removed)."""
        return self._subsystem("axial", 1)

    def _frequencies(self, name: str, count: int) -> tuple[np.ndarray, np.ndarray]:
        k_full, m_full, free = self._undamped[name]
        ix = np.ix_(free, free)
        count = min(count, free.size)
        eigenvalues, vectors = scipy.linalg.eigh(k_full[ix], m_full[ix], subset_by_index=(0, count - 1))
        return np.sqrt(np.maximum(eigenvalues, 0.0)) / (2 * np.pi), vectors

    def modes(self, count: int = 6) -> list[Mode]:
        """The lowest ``count`` natural modes, bending and axial, sorted by frequency.

        Each mode's ``shape`` is the global DOF vector of its subsystem (bending: ``w, theta``
        per node; axial: ``u`` per node), mass-normalised.
        """
        modes = []
        for name, kind in (("bending", "vertical bending"), ("axial", "axial")):
            frequencies, vectors = self._frequencies(name, count)
            sub = self._undamped[name]
            for f, vector in zip(frequencies, vectors.T, strict=True):
                shape = np.zeros(sub[0].shape[0])
                shape[sub[2]] = vector
                modes.append(Mode(float(f), kind, shape))
        modes.sort(key=lambda mode: mode.frequency)
        return modes[:count]

    def bending_frequencies(self, count: int = 3) -> np.ndarray:
        """The lowest ``count`` vertical bending frequencies [Hz]."""
        return self._frequencies("bending", count)[0]

    def locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element index, local coordinate and on-deck mask of positions ``x`` [m].

        Positions outside ``[0, L]`` get element ``-1``.
        """
        x = np.asarray(x, dtype=float)
        on_deck = (x >= 0.0) & (x <= self.span)
        element = np.clip(np.floor(x / self.element_length).astype(np.int64), 0, self.elements - 1)
        xi = np.where(on_deck, x / self.element_length - element, 0.0)
        return np.where(on_deck, element, -1), xi, on_deck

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
        element, xi, on_deck = self.locate(x)
        element = np.maximum(element, 0)
        if field_name == "bending":
            sub = self.bending
            values, slopes = hermite_shape_functions(xi, self.element_length)
            global_index = 2 * element[..., None] + np.arange(4)
        else:
            sub = self.axial
            values = np.stack([1 - xi, xi, np.zeros_like(xi), np.zeros_like(xi)], axis=-1)
            slopes = np.zeros_like(values)
            global_index = element[..., None] + np.array([0, 1, 1, 1])
        index = sub.global_to_free()[global_index]
        valid = on_deck[..., None] & (index >= 0)
        if field_name == "axial":
            valid &= np.array([True, True, False, False])
        index = np.where(valid, index, -1)
        return index, np.where(valid, values, 0.0), np.where(valid, slopes, 0.0)

    def static_midspan_deflection(self, load: float) -> float:
        """Midspan deflection under a static midspan point load, ``P L^3 / 48 EI`` [m], down positive."""
        return load * self.span**3 / (48.0 * self.elastic_modulus * self.second_moment_of_area)


def bridge_from_case(section: dict) -> Bridge:
    """Build a :class:`Bridge` from a validated ``bridge`` case section.

    Bridges are cached by their parameters, so the runs of a study share one model (its
    matrices and modes are computed once).
    """
    return _cached_bridge(
        span=section["span"],
        elastic_modulus=section["elastic_modulus"],
        second_moment_of_area=section["second_moment_of_area"],
        mass_per_length=section["mass_per_length"],
        area=section["area"],
        damping_ratio=section["damping_ratio"],
        elements=section["elements"],
    )


@functools.lru_cache(maxsize=64)
def _cached_bridge(**parameters) -> Bridge:
    return Bridge(**parameters)
