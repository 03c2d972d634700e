# Helpers of the workflow: the study tables (from vbi.study) and the target functions.
# lint: rules name no conda environment or container: the workflow runs in the project's
# own virtual environment (README Quick start), which installs vbi and Snakemake from PyPI.
import functools

import vbi.case
import vbi.figures
import vbi.precompile
import vbi.study
import vbi.verification

# a key given twice in a config file: Snakemake's loader keeps the last one silently (a study
# would vanish), so each file is read again by vbi's, which refuses it naming the key
for _path in workflow.configfiles:
    with open(_path) as _text:
        vbi.case.parse_yaml(_text.read(), str(_path))

# the config as validated (Snakefile): the schema has filled its defaults in
RESULTS = config["results_dir"]
ROUGHNESS_DIR = vbi.study.roughness_dir(config)
# the reports of the precompile jobs (workflow/rules/simulate.smk): every simulation waits for them
PRECOMPILED = [f"{RESULTS}/.precompiled/{part}.txt" for part in vbi.precompile.PARTS]
# the list of profiles, written by the roughness job after them
ROUGHNESS_MANIFEST = f"{ROUGHNESS_DIR}/profiles.txt"
# each study a sequence of cases built on demand: a sweep's cases are never all built here
STUDIES = vbi.study.grids(config)
for _name, _cases in STUDIES.items():
    vbi.study.check_study(_name, config["studies"][_name], _cases)
    vbi.study.check_roughness(config, _name, _cases)


def keeps_histories(study):
    return config["studies"][study]["keep_histories"]


def keeps_signals(study):
    """A drive-by dataset: the study keeps signals along the deck (vbi.study.pass_signals)."""
    return bool(config["studies"][study].get("signals"))


def batch_size(study):
    """Cases a job: the study's batch_size, else the config's (default in the schema)."""
    return vbi.study.batch_size_of(config, study)


ROUGHNESS_FILES = sorted(
    {path for grid in STUDIES.values() for path in grid.road_files(ROUGHNESS_DIR)}
)
# studies that keep per-case histories (small: the paper's) get one rule a batch, which
# declares its case files; peaks-only studies (sweeps) share one rule with wildcards, and
# so do the drive-by datasets (one signals file a batch)
ROUGH_STUDIES = {
    name for name, grid in STUDIES.items() if grid.road_files(ROUGHNESS_DIR)
}
HISTORY_STUDIES = [name for name in STUDIES if keeps_histories(name)]
SIGNAL_STUDIES = [name for name in STUDIES if keeps_signals(name)]
PEAK_STUDIES = [
    name for name in STUDIES if not keeps_histories(name) and name not in SIGNAL_STUDIES
]
BATCHES = {
    name: vbi.study.batches(list(STUDIES[name]), batch_size(name))
    for name in HISTORY_STUDIES
}


def batch_count(study):
    return STUDIES[study].batch_count(batch_size(study))


def batch_study(wildcards):
    """The study of a peaks-only batch job."""
    return wildcards.study


def batch_index(wildcards):
    """The index of a peaks-only batch job."""
    return int(wildcards.batch)


def batch_signals_spec(wildcards):
    """The signals section of a drive-by dataset's study (vbi.study.pass_signals)."""
    return config["studies"][wildcards.study]["signals"]


def batch_size_param(wildcards):
    """The batch size of a study (a parameter of its aggregate: a new size re-aggregates)."""
    return batch_size(wildcards.study)


def study_roughness_files(wildcards):
    """What a peaks-only batch waits for: the roughness manifest, if its study is rough."""
    return [ROUGHNESS_MANIFEST] if wildcards.study in ROUGH_STUDIES else []


def case_file(spec):
    return f"{RESULTS}/cases/{spec.study}/{spec.case_id}.nc"


def batch_table(study, index):
    return f"{RESULTS}/batches/{study}/batch-{index:04d}.csv"


def batch_signals(study, index):
    return f"{RESULTS}/batches/{study}/batch-{index:04d}.nc"


def roughness_files(cases):
    """The shared roughness realisations a list of cases rides, one per (class, seed)."""
    return sorted(
        {spec.road_file(ROUGHNESS_DIR) for spec in cases if spec.road is not None}
    )


def case_files_of(study):
    return (
        [case_file(spec) for spec in STUDIES[study]] if keeps_histories(study) else []
    )


def batch_tables_of(study):
    return [batch_table(study, i) for i in range(batch_count(study))]


