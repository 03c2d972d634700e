"""Benchmarks: ``python -m vbi.bench [--json] [--repeats N]`` prints the figures the issues target.

- the standard moving-force run (25 m bridge, 50 elements, dt 0.005 s, 16.67 m/s, x_front/L
  0 to 1.5): median in-process wall time per case and per step (target <= 5 ms a case);
- the standard coupled case (section-4 vehicle, 60 km/h, +1.5 m/s^2, damping 0.025): median
  time of ``direct`` with its dataset (target <= 3 ms, issue 11) and ``inter_history`` (<= 5x
  direct), and cases per second for a batch of 200 on one core: one ``simulate`` each, and
  ``simulate_many`` (the lane kernel of :mod:`vbi.ensemble`) with datasets and peaks only; for
  both targets where the time goes (:func:`direct_split`, :func:`peaks_batch_split`);
- the same vehicle and motion on the three-span continuous deck (20 + 25 + 20 m, 50 elements
  a span, 150 in all; the workflow's ``section4-continuous.yaml``): time a case and a step next
  to the one-span figures (the cost a step may grow at most in proportion to the DOFs);
- contact: the standard coupled case with the unilateral tyre (the default, no lift-off
  there) against the paper's linear tyre (target: at most 5 % slower), and a class-C case
  with wheel hop (section-4 car, +2.5 m/s^2, seed 108) with each tyre;
- the modal solver against direct at dt 5 ms, and both at their automatic time steps (the
  defaults: converged); ``simulate_many``'s peaks-only rate (target >= 500 cases/s, in the batch line);
- traffic: the section-4 car (+1.5 m/s^2) meeting the 5-axle VBI-2D truck (25 m/s, opposite
  direction) on the 25 m deck, against the car alone on the same time grid (target: at most
  3x the one-car time);
- roughness: two tracks x 200 m at dx 0.01 m (target <= 20 ms) and 1000 realisations (<= 10 s);
- memory: the standard coupled case at dt 1e-5 s in a fresh interpreter, its peak resident
  memory next to the bytes its result holds (:func:`tiny_step_memory`);
- ``--against DIR``: the two issue-11 targets timed in pairs against another checkout's ``vbi``
  (:func:`paired`): the before/after of a change on a machine whose speed swings;
- ``--workflow DIR``: per-stage wall time, CPU time and peak memory of a workflow run, from
  its ``benchmark:`` files.

Times are medians of repeated in-process runs after a warm-up (numba compiled and cached),
and for the two issue-11 targets also the fastest run; a ratio of two runs (unilateral /
linear, inter_history / direct, modal / direct, two vehicles / one, three spans / one) is the
median of per-round ratios with the two timed in turn (:func:`_ratio_in_turn`). They are
measurements to report, not assertions. The cases are package data
(``vbi/data/bench-cases.yaml``, read by :func:`cases`), so the bench runs from an installed
package in any directory.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings
from importlib import resources
from pathlib import Path

#: The bench's cases, shipped with the package (the workflow's base cases with its settings).
CASES_FILE = "data/bench-cases.yaml"


def cases() -> dict[str, dict]:
    """The bench's standard cases by name (``moving_force``, ``coupled``, ``continuous``), validated."""
    import vbi
    from vbi.case import parse_yaml

    source = resources.files("vbi").joinpath(CASES_FILE)
    return {name: vbi.load_case(case) for name, case in parse_yaml(source.read_text(), CASES_FILE).items()}


def _median_time(function, repeats: int) -> float:
    return _times(function, repeats)[0]


def _times(function, repeats: int) -> tuple[float, float]:
    """Median and fastest of ``repeats`` timed calls after one warm-up call [s]. On a shared
    machine whose speed swings (by a third within minutes, on the one of the issue 11 notes)
    the fastest says what the code costs, the median what a user saw."""
    function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), min(samples)


