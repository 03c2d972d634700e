"""Case files: YAML read as engineers write it, validated against the shipped JSON Schema.

A case is a plain dict with the sections ``bridge``, ``vehicle``, ``motion`` (or, for
several vehicles, ``vehicles``: a list of labelled entries with their own ``vehicle``,
``motion`` and optionally ``tyres`` and ``air``), ``tyres``, ``air``, ``road`` and
``solver`` (schema: ``vbi/schemas/case.schema.json``, which documents
every key, its unit and its default). :func:`load_case` reads a path or takes a dict,
applies ``--set`` style overrides, validates, rejects unknown keys and fills the defaults.
Every problem raises :class:`CaseError`, whose message names the key path, the value and
what was expected.
"""

from __future__ import annotations

import copy
import functools
import io
import json
import marshal
import math
import os
import pickle
import re
from importlib import resources
from pathlib import Path
from typing import Any

import fastjsonschema
import jsonschema
import yaml


class CaseError(ValueError):
    """A case that cannot be run; the message says which key and why."""


class _Checks:
    """What vbi's YAML loaders add to a safe loader: a key given twice in one mapping is refused
    (YAML forbids it; a plain loader keeps the last silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice in one mapping", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class _Loader(_Checks, yaml.SafeLoader):
    """YAML 1.1 safe loader that also reads ``2.87e9`` and ``1e-4`` as floats and refuses a key
    given twice in one mapping. Pure Python: its errors quote the offending line."""


class _FastLoader(_Checks, getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """:class:`_Loader` on libyaml's parser where PyYAML has it: the same values, faster (a
    workflow plan parses its case files once per probe)."""


for _loader in (_Loader, _FastLoader):
    _loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def parse_yaml(text: str, source: str = "<string>") -> Any:
    """Parse YAML text with numbers in scientific notation read as numbers.

    Text that does not parse is read again by the pure-Python loader, whose message quotes
    the offending line, for the error."""
    try:
        return yaml.load(text, Loader=_FastLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError:
        pass
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as error:
        raise CaseError(f"{source}: not valid YAML: {error}") from None


@functools.cache
def _schema_text() -> str:
    return resources.files("vbi").joinpath("schemas/case.schema.json").read_text()


def schema() -> dict:
    """The case JSON Schema shipped with the package (a fresh copy)."""
    return json.loads(_schema_text())


@functools.cache
def _validator() -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(schema())


@functools.cache
def _fast_validator():
    """The same schema compiled to Python by fastjsonschema (as draft 7, whose keywords it
    uses): about 20 times faster for the common case of a valid case. jsonschema stays the
    authority and writes the messages whenever this one objects."""
    compiled = schema()
    compiled["$schema"] = "http://json-schema.org/draft-07/schema#"
    return fastjsonschema.compile(compiled)


def _passes_fast_check(case: dict) -> bool:
    try:
        _fast_validator()(case)
    except fastjsonschema.JsonSchemaException:
        return False
    return True


def road_defaults() -> dict:
    """The ISO 8608 road's defaults of the schema (``class``, ``waviness``, ``band``, ``coherence``,
    ``track_spacing``, ``dx``): the one place they are written; ``vbi.roughness`` and the CLI read
    them from here."""
    properties = _schema_properties("road_iso8608")
    return {
        key: copy.deepcopy(properties[key]["default"])
        for key in ("class", "waviness", "band", "coherence", "track_spacing", "dx")
    }


def _schema_properties(definition: str) -> dict:
    return json.loads(_schema_text())["$defs"][definition]["properties"]


def keys() -> list[dict]:
    """Every key a case may hold, from the schema: ``key`` (its dotted path, ``[]`` for a list
    item, ``(model=...)`` for a key of one vehicle model or road profile), ``description``
    (with its unit), ``default`` (absent when the key is required or has none) and
    ``expected`` (the type or the allowed values). What ``vbi keys`` prints."""
    root = schema()
    out: list[dict] = []

    def expected(node: dict) -> str:
        if "enum" in node:
            return " | ".join(map(str, node["enum"]))
        if "anyOf" in node:
            return " | ".join(expected(_resolve(option, root)) for option in node["anyOf"])
        if "const" in node:
            return str(node["const"])
        kind = node.get("type", "object" if "properties" in node else "")
        return " | ".join(kind) if isinstance(kind, list) else kind

    def walk(node: dict, path: str, condition: str = "") -> None:
        node = {**_resolve(node, root), **{k: v for k, v in node.items() if k != "$ref"}}
        for key, sub in node.get("properties", {}).items():
            if not isinstance(sub, dict):
                continue
            sub_resolved = {**_resolve(sub, root), **{k: v for k, v in sub.items() if k != "$ref"}}
            where = f"{path}.{key}" if path else key
            shown = f"{where} ({condition})" if condition else where
            entry = {"key": shown, "description": sub_resolved.get("description", ""),
                     "expected": expected(sub_resolved)}  # fmt: skip
            if "default" in sub_resolved and sub_resolved["default"] != {}:
                entry["default"] = sub_resolved["default"]
            out.append(entry)
            if sub_resolved.get("type") == "array" and isinstance(sub_resolved.get("items"), dict):
                items = _resolve(sub_resolved["items"], root)
                if "properties" in items:
                    walk(items, f"{where}[]")
            walk(sub_resolved, where)
        for branch in node.get("allOf", []):
            ((selector, const),) = branch["if"]["properties"].items()
            walk(branch["then"], path, f"{selector}={const['const']}")

    walk(root, "")
    return out


def _describe(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _path(error: jsonschema.ValidationError) -> str:
    return ".".join(str(p) for p in error.absolute_path) or "<case>"


def _message(error: jsonschema.ValidationError) -> str:
    """One readable line for a schema violation: key path, value, expectation."""
    where, value, rule, kind = _path(error), error.instance, error.validator_value, error.validator
    hint = error.schema.get("description", "")
    hint = f" ({hint})" if hint else ""
    if kind == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        unknown = sorted(set(value) - set(allowed))
        return f"{where}: unknown key(s) {', '.join(unknown)}; allowed keys: {', '.join(allowed)}"
    if kind == "required":
        missing = [key for key in rule if key not in value]
        return f"{where}: missing required key(s) {', '.join(missing)}"
    if kind == "type":
        return f"{where}: got {_describe(value)}, expected {rule}{hint}"
    if kind == "anyOf":
        expected = error.schema.get("description", "one of the allowed forms")
        return f"{where}: got {_describe(value)}, expected {expected}"
    if kind in ("enum", "const"):
        options = rule if kind == "enum" else [rule]
        return f"{where}: got {value!r}, expected one of {', '.join(map(str, options))}"
    bounds = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=", "exclusiveMaximum": "<"}
    if kind in bounds:
        return f"{where}: got {value!r}, expected a value {bounds[kind]} {rule}{hint}"
    if kind in ("minItems", "maxItems", "minLength"):
        return f"{where}: got {value!r}, expected {kind} {rule}{hint}"
    return f"{where}: got {_describe(value)}: {error.message}"


def plain_copy(node: Any) -> Any:
    """A deep copy of parsed YAML or JSON data: dicts and lists copied, strings, numbers, booleans
    and None shared (immutable), numpy scalars and arrays as Python numbers and lists (so that
    a case built with numpy holds what a case file would, and JSON can write it), anything else
    by :func:`copy.deepcopy` (or as it is, if it cannot be copied); several times faster than
    ``deepcopy`` alone on a case, which is copied a few times on every load."""
    if type(node) is dict:
        return {key: plain_copy(value) for key, value in node.items()}
    if type(node) is list:
        return [plain_copy(value) for value in node]
    if node is None or type(node) in (str, int, float, bool):
        return node
    if type(node).__module__ == "numpy" and hasattr(node, "tolist"):
        return node.tolist()
    try:
        return copy.deepcopy(node)
    except Exception:  # not copyable (an open file): no case value, which validation reports
        return node


def _resolve(node: dict, root: dict) -> dict:
    while "$ref" in node:
        node = root["$defs"][node["$ref"].rsplit("/", 1)[-1]]
    return node


#: Each schema node's properties with their references resolved, by the node's id: the schema is
#: read once (:func:`schema`) and lives as long as the process, and every case load walks it.
_RESOLVED: dict[int, tuple] = {}


def _resolved_properties(node: dict, root: dict) -> tuple:
    """``(key, schema)`` of each property of ``node``, its ``$ref`` resolved and merged with its own keys."""
    key = id(node)
    if key not in _RESOLVED:
        _RESOLVED[key] = (node, tuple(
            (name, {**_resolve(sub, root), **{k: v for k, v in sub.items() if k != "$ref"}})
            for name, sub in node.get("properties", {}).items()
            if isinstance(sub, dict)
        ))  # fmt: skip
    return _RESOLVED[key][1]


def _fill_defaults(node: dict, instance: Any, root: dict) -> None:
    """Insert schema defaults into ``instance`` in place (objects, and if/then branches)."""
    node = _resolve(node, root)
    if isinstance(instance, list) and "items" in node:
        for item in instance:
            _fill_defaults(node["items"], item, root)
        return
    if not isinstance(instance, dict):
        return
    for key, sub_resolved in _resolved_properties(node, root):
        if key not in instance and "default" in sub_resolved:
            instance[key] = plain_copy(sub_resolved["default"])
        if key in instance:
            _fill_defaults(sub_resolved, instance[key], root)
    for branch in node.get("allOf", []):
        condition = branch["if"]["properties"]
        key, const = next(iter(condition.items()))
        if instance.get(key) == const["const"]:
            _fill_defaults(branch["then"], instance, root)


def _check_finite(node: Any, where: str) -> None:
    """Refuse NaN and infinity anywhere in a case (JSON Schema cannot say "finite")."""
    if isinstance(node, dict):
        for key, value in node.items():
            _check_finite(value, f"{where}.{key}" if where else str(key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            _check_finite(value, f"{where}.{index}")
    elif isinstance(node, float) and not math.isfinite(node):
        raise CaseError(f"{where}: got {node!r}, expected a finite number")


def validate(case: dict) -> dict:
    """Validate ``case`` and return a copy with every default filled in.

    Raises
    ------
    CaseError
        Listing every violation, one per line.
    """
    if not isinstance(case, dict):
        raise CaseError(f"<case>: got {_describe(case)}, expected a mapping of sections")
    _check_finite(case, "")
    validator = _validator()
    root = validator.schema
    filled = _with_vehicles_expanded(plain_copy(case))
    _fill_defaults(root, filled, root)
    errors = []
    if not _passes_fast_check(filled):
        errors = sorted(validator.iter_errors(filled), key=lambda e: (list(e.absolute_path), e.validator))
        errors = [e for e in errors if e.validator not in ("allOf", "if")]
    if errors:
        raise CaseError("\n".join(dict.fromkeys(_message(e) for e in errors)))
    bridge = filled["bridge"]
    if bridge["area"] is None:
        mass = bridge["mass_per_length"]
        bridge["area"] = [m / 2500.0 for m in mass] if isinstance(mass, list) else mass / 2500.0
    _check_consistency(filled)
    return filled


def _with_vehicles_expanded(case: dict) -> dict:
    """Presets filled in (:func:`vbi.presets.expand`) and each ``vehicles`` entry given the
    case-level ``tyres`` and ``air`` under its own; one vehicle form or the other, not both."""
    from vbi.presets import expand

    if not isinstance(case, dict):
        return case
    if "vehicles" in case:
        both = [key for key in ("vehicle", "motion") if key in case]
        if both:
            raise CaseError(
                f"{', '.join(both)}: a case gives either vehicles (a list) or vehicle and motion, not both"
            )
        if isinstance(case["vehicles"], list):
            for i, entry in enumerate(case["vehicles"]):
                if not isinstance(entry, dict):
                    continue
                if "vehicle" in entry:
                    entry["vehicle"] = expand(entry["vehicle"], f"vehicles.{i}.vehicle")
                for section in ("tyres", "air"):
                    shared, own = case.get(section, {}), entry.get(section, {})
                    if isinstance(shared, dict) and isinstance(own, dict):
                        entry[section] = {**shared, **own}
        return case
    missing = [key for key in ("vehicle", "motion") if key not in case]
    if missing:
        raise CaseError(f"<case>: missing required key(s) {', '.join(missing)} (or a vehicles list)")
    case["vehicle"] = expand(case["vehicle"], "vehicle")
    return case


def _check_vehicle(vehicle: dict, where: str) -> None:
    if vehicle["model"] == "moving_force":
        loads, spacings = vehicle["axle_loads"], vehicle["axle_spacings"]
        if len(spacings) != len(loads) - 1:
            raise CaseError(
                f"{where}.axle_spacings: got {spacings!r}, expected {len(loads) - 1} value(s) "
                f"for {len(loads)} axle load(s)"
            )


def _check_traffic(case: dict, length: float) -> None:
    """Unique labels; every vehicle reaches its end (unless ``solver.end_time``); braking
    splits that fit the vehicle's axles; no two vehicles in one place at ``t = 0``."""
    from vbi.motion import MotionError
    from vbi.traffic import traffic_from_case

    entries = case.get("vehicles")
    prefix = (lambda i: f"vehicles.{i}.") if entries else (lambda i: "")
    if entries:
        labels = [entry["label"] for entry in entries]
        repeated = sorted({label for label in labels if labels.count(label) > 1})
        if repeated:
            raise CaseError(
                f"vehicles: label(s) {', '.join(repeated)} used more than once; labels are unique"
            )
    for i, entry in enumerate(entries or [case]):
        _check_vehicle(entry["vehicle"], f"{prefix(i)}vehicle")
    traffic = traffic_from_case(case, length)
    for i, p in enumerate(traffic.participants):
        split = p.entry["tyres"]["braking_split"]
        n_axles = int(p.model.axle.max()) + 1
        if isinstance(split, list) and (len(split) != n_axles or abs(sum(split) - 1.0) > 1e-6):
            raise CaseError(
                f"{prefix(i)}tyres.braking_split: got {split!r}, expected {n_axles} share(s) (one per axle "
                f"of the {p.model.name}) summing to 1"
            )
        if case["solver"]["end_time"] is None:
            try:
                p.motion.time_to_reach(p.end)
            except MotionError as error:
                raise CaseError(
                    f"{prefix(i)}motion.end_position: got {p.entry['motion']['end_position']!r}: {error} "
                    "(or give solver.end_time)"
                ) from None
    for i, a in enumerate(traffic.participants):
        for b in traffic.participants[:i]:
            same_lane = a.direction == b.direction and a.entry["motion"]["lateral_offset"] == b.entry[
                "motion"]["lateral_offset"]  # fmt: skip
            front_a, front_b = a.motion.start, b.motion.start
            if (
                same_lane
                and front_a - a.model.wheelbase <= front_b
                and front_b - b.model.wheelbase <= front_a
            ):
                raise CaseError(
                    f"vehicles.{i}.motion.start_position: got {front_a!r}: vehicle {a.label} "
                    f"(axles from {front_a - a.model.wheelbase:g} to {front_a:g} m) overlaps vehicle "
                    f"{b.label} (from {front_b - b.model.wheelbase:g} to {front_b:g} m) in its lane at t = 0"
                )


