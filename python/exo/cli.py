"""The ``exo`` command."""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from . import gain_sets, plots, scenarios
from ._core import SUPPORTED_JOINT_COUNTS, __version__
from ._progress import Progress
from ._validate import positive
from .controllers import (
    CONTROLLER_ALIASES,
    CONTROLLER_NAMES,
    PAPER_PID_GAINS,
    RbfnnDobController,
    fitted_controller,
    make_controller,
)
from .coupled import CENTRES, PATIENTS, CoupledPlant, CoupledResult, Cuff, HumanArm
from .errors import ExoError, ModelWarning, StabilityWarning, TuningWarning, ValidationError
from .gain_sets import gain_set_names
from .hardware import HARDWARE_PRESETS, as_hardware
from .model import ArmModel
from .modes import MODE_NAMES, make_mode
from .paper import mcap_report, reproduce
from .paper.report import write_report
from .recording import LIVE_PORT, PRECISIONS, McapRecorder, check_record_path, read_mcap
from .result import UNFINISHED
from .simulation import simulate
from .stability import check_stability
from .trajectory import SPEED_SHARE, check_speed_share, from_csv, periodic, within_limits
from .tuning import START_SPAN, tune

DESCRIPTION = """exo — the RBF-network adaptive controller with disturbance observer for a 4-DOF
upper-limb rehabilitation exoskeleton (SR, SP, EP, WY), and its comparison with PID and computed
torque. `exo run` simulates one controller on one rehabilitation scenario and draws its figures;
`exo reproduce` runs the paper's periodic experiment (Table 2) and every scenario with every
controller and writes a report with the figures. `exo COMMAND --help` for each command."""


def _out_dir(path: str) -> Path:
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SystemExit(f"exo: --out {path}: cannot create the directory ({e.strerror})") from None
    probe = out / ".exo-write-test"
    try:
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise SystemExit(f"exo: --out {path}: the directory is not writable ({e.strerror})") from None
    return out


#: Postures :func:`cmd_info` samples (uniform in the joint ranges, seed 0) for the largest
#: gravity torque.
INFO_POSTURES = 512


def cmd_info(args: argparse.Namespace) -> int:
    arm = _urdf_arm(args)
    p = arm.params()
    lower, upper = (np.asarray(x) for x in arm.position_limits)
    middle = (lower + upper) / 2
    print(f"exo {__version__}")
    print(f"joints supported: {tuple(SUPPORTED_JOINT_COUNTS)}")
    name = "default arm (1.75 m, 75 kg)" if args.urdf is None else f"{args.urdf} ({arm.n_joints} joints)"
    print(f"{name}: joints {arm.joint_names}")
    print(f"  position ranges (rad): {np.round(np.column_stack([lower, upper]), 4).tolist()}")
    print(f"  velocity limits (rad/s): {np.round(p['velocity'], 4).tolist()}")
    print(f"  effort limits (N·m): {p['effort'].tolist()}")
    print(f"  link masses (kg): {np.round(p['mass'], 3).tolist()} (sum {float(np.sum(p['mass'])):.3g})")
    for label, beyond in (("after fixed joints of the chain", False), ("beyond the tip", True)):
        merged = [m for m in arm.merged_links if m.beyond_tip == beyond and m.mass > 0]
        if merged:
            listed = ", ".join(f"{m.link} {m.mass:.3g} kg into {m.into}" for m in merged)
            print(f"  merged {label} ({sum(m.mass for m in merged):.3g} kg): {listed}")
    print(
        f"  M diagonal at the middle of the ranges (kg·m²): {np.round(np.diag(arm.mass_matrix(middle)), 4).tolist()}"
    )
    postures = np.random.default_rng(0).uniform(lower, upper, size=(INFO_POSTURES, arm.n_joints))
    gravity = np.max(np.abs([arm.gravity(q) for q in postures]), axis=0)
    print(
        f"  largest |gravity torque| over the ranges (N·m, {INFO_POSTURES} postures): {np.round(gravity, 3).tolist()}"
    )
    for joint, g, effort in zip(arm.joint_names, gravity, p["effort"]):
        if g > effort:
            print(
                f"  joint {joint}: gravity alone needs up to {g:.3g} N·m, above its effort limit "
                f"{effort:.3g} N·m: the arm cannot hold itself in part of its range"
            )
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    out = _out_dir(args.out)
    bar: list[Progress] = []

    def progress(msg: str, index: int, total: int) -> None:
        if not bar:
            bar.append(Progress(total, enabled=not args.quiet))
        bar[0].step(msg)

    mcap = _mcap_path(args.mcap) if getattr(args, "mcap", None) else None
    try:
        files = write_report(
            out, duration=args.duration, dt=args.dt, progress=progress, figures=not args.no_figures
        )
    finally:
        if bar:
            bar[0].close()
    elapsed = bar[0].elapsed() if bar else 0.0
    print(reproduce.table2_markdown(files.table2))
    print(
        f"wrote {files.report}, {files.table2_md} and {files.table2_json} and {len(files.figures)} figure "
        f"files under {out / 'figures'} in {elapsed:.1f} s"
    )
    if mcap:
        _record_proposed(mcap, 20.0 if args.duration is None else args.duration, args.dt, args.mcap_precision)
        print(f"wrote {mcap} (the proposed controller's periodic run; open it in Foxglove)")
    return 0


def _mcap_path(path: str) -> str:
    try:
        return check_record_path("--mcap", path)
    except ValidationError as e:
        raise SystemExit(f"exo: {e}") from None


def _record_proposed(path: str, duration: float, dt: float, precision: str) -> None:
    nominal = ArmModel()
    rec = McapRecorder(
        path,
        nominal.joint_names,
        metadata={"scenario": "periodic", "source": "exo reproduce"},
        precision=precision,
    )
    simulate(
        nominal,
        RbfnnDobController(nominal),
        periodic(),
        duration=duration,
        dt=dt,
        disturbance="paper",
        record=rec,
    )


def cmd_report(args: argparse.Namespace) -> int:
    res = read_mcap(args.log)
    out = _out_dir(args.out)
    paths = mcap_report.write_report(res, out)
    print(res.summary())
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