def batch_signals_of(study):
    if not keeps_signals(study):
        return []
    return [batch_signals(study, i) for i in range(batch_count(study))]


def study_case_files(wildcards):
    return case_files_of(wildcards.study)


def study_batch_tables(wildcards):
    return batch_tables_of(wildcards.study)


def study_batch_signals(wildcards):
    return batch_signals_of(wildcards.study)


def case_outputs(wildcards):
    """Every per-case result and batch table: targets themselves, so that deleting one
    re-runs its batch and what depends on it (Snakemake does not re-create a missing
    intermediate file whose consumers are up to date)."""
    return [
        path
        for study in STUDIES
        for path in case_files_of(study)
        + batch_tables_of(study)
        + batch_signals_of(study)
    ]


def study_datasets(wildcards):
    return [
        f"{RESULTS}/{study}{suffix}"
        for suffix in (".nc", "_peaks.csv", "_peaks_units.csv")
        for study in STUDIES
    ]


@functools.cache
def study_outline(study):
    """What the dataset of ``study`` will hold (vbi.figures.study_outline), from its config
    and its first case: what its figures may read."""
    first = STUDIES[study][0]
    case = vbi.case.load_case(first.base, list(first.overrides))
    return vbi.figures.study_outline(study, config["studies"][study], case)


def study_figures():
    """Study -> the figures drawn from it: its config ``figures``, or, listing none, the
    generic ones (vbi.figures.generic_figures: peaks against each varied parameter, and a few
    cases' histories when it keeps them)."""
    figures = {
        study: list(
            spec.get("figures") or vbi.figures.generic_figures(study_outline(study))
        )
        for study, spec in config["studies"].items()
    }
    return {study: names for study, names in figures.items() if names}


def figure_studies(study):
    """The studies whose datasets the figures of ``study`` read: itself, then those its
    figures compare it with (``vbi.figures.figure_spec(name).also``). Checks before anything
    runs that each can give what its figures need (vbi.figures.check_figures): an error names
    the study, the figure and what is missing."""
    names = study_figures()[study]
    vbi.figures.check_figures(
        study, names, {other: study_outline(other) for other in STUDIES}
    )
    needed = [study]
    for name in names:
        needed += [
            other for other in vbi.figures.figure_spec(name).also if other not in needed
        ]
    return needed


def figure_caption(figure):
    """The caption file of a figure (workflow/report/, vbi.figures.FigureSpec.caption)."""
    return f"../report/{vbi.figures.figure_spec(figure).caption or figure}.rst"


def flag_table(study):
    """The table of how many cases of ``study`` each physics flag marks (vbi.verification)."""
    return f"{RESULTS}/{study}_flags.csv"


def flag_caption(studies):
    """The reST that shows the flag tables of ``studies`` in a caption (``{{ snakemake.params.flags }}``
    in workflow/report/*.rst): a csv-table read from each file when the report is built.
    """
    return "".join(
        f"\n\n.. csv-table:: Cases the runs flagged, study {study} ({flag_table(study)})\n"
        f"   :file: {flag_table(study)}\n   :header-rows: 1\n"
        for study in studies
    )


def study_tables():
    """Study -> the tables built from it: its flag table, then its config ``tables``."""
    return {
        study: ["flags", *spec.get("tables", [])]
        for study, spec in config["studies"].items()
    }


def table_files(wildcards):
    return [
        f"{RESULTS}/{study}_{table}.{ext}"
        for study, tables in study_tables().items()
        for table in tables
        for ext in ("csv", "html")
    ]


def figure_files(wildcards):
    return [
        f"{RESULTS}/figures/{study}/{name}.{ext}"
        for study, names in study_figures().items()
        for name in names
        for ext in ("png", "pdf")
    ]


def verification_table(wildcards):
    """The verification table (CSV, and HTML for the report), when the paper's verification
    studies are configured."""
    needed = set(vbi.verification.VERIFICATION_STUDIES)
    if not needed <= set(STUDIES):
        return []
    return [f"{RESULTS}/verification.{ext}" for ext in ("csv", "html")]


def contact_events_table(wildcards):
    """The tables of the cases the runs flagged (every study's): those in which a tyre left
    the deck or road, and every flagged case (vbi.verification.FLAGS); CSV and HTML."""
    return [
        f"{RESULTS}/{table}.{ext}"
        for table in ("contact_events", "flagged_cases")
        for ext in ("csv", "html")
    ]
