"""The controllers: the paper's RBFNN adaptive controller with disturbance observer, and the
baselines it is compared with (PID with the paper's gains, a tuned PID, computed torque).

Every controller has ``step(t, q, qd, q_ref, qd_ref, qdd_ref, dt) -> tau`` (n,) N·m (n the
arm's joints) for use in any loop (another simulator, a real device), and ``reset()``. Gains
accept a scalar (all joints) or one value per joint.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from . import _core, gain_sets, modes
from ._validate import number, positive
from .errors import ValidationError, joints_named
from .hardware import as_hardware
from .model import ArmModel

__all__ = [
    "Controller",
    "RbfnnDobController",
    "PidController",
    "ComputedTorqueController",
    "PAPER_GAINS",
    "PAPER_PID_GAINS",
    "BUILTIN_CONTROLLERS",
    "CONTROLLER_ALIASES",
    "CONTROLLER_NAMES",
    "make_controller",
    "fitted_controller",
    "FITTED_CONTROLLERS",
]

#: The paper's gains of the proposed controller (§4): Λ (1/s), K, K_l (N·m·s/rad), α, Ξ, σ, keyed
#: as :class:`RbfnnDobController`'s keywords (from exo-core's ``RbfnnDobGains::paper()``).
PAPER_GAINS: dict[str, float] = dict(_core.PAPER_RBFNN_DOB_GAINS)
#: The paper's PID gains (§4): kp N·m/rad, ki N·m/(rad·s), kd N·m·s/rad (exo-core ``PidGains::paper()``).
PAPER_PID_GAINS: dict[str, float] = dict(_core.PAPER_PID_GAINS)

Array = np.ndarray


def _model(name: str, value: Any, form: str = "") -> ArmModel:
    if not isinstance(value, ArmModel):
        hint = f" (the arm comes first: {form})" if form else ""
        raise ValidationError(f"{name}: expected an exo.ArmModel{hint}, got {type(value).__name__}")
    return value


def _fitted(kind: str, arm: Any, dt: Any, form: str, hardware: Any = None) -> dict[str, Any]:
    """The gains exo-core's ``for_arm`` fits to ``arm`` at ``dt`` for controller ``kind``, capped
    through ``hardware`` (None, a preset name, an :class:`exo.Hardware` or its dict form)."""
    arm = _model("arm", arm, form)
    hw = as_hardware(hardware)
    return dict(
        _core.fitted_gains(arm._inner, kind, positive("dt", dt, unit="s"), None if hw is None else hw._inner)
    )


def _no_gains(options: dict[str, Any], gains: tuple[str, ...], form: str) -> None:
    given = sorted(set(options) & set(gains))
    if given:
        raise ValidationError(
            f"{', '.join(given)}: for_arm fits the gains; expected only the other keywords of {form}, "
            f"got {', '.join(given)} (build the controller with its constructor to give gains)"
        )


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValidationError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


class Controller:
    """Base of exo's built-in controllers (the Rust object is ``self._inner``)."""

    __slots__ = ("_inner",)
    _inner: _core.Controller

    #: A short name used in tables and logs.
    name: str = "controller"

    def step(self, t: float, q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any, dt: float) -> Array:
        """One control step at time ``t`` (s) with period ``dt`` (s): the torque τ_c (n,), N·m.

        ``q`` rad, ``qd`` rad/s are measured; ``q_ref``, ``qd_ref``, ``qdd_ref`` are the reference.
        The controller's internal states advance by forward Euler over ``dt``.
        """
        return self._inner.step(t, q, qd, q_ref, qd_ref, qdd_ref, dt)

    def reset(self) -> None:
        """Back to the initial state (weights, observer, integrals)."""
        self._inner.reset()

    def __copy__(self) -> Controller:
        # A shallow copy would share the Rust state (weights, observer, a safety layer's latched
        # fault) between two objects that look independent: a copy is a full copy or refused.
        return self.__deepcopy__({})

    def __deepcopy__(self, memo: dict[int, Any]) -> Controller:
        """A full copy if the binding can copy the Rust state, else a ValidationError."""
        if not hasattr(type(self._inner), "__deepcopy__"):
            raise ValidationError(
                f"copy: a {type(self).__name__} holds its state in Rust, which cannot be copied; "
                "build a new one with the same arguments"
            )
        new = type(self).__new__(type(self))
        for cls in type(self).__mro__:
            for slot in getattr(cls, "__slots__", ()):
                if hasattr(self, slot):
                    setattr(new, slot, copy.deepcopy(getattr(self, slot), memo))
        return new

    @property
    def gains(self) -> dict[str, Any]:
        """The gains, per joint."""
        return self._inner.gains()

    def __repr__(self) -> str:
        g = ", ".join(
            f"{k}={np.array2string(np.asarray(v), precision=4, separator=', ')}"
            for k, v in self.gains.items()
        )
        return f"{type(self).__name__}({g})"


