"""Studies and sweeps: a base case, a grid of varied case keys, and what comes out of it.

A study is data (``config/config.yaml``)::

    acceleration:
      base: section4-bridge.yaml              # in the cases directory
      set: {bridge.damping_ratio: 0.025}      # fixed overrides
      vary: {motion.acceleration: [-3.0, -1.5, 0.0, 1.5, 3.0]}
      keep_histories: true                    # per-case NetCDF time histories

:func:`expand` turns it deterministically into a table of cases (grid order = the order of
the ``vary`` keys, last fastest), each with a stable id ``<study>-<index>`` and recorded
values. Grids may be lists, ``{start, stop, num}`` (evenly spaced, inclusive) or
``{first, count}`` (consecutive integers, for seeds). ``road.class`` and ``road.seed`` select
a shared roughness realisation file (one per class and seed); the class ``smooth`` stands
for the smooth road, which has no realisations: one case per combination of the other keys,
at the first ``road.seed`` (the study dataset stays rectangular: there the smooth road's
other realisations are NaN, cases not run, and its peak table has no rows for them). Put
``road.class`` and ``road.seed`` first in ``vary`` so that the cases of a batch share their
profile. Varied keys become named
dimensions: the last key component, except ``motion.speed -> entry_speed`` (``speed`` is
the speed history), ``road.class -> road_class``, ``road.seed -> realisation`` and
``tyres.contact -> contact_model``. A base case may carry a ``vehicles`` list; its entries
are varied by index (``vehicles.1.motion.start_position -> start_position``), and a vehicle
preset by ``vehicle.preset`` (``-> preset``; the cases then differ in their contacts).
A grid value may itself be a list or a mapping (``vary: {bridge.damage: [[], [{start: 12.0,
end: 13.0, stiffness_loss: 0.3}]]}``: whole damage states); the dimension's coordinate is
then the value's position in the list (the values are in the dataset's ``varied`` attribute).

Studies of many passes draw case keys per case (:func:`sample_values`)::

    sample:
      count: 50                               # passes per grid point
      seed: 3                                 # of every draw (numpy PCG64)
      keys:
        motion.speed: {distribution: uniform, low: 8.0, high: 12.0}
        vehicle.body_mass: {distribution: normal, mean: 5000.0, std: 250.0}
        road.seed: {distribution: sequence, first: 1001}       # a new road each pass

The study then has ``count`` passes of each grid point, ``count x (grid points)`` cases in
all, and one dimension ``pass`` instead of the grid's: pass ``n`` is grid point
``n % (grid points)`` (in grid order) in its repetition ``n // (grid points)``, with its own
draws (the ``n``-th of each key). The varied and the drawn values are coordinates along
``pass`` (named as the dimensions would be, but ``road.seed -> road_seed``), so that
``.where(...)`` and ``.groupby(...)`` select passes. Raising ``count`` adds passes and leaves
the earlier ones (their ids and draws) as they were. A drawn ``road.seed`` gives each pass a
road of its own, generated in its run from the case's ``road`` section (ISO 8608, the set or
varied ``road.class``, that seed) rather than a shared realisation file: a new road each pass
shares nothing, and thousands of passes would be thousands of files.

A study with ``signals`` (a drive-by dataset, :func:`pass_signals`) keeps, instead of time
histories, chosen signals of one contact while it is on the deck, sampled at fixed
positions ``x / L`` along it, with the labels of each pass (:data:`PASS_LABELS`) as
coordinates.

:func:`run_batch` runs cases in-process and writes their peak table (and histories or
signals); :func:`aggregate_histories`, :func:`aggregate_peaks` and :func:`aggregate_signals`
combine them into one dataset per study, with the varied parameters as dimensions.
"""

from __future__ import annotations

import functools
import itertools
import json
import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from vbi import io
from vbi.case import CaseError, load_case, parse_yaml, plain_copy, road_defaults
from vbi.io import ModeKind

DIMENSION_NAMES = {
    "motion.speed": "entry_speed",
    "road.class": "road_class",
    "road.seed": "realisation",
    "tyres.contact": "contact_model",  # "contact" is a result dimension
    "measurement.seed": "noise_seed",  # "seed" would be the road's
}

#: Names of the keys that differ as coordinates along ``pass`` (a sampled study): a pass's
#: road is labelled by its seed, not by a realisation index.
PASS_COORDINATE_NAMES = {"road.seed": "road_seed"}


def dimension_name(key: str) -> str:
    """Dimension name of a varied case key."""
    return DIMENSION_NAMES.get(key, key.rsplit(".", 1)[-1])


def pass_coordinate_name(key: str) -> str:
    """Name of the coordinate along ``pass`` of a varied or drawn key of a sampled study."""
    return PASS_COORDINATE_NAMES.get(key, dimension_name(key))


#: The distributions :func:`sample_values` draws from: name -> its parameters.
DISTRIBUTIONS = {
    "normal": ("mean", "std"),  # mean + std * standard normal
    "uniform": ("low", "high"),  # low <= value < high
    "uniform_integer": ("low", "high"),  # integers, low <= value <= high
    "sequence": ("first",),  # first + n for pass n: a new integer each pass (seeds), no draw
}


def sample_values(name: str, sample: dict, size: int) -> dict[str, np.ndarray]:
    """The values of every drawn key of study ``name`` for its ``size`` passes, in pass order.

    Key ``i`` of ``sample["keys"]`` (in the order written) draws from its own generator,
    ``numpy.random.default_rng(numpy.random.SeedSequence(seed, spawn_key=(i,)))`` (PCG64;
    the ``i``-th child of ``SeedSequence(seed)``), all passes at once: pass ``n`` takes the
    ``n``-th draw. A key added after the others, or more passes, leave the earlier draws as
    they were. ``sequence`` draws nothing: pass ``n`` gets ``first + n``.

    Parameters
    ----------
    name : str
        The study (for the error messages).
    sample : dict
        The study's ``sample`` section: ``seed`` (default 0) and ``keys``, case key ->
        ``{distribution, <its parameters>}`` (:data:`DISTRIBUTIONS`).
    size : int
        Number of passes.

    Returns
    -------
    dict
        Case key -> array of ``size`` values (float, or integer for ``uniform_integer`` and
        ``sequence``).
    """
    seed = int(sample.get("seed", 0))
    keys = sample.get("keys") or {}
    if not keys:
        raise CaseError(f"studies.{name}.sample.keys: expected at least one case key to draw")
    values = {}
    for index, (key, spec) in enumerate(keys.items()):
        where = f"studies.{name}.sample.keys.{key}"
        kind = spec.get("distribution") if isinstance(spec, dict) else None
        if kind not in DISTRIBUTIONS:
            raise CaseError(
                f"{where}: got {spec!r}, expected a distribution: one of {', '.join(DISTRIBUTIONS)}"
            )
        wanted = set(DISTRIBUTIONS[kind])
        given = set(spec) - {"distribution"}
        if given != wanted:
            raise CaseError(
                f"{where}: distribution {kind} takes {', '.join(DISTRIBUTIONS[kind])}; got {spec!r}"
            )
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
        if kind == "normal":
            if spec["std"] < 0:
                raise CaseError(f"{where}.std: got {spec['std']!r}, expected a value >= 0")
            values[key] = spec["mean"] + spec["std"] * rng.standard_normal(size)
        elif kind == "uniform":
            if not spec["low"] < spec["high"]:
                raise CaseError(
                    f"{where}: got low {spec['low']!r}, high {spec['high']!r}, expected low < high"
                )
            values[key] = rng.uniform(spec["low"], spec["high"], size)
        elif kind == "uniform_integer":
            low, high = spec["low"], spec["high"]
            if not (isinstance(low, int) and isinstance(high, int) and low <= high):
                raise CaseError(f"{where}: got low {low!r}, high {high!r}, expected integers low <= high")
            values[key] = rng.integers(low, high, size, endpoint=True)
        else:
            if not isinstance(spec["first"], int):
                raise CaseError(f"{where}.first: got {spec['first']!r}, expected an integer")
            values[key] = spec["first"] + np.arange(size)
    return values


def _scalar(value) -> bool:
    return isinstance(value, bool | int | float | str)


def grid_values(key: str, spec) -> list:
    """The values of one varied key (list, ``{start, stop, num}`` or ``{first, count}``)."""
    if isinstance(spec, list):
        values = spec
    elif isinstance(spec, dict) and set(spec) == {"start", "stop", "num"}:
        values = [float(v) for v in np.linspace(spec["start"], spec["stop"], int(spec["num"]))]
    elif isinstance(spec, dict) and set(spec) == {"first", "count"}:
        values = list(range(int(spec["first"]), int(spec["first"]) + int(spec["count"])))
    else:
        raise CaseError(
            f"vary.{key}: got {spec!r}, expected a list, {{start, stop, num}} or {{first, count}}"
        )
    if not values:
        raise CaseError(f"vary.{key}: the grid is empty")
    return values


