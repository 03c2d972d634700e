"""Shared fixtures: the shipped cases, loaded fresh for each test."""

import pytest
from data import CASES

import vbi


@pytest.fixture
def case_path():
    """Path of a shipped case file by name."""
    return lambda name: CASES / f"{name}.yaml"


@pytest.fixture
def load():
    """Load a shipped case, optionally with ``section.key=value`` overrides."""
    return lambda name, *overrides: vbi.load_case(CASES / f"{name}.yaml", list(overrides))