def check_delay_compensation(name: str, d: Any) -> int:
    """``d`` as a delay compensation (control periods, an integer from 0 to
    :data:`exo.hardware.MAX_DELAY_SAMPLES`, not a bool); the error names ``name``."""
    if (
        isinstance(d, (bool, np.bool_))
        or not isinstance(d, (int, np.integer))
        or not 0 <= d <= _core.MAX_DELAY_SAMPLES
    ):
        raise ValidationError(
            f"{name}: expected an integer from 0 to {_core.MAX_DELAY_SAMPLES} control periods, got {d!r}"
        )
    return int(d)


class RbfnnDobController(Controller):
    """The paper's RBF-network adaptive controller with disturbance observer, eq. (58):

    τ_c = ω̂ᵀΦ(x) − Q̂ − Ω − K_l α z,  z = Λe + ė,  e = q − q_d,  Ω = M_k(q)(Λė − q̈_d),

    with M_k the diagonal of the ``nominal`` model's M(q), the σ-modified weight law (59) and the
    disturbance observer (50)–(54) with the corrected sign Q̂ = D̂ + K q̇ (docs/paper-notes.md).

    Parameters (scalars or (n,) arrays; defaults are those of the gain set ``gains``, the paper's
    §4 values :data:`PAPER_GAINS` unless told; all but ``nominal`` keyword-only):
        nominal: the controller's model (:class:`exo.ArmModel`); may differ from the plant.
        gains: the named gain set the gains not given default to (:mod:`exo.gain_sets`):
            ``"paper"`` (default; Table 2) or ``"tuned"`` (the preset for the default arm at 1 kHz,
            ``exo/data/tuned_gains.json``, docs/sweeps.md; on hardware with an actuation delay
            give it ``delay_compensation`` too, e.g. 1 under :func:`exo.hardware.typical`), or
            the path of a gains file of ``exo tune`` (``"out/gains.json"``, checked against
            ``nominal``: :func:`exo.gain_sets.read_gains_file`; give it the file's
            ``delay_compensation`` too); a gain given by keyword overrides the set's.
            :attr:`gains` shows the gains in use.
        lam: Λ, 1/s (usual 5–500). k_obs: K, observer gain (0.5–50). k_l: K_l, N·m·s/rad (0.5–50).
        alpha: α (0.1–10). xi: Ξ, adaptation rate (0.1–100). sigma: σ-modification (0.01–1).
        centers: RBF centres (128, n_inputs) or None for the default Halton layout over the joint
            ranges. widths: (128,) or a scalar, or None for the default.
        inputs: network input, ``"q"`` (paper default), ``"q_qd"`` or ``"e_ed"``.
        use_rbf, use_observer: switch the network or the observer off (ablations).
        observer_sign: ``"corrected"`` (default) or ``"printed"`` (eq. (54) as printed: diverges).
        saturate: clamp τ_c at the nominal effort limits and feed the observer the clamped torque.
        weight_bound: bounded adaptation, ‖ω̂_j‖ ≤ weight_bound_j after each update of eq. (59)
            (projection, besides σ-modification); None (default) is off. Usual: the effort limit.
        disturbance_bound: |Q̂_j| ≤ disturbance_bound_j, N·m; None (default) is off. Usual: the
            effort limit. Reaching a bound is counted: :attr:`bound_hits`.
        delay_compensation: the device's actuation delay d in control periods, an integer from 0
            (default: the paper's controller) to :data:`exo.hardware.MAX_DELAY_SAMPLES`; usual 0–3, 1 when a
            command computed in one bus cycle is applied in the next (:func:`exo.hardware.typical`).
            The law then acts on the state predicted d periods ahead from the torques still in
            flight, through the observer's model M_k q̈ = τ + Q̂ − ω̂ᵀΦ, and the observer is fed the
            torque applied in each period (exo-core ``RbfnnDob::set_delay_compensation``;
            docs/hardware.md). Not in the paper. A d above the real delay costs margin.
    """

    __slots__ = ("_limits",)
    name = "rbfnn_dob"

    def __init__(
        self,
        nominal: ArmModel,
        *,
        gains: str = "paper",
        lam: Any = None,
        k_obs: Any = None,
        k_l: Any = None,
        alpha: Any = None,
        xi: Any = None,
        sigma: float | None = None,
        centers: Any = None,
        widths: Any = None,
        inputs: str = "q",
        use_rbf: bool = True,
        use_observer: bool = True,
        observer_sign: str = "corrected",
        saturate: bool = True,
        weight_bound: Any = None,
        disturbance_bound: Any = None,
        delay_compensation: Any = 0,
        mode: Any = None,
        device: Any = None,
        rate_limit: Any = None,
    ) -> None:
        if not isinstance(inputs, str):
            raise ValidationError(f"inputs: expected 'q', 'q_qd' or 'e_ed', got {inputs!r}")
        if not isinstance(observer_sign, str):
            raise ValidationError(f"observer_sign: expected 'corrected' or 'printed', got {observer_sign!r}")
        delay_compensation = check_delay_compensation("delay_compensation", delay_compensation)
        given = {"lam": lam, "k_obs": k_obs, "k_l": k_l, "alpha": alpha, "xi": xi, "sigma": sigma}
        arm = _model("nominal", nominal, "RbfnnDobController(arm, lam=..., ...)")
        self._limits = np.asarray(arm.effort_limits, dtype=float)
        modal: dict[str, Any] = {}
        if mode is not None or device is not None or rate_limit is not None:
            modal = {
                "device": modes.device_of(arm, device)._inner,
                "mode": modes._checked("mode", modes.Tracking() if mode is None else mode, arm.effort_limits),
                "rate_limit": None
                if rate_limit is None
                else np.broadcast_to(np.asarray(rate_limit, dtype=float), (arm.n_joints,)).copy(),
            }
        g = {**PAPER_GAINS, **gain_sets.gain_set("rbfnn_dob", gains, arm=arm)}
        g.update({k: v for k, v in given.items() if v is not None})
        with joints_named(arm.joint_names):
            self._inner = _core.Controller.rbfnn_dob(
                arm._inner,
                g["lam"],
                g["k_obs"],
                g["k_l"],
                g["alpha"],
                g["xi"],
                number("sigma", g["sigma"]),
                centers,
                widths,
                inputs,
                _flag("use_rbf", use_rbf),
                _flag("use_observer", use_observer),
                observer_sign,
                _flag("saturate", saturate),
                delay_compensation,
                **modal,
            )
            if weight_bound is not None or disturbance_bound is not None:
                self._inner.set_adaptation_bounds(weight_bound, disturbance_bound)

    @property
    def mode(self) -> modes.Mode:
        """The rehabilitation mode (:mod:`exo.modes`); :class:`exo.Tracking` for a controller
        built without ``mode`` (the paper's, which has no other)."""
        return modes.mode_from(self._inner.mode) or modes.Tracking()

    def set_mode(self, mode: modes.Mode) -> None:
        """Switches to ``mode`` (or changes its parameters) online, bumplessly: at the switch the
        torque moves by at most ``rate_limit`` × dt per joint and the jump to the new law decays
        at that rate; the weights and the observer carry over (docs/modes.md). Only a controller
        built with ``mode=`` (or ``device=``) has modes. A bad parameter raises
        :class:`exo.ValidationError` and changes nothing."""
        self._inner.set_mode(modes._checked("mode", mode, self._limits))

    @property
    def effort(self) -> Array | None:
        """The patient-effort estimate τ̂_h of the last step (n,), N·m:
        τ̂_h = Q̂ − ω̂ᵀΦ + ID_nom(q, q̇, q̈̂) − M_k q̈̂ (eqs. (50)–(54), docs/modes.md); None for a
        controller built without modes."""
        return self._inner.effort

    @property
    def delay_compensation(self) -> int:
        """The actuation delay d (control periods) the controller predicts across; 0 is the paper's law."""
        return self._inner.delay_compensation

    @property
    def disturbance_estimate(self) -> Array:
        """Q̂ of the last step (n,), N·m (eq. (54))."""
        return self._inner.disturbance_estimate

    @property
    def z(self) -> Array:
        """z = Λe + ė of the last step (n,), rad/s (eq. (15))."""
        return self._inner.z

    @property
    def weights(self) -> Array:
        """ω̂, (128, n): column i is adapted by joint i's z_i (eq. (59))."""
        return self._inner.weights

    @property
    def centers(self) -> Array:
        """RBF centres c_i, (128, n_inputs)."""
        return self._inner.centers

    @property
    def widths(self) -> Array:
        """RBF widths σ_i, (128,) (eq. (22))."""
        return self._inner.widths

    @property
    def bound_hits(self) -> dict[str, int]:
        """Steps since reset in which the weight and the disturbance bound were reached."""
        hits = self._inner.bound_hits
        w, d = (0, 0) if hits is None else hits
        return {"weight": w, "disturbance": d}

    @classmethod
    def for_arm(
        cls, arm: ArmModel, dt: float = 1e-3, hardware: Any = None, **options: Any
    ) -> RbfnnDobController:
        """The controller on ``arm`` with gains fitted to it at control period ``dt`` (s), for any
        joint count (exo-core ``RbfnnDobGains::for_arm``, docs/own-arm.md §4): per joint, K_l, K
        and Ξ are the paper's §4 values times M_eff,max,i / M_eff,max,SP (the rates the paper's
        gains give on the default arm's shoulder; M_eff = 1/(M⁻¹)_ii over the joint ranges),
        Λ = 200 1/s, α = 1, σ = 0.55, then capped so that every joint keeps a discrete-time
        stability margin ≥ 2 (:func:`exo.check_stability`). With ``hardware`` (a preset name,
        an :class:`exo.Hardware` or its dict form) the margin ≥ 2 is kept through it: its delays,
        velocity estimator and current loop (exo-core ``hardware_margins``, docs/own-arm.md).
        ``options``: the other keywords of the constructor (``inputs``, ``saturate``,
        ``weight_bound``, …), not the gains.
        """
        form = "RbfnnDobController.for_arm(arm, dt=1e-3, hardware=None)"
        _no_gains(options, ("lam", "k_obs", "k_l", "alpha", "xi", "sigma"), form)
        g = _fitted("rbfnn_dob", arm, dt, form, hardware)
        return cls(arm, **g, **options)


