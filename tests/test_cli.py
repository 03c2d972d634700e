"""The command line: results are written only where they can be written safely."""

import json
import os

import pytest

from vbi.cli import main


def _run(case_path, output, *extra):
    return main(["run", str(case_path("section4-bridge-moving-force")), "-o", str(output), *extra])


def test_an_existing_result_is_kept_unless_forced(tmp_path, case_path, capsys):
    output = tmp_path / "out.nc"
    assert _run(case_path, output) == 0
    before = output.stat().st_mtime_ns
    assert _run(case_path, output) == 2
    assert "exists: pass --force to replace it" in capsys.readouterr().err
    assert output.stat().st_mtime_ns == before
    assert _run(case_path, output, "--force") == 0


def test_a_target_that_is_not_a_regular_file_is_refused(tmp_path, case_path, capsys):
    real = tmp_path / "real.nc"
    real.write_text("keep me")
    link = tmp_path / "link.nc"
    os.symlink(real, link)
    assert _run(case_path, link, "--force") == 2
    assert "is not a regular file: refusing to replace it" in capsys.readouterr().err
    assert link.is_symlink() and real.read_text() == "keep me"
    assert _run(case_path, tmp_path, "--force") == 2  # a folder


def test_a_missing_folder_is_an_error_not_created(tmp_path, case_path, capsys):
    output = tmp_path / "missing" / "out.nc"
    assert _run(case_path, output) == 2
    assert "the folder" in capsys.readouterr().err and not output.parent.exists()


def test_a_result_not_named_nc_is_written_with_a_warning(tmp_path, case_path, capsys):
    assert _run(case_path, tmp_path / "out.dat") == 0
    assert "does not end in .nc" in capsys.readouterr().err


def test_modes_needs_a_positive_count(case_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["modes", str(case_path("section4-bridge")), "--count", "0"])
    assert stop.value.code == 2
    assert "expected a count >= 1" in capsys.readouterr().err
    # more modes than the model has: all of them, and a note that says so (50 elements: 150 DOFs)
    assert main(["modes", str(case_path("section4-bridge")), "--count", "1000", "--json"]) == 0
    listed = capsys.readouterr()
    assert len(json.loads(listed.out)) == 150 and "has 150 modes; all are listed" in listed.err


def test_ctrl_c_is_one_line_and_exit_130_with_nothing_written(tmp_path, case_path, capsys, monkeypatch):
    import vbi

    def interrupted(case):
        raise KeyboardInterrupt

    monkeypatch.setattr(vbi, "simulate", interrupted)
    output = tmp_path / "out.nc"
    assert _run(case_path, output) == 130
    assert capsys.readouterr().err.strip() == "interrupted: nothing written"
    assert list(tmp_path.iterdir()) == []


def test_vehicles_lists_every_preset_with_units_and_sources(capsys):
    import json

    from vbi.presets import PRESETS

    assert main(["vehicles", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [entry["name"] for entry in listed] == list(PRESETS)
    hl93 = next(entry for entry in listed if entry["name"] == "aashto_hl93_truck")
    assert hl93["model"] == "moving_force" and "AASHTO" in hl93["source"]
    assert hl93["values"]["axle_loads"] == {"value": [35e3, 145e3, 145e3], "units": "N"}
    assert all(entry["source"] for entry in listed)

    assert main(["vehicles"]) == 0
    text = capsys.readouterr().out
    for name, preset in PRESETS.items():
        assert f"{name} ({preset.section['model']})" in text
        assert preset.source in text
    assert "axle_loads" in text and "[35000.0, 145000.0, 145000.0] [N]" in text


def test_roughness_options_beside_a_case_are_refused_not_ignored(tmp_path, case_path, capsys):
    out = tmp_path / "road.nc"
    assert main(["roughness", str(case_path("section4-bridge")), "--class", "E", "-o", str(out)]) == 2
    assert "--class: the case's road section sets the profile" in capsys.readouterr().err
    assert not out.exists()


def test_roughness_without_a_case_takes_the_case_schema_s_defaults(tmp_path):
    from vbi import roughness
    from vbi.case import schema

    out = tmp_path / "road.nc"
    assert main(["roughness", "--seed", "4", "-o", str(out)]) == 0
    written = roughness.read_profile(out)
    iso = schema()["$defs"]["road_iso8608"]["properties"]
    assert list(written.attrs["band"]) == iso["band"]["default"]
    assert written.attrs["road_class"] == iso["class"]["default"]
    assert written.attrs["track_spacing"] == iso["track_spacing"]["default"]


def test_vbi_keys_lists_every_key_a_case_uses_with_its_default(load, capsys):
    assert main(["keys", "--json"]) == 0
    entries = {entry["key"].split(" (")[0]: entry for entry in json.loads(capsys.readouterr().out)}
    case = load("section4-bridge")

    def paths(node, prefix=""):
        for key, value in node.items():
            yield f"{prefix}{key}"
            if isinstance(value, dict):
                yield from paths(value, f"{prefix}{key}.")

    assert set(paths(case)) <= set(entries)  # every key of a filled case is documented
    assert entries["tyres.friction_coefficient"]["default"] == 0.823
    assert "[m]" in entries["motion.start_position"]["description"]
    assert "vehicles[].motion.direction" in entries
    assert main(["keys", "solver"]) == 0
    assert capsys.readouterr().out.startswith("solver: object")


def test_limits_explain_a_limit_that_does_not_apply(case_path, capsys):
    assert main(["limits", str(case_path("quarter-car"))]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "does not apply (every wheel drives" in out


def test_a_figure_format_matplotlib_cannot_write_is_refused_before_anything_is_written(tmp_path, capsys):
    profile, figure = tmp_path / "r.nc", tmp_path / "r.xyz"
    assert main(["roughness", "-o", str(profile), "--plot", str(figure)]) == 2
    assert "r.xyz: a figure is written as one of" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_profile_and_its_figure_are_written_both_or_neither(tmp_path, capsys, monkeypatch):
    """The system refusing a write (a full disk, here raised where the file is written) is one
    line and exit 1 and leaves nothing; a figure that fails leaves no profile either, and a
    profile replaced with --force is kept until both are written."""
    from vbi import plots, roughness

    profile, figure = tmp_path / "r.nc", tmp_path / "r.png"

    def full_disk(*args):
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as patch:
        patch.setattr(roughness, "write_profile", full_disk)
        assert main(["roughness", "-o", str(profile), "--plot", str(figure)]) == 1
    error = capsys.readouterr().err
    assert "No space left on device; nothing written" in error and "Traceback" not in error
    assert list(tmp_path.iterdir()) == []
    profile.write_text("an earlier profile")
    with monkeypatch.context() as patch:
        patch.setattr(plots, "plot_profile", full_disk)
        assert main(["roughness", "-o", str(profile), "--plot", str(figure), "--force"]) == 1
    assert [p.name for p in tmp_path.iterdir()] == ["r.nc"] and profile.read_text() == "an earlier profile"
    assert main(["roughness", "-o", str(profile), "--plot", str(figure), "--force"]) == 0
    assert roughness.read_profile(profile).n_tracks >= 1 and figure.stat().st_size > 0