def _check_consistency(case: dict) -> None:
    """Rules across keys that a JSON Schema cannot state."""
    from vbi.bridge import BridgeError, bridge_from_case

    try:
        deck = bridge_from_case(case["bridge"])
    except BridgeError as error:
        raise CaseError(str(error)) from None
    road = case["road"]
    if road["profile"] == "iso8608":
        n1, n2 = road["band"]
        if n1 >= n2:
            raise CaseError(f"road.band: got {road['band']!r}, expected n1 < n2 [cycles/m]")
        if road["dx"] > 1.0 / (2.0 * n2):
            raise CaseError(
                f"road.dx: got {road['dx']!r}, expected <= 1/(2 n2) = {1 / (2 * n2):.4g} m "
                "to resolve the upper cut-off"
            )
    _check_traffic(case, deck.length)


def _set_override(case: dict, assignment: str) -> None:
    """Apply ``section.key=value``; a number in the path indexes a list (``bridge.damage.0.end``)."""
    if "=" not in assignment:
        raise CaseError(f"--set {assignment!r}: expected section.key=value")
    key, text = assignment.split("=", 1)
    parts = key.strip().split(".")
    if len(parts) < 2 or not all(parts):
        raise CaseError(f"--set {assignment!r}: expected section.key=value")
    node = case
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise CaseError(f"--set {assignment!r}: {'.'.join(parts[:depth])} has no item {part}")
            child = node[int(part)]
        else:
            child = node.setdefault(part, {})
        if not isinstance(child, dict | list):
            raise CaseError(f"--set {assignment!r}: {part} is not a section")
        node = child
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise CaseError(f"--set {assignment!r}: {'.'.join(parts[:-1])} has no item {last}")
        node[int(last)] = _override_value(text, f"--set {key}")
    else:
        node[last] = _override_value(text, f"--set {key}")


