"""Test data and helpers shared by the test modules (``from data import ...``: pytest puts
``tests/`` on the import path).

The decks and vehicles are read from where the project keeps them (the shipped case files in
``config/cases/`` and the presets of :mod:`vbi.presets`), so a test checks the values users
run; values of the tests' own (the 3-axle :data:`TRUCK`) are written here once.
"""

from pathlib import Path

import numpy as np

from vbi.case import parse_yaml
from vbi.presets import PRESETS

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "config" / "cases"


def case_section(name: str, section: str) -> dict:
    """A section of the shipped case file ``config/cases/<name>.yaml``, as written (no defaults)."""
    path = CASES / f"{name}.yaml"
    return parse_yaml(path.read_text(), str(path))[section]


def preset_keys(name: str) -> dict:
    """The keys of the vehicle preset ``name`` (:data:`vbi.presets.PRESETS`), its ``model`` left out."""
    return {key: value for key, value in PRESETS[name].section.items() if key != "model"}


#: The deck of config/cases/section4-bridge.yaml (paper section 4): span [m], E [Pa], I [m^4],
#: mass per length [kg/m] and area [m^2], without its damping and mesh.
SECTION4_DECK = {
    key: case_section("section4-bridge", "bridge")[key]
    for key in ("span", "elastic_modulus", "second_moment_of_area", "mass_per_length", "area")
}

#: A 3-axle truck (keys of :func:`vbi.vehicle.truck`), each axle different so that a mixed-up
#: axle shows: the steer axle 1.5 m ahead of the centre of mass, a tandem 2.5 and 3.9 m behind
#: it, driven.
TRUCK = {
    "body_mass": 18000.0,
    "pitch_inertia": 60000.0,
    "axle_distances": [-1.5, 2.5, 3.9],
    "suspension_stiffness": [6.0e5, 1.2e6, 1.0e6],
    "tyre_stiffness": [1.75e6, 3.5e6, 3.5e6],
    "wheel_mass": [600.0, 900.0, 900.0],
    "suspension_damping": [5.0e3, 1.0e4, 1.0e4],
    "tyre_damping": 1.0e4,
    "cg_height": 1.2,
    "driven_axles": [1, 2],
}


def peak(history) -> float:
    """Largest magnitude of a history."""
    return float(np.max(np.abs(history)))


def signed_peak(history) -> float:
    """The value of largest magnitude of a history, with its sign."""
    history = np.asarray(history)
    return float(history[np.argmax(np.abs(history))])
