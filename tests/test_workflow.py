"""The real Snakemake workflow on the tiny .test configuration, in a temporary directory."""

import base64
import html
import json
import os
import re
import shutil
import signal
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from numpy.testing import assert_allclose

import vbi
import vbi.simulation
from vbi import figures, study, verification
from vbi.case import load_case

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]
CONFIG = ROOT / ".test" / "config" / "config.yaml"


def snakemake(workdir, *args, check=True, configfile=CONFIG):
    command = [*SNAKEMAKE, "--directory", str(workdir), "--configfile", str(configfile),
               "--config", f"cases_dir={ROOT / 'config' / 'cases'}", "--cores", "2", *args]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if check and done.returncode != 0:
        raise AssertionError(
            f"snakemake {' '.join(args)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-5000:]}"
        )
    return done


def planned_rules(dry_run_output):
    """Rule names of the job-stats table that a dry run prints."""
    lines = dry_run_output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("job "))
    rules = set()
    for line in lines[start + 2 :]:
        if not line.strip() or line.startswith("total"):
            break
        rules.add(line.split()[0])
    return rules


def _script_value(report: str, name: str):
    """The JSON value a script of the Snakemake report assigns to ``var <name>``."""
    start = report.index(f"var {name} = ", report.index(f'<script id="{name.replace("_", "-")}">'))
    value, _ = json.JSONDecoder().raw_decode(report, start + len(f"var {name} = "))
    return value


def _report_results(report: str) -> dict:
    """The files the Snakemake report holds: path -> its entry (caption, mime_type, data_uri)."""
    return _script_value(report, "results")


def _embedded(results: dict, path: str, mime_type: str) -> bytes:
    """The content of a file the Snakemake report embeds as a base64 data URI, of that type."""
    entry = results[path]
    assert entry["mime_type"] == mime_type, (path, entry["mime_type"])
    return base64.b64decode(entry["data_uri"].split("base64,", 1)[1])


class _Tables(HTMLParser):
    """The tables of an HTML text: each its caption and its rows of cell texts (header first)."""

    def __init__(self, text: str):
        super().__init__()
        self.tables, self._in = [], None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append({"caption": "", "rows": []})
        elif tag == "tr":
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self.tables[-1]["rows"][-1].append("")
        if tag in ("td", "th", "caption"):
            self._in = tag

    def handle_endtag(self, tag):
        if tag in ("td", "th", "caption"):
            self._in = None

    def handle_data(self, data):
        if self._in == "caption":
            self.tables[-1]["caption"] += data
        elif self._in:
            self.tables[-1]["rows"][-1][-1] += data.strip()


def _html_rows(text: str, caption: str = "") -> list[list[str]]:
    """The rows (cell texts) of the first table of an HTML text whose caption holds ``caption``."""
    (table, *_) = [table for table in _Tables(text).tables if caption in table["caption"]]
    return table["rows"]


def _figures_of(config: dict) -> dict[str, list[str]]:
    """Study -> the figures the workflow draws from it: its own, or the generic ones."""
    drawn = {}
    for name, spec in config["studies"].items():
        first = study.Grid(name, spec, str(ROOT / "config" / "cases"))[0]
        outline = figures.study_outline(name, spec, load_case(first.base, list(first.overrides)))
        drawn[name] = spec.get("figures") or figures.generic_figures(outline)
    return drawn


