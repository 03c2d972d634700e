import sys

sys.stderr = open(snakemake.log[0], "w")

import xarray as xr

from vbi import io, verification

datasets = {}
for name, path in zip(snakemake.params.studies, snakemake.input.datasets):
    with xr.open_dataset(path) as dataset:
        datasets[name] = dataset.load()
table = verification.verification_table(datasets)
io.write_text(table.to_csv(index=False), snakemake.output.csv)
io.write_text(verification.html_table(table, "Verification table"), snakemake.output.html)