class PidController(Controller):
    """PID τ = K_p e + K_i ∫e dt + K_d ė with e = q_d − q (the paper's baseline, §4).

    ``PidController(arm, kp=..., ki=..., kd=...)``: the arm first, as for every controller (PID
    itself uses no model; ``arm`` may be left out for the default arm). The gains are keyword-only
    and default to the paper's, :data:`PAPER_PID_GAINS` (K_p = 3 N·m/rad, K_i = 2.5 N·m/(rad·s),
    K_d = 0.1 N·m·s/rad), or with ``gains="out/gains.json"`` to a PID gains file of ``exo tune``
    (checked against ``arm``, :func:`exo.gain_sets.read_gains_file`). :meth:`tuned` gives per-joint gains by pole placement on the nominal
    model. The name is ``"pid_paper"`` with the paper's gains, else ``"pid_custom"``.
    """

    __slots__ = ("name",)

    def __init__(
        self,
        nominal: ArmModel | None = None,
        *,
        kp: Any = None,
        ki: Any = None,
        kd: Any = None,
        gains: Any = None,
    ) -> None:
        names = list(_core.ARM_JOINT_NAMES)  # the default arm's
        if nominal is not None:
            names = _model("nominal", nominal, "PidController(arm, kp=..., ki=..., kd=...)").joint_names
        base = dict(PAPER_PID_GAINS)
        if gains is not None:  # a gains file of exo tune (the paper's gains are not a file)
            if not gain_sets.is_gains_path(gains):
                raise ValidationError(
                    f"gains: expected the path of a gains file (.json) of a PID, got {gains!r}"
                )
            base.update(gain_sets.read_gains_file(gains, controller="pid", arm=nominal).gains)
        kp = base["kp"] if kp is None else kp
        ki = base["ki"] if ki is None else ki
        kd = base["kd"] if kd is None else kd
        with joints_named(names):
            self._inner = _core.Controller.pid(len(names), kp, ki, kd)
        gains = (kp, ki, kd)
        paper = all(
            np.all(np.asarray(g, dtype=float) == PAPER_PID_GAINS[k])
            for g, k in zip(gains, "kp ki kd".split())
        )
        self.name = "pid_paper" if paper else "pid_custom"

    @classmethod
    def tuned(
        cls,
        nominal: ArmModel,
        *,
        q0: Any = None,
        omega: float = _core.TUNED_OMEGA,
        extra_damping: float = _core.TUNED_EXTRA_DAMPING,
    ) -> PidController:
        """PID gains by pole placement: a triple pole at −ω on each joint's nominal inertia M_ii(q0).

        K_d = 3 m ω + d, K_p = 3 m ω², K_i = m ω³, with m = M_ii(q0) of ``nominal``,
        ``omega`` ω in rad/s (default 30) and ``extra_damping`` d in N·m·s/rad (default 1.5), which
        dominates the negative damping of the paper's interaction torque τ_h (eq. (73): up to
        1.2 N·m·s/rad). ``q0`` defaults to the middle of the periodic reference (for an arm of
        other than 4 joints: the middle of its joint ranges).
        """
        nominal = _model("nominal", nominal, "PidController.tuned(arm, omega=...)")
        if q0 is None and nominal.n_joints == len(_core.PERIODIC_OFFSET):
            q0 = np.array(_core.PERIODIC_OFFSET)
        elif q0 is None:  # another arm: the middle of its joint ranges
            p = nominal.params()
            q0 = (p["lower"] + p["upper"]) / 2
        kp, ki, kd = _core.Controller.pid_tuned_gains(
            nominal._inner, q0, positive("omega", omega, unit="rad/s"), number("extra_damping", extra_damping)
        )
        ctrl = cls(nominal, kp=kp, ki=ki, kd=kd)
        ctrl.name = "pid_tuned"
        return ctrl

    @classmethod
    def for_arm(cls, arm: ArmModel, dt: float = 1e-3, hardware: Any = None) -> PidController:
        """PID gains fitted to ``arm`` at control period ``dt`` (s), any joint count (exo-core
        ``PidGains::for_arm``, docs/own-arm.md §4): the triple pole at −30 rad/s of :meth:`tuned`
        on each joint's largest effective inertia M_eff,max,i over its range, K_d = 3mω + d,
        K_p = 3mω², K_i = mω³, the extra damping d = 1.5 N·m·s/rad scaled down for joints lighter
        than the default wrist, then capped so that every joint keeps a discrete-time stability
        margin ≥ 2 (through ``hardware`` when given, as :meth:`RbfnnDobController.for_arm`).
        The name is ``"pid_fit"``."""
        g = _fitted("pid", arm, dt, "PidController.for_arm(arm, dt=1e-3, hardware=None)", hardware)
        ctrl = cls(arm, **g)
        ctrl.name = "pid_fit"
        return ctrl


