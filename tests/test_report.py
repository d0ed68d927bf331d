"""The report of `exo reproduce`: report.md, table2.md/json, the tuned rows and every scenario's
figures."""

from __future__ import annotations

import json
from pathlib import Path

import exo
import exo.paper.report
import exo.scenarios
import pytest
from imagecheck import check_png, check_svg, markdown_links


@pytest.fixture(scope="module")
def report(reproduce_out):
    return reproduce_out, (reproduce_out / "report.md").read_text(encoding="utf-8")


def test_files_written(report, reproduce_files):
    out, md = report
    assert (out / "table2.md").read_text(encoding="utf-8").startswith("# Table 2")
    json.loads((out / "table2.json").read_text(encoding="utf-8"))
    assert md.startswith("# exo — reproduction report")
    names = sorted(p.name for p in out.iterdir())
    assert names == reproduce_files  # no probe file left
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(
        [*exo.scenarios.SCENARIOS, "hardware", "modes"]
    )


def test_the_report_has_the_modes_study(report):
    out, md = report
    modes = (out / "modes.md").read_text(encoding="utf-8")
    assert "## Rehabilitation modes" in md and "[modes.md](modes.md)" in md
    # The transparency row of the study is in the report, its numbers those of modes.md.
    row = next(line for line in modes.splitlines() if line.startswith("| unpowered / Transparent"))
    assert row in md
    ratios = [float(c.strip().rstrip("×")) for c in row.strip("|").split("|")[1:]]
    assert len(ratios) == 4 and min(ratios) > 1.0, row
    assert (out / "figures" / "modes" / "assistance_vs_capacity.png").is_file()


def test_the_report_has_the_coupled_study(report):
    out, md = report
    study = (out / "coupled.md").read_text(encoding="utf-8")
    assert "## The patient inside the device" in md and "[coupled.md](coupled.md)" in md
    row = next(line for line in study.splitlines() if line.startswith("| unpowered / Transparent"))
    assert row in md
    ratios = [float(c.strip().rstrip("×")) for c in row.strip("|").split("|")[1:]]
    assert len(ratios) == 4 and min(ratios) >= 5.0, row


def test_the_hardware_study_has_typical_beside_ideal_with_reasons_and_the_map(report):
    out, md = report
    hw = (out / "hardware.md").read_text(encoding="utf-8")
    data = json.loads((out / "hardware.json").read_text(encoding="utf-8"))
    rows = data["table"]["rows"]
    assert {r["hardware"] for r in rows} == {"ideal", "typical"}
    # The finding the report states: the paper-gain RBFNN-DOB diverges through typical hardware at
    # 1 kHz and tracks at 2 kHz.
    rbf = {r["dt_s"]: r for r in rows if r["controller"] == "rbfnn_dob" and r["hardware"] == "typical"}
    assert rbf[1e-3]["status"] == "diverged" and rbf[5e-4]["status"] == "ok"
    assert "RBFNN-DOB, paper gains diverges" in hw and "tracks at 2 kHz" in hw
    smap = data["stability_map"]["rms"]
    assert set(smap) == {"rbfnn_dob", "pid_tuned"} and set(smap["rbfnn_dob"]) == {"cutoff", "noise"}
    # 50 Hz low-pass at 1 kHz diverges for the paper's controller (None), 400 Hz does not.
    rates, cuts = data["stability_map"]["rates_hz"], data["stability_map"]["cutoffs_hz"]
    row = smap["rbfnn_dob"]["cutoff"][rates.index(1000.0)]
    assert row[cuts.index(50.0)] is None and row[cuts.index(400.0)] is not None
    assert (out / "figures" / "hardware" / "stability_map.png").is_file()
    assert "](figures/hardware/stability_map.png)" in md and "(hardware.md)" in md


def test_every_scenario_has_its_figures(report):
    out, _ = report
    controllers = list(exo.BUILTIN_CONTROLLERS)
    for scenario in exo.scenarios.SCENARIOS:
        d = out / "figures" / scenario
        expected_png = {"compare.png", "rbfnn_dob_tracking.png", "rbfnn_dob_disturbance.png"}
        expected_png |= {"rbfnn_dob_stability.png"} | {f"{c}_torque.png" for c in controllers}
        pngs = {p.name for p in d.glob("*.png")}
        assert pngs == expected_png, scenario
        svgs = {p.name for p in d.glob("*.svg")}
        # The key figures also as SVG: the comparison and every figure of the proposed controller.
        assert svgs == {"compare.svg"} | {
            f"rbfnn_dob_{k}.svg" for k in ("tracking", "torque", "disturbance", "stability")
        }, scenario
        for p in sorted(d.iterdir()):
            (check_png if p.suffix == ".png" else check_svg)(p)


