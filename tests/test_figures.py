"""Tests of vbi.figures: the paper's figures drawn from real (coarse) study datasets, the
axle-event marks, what the study datasets keep for the figures to read, the marks of flagged
cases, the generic figures and the check of a figure's needs before anything runs."""

import itertools
import json
import re
import warnings
from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from matplotlib.figure import Figure
from numpy.testing import assert_allclose

from vbi import figures, io, roughness, study, verification
from vbi.case import load_case
from vbi.codes import code_amplifications
from vbi.presets import PRESETS
from vbi.vehicle import vehicle_from_case

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())

#: A coarse mesh and time step keep each case well under a second; the figures and the
#: table only need real histories, not converged ones.
COARSE = {"bridge.elements": 10, "solver.time_step": 0.01}

#: A small roughness spread: two classes, three realisations each.
SMALL_SPREAD = {
    **CONFIG["studies"]["roughness_spread"],
    "vary": {"road.class": ["A", "C"], "road.seed": {"first": 101, "count": 3}},
}

STUDIES = {
    "yang_wu_constant": CONFIG["studies"]["yang_wu_constant"],
    "speed": CONFIG["studies"]["speed"],
    "acceleration": CONFIG["studies"]["acceleration"],
    "roughness_spread": SMALL_SPREAD,
}


def _build(name: str, spec: dict, directory: Path) -> tuple[xr.Dataset, list[Path]]:
    """Run a study with the coarse settings; its dataset and its per-case result files."""
    spec = {**spec, "set": {**(spec.get("set") or {}), **COARSE}}
    cases = study.expand(name, spec, str(ROOT / "config" / "cases"))
    roads = directory / "roughness"
    for case in cases:
        if case.road is not None and not Path(case.road_file(str(roads))).exists():
            profile = roughness.generate_profile(
                road_class=case.road[0], seed=case.road[1], x_start=-40.0, length=120.0
            )
            roughness.write_profile(profile, case.road_file(str(roads)))
    files = [directory / f"{case.case_id}.nc" for case in cases]
    peaks = directory / f"{name}_peaks.csv"
    study.run_batch(cases, str(roads), str(peaks), [str(path) for path in files])
    histories = study.aggregate_histories(cases, files, {"title": name})
    return xr.merge([histories, study.aggregate_peaks(cases, [peaks], {})], compat="override"), files


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, tuple[xr.Dataset, list[Path]]]:
    directory = tmp_path_factory.mktemp("studies")
    return {name: _build(name, spec, directory) for name, spec in STUDIES.items()}


@pytest.fixture(scope="module")
def datasets(built) -> dict[str, xr.Dataset]:
    return {name: dataset for name, (dataset, _) in built.items()}


def test_registry_names_every_paper_figure_the_spread_the_bridges_and_the_sweep():
    expected = [f"fig{number:02d}" for number in range(3, 20)]
    expected += ["spread_midspan", "spread_body", "spread_amplification"]
    expected += ["contact_models", "continuous_moment", "continuous_amplification", "damage"]
    expected += ["traffic", "code_vehicles", "drive_by_spectra", "drive_by_damage"]
    expected += ["sweep_speed", "sweep_acceleration", "sweep_damping"]
    assert list(figures.FIGURES) == expected
    sweep = yaml.safe_load((ROOT / "config" / "sweep.yaml").read_text())
    for spec in figures.FIGURES.values():
        for name in spec.studies:
            assert name in CONFIG["studies"] or name in sweep["studies"]
        assert spec.quantity in figures.QUANTITIES


def test_axle_marks_are_the_wheelbase_over_the_span(datasets):
    wheelbase = 1.20 + 2.15  # the section-4 vehicle's a + b (config/cases/section4-bridge.yaml)
    marks = figures.axle_marks(datasets["acceleration"])
    assert_allclose(list(marks.values()), [wheelbase / 25.0, 1.0, 1.0 + wheelbase / 25.0], rtol=1e-12)
    rigid_beam = figures.axle_marks(datasets["yang_wu_constant"])
    assert_allclose(rigid_beam["P1"], 17.5 / 30.0, rtol=1e-12)


def test_axle_marks_are_where_the_contacts_enter_and_leave_the_deck(datasets):
    case = datasets["acceleration"].sel(acceleration=3.0)
    marks = figures.axle_marks(datasets["acceleration"])
    on_deck = case.on_deck.values.astype(bool)
    x_over_l = case.x_over_L.values
    front, rear = [0, 1], [2, 3]
    events = {
        "P1": x_over_l[np.argmax(on_deck[:, rear].all(axis=1))],
        "P2": x_over_l[np.argmax(~on_deck[:, front].any(axis=1) & (x_over_l > 0.5))],
        "P3": x_over_l[np.argmax(~on_deck.any(axis=1) & (x_over_l > 0.5))],
    }
    largest_step = np.nanmax(np.diff(x_over_l))  # the events fall between two samples
    for name, position in events.items():
        assert marks[name] <= position <= marks[name] + largest_step, name


def test_figs_10_to_13_mark_the_axle_events(datasets):
    spec = figures.FIGURES["fig13"]
    figure = spec.draw(spec, datasets["acceleration"])
    marks = figures.axle_marks(datasets["acceleration"])
    for axes in figure.axes:
        vertical = {line.get_xdata()[0] for line in axes.get_lines() if np.size(line.get_xdata()) == 2
                    and np.ptp(line.get_xdata()) == 0}  # fmt: skip
        assert_allclose(sorted(vertical), sorted(marks.values()), rtol=1e-12)
        assert {text.get_text() for text in axes.texts} == {"P1", "P2", "P3"}
    assert [axes.get_title() for axes in figure.axes] == ["(a) Acceleration", "(b) Braking"]


def test_render_writes_readable_png_and_pdf(datasets, tmp_path):
    outputs = [tmp_path / "fig11.png", tmp_path / "fig11.pdf"]
    written = figures.render("fig11", datasets, outputs)
    assert written == outputs
    image = matplotlib.image.imread(outputs[0])
    assert image.ndim == 3 and image.shape[1] > image.shape[0] > 400  # two panels side by side at DPI
    assert outputs[1].read_bytes().startswith(b"%PDF-")
    assert sorted(path.name for path in tmp_path.iterdir()) == ["fig11.pdf", "fig11.png"]


