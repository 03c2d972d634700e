import sys

sys.stderr = open(snakemake.log[0], "w")

from pathlib import Path

from vbi import io, study

for path in snakemake.output.profiles:
    road_class, seed = Path(path).stem.rsplit("-", 1)
    study.write_roughness(road_class, int(seed), snakemake.params.settings, path)
    print(f"class {road_class} seed {seed} -> {path}", file=sys.stderr)
io.write_text("".join(f"{path}\n" for path in snakemake.output.profiles), snakemake.output.manifest)
