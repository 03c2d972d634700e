"""The workflow's precompile parts compile what the runs use: after them, a run compiles nothing."""

import importlib
import warnings

import pytest
from numba.core.registry import CPUDispatcher

import vbi
from vbi import bench, precompile, tyres

#: The modules whose compiled functions the runs call.
MODULES = ("vbi.bridge", "vbi.ensemble", "vbi.roughness", "vbi.simulation", "vbi.solver")


def _signatures() -> dict:
    """Every compiled function of :data:`MODULES` and the signatures it holds."""
    out = {}
    for name in MODULES:
        module = importlib.import_module(name)
        for attribute, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.__module__ == name:
                out[f"{name}.{attribute}"] = set(value.signatures)
    out["vbi.tyres._compiled_law"] = set(tyres._compiled_law().signatures)  # compiled on first use
    return out


def test_after_both_parts_the_workflow_s_kinds_of_run_compile_nothing_more():
    for part in precompile.PARTS:
        assert precompile.precompile(part).startswith(f"precompile {part}: ")
    before = _signatures()
    assert before["vbi.ensemble.coupled_kernel_lanes"] and before["vbi.solver.modal_response"]
    assert before["vbi.tyres._compiled_law"]
    standard = bench.cases()
    rough = ["road.profile=iso8608", "road.class=B", "road.seed=3"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # a car in lanes on a rough road with datasets and peaks only, on the section-4 and the
        # continuous deck; moving forces on both (the paper's studies, the code vehicles, the
        # sweep, the drive-by passes)
        car = vbi.load_case(standard["coupled"], [*rough, "motion.acceleration=-1.5"])
        vbi.simulate_many([car, standard["coupled"], standard["continuous"]], histories=True)
        vbi.simulate_many([car] * 3, histories=False)
        vbi.simulate(vbi.load_case(standard["moving_force"], ["motion.acceleration=-3.0"]))
        forces = {**standard["continuous"], "vehicle": standard["moving_force"]["vehicle"]}
        vbi.simulate(vbi.load_case(forces, ["motion.speed=25.0"]))
    assert _signatures() == before


def test_an_unknown_part_is_named_with_the_parts_there_are():
    with pytest.raises(ValueError, match="lanes, others.*'all'"):
        precompile.precompile("all")
