"""The bench's splits of the two issue-11 targets: they run the parts of a real run and name them.

Their figures are measurements to report (``python -m vbi.bench``), so nothing here asserts a time.
"""

import math
from pathlib import Path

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


def test_ratios_are_timed_in_turn_in_alternating_order():
    calls = []
    samples = bench._in_turn({"a": lambda: calls.append("a"), "b": lambda: calls.append("b")}, 3)
    # a warm-up round, then three timed ones, the order reversed every other round
    assert calls == ["b", "a", "a", "b", "b", "a", "a", "b"]
    assert [len(samples[name]) for name in ("a", "b")] == [3, 3]
    ratio, top, bottom = bench._ratio_in_turn(lambda: None, lambda: None, 3)
    assert all(math.isfinite(value) and value > 0.0 for value in (ratio, top, bottom))


def test_the_paired_bench_times_both_packages_in_alternation():
    own = Path(vbi.__file__).resolve().parent.parent
    figures = bench.paired(own, pairs=2, batch=3)
    assert figures["this"] == figures["other"] == str(own / "vbi" / "__init__.py")
    for target in ("standard", "peaks"):
        f = figures[target]
        assert f["pairs"] == 2
        assert f["ratio_q1"] <= f["ratio_median"] <= f["ratio_q3"]
        for name in ("this", "other"):
            assert 0.0 < f[f"{name}_fastest_s"] <= f[f"{name}_median_s"] < math.inf


def test_the_paired_bench_names_a_directory_without_vbi(tmp_path, capsys):
    assert bench.main(["--against", str(tmp_path)]) == 2
    message = capsys.readouterr().out
    assert message.startswith(f"error: --against {tmp_path}: no vbi package there")
    assert "Traceback" not in message


def test_the_paired_bench_reports_a_worker_that_fails(tmp_path, capsys):
    broken = tmp_path / "vbi"
    broken.mkdir()
    (broken / "__init__.py").write_text("raise ImportError('a broken checkout')\n")
    assert bench.main(["--against", str(tmp_path), "--pairs", "2", "--batch", "3"]) == 1
    message = capsys.readouterr().out
    assert message.startswith(f"error: the bench worker of other ({tmp_path}) ended without answering")
