# Stage 2: simulate the cases of every study, many cases per job (one rule per batch, so
# that each job declares exactly its per-case result files and its peak table).

for _study, _batches in BATCHES.items():
    for _index, _cases in enumerate(_batches):

        rule:
            name:
                f"simulate_{_study}_{_index:04d}"
            input:
                roughness=roughness_files(_cases),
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