def _override_value(text: str, source: str) -> Any:
    """An override's value read as YAML; a sweep sets the same few texts thousands of times,
    so each is parsed once (:func:`_parsed_value`) and a list or mapping handed out as a copy."""
    value = _parsed_value(text, source)
    return plain_copy(value)


@functools.lru_cache(maxsize=4096)
def _parsed_value(text: str, source: str) -> Any:
    return parse_yaml(text, source)


def load_case(source: str | os.PathLike[str] | dict, overrides: list[str] | tuple = ()) -> dict:
    """Read, override, validate and complete a case.

    Parameters
    ----------
    source : path or dict
        A YAML case file or an already parsed case.
    overrides : list of str
        ``section.key=value`` assignments applied before validation (values read as YAML).

    Returns
    -------
    dict
        The validated case with every default filled in. A relative ``road.path`` is made
        absolute against the case file's directory.
    """
    base = os.getcwd()
    key = _memo_key(source, overrides, base)
    if key is not None and key in _VALIDATED:
        return marshal.loads(_VALIDATED[key])
    if isinstance(source, dict):
        case = plain_copy(source)
    else:
        path = Path(source)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise CaseError(f"{path}: no such case file") from None
        except (IsADirectoryError, PermissionError, UnicodeDecodeError) as error:
            raise CaseError(f"{path}: cannot read the case file: {error}") from None
        case = parse_yaml(text, str(path))
        if case is None:
            raise CaseError(f"{path}: the case file is empty")
        base = str(path.resolve().parent)
    if not isinstance(case, dict):
        raise CaseError(f"<case>: got {_describe(case)}, expected a mapping of sections")
    for assignment in overrides:
        _set_override(case, assignment)
    case = validate(case)
    road = case["road"]
    if road["profile"] == "file":
        road["path"] = str((Path(base) / road["path"]).resolve())
    # a validated case validates to itself (tests/test_case.py), so it is kept under its own
    # fingerprint too
    try:
        kept_copy = marshal.dumps(case, 2)
    except ValueError:  # not plain Python (cannot happen after plain_copy): not kept
        return case
    for kept in (key, _memo_key(case, (), base)):
        if kept is not None:
            if len(_VALIDATED) >= MEMO_SIZE:
                _VALIDATED.pop(next(iter(_VALIDATED)))
            _VALIDATED[kept] = kept_copy
    return case