class ComputedTorqueController(Controller):
    """Computed-torque (inverse-dynamics) control with integral action on the nominal model:

    τ = M̂(q) a + Ĉ(q, q̇)q̇ + Ĝ(q) + τ̂_f(q̇) + D ė,  a = q̈_d + K_d ė + K_p e + K_i ∫e dt,  e = q_d − q.

    By default the linearised error dynamics get a triple pole at −``omega`` (30 rad/s):
    K_p = 3ω² (1/s²), K_i = ω³ (1/s³), K_d = 3ω (1/s); or give ``kp``, ``ki``, ``kd`` directly
    (``ki=0`` is the textbook PD form). ``damping`` D (N·m·s/rad, default 1.5) is joint-space damping
    added to the model-based torque: the outer-loop gains act through M(q) and give the light wrist
    only ≈ 0.3 N·m·s/rad, less than the negative damping of the paper's τ_h (eq. (73)); with
    ``damping=0`` and the paper's disturbance the wrist diverges. ``gains="out/gains.json"``: K_p,
    K_i, K_d and D from a computed-torque gains file of ``exo tune`` (checked against ``nominal``;
    a gain given by keyword overrides the file's).
    """

    __slots__ = ()
    name = "computed_torque"

    def __init__(
        self,
        nominal: ArmModel,
        *,
        omega: float = _core.CTC_OMEGA,
        kp: Any = None,
        ki: Any = None,
        kd: Any = None,
        damping: Any = None,
        gains: Any = None,
    ) -> None:
        if gains is not None:  # a gains file of exo tune: its K_p, K_i, K_d and D
            if not gain_sets.is_gains_path(gains):
                raise ValidationError(
                    f"gains: expected the path of a gains file (.json) of computed torque, got {gains!r}"
                )
            g = gain_sets.read_gains_file(gains, controller="computed_torque", arm=nominal).gains
            kp, ki, kd = (g[k] if v is None else v for k, v in (("kp", kp), ("ki", ki), ("kd", kd)))
            damping = g["damping"] if damping is None else damping
        damping = _core.TUNED_EXTRA_DAMPING if damping is None else damping
        w = positive("omega", omega, unit="rad/s")
        if not math.isfinite(w * w * w):
            raise ValidationError(
                f"omega: expected ω with a finite K_i = ω³ (ω < 5e102 rad/s), got {omega!r}"
            )
        arm = _model("nominal", nominal, "ComputedTorqueController(arm, omega=...)")
        with joints_named(arm.joint_names):
            self._inner = _core.Controller.computed_torque(
                arm._inner,
                3 * w * w if kp is None else kp,
                w * w * w if ki is None else ki,  # not w**3: that raises OverflowError for a huge ω
                3 * w if kd is None else kd,
                damping,
            )

    @classmethod
    def for_arm(cls, arm: ArmModel, dt: float = 1e-3, hardware: Any = None) -> ComputedTorqueController:
        """Computed torque on ``arm`` with gains fitted at control period ``dt`` (s), any joint
        count (exo-core ``ComputedTorqueGains::for_arm``, docs/own-arm.md §4): the triple pole at
        −30 rad/s (K_p = 3ω², K_i = ω³, K_d = 3ω) and the joint damping D = 1.5 N·m·s/rad scaled
        down for joints lighter than the default wrist, then capped so that every joint keeps a
        discrete-time stability margin ≥ 2 (through ``hardware`` when given, as
        :meth:`RbfnnDobController.for_arm`)."""
        g = _fitted(
            "computed_torque",
            arm,
            dt,
            "ComputedTorqueController.for_arm(arm, dt=1e-3, hardware=None)",
            hardware,
        )
        return cls(arm, **g)


