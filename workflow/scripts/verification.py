import sys

sys.stderr = open(snakemake.log[0], "w")

import xarray as xr

from vbi import figures, io

datasets = {}
for name, path in zip(snakemake.params.studies, snakemake.input.datasets):
    with xr.open_dataset(path) as dataset:
        datasets[name] = dataset.load()
table = figures.verification_table(datasets)
io.write_text(table.to_csv(index=False), snakemake.output[0])
