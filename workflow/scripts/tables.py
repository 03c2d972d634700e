import sys

sys.stderr = open(snakemake.log[0], "w")

import xarray as xr

from vbi import figures, io, verification

with xr.open_dataset(snakemake.input.dataset) as dataset:
    dataset = dataset.load()
for name, csv, html in zip(snakemake.params.tables, snakemake.output.csv, snakemake.output.html):
    table = figures.TABLES[name](dataset)
    io.write_text(table.to_csv(index=False), csv)
    io.write_text(verification.html_table(table, f"{snakemake.params.study}: {name}"), html)