@dataclass(frozen=True)
class CaseSpec:
    """One case of a study: id, base case file, overrides and its grid coordinates."""

    study: str
    case_id: str
    index: int
    base: str
    overrides: tuple[str, ...]
    coords: dict = field(hash=False)
    road: tuple[str, int] | None = None
    #: Values along the study's dimensions that are not dimensions themselves: a sampled
    #: study's varied and drawn values (coordinates along ``pass``).
    labels: dict = field(default_factory=dict, hash=False)

    def road_file(self, roughness_dir: str) -> str | None:
        """Path of the shared roughness realisation this case rides, if any."""
        return None if self.road is None else road_path(roughness_dir, self.road)


def road_of(road_class, seed) -> tuple[str, int] | None:
    """The shared realisation ``(class, seed)`` a case of this road class and seed rides
    (class A and seed 0 where only the other is given), or ``None`` (smooth, or neither)."""
    if road_class == "smooth" or (road_class is None and seed is None):
        return None
    return str(road_class if road_class is not None else "A"), int(seed if seed is not None else 0)


def road_path(roughness_dir: str, road: tuple[str, int]) -> str:
    """Path of the shared roughness realisation ``road = (class, seed)``."""
    return str(Path(roughness_dir) / f"{road[0]}-{road[1]}.nc")