def _in_turn(functions: dict, repeats: int) -> dict[str, list[float]]:
    """``repeats`` timed calls of each of ``functions`` (name -> callable) [s], one of each a
    round in an order reversed every other round, after one warm-up round."""
    samples: dict[str, list[float]] = {name: [] for name in functions}
    names = list(functions)
    for round_ in range(repeats + 1):
        for name in names if round_ % 2 else names[::-1]:
            start = time.perf_counter()
            functions[name]()
            if round_:
                samples[name].append(time.perf_counter() - start)
    return samples


def _fastest_each(functions: dict, repeats: int) -> dict[str, float]:
    """The fastest of ``repeats`` timed calls of each of ``functions`` (name -> callable) [s],
    called in turn (:func:`_in_turn`), so that a machine whose speed swings slows them alike
    and the parts of a whole compare with it."""
    return {name: min(samples) for name, samples in _in_turn(functions, repeats).items()}


def _ratio_in_turn(numerator, denominator, repeats: int) -> tuple[float, float, float]:
    """The median of the per-round ratios of ``numerator``'s time to ``denominator``'s, timed in
    turn (:func:`_in_turn`), and each one's median time [s]. A machine whose speed swings within
    minutes moves a ratio of two medians taken one after the other by tens of percent; a round's
    two calls see the same machine."""
    samples = _in_turn({"numerator": numerator, "denominator": denominator}, repeats)
    top, bottom = samples["numerator"], samples["denominator"]
    ratios = [a / b for a, b in zip(top, bottom, strict=True)]
    return statistics.median(ratios), statistics.median(top), statistics.median(bottom)


