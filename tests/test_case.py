"""Case files: numbers as engineers write them, defaults, and one clear error per mistake."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import vbi
from vbi.case import CaseError, parse_yaml
from vbi.cli import main

ROOT_CASES = Path(__file__).resolve().parents[1] / "config" / "cases"

GOOD = """
bridge: {span: 25.0, elastic_modulus: 2.87e9, second_moment_of_area: 2.90, mass_per_length: 2303.0}
vehicle: {model: moving_force, axle_loads: [100.0e3], axle_spacings: []}
motion: {speed: 16.67, acceleration: 0.0, end_position: 1.5}
solver: {time_step: 5e-3}
"""


def test_scientific_notation_is_read_as_numbers():
    data = parse_yaml("a: 2.87e9\nb: 1e-4\nc: 100.0e3\nd: -3E+2\ne: 7\nf: 2.87e9x\n")
    assert data == {"a": 2.87e9, "b": 1e-4, "c": 100.0e3, "d": -300.0, "e": 7, "f": "2.87e9x"}
    assert isinstance(data["a"], float)


def test_libyaml_and_pure_python_loaders_read_every_shipped_file_alike():
    # parse_yaml reads with libyaml's parser where PyYAML has it; the pure-Python loader is
    # the reference (its errors quote the line): the values, their types and key order agree
    import pickle

    import yaml

    from vbi import case as case_module

    root = Path(__file__).resolve().parents[1]
    files = [p for p in root.glob("**/*.yaml") if not {".venv", "results", ".snakemake"} & set(p.parts)]
    assert len(files) >= 15
    for path in files:
        text = path.read_text()
        pure = yaml.load(text, Loader=case_module._Loader)  # noqa: S506 - a SafeLoader subclass
        assert pickle.dumps(parse_yaml(text, str(path))) == pickle.dumps(pure), path
    with pytest.raises(CaseError, match=r"(?s)line 2, column 1:\n    a: 2\n    \^"):
        parse_yaml("a: 1\na: 2\n")  # the pure loader's message, with the line quoted


def test_defaults_are_filled_and_documented_values_used(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD)
    case = vbi.load_case(path)
    assert case["bridge"]["elements"] == 50
    assert case["bridge"]["damping_ratio"] == 0.0
    assert case["bridge"]["area"] == pytest.approx(2303.0 / 2500.0)  # assumed concrete density
    assert case["solver"] == {
        "time_step": 5e-3,
        "method": "direct",
        "modes": None,
        "cutoff_frequency": None,
        "tolerance": 1e-4,
        "max_iterations": 50,
        "end_time": None,
        "check_convergence": False,
    }
    assert case["motion"] == {
        "speed": 16.67, "acceleration": 0.0, "end_position": 1.5, "start_position": 0.0,
        "direction": "forward", "lateral_offset": 0.0,
    }  # fmt: skip
    assert case["road"] == {"profile": "smooth", "approach_length": 0.0}
    assert case["tyres"]["braking_split"] == "auto"  # 0.64 on the car's two axles (vbi.tyres)


def test_overrides_apply_before_validation(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD)
    case = vbi.load_case(path, ["motion.speed=20", "bridge.elastic_modulus=3e9"])
    assert case["motion"]["speed"] == 20 and case["bridge"]["elastic_modulus"] == 3e9


BAD = [
    ("bridge.spam=1", r"bridge: unknown key\(s\) spam"),
    ("bridge.span=twenty", r"bridge.span: got 'twenty' \(str\), expected number"),
    ("bridge.span=-25", r"bridge.span: got -25, expected a value > 0"),
    ("bridge.elements=0", r"bridge.elements: got 0, expected a value >= 2"),
    (
        "motion.acceleration=-8",
        r"motion.end_position: got 1.5: the vehicle stops after 17.368 m and never reaches 37.500 m",
    ),
    ("vehicle.model=bicycle", r"vehicle.model: got 'bicycle', expected one of moving_force"),
    ("solver.method=magic", r"solver.method: got 'magic', expected one of direct, inter_history, modal"),
    ("vehicle.axle_spacings=[3.0]", r"vehicle.axle_spacings: got \[3.0\], expected 0 value"),
]


@pytest.mark.parametrize(("override", "message"), BAD)
def test_bad_values_name_the_key_value_and_expectation(tmp_path, override, message):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD)
    with pytest.raises(CaseError, match=message):
        vbi.load_case(path, [override])


def test_missing_required_key_is_named(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD.replace("second_moment_of_area: 2.90, ", ""))
    with pytest.raises(CaseError, match="bridge: missing required key.s. second_moment_of_area"):
        vbi.load_case(path)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no such case file"),
        ("bridge: [unclosed", "not valid YAML"),
        ("", "the case file is empty"),
        ("- a list", "expected a mapping of sections"),
        (GOOD.replace("span: 25.0", "span: 25.0, spn: 3"), "unknown key"),
        (GOOD.replace("2303.0", "'heavy'"), "mass_per_length: got 'heavy'"),
        (GOOD.replace("span: 25.0", "span: -25.0"), "bridge.span: got -25.0, expected a value > 0"),
        (GOOD.replace("time_step: 5e-3}", "time_step: 5e-3}\nbridge2: {}"), "unknown key"),
        # a key given twice: YAML forbids it, and keeping the last would run another case
        (GOOD.replace("span: 25.0", "span: 25.0, span: 30.0"), "the key 'span' is given twice"),
        (GOOD + "solver: {time_step: 1e-3}\n", "the key 'solver' is given twice"),
        # one iteration has no change to measure: inter_history could never converge
        (GOOD.replace("time_step: 5e-3}", "time_step: 5e-3, max_iterations: 1}"), "expected a value >= 2"),
        # braking at 8 m/s^2 from 16.67 m/s stops after v0^2 / (2 |a|) = 17.368 m, short of the
        # deck end 1.0 L = 25 m that the file asks for (the default 1.5 L would be 37.5 m)
        (
            GOOD.replace("end_position: 1.5", "end_position: 1.0").replace(
                "acceleration: 0.0", "acceleration: -8.0"
            ),
            "motion.end_position: got 1.0: the vehicle stops after 17.368 m and never reaches 25.000 m",
        ),
    ],
)
def test_cli_rejects_bad_cases_with_exit_2_and_no_output(tmp_path, capsys, content, message):
    path = tmp_path / "case.yaml"
    if content is not None:
        path.write_text(content)
    output = tmp_path / "out.nc"
    assert main(["run", str(path), "-o", str(output)]) == 2
    assert message in capsys.readouterr().err
    assert not output.exists() and list(tmp_path.glob("*.nc*")) == []


def test_cli_error_has_no_traceback(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD.replace("span: 25.0", "span: -1"))
    done = subprocess.run(
        [sys.executable, "-m", "vbi.cli", "validate", str(path)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and "bridge.span" in done.stderr


def test_fast_and_full_schema_checks_agree_on_good_and_bad_cases(tmp_path, case_path):
    """The compiled fast check must never pass a case that jsonschema rejects."""
    from vbi.case import _passes_fast_check, _validator, load_case

    path = tmp_path / "case.yaml"
    path.write_text(GOOD)
    samples = [load_case(path)] + [
        load_case(case_path(name)) for name in ("section4-bridge", "yang-wu-braking")
    ]
    for override, _ in BAD:
        section, rest = override.split(".", 1)
        key, value = rest.split("=", 1)
        case = load_case(path)
        case[section][key] = parse_yaml(value)
        samples.append(case)
    for extra in ({"road": {"profile": "iso8608"}}, {"road": {"profile": "file"}}, {"tyres": {"mu": 1}}):
        samples.append({**load_case(path), **extra})
    for case in samples:
        full = not any(e.validator not in ("allOf", "if") for e in _validator().iter_errors(case))
        assert _passes_fast_check(case) == full, case


BAD_BRIDGES = [
    ("bridge.span=.nan", r"bridge.span: got nan, expected a finite number"),
    ("bridge.spans=[20.0, .inf]", r"bridge.spans.1: got inf, expected a finite number"),
    ("bridge.spans=[20.0, 20.0]", "bridge: give exactly one of span"),
    ("bridge.supports=[roller, roller]", "bridge.supports: no support holds the deck horizontally"),
    (
        "bridge.supports=[pinned, {horizontal_stiffness: 1.0e6}]",
        "bridge.supports: the deck is a mechanism vertically",
    ),
    ("bridge.supports=[pinned, roller, roller]", r"bridge.supports: got 3 supports, expected 2"),
    (
        "bridge.supports=[hinge, roller]",
        r"bridge.supports.0: got 'hinge' \(str\), expected pinned, roller, fixed",
    ),
    (
        "bridge.supports=[pinned, {vertical_stiffnes: 1.0e6}]",
        r"bridge.supports.1: got .*expected pinned, roller",
    ),
    ("bridge.damage=[{start: 20.0, end: 26.0, stiffness_loss: 0.3}]", r"bridge.damage: zone \[20, 26\] m"),
    (
        "bridge.damage=[{start: 5.0, end: 8.0, stiffness_loss: 0.3}, "
        "{start: 7.0, end: 9.0, stiffness_loss: 0.1}]",
        r"bridge.damage: zones \[5, 8\] and \[7, 9\] m overlap",
    ),
    (
        "bridge.damage=[{start: 5.0, end: 8.0, stiffness_loss: 1.0}]",
        r"stiffness_loss: got 1.0, expected a value < 1",
    ),
    ("bridge.sections=[30.0]", r"bridge.sections: got 30.0, expected a position on the deck \[0, 25\] m"),
    (
        "bridge.mass_per_length=[2303.0, 2303.0]",
        r"bridge.mass_per_length: got 2 values, expected one value or one per span \(1\)",
    ),
]


@pytest.mark.parametrize(("override", "message"), BAD_BRIDGES)
def test_bad_bridges_are_refused_by_the_cli_with_exit_2_and_no_output(tmp_path, capsys, override, message):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD)
    output = tmp_path / "out.nc"
    assert main(["run", str(path), "-o", str(output), "--set", override]) == 2
    error = capsys.readouterr().err
    assert re.search(message, error), error
    assert "Traceback" not in error
    assert not output.exists() and list(tmp_path.glob("*.nc*")) == []


def test_a_continuous_deck_is_read_with_per_span_properties(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text(GOOD.replace("span: 25.0", "spans: [20.0, 25.0]").replace("2303.0", "[2303.0, 2500.0]"))
    case = vbi.load_case(path, ["motion.end_position=1.0"])
    assert case["bridge"]["area"] == pytest.approx([2303.0 / 2500.0, 1.0])
    assert case["bridge"]["supports"] is None and case["bridge"]["damage"] == []


def test_a_validated_dict_is_kept_and_each_call_gets_its_own_copy(tmp_path, monkeypatch):
    """load_case keeps validated dicts by their content (fingerprint): a second call gives an
    equal case without validating again, a fresh copy each time, and a relative road path still
    resolved against the directory of that call."""
    from vbi import case as case_module

    source = parse_yaml(GOOD, "<good>")
    first = vbi.load_case(source)
    calls = []
    monkeypatch.setattr(case_module, "validate", lambda c: calls.append(c) or pytest.fail("validated again"))
    second = vbi.load_case(source)
    assert second == first and second is not first and not calls
    second["motion"]["speed"] = 1.0  # the caller's copy: the kept one is untouched
    assert vbi.load_case(source)["motion"]["speed"] == first["motion"]["speed"]
    monkeypatch.undo()
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    with_file = {**source, "road": {"profile": "file", "path": "road.nc"}}
    resolved = []
    for where in ("a", "b"):
        monkeypatch.chdir(tmp_path / where)
        resolved.append(vbi.load_case(with_file)["road"]["path"])
    assert resolved == [str(tmp_path / "a" / "road.nc"), str(tmp_path / "b" / "road.nc")]


def test_a_validated_case_validates_to_itself(case_path):
    """load_case of a validated case gives it back unchanged (the memo keeps a validated case
    under its own fingerprint on this): every shipped case file, validated afresh."""
    from vbi import case as case_module

    for path in sorted(case_path("section4-bridge").parent.glob("*.yaml")):
        validated = vbi.load_case(path)
        case_module._VALIDATED.clear()
        assert vbi.load_case(validated) == validated, path.name


def test_a_fingerprint_is_the_same_for_equal_values_and_differs_for_any_other():
    """fingerprint is a cache key: equal values in the same order give the same bytes, whether
    or not their parts are one object, and values that differ in a number, a type (1, 1.0,
    True; list, tuple; an array's dtype or shape) or a nested entry never do (a wrong hit would
    run the wrong case)."""
    import numpy as np

    from vbi.case import fingerprint

    case = vbi.load_case(ROOT_CASES / "section4-bridge.yaml")
    assert fingerprint(case) == fingerprint(json.loads(json.dumps(case)))
    changed = json.loads(json.dumps(case))
    changed["vehicle"]["body_mass"] += 1e-9
    others = [1, 1.0, True, [1], (1,), "1", None, {"a": 1}, {"a": 1.0}, [1, 2], [2, 1], case, changed]
    keys = [fingerprint(value) for value in others]
    assert len(set(keys)) == len(others)
    assert fingerprint({"a": np.float64(0.5)}) == fingerprint({"a": np.float64(0.5)})
    assert fingerprint({"a": np.float64(0.5)}) != fingerprint({"a": np.float64(0.25)})
    assert fingerprint({"a": np.float64(0.5)}) not in keys
    # arrays of one size in bytes: other values (marshal, which writes their bytes alone, gave one key)
    arrays = [np.array([1.0]), np.array([4607182418800017408]), np.array([[1.0]]), np.array([1.0]).tobytes()]
    assert len({fingerprint(array) for array in arrays}) == len(arrays)
    shared, rebuilt = "direct", "".join(["dir", "ect"])
    assert fingerprint({"a": shared, "b": shared}) == fingerprint({"a": "direct", "b": rebuilt})


def test_a_case_dict_holding_what_is_no_case_value_gets_an_error_naming_the_key(tmp_path):
    """A function, an open file or a bare object in a case dict is a CaseError naming the key
    and what was expected, not a traceback from the memo's key (pickle) or the copy."""
    plain = vbi.load_case(ROOT_CASES / "section4-bridge.yaml")
    with open(tmp_path / "file.txt", "w") as handle:
        for bad in (lambda: 1, handle, object()):
            case = json.loads(json.dumps(plain))
            case["vehicle"]["body_mass"] = bad
            with pytest.raises(CaseError, match=r"vehicle\.body_mass: got .*, expected number"):
                vbi.load_case(case)


