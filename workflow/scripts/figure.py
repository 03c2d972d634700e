import sys

sys.stderr = open(snakemake.log[0], "w")

from pathlib import Path

import xarray as xr

from vbi import figures

datasets = {}
for name, path in zip(snakemake.params.studies, snakemake.input.datasets):
    with xr.open_dataset(path) as dataset:
        datasets[name] = dataset.load()
for name in snakemake.params.figures:
    paths = [path for path in snakemake.output if Path(path).stem == name]
    figures.render(name, datasets, paths, study=snakemake.params.study)
