"""The command line: files written, exit statuses, one-line errors."""

import json

from ballast.cli import main
from ballast.output.io import read_plan_csv


def test_plan_writes_the_spec_files(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["plan", "paper", "--out", str(out)]) == 0
    for name in ("plan.csv", "summary.json", "figures/vehicle_motion.png",
                 "figures/zmp_path.png", "figures/zmp_time.png", "figures/endpoint.png"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "samples", "dt", "converged", "iterations", "residual", "feasible",
                "min_degree_free", "min_degree", "seconds"):
        assert key in summary
    assert summary["samples"] == len(read_plan_csv(out / "plan.csv")["t"])
    assert summary["residual"] <= 1e-4
    assert "ballast plan: paper" in capsys.readouterr().out
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_rerun_overwrites_cleanly(tmp_path):
    out = tmp_path / "p"
    assert main(["plan", "paper", "--out", str(out), "--no-figures"]) == 0
    (out / "stale.txt").write_text("old")
    assert main(["plan", "paper", "--out", str(out), "--no-figures"]) == 0
    assert not (out / "stale.txt").exists()


def test_a_folder_of_the_users_own_files_is_refused_before_planning_and_kept(tmp_path, capsys):
    """An output folder is replaced whole; one that ballast did not write (no summary.json or
    estop.json) is refused with exit 2, and what it holds stays."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    for command in (["plan", "paper", "--no-figures"], ["estop", "paper-estop", "--triggers", "2"]):
        assert main([*command, "--out", str(mine)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "notes.txt" in err, err
        assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
        assert (mine / "notes.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]  # no staging left either


def test_an_out_inside_a_file_names_the_file_before_planning(tmp_path, capsys):
    (tmp_path / "afile").write_text("not a folder")
    assert main(["plan", "paper", "--out", str(tmp_path / "afile" / "sub")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{tmp_path / 'afile'} is a file" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_bad_scenario_exits_2_with_one_line_and_no_output(tmp_path, capsys, paper_toml):
    bad = tmp_path / "bad.toml"
    bad.write_text(paper_toml.replace("mass = 80.0", "mass = -1.0"))
    out = tmp_path / "out"
    assert main(["plan", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "vehicle.mass" in err and "Traceback" not in err
    assert not out.exists()


def test_out_path_that_is_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["plan", "paper", "--out", str(f)]) == 2
    assert "is a file" in capsys.readouterr().err


def test_scenarios_lists_the_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "paper" in out and "emergency-stop" in out


def test_a_failure_while_writing_leaves_no_plan_behind(tmp_path, monkeypatch):
    import ballast.output.plots

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(ballast.output.plots, "save_figures", broken)
    out = tmp_path / "p"
    assert main(["plan", "paper", "--out", str(out)]) == 2
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no staging directory either


def test_a_failed_rerun_keeps_the_previous_plan(tmp_path, monkeypatch):
    import ballast.output.plots

    out = tmp_path / "p"
    assert main(["plan", "paper", "--out", str(out), "--no-figures"]) == 0
    before = (out / "summary.json").read_text()
    monkeypatch.setattr(ballast.output.plots, "save_figures",
                        lambda *a, **k: (_ for _ in ()).throw(OSError("disk full")))
    assert main(["plan", "paper", "--out", str(out)]) == 2
    assert (out / "summary.json").read_text() == before


def test_infeasible_plan_exits_3_and_lists_its_spans(tmp_path, capsys, paper_toml):
    sc = tmp_path / "hard-stop.toml"
    sc.write_text(paper_toml.replace("max_jerk = 8.0", "max_jerk = 20.0\nmax_decel = 6.0"))
    out = tmp_path / "out"
    assert main(["plan", str(sc), "--out", str(out), "--no-figures"]) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["feasible"] is False
    spans = summary["spans"]
    assert spans and spans[0]["reason"] == "prohibitive"
    assert 2.9 < spans[0]["t_start"] < spans[0]["t_end"] < 3.2  # while braking hardest
    assert "prohibitive" in capsys.readouterr().out


def test_joint_limits_that_forbid_the_compensation_are_reported(tmp_path, paper_toml):
    sc = tmp_path / "stiff.toml"
    sc.write_text(paper_toml.replace("limits = [-135.0, 135.0]", "limits = [40.0, 50.0]"))
    out = tmp_path / "out"
    assert main(["plan", str(sc), "--out", str(out), "--no-figures"]) == 3
    reasons = {s["reason"] for s in json.loads((out / "summary.json").read_text())["spans"]}
    assert "joint_limit" in reasons


def test_debug_shows_the_traceback(tmp_path, paper_toml):
    import pytest

    from ballast import ScenarioError

    bad = tmp_path / "bad.toml"
    bad.write_text(paper_toml.replace("mass = 80.0", "mass = 0.0"))
    with pytest.raises(ScenarioError):
        main(["plan", str(bad), "--debug"])


import pytest  # noqa: E402


@pytest.mark.parametrize(("old", "new", "field"), [
    ("[vehicle]", "[vehicle", "line 4"),  # TOML syntax: line and column
    ("mass = 80.0", "mass = inf", "vehicle.mass"),
    ("mass = 80.0", "mas = 80.0", "vehicle"),
    ('kind = "s-curve"', 'kind = "path"', "motion.waypoints"),
    ("dt = 0.001", "dt = 0.2", "solver.dt"),
    ("safety_room = 0.1", "safety_room = 0.3", "stability"),
    ("[solver]", "[solverr]", "solverr"),
])
def test_malformed_scenarios_exit_2_with_one_line_naming_the_field(
        tmp_path, capsys, paper_toml, old, new, field):
    bad = tmp_path / "bad.toml"
    bad.write_text(paper_toml.replace(old, new, 1))
    out = tmp_path / "out"
    assert main(["plan", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert field in err and str(bad) in err
    assert not out.exists()
