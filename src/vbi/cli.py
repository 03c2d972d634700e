"""The ``vbi`` command line: run, validate and inspect cases, generate road profiles.

Every command exits 0 on success, 2 on bad input (with one clear message naming the key,
no traceback) and 1 when a run fails (for example an inter-history iteration that does
not converge, or a write that the system refuses). Nothing is written when a command fails.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import warnings
from pathlib import Path

from vbi import __version__


def _load(args):
    from vbi.case import load_case

    return load_case(args.case, args.set or [])


def _add_case(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", help="case file (YAML)")
    parser.add_argument(
        "--set",
        action="append",
        metavar="SECTION.KEY=VALUE",
        help="override a case value, e.g. --set motion.speed=20 (repeatable)",
    )


def _cmd_run(args) -> int:
    import vbi

    case = _load(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = vbi.simulate(case)
    for warning in caught:
        print(f"warning: {warning.message}", file=sys.stderr)
    vbi.write_result(result, args.output)
    peak = float(abs(result.midspan_displacement).max())
    print(
        f"wrote {args.output}: {result.sizes['time']} steps, max |midspan displacement| {peak * 1e3:.3f} mm"
    )
    return 0


def _cmd_validate(args) -> int:
    _load(args)
    print(f"{args.case}: valid")
    return 0


def _cmd_modes(args) -> int:
    from vbi.bridge import bridge_from_case

    bridge = bridge_from_case(_load(args)["bridge"])
    modes = bridge.modes(args.count)
    if len(modes) < args.count:
        print(f"note: the deck's model has {len(modes)} modes; all are listed", file=sys.stderr)
    if args.json:
        print(
            json.dumps(
                [{"mode": i + 1, "frequency_hz": m.frequency, "kind": m.kind} for i, m in enumerate(modes)]
            )
        )
    else:
        print(f"{'mode':>4}  {'frequency [Hz]':>14}  kind")
        for i, mode in enumerate(modes):
            print(f"{i + 1:>4}  {mode.frequency:>14.4f}  {mode.kind}")
    return 0


def _cmd_limits(args) -> int:
    import numpy as np

    from vbi import traffic
    from vbi.bridge import bridge_from_case

    case = _load(args)
    vehicles = traffic.traffic_from_case(case, bridge_from_case(case["bridge"]).length)
    every = {
        p.label: {"speed": p.entry["motion"]["speed"], **traffic.friction_limits(p)}
        for p in vehicles.participants
    }
    if args.json:
        # one vehicle: its limits; a vehicles list: the limits of each, by label
        print(json.dumps(every if vehicles.labelled else every["vehicle"]))
        return 0
    for label, limits in every.items():
        name = f"{label}: " if vehicles.labelled else ""
        print(f"{name}friction limits from the static wheel loads at {limits['speed']:.3f} m/s:")
        print(f"  acceleration (eq. 25): {limits['acceleration']:.3f} m/s^2")
        print(f"  braking      (eq. 21): {limits['braking']:.3f} m/s^2")
        if np.isfinite(limits["front_wheel_speed"]):
            print(f"  front-wheel speed limit (eq. 23): {limits['front_wheel_speed']:.3f} m/s")
        else:
            print("  front-wheel speed limit (eq. 23): does not apply (every wheel drives: none only rolls)")
    return 0


def _cmd_vehicles(args) -> int:
    from vbi import presets

    described = [presets.describe(p) for p in presets.PRESETS.values()]
    if args.json:
        print(json.dumps(described))
        return 0
    for preset in described:
        print(f"{preset['name']} ({preset['model']}): {preset['description']}")
        width = max(len(key) for key in preset["values"])
        for key, entry in preset["values"].items():
            units = f" [{entry['units']}]" if entry["units"] not in ("", "1") else ""
            print(f"  {key:<{width}}  {entry['value']}{units}")
        print(f"  source: {preset['source']}")
        for key, note in preset.get("notes", {}).items():
            print(f"  note ({key}): {note}")
        print()
    return 0


def _cmd_keys(args) -> int:
    from vbi.case import keys

    entries = [entry for entry in keys() if entry["key"].startswith(args.prefix or "")]
    if args.json:
        print(json.dumps(entries))
        return 0
    for entry in entries:
        default = f" (default {json.dumps(entry['default'])})" if "default" in entry else ""
        print(f"{entry['key']}: {entry['expected']}{default}")
        if entry["description"]:
            print(f"    {entry['description']}")
    return 0


def _read_result(path: str):
    import xarray as xr

    from vbi.case import CaseError

    try:
        with xr.open_dataset(path) as ds:
            ds.load()
    except (FileNotFoundError, OSError, ValueError) as error:
        raise CaseError(f"{path}: cannot read a vbi result: {error}") from None
    if "time" not in ds.dims or "on_deck" not in ds:
        raise CaseError(f"{path}: not a vbi result (no time histories)")
    return ds


def _cmd_plot(args) -> int:
    from vbi.plots import plot_result

    print(f"wrote {plot_result(_read_result(args.result), args.output)}")
    return 0


def _cmd_export(args) -> int:
    from vbi.io import atomic_path, tidy_table

    table = tidy_table(_read_result(args.result))
    with atomic_path(args.output) as tmp_name:
        table.to_csv(tmp_name, index=False)
    print(f"wrote {args.output} ({len(table)} rows: time [s], variable, component, value [SI], units)")
    return 0


def _cmd_roughness(args) -> int:
    from vbi import roughness
    from vbi.case import CaseError

    given = {key: getattr(args, attribute) for attribute, key in ROUGHNESS_OPTIONS.items()}
    given = {key: value for key, value in given.items() if value is not None}
    if args.case:
        if given:
            options = ", ".join(
                f"--{a.replace('_', '-')}" for a, k in ROUGHNESS_OPTIONS.items() if k in given
            )
            options = options.replace("--road-class", "--class")
            raise CaseError(
                f"{options}: the case's road section sets the profile; change it with "
                + ", ".join(f"--set road.{key}=..." for key in given)
            )
        settings = _load(args)["road"]
        if settings["profile"] != "iso8608":
            raise CaseError(
                f"road.profile: got {settings['profile']!r}, expected iso8608 for `vbi roughness`"
            )
    else:
        from vbi.case import road_defaults

        settings = {**road_defaults(), "gd_n0": None, "seed": 0, **given}
    try:
        profile = roughness.profile_from_settings(
            settings, x_start=args.start, length=args.length, n_tracks=args.tracks
        )
    except roughness.RoadProfileError as error:
        raise CaseError(str(error)) from None
    if not args.output and not args.plot:
        raise CaseError("give -o OUT.nc and/or --plot FIG.png")
    from vbi.io import atomic_path

    # the profile is renamed into place only once the figure is written too: a failure of either
    # leaves neither, and a file replaced with --force is kept until then (both are atomic)
    with contextlib.ExitStack() as stack:
        if args.output:
            roughness.write_profile(profile, stack.enter_context(atomic_path(args.output)))
        if args.plot:
            from vbi.plots import plot_profile

            plot_profile(profile, args.plot)
    for path in (args.plot, args.output):
        if path:
            print(f"wrote {path}")
    return 0


#: ``vbi roughness`` options that set the profile (argparse name -> road key); without a case
#: they default to the case schema's road defaults (:func:`vbi.case.road_defaults`).
ROUGHNESS_OPTIONS = {
    "road_class": "class", "gd_n0": "gd_n0", "seed": "seed", "waviness": "waviness", "band": "band",
    "coherence": "coherence", "track_spacing": "track_spacing", "dx": "dx",
}  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``vbi`` command."""
    parser = argparse.ArgumentParser(
        prog="vbi", description="Road vehicle-bridge interaction with varied speed."
    )
    parser.add_argument("--version", action="version", version=f"vbi {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a case and write its NetCDF result")
    _add_case(run)
    run.add_argument("-o", "--output", required=True, help="result file (.nc)")
    run.add_argument("--force", action="store_true", help="replace an existing result file")
    run.set_defaults(func=_cmd_run)

    val = sub.add_parser("validate", help="check a case file against the schema")
    _add_case(val)
    val.set_defaults(func=_cmd_validate)

    modes = sub.add_parser("modes", help="natural frequencies of the case's bridge")
    _add_case(modes)
    modes.add_argument("--count", type=_positive_count, default=6, help="number of modes (default 6)")
    modes.add_argument("--json", action="store_true", help="print JSON")
    modes.set_defaults(func=_cmd_modes)

    limits = sub.add_parser("limits", help="friction limits of acceleration and braking (eqs. 21, 23, 25)")
    _add_case(limits)
    limits.add_argument("--json", action="store_true", help="print JSON")
    limits.set_defaults(func=_cmd_limits)

    vehicles = sub.add_parser("vehicles", help="the vehicle presets: values with units, and sources")
    vehicles.add_argument("--json", action="store_true", help="print JSON")
    vehicles.set_defaults(func=_cmd_vehicles)

    plot = sub.add_parser("plot", help="the standard histories of a result file (PNG/PDF)")
    plot.add_argument("result", help="a result file written by vbi run (.nc)")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png or .pdf)")
    plot.add_argument("--force", action="store_true", help="replace an existing figure")
    plot.set_defaults(func=_cmd_plot, figure="output")

    export = sub.add_parser("export", help="a result file's histories as a tidy CSV table")
    export.add_argument("result", help="a result file written by vbi run (.nc)")
    export.add_argument("-o", "--output", required=True, help="table file (.csv)")
    export.add_argument("--force", action="store_true", help="replace an existing table")
    export.set_defaults(func=_cmd_export)

    keys = sub.add_parser("keys", help="every case key with its unit, allowed values and default")
    keys.add_argument("prefix", nargs="?", help="only keys starting with this (e.g. tyres or vehicle.)")
    keys.add_argument("--json", action="store_true", help="print JSON")
    keys.set_defaults(func=_cmd_keys)

    rough = sub.add_parser("roughness", help="generate an ISO 8608 road profile (NetCDF) and/or plot it")
    rough.add_argument("case", nargs="?", help="take the road section of this case file")
    rough.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override a case value")
    from vbi.case import road_defaults

    defaults = road_defaults()
    rough.add_argument("--class", dest="road_class", help=f"ISO 8608 class A-H (default {defaults['class']})")
    rough.add_argument("--gd-n0", type=float, help="custom Gd(n0) [m^3]")
    rough.add_argument("--seed", type=int, help="random seed (default 0)")
    rough.add_argument("--length", type=float, default=100.0, help="profile length [m] (default 100)")
    rough.add_argument("--start", type=float, default=0.0, help="first position [m] (default 0)")
    rough.add_argument("--tracks", type=int, default=2, help="number of wheel tracks (default 2)")
    rough.add_argument(
        "--track-spacing", type=float, help=f"track spacing [m] (default {defaults['track_spacing']:g})"
    )
    rough.add_argument("--waviness", type=float, help=f"PSD exponent w (default {defaults['waviness']:g})")
    rough.add_argument(
        "--band",
        type=float,
        nargs=2,
        metavar=("N1", "N2"),
        help="cut-offs [cycles/m] (default {:g} {:g})".format(*defaults["band"]),
    )
    rough.add_argument(
        "--coherence", type=float, help=f"rho_r of exp(-rho_r d n) (default {defaults['coherence']:g})"
    )
    rough.add_argument("--dx", type=float, help=f"sample spacing [m] (default {defaults['dx']:g})")
    rough.add_argument("-o", "--output", help="profile file (.nc)")
    rough.add_argument("--plot", help="figure of the profile and its PSD (.png/.pdf)")
    rough.add_argument("--force", action="store_true", help="replace existing output files")
    rough.set_defaults(func=_cmd_roughness, figure="plot")
    return parser


