# Stage 1: shared ISO 8608 roughness realisations, one NetCDF profile per (class, seed).
# Generating one takes milliseconds, so it runs inside the Snakemake process (no per-job
# interpreter start-up); the profile is a function of the settings and the seed alone.


rule roughness:
    output:
        f"{ROUGHNESS_DIR}/{{road_class}}-{{seed}}.nc",
    log:
        f"logs/roughness/{{road_class}}-{{seed}}.log",
    wildcard_constraints:
        road_class="[A-H]",
        seed=r"\d+",
    params:
        settings=config.get("roughness", {}),
    localrule: True
    run:
        vbi.study.write_roughness(
            wildcards.road_class, int(wildcards.seed), params.settings, output[0], log[0]
        )
