"""`exo reproduce` and the `exo` command line."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import exo
import exo.cli
import exo.paper.report
import exo.paper.reproduce
import pytest

# The rows the brief requires; the table may gain more (read from table2_controllers()).
REQUIRED_KEYS = ["rbfnn_dob", "pid_paper", "pid_tuned", "computed_torque", "rbfnn_only", "observer_only"]


def _keys() -> list[str]:
    rows = exo.paper.reproduce.table2_controllers()
    return [r.key if hasattr(r, "key") else r[0] for r in rows]


@pytest.fixture(scope="module")
def reproduced(reproduce_out):
    """One 2 s run of `exo reproduce` (tests/conftest.py, shared with test_report.py)."""
    out = reproduce_out
    md = (out / "table2.md").read_text(encoding="utf-8")
    data = json.loads((out / "table2.json").read_text(encoding="utf-8"))
    return out, md, data


def test_reproduce_writes_both_files(reproduced, reproduce_files):
    out, md, data = reproduced
    # table2.md and table2.json beside the report (tests/test_report.py), and the hardware study's
    # hardware.md and hardware.json, the tuned rows' tuned.md and tuned.json, the modes' modes.md;
    # no probe file left.
    assert sorted(p.name for p in out.iterdir()) == reproduce_files
    assert md.startswith("# Table 2")


def test_json_has_every_controller_and_scale(reproduced):
    _, _, data = reproduced
    keys = _keys()
    assert set(REQUIRED_KEYS) <= set(keys)
    assert list(data["controllers"]) == keys
    assert data["setup"]["duration_s"] == 2.0 and data["setup"]["dt_s"] == 1e-3
    assert data["joints"] == ["SR", "SP", "EP", "WY"]
    assert data["exo_version"] == exo.__version__
    assert list(data["runs"]) == ["1", "0.8", "1.2"]
    for scale, block in data["runs"].items():
        assert list(block) == keys, scale
        for key, row in block.items():
            assert row["status"] in ("ok", "diverged"), (scale, key)
            if row["status"] == "ok":
                # 2 s at 1 ms, or a multiple for a row run at a higher control rate.
                assert row["steps"] >= 2000 and row["steps"] % 2000 == 0, (scale, key)
                assert len(row["rms"]) == 4 and all(0 <= x < 0.1 for x in row["rms"]), (scale, key)
                assert len(row["max_abs_torque"]) == 4
            else:
                assert 0 < row["diverged_at"] <= 2.0 and row["reason"]
    # Rows that must hold on the main plant: the proposed controller completes, the paper-gain PID
    # diverges (reading 9).
    main = data["runs"]["1"]
    assert main["rbfnn_dob"]["status"] == "ok"
    assert main["pid_paper"]["status"] == "diverged"


def test_json_rows_match_simulate(reproduced):
    """The JSON numbers are those of exo.simulate with the same settings (not re-derived)."""
    _, _, data = reproduced
    arm = exo.ArmModel()
    res = exo.simulate(
        arm, exo.RbfnnDobController(arm), exo.trajectory.periodic(), duration=2.0, disturbance="paper"
    )
    assert data["runs"]["1"]["rbfnn_dob"]["rms"] == pytest.approx(list(res.rms_error()), rel=1e-12)
    heavy = arm.with_mass_scale(1.2)
    res = exo.simulate(heavy, exo.PidController.tuned(arm), exo.trajectory.periodic(), duration=2.0)
    assert data["runs"]["1.2"]["pid_tuned"]["rms"] == pytest.approx(list(res.rms_error()), rel=1e-12)


def test_json_has_paper_rows(reproduced):
    _, _, data = reproduced
    assert data["paper"] == {
        "Adaptive neural network controller": [0.022, 0.026, 0.024, 0.019],
        "Conventional PID": [0.073, 0.084, 0.067, 0.070],
        "NFAC (Wu et al. [22])": [0.037, None, 0.027, 0.022],
        "AFC (Huang et al. [27])": [0.1209, 0.0992, 0.1319, 0.0929],
    }
    assert data["controllers"]["rbfnn_dob"]["paper_row"] == "Adaptive neural network controller"
    assert data["controllers"]["pid_paper"]["paper_row"] == "Conventional PID"


def _resolution(cell: str) -> float:
    """Half a unit of the last digit printed: '0.0123' → 5e-5, '6.5e-04' → 5e-6."""
    mantissa, _, exp = cell.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals + (int(exp) if exp else 0))


def _table_rows(md: str) -> dict[str, list[str]]:
    rows = {}
    for line in md.splitlines():
        if line.startswith("| ") and not line.startswith("| Controller") and "---" not in line:
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows.setdefault(cells[0], cells[1:])  # first occurrence: the main table
    return rows


def test_markdown_rows(reproduced):
    _, md, data = reproduced
    rows = _table_rows(md)
    labels = {k: v["label"] for k, v in data["controllers"].items()}
    for key in labels:
        assert labels[key] in rows, key
    # A diverged row says so instead of giving numbers.
    pid_paper = rows[labels["pid_paper"]]
    at = data["runs"]["1"]["pid_paper"]["diverged_at"]
    assert pid_paper[0] == f"diverged at t = {at:.3f} s"
    # Every ok row prints the JSON numbers, rounded to the digits shown.
    for key, label in labels.items():
        row = data["runs"]["1"][key]
        if row["status"] == "ok":
            for cell, x in zip(rows[label][:4], row["rms"]):
                assert abs(float(cell) - x) <= _resolution(cell) * (1 + 1e-9), (key, cell, x)
    # The paper rows are printed as published; NFAC's NA stays NA.
    assert rows["Adaptive neural network controller"][:4] == ["0.022", "0.026", "0.024", "0.019"]
    assert rows["NFAC (Wu et al. [22])"][:4] == ["0.037", "NA", "0.027", "0.022"]
    for name in ("NFAC (Wu et al. [22])", "AFC (Huang et al. [27])"):
        assert "not reproduced" in rows[name][-1]
    for name in ("Adaptive neural network controller", "Conventional PID"):
        assert "not reproduced" not in rows[name][-1]
    # The robustness section lists the other plant scales.
    assert "## Robustness" in md and "| 0.8 |" in md and "| 1.2 |" in md


def test_reproduce_prints_table(tmp_path, capsys, reproduce_files):
    # The figures are tested in test_report.py; here --no-figures keeps the two runs fast.
    rc = exo.cli.main(["reproduce", "--out", str(tmp_path), "--duration", "0.1", "--quiet", "--no-figures"])
    assert rc == 0
    captured = capsys.readouterr()
    assert "# Table 2" in captured.out and "wrote" in captured.out
    assert captured.err == ""  # --quiet: no progress lines
    # --no-figures: every file but the figures, and every link of the report resolves.
    assert sorted(p.name for p in tmp_path.iterdir()) == [f for f in reproduce_files if f != "figures"]
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "![" not in md and "no figures" in md and "## Hardware in the loop" in md
    for link in re.findall(r"\]\(([^)]+)\)", md):
        assert (tmp_path / link).is_file(), link
    assert json.loads((tmp_path / "hardware.json").read_text())["stability_map"]["rms"]
    exo.cli.main(["reproduce", "--out", str(tmp_path), "--duration", "0.1", "--no-figures"])
    assert "plant mass" in capsys.readouterr().err  # progress lines without --quiet


@pytest.mark.parametrize("argv", [["--help"], ["reproduce", "--help"], ["info", "--help"]])
def test_help_exits_zero(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: exo" in out
    if argv[0] == "reproduce":
        assert "--out" in out and "--duration" in out and "--quiet" in out


def test_no_command_prints_help(capsys):
    assert exo.cli.main([]) == 0
    assert "reproduce" in capsys.readouterr().out


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(["--version"])
    assert exc.value.code == 0
    assert exo.__version__ in capsys.readouterr().out


def test_out_not_creatable_fails_before_any_run(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("a regular file")
    calls = []
    monkeypatch.setattr(exo.paper.reproduce, "run_table2", lambda *a, **k: calls.append(1) or {})
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(["reproduce", "--out", str(blocker / "sub"), "--duration", "2", "--quiet"])
    msg = str(exc.value.code)
    assert "--out" in msg and str(blocker / "sub") in msg
    assert calls == []  # failed before running anything
    assert blocker.read_text() == "a regular file"


def test_out_is_a_file_fails(tmp_path, monkeypatch):
    target = tmp_path / "table.txt"
    target.write_text("x")
    monkeypatch.setattr(exo.paper.reproduce, "run_table2", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(["reproduce", "--out", str(target), "--quiet"])
    assert "--out" in str(exc.value.code)


@pytest.mark.parametrize("argv", [["reproduce", "--duration", "abc"], ["frobnicate"]])
def test_bad_arguments_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        exo.cli.main(argv)
    assert exc.value.code == 2
    assert "error" in capsys.readouterr().err


def test_invalid_duration_is_a_clean_error(tmp_path, capsys):
    # A simulation argument error is reported as "exo: error: ..." with exit code 2, no traceback.
    rc = exo.cli.main(["reproduce", "--out", str(tmp_path), "--duration", "-1", "--quiet"])
    assert rc == 2
    assert "duration" in capsys.readouterr().err


def _console_script() -> str:
    candidate = Path(sys.executable).parent / "exo"
    found = str(candidate) if candidate.exists() else shutil.which("exo")
    assert found, "the `exo` console script is not installed (pip install -e .)"
    return found


def test_console_script_info():
    proc = subprocess.run([_console_script(), "info"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert f"exo {exo.__version__}" in proc.stdout
    assert "['SR', 'SP', 'EP', 'WY']" in proc.stdout


def test_table2_has_the_strongest_baseline_and_says_who_wins(reproduced):
    """Issue 29, item 8: the fitted PID (PidController.for_arm) and the tuned preset are rows of
    Table 2, and one sentence made from the numbers says per joint which of the paper's
    controller's rows and the fitted PID wins."""
    _, md, data = reproduced
    keys = _keys()
    assert {"pid_fit", "rbfnn_dob_tuned"} <= set(keys)
    block = data["runs"]["1"]
    pid = block["pid_fit"]
    assert pid["status"] == "ok"
    res = exo.simulate(
        exo.ArmModel(),
        exo.PidController.for_arm(exo.ArmModel(), 1e-3),
        exo.trajectory.periodic(),
        duration=2.0,
    )
    assert pid["rms"] == pytest.approx(list(res.rms_error()), rel=1e-12)
    sentence = exo.paper.reproduce.who_wins(data)
    assert sentence in md
    for key in exo.paper.reproduce.PROPOSED_ROWS:
        label = data["controllers"][key]["label"]
        assert label in sentence
        clause = sentence.split(label, 1)[1].split("; Adaptive", 1)[0]
        for j, joint in enumerate(data["joints"]):
            nn, fit = 1e3 * block[key]["rms"][j], 1e3 * pid["rms"][j]
            shown = f"{joint} ({nn:.3g} vs {fit:.3g})"
            assert shown in clause, (key, joint)
            # The joint is listed on the winner's side of the clause.
            pid_side = (
                clause.split("the fitted PID wins on", 1)[1] if "the fitted PID wins on" in clause else ""
            )
            assert (shown in pid_side) == (fit < nn), (key, joint)


def test_who_wins_when_a_row_diverged():
    data = {
        "joints": ["A", "B"],
        "controllers": {
            "rbfnn_dob": {"label": "NN paper"},
            "rbfnn_dob_tuned": {"label": "NN tuned"},
            "pid_fit": {"label": "PID fit"},
        },
        "runs": {
            "1": {
                "rbfnn_dob": {"status": "diverged", "diverged_at": 0.5},
                "rbfnn_dob_tuned": {"status": "ok", "rms": [1e-3, 3e-3]},
                "pid_fit": {"status": "ok", "rms": [2e-3, 2e-3]},
            }
        },
    }
    s = exo.paper.reproduce.who_wins(data)
    assert "NN paper diverged (t = 0.500 s): the fitted PID wins on every joint" in s
    assert "NN tuned wins on A (1 vs 2); the fitted PID wins on B (3 vs 2)" in s