#: Validated cases :func:`load_case` keeps (by :func:`fingerprint`, each as its ``marshal`` bytes,
#: a few kB), at most :data:`MEMO_SIZE`: validating costs about 0.7 ms, a tenth of a standard
#: run, and sweeps and ``simulate`` of an already validated case validate the same dicts again.
#: A hit returns a fresh copy (``marshal.loads``).
_VALIDATED: dict[tuple, bytes] = {}
MEMO_SIZE = 2048


def _memo_key(source, overrides, base: str) -> tuple | None:
    """The memo key of a dict ``source`` (its :func:`fingerprint`, the overrides and the
    directory a relative ``road.path`` is resolved against), or None: files, and dicts holding
    what pickle cannot write, are read and validated every time."""
    if not isinstance(source, dict):
        return None
    try:
        return fingerprint(source), tuple(overrides), base
    except Exception:  # a value pickle cannot write (a function, a file): validated every time,
        return None  # and validation names it


def fingerprint(value: Any) -> bytes:
    """The content of a case or a part of it, exactly, as bytes for a cache key.

    ``pickle`` without its memo (the pickler's "fast" mode), so the bytes depend on the value
    alone, not on which of its parts are one object: two values give the same bytes only if
    they are equal, of the same types (1, 1.0 and True differ; a numpy array keeps its dtype
    and shape), and their mappings list their keys in the same order. A key never gives a
    wrong hit; at worst an equal case written in another order misses. Five times cheaper
    than sorted JSON (about 8 us for a standard case). (``marshal``, as cheap, writes a numpy
    array as its bytes alone: two arrays of one size in bytes would share a key.)
    """
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer, protocol=5)
    pickler.fast = True  # no memo: equal values give equal bytes however their parts are shared
    pickler.dump(value)
    return buffer.getvalue()
