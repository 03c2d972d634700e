# vbi: the reproduction of Yu et al. (2018) and parameter sweeps, as one workflow.
# Stages: roughness realisations and the compiled solvers (precompile) -> batched simulations ->
# study datasets -> figures -> report.
from snakemake.utils import min_version, validate

min_version("9.0")


# The paper's studies by default; `--configfile config/sweep.yaml` (or .test/...) replaces them.
if not config.get("studies"):

    configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/roughness.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/figures.smk"


rule all:
    input:
        case_outputs,
        study_datasets,
        figure_files,
        table_files,
        verification_table,
        contact_events_table,
