import sys

sys.stderr = open(snakemake.log[0], "w")

from vbi import io
from vbi.precompile import precompile

report = precompile(snakemake.wildcards.part)
print(report, file=sys.stderr)
io.write_text(report + "\n", snakemake.output[0])