def test_report_links_every_figure_and_every_link_resolves(report):
    out, md = report
    links = markdown_links(md)
    assert links, "no links"
    for link in links:
        assert not link.startswith(("/", "http")), link  # relative
        assert (out / link).is_file(), link
    figures = {p.relative_to(out).as_posix() for p in (out / "figures").rglob("*") if p.is_file()}
    assert figures <= set(links)  # every figure file is linked
    embedded = {line.split("](")[1].rstrip(")") for line in md.splitlines() if line.startswith("![")}
    assert embedded == {f for f in figures if f.endswith(".png")}  # every PNG is embedded as an image


def _section(md: str, heading_start: str) -> str:
    start = md.index(heading_start)
    rest = md[start + len(heading_start) :]
    end = rest.find("\n### ")
    return rest if end < 0 else rest[:end]


def test_every_scenario_has_an_rms_table(report):
    _, md = report
    for name, scenario in exo.scenarios.SCENARIOS.items():
        sec = _section(md, f"### {scenario.title} (`{name}`)")
        assert scenario.meaning in sec
        rows = [
            line for line in sec.splitlines() if line.startswith("| ") and not line.startswith("| Controller")
        ]
        assert [r.split("|")[1].strip() for r in rows] == list(exo.BUILTIN_CONTROLLERS), name
        for row in rows:
            cells = [c.strip() for c in row.strip("|").split("|")]
            status = cells[-1]
            if status == "ok":
                assert all(0 <= float(c) < 1.0 for c in cells[1:5]), row
            else:
                assert cells[1].startswith("diverged at t = ") and status.startswith("diverged at t = "), row
    # The paper-gain PID diverges on the periodic experiment and is marked so.
    sec = _section(md, f"### {exo.scenarios.get('periodic').title} (`periodic`)")
    pid = next(line for line in sec.splitlines() if line.startswith("| pid_paper "))
    assert "diverged at t = " in pid


def test_report_has_table2_beside_the_paper_and_the_explanations(report):
    out, md = report
    data = json.loads((out / "table2.json").read_text(encoding="utf-8"))
    assert "## Table 2" in md
    assert "| Adaptive neural network controller | 0.022 | 0.026 | 0.024 | 0.019 | paper, Table 2 |" in md
    for info in data["controllers"].values():
        assert f"| {info['label']} |" in md
    for phrase in (
        "plant is not published",
        "paper-gain PID diverges",
        "Wrist chatter at 1 kHz",
        "NFAC and AFC",
    ):
        assert phrase in md
    at = data["runs"]["1"]["pid_paper"]["diverged_at"]
    assert f"at t = {at:.3f} s here" in md


def test_tuned_rows_beside_the_paper_gains_and_baselines_under_both_hardware(report):
    """tuned.md/json: every scenario × (tuned preset, paper gains, tuned PID, computed torque) ×
    (ideal, typical); a cell is the RMS of the same run done directly; Table 2 keeps the paper's
    gains (its rbfnn_dob row is the paper-gain run, not the preset)."""
    out, md = report
    data = json.loads((out / "tuned.json").read_text(encoding="utf-8"))
    keys = {(r["scenario"], r["hardware"], r["controller"]) for r in data["runs"]}
    assert keys == {
        (s, hw, c)
        for s in exo.scenarios.SCENARIOS
        for hw in ("ideal", "typical")
        for c in ("rbfnn_dob_tuned", "rbfnn_dob_paper", "pid_tuned", "computed_torque")
    }
    assert "## Tuned gains (exo.tune)" in md and "(tuned.md)" in md
    row = next(
        r
        for r in data["runs"]
        if (r["scenario"], r["hardware"], r["controller"]) == ("periodic", "typical", "rbfnn_dob_tuned")
    )
    # As deployed: the preset's delay compensation set to the typical actuator's 1 sample.
    tuned_typical = {"gains": "tuned", "delay_compensation": exo.hardware.typical().actuator.delay}
    assert exo.paper.tuned_study.tuned_gains("typical") == tuned_typical
    direct = exo.simulate_batch(
        [{"scenario": "periodic", "duration": 2.0, "gains": tuned_typical, "hardware": "typical", "seed": 0}]
    )[0]
    assert row["status"] == direct.status
    if direct.ok:
        assert row["rms"] == [float(v) for v in direct.rms_error()]
    table2 = json.loads((out / "table2.json").read_text(encoding="utf-8"))
    paper = exo.simulate(
        exo.ArmModel(),
        exo.RbfnnDobController(exo.ArmModel()),
        exo.trajectory.periodic(),
        duration=2.0,
        disturbance="paper",
    )
    assert table2["runs"]["1"]["rbfnn_dob"]["rms"] == [float(v) for v in paper.rms_error()]


