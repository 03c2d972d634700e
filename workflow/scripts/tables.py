import sys

sys.stderr = open(snakemake.log[0], "w")

import xarray as xr

from vbi import figures, io

with xr.open_dataset(snakemake.input.dataset) as dataset:
    dataset = dataset.load()
for name, path in zip(snakemake.params.tables, snakemake.output):
    io.write_text(figures.TABLES[name](dataset).to_csv(index=False), path)
