import sys

sys.stderr = open(snakemake.log[0], "w")

from vbi import io, study

tables = dict(zip(snakemake.params.studies, snakemake.input.tables))
io.write_text(study.contact_events(tables).to_csv(index=False), snakemake.output[0])