@pytest.mark.parametrize(
    "name", [name for name, spec in figures.FIGURES.items() if spec.study in STUDIES], ids=str
)
def test_every_figure_of_the_built_studies_renders(datasets, tmp_path, name):
    (path,) = figures.render(name, datasets, [tmp_path / f"{name}.png"])
    assert matplotlib.image.imread(path).shape[2] in (3, 4)


#: The dataset variable each figure of the built studies shows (the paper's captions and
#: workflow/report/<figure>.rst).
PLOTTED = {
    "fig03": "midspan_displacement",
    "fig04": "body_acceleration",
    "fig08": "midspan_displacement",
    "fig09": "body_acceleration",
    "fig10": "midspan_displacement",
    "fig11": "midspan_acceleration",
    "fig12": "body_acceleration",
    "fig13": "hinge_horizontal_reaction",
    "spread_midspan": "midspan_displacement",
    "spread_body": "body_acceleration",
    "spread_amplification": "dynamic_amplification",
}

#: Display unit on an axis -> (the SI unit the datasets carry, factor from it).
DISPLAY_UNITS = {
    "mm": ("m", 1e3),
    "kN": ("N", 1e-3),
    "kN m": ("N m", 1e-3),
    "m/s²": ("m s-2", 1.0),
    "-": ("1", 1.0),
}


def _scale(label: str, variable: xr.DataArray) -> float:
    """The factor from ``variable``'s SI values to the units an axis label ``... [unit]`` names."""
    si, factor = DISPLAY_UNITS[label.rsplit("[", 1)[1].rstrip("]")]
    assert variable.attrs["units"] == si, (label, variable.attrs["units"])
    return factor