#: The built-in controllers by name, each built from the nominal model and optional keyword
#: arguments of its constructor (the names of ``exo run --controller``, of ``simulate_batch``'s
#: ``controller`` and of :func:`exo.simulate`'s ``controller``; every one is run by ``exo reproduce``).
BUILTIN_CONTROLLERS: dict[str, Any] = {
    "rbfnn_dob": lambda nominal, **gains: RbfnnDobController(nominal, **gains),
    "pid_paper": lambda nominal, **gains: PidController(nominal, **gains),
    "pid_tuned": lambda nominal, **gains: PidController.tuned(nominal, **gains),
    "computed_torque": lambda nominal, **gains: ComputedTorqueController(nominal, **gains),
}

#: Short names accepted wherever a controller name is: ``"pid"`` is the tuned PID (the paper's
#: gains diverge on a realistic arm, docs/paper-notes.md; ask for ``"pid_paper"`` by name).
CONTROLLER_ALIASES: dict[str, str] = {"pid": "pid_tuned"}

#: Every accepted controller name: the built-in ones and the aliases.
CONTROLLER_NAMES: tuple[str, ...] = (*BUILTIN_CONTROLLERS, *CONTROLLER_ALIASES)


#: The built-in controllers with gains fitted to the arm (``for_arm``), by the names of
#: :data:`BUILTIN_CONTROLLERS` that have a fitted form: ``pid_tuned`` (and the alias ``pid``) is
#: the fitted PID. ``exo run --urdf`` uses these unless ``--gains paper``.
FITTED_CONTROLLERS: dict[str, Any] = {
    "rbfnn_dob": RbfnnDobController.for_arm,
    "pid_tuned": PidController.for_arm,
    "computed_torque": ComputedTorqueController.for_arm,
}


