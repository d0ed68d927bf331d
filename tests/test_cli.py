"""`exo run`, the help texts, argument errors and the progress display."""

from __future__ import annotations

import io
import json

import exo
import exo.cli
import exo.plots
import exo.scenarios
import numpy as np
import pytest
from exo._progress import Progress
from imagecheck import check_png, check_svg


@pytest.mark.parametrize("controller", list(exo.BUILTIN_CONTROLLERS))
def test_run_writes_figures_and_summary(controller, tmp_path, capsys):
    out = tmp_path / "run"
    rc = exo.cli.main(
        [
            "run",
            "--scenario",
            "periodic",
            "--controller",
            controller,
            "--duration",
            "0.5",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    captured = capsys.readouterr()
    assert captured.err == ""  # --quiet
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["scenario"] == "periodic" and summary["controller"] == controller
    assert summary["duration_s"] == 0.5 and summary["dt_s"] == 1e-3 and summary["plant_mass_scale"] == 1.0
    kinds = ["tracking", "torque", "disturbance"] + (["stability"] if controller == "rbfnn_dob" else [])
    assert summary["figures"] == [f"{k}.{ext}" for k in kinds for ext in ("png", "svg")]
    for k in kinds:
        check_png(out / f"{k}.png")
        check_svg(out / f"{k}.svg")
    assert sorted(p.name for p in out.iterdir()) == sorted(summary["figures"] + ["summary.json"])
    if summary["status"] == "ok":
        assert rc == 0
        assert summary["steps"] == 500 and len(summary["rms_error_rad"]) == 4
        assert f"{controller}: ok, RMS error (rad)" in captured.out
    else:
        # The paper-gain PID diverges on the wrist (docs/paper-notes.md, reading 9); it still plots.
        assert controller == "pid_paper"
        assert summary["status"] == "diverged" and 0 < summary["diverged_at"] < 0.5
        assert rc == exo.cli.EXIT_DIVERGED == 3  # documented in `exo run --help`
        assert summary["rms_error_rad"] == [None] * 4  # no number for the time after divergence
        assert f"diverged at t = {summary['diverged_at']:.3f} s" in captured.out
    assert "wrote" in captured.out and str(out) in captured.out


def _no_files(monkeypatch):
    """Build the figures but skip writing them (the files are checked above)."""
    monkeypatch.setattr(exo.plots, "save", lambda fig, stem, formats=("png", "svg"): [])


def test_run_plant_mass_scale_is_applied(tmp_path, capsys, monkeypatch):
    _no_files(monkeypatch)
    rc = exo.cli.main(
        ["run", "--scenario", "periodic", "--controller", "pid_tuned", "--duration", "0.3"]
        + ["--plant-mass-scale", "1.2", "--out", str(tmp_path), "--quiet"]
    )
    assert rc == 0
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    arm = exo.ArmModel()
    res = exo.scenarios.get("periodic").run(
        exo.make_controller("pid_tuned", arm), nominal=arm, plant=arm.with_mass_scale(1.2), duration=0.3
    )
    assert summary["plant_mass_scale"] == 1.2
    assert summary["rms_error_rad"] == pytest.approx(list(res.rms_error()), rel=1e-12)
    assert "plant mass ×1.2" in capsys.readouterr().out


def test_run_progress_lines_without_tty(tmp_path, capsys, monkeypatch):
    _no_files(monkeypatch)
    rc = exo.cli.main(
        ["run", "--scenario", "periodic", "--controller", "rbfnn_dob", "--duration", "0.2"]
        + ["--out", str(tmp_path)]
    )
    assert rc == 0
    err = capsys.readouterr().err
    # stderr is not a terminal here: plain lines, no bar redrawn with carriage returns.
    assert "periodic: rbfnn_dob" in err and "figure stability" in err and "\r" not in err


@pytest.mark.parametrize(
    ("option", "value", "valid"),
    [
        ("--scenario", "swimming", lambda: list(exo.scenarios.SCENARIOS)),
        ("--controller", "lqr", lambda: list(exo.BUILTIN_CONTROLLERS)),
    ],
)
def test_unknown_name_exits_2_with_the_valid_names(option, value, valid, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(exo.scenarios.Scenario, "run", lambda *a, **k: pytest.fail("ran"))
    argv = {"--scenario": "periodic", "--controller": "rbfnn_dob", option: value}
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(["run", *[x for kv in argv.items() for x in kv], "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert option in err and value in err
    for name in valid():
        assert name in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("option", "value"), [("--plant-mass-scale", "-1"), ("--dt", "0"), ("--duration", "-2"), ("--dt", "nan")]
)
def test_bad_numbers_exit_2_before_running(option, value, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(exo.scenarios.Scenario, "run", lambda *a, **k: pytest.fail("ran"))
    argv = [
        "run",
        "--scenario",
        "periodic",
        "--controller",
        "rbfnn_dob",
        option,
        value,
        "--out",
        str(tmp_path),
    ]
    assert exo.cli.main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("exo: error: ") and option in err


def test_run_bad_out_fails_before_running(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setattr(exo.scenarios.Scenario, "run", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(
            ["run", "--scenario", "periodic", "--controller", "rbfnn_dob", "--out", str(blocker / "d")]
        )
    assert "--out" in str(exc.value.code) and "cannot create" in str(exc.value.code)


def test_run_requires_a_scenario(capsys):
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(["run", "--controller", "rbfnn_dob"])
    assert exc.value.code == 2
    assert "--scenario" in capsys.readouterr().err


def test_run_defaults_to_the_paper_controller(tmp_path, monkeypatch):
    _no_files(monkeypatch)
    rc = exo.cli.main(
        ["run", "--scenario", "periodic", "--duration", "0.1", "--out", str(tmp_path), "--quiet"]
    )
    assert rc == 0
    assert json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))["controller"] == "rbfnn_dob"


def test_run_alias_pid_is_the_tuned_pid(tmp_path, monkeypatch):
    _no_files(monkeypatch)
    rc = exo.cli.main(
        ["run", "--scenario", "periodic", "--controller", "pid", "--duration", "0.1"]
        + ["--out", str(tmp_path), "--quiet"]
    )
    assert rc == 0
    assert json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))["controller"] == "pid_tuned"


def test_run_gains_tuned_is_the_shipped_preset(tmp_path, monkeypatch, capsys):
    _no_files(monkeypatch)
    argv = ["run", "--scenario", "passive", "--gains", "tuned", "--duration", "0.5"]
    assert exo.cli.main([*argv, "--out", str(tmp_path), "--quiet"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    arm = exo.ArmModel()
    res = exo.scenarios.get("passive").run(exo.RbfnnDobController(arm, gains="tuned"), arm, duration=0.5)
    assert summary["rms_error_rad"] == pytest.approx(res.rms_error().tolist(), rel=1e-12)
    paper = exo.scenarios.get("passive").run(exo.RbfnnDobController(arm), arm, duration=0.5)
    assert summary["rms_error_rad"] != pytest.approx(paper.rms_error().tolist(), rel=1e-6)
    # Only rbfnn_dob has a tuned preset, and it is the default arm's.
    assert exo.cli.main([*argv, "--controller", "pid", "--out", str(tmp_path / "p"), "--quiet"]) == 2
    assert "'pid' has no tuned preset; expected --controller rbfnn_dob" in capsys.readouterr().err
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(arm.to_urdf(), encoding="utf-8")
    assert exo.cli.main([*argv, "--urdf", str(urdf), "--out", str(tmp_path / "u"), "--quiet"]) == 2
    assert "found for the default arm" in capsys.readouterr().err


def test_run_delay_compensation_keeps_the_preset_running_under_typical_hardware(
    tmp_path, monkeypatch, capsys
):
    """--delay-compensation reaches the controller: under --hardware typical the preset diverges
    without it (exit 3) and completes with the typical actuator's 1 sample (exit 0), with the RMS
    of the same run from Python."""
    _no_files(monkeypatch)
    argv = ["run", "--scenario", "periodic", "--gains", "tuned", "--hardware", "typical", "--duration", "3"]
    assert exo.cli.main([*argv, "--out", str(tmp_path / "plain"), "--quiet"]) == 3
    assert exo.cli.main([*argv, "--delay-compensation", "1", "--out", str(tmp_path), "--quiet"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    arm = exo.ArmModel()
    ctrl = exo.RbfnnDobController(arm, gains="tuned", delay_compensation=1)
    res = exo.scenarios.get("periodic").run(ctrl, arm, duration=3.0, hardware="typical", seed=0)
    assert summary["rms_error_rad"] == pytest.approx(res.rms_error().tolist(), rel=1e-12)
    capsys.readouterr()
    # Only the RBFNN-DOB predicts through the delay; a bad count names the argument.
    assert exo.cli.main([*argv, "--delay-compensation", "1", "--controller", "pid", "--quiet"]) == 2
    assert "--delay-compensation: only --controller rbfnn_dob" in capsys.readouterr().err
    assert exo.cli.main([*argv, "--delay-compensation", "-1", "--quiet"]) == 2
    assert "delay_compensation: expected an integer from 0 to 16" in capsys.readouterr().err


def test_info_reads_a_urdf_and_says_where_the_efforts_cannot_hold_the_arm(tmp_path, capsys):
    """``exo info --urdf FILE`` prints the chain exo reads (names, ranges, limits, masses) and,
    per joint, whether its effort limit holds the arm against gravity over its ranges."""
    arm = exo.ArmModel()
    params = arm.params()
    params["effort"] = np.array([5.0, 60.0, 30.0, 10.0])  # SR needs up to ≈ 17 N·m
    weak = tmp_path / "weak.urdf"
    weak.write_text(exo.ArmModel.from_params(arm.joint_names, params).to_urdf())
    assert exo.cli.main(["info", "--urdf", str(weak)]) == 0
    out = capsys.readouterr().out
    assert f"{weak} (4 joints): joints ['SR', 'SP', 'EP', 'WY']" in out
    assert "effort limits (N·m): [5.0, 60.0, 30.0, 10.0]" in out
    warnings = [line for line in out.splitlines() if "cannot hold itself" in line]
    assert len(warnings) == 1 and warnings[0].strip().startswith("joint SR: gravity alone needs up to"), out
    assert exo.cli.main(["info"]) == 0
    assert "cannot hold itself" not in capsys.readouterr().out
    assert exo.cli.main(["info", "--tip-link", "l4"]) == exo.cli.EXIT_ERROR
    assert "--tip-link: selects the chain of a URDF" in capsys.readouterr().err


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        exo.cli.main([*argv, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


def test_top_level_help_lists_commands(capsys):
    out = _help([], capsys)
    for command in ("info", "run", "reproduce"):
        assert command in out
    assert "--version" in out


@pytest.mark.parametrize(
    ("command", "options"),
    [
        (
            "run",
            [
                "--scenario",
                "--controller",
                "--duration",
                "--plant-mass-scale",
                "--dt",
                "--out",
                "--quiet",
                "--mcap",
                "--mcap-precision",
                "--hardware",
                "--seed",
                "--delay-compensation",
                "--urdf",
                "--base-link",
                "--tip-link",
                "--locked",
                "--limits",
                "--speed-share",
                "--reference",
                "--gains",
                "--fit",
                "--hard-stops",
                "--live",
                "--live-port",
                "--real-time",
                "--human",
                "--cuff-stiffness",
                "--misalignment",
                "--patient",
            ],
        ),
        (
            "reproduce",
            ["--out", "--duration", "--dt", "--quiet", "--mcap", "--mcap-precision", "--no-figures"],
        ),
    ],
)
def test_subcommand_help_documents_every_option_with_its_default(command, options, capsys):
    out = _help([command], capsys)
    parser = exo.cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    documented = {s for a in sub._actions for s in a.option_strings} - {"-h", "--help"}
    assert documented == set(options)  # the test lists every option
    for action in sub._actions:
        if action.option_strings and action.dest != "help":
            assert action.help and ("default" in action.help or "required" in action.help), action.dest
    for option in options:
        assert option in out
    # The names the options accept are listed with what they are.
    for name in list(exo.scenarios.SCENARIOS) + list(exo.BUILTIN_CONTROLLERS):
        assert name in out
    assert exo.scenarios.get("periodic").title in out


def test_progress_bar_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream = Tty()
    bar = Progress(4, stream=stream)
    bar.DELAY = 0.0
    for k in range(4):
        bar.step(f"step {k}")
    bar.close()
    text = stream.getvalue()
    assert text.count("\r") == 5 and text.endswith("\n")
    assert "[" + "#" * Progress.WIDTH + "]   4/4" in text  # full at the end
    assert "step 3" in text and "  0/4" in text


def test_progress_bar_waits_a_second_and_quiet_prints_nothing():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    stream = Tty()
    bar = Progress(3, stream=stream)  # fast work: no bar at all
    bar.step("a")
    bar.close()
    assert stream.getvalue() == ""
    plain = io.StringIO()
    quiet = Progress(3, enabled=False, stream=plain)
    quiet.step("a")
    quiet.close()
    assert plain.getvalue() == ""
    Progress(3, stream=plain).step("hello")
    assert plain.getvalue().endswith("hello\n") and "\r" not in plain.getvalue()
