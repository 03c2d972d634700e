"""The bench's splits of the two issue-11 targets: they run the parts of a real run and name them.

Their figures are measurements to report (``python -m vbi.bench``), so nothing here asserts a time.
"""

import math

import vbi
from vbi import bench


def test_the_direct_split_runs_the_parts_of_a_simulate():
    parts = bench.direct_split(bench.cases()["coupled"], 1)
    assert list(parts) == ["whole", "setup", "solve", "outputs", "dataset"]
    assert all(math.isfinite(seconds) and seconds > 0.0 for seconds in parts.values())


def test_the_peaks_batch_split_runs_the_parts_of_a_peaks_only_simulate_many():
    coupled = bench.cases()["coupled"]
    batch = [vbi.load_case(coupled, [f"motion.acceleration={a}"]) for a in (-1.0, 0.5, 1.5)]
    parts = bench.peaks_batch_split(batch, 1)
    assert list(parts) == ["whole", "setup", "solve", "outputs"]
    assert all(math.isfinite(seconds) and seconds > 0.0 for seconds in parts.values())