def test_numpy_numbers_in_a_case_dict_are_validated_as_their_values():
    """A case built in Python may hold numpy scalars and arrays: validated as the numbers and
    lists they are, and held as such, so that its runs and result attributes (JSON) work."""
    import warnings

    import numpy as np

    from vbi.simulation import friction_limits

    plain = vbi.load_case(ROOT_CASES / "section4-bridge.yaml")
    mixed = json.loads(json.dumps(plain))
    mixed["vehicle"]["body_mass"] = np.int64(5000)
    mixed["motion"]["speed"] = np.float32(16.6666667)
    mixed["bridge"]["sections"] = np.array([5.0, 20.0])
    validated = vbi.load_case(mixed)
    assert validated["vehicle"]["body_mass"] == 5000
    assert friction_limits(validated)["braking"] == pytest.approx(friction_limits(plain)["braking"], rel=1e-6)
    held = (validated["vehicle"]["body_mass"], validated["motion"]["speed"], validated["bridge"]["sections"])
    assert [type(value) for value in held] == [int, float, list]
    same = vbi.load_case(plain, ["vehicle.body_mass=5000", f"motion.speed={float(np.float32(16.6666667))!r}",
                                 "bridge.sections=[5.0, 20.0]"])  # fmt: skip
    assert validated == same
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", vbi.simulation.VbiWarning)
        table = vbi.simulate_many([validated, same], histories=False)
        ds = vbi.simulate(validated)
    assert table.iloc[0].to_dict() == table.iloc[1].to_dict()
    assert json.loads(ds.attrs["case"])["vehicle"]["body_mass"] == 5000
