# Stage 3: one dataset per study (varied parameters as dimensions), its peak table and
# the units of the table's columns.


rule aggregate:
    input:
        histories=study_case_files,
        tables=study_batch_tables,
        signals=study_batch_signals,
    output:
        dataset=f"{RESULTS}/{{study}}.nc",
        peaks=report(
            f"{RESULTS}/{{study}}_peaks.csv",
            caption="../report/peaks.rst",
            category="Tables",
            labels={"study": "{study}", "table": "peaks"},
        ),
        units=report(
            f"{RESULTS}/{{study}}_peaks_units.csv",
            caption="../report/peaks_units.rst",
            category="Tables",
            labels={"study": "{study}", "table": "peaks units"},
        ),
    log:
        f"logs/aggregate/{{study}}.log",
    benchmark:
        f"benchmarks/aggregate/{{study}}.tsv"
    wildcard_constraints:
        study="|".join(STUDIES) or "none",
    params:
        batch_size=batch_size_param,
    script:
        "../scripts/aggregate.py"
