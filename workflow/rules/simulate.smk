# Stage 2: simulate the cases of every study, many cases per job. A study that keeps
# histories has one rule per batch, so that each job declares exactly its per-case result
# files and its peak table; peaks-only studies (sweeps of up to a million cases) share one
# rule with wildcards, which plans in seconds: each job builds only its own cases. Drive-by
# datasets (studies with signals) do the same, each batch writing its passes' signals too.
# Every simulate job waits for the two precompile jobs, which compile the solvers' kernels
# side by side into numba's on-disk cache (vbi.precompile): on a cold cache each job would
# otherwise compile them itself, the first two on 2 cores both, and on a cluster every job
# that starts before one has finished. With a warm cache they only load it.


rule precompile:
    output:
        f"{RESULTS}/.precompiled/{{part}}.txt",
    log:
        "logs/precompile/{part}.log",
    benchmark:
        "benchmarks/precompile/{part}.tsv"
    wildcard_constraints:
        part="|".join(vbi.precompile.PARTS),
    priority: 1  # before the roughness job: with a warm cache they are the shorter jobs
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/precompile.py"


for _study, _batches in BATCHES.items():
    for _index, _cases in enumerate(_batches):

        rule:
            name:
                f"simulate_{_study}_{_index:04d}"
            input:
                roughness=roughness_files(_cases),
                kernels=PRECOMPILED,
            output:
                peaks=batch_table(_study, _index),
                histories=(
                    [case_file(spec) for spec in _cases]
                    if keeps_histories(_study)
                    else []
                ),
            log:
                f"logs/simulate/{_study}/batch-{_index:04d}.log",
            benchmark:
                f"benchmarks/simulate/{_study}/batch-{_index:04d}.tsv"
            resources:
                mem_mb=1000,
                runtime=30,
            params:
                study=_study,
                batch=_index,
            script:
                "../scripts/simulate.py"


rule simulate_peaks:
    input:
        roughness=study_roughness_files,
        kernels=PRECOMPILED,
    output:
        peaks=f"{RESULTS}/batches/{{study}}/batch-{{batch}}.csv",
    log:
        f"logs/simulate/{{study}}/batch-{{batch}}.log",
    benchmark:
        f"benchmarks/simulate/{{study}}/batch-{{batch}}.tsv"
    wildcard_constraints:
        study="|".join(PEAK_STUDIES) or "none",
        batch="[0-9]+",
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=batch_study,
        batch=batch_index,
    script:
        "../scripts/simulate.py"


rule simulate_signals:
    input:
        roughness=study_roughness_files,
        kernels=PRECOMPILED,
    output:
        peaks=f"{RESULTS}/batches/{{study}}/batch-{{batch}}.csv",
        signals=f"{RESULTS}/batches/{{study}}/batch-{{batch}}.nc",
    log:
        f"logs/simulate/{{study}}/batch-{{batch}}.log",
    benchmark:
        f"benchmarks/simulate/{{study}}/batch-{{batch}}.tsv"
    wildcard_constraints:
        study="|".join(SIGNAL_STUDIES) or "none",
        batch="[0-9]+",
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=batch_study,
        batch=batch_index,
        signals=batch_signals_spec,
    script:
        "../scripts/simulate.py"