def test_report_numbers_are_the_runs(report):
    """An RMS cell of report.md is the RMS of the same scenario run done directly."""
    _, md = report
    arm = exo.ArmModel()
    res = exo.scenarios.get("periodic").run(exo.make_controller("pid_tuned", arm), nominal=arm, duration=2.0)
    sec = _section(md, f"### {exo.scenarios.get('periodic').title} (`periodic`)")
    row = next(line for line in sec.splitlines() if line.startswith("| pid_tuned "))
    cells = [float(c) for c in row.strip("|").split("|")[1:5]]
    assert cells == pytest.approx(list(res.rms_error()), rel=5e-4, abs=5e-5)


def test_write_report_progress_and_return_value(tmp_path, monkeypatch):
    # Fast: Table 2 and the scenarios for 0.05 s, figures to PNG only.
    calls = []
    monkeypatch.setattr(
        exo.paper.report, "_figure_plan", lambda controllers: [("compare", None, "compare", ("png",))]
    )
    files = exo.paper.report.write_report(
        tmp_path, duration=0.05, progress=lambda m, i, n: calls.append((m, i, n))
    )
    assert [i for _, i, _ in calls] == list(range(len(calls)))
    total = calls[0][2]
    assert all(n == total for _, _, n in calls)
    assert files.report == tmp_path / "report.md" and files.report.is_file()
    modes = sorted((tmp_path / "figures" / "modes").glob("assistance_vs_capacity.*"))
    assert modes and files.modes == tmp_path / "modes.md"
    assert files.figures == [
        *modes,
        *(tmp_path / "figures" / s / "compare.png" for s in exo.scenarios.SCENARIOS),
    ]
    assert [p.name for p in files.hardware] == [
        "hardware.md",
        "hardware.json",
        "stability_map.png",
        "stability_map.svg",
    ]
    assert set(files.results) == set(exo.scenarios.SCENARIOS)
    assert all(list(r) == list(exo.BUILTIN_CONTROLLERS) for r in files.results.values())
    assert calls[-1][0] == "report.md"


def test_write_report_validates_first(tmp_path, monkeypatch):
    monkeypatch.setattr(exo.paper.reproduce, "run_table2", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(exo.ValidationError, match="duration"):
        exo.paper.report.write_report(tmp_path / "x", duration=-1.0)
    with pytest.raises(exo.ValidationError, match="dt"):
        exo.paper.report.write_report(tmp_path / "x", dt=0.0)
    assert not Path(tmp_path / "x").exists()


def test_every_scenario_of_the_registry_is_reported(tmp_path, monkeypatch):
    """The report iterates over SCENARIOS generically: an added scenario gets its runs, its figure
    directory and its section."""
    extra = exo.scenarios.get("periodic").replace(
        name="periodic_quiet", title="Periodic, no disturbance", disturbance=lambda nominal, reference: "none"
    )
    monkeypatch.setitem(exo.scenarios.SCENARIOS, "periodic_quiet", extra)
    monkeypatch.setattr(
        exo.paper.report, "_figure_plan", lambda controllers: [("compare", None, "compare", ("png",))]
    )
    files = exo.paper.report.write_report(tmp_path, duration=0.2)
    md = files.report.read_text(encoding="utf-8")
    assert list(files.results) == [
        *[s for s in exo.scenarios.SCENARIOS if s != "periodic_quiet"],
        "periodic_quiet",
    ]
    assert "### Periodic, no disturbance (`periodic_quiet`)" in md
    check_png(tmp_path / "figures" / "periodic_quiet" / "compare.png")
    quiet = files.results["periodic_quiet"]["rbfnn_dob"]
    assert quiet.meta["scenario"] == "periodic_quiet" and not quiet.disturbance_true.any()
    for link in markdown_links(md):
        assert (tmp_path / link).is_file(), link