@pytest.fixture(scope="module")
def workflow_run(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("workflow")
    snakemake(workdir)
    (workdir / "reports").mkdir()
    snakemake(workdir, "--report", str(workdir / "reports" / "report.html"))
    return workdir


def test_every_declared_output_exists_and_is_valid(workflow_run):
    config = yaml.safe_load(CONFIG.read_text())
    results = workflow_run / "results"
    drawn = _figures_of(config)
    for name in config["studies"]:
        with xr.open_dataset(results / f"{name}.nc") as ds:
            assert ds.attrs["Conventions"] == "CF-1.10"
        assert (results / f"{name}_peaks.csv").read_text().startswith("case_id,")
        # each study's figures in its own directory: two studies may draw the same figure
        assert sorted(path.stem for path in (results / "figures" / name).glob("*.png")) == sorted(drawn[name])
        for figure in drawn[name]:
            image = matplotlib.image.imread(results / "figures" / name / f"{figure}.png")
            assert image.ndim == 3 and image.shape[0] > 200 and np.ptp(image) > 0
            assert (results / "figures" / name / f"{figure}.pdf").read_bytes().startswith(b"%PDF")
    # a study that lists no figures gets the generic ones: peaks against each varied parameter, histories
    assert drawn["traffic_following"] == ["peaks_start_position", "histories"]
    assert drawn["code_vehicles_continuous"] == ["peaks_preset", "peaks_entry_speed", "histories"]
    assert (results / "verification.csv").read_text().startswith("check,")
    report = (workflow_run / "reports" / "report.html").read_text(errors="replace")
    held = _report_results(report)
    # the report embeds every figure the studies make, byte for byte
    for name, names in drawn.items():
        for figure in names:
            path = results / "figures" / name / f"{figure}.png"
            assert _embedded(held, f"results/figures/{name}/{figure}.png", "image/png") == path.read_bytes()
    # the tables show in the report page: HTML renderings of the CSVs, embedded as text/html
    page = _embedded(held, "results/verification.html", "text/html")
    assert page == (results / "verification.html").read_bytes()
    rows = pd.read_csv(results / "verification.csv")
    assert list(rows.columns) == ["check", "reference", "value", "difference", "unit"]
    # Figs. 3-4: three checks, Fig. 8: one per speed, Fig. 13: two, section 4: two friction limits
    assert len(rows) == 3 + len(config["studies"]["speed"]["vary"]["motion.speed"]) + 2 + 2
    assert [row[0] for row in _html_rows(page.decode())] == ["check", *rows["check"]]
    assert "<strong>Verification table</strong>" in held["results/verification.html"]["caption"]
    # the flagged cases: the table the studies' peak tables give, shown in the report
    peaks = {name: results / f"{name}_peaks.csv" for name in config["studies"]}
    flagged = pd.read_csv(results / "flagged_cases.csv")
    expected = verification.flagged_cases(peaks)
    assert flagged.case_id.tolist() == expected.case_id.tolist() and len(flagged) > 0
    page = _embedded(held, "results/flagged_cases.html", "text/html")
    assert [row[1] for row in _html_rows(page.decode())] == ["case_id", *flagged.case_id]
    # each figure's caption counts its studies' flagged cases, from the flag table the workflow wrote
    for name, names in drawn.items():
        counts = pd.read_csv(results / f"{name}_flags.csv")
        assert counts["cases flagged"].tolist() == [
            int(flagged[flagged.study == name][flag].sum()) for flag in verification.FLAGS
        ]
        for figure in names:
            caption = held[f"results/figures/{name}/{figure}.png"]["caption"]
            shown = _html_rows(caption, f"study {name} ")
            assert shown == [list(counts.columns), *counts.astype(str).values.tolist()], (name, figure)
    # the traffic and code-vehicle families, each a figure drawn from two studies, with their captions
    assert {"traffic", "code_vehicles"} <= {figure for names in drawn.values() for figure in names}
    for caption in ("Beyond the paper: two vehicles on the deck.", "Beyond the paper: design-code vehicles"):
        assert caption in report
    # the studies' tables, each shown in the report as HTML with its caption
    for name, spec in config["studies"].items():
        for table in spec.get("tables", []):
            path = results / f"{name}_{table}.html"
            assert _embedded(held, f"results/{path.name}", "text/html") == path.read_bytes(), path.name
            assert (results / f"{name}_{table}.csv").exists()
    assert "The bridge frequency identified from the vehicle" in report
    # the drive-by family: the frequency read from the vehicle at 2 m/s, and the damage dataset
    identified = pd.read_csv(results / "drive_by_frequency_identified_frequency.csv").set_index(
        "entry_speed_m_s"
    )
    slow = identified.loc[2.0]
    assert abs(slow.contact_point_response_peak_hz / slow.fe_first_frequency_hz - 1.0) < 0.03
    damage = config["studies"]["drive_by_damage"]
    passes = damage["sample"]["count"] * len(damage["vary"]["bridge.damage"])
    with xr.open_dataset(results / "drive_by_damage.nc") as ds:
        for name in damage["signals"]["variables"]:
            assert ds[name].dims == ("pass", "position")
            assert ds[name].shape == (passes, damage["signals"]["positions"])
        assert (
            sorted(set(ds.damage_severity.values)) == [0.0, 0.3] and len(set(ds.road_seed.values)) == passes
        )
    assert not list((results / "cases").glob("drive_by_damage*"))  # no per-pass histories


#: A number a caption states: a numeral standing alone (sign, decimals, exponent), not part of
#: a name (``fig08``, ``span2_mid``, ``7-DOF``, ``LM1``, ``HL-93``, ``f1``, ``m/s^2``) nor of a
#: range's other end (both ends of ``8-12`` are numbers: :data:`RANGE`).
NUMBER = re.compile(r"(?<![\w.^-])[-+\u2212]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w^-])")

#: Both ends of a range ``a-b`` of two numerals.
RANGE = re.compile(r"(?<![\w.^-])(\d+(?:\.\d+)?)-(\d+(?:\.\d+)?)(?![\w^-])")

#: Text that names rather than measures, left out before numbers are read: figure, table,
#: section, equation, article, case, span, support and mode numbers (and lists and ranges of
#: them), DOIs, the years of citations after an author, and the names of standards.
IDENTIFIERS = re.compile(
    r"doi:\S+"
    r"|\b(?:[Ff]igs?\.|[Tt]able|[Ss]ections?|[Ee]qs?\.|[Aa]rt\.|[Cc]ases?|[Ss]pans?|[Ss]upports?|[Mm]odes?)"
    r"\s*\d+(?:\.\d+)*(?:\(\w\))?"
    r"(?:\s*(?:,|-|and)\s*(?:eqs?\.\s*)?\d+(?:\.\d+)*)*"
    r"|\b(?:[A-Z][a-z]+|al\.)\s+\(?(?:19|20)\d\d\)?"
    r"|\b(?:ISO|EN)\s+\d+(?:-\d+)*"
)

#: Factors from SI to the units captions and figures show numbers in (m/s to km/h, m to mm,
#: N to kN, a fraction to per cent).
DISPLAY_FACTORS = (1.0, 3.6, 1e3, 1e-3, 100.0)


def _numbers_of(value) -> list[float]:
    """Every number in a parsed YAML/JSON value (booleans left out; grids expanded)."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [float(value)]
    if isinstance(value, str):
        return [float(number.replace("\u2212", "-")) for number in NUMBER.findall(value)]
    if isinstance(value, dict):
        found = [number for item in value.values() for number in _numbers_of(item)]
        if set(value) in ({"start", "stop", "num"}, {"first", "count"}):
            found += _numbers_of(study.grid_values("grid", value))
        return found
    if isinstance(value, list | tuple):
        return [number for item in value for number in _numbers_of(item)]
    return []


def _caption_numbers(caption: str) -> list[tuple[float, float]]:
    """(value, half a unit of its last digit) of each number a caption's HTML states."""
    text = IDENTIFIERS.sub(" ", html.unescape(re.sub(r"<[^>]+>", " ", caption)))
    text = RANGE.sub(r"\1 \2", text)
    stated = []
    for numeral in NUMBER.findall(text):
        mantissa, _, exponent = numeral.replace("\u2212", "-").lower().partition("e")
        decimals = len(mantissa.partition(".")[2])
        stated.append((float(numeral.replace("\u2212", "-")), 0.5 * 10.0 ** (int(exponent or 0) - decimals)))
    return stated


def test_captions_state_no_number_the_inputs_and_the_written_tables_do_not_hold(workflow_run):
    """What counts: every caption of the built report (each figure's and table's, and the
    workflow's description), as text (tags stripped); in it, the numbers :data:`NUMBER` reads
    once :data:`IDENTIFIERS` are left out. Each must equal, to the precision it is written in
    (half a unit of its last digit), a value the run was given or wrote: a number of the config
    (grids expanded), of the validated cases every study ran (its dataset's ``cases``), of the
    base case files, or of any cell of the CSV tables in results/ (numbers in their text cells
    too), each in SI or in a display unit (:data:`DISPLAY_FACTORS`); or a setting the figures are
    drawn with (vbi.figures.BAND, in per cent)."""
    config = yaml.safe_load(CONFIG.read_text())
    results = workflow_run / "results"
    given = _numbers_of(config)
    for name, spec in config["studies"].items():
        given += _numbers_of(yaml.safe_load((ROOT / "config" / "cases" / spec["base"]).read_text()))
        with xr.open_dataset(results / f"{name}.nc") as ds:
            given += _numbers_of(json.loads(ds.attrs.get("cases", "[]")))
    for path in results.glob("*.csv"):
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
        given += [
            number for column in frame.columns for cell in frame[column] for number in _numbers_of(cell)
        ]
    given += [100.0 * value for value in figures.BAND]
    allowed = np.unique(np.concatenate([np.abs(given) * factor for factor in DISPLAY_FACTORS]))
    report = (workflow_run / "reports" / "report.html").read_text(errors="replace")
    captions = {path: entry["caption"] for path, entry in _report_results(report).items()}
    captions["workflow description"] = _script_value(report, "workflow_desc")
    assert len(captions) > 40 and all(captions.values())
    unheld = {}
    for path, caption in captions.items():
        for value, half in _caption_numbers(caption):
            nearest = np.searchsorted(allowed, abs(value))
            near = allowed[max(nearest - 1, 0) : nearest + 1]
            if not np.any(np.abs(near - abs(value)) <= half * (1 + 1e-9)):
                unheld.setdefault(path, []).append(value)
    assert not unheld, f"captions state numbers no input or table holds: {unheld}"


def test_stage_benchmarks_summarise_the_run(workflow_run):
    from vbi.bench import stages

    rows = {row["stage"]: row for row in stages(workflow_run)}
    config = yaml.safe_load(CONFIG.read_text())
    cases = str(ROOT / "config" / "cases")
    batches = sum(study.Grid(name, spec, cases).batch_count(study.batch_size_of(config, name))
                  for name, spec in config["studies"].items())  # fmt: skip
    assert rows["simulate"]["jobs"] == batches and rows["aggregate"]["jobs"] == len(config["studies"])
    assert rows["simulate"]["wall_s"] > 0 and 0 < rows["simulate"]["peak_rss_mb"] < 1024


def test_aggregated_values_equal_a_direct_library_run(workflow_run):
    config = yaml.safe_load(CONFIG.read_text())
    config["cases_dir"] = str(ROOT / "config" / "cases")
    cases = study.studies(config)
    spec = next(c for c in cases["acceleration"] if c.coords["acceleration"] == 3.0)
    direct = vbi.simulate(study.case_of(spec, str(ROOT / "config" / "cases")))
    with xr.open_dataset(workflow_run / "results" / "acceleration.nc") as ds:
        stored = ds.sel(acceleration=3.0).dropna("time", subset=["midspan_displacement"])
        assert_allclose(
            stored.midspan_displacement.values, direct.midspan_displacement.values, rtol=0, atol=0
        )
        assert_allclose(
            stored.hinge_horizontal_reaction.values, direct.hinge_horizontal_reaction.values, atol=0
        )
        assert_allclose(stored.max_abs_midspan_displacement, np.abs(direct.midspan_displacement).max())
    rough = next(c for c in cases["roughness_spread"] if c.coords == {"road_class": "B", "realisation": 2})
    direct = vbi.simulate(study.case_of(rough, str(workflow_run / "results" / "roughness")))
    with xr.open_dataset(workflow_run / "results" / "roughness_spread.nc") as ds:
        stored = ds.sel(road_class="B").isel(realisation=1)
        assert int(stored.seed) == 2
        assert_allclose(stored.max_abs_body_acceleration, np.abs(direct.body_acceleration).max(), rtol=1e-12)


def test_rerun_after_success_does_nothing_and_deleting_a_case_reruns_only_its_batch(workflow_run):
    assert "Nothing to be done" in snakemake(workflow_run, "-n").stdout
    victim = workflow_run / "results" / "cases" / "acceleration" / "acceleration-0001.nc"
    victim.unlink()
    rules = planned_rules(snakemake(workflow_run, "-n", "--quiet", "rules").stdout)
    assert "simulate_acceleration_0000" in rules and "aggregate" in rules
    assert not any(rule.startswith("simulate_") and "acceleration" not in rule for rule in rules)
    assert "figures_yang_wu_constant" not in rules
    snakemake(workflow_run)
    assert victim.exists()


def test_the_readme_s_own_study_config_plans_the_jobs_it_says(tmp_path):
    """README, Adding a study: its my-studies.yaml (no roughness section: the schema's defaults)
    plans, and its dry run lists as many jobs as the comment beside the command says."""
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Adding a study")[1]
    example = tmp_path / "my-studies.yaml"
    example.write_text(section.split("```yaml\n")[1].split("```")[0])
    promised = int(re.search(r"my-studies\.yaml -n +# (\d+) jobs, nothing run", section).group(1))
    done = snakemake(tmp_path, "-n", configfile=example)
    assert re.search(rf"^total\s+{promised}$", done.stdout, re.M), done.stdout[-1500:]


def test_bad_config_is_rejected_naming_the_key(tmp_path):
    config = yaml.safe_load(CONFIG.read_text())
    config["studies"]["acceleration"]["vary"] = {"motion.acceleraton": [1.0]}
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0
    assert "motion: unknown key(s) acceleraton" in done.stdout + done.stderr
    config["studies"]["acceleration"]["vary"] = {"motion.acceleration": []}
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0 and "vary" in done.stdout + done.stderr
    config["studies"]["acceleration"]["vary"] = {"motion.speed": [20.0, -5.0]}
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert (
        done.returncode != 0 and "motion.speed: got -5.0, expected a value > 0" in done.stdout + done.stderr
    )
    config["studies"]["acceleration"]["vary"] = {"motion.acceleration": [0.0]}
    config["studies"]["drive_by_damage"]["sample"]["keys"]["motion.speed"] = {
        "distribution": "uniform",
        "low": 8.0,
    }
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0 and "'high' is a required property" in done.stdout + done.stderr
    assert "['sample']['keys']['motion.speed']" in done.stdout + done.stderr  # names the drawn key
    config["batch_sise"] = 3
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0 and "batch_sise" in done.stdout + done.stderr
    # a study given twice: the loader kept the second and the first vanished without a word
    text = CONFIG.read_text()
    bad.write_text(text.replace("studies:\n", "studies:\n  speed: {base: section4-bridge.yaml}\n", 1))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0 and "the key 'speed' is given twice" in done.stdout + done.stderr
    assert not (tmp_path / "results").exists()


def test_a_study_s_figures_are_checked_before_anything_runs_and_two_studies_may_draw_one(tmp_path):
    config = yaml.safe_load(CONFIG.read_text())
    speed = config["studies"]["speed"]
    config["studies"]["speed_damped"] = {**speed, "set": {**speed["set"], "bridge.damping_ratio": 0.05}}
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", "--quiet", "rules", configfile=good)  # no AmbiguousRuleException
    assert {"figures_speed", "figures_speed_damped"} <= planned_rules(done.stdout)
    for name in ("speed", "speed_damped"):
        target = f"results/figures/{name}/fig08.png"
        planned = snakemake(tmp_path, target, "-n", "--quiet", "rules", configfile=good).stdout
        assert f"figures_{name}" in planned_rules(planned)
    config["studies"]["forces"] = {
        "base": "section4-bridge-moving-force.yaml",
        "set": {"bridge.elements": 10, "solver.time_step": 0.01},
        "vary": {"motion.acceleration": [-3.0, 3.0]},
        "figures": ["fig10", "fig12"],
    }
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0
    assert (
        "studies.forces.figures: figure fig12 cannot be drawn from study forces: it shows "
        "body_acceleration, and the study's vehicles (moving_force) have no body" in done.stdout + done.stderr
    )
    config["studies"]["forces"]["figures"] = ["fig08"]
    bad.write_text(yaml.safe_dump(config))
    done = snakemake(tmp_path, "-n", check=False, configfile=bad)
    assert done.returncode != 0 and (
        "figure fig08 cannot be drawn from study forces: it draws along 'entry_speed', which the study "
        "does not vary (its dimensions: acceleration)" in done.stdout + done.stderr
    )
    assert not (tmp_path / "results").exists()


def test_sweep_values_equal_direct_library_runs_of_sampled_cases(tmp_path):
    sweep = ROOT / ".test" / "config" / "sweep.yaml"
    snakemake(tmp_path, configfile=sweep)
    config = yaml.safe_load(sweep.read_text())
    config["cases_dir"] = str(ROOT / "config" / "cases")
    cases = study.studies(config)["sweep"]
    with xr.open_dataset(tmp_path / "results" / "sweep.nc") as ds:
        assert ds.dynamic_amplification.dims == ("road_class", "realisation", "entry_speed", "acceleration")
        for spec in (cases[0], cases[17], cases[-1]):
            direct = study.peaks(
                vbi.simulation.run(study.case_of(spec, str(tmp_path / "results" / "roughness")))
            )
            where = {k: v for k, v in spec.coords.items() if k != "realisation"}
            stored = ds.sel(where).sel(
                realisation=int(np.flatnonzero(ds.seed.values == spec.coords["realisation"])[0])
            )
            for name in ("dynamic_amplification", "max_abs_body_acceleration", "min_hinge_reaction"):
                assert float(stored[name]) == direct[name], (spec.case_id, name)
    table = (tmp_path / "results" / "sweep_code_comparison.csv").read_text()
    assert table.startswith("road_class,entry_speed_kmh,cases,median_amplification")
    assert (tmp_path / "results" / "figures" / "sweep" / "sweep_speed.png").exists()


def test_interrupted_run_resumes_without_trusting_partial_files(tmp_path):
    process = subprocess.Popen(
        [*SNAKEMAKE, "--directory", str(tmp_path), "--configfile", str(CONFIG),
         "--config", f"cases_dir={ROOT / 'config' / 'cases'}", "--cores", "1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    cases = tmp_path / "results" / "cases"
    try:
        for _ in range(600):
            if cases.exists() and any(cases.rglob("*.nc")):
                break
            try:
                process.wait(timeout=0.1)
                break
            except subprocess.TimeoutExpired:
                pass
        os.killpg(process.pid, signal.SIGKILL)  # the whole run, jobs included, as a power cut would
    finally:
        process.wait()
    for path in (tmp_path / "results").rglob("*.nc"):
        assert not path.name.startswith(".")  # unfinished writes keep a hidden .tmp name
        with xr.open_dataset(path):  # anything with the final name is complete
            pass
    snakemake(tmp_path, "--unlock")  # a killed run leaves its lock
    snakemake(tmp_path, "--rerun-incomplete")
    assert "Nothing to be done" in snakemake(tmp_path, "-n").stdout
    shutil.rmtree(tmp_path / ".snakemake", ignore_errors=True)