#: The exit status of ``exo run`` when the run diverged or the controller failed (``res.status``
#: ``"diverged"`` or ``"controller_error"``); the figures and summary.json are still written.
EXIT_DIVERGED = 3
#: The exit status of ``exo run`` when the run finished but some joint left its position range
#: (``res.left_range``; ``res.limit_violations`` names the joints); figures and summary.json are
#: still written.
EXIT_LEFT_RANGE = 4
#: The exit status of a command refused for a bad argument (:class:`exo.ExoError`).
EXIT_ERROR = 2


def _summary(res: Any, scenario: str, plant_mass_scale: float) -> dict[str, Any]:
    """``summary.json`` of ``exo run``: :meth:`exo.SimResult.summary_dict` (the keys ``exo report``
    writes too) with the version, the scenario and the plant's mass scale."""
    return {
        "exo_version": __version__,
        "scenario": scenario,
        "plant_mass_scale": plant_mass_scale,
        **res.summary_dict(),
    }


#: The scenario of ``exo run --urdf``: :func:`exo.trajectory.within_limits` on the arm's
#: joints (at :data:`exo.trajectory.SPEED_SHARE` of the velocity limits unless
#: ``--speed-share``), no disturbance (the paper's τ_h and F_ext are those of the default human
#: arm), 10 s.
URDF_SCENARIO = scenarios.Scenario(
    name="within_limits",
    title="Two-tone multisine inside the joint ranges (exo.trajectory.within_limits), no disturbance",
    meaning="Every joint moves around the middle of its range at 0.2 and 0.5 Hz, up to 40 % of the half "
    "range, slower where its velocity limit (a share of it), its acceleration bound or the effort the "
    "arm needs asks for it.",
    reference=within_limits,
    disturbance=lambda nominal, reference: "none",
    duration=10.0,
)


def _named_value(flag: str, text: str) -> tuple[str, str]:
    """``JOINT=VALUE`` of a repeatable option, split."""
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise ValidationError(f"{flag}: expected JOINT=VALUE, got {text!r}")
    return name, value