def _positive_count(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"got {value}, expected a count >= 1")
    return value


def _check_output(path: str, force: bool) -> str | None:
    """Why ``path`` cannot take a new result file (``None`` if it can).

    A result is written to a temporary name and renamed over the target, so a target that
    is not a regular file (a device, a symlink, a folder) is refused, an existing result is
    kept unless ``--force``, and the folder must exist and be writable.
    """
    import os

    target = Path(path)
    if target.is_symlink() or (target.exists() and not target.is_file()):
        return f"{path} exists and is not a regular file: refusing to replace it"
    if target.exists() and not force:
        return f"{path} exists: pass --force to replace it"
    folder = target.parent
    if not folder.is_dir():
        return f"{path}: the folder {folder} does not exist"
    if not os.access(folder, os.W_OK):
        return f"{path}: cannot write to the folder {folder}"
    return None


def _check_figure(path: str) -> str | None:
    """Why ``path`` cannot be a figure file (``None`` if it can): matplotlib writes it by its
    extension, so one it does not know is refused before anything runs."""
    from matplotlib.backend_bases import FigureCanvasBase

    extension = Path(path).suffix.lower().lstrip(".")
    formats = FigureCanvasBase.get_supported_filetypes()
    if extension not in formats:
        return f"{path}: a figure is written as one of .{', .'.join(sorted(formats))} (got {extension!r})"
    return None


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``vbi`` console script."""
    from vbi.case import CaseError
    from vbi.motion import MotionError
    from vbi.solver import ContactError, ConvergenceError

    parser = build_parser()
    args = parser.parse_args(argv)
    for option in ("output", "plot"):
        path = getattr(args, option, None)
        problem = _check_output(path, args.force) if path else None
        if path and option == getattr(args, "figure", None):  # the option naming a figure file
            problem = problem or _check_figure(path)
        if problem:
            print(f"error: {problem}", file=sys.stderr)
            return 2
    if (
        getattr(args, "output", None)
        and args.func in (_cmd_run, _cmd_roughness)
        and not args.output.endswith(".nc")
    ):
        print(f"warning: {args.output} does not end in .nc but is written as NetCDF", file=sys.stderr)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted: nothing written", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (vbi keys | head): not an error of ours
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return 0
    except (CaseError, MotionError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except (ConvergenceError, ContactError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except OSError as error:  # writing failed (the folder vanished, a full or read-only disk)
        print(f"error: {error}; nothing written", file=sys.stderr)
        return 1
    except MemoryError as error:
        print(f"error: out of memory ({error or 'no details'}); nothing written", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
