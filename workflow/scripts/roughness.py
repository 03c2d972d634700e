import sys

sys.stderr = open(snakemake.log[0], "w")

from pathlib import Path

from vbi import study

for path in snakemake.output:
    road_class, seed = Path(path).stem.rsplit("-", 1)
    study.write_roughness(road_class, int(seed), snakemake.params.settings, path)
    print(f"class {road_class} seed {seed} -> {path}", file=sys.stderr)
