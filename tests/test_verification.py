"""Tests of vbi.verification: the verification table against the cases' own result files, the
code comparison, the tables of flagged cases and their HTML pages."""

import json
import re

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from numpy.testing import assert_allclose
from test_figures import STUDIES, _build

from vbi import io, study, verification
from vbi.codes import code_amplifications


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, tuple[xr.Dataset, list]]:
    """The verification studies, coarse (:func:`test_figures._build`)."""
    directory = tmp_path_factory.mktemp("verification")
    return {name: _build(name, STUDIES[name], directory) for name in verification.VERIFICATION_STUDIES}


@pytest.fixture(scope="module")
def datasets(built) -> dict[str, xr.Dataset]:
    return {name: dataset for name, (dataset, _) in built.items()}


def test_verification_table_matches_the_case_results(built, datasets):
    table = verification.verification_table(datasets).set_index("check")
    assert list(table.columns) == ["reference", "value", "difference", "unit"]
    assert_allclose(table.difference, table.value - table.reference, rtol=1e-12)

    (yang_wu_file,) = built["yang_wu_constant"][1]
    with xr.open_dataset(yang_wu_file) as result:
        lowest = int(result.midspan_displacement.argmin("time"))
        # at constant speed V t / L is the front axle position x / L
        expected = [
            -1e3 * float(result.midspan_displacement[lowest]),
            float(result.x_over_L[lowest]),
            float(np.abs(result.body_acceleration).max()),
        ]
    yang_wu_rows = [check for check in table.index if check.startswith(("Fig. 3", "Fig. 4"))]
    assert_allclose(table.value[yang_wu_rows], expected, rtol=1e-9)

    speed_peaks = []
    for path in built["speed"][1]:
        with xr.open_dataset(path) as result:
            speed_peaks.append(1e3 * float(np.abs(result.midspan_displacement).max()))
    assert_allclose(
        table.value[[check.startswith("Fig. 8") for check in table.index]], speed_peaks, rtol=1e-12
    )

    accelerations = built["acceleration"][0].acceleration.values.tolist()
    with xr.open_dataset(built["acceleration"][1][accelerations.index(3.0)]) as result:
        reaction = 1e-3 * result.hinge_horizontal_reaction
        both_on_deck = result.on_deck.astype(bool).all("contact")
        peak, on_deck_mean = float(reaction.max()), float(reaction.where(both_on_deck).mean())
    assert_allclose(table.value["Fig. 13: peak hinge reaction at +3 m/s²"], peak, rtol=1e-12)
    # the samples with every contact on the deck, as the case's own on_deck says (P1 to P2)
    mean_row = "Fig. 13: mean hinge reaction at +3 m/s², both axles on the deck (P1-P2)"
    assert_allclose(table.value[mean_row], on_deck_mean, rtol=1e-12)


def test_verification_table_friction_limits_are_the_papers_as_the_runs_recorded_them(built, datasets):
    table = verification.verification_table(datasets).set_index("check")
    # paper section 4: 2.8 and 8.0 m/s^2 at 60 km/h, given to two digits
    assert_allclose(table.value["Section 4: friction limit, acceleration"], 2.80, atol=0.005)
    assert_allclose(table.value["Section 4: friction limit, braking"], 8.00, atol=0.005)
    with xr.open_dataset(built["acceleration"][1][0]) as result:  # what the run recorded
        assert (
            table.value["Section 4: friction limit, acceleration"]
            == result.attrs["friction_limit_acceleration"]
        )
        assert table.value["Section 4: friction limit, braking"] == result.attrs["friction_limit_braking"]
    # the table reads the dataset: a changed stored limit is the table's (nothing recomputed)
    moved = dict(datasets)
    moved["acceleration"] = datasets["acceleration"].assign(
        friction_limit_braking=datasets["acceleration"].friction_limit_braking + 1.0
    )
    again = verification.verification_table(moved).set_index("check")
    assert (
        again.value["Section 4: friction limit, braking"]
        == table.value["Section 4: friction limit, braking"] + 1.0
    )


def test_verification_table_needs_its_studies(datasets):
    with pytest.raises(KeyError, match="needs the studies \\['speed'\\]"):
        verification.verification_table({name: ds for name, ds in datasets.items() if name != "speed"})


def _sweep(values: np.ndarray, frequency: float) -> xr.Dataset:
    """A tiny sweep dataset: dynamic amplification on (road_class, entry_speed, realisation)."""
    return xr.Dataset(
        {
            "dynamic_amplification": (("road_class", "entry_speed", "realisation"), values),
            "first_bending_frequency": (
                ("road_class", "entry_speed", "realisation"),
                np.full(values.shape, frequency),
            ),
        },
        coords={"road_class": ["smooth", "A"], "entry_speed": [10.0, 20.0], "realisation": [0, 1, 2]},
    )


