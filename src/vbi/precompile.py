"""Compile the solvers ahead of a workflow's simulations, in two parts that run in parallel.

The compiled kernels are numba functions cached on disk (``cache=True``), so each is compiled
once per machine and source, by the first process that calls it. On a fresh clone every
simulate job that starts before that would compile the same functions itself: on 2 cores the
first two jobs both compiled everything, side by side (measured in the issue 11 note), and on
a cluster every job that starts on a cold cache does. The workflow's ``precompile`` rule
runs the two parts of :data:`PARTS` as two jobs, side by side, before any simulation:

``lanes``
    the batched kernel :func:`vbi.ensemble.coupled_kernel_lanes`, the longest to compile,
    compiled for its one signature (:func:`lanes_signature`) without running anything, so
    that it starts at once instead of after the helpers a run calls first;
``others``
    what every run needs besides it (the deck's shape weights, the road, the tyre law, the
    static and axial responses, the moving-force kernel), by running
    :func:`vbi.simulate` on a braking moving force on a rough road, and the drive-by
    contact-point response for its signature.

``tests/test_precompile.py`` checks that after both parts the kinds of run the workflow
makes compile nothing more. With a warm cache a part only loads what is cached.
Nothing it computes is kept: the cache is its product; its report (:func:`precompile`)
gives its time.
"""

from __future__ import annotations

import time
import warnings

#: The parts the workflow runs in parallel, and what each compiles (module docstring).
PARTS = ("lanes", "others")


def _array(dtype, ndim: int):
    from numba import types

    return types.Array(dtype, ndim, "C")


def lanes_signature() -> tuple:
    """The argument types :func:`vbi.ensemble.solve_direct_many` calls the lane kernel with:
    ``dt``, the deck's kernel arguments, the vehicle, the contacts, the loads and forces, the
    initial states, the unilateral flags, the steps and the kept DOFs (C-contiguous arrays)."""
    from numba import types

    f2, f3, f4 = (_array(types.float64, n) for n in (2, 3, 4))
    deck = types.Tuple((f2, f2, f2, f2, f3, f2))
    vehicle = types.Tuple((f3, f3, f3, f3, f2, f2))
    contacts = types.Tuple((_array(types.int64, 4), f4, f4, f3, f3, f3))
    indices = _array(types.int64, 1)
    return (
        types.float64,
        deck,
        vehicle,
        contacts,
        f3,
        f3,
        f3,
        f3,
        _array(types.boolean, 2),
        indices,
        indices,
    )


def precompile(part: str) -> str:
    """Run ``part`` of :data:`PARTS` (module docstring); returns a one-line report of its time."""
    if part not in PARTS:
        raise ValueError(f"precompile part must be one of {', '.join(PARTS)}, got {part!r}")
    start = time.perf_counter()
    if part == "lanes":
        from vbi import ensemble

        ensemble.coupled_kernel_lanes.compile(lanes_signature())
    else:
        from numba import types

        import vbi
        from vbi import bench, simulation

        braking = ["motion.acceleration=-1.5", "road.profile=iso8608", "road.class=A", "road.seed=1"]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the bench's case: its warnings are known
            vbi.simulate(vbi.load_case(bench.cases()["moving_force"], braking))
        vector = _array(types.float64, 1)
        simulation._contact_profile_acceleration.compile((_array(types.float64, 2), vector, vector, vector))
    return f"precompile {part}: {time.perf_counter() - start:.1f} s (compiled, or loaded from numba's cache)"