def _format(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return json.dumps(value) if not isinstance(value, str) else value


class _Layout:
    """Which positions of a study's grid are cases, in grid order (the last varied key fastest),
    found from case indices without listing them.

    Every position of the product of the varied keys' values is a case, except on the smooth
    road: it has no realisations, so where the varied ``road.class`` is ``smooth`` only the first
    varied ``road.seed`` is a case (the others would repeat it). Of the two keys, the values the
    later one (in ``vary`` order) takes then depend on the earlier one's: ``allowed[v]`` are the
    later key's value indices where the earlier key has its ``v``-th value. Case ``i`` lies in
    the block of the earlier key's value whose cumulative size passes ``i``.

    Parameters
    ----------
    shape : tuple of int
        Number of values of each varied key.
    earlier, later : int, optional
        Axes (positions in ``vary``) of the earlier and the later of ``road.class`` and
        ``road.seed``; none: every position is a case.
    allowed : list of list of int
        Per value of the ``earlier`` axis, the value indices of the ``later`` axis that are cases.
    """

    def __init__(self, shape: tuple[int, ...], earlier: int | None = None, later: int | None = None,
                 allowed: Sequence[Sequence[int]] = ()):  # fmt: skip
        self.shape, self.earlier, self.later = shape, earlier, later
        if earlier is None:
            self.size = int(np.prod(shape)) if shape else 1
            return
        self.counts = np.array([len(values) for values in allowed])
        self.allowed = np.zeros((len(allowed), max(self.counts)), dtype=int)
        for value, values in enumerate(allowed):
            self.allowed[value, : len(values)] = values
        self.inner = range(earlier + 1, len(shape))  # the axes after the earlier one
        rest = int(np.prod([shape[axis] for axis in self.inner if axis != later]))
        blocks = self.counts * rest  # the cases of each value of the earlier axis
        self.starts = np.concatenate([[0], np.cumsum(blocks)[:-1]])
        self.block = int(blocks.sum())  # the cases of each position of the axes before it
        self.size = int(np.prod(shape[:earlier])) * self.block

    @classmethod
    def of(cls, name: str, grids: dict[str, list], fixed: dict) -> _Layout:
        """The layout of study ``name``'s ``grids`` (varied key -> values) and ``fixed`` (set) keys."""
        shape = tuple(len(values) for values in grids.values())
        if "road.seed" not in grids:
            return cls(shape)
        classes = grids.get("road.class", [fixed.get("road.class")])
        smooth = [road_class == "smooth" for road_class in classes]
        if all(smooth):
            raise CaseError(
                f"studies.{name}.vary.road.seed: the smooth road has no realisations; vary road.seed "
                "with rough road classes only"
            )
        if not any(smooth):
            return cls(shape)
        keys = list(grids)
        seed_axis, class_axis = keys.index("road.seed"), keys.index("road.class")
        seeds = range(len(grids["road.seed"]))
        if class_axis < seed_axis:  # each class: its seeds (the smooth road: the first)
            return cls(shape, class_axis, seed_axis, [[0] if flat else seeds for flat in smooth])
        rough = [index for index, flat in enumerate(smooth) if not flat]
        classes_of = [range(len(classes)) if seed == 0 else rough for seed in seeds]
        return cls(shape, seed_axis, class_axis, classes_of)  # each seed: its classes (the first: all)

    def _size(self, axis: int, value):
        """Number of values of ``axis`` where the earlier axis has its ``value``-th."""
        return self.counts[value] if axis == self.later else self.shape[axis]

    def positions(self, indices) -> tuple:
        """The grid positions (one index, or index array, per varied key) of the cases ``indices``."""
        indices = np.asarray(indices)
        if self.earlier is None:
            return np.unravel_index(indices, self.shape) if self.shape else ()
        outer, within = np.divmod(indices, self.block)
        value = np.searchsorted(self.starts, within, side="right") - 1
        rest, inner = within - self.starts[value], {}
        for axis in reversed(self.inner):
            rest, inner[axis] = np.divmod(rest, self._size(axis, value))
        inner[self.later] = self.allowed[value, inner[self.later]]
        before = np.unravel_index(outer, self.shape[: self.earlier]) if self.earlier else ()
        return (*before, value, *(inner[axis] for axis in self.inner))

    def index(self, position: tuple[int, ...]) -> int:
        """The case index of a grid ``position`` that is a case."""
        if self.earlier is None:
            return int(np.ravel_multi_index(position, self.shape)) if self.shape else 0
        value = position[self.earlier]
        (rank,) = np.flatnonzero(self.allowed[value, : self.counts[value]] == position[self.later])
        rest = 0
        for axis in self.inner:
            rest = rest * self._size(axis, value) + (rank if axis == self.later else position[axis])
        before = position[: self.earlier]
        outer = np.ravel_multi_index(before, self.shape[: self.earlier]) if before else 0
        return int(outer * self.block + self.starts[value] + rest)

    def first_with(self, axis: int, value: int) -> int:
        """The index of the first case whose value on ``axis`` is its ``value``-th."""
        position = [0] * len(self.shape)
        position[axis] = value
        if self.earlier is not None and axis == self.later:  # the first earlier value allowing it
            position[self.earlier] = next(
                v for v in range(self.shape[self.earlier]) if value in self.allowed[v, : self.counts[v]]
            )
        elif self.earlier is not None:
            position[self.later] = self.allowed[position[self.earlier], 0]
        return self.index(tuple(position))


class Grid(Sequence):
    """The cases of a study as a sequence that builds each case only when asked for.

    ``grid[i]`` is case ``i`` in grid order (the last ``vary`` key fastest, the smooth road at
    its first seed only: :class:`_Layout`; with ``sample``, pass ``i``: grid point
    ``i % points`` in repetition ``i // points``) from its grid coordinates and draws alone,
    so a sweep of a million cases is planned and batched without building its cases, and a
    batch builds only its own. ``list(grid)`` is :func:`expand`.
    """

    def __init__(self, name: str, spec: dict, cases_dir: str):
        self.name = name
        self.set = dict(spec.get("set") or {})
        self.grids = {key: grid_values(key, values) for key, values in (spec.get("vary") or {}).items()}
        # a grid of lists or mappings (whole damage states) is labelled by position
        self.indexed = {key for key, values in self.grids.items() if not all(map(_scalar, values))}
        self.fixed = tuple(f"{key}={_format(value)}" for key, value in self.set.items())
        self.base = str(Path(cases_dir) / spec["base"])
        self.layout = _Layout.of(name, self.grids, self.set)
        self.points = self.layout.size  # the grid points that are cases (the smooth road once)
        self.sample = spec.get("sample")
        self.count = int(self.sample["count"]) if self.sample else 1
        self.size = self.points * self.count
        self.draws = sample_values(name, self.sample, self.size) if self.sample else {}
        if "road.class" in self.draws:
            raise CaseError(f"studies.{name}.sample.keys.road.class: vary the road class; it is not drawn")
        self.own_roads = "road.seed" in self.draws  # each pass generates its road in its run
        both = sorted(set(self.grids) & set(self.draws))
        if both:
            raise CaseError(f"studies.{name}: {', '.join(both)} both varied and drawn (sample); give it once")
        if self.sample:
            names = {"pass": "the pass number"}
            for key in [*self.grids, *self.draws]:
                other = names.setdefault(pass_coordinate_name(key), key)
                if other != key:
                    raise CaseError(
                        f"studies.{name}: {other} and {key} would both be the coordinate "
                        f"{pass_coordinate_name(key)!r} along pass"
                    )
        self.width = max(4, len(str(self.size - 1)))  # ids sort in grid order however large the study

    def __len__(self) -> int:
        return self.size

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self._case(i) for i in range(*index.indices(self.size))]
        if not -self.size <= index < self.size:
            raise IndexError(f"study {self.name} has {self.size} cases, no case {index}")
        return self._case(index % self.size)

    def _case(self, index: int) -> CaseSpec:
        position = self.layout.positions(index % self.points)
        point = {key: values[i] for (key, values), i in zip(self.grids.items(), position, strict=True)}
        drawn = {key: values[index].item() for key, values in self.draws.items()}
        assigned = {**point, **drawn}
        road_class = assigned.get("road.class", self.set.get("road.class"))
        seed = assigned.get("road.seed", self.set.get("road.seed"))
        overrides = [o for o in self.fixed if not o.startswith(("road.class=", "road.seed="))]
        overrides += [
            f"{k}={_format(v)}" for k, v in assigned.items() if k not in ("road.class", "road.seed")
        ]
        road = road_of(road_class, seed)
        if road_class == "smooth":
            overrides.append("road.profile=smooth")
        elif self.own_roads:  # a new road each pass: its run generates it, no file is shared
            overrides += ["road.profile=iso8608", f"road.seed={seed}"]
            overrides += [f"road.class={road_class}"] if road_class is not None else []
            road = None
        labelled = {key: int(i) if key in self.indexed else point[key]
                    for key, i in zip(self.grids, position, strict=True)}  # fmt: skip
        if self.sample:
            coords = {"pass": index}
            labels = {pass_coordinate_name(k): v for k, v in {**labelled, **drawn}.items()}
        else:
            coords, labels = {dimension_name(k): v for k, v in labelled.items()}, {}
        case_id = f"{self.name}-{index:0{self.width}d}"
        return CaseSpec(self.name, case_id, index, self.base, tuple(overrides), coords, road, labels)

    def _values_at(self, key: str, indices: np.ndarray) -> np.ndarray:
        """The values of case key ``key`` at the case ``indices`` (varied or set)."""
        if key in self.grids:
            position = self.layout.positions(indices % self.points)[list(self.grids).index(key)]
            return np.asarray(self.grids[key], dtype=object)[position]
        return np.full(indices.size, self.set.get(key), dtype=object)

    def road_files(self, roughness_dir: str, cases: range | None = None) -> list[str]:
        """The shared roughness realisations the study (or its ``cases``, a range of case
        indices) rides, one per (class, seed), from the grid coordinates alone; none where
        the road's seed is drawn (each pass generates its own road)."""
        if self.own_roads:
            return []
        if cases is None:
            classes = self.grids.get("road.class", [self.set.get("road.class")])
            seeds = self.grids.get("road.seed", [self.set.get("road.seed")])
            pairs = set(itertools.product(classes, seeds))
        else:
            indices = np.arange(cases.start, min(cases.stop, self.size))
            classes, seeds = (self._values_at(key, indices) for key in ("road.class", "road.seed"))
            pairs = set(zip(classes, seeds, strict=True))
        roads = {road_of(road_class, seed) for road_class, seed in pairs} - {None}
        return sorted(road_path(roughness_dir, road) for road in roads)

    def coordinate_attrs(self) -> dict[str, dict[str, str]]:
        """CF attributes of the coordinates a sampled study adds along ``pass``."""
        if not self.sample:
            return {}
        attrs = {
            "pass": {
                "units": "1",
                "long_name": "pass (one crossing) of the study",
                "comment": f"pass n is grid point n % {self.points} (in grid order) in repetition "
                f"n // {self.points}, with the n-th draw of each sampled key",
            }
        }
        for key in self.grids:
            if key in self.indexed:
                words, units = "position in the study's vary list of", {"units": "1"}
            else:
                words, units = "varied", _key_units(key)
            attrs[pass_coordinate_name(key)] = {"long_name": f"{words} {key}", **units}
        for key, spec in self.sample["keys"].items():
            parameters = ", ".join(f"{name} {spec[name]:g}" for name in DISTRIBUTIONS[spec["distribution"]])
            attrs[pass_coordinate_name(key)] = {
                "long_name": f"{key} of the pass (drawn: {spec['distribution']}, {parameters})",
                **_key_units(key),
            }
        return {name: {**PASS_LABELS[name].attrs, **value} if name in PASS_LABELS else value
                for name, value in attrs.items()}  # fmt: skip

    def batch(self, index: int, batch_size: int) -> list[CaseSpec]:
        """The cases of batch ``index`` (consecutive cases, ``batch_size`` a batch)."""
        return self[index * batch_size : (index + 1) * batch_size]

    def batch_road_files(self, roughness_dir: str, index: int, batch_size: int) -> list[str]:
        """The roughness realisations batch ``index`` rides (no case is built)."""
        return self.road_files(roughness_dir, range(index * batch_size, (index + 1) * batch_size))

    def batch_count(self, batch_size: int) -> int:
        """Number of batches of ``batch_size`` cases."""
        return -(-self.size // batch_size)


def _key_units(key: str) -> dict[str, str]:
    """The units of a case key (``vehicles.1.motion.start_position``, ``bridge.damage.0.start``),
    from its description in the case schema (:func:`vbi.case.keys`): ``1`` for a key whose
    description gives none (counts, seeds, flags, names); none for a key the schema does not know."""
    units = _case_key_units()
    listed = re.sub(r"\.\d+(?=\.|$)", "[]", key)  # list items are one key of the schema
    found = units.get(listed) or units.get(listed.removesuffix("[]"))
    return {"units": found} if found else {}


#: A unit as the case schema's descriptions write it, in brackets: ``[m/s^2]``, ``[N s/m]``, ``[1]``.
_SCHEMA_UNIT = re.compile(r"\[((?:[A-Za-z]+(?:\^\d+)?|1)(?:[ /][A-Za-z]+(?:\^\d+)?)*)\]")


@functools.cache
def _case_key_units() -> dict[str, str]:
    """Every key of the case schema -> its units in UDUNITS spelling (``m s-2``, ``N s m-1``)."""
    from vbi.case import keys

    units: dict[str, str] = {}
    for entry in keys():
        found = _SCHEMA_UNIT.search(entry.get("description", ""))
        units.setdefault(entry["key"].split(" (", 1)[0], _udunits(found.group(1)) if found else "1")
    return units


def _udunits(unit: str) -> str:
    """``m/s^2`` -> ``m s-2``, ``kg m^2`` -> ``kg m2``, ``cycles/m`` -> ``m-1``, ``1`` -> ``1``."""
    numerator, _, denominator = unit.partition("/")

    def power(token: str, sign: int) -> str:
        base, _, exponent = token.partition("^")
        exponent = sign * int(exponent or 1)
        return base if exponent == 1 else f"{base}{exponent}"

    parts = [power(token, 1) for token in numerator.split() if token not in ("1", "cycles")]
    return " ".join(parts + [power(token, -1) for token in denominator.split()]) or "1"


#: The columns of every peak table besides the varied keys and the peaks: units, long_name.
_CASE_COLUMN_UNITS = {
    "case_id": ("1", "case id: the study's name and the case's index in grid order"),
    "warnings": ("1", "warnings the case raised, '; '-separated (none: none)"),
}


def peaks_units(grid: Grid, columns: Sequence[str]) -> pd.DataFrame:
    """The units of the columns of a study's peak table (``<study>_peaks.csv``).

    Parameters
    ----------
    grid : Grid
        The study.
    columns : sequence of str
        The table's columns.

    Returns
    -------
    pandas.DataFrame
        One row per column, in their order: ``column``, ``units`` (UDUNITS; ``1`` for
        dimensionless values, flags, counts and text) and ``long_name``: the registry's for the
        peaks (:data:`vbi.io.PEAK_VARIABLES`), the case key's (:func:`_key_units`) for a varied
        or drawn key.
    """
    known = dict(_CASE_COLUMN_UNITS)
    known.update({name: (variable.units, variable.long_name) for name, variable in io.PEAK_VARIABLES.items()})
    if grid.sample:  # the coordinates along pass
        known.update({name: (attrs.get("units", "1"), attrs["long_name"])
                      for name, attrs in grid.coordinate_attrs().items()})  # fmt: skip
    else:  # the grid's dimensions
        for key in grid.grids:
            if key in grid.indexed:
                known[dimension_name(key)] = ("1", f"position in the study's vary list of {key}")
            else:
                known[dimension_name(key)] = (_key_units(key).get("units", "1"), f"varied {key}")
    unknown = [column for column in columns if column not in known]
    if unknown:
        raise ValueError(f"study {grid.name}: peak table columns {unknown} have no units")
    rows = [(column, *known[column]) for column in columns]
    return pd.DataFrame(rows, columns=["column", "units", "long_name"])


def write_peaks_units(config: dict, name: str, peaks_path: str | os.PathLike, units_path: str | os.PathLike):
    """Write ``<study>_peaks_units.csv`` beside study ``name``'s peak table ``peaks_path``: the
    units of each of its columns (:func:`peaks_units`), so that the table stays one header row."""
    grid = Grid(name, config["studies"][name], config["cases_dir"])
    units = peaks_units(grid, list(pd.read_csv(peaks_path, nrows=0).columns))
    io.write_text(units.to_csv(index=False), units_path)
    return units


def expand(name: str, spec: dict, cases_dir: str) -> list[CaseSpec]:
    """The table of cases of study ``name`` (deterministic, stable ids): ``list(Grid(...))``."""
    return list(Grid(name, spec, cases_dir))


def batches(cases: list[CaseSpec], batch_size: int) -> list[list[CaseSpec]]:
    """Cases grouped into consecutive batches of ``batch_size``."""
    return [cases[i : i + batch_size] for i in range(0, len(cases), batch_size)]


def case_of(spec: CaseSpec, roughness_dir: str) -> dict:
    """The validated case of a study entry (its road file, if any, in ``roughness_dir``)."""
    raw = plain_copy(_base_case(spec.base, Path(spec.base).stat().st_mtime_ns))
    road_file = spec.road_file(roughness_dir)
    if road_file is not None:
        approach = (raw.get("road") or {}).get("approach_length", 0.0)
        raw["road"] = {"profile": "file", "path": str(Path(road_file).resolve()), "approach_length": approach}
    return load_case(raw, list(spec.overrides))


@functools.lru_cache(maxsize=16)
def _base_case(path: str, modified: int) -> dict:
    """A base case file parsed once per batch (keyed by its mtime too); relative road paths resolved."""
    case = parse_yaml(Path(path).read_text(), path)
    road = case.get("road") if isinstance(case, dict) else None
    if isinstance(road, dict) and road.get("profile") == "file" and "path" in road:
        road["path"] = str((Path(path).resolve().parent / road["path"]).resolve())
    return case


def peaks(result) -> dict:
    """The peak quantities of one result (see :data:`vbi.io.PEAK_VARIABLES`).

    ``result`` is a result dataset or a :class:`vbi.simulation.Run`.
    """
    data, attrs = (
        (result.data, result.attrs)
        if hasattr(result, "data") and isinstance(result.data, dict)
        else (
            result,
            result.attrs,
        )
    )

    def values(name):
        return np.asarray(data[name], dtype=float)

    on_deck = np.asarray(data["on_deck"], dtype=bool)
    ratio = np.where(on_deck, values("contact_force") / values("static_contact_force"), np.nan)
    body = values("body_acceleration")
    reaction = values("hinge_horizontal_reaction")
    peak_mid = float(np.abs(values("midspan_displacement")).max())
    # np.fmax/np.fmin.reduce are np.nanmax/np.nanmin without their checks (a sweep's cost per case)
    return {
        "max_abs_midspan_displacement": peak_mid,
        "dynamic_amplification": peak_mid / attrs["static_midspan_deflection"],
        "max_abs_midspan_acceleration": float(np.abs(values("midspan_acceleration")).max()),
        "max_abs_body_acceleration": (
            float(np.fmax.reduce(np.abs(body), axis=None)) if np.isfinite(body).any() else np.nan
        ),
        "max_hinge_reaction": float(reaction.max()),
        "min_hinge_reaction": float(reaction.min()),
        "min_contact_load_ratio": float(np.fmin.reduce(ratio, axis=None))
        if np.isfinite(ratio).any()
        else np.nan,
        "any_lift_off": attrs["lift_off"] != "none",
        "max_airborne_time": float(np.asarray(attrs["airborne_time"]).max()),
        "any_saturation": bool(np.asarray(data["saturated"]).any()),
        "first_bending_frequency": _first_bending_frequency(attrs),
    }


def _first_bending_frequency(attrs: dict) -> float:
    kinds = attrs["natural_frequency_kinds"]
    kinds = json.loads(kinds) if isinstance(kinds, str) else list(kinds)
    return float(np.asarray(attrs["natural_frequencies"])[kinds.index(ModeKind.BENDING)])


#: The columns of a peak table besides the varied parameters and the peaks: the case id and
#: the warnings the case raised (text, ``; ``-separated; ``none`` when there were none).
CASE_COLUMNS = ("case_id", "warnings")


def _messages(caught: list) -> list[str]:
    """The distinct messages of the warnings a run raised (:func:`vbi.simulation.run_many`), in order."""
    return list(dict.fromkeys(str(warning.message) for warning in caught))


def simulate_many(cases: Sequence, histories: bool = True):
    """Run many cases in this process; the results in input order.

    Parameters
    ----------
    cases : sequence of dict or path
        Cases (validated or not) or case files; each is validated first, so a bad case
        fails the call before anything runs.
    histories : bool
        ``True``: return the result datasets, each exactly what :func:`vbi.simulate` returns
        for its case (its warnings are shown as that would show them). ``False``: return a
        ``pandas.DataFrame`` of the peak columns of a study's ``<study>_peaks.csv``
        (:func:`peaks`), one row per case, with a ``warnings`` column (the warnings the case
        raised, ``; ``-separated, ``none`` if none), without building a dataset per case.

    Cases that share a deck and a time step run together through the batched ensemble kernel
    (:func:`vbi.simulation.run_many`, :mod:`vbi.ensemble`: ``direct`` cases, eight at a time,
    the cases along the kernel's inner axis), the others one by one; the numbers are the same
    bit for bit as one :func:`vbi.simulate` each. They also share the deck's factored systems
    and modes (:func:`vbi.simulation.prepare_bridge`), and cases that share vehicles share
    their models (:func:`vbi.traffic.traffic_from_case`). Without
    histories each run computes only what the peak table reads
    (:func:`vbi.simulation.finish_run` with ``peaks_only``), the same numbers, and the cases
    run in :func:`vbi.simulation.fastest_order` (the rows stay in input order).
    """
    from vbi.simulation import run_many, run_many_positioned, show  # the solvers (numba): not for tables

    validated = [load_case(case) for case in cases]
    if histories:
        datasets = []
        for run, caught in run_many(validated):
            show(caught)
            datasets.append(run.to_dataset())
        return datasets
    rows: list = [None] * len(validated)
    for position, run, caught in run_many_positioned(validated, peaks_only=True):
        rows[position] = {**peaks(run), "warnings": "; ".join(_messages(caught)) or "none"}
    return pd.DataFrame(rows)


#: The labels of each pass of a study with ``signals`` (a drive-by dataset), read from the
#: case that ran (:func:`pass_labels`), and the coordinates of its signals (:func:`pass_signals`):
#: entries of the registry, :data:`vbi.io.PASS_LABELS` and :data:`vbi.io.SIGNAL_COORDINATES`.
PASS_LABELS = io.PASS_LABELS
SIGNAL_COORDINATES = io.SIGNAL_COORDINATES


def pass_labels(case: dict, spec: CaseSpec) -> dict:
    """The labels (:data:`PASS_LABELS`) of one pass, from its validated ``case`` and its
    shared road (``spec.road``): what ran, whatever the study varied or drew.

    A case with more than one damaged zone (``stiffness_loss > 0``) is refused: the labels
    describe one.
    """
    from vbi.bridge import deck_length
    from vbi.traffic import entries

    zones = [zone for zone in case["bridge"].get("damage") or () if zone["stiffness_loss"] > 0.0]
    if len(zones) > 1:
        raise CaseError(f"{spec.case_id}: {len(zones)} damaged zones; a drive-by pass's labels describe one")
    (zone,) = zones or [{"start": np.nan, "end": np.nan, "stiffness_loss": 0.0}]
    speeds = {entry["motion"]["speed"] for entry in entries(case)}
    if len(speeds) != 1:
        raise CaseError(f"{spec.case_id}: vehicles entering at {sorted(speeds)} m/s; a pass has one speed")
    road, measurement = case["road"], case.get("measurement")
    if spec.road is not None:
        road_class, road_seed = spec.road
    elif road["profile"] == "iso8608":
        road_class, road_seed = road["class"] if road["gd_n0"] is None else "custom", road["seed"]
    else:
        road_class, road_seed = road["profile"], -1  # smooth, or a profile file of its own
    return {
        "damage_location": (zone["start"] + zone["end"]) / 2 / deck_length(case["bridge"]),
        "damage_length": 0.0 if not zones else zone["end"] - zone["start"],
        "damage_severity": zone["stiffness_loss"],
        "entry_speed": speeds.pop(),
        "road_class": road_class,
        "road_seed": road_seed,
        "noise_seed": -1 if measurement is None else measurement["seed"],
    }


def pass_signals(run, signals: dict) -> dict[str, np.ndarray]:
    """The drive-by signals of one run at fixed positions along the deck.

    Parameters
    ----------
    run : vbi.simulation.Run
        The run of one case with one vehicle.
    signals : dict
        A study's ``signals`` section: ``variables`` (result variables on ``time`` or on
        ``time`` and ``contact``), ``positions`` (the number ``n`` of positions) and
        ``contact`` (the contact's label; default: the first contact).

    Returns
    -------
    dict
        Each variable, and ``sample_time`` [s], at the ``n`` positions ``x / L = (i + 1/2) / n``:
        the value of the time step at which the contact, on the deck, is nearest to each
        (:data:`SIGNAL_COORDINATES`).
    """
    data = run.data
    labels = [str(label) for label in data["contact_label"]]
    contact = labels.index(signals["contact"]) if signals.get("contact") else 0
    on = np.flatnonzero(np.asarray(data["on_deck"])[:, contact])
    along = np.asarray(data["contact_position"])[on, contact] / run.attrs["deck_length"]
    grid = (np.arange(signals["positions"]) + 0.5) / signals["positions"]
    order = np.argsort(along, kind="stable")
    ahead = np.clip(np.searchsorted(along[order], grid), 1, order.size - 1)  # the steps either side
    closer = np.abs(along[order][ahead] - grid) < np.abs(grid - along[order][ahead - 1])
    nearest = on[order[np.where(closer, ahead, ahead - 1)]]
    out = {"sample_time": np.asarray(data["time"])[nearest]}
    for name in signals["variables"]:
        values = np.asarray(data[name], dtype=float)
        if io.RESULT_VARIABLES[name].dims == ("time", "contact"):
            values = values[:, contact]
        elif values.ndim != 1:
            raise ValueError(f"{name}: one value per time step expected (a case with one vehicle)")
        out[name] = values[nearest]
    return out


def _signals_dataset(
    cases: list[CaseSpec], rows: list[dict], labels: list[dict], signals: dict
) -> xr.Dataset:
    """One batch's signals and labels on (``case``, ``position``), for :func:`aggregate_signals`."""
    data_vars = {
        name: (("case", "position"), np.array([row[name] for row in rows], dtype=np.float32))
        for name in rows[0]
    }
    coords = {
        "case_id": ("case", [spec.case_id for spec in cases]),
        "position": (np.arange(signals["positions"]) + 0.5) / signals["positions"],
        **{name: ("case", [label[name] for label in labels]) for name in labels[0]},
    }
    return xr.Dataset(data_vars, coords=coords)


def run_batch(
    cases: list[CaseSpec],
    roughness_dir: str,
    peaks_path: str,
    history_paths: list[str] | None = None,
    signals: dict | None = None,
    signals_path: str | None = None,
) -> pd.DataFrame:
    """Run ``cases`` in this process; write their peak table and, if given, their histories
    or the batch's drive-by ``signals`` (a study's ``signals`` section, :func:`pass_signals`,
    with each pass's :func:`pass_labels`) to ``signals_path``.

    Every file is written atomically. The warnings a case raises (lift-off, saturation, a
    wheel off its road track, a run not converged) are written to standard error (a job's
    log), one line each with the case id, and kept in the table's ``warnings`` column
    (``none`` when there were none), beside the ``any_*`` flags. The cases run through
    :func:`vbi.simulation.run_many`: those on one deck and time step in the batched kernel.
    Without histories or signals they run in :func:`vbi.simulation.fastest_order` (their log
    lines come in that order); the table keeps the order of ``cases``.
    """
    from vbi.simulation import run_many_positioned

    signal_rows, labels = [], []
    built = [case_of(spec, roughness_dir) for spec in cases]
    rows: list = [None] * len(built)  # in the order of cases, whatever the order run
    peaks_only = history_paths is None and signals is None
    for position, result, caught in run_many_positioned(built, peaks_only):
        spec, case = cases[position], built[position]
        messages = _messages(caught)
        for message in messages:
            print(f"{spec.case_id}: warning: {message}", file=sys.stderr)
        if history_paths is not None:
            io.write_dataset(result.to_dataset(), history_paths[position])
        if signals is not None:
            signal_rows.append(pass_signals(result, signals))
            labels.append(pass_labels(case, spec))
        rows[position] = {
            "case_id": spec.case_id,
            **spec.coords,
            **spec.labels,
            **peaks(result),
            "warnings": "; ".join(messages) or "none",
        }
    table = pd.DataFrame(rows)
    if signals is not None:
        io.write_dataset(_signals_dataset(cases, signal_rows, labels, signals), signals_path)
    io.write_text(table.to_csv(index=False), peaks_path)
    return table


def _dims(cases: list[CaseSpec]) -> dict[str, list]:
    """The study's dimensions and their values, in the order the cases first give them."""
    dims: dict[str, dict] = {}
    for spec in cases:
        for key, value in spec.coords.items():
            dims.setdefault(key, {})[value] = None
    return {key: list(values) for key, values in dims.items()}


def _dimension_attrs(cases: list[CaseSpec], dimension: str) -> dict[str, str]:
    """Units and long_name of a study dimension, from the case key it varies (the first case's
    override of that name, or the road's class and seed), so that the dataset alone says what
    its axes are; a key varied over values without order (mappings, lists) is indexed."""
    if dimension == "realisation":
        return {"units": "1", "long_name": "index of the road realisation (its seed: coordinate seed)"}
    keys = {"road_class": "road.class"}
    values = {}
    for override in cases[0].overrides:
        key, _, value = override.partition("=")
        if dimension_name(key) == dimension:
            keys[dimension], values[dimension] = key, value
    key = keys.get(dimension)
    if key is None:
        return {}
    if dimension in values and values[dimension] != _format(cases[0].coords[dimension]):
        return {"units": "1", "long_name": f"position in the study's vary list of {key}"}
    return {"units": _key_units(key).get("units", "1"), "long_name": f"varied {key}"}


def _coordinates(cases: list[CaseSpec]) -> dict[str, np.ndarray]:
    dims = _dims(cases)
    coords = {}
    for key, values in dims.items():
        attrs = _dimension_attrs(cases, key)
        if key == "realisation":
            coords[key] = (key, np.arange(len(values)), attrs)
            coords["seed"] = (key, np.asarray(values), dict(io.VARIABLES["road_seed"].attrs))
        else:
            coords[key] = (key, np.asarray(values), attrs)
    where = _indexer(dims)
    for name in dict.fromkeys(name for spec in cases for name in spec.labels):
        values = np.asarray([spec.labels[name] for spec in cases])
        array = np.empty(tuple(len(v) for v in dims.values()), dtype=values.dtype)
        for spec, value in zip(cases, values, strict=True):
            array[where(spec)] = value
        coords[name] = (tuple(dims), array)
    return coords


def _indexer(dims: dict[str, list]):
    """``position(spec)``: the index of a case on the study's dimensions ``dims``."""
    lookup = {key: {value: i for i, value in enumerate(values)} for key, values in dims.items()}
    return lambda spec: tuple(lookup[key][spec.coords[key]] for key in dims)


def aggregate_peaks(cases: list[CaseSpec], tables: list[str | os.PathLike], attrs: dict) -> xr.Dataset:
    """Peak quantities of a study or sweep on its grid dimensions, and the ``warnings`` each case
    raised: the peak tables, read one at a time, indexed by each case's grid coordinates
    (``DataFrame.set_index(dims).to_xarray()``), each dimension's values in the order the cases
    give them; NaN (warnings: empty) where no case ran."""
    dims = _dims(cases)
    names = list(io.PEAK_VARIABLES)
    columns = [*names, "warnings"]
    coords_of = {spec.case_id: spec.coords for spec in cases}
    frames = []
    for table in tables:
        frame = pd.read_csv(table, usecols=["case_id", *columns], dtype={"warnings": str})
        grid = pd.DataFrame([coords_of[case_id] for case_id in frame.case_id], columns=list(dims))
        frames.append(pd.concat([grid, frame[names].astype(float), frame["warnings"]], axis=1))
    peaks = pd.concat(frames, ignore_index=True)
    if dims:
        dataset = peaks.set_index(list(dims)).to_xarray().reindex(dims)  # to_xarray sorts each index
        ran = dataset["warnings"].notnull()  # a grid point no case ran: not run, not "none"
        dataset["warnings"] = dataset["warnings"].where(ran, "").astype(str)
    else:
        dataset = xr.Dataset({name: ((), peaks[name].iloc[0]) for name in columns})
    dataset = dataset.assign_coords(_coordinates(cases))
    for name in columns:
        dataset[name].attrs = io.VARIABLES[name].attrs
    dataset.attrs = io.standard_attributes(dict(attrs))
    return dataset


def aggregate_signals(cases: list[CaseSpec], files: list[str | os.PathLike], attrs: dict) -> xr.Dataset:
    """The drive-by signals of a study (:func:`run_batch` with ``signals``), read batch by
    batch, on the study's dimensions and ``position``, with each pass's labels
    (:data:`PASS_LABELS`) as coordinates; the signals keep their result variables' names,
    units and ``long_name`` (float32: far finer than the measurement noise)."""
    dims = _dims(cases)
    shape = tuple(len(v) for v in dims.values())
    by_id = {spec.case_id: spec for spec in cases}
    where = _indexer(dims)
    arrays: dict[str, np.ndarray] = {}
    labels: dict[str, dict] = {name: {} for name in PASS_LABELS}
    for path in files:
        with xr.open_dataset(path) as batch:
            batch = batch.load()
        position = batch.position
        at = [where(by_id[str(case_id)]) for case_id in batch.case_id.values]
        for name, var in batch.data_vars.items():
            array = arrays.setdefault(name, np.full(shape + (position.size,), np.nan, dtype=np.float32))
            for index, row in zip(at, var.values, strict=True):
                array[index] = row
        for name, values in labels.items():
            values.update(zip(at, batch[name].values.tolist(), strict=True))
    grid = tuple(dims)
    data_vars = {
        name: (grid + ("position",), values, io.RESULT_VARIABLES[name].attrs)
        for name, values in arrays.items()
        if name != "sample_time"
    }
    coords = {
        **_coordinates(cases),
        "position": ("position", position.values, SIGNAL_COORDINATES["position"].attrs),
        "sample_time": (grid + ("position",), arrays["sample_time"], SIGNAL_COORDINATES["sample_time"].attrs),
    }
    for name, values in labels.items():
        array = np.asarray(list(values.values()))
        placed = np.empty(shape, dtype=array.dtype)
        for index, value in zip(values, array, strict=True):
            placed[index] = value
        coords[name] = (grid, placed, PASS_LABELS[name].attrs)
    return xr.Dataset(data_vars, coords=coords, attrs=io.standard_attributes(dict(attrs)))


def aggregate_histories(cases: list[CaseSpec], files: list[str | os.PathLike], attrs: dict) -> xr.Dataset:
    """Time histories of a study on its grid dimensions (NaN where a case has ended).

    Cases are read one at a time; ``time`` is the union of their grids (one time step),
    and ``x_front``/``x_over_L`` become per-case variables. Cases may differ in their contacts
    (a study that varies ``vehicle.preset``): ``contact`` is then as long as the most any case
    has, the variables on it are NaN beyond a case's own contacts, and ``contact_label``,
    ``contact_vehicle`` and ``static_contact_force`` are per case too (``""`` and NaN beyond
    its contacts). The cases must share their vehicles' labels (``vehicle_label``). Each case's
    :data:`CASE_PROPERTIES` (deck length, wheelbases, friction limits, the bridge's and the
    vehicles' natural frequencies, the first lift-off and saturation) are kept beside its
    histories, so that what reads the dataset need not rebuild the models.
    """
    dims = _dims(cases)
    shape = tuple(len(v) for v in dims.values())
    results = []
    times = []
    contacts = []
    for path in files:
        case_time, labels = _grid_and_contacts(path)
        times.append(case_time)
        contacts.append(labels)
    dt = min(float(np.min(np.diff(t))) for t in times)
    start = min(t[0] for t in times)
    stop = max(t[-1] for t in times)
    time = start + dt * np.arange(int(round((stop - start) / dt)) + 1)
    sizes = {"time": time.size, "contact": max(len(labels) for labels in contacts)}
    per_case = (
        {"contact_label", "contact_vehicle", "static_contact_force"} if len(set(contacts)) > 1 else set()
    )
    template = None
    per_var: dict[str, np.ndarray] = {}
    properties: list[tuple[tuple, dict]] = []
    position_of = _indexer(dims)
    for spec, path in zip(cases, files, strict=True):
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        offset = int(round((ds.time.values[0] - start) / dt))
        where = position_of(spec)
        if template is None:
            template = ds
            for name, var in ds.variables.items():
                if name != "time" and ("time" in var.dims or name in per_case):
                    size = shape + tuple(
                        sizes.get(dim, n) for dim, n in zip(var.dims, var.shape, strict=True)
                    )
                    text = var.dtype.kind in "USO"
                    per_var[name] = np.full(size, "" if text else np.nan, dtype=object if text else float)
        _check_same_vehicles(spec, ds, template)
        properties.append((where, _case_properties(ds)))
        for name, array in per_var.items():
            values = ds[name].values
            first = (slice(offset, offset + values.shape[0]),) if "time" in ds[name].dims else ()
            rest = tuple(slice(0, n) for n in values.shape[len(first) :])
            array[where + first + rest] = values if array.dtype.kind == "O" else values.astype(float)
        results.append(ds.attrs.get("case"))
    grid = tuple(dims)
    data_vars = {}
    coords = _coordinates(cases)
    for name, values in per_var.items():
        var = template[name]
        target = coords if name in per_case and name in template.coords else data_vars  # per-case labels
        target[name] = (grid + var.dims, values, dict(var.attrs))
    coords["time"] = ("time", time, dict(template.time.attrs))
    for name, coord in template.coords.items():
        if "time" not in coord.dims and name not in per_case:  # contact, section and support labels
            coords[name] = coord.variable
    if "static_contact_force" not in per_case:
        data_vars["static_contact_force"] = template.static_contact_force
    data_vars.update(_placed_properties(properties, shape, grid, "vehicle" in template.dims))
    merged_attrs = dict(attrs)
    merged_attrs["cases"] = json.dumps([json.loads(c) for c in results])
    return xr.Dataset(data_vars, coords=coords, attrs=io.standard_attributes(merged_attrs))


def _grid_and_contacts(path: str | os.PathLike) -> tuple[np.ndarray, tuple[str, ...]]:
    """A case file's ``time`` [s] and ``contact_label``, read with netCDF4 alone: the first of
    :func:`aggregate_histories`' two passes over a study's files needs nothing else (opening
    the file with xarray took twice as long)."""
    import netCDF4

    with netCDF4.Dataset(path) as nc:
        nc.set_auto_mask(False)
        return np.asarray(nc["time"][:], dtype=float), tuple(str(label) for label in nc["contact_label"][:])


#: What the figures and tables read of each case that its histories do not hold per case,
#: kept on the study's dimensions by :func:`aggregate_histories`: name -> dims (after the
#: study's; those of :data:`PER_VEHICLE_PROPERTIES` gain ``vehicle`` last with several
#: vehicles), units, long_name, comment.
CASE_PROPERTIES: dict[str, io.Variable] = io.CASE_PROPERTIES

#: The :data:`CASE_PROPERTIES` of each vehicle of a case (on ``vehicle`` with several).
PER_VEHICLE_PROPERTIES = ("wheelbase", "friction_limit_acceleration", "friction_limit_braking",
                          "vehicle_frequency")  # fmt: skip


def _first_time(mask: np.ndarray, time: np.ndarray) -> float:
    """The first time at which any contact of ``mask`` (time, contact) is set; NaN if never."""
    steps = np.flatnonzero(mask.any(axis=1))
    return float(time[steps[0]]) if steps.size else np.nan


def _case_properties(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """:data:`CASE_PROPERTIES` of one case result: from its attributes (deck length, friction
    limits, the bridge's modes), its vehicles' models (wheelbase, natural frequencies; those of
    :mod:`vbi.vehicle`) and its flag histories (the first step out of touch, as the result's
    ``lift_off`` attribute tells it, and at the friction limit). Per-vehicle values are arrays
    over the case's vehicles (the last axis)."""
    from vbi.traffic import entries
    from vbi.vehicle import vehicle_from_case

    case = json.loads(ds.attrs["case"])
    vehicles = entries(case)
    models = [vehicle_from_case(entry["vehicle"]) for entry in vehicles]
    kinds = ds.attrs["natural_frequency_kinds"]
    kinds = np.asarray(json.loads(kinds) if isinstance(kinds, str) else list(kinds))
    frequencies = np.atleast_1d(ds.attrs["natural_frequencies"])
    owners = (ds.contact_vehicle.values.astype(str) if "contact_vehicle" in ds.variables
              else np.full(ds.sizes["contact"], vehicles[0]["label"]))  # fmt: skip
    tyres = {entry["label"]: entry["tyres"]["contact"] for entry in vehicles}
    linear = np.array([tyres[owner] == "linear" for owner in owners])
    out_of_touch = np.where(linear, ds.contact_force.values < 0.0, ds.airborne.values.astype(bool))
    modes = [np.sort(model.natural_frequencies()) for model in models]
    vehicle_modes = np.full((max(1, *(m.size for m in modes)), len(models)), np.nan)
    for index, values in enumerate(modes):
        vehicle_modes[: values.size, index] = values
    time = ds.time.values
    return {
        "deck_length": np.asarray(float(ds.attrs["deck_length"])),
        "wheelbase": np.array([model.wheelbase for model in models]),
        **{name: np.atleast_1d(ds.attrs.get(name, np.nan)).astype(float)
           for name in ("friction_limit_acceleration", "friction_limit_braking")},
        "bending_frequency": np.sort(frequencies[kinds == ModeKind.BENDING]),
        "vehicle_frequency": vehicle_modes,
        "lift_off_time": np.asarray(_first_time(out_of_touch, time)),
        "saturation_time": np.asarray(_first_time(ds.saturated.values.astype(bool), time)),
    }  # fmt: skip


def _placed_properties(
    properties: list[tuple[tuple, dict]], shape: tuple[int, ...], grid: tuple[str, ...], several: bool
) -> dict[str, tuple]:
    """The :data:`CASE_PROPERTIES` of every case (its grid position, :func:`_case_properties`)
    as data variables on the study's ``grid`` (NaN where a case has fewer modes, or did not run)."""
    data_vars = {}
    for name, variable in CASE_PROPERTIES.items():
        per_vehicle = name in PER_VEHICLE_PROPERTIES
        arrays = [values[name][..., 0] if per_vehicle and not several else values[name]
                  for _, values in properties]  # fmt: skip
        inner = tuple(max(array.shape[axis] for array in arrays) for axis in range(arrays[0].ndim))
        placed = np.full(shape + inner, np.nan)
        for (where, _), array in zip(properties, arrays, strict=True):
            placed[where + tuple(slice(0, n) for n in array.shape)] = array
        dims = grid + variable.dims + (("vehicle",) if per_vehicle and several else ())
        data_vars[name] = (dims, placed, variable.attrs)
    return data_vars


def _check_same_vehicles(spec: CaseSpec, ds: xr.Dataset, template: xr.Dataset) -> None:
    """The cases of a study with histories share their vehicles (one ``vehicle`` dimension)."""
    mine, first = ([str(label) for label in d["vehicle_label"].values] if "vehicle_label" in d else []
                   for d in (ds, template))  # fmt: skip
    if mine != first:
        raise ValueError(
            f"{spec.case_id}: vehicles {mine} differ from the first case's {first}: the cases of a study "
            f"that keeps histories share their vehicles' labels (give study {spec.study} "
            "keep_histories: false to keep its peaks only)"
        )


def studies(config: dict) -> dict[str, list[CaseSpec]]:
    """Every study of a workflow config expanded to its cases (see :func:`expand`)."""
    cases_dir = config["cases_dir"]
    return {name: expand(name, spec, cases_dir) for name, spec in config["studies"].items()}


def grids(config: dict) -> dict[str, Grid]:
    """Every study of a workflow config as a :class:`Grid` (no case is built)."""
    cases_dir = config["cases_dir"]
    return {name: Grid(name, spec, cases_dir) for name, spec in config["studies"].items()}


def check_study(name: str, spec: dict, cases: Sequence[CaseSpec]) -> None:
    """Validate a study before anything runs: the base case, and every grid value once.

    Each varied value is checked with the other keys at their first value, and each drawn
    key (``sample``) at its smallest and largest draw (cheap even for sweeps of thousands of
    cases); every combination of the varied and the extreme drawn motion keys must bring
    each vehicle to its end; a study with ``signals`` keeps no histories and names result
    variables on ``time`` (and ``contact``). Errors name the study and the offending key.
    """
    if not cases:
        raise CaseError(f"studies.{name}: the grid is empty")
    probes, extremes = _probes(name, spec, cases)
    for probe in probes:
        try:
            load_case(probe.base, list(probe.overrides))
        except CaseError as error:
            raise CaseError(
                f"studies.{name} ({probe.case_id}, {probe.coords | probe.labels}): {error}"
            ) from None
    _check_kinematics(name, spec, cases[0], extremes)
    if spec.get("signals"):
        _check_signals(name, spec)


def _probes(name: str, spec: dict, cases: Sequence[CaseSpec]) -> tuple[list[CaseSpec], dict]:
    """The cases :func:`check_study` checks: the first, each varied value once (the other keys at
    their first value) and each drawn key at its smallest and largest draw; and those extreme
    draws (key -> [min, max])."""
    grids = {key: grid_values(key, values) for key, values in (spec.get("vary") or {}).items()}
    layout = _Layout.of(name, grids, spec.get("set") or {})
    probes = [cases[0]] + [cases[layout.first_with(axis, value)]
                           for axis, size in enumerate(layout.shape) for value in range(1, size)]  # fmt: skip
    draws = sample_values(name, spec["sample"], len(cases)) if spec.get("sample") else {}
    extremes = {key: [values.min().item(), values.max().item()] for key, values in draws.items()}
    for values in draws.values():
        probes += [cases[int(np.argmin(values))], cases[int(np.argmax(values))]]
    return probes, extremes


def check_roughness(config: dict, name: str, cases: Sequence[CaseSpec]) -> None:
    """The shared road profiles (the config's ``roughness`` section) must cover the road a rough
    study reads: every contact over the run with its footprint, in each of the cases
    :func:`check_study` checks. Checked before anything runs (kinematics only, no I/O), so
    that a section too short is an error naming its keys, not a failed job minutes in."""
    from vbi.bridge import deck_length
    from vbi.traffic import kinematics, per_contact, traffic_from_case

    section = config["roughness"]
    first, last = section["start"], section["start"] + section["length"]
    tolerance = 1e-6 * section.get("dx", road_defaults()["dx"])  # as the profile's own range check
    directory = roughness_dir(config)
    for probe in _probes(name, config["studies"][name], cases)[0]:
        if probe.road_file(directory) is None:
            continue
        case = case_of(probe, directory)  # the case as its job builds it (the file need not exist)
        if case["solver"]["time_step"] is None:  # chosen at run time: a fine grid shows the same road
            case = {**case, "solver": {**case["solver"], "time_step": 1e-4}}
        length = deck_length(case["bridge"])
        vehicles = traffic_from_case(case, length)
        positions = kinematics(case, vehicles, length).positions
        half = per_contact(vehicles, "footprint_length") / 2
        low, high = float(np.min(positions - half)), float(np.max(positions + half))
        if low < first - tolerance or high > last + tolerance:
            raise CaseError(
                f"roughness: the shared profiles cover x = [{first:g}, {last:g}] m, but study {name} "
                f"({probe.case_id}, {probe.coords | probe.labels}) reads the road at x = [{low:.4g}, "
                f"{high:.4g}] m (its contacts over the run, with their footprints): give roughness.start "
                f"<= {np.floor(low):g} and roughness.start + roughness.length >= {np.ceil(high):g}"
            )


def _check_signals(name: str, spec: dict) -> None:
    """A study's ``signals``: variables with one value per time step (and contact), no histories."""
    if spec.get("keep_histories", True):
        raise CaseError(
            f"studies.{name}.signals: a study with signals keeps no per-case histories: give it "
            "keep_histories: false"
        )
    for variable in spec["signals"]["variables"]:
        dims = io.RESULT_VARIABLES[variable].dims if variable in io.RESULT_VARIABLES else None
        if dims not in (("time",), ("time", "contact")):
            raise CaseError(
                f"studies.{name}.signals.variables: got {variable!r}, expected a result variable on time "
                "(and contact), such as measured_contact_point_response or body_acceleration"
            )


#: The motion keys whose combinations decide whether a vehicle reaches its end position.
_KINEMATIC_KEYS = ("speed", "acceleration", "end_position", "start_position")


def _check_kinematics(name: str, spec: dict, first: CaseSpec, drawn: dict | None = None) -> None:
    """Every combination of the varied motion keys (and of the smallest and largest draws of
    the drawn ones, ``drawn``: key -> [min, max]) must bring every vehicle to its end
    position (cheap: no I/O), unless the cases end at ``solver.end_time``. Reaching the end
    is monotonic in each key, so the extreme draws stand for all.

    The keys are ``motion.<key>`` of the one-vehicle shorthand, or ``vehicles.<i>.motion.<key>``
    of each entry of a ``vehicles`` list, with ``bridge.span`` and ``bridge.spans``.
    """
    from vbi.bridge import deck_length
    from vbi.motion import Motion, MotionError
    from vbi.traffic import entries

    base = load_case(first.base, list(first.overrides))
    prefixes = (
        [f"vehicles.{i}.motion." for i in range(len(base["vehicles"]))] if "vehicles" in base else ["motion."]
    )
    keys = [prefix + key for prefix in prefixes for key in _KINEMATIC_KEYS] + ["bridge.span", "bridge.spans"]
    vary = {key: grid_values(key, values) for key, values in (spec.get("vary") or {}).items()}
    vary.update(drawn or {})
    grids = {key: vary[key] for key in keys if key in vary}
    if not grids or "solver.end_time" in vary or base["solver"]["end_time"] is not None:
        return
    for combo in itertools.product(*grids.values()):
        point = dict(zip(grids, combo, strict=True))
        bridge = dict(base["bridge"])
        for key in ("span", "spans"):
            if f"bridge.{key}" in point:
                bridge.update(span=None, spans=None, **{key: point[f"bridge.{key}"]})
        for prefix, entry in zip(prefixes, entries(base), strict=True):
            speed, acceleration, end, start = (
                point.get(prefix + key, entry["motion"][key]) for key in _KINEMATIC_KEYS
            )
            try:
                Motion(speed, acceleration, start).time_to_reach(end * deck_length(bridge))
            except MotionError as error:
                raise CaseError(f"studies.{name}.vary {point}: {prefix}end_position: {error}") from None


def contact_events(tables: dict[str, str | os.PathLike]) -> pd.DataFrame:
    """The cases of every study in which a tyre left the deck or road, from their peak tables.

    Parameters
    ----------
    tables : dict
        Study name -> its ``<study>_peaks.csv``.

    Returns
    -------
    pandas.DataFrame
        One row per such case: ``study``, ``case_id``, its varied parameters (as
        ``parameters``, ``key=value`` text), ``max_airborne_time`` [s] (0 for the linear
        tyre, which stays glued) and ``min_contact_load_ratio`` [1].
    """
    return cases_of_tables(
        tables,
        lambda frame: frame["any_lift_off"].astype(bool),
        lambda frame: frame[["max_airborne_time", "min_contact_load_ratio"]],
    )


def cases_of_tables(tables: dict[str, str | os.PathLike], chosen, columns) -> pd.DataFrame:
    """The cases of studies' peak tables that ``chosen(frame)`` (a boolean Series) selects: one
    row each with ``study``, ``case_id``, its varied parameters (``parameters``, ``key=value``
    text) and the columns ``columns(frame)`` gives (a DataFrame on the table's rows)."""
    fixed = set(io.PEAK_VARIABLES) | set(CASE_COLUMNS)
    parts = []
    for name, path in tables.items():
        frame = pd.read_csv(path)
        varied = [column for column in frame.columns if column not in fixed]
        mask = chosen(frame).to_numpy(dtype=bool)
        rows = frame[mask]
        parameters = [", ".join(f"{key}={row[key]}" for key in varied) for _, row in rows.iterrows()]
        named = pd.DataFrame({"study": name, "case_id": rows["case_id"].to_numpy(), "parameters": parameters})
        parts.append(pd.concat([named, columns(frame)[mask].reset_index(drop=True)], axis=1))
    return (
        pd.concat(parts, ignore_index=True)
        if parts
        else pd.DataFrame(columns=["study", "case_id", "parameters"])
    )


def roughness_dir(config: dict) -> str:
    """Where a workflow config keeps its shared roughness realisations."""
    return f"{config.get('results_dir', 'results')}/roughness"


def batch_size_of(config: dict, name: str) -> int:
    """Cases per simulate job of study ``name``: its own ``batch_size``, else the config's."""
    return int(config["studies"][name].get("batch_size") or config["batch_size"])


def batch_of(config: dict, name: str, index: int) -> list[CaseSpec]:
    """The cases of batch ``index`` of study ``name`` in a workflow config."""
    grid = Grid(name, config["studies"][name], config.get("cases_dir", "config/cases"))
    return grid.batch(index, batch_size_of(config, name))  # only this batch's cases


def write_study(
    config: dict,
    name: str,
    tables: list[str],
    histories: list[str],
    dataset_path: str,
    peaks_path: str,
    signals: Sequence[str] = (),
) -> xr.Dataset:
    """Aggregate a study: ``results/<study>.nc`` (peaks, plus histories if kept, or the
    drive-by signals of a study with ``signals``: the batch files of :func:`run_batch`) and
    its CSV.

    Tables are read one at a time, so a sweep of many cases is combined without holding
    more than its peak arrays in memory.
    """
    spec = config["studies"][name]
    grid = Grid(name, spec, config.get("cases_dir", "config/cases"))
    cases = list(grid)
    attrs = {
        "title": f"vbi study {name}",
        "study": name,
        "base_case": spec["base"],
        "fixed": json.dumps(spec.get("set") or {}),
        "varied": json.dumps(spec.get("vary") or {}),
        "comment": (
            "varied case keys are dimensions; time histories are NaN after a case has ended; "
            "peak variables (max_*, min_*, dynamic_amplification, any_*) have one value per case"
        ),
    }
    if spec.get("sample"):
        attrs["sampled"] = json.dumps(spec["sample"])
        attrs["comment"] = (
            f"{grid.count} passes of each of the {grid.points} grid points: the varied and the drawn "
            "(sampled) case keys are coordinates along pass; peak variables (max_*, min_*, "
            "dynamic_amplification, any_*) have one value per pass"
        )
    dataset = aggregate_peaks(cases, tables, attrs)
    if histories:
        dataset = aggregate_histories(cases, histories, attrs).merge(dataset, compat="override")
    if signals:
        attrs.update(_drive_by_attributes(name, spec, grid))
        dataset = aggregate_signals(cases, signals, attrs).merge(dataset, compat="override")
    dataset.attrs.update(io.standard_attributes(dict(attrs)))
    for coordinate, coordinate_attrs in grid.coordinate_attrs().items():
        dataset[coordinate].attrs.update(coordinate_attrs)
    io.write_dataset(dataset, dataset_path)
    frames = [pd.read_csv(table) for table in tables]
    combined = pd.concat(frames, ignore_index=True).sort_values("case_id")
    io.write_text(combined.to_csv(index=False), peaks_path)
    return dataset


def _drive_by_attributes(name: str, spec: dict, grid: Grid) -> dict:
    """The global attributes that say what a drive-by dataset (a study with ``signals``) is."""
    signals = spec["signals"]
    variables = ", ".join(signals["variables"])
    contact = signals.get("contact") or "the first contact"
    dims = " x ".join(["pass"] if grid.sample else [dimension_name(key) for key in grid.grids]) or "case"
    return {
        "title": f"vbi drive-by dataset {name}",
        "summary": (
            f"Drive-by monitoring dataset: {grid.size} simulated crossings of an instrumented vehicle "
            f"({grid.count} per state) over the deck of {spec['base']}. Each signal ({variables}) is an "
            f"array ({dims} x position) of what the vehicle measures at {contact} while it is on the "
            f"deck, at {signals['positions']} positions x / L = (i + 1/2) / {signals['positions']}: "
            "X = dataset[signal].values. The labels of each pass (damage_location, damage_length, "
            "damage_severity, entry_speed, road_class, road_seed, noise_seed) are coordinates, read "
            "from the case that ran."
        ),
        "signals": json.dumps(signals),
        "comment": (
            "each sample is the time step nearest to its position (sample_time), not an interpolation; "
            "measured_* are the signals with white Gaussian measurement noise, the others the clean "
            "signals; peak variables (max_*, min_*, dynamic_amplification, any_*) have one value per pass"
        ),
    }


def write_roughness(road_class: str, seed: int, settings: dict, path: str):
    """Generate and write the shared realisation of ``road_class`` and ``seed``.

    ``settings`` is the workflow's ``roughness`` section (start, length, tracks,
    track_spacing, waviness, band, coherence, dx).
    """
    from vbi import roughness

    profile = roughness.profile_from_settings(
        {**settings, "class": road_class, "seed": seed},
        x_start=settings.get("start", -40.0),
        length=settings.get("length", 120.0),
        n_tracks=settings.get("tracks", 2),
    )
    roughness.write_profile(profile, path)
    return profile