def _radians(flag: str, name: str, text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        x = float("nan")
    if not np.isfinite(x):
        raise ValidationError(f"{flag} {name}=...: expected a finite number of rad, got {text!r}")
    return x


def urdf_arm_options(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of :meth:`ArmModel.from_urdf` given by the arm options of a command
    (:func:`_add_arm_arguments`): ``base_link``, ``tip_link``, ``locked`` from ``--locked
    JOINT=VALUE`` and ``limits`` from ``--limits JOINT=LOWER:UPPER`` (each repeatable, rad). A
    joint given twice is an error naming it."""
    locked: dict[str, float] = {}
    for text in args.locked or ():
        name, value = _named_value("--locked", text)
        if name in locked:
            raise ValidationError(f"--locked: joint {name!r} given twice")
        locked[name] = _radians("--locked", name, value)
    limits: dict[str, tuple[float, float]] = {}
    for text in args.limits or ():
        name, value = _named_value("--limits", text)
        lower, sep, upper = value.partition(":")
        if not sep:
            raise ValidationError(f"--limits: expected JOINT=LOWER:UPPER (rad), got {text!r}")
        if name in limits:
            raise ValidationError(f"--limits: joint {name!r} given twice")
        limits[name] = (_radians("--limits", name, lower), _radians("--limits", name, upper))
    return {
        "base_link": args.base_link,
        "tip_link": args.tip_link,
        "locked": locked or None,
        "limits": limits or None,
    }


def _add_speed_share_argument(p: argparse.ArgumentParser) -> None:
    """--speed-share: the share of each joint's velocity limit the arm's generated reference uses."""
    p.add_argument(
        "--speed-share",
        type=float,
        default=None,
        metavar="SHARE",
        help="with --urdf: the share in (0, 1] of each joint's velocity limit the default reference "
        f"(exo.trajectory.within_limits) may use; its acceleration and effort are kept within bounds "
        f"too (default: {SPEED_SHARE})",
    )


def _urdf_arm(args: argparse.Namespace) -> ArmModel:
    """The arm of a command: the default arm, or with ``--urdf`` the chain of that file
    (:func:`urdf_arm_options`)."""
    if args.urdf is None:
        for flag, value in (
            ("--base-link", args.base_link),
            ("--tip-link", args.tip_link),
            ("--locked", args.locked),
            ("--limits", args.limits),
        ):
            if value:
                raise ValidationError(f"{flag}: selects the chain of a URDF; expected it with --urdf FILE")
        return ArmModel()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelWarning)
        arm = ArmModel.from_urdf(Path(args.urdf), **urdf_arm_options(args))
    for w in caught:
        if issubclass(w.category, ModelWarning):
            print(f"exo: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return arm


def _run_scenario(args: argparse.Namespace, nominal: ArmModel, dt: float) -> Any:
    """The scenario of ``exo run``: ``--scenario`` (on any arm: exo.scenarios fits each one to
    the arm's joint ranges), by default with ``--urdf`` the multisine inside the joint ranges;
    ``--reference FILE.csv`` replaces its reference."""
    if args.urdf is not None and args.scenario in (None, URDF_SCENARIO.name):
        scenario = URDF_SCENARIO
        if args.speed_share is not None:
            share = check_speed_share(args.speed_share, "--speed-share")
            scenario = scenario.replace(reference=lambda arm: within_limits(arm, speed_share=share))
    else:
        if args.speed_share is not None:
            raise ValidationError(
                "--speed-share: sizes the default reference of --urdf (exo.trajectory.within_limits); "
                f"--scenario {args.scenario} keeps {SPEED_SHARE} of each velocity limit on another arm "
                "(docs/scenarios.md)"
            )
        scenario = scenarios.get(args.scenario)
    if args.reference is not None:
        ref = from_csv(args.reference, rate=1.0 / dt, model=nominal)
        scenario = scenario.replace(reference=ref, name=f"{scenario.name}+reference")
    return scenario


def _mode_arg(args: argparse.Namespace) -> Any:
    """``--mode`` with its ``--mode-param`` values as an :mod:`exo.modes` mode, or None."""
    params: dict[str, Any] = {}
    for item in getattr(args, "mode_param", None) or []:
        key, sep, text = item.partition("=")
        try:
            values = [float(v) for v in text.split(",")] if sep else []
        except ValueError:
            values = []
        if not values:
            raise ValidationError(f"--mode-param: expected KEY=VALUE[,VALUE...] with numbers, got {item!r}")
        params[key.strip().replace("-", "_")] = values[0] if len(values) == 1 else values
    name = getattr(args, "mode", None)
    if name is None:
        if params:
            raise ValidationError("--mode-param: expected --mode too (the mode the parameters are for)")
        return None
    if "inertia_feedforward" in params:
        params["inertia_feedforward"] = bool(params["inertia_feedforward"])
    return make_mode(name, **params)


def _run_controller(args: argparse.Namespace, nominal: ArmModel, dt: float) -> Any:
    """``--controller`` on the nominal arm: fitted to it (``for_arm``) with ``--gains fit``
    (the default with ``--urdf``), the paper's / named gains with ``--gains paper``, the
    shipped preset of the default arm (:mod:`exo.gain_sets`) with ``--gains tuned``;
    ``--delay-compensation`` (rbfnn_dob only) is passed on."""
    gains = args.gains or ("fit" if args.urdf is not None else "paper")
    if gains not in GAINS_CHOICES:
        return _file_controller(args, nominal, dt)
    options: dict[str, Any] = {}
    mode = _mode_arg(args)
    if mode is not None:
        if CONTROLLER_ALIASES.get(args.controller, args.controller) != "rbfnn_dob":
            raise ValidationError(
                f"--mode: only --controller rbfnn_dob has modes, got --controller {args.controller}"
            )
        options["mode"] = mode
    if args.delay_compensation is not None:
        if CONTROLLER_ALIASES.get(args.controller, args.controller) != "rbfnn_dob":
            raise ValidationError(
                f"--delay-compensation: only --controller rbfnn_dob predicts through the delay, got "
                f"--controller {args.controller}"
            )
        options["delay_compensation"] = args.delay_compensation
    if gains == "fit":
        if options:
            return RbfnnDobController.for_arm(nominal, dt, **options)
        return fitted_controller(args.controller, nominal, dt)
    if gains == "tuned":
        key = CONTROLLER_ALIASES.get(args.controller, args.controller)
        if "tuned" not in gain_set_names(key):
            have = [n for n in CONTROLLER_NAMES if "tuned" in gain_set_names(CONTROLLER_ALIASES.get(n, n))]
            raise ValidationError(
                f"--gains tuned: {args.controller!r} has no tuned preset; expected --controller "
                f"{' or '.join(have)}, or --gains fit / paper"
            )
        if args.urdf is not None:
            raise ValidationError(
                "--gains tuned: the tuned preset was found for the default arm; with --urdf expected "
                "--gains fit (gains fitted to your arm) or paper"
            )
        return make_controller(args.controller, nominal, gains="tuned", **options)
    return make_controller(args.controller, nominal, **options)


def _misalignment(texts: list[str] | None) -> dict[str, tuple[float, float, float]]:
    """``--misalignment CENTRE=X,Y,Z`` (m; repeatable) as a dict by centre."""
    out: dict[str, tuple[float, float, float]] = {}
    for text in texts or ():
        name, value = _named_value("--misalignment", text)
        if name not in CENTRES:
            raise ValidationError(
                f"--misalignment: expected a centre among {', '.join(CENTRES)}, got {name!r}"
            )
        x = _floats(f"--misalignment {name}", value)
        if len(x) != 3:
            raise ValidationError(
                f"--misalignment {name}=...: expected three numbers X,Y,Z in m, got {value!r}"
            )
        out[name] = (x[0], x[1], x[2])
    return out


def _run_human(args: argparse.Namespace) -> int:
    """``exo run --human``: the scenario's reference on the coupled plant (the device alone, the
    subject's arm, three cuffs; docs/coupled.md), the patient (``--patient``) on the human joints;
    prints and writes (summary.json, coupled figure) the coupled metrics."""
    refused = {
        "--urdf": args.urdf is not None,
        "--reference": args.reference is not None,
        "--hardware": args.hardware is not None,
        "--hard-stops": args.hard_stops,
        "--mcap-precision": args.mcap_precision != PRECISIONS[0],
        "--live": args.live,
        "--plant-mass-scale": args.plant_mass_scale != 1.0,
        "--gains": args.gains not in (None, "paper"),
        "--delay-compensation": args.delay_compensation is not None,
    }
    for flag, given in refused.items():
        if given:
            raise ValidationError(f"{flag}: not available with --human yet (docs/coupled.md)")
    dt = positive("--dt", args.dt, unit="s")
    mcap = _mcap_path(args.mcap) if args.mcap else None
    k = positive("--cuff-stiffness", args.cuff_stiffness)
    plant = CoupledPlant(
        human=HumanArm(), cuffs=Cuff().scaled(stiffness=k), misalignment=_misalignment(args.misalignment)
    )
    scenario = scenarios.get(args.scenario)
    duration = scenario.duration if args.duration is None else positive("--duration", args.duration, unit="s")
    controller = make_controller(args.controller, plant.lumped)
    out = _out_dir(args.out)
    bar = Progress(2, enabled=not args.quiet)
    try:
        bar.step(f"{scenario.name} with the patient inside: {args.controller}")
        with warnings.catch_warnings(record=True) as caught:
            # As exo run: a StabilityWarning becomes a "warning:" line of the summary.
            warnings.simplefilter("always", StabilityWarning)
            run = simulate(
                plant, controller, scenario.reference(plant.lumped), duration, dt, args.patient, record=mcap
            )
            res = cast(CoupledResult, run)
        unstable = [str(w.message) for w in caught if issubclass(w.category, StabilityWarning)]
        bar.step("figure coupled")
        written = plots.save_coupled_figure(res, out)
    finally:
        bar.close()
    summary = _summary(res, scenario.name, 1.0)
    summary.update(
        human=True,
        patient=args.patient,
        cuff_stiffness_scale=k,
        coupled=res.coupled_metrics(),
        figures=[p.name for p in written],
        mcap=mcap,
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    moved = ", ".join(f"{c} {v}" for c, v in _misalignment(args.misalignment).items()) or "none"
    print(f"{scenario.title}; the patient inside the device (cuff stiffness ×{k:g}, misalignment {moved} m)")
    for message in unstable:
        print(f"warning: {message}")
    print(res.summary())
    if res.ok:
        print(res.coupled_summary())
    print(f"wrote {len(written)} figure files and summary.json to {out}")
    if mcap is not None:
        print(f"wrote {mcap} (the human arm and the cuffs on /exo/extra)")
    return EXIT_DIVERGED if res.status in UNFINISHED else 0


def cmd_run(args: argparse.Namespace) -> int:
    if args.human:
        return _run_human(args)
    nominal = _urdf_arm(args)
    scale = positive("--plant-mass-scale", args.plant_mass_scale)
    dt = positive("--dt", args.dt, unit="s")
    duration = None if args.duration is None else positive("--duration", args.duration, unit="s")
    scenario = _run_scenario(args, nominal, dt)
    plant = nominal if scale == 1.0 else nominal.with_mass_scale(scale)
    controller = _run_controller(args, nominal, dt)
    stability = check_stability(controller, plant, dt)
    out = _out_dir(args.out)
    mcap = _mcap_path(args.mcap) if args.mcap else None
    live = args.live_port if args.live else None
    if live is not None:
        print(
            f"live view: ws://127.0.0.1:{live} (Foxglove: Open connection → Foxglove WebSocket)",
            file=sys.stderr,
        )
    real_time = args.real_time
    record: str | McapRecorder | None = mcap
    if mcap is not None and args.mcap_precision != PRECISIONS[0]:
        # The recorder takes the precision, and then the live view and pacing too.
        record = McapRecorder(
            mcap, plant.joint_names, precision=args.mcap_precision, live=live, real_time=real_time
        )
        live, real_time = None, False
    bar = Progress(1 + len(plots.KINDS), enabled=not args.quiet)
    unstable: list[str] = []
    try:
        bar.step(f"{scenario.name}: {args.controller}")
        with warnings.catch_warnings(record=True) as caught:
            # exo run reports the margins itself, on stdout with the summary (stderr is for
            # progress and errors): a StabilityWarning becomes a "warning:" line there.
            warnings.simplefilter("always", StabilityWarning)
            res = scenario.run(
                controller,
                nominal=nominal,
                plant=plant,
                dt=dt,
                duration=duration,
                record=record,
                hardware=args.hardware,
                seed=args.seed,
                hard_stops=args.hard_stops,
                live=live,
                real_time=real_time,
            )
        for w in caught:
            if issubclass(w.category, StabilityWarning):
                unstable.append(str(w.message))
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        bar.total = 1 + len(plots.run_figure_kinds(res))
        written = plots.save_run_figures(
            res, out, model=plant, before=lambda kind: bar.step(f"figure {kind}")
        )
    finally:
        bar.close()
    summary = _summary(res, scenario.name, scale)
    summary["figures"] = [p.name for p in written]
    summary["stability_margins"] = stability.margins
    summary["left_range"] = res.left_range
    summary["limit_violations"] = {
        name: {"steps": v.steps, "max_excursion_rad": v.max_excursion, "first_time_s": v.first_time}
        for name, v in res.limit_violations.items()
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    elapsed = bar.elapsed()
    arm = "default arm" if args.urdf is None else f"{args.urdf} ({', '.join(nominal.joint_names)})"
    print(f"{scenario.title}; {arm}; plant mass ×{scale:g}")
    print(f"{controller.name}: {stability}")
    for message in unstable:
        print(f"warning: {message}")
    print(res.summary())
    print(
        "max |τ| (N·m): " + ", ".join(f"{n} {v:.3g}" for n, v in zip(res.joint_names, res.max_abs_torque()))
    )
    print(f"wrote {len(written)} figure files and summary.json to {out} in {elapsed:.1f} s")
    if res.status in UNFINISHED:
        return EXIT_DIVERGED
    return EXIT_LEFT_RANGE if res.left_range else 0


def cmd_check(args: argparse.Namespace) -> int:
    """``exo check``: :func:`exo.assess` on the arm, report.md, report.json and a figure;
    the exit status of the verdict (:data:`exo.assess.VERDICT_EXIT_CODES`)."""
    from .assess import assess

    arm = _urdf_arm(args)
    dt = (
        1.0 / positive("--rate", args.rate, unit="Hz")
        if args.rate is not None
        else positive("--dt", args.dt, unit="s")
    )
    hardware, _ = _hardware_option(args.hardware) if args.hardware is not None else (None, "ideal")
    out = _out_dir(args.out)
    controller: Any = None if args.controller is None else args.controller
    if args.gains is not None:
        # The file's controller first (its verdict), the fitted PID beside it.
        args.delay_compensation = None
        if args.controller is None:
            args.controller = "rbfnn_dob"
        controller = [_file_controller(args, arm, dt), "pid"]
    result = assess(arm, controller=controller, hardware=hardware, dt=dt)
    paths = result.write(out)
    name = "default arm" if args.urdf is None else f"{args.urdf} ({', '.join(arm.joint_names)})"
    print(f"{name}; dt = {dt:g} s; hardware: {args.hardware or 'ideal'}")
    print(result.summary())
    print(f"verdict: {result.verdict} (exit status {result.exit_code})")
    print("wrote " + ", ".join(str(p) for p in paths))
    return result.exit_code


#: The exit status of ``exo tune`` when no candidate was feasible, the start included
#: (history.csv and convergence.png are written, gains.json is not).
EXIT_NO_FEASIBLE_GAINS = 5
#: The controllers ``exo tune`` tunes (the names of :data:`exo.tuning.FIT_TUNABLE`).
TUNE_CONTROLLERS = ("rbfnn_dob", "pid", "computed_torque")
#: The names ``--gains`` of ``exo run`` takes besides the path of a gains file.
GAINS_CHOICES = ("fit", "paper", "tuned")


def _gains_arg(text: str) -> str:
    """``--gains`` of ``exo run``: fit, paper, tuned, or the path of a gains file (``exo tune``)."""
    if text in GAINS_CHOICES or gain_sets.is_gains_path(text):
        return text
    raise argparse.ArgumentTypeError(
        f"expected {', '.join(GAINS_CHOICES)} or the path of a gains file (FILE.json, from exo tune), got {text!r}"
    )


def _file_controller(args: argparse.Namespace, nominal: ArmModel, dt: float) -> Any:
    """``exo run --gains FILE``: the controller of the gains file on the nominal arm (checked
    against it: :func:`exo.gain_sets.read_gains_file`), its delay compensation unless
    ``--delay-compensation``; ``--controller`` left at its default takes the file's."""
    data = gain_sets.read_gains_file(args.gains, arm=nominal)
    asked = CONTROLLER_ALIASES.get(args.controller, args.controller)
    family = {"pid_tuned": "pid", "pid_paper": "pid"}.get(asked, asked)
    if family != data.controller and args.controller != "rbfnn_dob":
        raise ValidationError(
            f"--gains {args.gains}: gains of {data.controller}, but --controller {args.controller}; "
            f"expected --controller {data.controller} (or leave it out)"
        )
    options: dict[str, Any] = {}
    if data.controller == "rbfnn_dob":
        d = data.delay_compensation if args.delay_compensation is None else args.delay_compensation
        options["delay_compensation"] = d
    elif args.delay_compensation is not None:
        raise ValidationError(
            f"--delay-compensation: only rbfnn_dob predicts through the delay; {args.gains} holds {data.controller} gains"
        )
    if not math.isclose(data.dt, dt, rel_tol=1e-9):
        print(
            f"warning: --gains {args.gains}: tuned at dt = {data.dt:g} s, run at --dt {dt:g} s: "
            "the margins below are for this dt",
            file=sys.stderr,
        )
    tuned_hw = data.hardware if data.hardware is not None else "ideal"
    run_hw = args.hardware if args.hardware is not None else "ideal"
    if tuned_hw != run_hw:
        shown = tuned_hw if isinstance(tuned_hw, str) else "the hardware of the file"
        print(
            f"note: --gains {args.gains}: tuned under {shown}, run with --hardware {run_hw}", file=sys.stderr
        )
    ctrl = make_controller(data.batch_controller, nominal, **data.gains, **options)
    return ctrl


def _hardware_option(text: str) -> tuple[Any, Any]:
    """``--hardware`` of ``exo tune`` and ``exo check``: (the spec for :func:`exo.tune` /
    :func:`exo.assess`, the label for the gains file): ``ideal`` (the exact state: no hardware, no noise), ``typical``, or a JSON file of the
    plain-data form of :func:`exo.hardware.as_hardware`."""
    if text == "ideal":
        return None, "ideal"
    if text in HARDWARE_PRESETS:
        return text, text
    path = Path(text)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ValidationError(
            f"--hardware: expected {', '.join(HARDWARE_PRESETS)} or a readable JSON file, got {text!r} ({e.strerror})"
        ) from None
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
        raise ValidationError(f"--hardware {text}: not a JSON hardware description ({e})") from None
    try:
        as_hardware(data, "hardware")
    except ValidationError as e:
        raise ValidationError(f"--hardware {text}: {e}") from None
    return data, data


def _floats(flag: str, text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValidationError(f"{flag}: expected comma-separated numbers, got {text!r}") from None
    if not values:
        raise ValidationError(f"{flag}: expected at least one number, got {text!r}")
    return values


def cmd_tune(args: argparse.Namespace) -> int:
    """``exo tune``: :func:`exo.tune` from the fit on the arm, under the hardware, and a gains file."""
    arm = _urdf_arm(args)
    dt = positive("--dt", args.dt, unit="s")
    hardware, label = _hardware_option(args.hardware)
    scenarios = args.scenario or (
        ["within_limits"] if args.urdf is not None or arm.n_joints != 4 else ["periodic"]
    )
    plants = _floats("--plants", args.plants)
    seeds = [int(v) for v in _floats("--seeds", args.seeds)] if hardware is not None else None
    per_joint = [g for g in args.per_joint.split(",") if g] if args.per_joint else False
    delay = args.delay_compensation
    if delay is None:
        delay = "hardware" if args.controller == "rbfnn_dob" and hardware is not None else 0
    out = _out_dir(args.out)
    bar = Progress(args.budget, enabled=not args.quiet)
    seen = [0]

    def progress(done: int, total: int, best: float) -> None:
        while seen[0] < min(done, total):
            seen[0] += 1
            bar.step(f"evaluation {seen[0]}/{total}, best objective {best:.4g}")

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", TuningWarning)
            res = tune(
                arm,
                args.controller,
                scenarios=scenarios,
                dt=dt,
                plants=plants,
                seeds=seeds,
                budget=args.budget,
                hardware=hardware,
                per_joint=per_joint,
                span=args.span,
                seed=args.seed,
                delay_compensation=delay,
                duration=args.duration,
                progress=progress,
            )
    finally:
        bar.close()
    elapsed = bar.elapsed()
    res.history.to_csv(out / "history.csv", index=False)
    fig = res.plot(out / "convergence")
    import matplotlib.pyplot as plt

    plt.close(fig)
    name = "default arm" if args.urdf is None else f"{args.urdf} ({', '.join(arm.joint_names)})"
    print(
        f"exo tune {args.controller} on {name}; hardware {args.hardware}; dt {dt:g} s; {res.score} of "
        f"{len(res.settings['scenarios'])} scenario(s) × plants {plants} × seeds {res.settings['seeds']}"
    )
    print(
        f"start (for_arm): objective {res.initial_objective:.6g}, margin {res.initial_margin:.3g}"
        + ("" if res.history.loc[0, "feasible"] else f" — infeasible: {res.history.loc[0, 'reason']}")
    )
    print(
        f"best: objective {res.objective:.6g}, margin {res.margin:.3g} (required {res.required_margin:.3g})"
    )
    counts = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in res.infeasible_reasons.items())
    print(f"{len(res.history)} candidates in {elapsed:.1f} s, {res.infeasible} infeasible ({counts})")
    if not res.feasible:
        for w in caught:
            print(f"warning: {w.message}")
        print(f"wrote {out / 'history.csv'} and {out / 'convergence.png'}; no gains.json (no feasible gains)")
        return EXIT_NO_FEASIBLE_GAINS
    d = res.settings["delay_compensation"]
    path = gain_sets.write_gains_file(
        out / "gains.json",
        controller=res.controller_name,
        gains=res.gains,
        arm=arm,
        dt=dt,
        hardware=label,
        delay_compensation=max(d) if res.controller_name == "rbfnn_dob" else 0,
        score=res.objective,
        margin=res.margin,
        arm_file=args.urdf,
        extra={
            "start": "for_arm",
            "start_gains": res.initial_gains,
            "start_score": res.initial_objective,
            "start_margin": res.initial_margin,
            "required_margin": res.required_margin,
            "score": res.score,
            "infeasible": res.infeasible,
            "infeasible_reasons": res.infeasible_reasons,
            "seconds": elapsed,
            "settings": res.settings,
        },
    )
    print(f"wrote {path}, {out / 'history.csv'} and {out / 'convergence.png'}")
    shown = scenarios[0] if scenarios[0] in _scenario_names() else "periodic"
    where = f"--urdf {args.urdf}" if args.urdf is not None else f"--scenario {shown}"
    print(
        f"run it: exo run {where} --gains {path}"
        + ("" if label == "ideal" else f" --hardware {args.hardware}")
    )
    return 0


def _add_tune_parser(sub: Any) -> None:
    p = sub.add_parser(
        "tune",
        help="tune a controller's gains from the fit on an arm, under its hardware: a gains file",
        description=_wrap(
            "Tune one built-in controller's gains on the arm (the default one, or the chain of --urdf) "
            "by CMA-ES (exo.tune): start from the gains fitted to the arm (for_arm), search each gain "
            "within ×1/SPAN … ×SPAN of it, keep the fit's stability margin as a constraint, run every "
            "candidate under the hardware with several noise seeds and score it by its worst run. "
            "Writes gains.json (read by exo run --gains FILE and Controller(arm, gains=FILE)), "
            "history.csv and convergence.png into --out. "
            f"Exit status 0 with gains written, {EXIT_NO_FEASIBLE_GAINS} when no candidate was feasible "
            f"(the start included), {EXIT_ERROR} for a bad argument."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_arm_arguments(p)
    p.add_argument(
        "--controller",
        default="rbfnn_dob",
        choices=TUNE_CONTROLLERS,
        help="controller to tune (default: rbfnn_dob)",
    )
    p.add_argument(
        "--hardware",
        default="ideal",
        metavar="ideal|typical|FILE.json",
        help="hardware of every run: a preset or a JSON file of exo.hardware.as_hardware's plain data (default: ideal)",
    )
    p.add_argument(
        "--budget", type=int, default=200, metavar="N", help="candidates to evaluate (default: 200)"
    )
    p.add_argument("--out", default="out/tune", metavar="DIR", help="output directory (default: out/tune)")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="control period in s (default: 0.001)")
    p.add_argument(
        "--scenario",
        action="append",
        choices=["within_limits", *_scenario_names()],
        metavar="NAME",
        help="scenario of the objective, repeatable (default: within_limits, the multisine inside the "
        "joint ranges; periodic on the default arm)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="seconds of every run (default: the scenario's)",
    )
    p.add_argument(
        "--plants", default="1.0", metavar="X,Y", help="plant mass scales of the objective (default: 1.0)"
    )
    p.add_argument(
        "--seeds",
        default="0,1,2",
        metavar="A,B",
        help="hardware noise seeds of every candidate (default: 0,1,2)",
    )
    p.add_argument(
        "--per-joint",
        default="",
        metavar="G,H",
        help="gains searched per joint, e.g. lam,k_l (default: one factor per gain)",
    )
    p.add_argument(
        "--span",
        type=float,
        default=START_SPAN,
        metavar="F",
        help=f"search within ×1/F … ×F of the fit (default: {START_SPAN:g})",
    )
    p.add_argument("--seed", type=int, default=1, metavar="N", help="seed of the search (default: 1)")
    p.add_argument(
        "--delay-compensation",
        type=int,
        default=None,
        metavar="D",
        help="rbfnn_dob: the actuation delay it predicts through (default: the hardware's, 0 on ideal)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (default: shown)")
    p.set_defaults(func=cmd_tune)


def cmd_foxglove_layout(args: argparse.Namespace) -> int:
    text = layout_text()
    if args.out in (None, "-"):
        sys.stdout.write(text)
        return 0
    out = Path(args.out)
    if not out.parent.is_dir():
        raise ValidationError(f"--out: the directory {str(out.parent)!r} does not exist")
    out.write_text(text, encoding="utf-8")
    print(f"wrote {out} (Foxglove: Layouts → Import from file)")
    return 0


def layout_text() -> str:
    """The Foxglove layout shipped with exo (3D arm, joint angles vs reference, torques, observer)."""
    return (Path(__file__).parent / "data" / "foxglove-layout.json").read_text(encoding="utf-8")


def _scenario_names() -> dict[str, str]:
    return {name: sc.title for name, sc in scenarios.SCENARIOS.items()}


def _controller_names() -> list[str]:
    return list(CONTROLLER_NAMES)


def _wrap(text: str) -> str:
    """A description for the raw help formatter (which keeps the epilog's lists as written)."""
    import textwrap

    return textwrap.fill(text, width=88)


def _names_epilog() -> str:
    lines = ["scenarios:"]
    lines += [f"  {name:<18} {title}" for name, title in _scenario_names().items()]
    lines += ["controllers:"]
    lines += [f"  {name:<18} {_CONTROLLER_HELP.get(name, '')}" for name in _controller_names()]
    return "\n".join(lines)


#: One line per built-in controller for the help texts.
_CONTROLLER_HELP = {
    "rbfnn_dob": "the paper's RBF-network adaptive controller with disturbance observer, paper gains",
    "pid_paper": "PID with the paper's gains (Kp {kp:g}, Ki {ki:g}, Kd {kd:g})".format(**PAPER_PID_GAINS),
    "pid_tuned": "PID tuned by pole placement on the nominal model (ω = 30 rad/s)",
    "computed_torque": "computed torque with integral action and joint damping on the nominal model",
    **{alias: f"= {name}" for alias, name in CONTROLLER_ALIASES.items()},
}


def _run_options(p: argparse.ArgumentParser, *, out: str, duration: str, mcap: str) -> None:
    """The options ``exo run`` and ``exo reproduce`` share: --out, --duration, --dt, --quiet, --mcap."""
    p.add_argument(
        "--out", default=out, metavar="DIR", help=f"output directory, created if needed (default: {out})"
    )
    p.add_argument("--duration", type=float, default=None, metavar="S", help=duration)
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="control period in s (default: 0.001)")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar or progress lines on stderr (default: shown)"
    )
    p.add_argument("--mcap", metavar="PATH", help=mcap)
    p.add_argument(
        "--mcap-precision",
        choices=PRECISIONS,
        default=PRECISIONS[0],
        help="how --mcap stores the per-step values: float64 bit for bit, or float32 (relative "
        "error at most 6e-8, about a third fewer bytes) (default: float64)",
    )


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port in [0, 65535], got {port}")
    return port


def _add_arm_arguments(p: argparse.ArgumentParser) -> None:
    """--urdf, --base-link, --tip-link, --locked and --limits (the arm of a command; read by
    :func:`_urdf_arm` / :func:`urdf_arm_options`)."""
    p.add_argument(
        "--urdf", metavar="FILE", help="the arm: the serial chain of this URDF (default: the default arm)"
    )
    p.add_argument(
        "--base-link", metavar="LINK", help="with --urdf: the chain's first link (default: the root)"
    )
    p.add_argument(
        "--tip-link",
        metavar="LINK",
        help="with --urdf: the chain's last link; everything beyond it is merged into it (default: the end "
        "of the chain, or the link where it branches after a moving joint)",
    )
    p.add_argument(
        "--locked",
        action="append",
        metavar="JOINT=VALUE",
        help="with --urdf: freeze a joint of the chain, or one beyond the tip, at VALUE (rad, m for a "
        "prismatic joint); repeatable (default: none)",
    )
    p.add_argument(
        "--limits",
        action="append",
        metavar="JOINT=LOWER:UPPER",
        help="with --urdf: the position range of a joint, rad (a continuous joint's, default -pi:pi with a "
        "warning, or instead of a revolute joint's); repeatable",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="exo", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"exo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser(
        "info",
        help="the version and the default arm (or a URDF's)",
        description="Print the version and the arm: the default one, or with --urdf the chain exo "
        "reads from that file (names, ranges, limits, masses, and whether the effort limits hold "
        "the arm against gravity over its ranges).",
    )
    _add_arm_arguments(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser(
        "check",
        help="would the controller run on this arm and hardware? a verdict, report.md, report.json",
        description=_wrap(
            "Fit each controller to the arm through the hardware, compute its stability margins "
            "through the hardware, survey the arm (gravity against the effort limits, speeds against the "
            "velocity limits, near-singular postures) and confirm with runs (the nominal arm, masses "
            "×0.8 and ×1.2, three hardware seeds, the scenarios sized to the arm). Prints the verdict — "
            "runs, marginal or fails — with its reasons and writes report.md, report.json and "
            "assessment.png/svg into --out. Exit status: 0 runs, 5 marginal, 6 fails, 2 a refused "
            "argument (docs/own-arm.md)."
        ),
    )
    _add_arm_arguments(p)
    p.add_argument(
        "--hardware",
        default=None,
        metavar="ideal|typical|FILE.json",
        help="the device's encoders, velocity estimator and actuators: a preset or a JSON file "
        '{"sensor": {...}, "estimator": {...}, "actuator": {...}} (default: ideal)',
    )
    p.add_argument(
        "--controller",
        default=None,
        metavar="NAME|all",
        help="rbfnn_dob, pid, computed_torque or all (default: rbfnn_dob, and the fitted PID as the "
        "baseline; the verdict is the first controller's)",
    )
    p.add_argument(
        "--gains",
        default=None,
        metavar="FILE",
        help="assess the gains of this file (exo tune's gains.json) instead of fitting them; the fitted "
        "PID beside them",
    )
    p.add_argument("--rate", type=float, default=None, metavar="HZ", help="control rate, Hz (default: 1000)")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="control period in s (default: 0.001)")
    p.add_argument("--out", default="out/check", metavar="DIR", help="output directory (default: out/check)")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser(
        "reproduce",
        help="the paper's Table 2, every scenario with every controller, figures and report.md",
        description=_wrap(
            "Run the paper's periodic experiment (Table 2: the proposed controller, the paper-gain "
            "PID, a tuned PID, computed torque and two ablations, on plants of 1, 0.8 and 1.2 × the nominal "
            "mass) and every scenario of exo.scenarios with every built-in controller; print Table 2 beside "
            "the paper's and write report.md (embedding the figures), table2.md, table2.json and "
            "figures/<scenario>/*.png|svg into --out."
        ),
        epilog=_names_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _run_options(
        p,
        out="out",
        duration="simulated seconds of every run (default: each scenario's own duration, 20 s for Table 2)",
        mcap="also record the proposed controller's periodic run to this MCAP file (default: none)",
    )
    p.add_argument(
        "--no-figures",
        action="store_true",
        help="the same runs, tables and report.md without drawing the figures (default: drawn)",
    )
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser(
        "run",
        help="one scenario with one controller: figures, summary and summary.json",
        description=_wrap(
            "Simulate one built-in controller on one scenario (the nominal model is the default "
            "arm; the plant may be heavier or lighter), print a summary, and write tracking, torque, "
            "disturbance (and, for rbfnn_dob, stability) figures as PNG and SVG and summary.json into --out. "
            "With --urdf FILE the arm is the chain of that file (--base-link/--tip-link select it in a "
            "tree), the reference a multisine inside its joint ranges without disturbance, and the gains "
            "are fitted to it (for_arm) unless --gains paper. "
            f"Exit status 0 when the run finished inside the joint ranges, {EXIT_DIVERGED} when it "
            f"diverged, {EXIT_LEFT_RANGE} when it finished but a joint left its position range (the "
            f"figures and summary.json are still written), {EXIT_ERROR} for a bad argument."
        ),
        epilog=_names_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--scenario",
        default=None,
        choices=list(_scenario_names()),
        metavar="NAME",
        help="scenario (required without --urdf; see below), on any arm: on a --urdf arm each one moves "
        "through fractions of the joint ranges against the default patient scaled to the arm "
        "(docs/scenarios.md); with --urdf the default is the multisine inside the joint ranges",
    )
    _add_arm_arguments(p)
    _add_speed_share_argument(p)
    p.add_argument(
        "--reference",
        metavar="FILE.csv",
        help="reference from a CSV file: a 't' or 'time' column (s) and one column per joint name, rad "
        "(default: the scenario's)",
    )
    gains = p.add_mutually_exclusive_group()
    gains.add_argument(
        "--gains",
        type=_gains_arg,
        default=None,
        metavar="fit|paper|tuned|FILE.json",
        help="fit: gains fitted to the arm and dt (for_arm; default with --urdf); paper: the named "
        "controller's own gains, the paper's (default without --urdf); tuned: the preset exo.tune "
        "found for the default arm at 1 kHz (rbfnn_dob; docs/sweeps.md); FILE.json: a gains file "
        "of exo tune for this arm (its controller, unless --controller names another)",
    )
    gains.add_argument(
        "--fit", dest="gains", action="store_const", const="fit", help="= --gains fit (default: see --gains)"
    )
    p.add_argument(
        "--hard-stops",
        action="store_true",
        help="mechanical end stops at the joint limits in the plant (exo.HardStops; default: none)",
    )
    p.add_argument(
        "--controller",
        default="rbfnn_dob",
        choices=list(_controller_names()),
        metavar="NAME",
        help="built-in controller (default: rbfnn_dob, the paper's; see below)",
    )
    p.add_argument(
        "--mode",
        default=None,
        choices=list(MODE_NAMES),
        help="rehabilitation mode of rbfnn_dob (exo.modes, docs/modes.md; default: none, the paper's "
        "tracker), on the default arm (its device model). The scenarios' disturbances are made for a "
        "tracker: the paper's (periodic) grows with the motion and drives the wrist past the speed "
        "bound in every other mode; active_assisted runs in all",
    )
    p.add_argument(
        "--mode-param",
        action="append",
        metavar="KEY=VALUE[,VALUE...]",
        help="a parameter of --mode, one value or one per joint; repeatable: transparent "
        "inertia_compensation; impedance stiffness, damping, inertia_feedforward (0/1); "
        "assist_as_needed forgetting, tunnel, bound, wall (default: the mode's)",
    )
    p.add_argument(
        "--plant-mass-scale",
        type=float,
        default=1.0,
        metavar="X",
        help="plant link masses and inertias × X against the controller's nominal model (default: 1)",
    )
    p.add_argument(
        "--hardware",
        default=None,
        choices=list(HARDWARE_PRESETS),
        help="encoders, velocity estimator and actuators between plant and controller (exo.hardware; "
        "default: none, the exact state and torque)",
    )
    p.add_argument(
        "--seed", type=int, default=0, metavar="N", help="seed of the hardware's noise (default: 0)"
    )
    p.add_argument(
        "--delay-compensation",
        type=int,
        default=None,
        metavar="D",
        help="rbfnn_dob: the actuation delay D in control periods the controller predicts through "
        "(default 0; 1 for --hardware typical; docs/hardware.md)",
    )
    _run_options(
        p,
        out="out/run",
        duration="simulated seconds (default: the scenario's own)",
        mcap="also record the run to this MCAP file (default: none)",
    )
    p.add_argument(
        "--live",
        action="store_true",
        help="serve the run live over Foxglove's WebSocket protocol on 127.0.0.1 (default: off)",
    )
    p.add_argument(
        "--live-port",
        type=_port,
        default=LIVE_PORT,
        metavar="P",
        help=f"port of --live (default: {LIVE_PORT})",
    )
    p.add_argument(
        "--real-time",
        action="store_true",
        help="pace the run at the wall clock (with --live or --mcap; default: as fast as it runs)",
    )
    p.add_argument(
        "--human",
        action="store_true",
        help="the patient inside the device: the device alone, the subject's own arm and three cuffs "
        "(exo.CoupledPlant, docs/coupled.md); prints human and device tracking, cuff forces and "
        "torques, and the share of the patient's torque the observer recovers (default: the lumped arm)",
    )
    p.add_argument(
        "--cuff-stiffness",
        type=float,
        default=1.0,
        metavar="X",
        help="with --human: every cuff stiffness x X against the published one (default: 1)",
    )
    p.add_argument(
        "--misalignment",
        action="append",
        metavar="CENTRE=X,Y,Z",
        help=f"with --human: offset of a human joint centre ({', '.join(CENTRES)}) from the device's "
        "axes, m; repeatable (default: none)",
    )
    p.add_argument(
        "--patient",
        default="passive",
        choices=list(PATIENTS),
        help="with --human: the patient on the human joints: passive (a relaxed patient), paper "
        "(eqs. (73)-(74), unstable on the human wrist), none (default: passive)",
    )
    p.set_defaults(func=cmd_run, usage_error=p.error)

    _add_tune_parser(sub)

    p = sub.add_parser(
        "foxglove-layout",
        help="the Foxglove layout for exo's recordings (3D arm, angles, torques, observer)",
        description="Write the Foxglove layout for exo's recordings and live view (3D panel of the "
        "arm, joint angles vs reference, torques, observer) to --out, or to standard output.",
    )
    p.add_argument("--out", default=None, metavar="FILE", help="file to write (default: standard output)")
    p.set_defaults(func=cmd_foxglove_layout)

    p = sub.add_parser(
        "report",
        help="summary, arrays and figures of a recorded run (.mcap)",
        description="Read an MCAP recording of exo (exo.simulate(record=...), exo.McapRecorder, "
        "exo reproduce --mcap) and write summary.json, arrays.npz and the figures into --out.",
    )
    p.add_argument("log", help="the .mcap file")
    p.add_argument("--out", default="out/report", help="output directory (default: out/report)")
    p.set_defaults(func=cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "command", None) == "run" and args.scenario is None and args.urdf is None:
        args.usage_error("the following arguments are required: --scenario (or --urdf FILE)")
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args))
    except ExoError as e:
        print(f"exo: error: {e}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
