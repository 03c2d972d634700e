import sys

sys.stderr = open(snakemake.log[0], "w")

from vbi import study

study.write_study(
    snakemake.config,
    snakemake.wildcards.study,
    list(snakemake.input.tables),
    list(snakemake.input.histories),
    snakemake.output.dataset,
    snakemake.output.peaks,
    list(snakemake.input.signals),
)
study.write_peaks_units(
    snakemake.config, snakemake.wildcards.study, snakemake.output.peaks, snakemake.output.units
)