def _histories(ds: xr.Dataset, variable: str, scale: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(x / L, scaled values) of every case of a study dataset over the time it ran."""
    varied = [dim for dim in ds[variable].dims if dim != "time"]
    curves = []
    for values in itertools.product(*(ds[dim].values for dim in varied)):
        case = ds.sel(dict(zip(varied, values, strict=True)))
        running = np.isfinite(case.x_over_L.values)
        curves.append((case.x_over_L.values[running], scale * case[variable].values[running]))
    return curves


def _same_curve(line, x: np.ndarray, y: np.ndarray) -> bool:
    xdata, ydata = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    return (
        xdata.shape == x.shape
        and np.allclose(xdata, x, rtol=1e-12, atol=1e-12)
        and np.allclose(ydata, y, rtol=1e-12, atol=0.0)
    )


@pytest.mark.parametrize("name", list(PLOTTED), ids=str)
def test_figure_data_are_the_dataset_s_in_the_labelled_units(datasets, name):
    spec = figures.FIGURES[name]
    ds = datasets[spec.study]
    variable = ds[PLOTTED[name]]
    figure = spec.draw(spec, ds)
    if name.startswith("spread_") and name != "spread_amplification":
        # one panel per road class: the median over the realisations on the plotted x / L grid
        scale = _scale(figure.get_supylabel(), variable)
        for axes, road_class in zip(figure.axes, ds.road_class.values, strict=True):
            (median,) = [line for line in axes.lines if "median" in line.get_label()]
            grid = np.asarray(median.get_xdata())
            per_road = [
                np.interp(grid, x, y, left=np.nan, right=np.nan)
                for x, y in _histories(ds.sel(road_class=road_class), PLOTTED[name], scale)
            ]
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns past every run's end
                expected = np.nanmedian(per_road, axis=0)
            assert_allclose(median.get_ydata(), expected, rtol=1e-12, equal_nan=True)
        return
    (axes, *_) = figure.axes
    scale = _scale(axes.get_ylabel(), variable)
    if name == "spread_amplification":
        # one strip of points and one box per class: the points are the cases' values, the
        # box's median line their median
        for index, road_class in enumerate(ds.road_class.values):
            values = scale * variable.sel(road_class=road_class).values
            points = axes.collections[index].get_offsets()[:, 1]
            assert_allclose(np.sort(points), np.sort(values), rtol=1e-12)
            medians = [
                line for line in axes.lines if np.allclose(line.get_xdata(), [index - 0.25, index + 0.25])
            ]
            assert_allclose([line.get_ydata() for line in medians], [[np.median(values)] * 2], rtol=1e-12)
        return
    # histories: every case is drawn against x / L (= V t / L at constant speed), and nothing else
    # of more than two points (the zero line and the axle marks have two, the peak marks one)
    expected = _histories(ds, PLOTTED[name], scale)
    lines = [line for axes in figure.axes for line in axes.lines if np.size(line.get_xdata()) > 2]
    for x, y in expected:
        assert any(_same_curve(line, x, y) for line in lines)
    for line in lines:
        assert any(_same_curve(line, x, y) for x, y in expected), line.get_label()


def test_legends_name_each_case(datasets):
    spec = figures.FIGURES["fig08"]
    labels = [text.get_text() for text in spec.draw(spec, datasets["speed"]).axes[0].get_legend().get_texts()]
    assert labels == ["40 km/h", "80 km/h", "120 km/h"]
    spec = figures.FIGURES["fig12"]
    braking = spec.draw(spec, datasets["acceleration"]).axes[1].get_legend().get_texts()
    assert [text.get_text() for text in braking] == [
        "\N{MINUS SIGN}3.0 m/s²",
        "\N{MINUS SIGN}1.5 m/s²",
        "0 m/s²",
    ]


def test_render_rejects_unknown_figures_formats_and_missing_studies(datasets, tmp_path):
    with pytest.raises(KeyError, match="unknown figure 'fig20'"):
        figures.render("fig20", datasets, [tmp_path / "fig20.png"])
    with pytest.raises(ValueError, match="unsupported figure format"):
        figures.render("fig08", datasets, [tmp_path / "fig08.svg"])
    with pytest.raises(KeyError, match="needs the 'damping' study"):
        figures.render("fig17", datasets, [tmp_path / "fig17.png"])
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_leaves_no_file(datasets, tmp_path, monkeypatch):
    def fail(self, *args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(Figure, "savefig", fail)
    with pytest.raises(OSError, match="disk full"):
        figures.render("fig08", datasets, [tmp_path / "fig08.png"])
    assert list(tmp_path.iterdir()) == []


def test_axis_labels_check_the_units(datasets):
    displacement = datasets["speed"].midspan_displacement
    assert figures.QUANTITIES["midspan_displacement"].axis_label(displacement) == (
        "Vertical midspan displacement (up) [mm]"
    )
    with pytest.raises(ValueError, match="units 'm', expected 'N'"):
        figures.QUANTITIES["hinge_horizontal_reaction"].axis_label(displacement)


def test_titles_name_the_shared_parameters_and_leave_the_varied_to_the_legend(datasets):
    assert (
        figures.case_summary(datasets["speed"])
        == "L = 25 m, ξ = 0, smooth road; 7-DOF vehicle, constant speed"
    )
    assert figures.case_summary(datasets["acceleration"]) == (
        "L = 25 m, ξ = 0.025, smooth road; 7-DOF vehicle, entering at 16.67 m/s (60 km/h)"
    )


def test_continuous_deck_amplification_is_the_ratio_of_dynamic_to_static_peaks(tmp_path):
    spec = {**CONFIG["studies"]["continuous_speed"], "vary": {"motion.speed": [11.1111111, 33.3333333]}}
    dataset, files = _build(
        "continuous_speed", {**spec, "set": {**spec["set"], "bridge.elements": 8}}, tmp_path
    )
    for name, (variable, label, sign) in figures.CONTINUOUS_RESPONSES.items():
        computed = figures.response_amplification(dataset, variable, label, sign)
        for index, path in enumerate(files):  # the case files, read back one by one
            with xr.open_dataset(path) as case:
                dim = "section" if "section" in case[variable].dims else "support"
                where = list(case[f"{dim}_label"].values).index(label)
                dynamic = sign * case[variable].isel({dim: where}).values
                static = sign * case[f"static_{variable}"].isel({dim: where}).values
            assert_allclose(computed.values[index], dynamic.max() / static.max(), rtol=1e-12, err_msg=name)
            assert 0.8 < computed.values[index] < 1.5, name  # a smooth road: near 1
    figure = figures.FIGURES["continuous_amplification"].draw(
        figures.FIGURES["continuous_amplification"], dataset
    )
    lines = figure.axes[0].get_lines()
    assert_allclose(lines[0].get_ydata(), figures.response_amplification(dataset, "section_displacement",
                    "span2_mid", -1.0).values)  # fmt: skip


def test_damage_figure_shows_lower_frequencies_for_the_damaged_deck(tmp_path):
    spec = CONFIG["studies"]["damage"]
    dataset, _ = _build("damage", spec, tmp_path)
    figure = figures.FIGURES["damage"].draw(figures.FIGURES["damage"], dataset)
    bars = [patch.get_height() for patch in figure.axes[0].patches]
    healthy, damaged = np.array(bars[:3]), np.array(bars[3:])
    assert np.all(damaged < healthy) and np.all(damaged > 0.9 * healthy)
    difference = dataset.midspan_displacement.sel(stiffness_loss=0.3) - dataset.midspan_displacement.sel(
        stiffness_loss=0.0
    )
    shown = figure.axes[2].get_lines()[0].get_ydata()  # the last line is the zero line
    assert_allclose(np.nanmax(np.abs(shown)), 1e3 * float(np.nanmax(np.abs(difference))), rtol=1e-12)


#: Small traffic studies: where the truck starts (its front axle at t = 0 from the deck end it
#: enters [m]), coming the other way and following the car; the coarse deck of the other builds.
TRAFFIC_STUDIES = {
    "traffic": {
        **CONFIG["studies"]["traffic"],
        "vary": {"vehicles.1.motion.start_position": [40.0, -10.0, -60.0]},
    },
    "traffic_following": {
        **CONFIG["studies"]["traffic_following"],
        "vary": {"vehicles.1.motion.start_position": [-2.0, -8.0, -12.5]},
    },
}


@pytest.fixture(scope="module")
def traffic(tmp_path_factory) -> dict[str, tuple[xr.Dataset, list[Path]]]:
    directory = tmp_path_factory.mktemp("traffic")
    return {name: _build(name, spec, directory) for name, spec in TRAFFIC_STUDIES.items()}


def _passing_point(case: dict) -> float:
    """Where the front axles of the car (accelerating from t = 0) and the truck (constant speed)
    pass, from their motions in closed form: s_car(t) = v0 t + a t^2 / 2 against the truck's
    x = s0 + V t (same direction) or x = L - s0 - V t (coming the other way)."""
    car, truck = (entry["motion"] for entry in case["vehicles"])
    length = sum(case["bridge"]["spans"])
    v0, a, V, s0 = car["speed"], car["acceleration"], truck["speed"], truck["start_position"]
    assert car["start_position"] == 0.0 and truck["acceleration"] == 0.0
    if truck["direction"] == "backward":  # a t^2 / 2 + (v0 + V) t - (L - s0) = 0
        t = (-(v0 + V) + np.sqrt((v0 + V) ** 2 + 2 * a * (length - s0))) / a
    else:  # a t^2 / 2 - (V - v0) t - s0 = 0: the first time the truck catches the car
        t = ((V - v0) - np.sqrt((V - v0) ** 2 + 2 * a * s0)) / a
    assert t >= 0.0  # the car accelerates from t = 0: the closed form holds from there
    return v0 * t + 0.5 * a * t**2


def test_meeting_position_is_where_the_two_motions_cross_in_closed_form(traffic):
    for name, (dataset, _) in traffic.items():
        computed = figures.meeting_position(dataset)
        expected = [_passing_point(case) for case in verification.cases(dataset)]
        # linear interpolation between samples 0.01 s apart: a dt^2 / 8 = 3e-5 m of the car's path
        assert_allclose(computed.values, expected, rtol=0, atol=1e-3, err_msg=name)
        assert computed.attrs["units"] == "m"
    assert figures.traffic_series(traffic["traffic"][0]) == "meeting (opposite directions)"
    assert figures.traffic_series(traffic["traffic_following"][0]) == "overtaking (same direction)"


def test_traffic_figure_data_are_the_datasets_peaks(traffic):
    spec = figures.FIGURES["traffic"]
    datasets = {name: dataset for name, (dataset, _) in traffic.items()}
    figure = spec.draw(spec, *(datasets[name] for name in spec.studies))
    for axes, (_, _, responses) in zip(figure.axes, figures.TRAFFIC_PANELS, strict=True):
        lines = {line.get_label(): line for line in axes.lines if np.size(line.get_xdata()) > 2}
        for dataset in datasets.values():
            series = figures.traffic_series(dataset)
            where = figures.meeting_position(dataset).values
            for words, variable, label, sign, vehicle in responses:
                values = dataset[variable]
                if label is not None:
                    values = values.isel(section=list(dataset.section_label.values).index(label))
                if vehicle is not None:
                    values = values.isel(vehicle=list(dataset.vehicle_label.values).index(vehicle))
                history = values.transpose("start_position", "time").values
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    peak = np.nanmax(np.abs(history) if sign is None else sign * history, axis=1)
                line = lines[f"{words}, {series}"]
                order = np.argsort(where)
                assert_allclose(line.get_xdata(), where[order], rtol=1e-12)
                scale = _scale(axes.get_ylabel(), dataset[variable])
                assert_allclose(line.get_ydata(), scale * peak[order], rtol=1e-12, err_msg=words)
    # the car's own peak body acceleration, as its case files hold it (the study's
    # max_abs_body_acceleration is over both vehicles)
    dataset, files = traffic["traffic"]
    car = figures.peak_response(dataset, "body_acceleration", vehicle="car").values
    for index, path in enumerate(files):
        with xr.open_dataset(path) as case:
            own = float(np.abs(case.body_acceleration.isel(vehicle=0)).max())
            assert str(case.vehicle_label.values[0]) == "car"
            both = float(np.nanmax(np.abs(case.body_acceleration.values)))
        assert car[index] == own
        assert float(dataset.max_abs_body_acceleration.values[index]) == both >= own


def test_traffic_titles_and_axle_marks_read_the_vehicles_list(traffic):
    dataset, files = traffic["traffic"]
    assert figures.case_summary(dataset) == (
        "spans 20 + 25 + 20 m, ξ = 0.025, smooth road; car: 7-DOF vehicle, entering at 16.67 m/s "
        "(60 km/h), +2.5 m/s²; truck: tractor-semitrailer, entering at 25 m/s (90 km/h), constant "
        "speed, from x = L"
    )
    with pytest.raises(ValueError, match="name the one meant"):
        figures.axle_marks(dataset)
    with xr.open_dataset(files[0]) as case:  # the truck's axles behind its front one, at t = 0
        positions = case.contact_position.isel(time=0).values[case.contact_vehicle.values == "truck"]
    wheelbase = float(np.ptp(positions))
    marks = figures.axle_marks(dataset, "truck")  # backward: it enters at x = L and leaves at x = 0
    assert_allclose(list(marks.values()), [1 - wheelbase / 65.0, 0.0, -wheelbase / 65.0], rtol=1e-12)
    assert_allclose(figures.axle_marks(dataset, "car")["P1"], 3.35 / 65.0, rtol=1e-12)


def test_traffic_figure_needs_both_studies(traffic, tmp_path):
    with pytest.raises(KeyError, match="needs the 'traffic_following' study dataset"):
        figures.render("traffic", {"traffic": traffic["traffic"][0]}, [tmp_path / "traffic.png"])
    (path,) = figures.render(
        "traffic", {name: dataset for name, (dataset, _) in traffic.items()}, [tmp_path / "traffic.png"]
    )
    assert matplotlib.image.imread(path).shape[2] in (3, 4)


#: The code-vehicle studies at a crawl (1 m/s: the static limit) and two real speeds.
CODE_SPEEDS = [1.0, 22.2222222, 33.3333333]


@pytest.fixture(scope="module")
def code_vehicles(tmp_path_factory) -> dict[str, xr.Dataset]:
    directory = tmp_path_factory.mktemp("code_vehicles")
    built = {}
    for name in ("code_vehicles", "code_vehicles_continuous"):
        spec = CONFIG["studies"][name]
        spec = {**spec, "vary": {**spec["vary"], "motion.speed": CODE_SPEEDS}}
        built[name], _ = _build(name, spec, directory)
    return built


def _static_midspan_deflection(loads, spacings, span: float, stiffness: float, step: float) -> float:
    """The largest static midspan deflection of a simple span under the axle loads [m]: the
    midspan influence line w(a) = P a (3 L^2 - 4 a^2) / (48 E I) (a <= L / 2, symmetric) summed
    over the axles, with the front axle on the runs' sample positions (every ``step`` [m])."""
    offsets = -np.concatenate([[0.0], np.cumsum(spacings)])
    front = np.arange(0.0, span + offsets.min() * -1 + step, step)
    a = np.clip(front[:, None] + offsets[None, :], 0.0, span)
    a = np.minimum(a, span - a)
    return float(np.max(np.sum(np.asarray(loads) * a * (3 * span**2 - 4 * a**2), axis=1)) / (48 * stiffness))


def test_code_vehicles_tend_to_the_static_deflection_at_a_crawl(code_vehicles):
    span = code_vehicles["code_vehicles"]
    crawl = span.sel(entry_speed=1.0)
    stiffness = 2.87e9 * 2.90  # E I of config/cases/code-vehicles-span.yaml [N m^2]
    for preset in span.preset.values:
        section = PRESETS[str(preset)].section
        static = float(crawl.max_abs_midspan_displacement.sel(preset=preset)) / float(
            crawl.dynamic_amplification.sel(preset=preset)
        )
        if section["model"] == "moving_force":  # Hermite beam elements: nodal deflections exact
            expected = _static_midspan_deflection(section["axle_loads"], section["axle_spacings"], 25.0,
                                                  stiffness, 1.0 * 0.01)  # fmt: skip
            assert_allclose(static, expected, rtol=1e-6, err_msg=str(preset))
    for dataset in code_vehicles.values():
        label = figures.middle_span_label(dataset)
        amplification = figures.response_amplification(dataset, "section_displacement", label, -1.0)
        # quasi-static: the speed parameter V / (2 f1 L) is 0.004 at 1 m/s
        assert_allclose(amplification.sel(entry_speed=1.0).values, 1.0, atol=0.01)
        assert_allclose(dataset.dynamic_amplification.sel(entry_speed=1.0).values, 1.0, atol=0.01)
    assert figures.middle_span_label(code_vehicles["code_vehicles_continuous"]) == "span2_mid"
    # the simple span's first bending frequency, pi / (2 L^2) sqrt(E I / m), within the coarse mesh's error
    assert_allclose(span.first_bending_frequency.values, np.pi / (2 * 25.0**2) * np.sqrt(stiffness / 2303.0),
                    rtol=1e-3)  # fmt: skip


def test_code_vehicles_figure_draws_each_vehicle_and_the_code_allowances(code_vehicles):
    spec = figures.FIGURES["code_vehicles"]
    figure = spec.draw(spec, *(code_vehicles[name] for name in spec.studies))
    for axes, name in zip(figure.axes, spec.studies, strict=True):
        dataset = code_vehicles[name]
        amplification = figures.response_amplification(
            dataset, "section_displacement", figures.middle_span_label(dataset), -1.0
        )
        curves = [line for line in axes.lines if np.size(line.get_xdata()) > 2]
        assert [line.get_label() for line in curves] == [
            PRESETS[str(p)].description for p in dataset.preset.values
        ]
        for line, preset in zip(curves, dataset.preset.values, strict=True):
            assert_allclose(line.get_xdata(), 3.6 * np.array(CODE_SPEEDS), rtol=1e-12)
            assert_allclose(line.get_ydata(), amplification.sel(preset=preset).values, rtol=1e-12)
        allowances = code_amplifications(float(np.median(dataset.first_bending_frequency.values)))
        levels = [line.get_ydata()[0] for line in axes.lines if np.size(line.get_xdata()) == 2]
        assert_allclose(levels, list(allowances.values()), rtol=1e-12)
        assert {line.get_label() for line in axes.lines} >= set(allowances)


@pytest.fixture(scope="module")
def drive_by_frequency(tmp_path_factory) -> xr.Dataset:
    """The drive-by frequency study as configured (Yang, Lin & Yau 2004; 50 elements, 5 ms)."""
    directory = tmp_path_factory.mktemp("drive_by_frequency")
    cases = study.expand(
        "drive_by_frequency", CONFIG["studies"]["drive_by_frequency"], str(ROOT / "config" / "cases")
    )
    files = [directory / f"{case.case_id}.nc" for case in cases]
    study.run_batch(cases, str(directory), str(directory / "peaks.csv"), [str(path) for path in files])
    histories = study.aggregate_histories(cases, files, {"title": "drive_by_frequency"})
    peaks = study.aggregate_peaks(cases, [directory / "peaks.csv"], {})
    return xr.merge([histories, peaks], compat="override")


def test_identified_frequency_near_f1_is_within_3_percent_of_the_fe_value_at_2_m_s(drive_by_frequency):
    table = figures.TABLES["identified_frequency"](drive_by_frequency).set_index("entry_speed_m_s")
    assert list(table.index) == [2.0, 5.0, 10.0]
    slow = table.loc[2.0]
    assert slow.fe_first_frequency_hz == pytest.approx(2.08, abs=0.01)  # Yang, Lin & Yau's f1
    assert slow.fe_first_frequency_hz == float(
        drive_by_frequency.first_bending_frequency.sel(entry_speed=2.0)
    )
    assert slow.record_s == pytest.approx(25.0 / 2.0, abs=0.01)  # the crossing
    for signal in figures.DRIVE_BY_SIGNALS:
        assert abs(slow[f"{signal}_peak_hz"] / slow.fe_first_frequency_hz - 1.0) < 0.03
        assert slow[f"{signal}_difference_percent"] == pytest.approx(
            100 * (slow[f"{signal}_peak_hz"] / slow.fe_first_frequency_hz - 1.0)
        )


def _vertical_marks(axes) -> list[float]:
    return [line.get_xdata()[0] for line in axes.lines if np.ptp(line.get_xdata()) == 0.0]


def test_drive_by_spectra_mark_the_dataset_s_f1_its_shifts_and_the_case_s_vehicle(drive_by_frequency):
    spec = figures.FIGURES["drive_by_spectra"]
    vehicle = np.sqrt(5.0e5 / 1220.0) / (2 * np.pi)  # 3.22 Hz: the case file's mass and spring
    moved = drive_by_frequency.copy()
    moved["first_bending_frequency"] = 1.01 * moved.first_bending_frequency  # the marks follow the dataset
    for ds in (drive_by_frequency, moved):
        figure = spec.draw(spec, ds)
        for axes, speed in zip(figure.axes, ds.entry_speed.values, strict=True):
            f1 = float(ds.first_bending_frequency.sel(entry_speed=speed))
            shift = float(speed) / (2 * 25.0)
            assert_allclose(
                sorted(_vertical_marks(axes)), sorted([f1, f1 - shift, f1 + shift, vehicle]), rtol=1e-12
            )
            # the curves are the spectra of the records while the mass is on the deck
            case = ds.sel(entry_speed=speed)
            on = case.on_deck.isel(contact=0).values == 1.0
            for line, name in zip(axes.lines, figures.DRIVE_BY_SIGNALS, strict=False):
                values = case[name].values.reshape(case.time.size, -1)[on, 0]
                frequency, amplitude = figures.amplitude_spectrum(values, 0.005)
                shown = (frequency > 0.0) & (frequency <= line.get_xdata()[-1])
                assert_allclose(line.get_ydata(), amplitude[shown], rtol=1e-12)


def test_amplitude_spectrum_gives_a_harmonic_s_amplitude_at_its_frequency():
    time = np.arange(0.0, 10.0, 0.005)
    frequency, amplitude = figures.amplitude_spectrum(0.3 + 2.0 * np.sin(2 * np.pi * 2.5 * time), 0.005)
    assert figures.spectral_peak(frequency, amplitude, 2.4) == pytest.approx(2.5, abs=0.01)
    assert amplitude.max() == pytest.approx(2.0, rel=1e-3)  # the mean is taken out


def _synthetic_drive_by(values: np.ndarray, location: list, severity: list) -> xr.Dataset:
    """A tiny drive-by dataset: ``values`` (pass, position) of the measured contact-point response."""
    passes, positions = values.shape
    units = {"units": "m s-2", "long_name": "contact_point_response with measurement noise"}
    return xr.Dataset(
        {
            "measured_contact_point_response": (("pass", "position"), values, units),
            "first_bending_frequency": ("pass", 4.78 * (1.0 - 0.1 * np.asarray(severity)), {"units": "Hz"}),
        },
        coords={
            "pass": np.arange(passes),
            "position": (np.arange(positions) + 0.5) / positions,
            "damage_location": ("pass", np.asarray(location, dtype=float)),
            "damage_length": ("pass", np.where(np.isfinite(location), 1.0, 0.0)),
            "damage_severity": ("pass", np.asarray(severity, dtype=float)),
            "entry_speed": ("pass", np.full(passes, 10.0)),
            "road_class": ("pass", np.full(passes, "A")),
            "sample_time": (("pass", "position"), np.tile(np.arange(positions) * 0.1, (passes, 1))),
        },
    )


def test_damage_indicator_is_the_rms_difference_from_the_other_healthy_passes_mean():
    values = np.array([[1.0, 2.0], [3.0, 2.0], [2.0, 5.0], [0.0, 0.0], [4.0, 4.0]])
    ds = _synthetic_drive_by(values, [np.nan, np.nan, np.nan, 0.5, 0.5], [0, 0, 0, 0.3, 0.3])
    indicator = figures.damage_indicator(ds, "measured_contact_point_response").values
    healthy_mean = values[:3].mean(axis=0)
    expected = [
        np.sqrt(np.mean((values[i] - np.delete(values[:3], i, axis=0).mean(axis=0)) ** 2)) for i in range(3)
    ]
    expected += [np.sqrt(np.mean((row - healthy_mean) ** 2)) for row in values[3:]]
    assert_allclose(indicator, expected, rtol=1e-12)
    with pytest.raises(ValueError, match="two healthy passes"):
        figures.damage_indicator(ds.isel({"pass": [0, 3, 4]}), "measured_contact_point_response")


def test_drive_by_damage_figure_draws_each_location_s_indicator_against_severity():
    rng = np.random.default_rng(0)
    location = [np.nan] * 4 + [0.25] * 4 + [0.5] * 4
    severity = [0.0] * 4 + [0.1, 0.1, 0.3, 0.3] * 2
    ds = _synthetic_drive_by(rng.standard_normal((12, 16)), location, severity)
    spec = figures.FIGURES["drive_by_damage"]
    figure = spec.draw(spec, ds)
    indicator = figures.damage_indicator(ds, spec.quantity).values
    bars, frequencies = figure.axes
    lines = [container.lines[0] for container in bars.containers]  # the means: healthy, 10 %, 30 %
    for line, where in zip(lines, (0.25, 0.5), strict=True):
        at = np.asarray(location) == where
        expected = [indicator[:4].mean(), indicator[at][:2].mean(), indicator[at][2:].mean()]
        assert_allclose(line.get_ydata(), expected, rtol=1e-12)
        assert_allclose(np.round(line.get_xdata()), [0.0, 10.0, 30.0], atol=1)
    (first, *_) = [line for line in frequencies.lines if np.size(line.get_xdata()) == 3]
    assert_allclose(first.get_ydata(), [0.0, -1.0, -3.0], rtol=1e-9, atol=1e-12)  # 10 % of the loss


# -- what the study datasets keep for the figures (vbi.study.CASE_PROPERTIES) -----------------


def _first_time(text: str) -> float:
    """The time of the first event of a result's ``lift_off`` / ``saturation`` attribute [s]."""
    return float(re.search(r"at t = (-?[0-9.]+) s", text).group(1))


def test_study_datasets_keep_each_case_s_properties_as_its_result_and_models_give_them(built):
    dataset, files = built["acceleration"]
    for name, variable in study.CASE_PROPERTIES.items():
        assert dataset[name].attrs == variable.attrs, name  # units, long_name, comment
    for index, path in enumerate(files):
        case = dataset.isel(acceleration=index)
        with xr.open_dataset(path) as result:
            kinds = np.array(json.loads(result.attrs["natural_frequency_kinds"]))
            bending = np.sort(result.attrs["natural_frequencies"][kinds == "vertical bending"])
            model = vehicle_from_case(json.loads(result.attrs["case"])["vehicle"])
            assert float(case.deck_length) == result.attrs["deck_length"] == 25.0
            assert float(case.wheelbase) == model.wheelbase == 1.20 + 2.15  # a + b of the section-4 car
            for limit in ("friction_limit_acceleration", "friction_limit_braking"):
                assert float(case[limit]) == result.attrs[limit], limit
            assert_allclose(case.bending_frequency.values[: bending.size], bending, rtol=0, atol=0)
            assert_allclose(case.vehicle_frequency.values, np.sort(model.natural_frequencies()), rtol=0)
            saturation = result.attrs["saturation"]
            if saturation == "none":
                assert np.isnan(float(case.saturation_time))
            else:  # the attribute gives the time to 0.1 ms
                assert_allclose(float(case.saturation_time), _first_time(saturation), atol=5e-5)
            assert np.isnan(float(case.lift_off_time)) and result.attrs["lift_off"] == "none"
    # accelerating at +3 m/s^2 is beyond the 2.8 m/s^2 the driven wheels' friction allows
    assert np.isfinite(float(dataset.saturation_time.sel(acceleration=3.0)))


#: The section-4 car braking hard from 30 m/s with a high centre of mass: its wheels leave the
#: road (tests/test_study.py), with either tyre.
HOP = {
    "base": "section4-bridge.yaml",
    "set": {**COARSE, "motion.acceleration": -7.5, "vehicle.cg_height": 2.0, "motion.speed": 30.0},
    "vary": {"tyres.contact": ["unilateral", "linear"]},
}


def test_the_first_lift_off_is_the_result_s_for_either_tyre(tmp_path):
    dataset, files = _build("hop", HOP, tmp_path)
    for model, path in zip(dataset.contact_model.values, files, strict=True):
        with xr.open_dataset(path) as result:
            assert_allclose(
                float(dataset.lift_off_time.sel(contact_model=model)), _first_time(result.attrs["lift_off"]),
                atol=5e-5, err_msg=str(model),
            )  # fmt: skip


def test_figures_read_the_stored_wheelbase_and_frequencies_not_the_models(datasets, tmp_path):
    acceleration = datasets["acceleration"]
    longer = acceleration.assign(wheelbase=2.0 * acceleration.wheelbase)
    assert_allclose(
        figures.axle_marks(longer)["P1"], 2.0 * figures.axle_marks(acceleration)["P1"], rtol=1e-12
    )
    damage, _ = _build("damage", CONFIG["studies"]["damage"], tmp_path)
    spec = figures.FIGURES["damage"]
    for ds in (damage, damage.assign(bending_frequency=1.1 * damage.bending_frequency)):
        bars = [patch.get_height() for patch in spec.draw(spec, ds).axes[0].patches]
        assert_allclose(bars, ds.bending_frequency.transpose("stiffness_loss", ...).values[:, :3].ravel())


# -- aggregate_peaks: the peak tables on the study's grid --------------------------------------


def test_aggregate_peaks_places_each_row_on_the_grid_in_the_cases_order(tmp_path):
    spec = {
        "base": "section4-bridge.yaml",
        "vary": {"road.class": ["B", "A"], "motion.speed": [30.0, 10.0, 20.0]},
    }
    cases = study.expand("grid", spec, str(ROOT / "config" / "cases"))
    rng = np.random.default_rng(1)
    peaks = rng.random((len(cases), len(io.PEAK_VARIABLES)))
    rows = [{"case_id": case.case_id, **case.coords, **dict(zip(io.PEAK_VARIABLES, values, strict=True)),
             "warnings": "none"} for case, values in zip(cases, peaks, strict=True)]  # fmt: skip
    missing = rows.pop(4)  # a case that did not run: NaN
    for index, part in enumerate((rows[:2], rows[2:])):
        pd.DataFrame(part).to_csv(tmp_path / f"batch-{index}.csv", index=False)
    tables = [tmp_path / "batch-0.csv", tmp_path / "batch-1.csv"]
    dataset = study.aggregate_peaks(cases, tables, {"title": "grid"})
    assert dataset.dynamic_amplification.dims == ("road_class", "entry_speed")
    assert list(dataset.road_class.values) == ["B", "A"]  # as the cases give them, not sorted
    assert list(dataset.entry_speed.values) == [30.0, 10.0, 20.0]
    for row in rows:
        at = {"road_class": row["road_class"], "entry_speed": row["entry_speed"]}
        for name in io.PEAK_VARIABLES:
            assert float(dataset[name].sel(at)) == row[name], (row["case_id"], name)
    at = {"road_class": missing["road_class"], "entry_speed": missing["entry_speed"]}
    assert all(np.isnan(float(dataset[name].sel(at))) for name in io.PEAK_VARIABLES)
    for name in io.PEAK_VARIABLES:
        assert dataset[name].attrs == io.PEAK_VARIABLES[name].attrs and dataset[name].dtype == float
    assert dataset.attrs["title"] == "grid" and dataset.attrs["Conventions"] == "CF-1.10"


# -- flagged cases marked on the figures ------------------------------------------------------


def _marks(axes, flag: str) -> list:
    return [line for line in axes.lines if line.get_gid() == f"flag:{flag}"]


def test_history_figures_mark_where_a_flag_first_rose_and_count_the_flagged_cases(datasets):
    ds = datasets["acceleration"]
    spec = figures.FIGURES["fig13"]
    accelerating, braking = spec.draw(spec, ds).axes
    saturated = [
        float(value)
        for value in ds.acceleration.values
        if np.isfinite(ds.saturation_time.sel(acceleration=value))
    ]
    assert saturated  # +3 m/s^2 at least
    marks = _marks(accelerating, "saturation")
    assert len(marks) == len([value for value in saturated if value >= 0])
    for mark, value in zip(marks, [value for value in saturated if value >= 0], strict=True):
        case = ds.sel(acceleration=value)
        step = int(np.argmin(np.abs(case.time.values - float(case.saturation_time))))
        assert_allclose(mark.get_xdata(), [case.x_over_L.values[step]], rtol=1e-12)
        assert_allclose(mark.get_ydata(), [1e-3 * case.hinge_horizontal_reaction.values[step]], rtol=1e-12)
    shown = sum(value >= 0 for value in ds.acceleration.values)
    texts = [text.get_text() for text in accelerating.get_legend().get_texts()]
    assert f"friction limit reached (first): {len(marks)} of {shown} cases" in texts
    assert not _marks(braking, "saturation") and not _marks(braking, "lift_off")
    assert not any("cases" in text.get_text() for text in braking.get_legend().get_texts())


@pytest.mark.parametrize("name", ["peaks_acceleration", "histories"])
def test_generic_figures_of_a_study_draw_its_values_titled_by_the_study(datasets, tmp_path, name):
    ds = datasets["acceleration"]
    spec = figures.figure_spec(name).drawn_from("my_study")
    figure = spec.draw(spec, ds)
    assert figure.get_suptitle().startswith("my_study: ") and "Fig." not in figure.get_suptitle()
    if name == "histories":  # the first, last and evenly spread cases between: -3, -1.5 (or 0), 1.5, 3 m/s^2
        picks = np.unique(np.linspace(0, ds.acceleration.size - 1, figures.HISTORY_CASES).round().astype(int))
        for axes, variable in zip(figure.axes, figures.GENERIC_HISTORIES, strict=True):
            curves = [line for line in axes.lines if line.get_gid() == "case"]
            assert len(curves) == picks.size
            for line, pick in zip(curves, picks, strict=True):
                case = ds.isel(acceleration=pick)
                running = np.isfinite(case.x_over_L.values)
                scale = figures.QUANTITIES[variable].scale
                assert_allclose(line.get_ydata(), scale * case[variable].values[running], rtol=1e-12)
        return
    panels = [axes for axes in figure.axes if axes.get_visible()]
    names = [n for n in figures.GENERIC_PEAKS if np.isfinite(ds[n].values).any()]
    assert len(panels) == len(names)
    for axes, peak in zip(panels, names, strict=True):
        (line,) = [line for line in axes.lines if line.get_gid() is None and np.size(line.get_xdata()) > 1]
        assert_allclose(line.get_xdata(), ds.acceleration.values, rtol=1e-12)
        assert_allclose(line.get_ydata(), figures.QUANTITIES[peak].scale * ds[peak].values, rtol=1e-12)
        flagged = ds.any_saturation.values == 1.0
        (mark,) = _marks(axes, "saturation")
        assert_allclose(mark.get_xdata(), ds.acceleration.values[flagged], rtol=1e-12)
    (path,) = figures.render(name, datasets, [tmp_path / f"{name}.png"], study="acceleration")
    assert matplotlib.image.imread(path).shape[2] in (3, 4)


def test_a_generic_peak_figure_of_many_combinations_draws_their_median(datasets, monkeypatch):
    ds = datasets["roughness_spread"]
    monkeypatch.setattr(figures, "PEAK_LINES", 1)  # three realisations: more than one line
    spec = figures.figure_spec("peaks_road_class").drawn_from("roughness_spread")
    axes = spec.draw(spec, ds).axes[0]
    (median,) = [line for line in axes.lines if line.get_label() == "median"]
    assert_allclose(median.get_ydata(), 1e3 * ds.max_abs_midspan_displacement.median("realisation").values)
    assert_allclose(median.get_xdata(), [0.0, 1.0])
    assert [label.get_text() for label in axes.get_xticklabels()] == ["Class A", "Class C"]


def test_a_paper_figure_drawn_from_another_study_is_titled_by_that_study(datasets, tmp_path):
    copy = {"speed": datasets["speed"], "my_speeds": datasets["speed"]}
    own = figures.FIGURES["fig08"]
    assert own.drawn_from("speed") is own and own.heading == "Fig. 8: midspan displacement by speed"
    other = own.drawn_from("my_speeds")
    assert other.heading == "my_speeds: midspan displacement by speed"
    assert other.draw(other, copy["my_speeds"]).get_suptitle().startswith("my_speeds: ")
    figures.render("fig08", copy, [tmp_path / "fig08.png"], study="my_speeds")
    with pytest.raises(ValueError, match="name the study"):
        figures.render("histories", copy, [tmp_path / "histories.png"])


# -- what a figure needs of its study, checked before anything runs -----------------------------


def _outline(name: str, spec: dict) -> figures.StudyOutline:
    first = study.Grid(name, spec, str(ROOT / "config" / "cases"))[0]
    return figures.study_outline(name, spec, load_case(first.base, list(first.overrides)))


def test_a_figure_a_study_cannot_give_what_it_needs_is_refused_naming_both_and_what_is_missing():
    forces = {"base": "section4-bridge-moving-force.yaml", "vary": {"motion.acceleration": [0.0, 3.0]}}
    outlines = {
        "forces": _outline("forces", forces),
        "speed": _outline("speed", CONFIG["studies"]["speed"]),
        "sweep": _outline("sweep", {**CONFIG["studies"]["speed"], "keep_histories": False}),
        "one_span": _outline(
            "one_span", {**CONFIG["studies"]["continuous_acceleration"], "base": "section4-bridge.yaml"}
        ),
        "traffic": _outline("traffic", CONFIG["studies"]["traffic"]),
    }
    assert outlines["forces"].dims == ("acceleration",) and outlines["forces"].models == ("moving_force",)
    refused = {
        ("forces", "fig12"): "figure fig12 cannot be drawn from study forces: it shows body_acceleration, "
        "and the study's vehicles (moving_force) have no body",
        ("speed", "fig12"): "it draws along 'acceleration', which the study does not vary "
        "(its dimensions: entry_speed)",
        ("sweep", "fig08"): "it reads time histories, which the study does not keep",
        ("one_span", "continuous_moment"): "it reads the section 'span2_mid', which the study's deck has not",
        ("speed", "fig03"): "it has no place for the study's further dimension(s) entry_speed",
        ("speed", "fig20"): "studies.speed.figures: unknown figure 'fig20'",
        ("traffic", "traffic"): "figure traffic also reads the study 'traffic_following', which the config "
        "does not declare",
    }
    for (name, figure), message in refused.items():
        with pytest.raises(ValueError, match=re.escape(message)):
            figures.check_figures(name, [figure], outlines)
    figures.check_figures("forces", ["fig10", "fig13", "peaks_acceleration", "histories"], outlines)
    figures.check_figures("sweep", ["peaks_entry_speed"], outlines)


def test_generic_figures_are_peaks_along_each_varied_parameter_and_histories_when_kept():
    spread = _outline("spread", SMALL_SPREAD)
    assert figures.generic_figures(spread) == ["peaks_road_class", "peaks_realisation", "histories"]
    sweep = _outline("sweep", {**SMALL_SPREAD, "keep_histories": False})
    assert figures.generic_figures(sweep) == ["peaks_road_class", "peaks_realisation"]
    speeds = {"motion.speed": {"distribution": "uniform", "low": 8.0, "high": 12.0}}
    sampled = {
        "base": "drive-by-damage.yaml",
        "keep_histories": False,
        "sample": {"count": 2, "keys": speeds},
    }
    assert figures.generic_figures(_outline("sampled", sampled)) == ["peaks_entry_speed"]