def test_code_comparison_counts_the_cases_above_each_code_value_leaving_out_cases_not_run():
    values = np.array([[[1.0, 1.1, 1.2], [1.3, 1.4, np.nan]], [[1.5, 1.6, 1.7], [1.0, 1.0, 1.0]]])
    table = verification.code_comparison(_sweep(values, 4.0))
    codes = code_amplifications(4.0)
    assert list(table.road_class) == ["smooth", "smooth", "A", "A"]
    assert list(table.entry_speed_kmh) == [36.0, 72.0, 36.0, 72.0]
    assert list(table.cases) == [3, 2, 3, 3]  # the NaN is a case that did not run
    assert_allclose(table.median_amplification, [1.1, 1.35, 1.6, 1.0], rtol=1e-12)
    for code, limit in codes.items():
        expected = [np.mean(row[np.isfinite(row)] > limit) for row in values.reshape(4, 3)]
        assert_allclose(table[f"{code}: share of cases above"], expected, rtol=1e-12)
        assert (table[f"{code}: value"] == limit).all()


def _peak_table(path, rows: list[tuple]) -> None:
    """A peak table of ``rows`` (case_id, a varied speed, lift-off, saturation, warnings; the
    other peaks 0)."""
    columns = ["case_id", "entry_speed", "any_lift_off", "any_saturation", "warnings"]
    frame = pd.DataFrame(rows, columns=columns)
    for name in io.PEAK_VARIABLES:
        frame[name] = frame[name] if name in frame else 0.0
    frame.to_csv(path, index=False)


def test_flagged_cases_list_exactly_the_cases_a_flag_marks_with_their_warnings(tmp_path):
    _peak_table(
        tmp_path / "a.csv",
        [
            ("a-0", 10.0, False, False, "none"),
            ("a-1", 20.0, True, False, "tyre lift-off: t = 1"),
            ("a-2", 30.0, True, True, "both"),
        ],
    )
    _peak_table(tmp_path / "b.csv", [("b-0", 10.0, False, True, "wheel saturation")])
    table = verification.flagged_cases({"a": tmp_path / "a.csv", "b": tmp_path / "b.csv"})
    assert list(table.columns) == verification.FLAGGED_COLUMNS
    assert list(table.case_id) == ["a-1", "a-2", "b-0"]
    assert list(table.study) == ["a", "a", "b"]
    assert list(table.parameters) == ["entry_speed=20.0", "entry_speed=30.0", "entry_speed=10.0"]
    assert list(table.lift_off) == [True, True, False] and list(table.saturation) == [False, True, True]
    assert list(table.warnings) == ["tyre lift-off: t = 1", "both", "wheel saturation"]
    _peak_table(tmp_path / "calm.csv", [("c-0", 10.0, False, False, "none")])
    calm = verification.flagged_cases({"c": tmp_path / "calm.csv"})
    assert calm.empty and list(calm.columns) == verification.FLAGGED_COLUMNS


def test_flag_counts_count_the_flagged_cases_that_ran():
    flags = np.array([[1.0, 0.0, np.nan], [1.0, 1.0, 0.0]])
    ds = xr.Dataset(
        {
            "max_abs_midspan_displacement": (("a", "b"), [[1.0, 1.0, np.nan], [1.0, 1.0, 1.0]]),
            "any_lift_off": (("a", "b"), flags),
            "any_saturation": (("a", "b"), np.zeros((2, 3))),
        }
    )
    table = verification.flag_counts(ds)
    assert list(table.flag) == [words for _, words in verification.FLAGS.values()]
    assert list(table["cases flagged"]) == [3, 0] and list(table["cases"]) == [5, 5]


def test_html_table_holds_every_cell_and_says_when_there_are_none():
    frame = pd.DataFrame({"check": ["a <b>", "c"], "value": [1.23456789, 2.0], "unit": ["mm", "kN"]})
    page = verification.html_table(frame, "Verification table")
    assert page.startswith("<!DOCTYPE html>") and "<title>Verification table</title>" in page
    cells = re.findall(r"<td>(.*?)</td>", page)
    assert cells == ["a &lt;b&gt;", "1.23457", "mm", "c", "2", "kN"]  # escaped; six significant digits
    assert "No rows." in verification.html_table(frame.iloc[:0], "Flagged cases")


def test_time_over_span_is_x_over_l_at_constant_speed(datasets):
    constant = datasets["yang_wu_constant"]
    running = np.isfinite(constant.x_over_L.values)
    assert_allclose(verification.time_over_span(constant).values[running], constant.x_over_L.values[running],
                    rtol=1e-9, atol=1e-12)  # fmt: skip
    assert json.loads(constant.attrs["cases"])[0]["motion"]["acceleration"] == 0.0
    assert (
        float(constant.deck_length) == 30.0
    )  # read from the dataset (config/cases/yang-wu-constant-speed.yaml)
    assert constant.deck_length.attrs == study.CASE_PROPERTIES["deck_length"].attrs