def fitted_controller(name: str, arm: ArmModel, dt: float = 1e-3, hardware: Any = None) -> Controller:
    """The built-in controller ``name`` with gains fitted to ``arm`` at ``dt`` (s) through
    ``hardware`` (None: ideal), see :data:`FITTED_CONTROLLERS`; ``"pid_paper"`` (the paper's
    fixed gains) has no fitted form."""
    if not isinstance(name, str):
        raise ValidationError(f"controller: expected a name (str), got {type(name).__name__}")
    key = CONTROLLER_ALIASES.get(name, name)
    if key not in FITTED_CONTROLLERS:
        raise ValidationError(
            f"controller: {name!r} has no gains fitted to the arm; expected one of "
            f"{', '.join([*FITTED_CONTROLLERS, *CONTROLLER_ALIASES])} (or ask for the paper's gains)"
        )
    return FITTED_CONTROLLERS[key](_model("arm", arm), dt, hardware=hardware)


def make_controller(name: str, nominal: ArmModel, **gains: Any) -> Controller:
    """The built-in controller ``name`` (a key of :data:`BUILTIN_CONTROLLERS` or of
    :data:`CONTROLLER_ALIASES`) on ``nominal``; ``gains`` are keyword arguments of its constructor
    (e.g. ``make_controller("rbfnn_dob", arm, lam=100.0)``)."""
    if not isinstance(name, str):
        raise ValidationError(f"controller: expected a name (str), got {type(name).__name__}")
    try:
        build = BUILTIN_CONTROLLERS[CONTROLLER_ALIASES.get(name, name)]
    except KeyError:
        raise ValidationError(
            f"controller: unknown name {name!r}; expected one of {', '.join(CONTROLLER_NAMES)}"
        ) from None
    return build(_model("nominal", nominal), **gains)