def run(repeats: int = 20, batch: int = 200, realisations: int = 1000) -> dict:
    """Measure every benchmark; returns the figures as a dict (seconds unless named)."""
    import vbi
    import vbi.bridge
    from vbi import roughness

    warnings.simplefilter("ignore")
    standard = cases()
    moving = standard["moving_force"]
    steps = vbi.simulate(moving).sizes["time"] - 1
    moving_time = _median_time(lambda: vbi.simulate(moving), repeats)

    coupled = standard["coupled"]
    iterated = vbi.load_case(coupled, ["solver.method=inter_history"])
    direct_time, direct_fastest = _times(lambda: vbi.simulate(coupled), repeats)
    linear = vbi.load_case(coupled, ["tyres.contact=linear"])
    unilateral_over_linear, _, linear_time = _ratio_in_turn(
        lambda: vbi.simulate(coupled), lambda: vbi.simulate(linear), repeats
    )
    hop = ["motion.acceleration=2.5", "road.profile=iso8608", "road.class=C", "road.seed=108"]
    hopping = vbi.load_case(coupled, hop)
    hopping_linear = vbi.load_case(hopping, ["tyres.contact=linear"])
    hop_over_linear, hop_time, hop_linear_time = _ratio_in_turn(
        lambda: vbi.simulate(hopping), lambda: vbi.simulate(hopping_linear), repeats
    )
    hop_airborne = float(vbi.simulate(hopping).attrs["airborne_time"].max())
    one_span_steps = vbi.simulate(coupled).sizes["time"] - 1
    continuous = standard["continuous"]
    continuous_steps = vbi.simulate(continuous).sizes["time"] - 1
    continuous_over_one_span, continuous_time, _ = _ratio_in_turn(
        lambda: vbi.simulate(continuous), lambda: vbi.simulate(coupled), repeats
    )
    dofs = {
        name: vbi.bridge.bridge_from_case(case["bridge"]).bending.free.size
        for name, case in (("one_span", coupled), ("continuous", continuous))
    }
    inter_over_direct, inter_time, _ = _ratio_in_turn(
        lambda: vbi.simulate(iterated), lambda: vbi.simulate(coupled), max(3, repeats // 4)
    )
    spread = [
        vbi.load_case(coupled, [f"motion.acceleration={-3 + 6 * i / (batch - 1):.6f}"]) for i in range(batch)
    ]
    batch_repeats = max(1, repeats // 10)
    one_by_one = _median_time(lambda: [vbi.simulate(case) for case in spread], batch_repeats)
    many_datasets = _median_time(lambda: vbi.simulate_many(spread, histories=True), batch_repeats)
    # an issue-11 target: five calls at the default repeats (a call is a whole batch)
    peaks_repeats = max(3, repeats // 4)
    many_peaks, many_peaks_fastest = _times(lambda: vbi.simulate_many(spread, histories=False), peaks_repeats)
    direct_parts = direct_split(coupled, repeats)
    batch_parts = peaks_batch_split(spread, max(5, batch_repeats))

    modal = vbi.load_case(coupled, ["solver.method=modal"])
    modal_over_direct, modal_time, _ = _ratio_in_turn(
        lambda: vbi.simulate(modal), lambda: vbi.simulate(coupled), repeats
    )
    automatic = {
        method: vbi.load_case(coupled, ["solver.time_step=null", f"solver.method={method}"])
        for method in ("direct", "modal")
    }
    automatic_time = {
        method: _median_time(lambda case=case: vbi.simulate(case), max(3, repeats // 2))
        for method, case in automatic.items()
    }
    automatic_step = {
        method: json.loads(vbi.simulate(case).attrs["case"])["solver"]["time_step"]
        for method, case in automatic.items()
    }
    car_alone, meeting = _traffic_cases(coupled)
    meeting_over_alone, meeting_time, car_alone_time = _ratio_in_turn(
        lambda: vbi.simulate(meeting), lambda: vbi.simulate(car_alone), repeats
    )
    continuous_modal = vbi.load_case(continuous, ["solver.method=modal"])
    continuous_modal_time = _median_time(lambda: vbi.simulate(continuous_modal), repeats)

    def one_profile(seed=0):
        return roughness.generate_profile(road_class="B", seed=seed, length=200.0, n_tracks=2)

    profile_time = _median_time(one_profile, repeats)
    start = time.perf_counter()
    for seed in range(realisations):
        one_profile(seed)
    many_time = time.perf_counter() - start
    return {
        "moving_force_case_s": moving_time,
        "moving_force_steps": steps,
        "moving_force_step_us": moving_time / steps * 1e6,
        "direct_case_s": direct_time,
        "direct_case_fastest_s": direct_fastest,
        "direct_step_us": direct_time / one_span_steps * 1e6,
        "linear_tyre_case_s": linear_time,
        "unilateral_over_linear": unilateral_over_linear,
        "wheel_hop_case_s": hop_time,
        "wheel_hop_linear_case_s": hop_linear_time,
        "wheel_hop_unilateral_over_linear": hop_over_linear,
        "wheel_hop_airborne_s": hop_airborne,
        "one_span_bending_dofs": dofs["one_span"],
        "continuous_case_s": continuous_time,
        "continuous_step_us": continuous_time / continuous_steps * 1e6,
        "continuous_bending_dofs": dofs["continuous"],
        "continuous_step_over_one_span": continuous_over_one_span * one_span_steps / continuous_steps,
        "inter_history_case_s": inter_time,
        "inter_history_over_direct": inter_over_direct,
        "batch_cases": batch,
        "batch_cases_per_second": batch / one_by_one,
        "simulate_many_cases_per_second": batch / many_datasets,
        "simulate_many_peaks_cases_per_second": batch / many_peaks,
        "simulate_many_peaks_fastest_cases_per_second": batch / many_peaks_fastest,
        **{f"direct_{part}_fastest_s": seconds for part, seconds in direct_parts.items()},
        **{f"peaks_batch_{part}_fastest_s": seconds for part, seconds in batch_parts.items()},
        "modal_case_s": modal_time,
        "modal_over_direct": modal_over_direct,
        "continuous_modal_case_s": continuous_modal_time,
        "traffic_car_alone_case_s": car_alone_time,
        "traffic_two_vehicles_case_s": meeting_time,
        "traffic_two_vehicles_over_car_alone": meeting_over_alone,
        "automatic_direct_step_s": automatic_step["direct"],
        "automatic_direct_case_s": automatic_time["direct"],
        "automatic_modal_step_s": automatic_step["modal"],
        "automatic_modal_case_s": automatic_time["modal"],
        "roughness_two_tracks_200m_s": profile_time,
        "roughness_realisations": realisations,
        "roughness_realisations_s": many_time,
        **tiny_step_memory(coupled),
    }


def direct_split(case: dict, repeats: int) -> dict[str, float]:
    """Where one ``direct`` run of a validated ``case`` spends its time, the fastest of ``repeats``
    each [s] (:func:`_fastest_each`): the ``whole`` :func:`vbi.simulate`, and its parts ``setup``
    (models, kinematics, road: :func:`vbi.simulation.prepare_run`), ``solve`` (the coupled kernel
    and its inputs), ``outputs`` (tyre forces, the axial pass, every output:
    :func:`vbi.simulation.finish_run`) and ``dataset`` (:meth:`vbi.simulation.Run.to_dataset`)."""
    from vbi import simulation

    stepped = simulation.with_time_step(case)
    setup = simulation.prepare_run(stepped)
    result = simulation._solved(setup)
    finished = simulation.finish_run(setup, result)
    parts = {
        "whole": lambda: simulation.simulate(case),
        "setup": lambda: simulation.prepare_run(stepped),
        "solve": lambda: simulation._solved(setup),
        "outputs": lambda: simulation.finish_run(setup, result),
        "dataset": finished.to_dataset,
    }
    return _fastest_each(parts, repeats)


def peaks_batch_split(cases: list[dict], repeats: int) -> dict[str, float]:
    """Where a peaks-only :func:`vbi.simulate_many` of validated ``cases`` spends its time a case,
    the fastest of ``repeats`` each [s] (:func:`_fastest_each`): the ``whole`` call, and its parts
    ``setup`` (each case prepared, in :func:`vbi.simulation.fastest_order`), ``solve`` (the lane
    kernel of :mod:`vbi.ensemble` and its inputs) and ``outputs`` (each run finished for its
    peaks and its peak row, :func:`vbi.study.peaks`). What the parts leave of the whole is the
    validation, the order and the warnings' bookkeeping."""
    from vbi import simulation, study

    ordered = [cases[i] for i in simulation.fastest_order(cases)]

    def setup():
        shared = simulation.MotionCache()
        return [simulation._prepared(case, shared) for case in ordered]

    entries = setup()
    solved = simulation._solved_in_lanes(entries, peaks_only=True)

    def outputs():
        for entry, result in zip(entries, solved, strict=True):
            study.peaks(simulation.finish_run(entry.setup, result, peaks_only=True))

    parts = {
        "whole": lambda: study.simulate_many(cases, histories=False),
        "setup": setup,
        "solve": lambda: simulation._solved_in_lanes(entries, peaks_only=True),
        "outputs": outputs,
    }
    return {name: seconds / len(cases) for name, seconds in _fastest_each(parts, repeats).items()}


#: The time step of :func:`tiny_step_memory` [s]: 500 times finer than the paper's.
TINY_STEP = 1e-5


def tiny_step_memory(case: dict) -> dict:
    """Peak memory of one run of ``case`` at :data:`TINY_STEP` (225,000 steps for the standard
    case) against the same run at its own step, each in a fresh interpreter, and the bytes of
    the result's variables: memory should grow with what the result holds, not with every deck
    DOF at every step."""
    import subprocess
    import sys

    script = (
        "import json, resource, sys, warnings; warnings.simplefilter('ignore'); import vbi; "
        "case = json.loads(sys.argv[1]); ds = vbi.simulate(case); "
        "print(json.dumps([resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "
        "sum(v.nbytes for v in ds.variables.values()) / 2**20]))"
    )
    tiny = json.loads(json.dumps(case))
    tiny["solver"]["time_step"] = TINY_STEP
    out = {}
    for name, run_case in (("own", case), ("tiny", tiny)):
        done = subprocess.run(
            [sys.executable, "-c", script, json.dumps(run_case)], capture_output=True, text=True, check=True
        )
        peak, result = json.loads(done.stdout.strip().splitlines()[-1])
        out[f"{name}_step_peak_memory_mb"], out[f"{name}_step_result_mb"] = peak, result
    return out


def _traffic_cases(coupled: dict) -> tuple[dict, dict]:
    """The bench's car alone and the car meeting the 5-axle truck, on one time grid."""
    import vbi

    rest = {key: value for key, value in coupled.items() if key not in ("vehicle", "motion")}
    rest["solver"] = {**coupled["solver"], "end_time": 2.4}
    car = {"label": "car", "vehicle": coupled["vehicle"], "motion": coupled["motion"]}
    truck = {
        "label": "truck",
        "vehicle": {"preset": "vbi2d_tractor_semitrailer"},
        "motion": {"speed": 25.0, "start_position": -10.0, "direction": "backward", "lateral_offset": -3.5},
        "tyres": {"braking_split": None},
    }
    return vbi.load_case({**rest, "vehicles": [car]}), vbi.load_case({**rest, "vehicles": [car, truck]})


#: What a worker of :func:`paired` runs, with the ``vbi`` it imports (the one on its
#: ``PYTHONPATH``): one line on stdin names a target, one line on stdout gives its wall time [s].
#: Written against the API older checkouts have too (``vbi.bench.cases``, ``vbi.simulate_many``).
_PAIRED_WORKER = """
import os, sys, time, warnings
warnings.simplefilter("ignore")
cpu, batch = int(sys.argv[1]), int(sys.argv[2])
if cpu >= 0 and hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {cpu})
import vbi, vbi.bench
coupled = vbi.bench.cases()["coupled"]
spread = [
    vbi.load_case(coupled, [f"motion.acceleration={-3 + 6 * i / (batch - 1):.6f}"]) for i in range(batch)
]
targets = {
    "standard": lambda: vbi.simulate(coupled),
    "peaks": lambda: vbi.simulate_many(spread, histories=False),
}
for target in targets.values():
    target()
print(os.path.realpath(vbi.__file__), flush=True)
for line in sys.stdin:
    start = time.perf_counter()
    targets[line.strip()]()
    print(time.perf_counter() - start, flush=True)
"""


def package_root(directory: str | Path) -> Path:
    """The directory to put on ``PYTHONPATH`` for the ``vbi`` of ``directory``: a checkout (its
    ``src``) or a directory holding the ``vbi`` package. Raises ``ValueError`` naming both."""
    directory = Path(directory)
    for root in (directory / "src", directory):
        if (root / "vbi" / "__init__.py").is_file():
            return root
    raise ValueError(
        f"--against {directory}: no vbi package there (looked for {directory / 'src/vbi/__init__.py'} "
        f"and {directory / 'vbi/__init__.py'})"
    )


def paired(against: str | Path, pairs: int = 200, batch: int = 200) -> dict:
    """This ``vbi`` against another checkout's, timed in pairs: the figures to quote as before/after.

    Two worker processes, one importing each package, pinned to one CPU, run the issue-11
    targets (the standard case with its dataset, and a peaks-only :func:`vbi.simulate_many` of
    ``batch`` cases) one call at a time in alternation, this one first in every other pair. A
    machine whose speed swings slows both calls of a pair alike, so the median of the per-pair
    ratios (this / other) says what the change did, where times taken minutes apart do not.

    The peaks batch, a whole batch a call, is timed in a tenth as many pairs (at least two).

    Returns, for each target (``standard``, ``peaks``): ``pairs``, ``ratio_median`` and its
    quartiles ``ratio_q1``, ``ratio_q3``, and ``this_/other_`` ``fastest_s`` and ``median_s``
    (a call of the target; the peaks figures divided by ``batch``: a case); and ``this``, ``other``:
    the package each worker ran.
    """
    import os
    import subprocess
    import sys

    import numpy as np

    import vbi

    roots = {"this": Path(vbi.__file__).resolve().parent.parent, "other": package_root(against)}
    cpu = min(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else -1
    workers = {}
    try:
        for name, root in roots.items():
            env = {**os.environ, "PYTHONPATH": str(root)}
            workers[name] = subprocess.Popen(
                [sys.executable, "-c", _PAIRED_WORKER, str(cpu), str(max(batch, 2))],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=root,
            )  # fmt: skip
        packages = {name: _reply(worker, f"{name} ({roots[name]})") for name, worker in workers.items()}

        def timed(name: str, target: str) -> float:
            try:
                workers[name].stdin.write(target + "\n")
                workers[name].stdin.flush()
            except BrokenPipeError:
                raise RuntimeError(
                    f"the bench worker of {name} ({roots[name]}) ended (its error is above)"
                ) from None
            return float(_reply(workers[name], f"{name} ({roots[name]})"))

        out: dict = {}
        for target, count in (("standard", pairs), ("peaks", max(2, pairs // 10))):
            times = {"this": [], "other": []}
            for n in range(count):
                for name in ("this", "other") if n % 2 == 0 else ("other", "this"):
                    times[name].append(timed(name, target))
            per = max(batch, 2) if target == "peaks" else 1
            ratios = np.array(times["this"]) / np.array(times["other"])
            out[target] = {
                "pairs": count,
                "ratio_median": float(np.median(ratios)),
                "ratio_q1": float(np.quantile(ratios, 0.25)),
                "ratio_q3": float(np.quantile(ratios, 0.75)),
                **{f"{name}_fastest_s": min(values) / per for name, values in times.items()},
                **{f"{name}_median_s": float(np.median(values)) / per for name, values in times.items()},
            }
        return {**out, **packages}
    finally:
        for worker in workers.values():
            try:
                worker.stdin.close()  # ends its loop
            except BrokenPipeError:
                pass  # it has ended already
            worker.wait()


def _reply(worker, who: str) -> str:
    """A worker's next line; ``RuntimeError`` naming ``who`` if it ended (its traceback went to stderr)."""
    line = worker.stdout.readline()
    if not line:
        raise RuntimeError(f"the bench worker of {who} ended without answering (its error is above)")
    return line.strip()


def stages(directory: str | Path) -> list[dict]:
    """Per-stage totals of a workflow run from its ``benchmarks/<stage>/...tsv`` files.

    Returns one dict a stage: jobs, summed and mean wall seconds, summed CPU seconds and the
    peak resident memory of any of its jobs [MB].
    """
    import pandas as pd

    rows = []
    root = Path(directory) / "benchmarks"
    for stage in sorted(p for p in root.iterdir() if p.is_dir()):
        frames = [pd.read_csv(path, sep="\t") for path in sorted(stage.rglob("*.tsv"))]
        if not frames:
            continue
        table = pd.concat(frames)
        rows.append(
            {
                "stage": stage.name,
                "jobs": len(frames),
                "wall_s": float(table["s"].sum()),
                "mean_job_s": float(table["s"].mean()),
                "cpu_s": float(table["cpu_time"].sum()),
                "peak_rss_mb": float(pd.to_numeric(table["max_rss"], errors="coerce").max()),
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark figures (a table, or one JSON object with ``--json``)."""
    parser = argparse.ArgumentParser(prog="python -m vbi.bench", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--workflow", metavar="DIR", help="instead, summarise the benchmark files of a workflow run in DIR"
    )
    parser.add_argument(
        "--against",
        metavar="DIR",
        help="instead, time the two issue-11 targets in pairs against the vbi of DIR (a checkout, or a "
        "directory holding the vbi package): the before/after figures of a change",
    )
    parser.add_argument(
        "--pairs",
        type=int,
        default=200,
        help="pairs of --against (default 200; the peaks batch a tenth as many)",
    )
    parser.add_argument("--json", action="store_true", help="emit one JSON object")
    parser.add_argument("--repeats", type=int, default=20, help="timed repetitions (default 20)")
    parser.add_argument("--batch", type=int, default=200, help="cases in the batch run (default 200)")
    parser.add_argument(
        "--realisations", type=int, default=1000, help="roughness realisations (default 1000)"
    )
    args = parser.parse_args(argv)
    if args.workflow:
        rows = stages(args.workflow)
        if args.json:
            print(json.dumps(rows))
            return 0
        print(f"{'stage':<12}{'jobs':>6}{'wall [s]':>10}{'mean/job [s]':>14}{'cpu [s]':>10}{'RSS [MB]':>10}")
        for row in rows:
            print(
                f"{row['stage']:<12}{row['jobs']:>6}{row['wall_s']:>10.1f}{row['mean_job_s']:>14.2f}"
                f"{row['cpu_s']:>10.1f}{row['peak_rss_mb']:>10.0f}"
            )
        return 0
    if args.against:
        return _print_paired(args)
    figures = run(args.repeats, args.batch, args.realisations)
    if args.json:
        print(json.dumps(figures))
        return 0
    f = figures
    lines = [
        f"moving force, {f['moving_force_steps']} steps: {f['moving_force_case_s'] * 1e3:.2f} ms a case, "
        f"{f['moving_force_step_us']:.1f} us a step (target <= 5 ms)",
        f"section-4 car, direct:        {f['direct_case_s'] * 1e3:.2f} ms a case with its dataset, "
        f"fastest {f['direct_case_fastest_s'] * 1e3:.2f} ms (target <= 3 ms, issue 11)",
        f"  fastest of each, timed in turn: whole {f['direct_whole_fastest_s'] * 1e3:.2f} ms = set-up "
        f"{f['direct_setup_fastest_s'] * 1e3:.2f} ms + solve {f['direct_solve_fastest_s'] * 1e3:.2f} ms "
        f"+ outputs {f['direct_outputs_fastest_s'] * 1e3:.2f} ms + dataset "
        f"{f['direct_dataset_fastest_s'] * 1e3:.2f} ms + the rest",
        f"  {f['direct_step_us']:.1f} us a step, {f['one_span_bending_dofs']} bending DOFs",
        f"  with the paper's linear tyre: {f['linear_tyre_case_s'] * 1e3:.2f} ms (unilateral / linear "
        f"{f['unilateral_over_linear']:.3f} timed in turn, target <= 1.05)",
        f"class-C wheel hop ({f['wheel_hop_airborne_s'] * 1e3:.0f} ms airborne): unilateral "
        f"{f['wheel_hop_case_s'] * 1e3:.2f} ms, linear {f['wheel_hop_linear_case_s'] * 1e3:.2f} ms "
        f"({f['wheel_hop_unilateral_over_linear']:.3f}x)",
        f"section-4 car, three spans:   {f['continuous_case_s'] * 1e3:.2f} ms a case, "
        f"{f['continuous_step_us']:.1f} us a step, {f['continuous_bending_dofs']} bending DOFs "
        f"({f['continuous_step_over_one_span']:.2f}x the one-span step cost for "
        f"{f['continuous_bending_dofs'] / f['one_span_bending_dofs']:.2f}x the DOFs)",
        f"section-4 car, inter_history: {f['inter_history_case_s'] * 1e3:.2f} ms a case "
        f"({f['inter_history_over_direct']:.1f}x direct, target <= 5x)",
        f"section-4 car, modal:         {f['modal_case_s'] * 1e3:.2f} ms a case (modal / direct "
        f"{f['modal_over_direct']:.2f}); three spans {f['continuous_modal_case_s'] * 1e3:.2f} ms",
        f"at the automatic time step: direct {f['automatic_direct_step_s'] * 1e3:g} ms, "
        f"{f['automatic_direct_case_s'] * 1e3:.2f} ms a case; "
        f"modal {f['automatic_modal_step_s'] * 1e3:g} ms, "
        f"{f['automatic_modal_case_s'] * 1e3:.2f} ms a case",
        f"batch of {f['batch_cases']} cases on one core: one simulate each {f['batch_cases_per_second']:.0f} "
        f"cases/s; simulate_many (cases in lanes) {f['simulate_many_cases_per_second']:.0f} cases/s with "
        f"datasets, {f['simulate_many_peaks_cases_per_second']:.0f} cases/s peaks only, fastest "
        f"{f['simulate_many_peaks_fastest_cases_per_second']:.0f} (target >= 500)",
        f"  peaks only, a case, fastest of each timed in turn: whole "
        f"{f['peaks_batch_whole_fastest_s'] * 1e3:.2f} ms = set-up "
        f"{f['peaks_batch_setup_fastest_s'] * 1e3:.2f} ms + solve in lanes "
        f"{f['peaks_batch_solve_fastest_s'] * 1e3:.2f} ms + outputs and peak row "
        f"{f['peaks_batch_outputs_fastest_s'] * 1e3:.2f} ms + the rest",
        f"car + 5-axle truck meeting: {f['traffic_two_vehicles_case_s'] * 1e3:.2f} ms a case, the car alone "
        f"{f['traffic_car_alone_case_s'] * 1e3:.2f} ms "
        f"({f['traffic_two_vehicles_over_car_alone']:.2f}x, target <= 3x)",
        f"roughness, 2 tracks x 200 m at 0.01 m: {f['roughness_two_tracks_200m_s'] * 1e3:.2f} ms "
        "(target <= 20 ms)",
        f"roughness, {f['roughness_realisations']} realisations: {f['roughness_realisations_s']:.2f} s "
        "(target <= 10 s)",
        f"memory of one run at dt {TINY_STEP:g} s: peak {f['tiny_step_peak_memory_mb']:.0f} MB for a "
        f"{f['tiny_step_result_mb']:.0f} MB result (at the case's step: "
        f"{f['own_step_peak_memory_mb']:.0f} MB, the interpreter and the compiled solvers)",
    ]
    print("\n".join(lines))
    return 0


def _print_paired(args) -> int:
    """``--against``: :func:`paired`'s figures, or the error of a directory without vbi."""
    try:
        figures = paired(args.against, args.pairs, args.batch)
    except ValueError as error:
        print(f"error: {error}")
        return 2
    except RuntimeError as error:  # a worker failed: its traceback is on stderr
        print(f"error: {error}")
        return 1
    if args.json:
        print(json.dumps(figures))
        return 0
    print(f"this:  {figures['this']}\nother: {figures['other']}")
    labels = {"standard": "standard case with its dataset", "peaks": f"peaks-only batch of {args.batch}"}
    for target, label in labels.items():
        f = figures[target]
        print(
            f"{label}: this / other {f['ratio_median']:.3f} (median of {f['pairs']} pairs; quartiles "
            f"{f['ratio_q1']:.3f}-{f['ratio_q3']:.3f}); fastest {f['this_fastest_s'] * 1e3:.2f} vs "
            f"{f['other_fastest_s'] * 1e3:.2f} ms a case, median {f['this_median_s'] * 1e3:.2f} vs "
            f"{f['other_median_s'] * 1e3:.2f} ms"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
