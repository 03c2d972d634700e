import sys

sys.stderr = open(snakemake.log[0], "w")

import xarray as xr

from vbi import figures

with xr.open_dataset(snakemake.input.dataset) as dataset:
    dataset = dataset.load()
for name in snakemake.params.figures:
    paths = [path for path in snakemake.output if path.rsplit("/", 1)[-1].rsplit(".", 1)[0] == name]
    figures.render(name, {figures.FIGURES[name].study: dataset}, paths)
