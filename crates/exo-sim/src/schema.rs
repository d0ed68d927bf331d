//! The per-step record schema, defined once: every quantity a run records per control step,
//! with its unit, shape, meaning and where it comes from. The [`crate::Record`], the MCAP
//! topics (crate exo-mcap) and the Python binding's field list are all built from
//! [`STEP_FIELDS`].

use exo_core::{HardwareSample, RbfInternals, SVector, Sample};

/// One value per joint, or one scalar per step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldShape {
    /// An `N`-vector per step.
    PerJoint,
    /// One number per step.
    Scalar,
}

/// Which signal of the loop a field reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldSource {
    /// True positions q of the plant.
    Position,
    /// True velocities q̇ of the plant.
    Velocity,
    /// Reference positions q_d.
    ReferencePosition,
    /// Reference velocities q̇_d.
    ReferenceVelocity,
    /// Reference accelerations q̈_d.
    ReferenceAcceleration,
    /// Applied (saturated) torque.
    Torque,
    /// Controller output before saturation.
    RawTorque,
    /// The true disturbance acting on the plant.
    Disturbance,
    /// The controller's observer estimate Q̂ (an RBFNN-DOB internal).
    DisturbanceEstimate,
    /// The controller's sliding variable z (an RBFNN-DOB internal).
    SlidingVariable,
    /// The controller's network output ω̂ᵀΦ (an RBFNN-DOB internal).
    NetworkOutput,
    /// The controller's weight norm ‖ω̂‖_F (an RBFNN-DOB internal).
    WeightNorm,
    /// The encoder reading q̃ the controller was given (a hardware field).
    MeasuredPosition,
    /// The estimated velocity q̂̇ the controller was given (a hardware field).
    EstimatedVelocity,
    /// The commanded torque τ_c, saturated, before the actuator (a hardware field).
    CommandedTorque,
    /// The rehabilitation mode (`exo_core::ModeKind` as a number; a controller with modes).
    Mode,
    /// The patient-effort estimate τ̂_h (`exo_core::ModalController::effort`; a controller
    /// with modes).
    Effort,
}

impl FieldSource {
    /// True for the controller internals (present only when the controller has them).
    pub fn is_internal(self) -> bool {
        matches!(
            self,
            FieldSource::DisturbanceEstimate
                | FieldSource::SlidingVariable
                | FieldSource::NetworkOutput
                | FieldSource::WeightNorm
                | FieldSource::Mode
                | FieldSource::Effort
        )
    }

    /// True for what the hardware made of the loop (present only in runs with hardware,
    /// [`crate::RunSpec::hardware`]).
    pub fn is_hardware(self) -> bool {
        matches!(
            self,
            FieldSource::MeasuredPosition | FieldSource::EstimatedVelocity | FieldSource::CommandedTorque
        )
    }

    /// True for the fields a run may leave out: the controller internals and the hardware
    /// fields. The others are recorded by every run.
    pub fn is_optional(self) -> bool {
        self.is_internal() || self.is_hardware()
    }
}

/// One per-step quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldSpec {
    /// Name in the record, the Python result dict and `McapRecorder.log`.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Per joint or scalar.
    pub shape: FieldShape,
    /// What it is (with the paper's equation where there is one).
    pub doc: &'static str,
    /// The loop signal it reads.
    pub source: FieldSource,
    /// The group it is published in (the MCAP topic `/exo/<group>`).
    pub group: &'static str,
    /// Its key within the group (the MCAP message field).
    pub key: &'static str,
}

const fn joints(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    source: FieldSource,
    group: &'static str,
    key: &'static str,
) -> FieldSpec {
    FieldSpec { name, unit, shape: FieldShape::PerJoint, doc, source, group, key }
}

/// Number of per-step fields.
pub const FIELD_COUNT: usize = 17;

/// Every per-step field, in record order (besides the time `t`, s, of every step).
pub const STEP_FIELDS: [FieldSpec; FIELD_COUNT] = [
    joints("q", "rad", "joint positions q", FieldSource::Position, "joint_state", "q"),
    joints("qd", "rad/s", "joint velocities q̇", FieldSource::Velocity, "joint_state", "qd"),
    joints("q_ref", "rad", "reference positions q_d", FieldSource::ReferencePosition, "reference", "q"),
    joints("qd_ref", "rad/s", "reference velocities q̇_d", FieldSource::ReferenceVelocity, "reference", "qd"),
    joints(
        "qdd_ref",
        "rad/s²",
        "reference accelerations q̈_d",
        FieldSource::ReferenceAcceleration,
        "reference",
        "qdd",
    ),
    joints("tau", "N·m", "applied (saturated) torque", FieldSource::Torque, "torque", "applied"),
    joints("tau_raw", "N·m", "controller output before saturation", FieldSource::RawTorque, "torque", "raw"),
    joints(
        "disturbance_true",
        "N·m",
        "true net external torque τ_h − F_ext acting on the plant",
        FieldSource::Disturbance,
        "observer",
        "true",
    ),
    joints(
        "disturbance_estimate",
        "N·m",
        "observer estimate Q̂ (eq. 54)",
        FieldSource::DisturbanceEstimate,
        "observer",
        "estimate",
    ),
    joints(
        "z",
        "rad/s",
        "sliding variable z = Λe + ė (eq. 15)",
        FieldSource::SlidingVariable,
        "tracking",
        "z",
    ),
    joints(
        "network_output",
        "N·m",
        "network output ω̂ᵀΦ(x) (eq. 58)",
        FieldSource::NetworkOutput,
        "rbf",
        "output",
    ),
    FieldSpec {
        name: "weight_norm",
        unit: "N·m",
        shape: FieldShape::Scalar,
        doc: "Frobenius norm of ω̂",
        source: FieldSource::WeightNorm,
        group: "rbf",
        key: "weight_norm",
    },
    joints(
        "q_measured",
        "rad",
        "encoder reading q̃ given to the controller (runs with hardware)",
        FieldSource::MeasuredPosition,
        "hardware",
        "q_measured",
    ),
    joints(
        "qd_estimated",
        "rad/s",
        "velocity estimate q̂̇ given to the controller (runs with hardware)",
        FieldSource::EstimatedVelocity,
        "hardware",
        "qd_estimated",
    ),
    joints(
        "tau_commanded",
        "N·m",
        "commanded torque τ_c (saturated) before the actuator; tau is then the applied τ_a (runs with hardware)",
        FieldSource::CommandedTorque,
        "hardware",
        "tau_commanded",
    ),
    FieldSpec {
        name: "mode",
        unit: "1",
        shape: FieldShape::Scalar,
        doc: "rehabilitation mode: 0 tracking, 1 transparent, 2 impedance, 3 assist-as-needed (controllers with modes)",
        source: FieldSource::Mode,
        group: "modes",
        key: "mode",
    },
    joints(
        "effort",
        "N·m",
        "patient-effort estimate τ̂_h = Q̂ − ω̂ᵀΦ + ID_nom − M_k q̈̂ (eqs. 50–54; controllers with modes)",
        FieldSource::Effort,
        "modes",
        "effort",
    ),
];

/// The field called `name`.
pub fn field(name: &str) -> Option<&'static FieldSpec> {
    STEP_FIELDS.iter().find(|f| f.name == name)
}

/// The position of the field called `name` in [`STEP_FIELDS`].
pub fn field_index(name: &str) -> Option<usize> {
    STEP_FIELDS.iter().position(|f| f.name == name)
}

/// The quantities of one step, indexed like [`STEP_FIELDS`] (`None`: not recorded). A scalar
/// field keeps its value in entry 0 of the vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<const N: usize> {
    /// Time, s (≥ 0).
    pub t: f64,
    /// The values, in [`STEP_FIELDS`] order.
    pub values: [Option<SVector<f64, N>>; FIELD_COUNT],
}

impl<const N: usize> Default for Step<N> {
    fn default() -> Self {
        Self { t: 0.0, values: [None; FIELD_COUNT] }
    }
}

impl<const N: usize> Step<N> {
    /// A step of the simulation loop, with the controller's internals where it has them.
    pub fn from_sample(s: &Sample<f64, N>, internals: Option<&RbfInternals<f64, N>>) -> Self {
        Self::from_parts(s, internals, None)
    }

    /// A step of a run with hardware: `h.sample` (true state, applied torque) and what the
    /// hardware made of it (measured q̃, estimated q̂̇, commanded τ_c).
    pub fn from_hardware(h: &HardwareSample<f64, N>, internals: Option<&RbfInternals<f64, N>>) -> Self {
        Self::from_parts(&h.sample, internals, Some(h))
    }

    fn from_parts(
        s: &Sample<f64, N>,
        internals: Option<&RbfInternals<f64, N>>,
        hardware: Option<&HardwareSample<f64, N>>,
    ) -> Self {
        let mut values = [None; FIELD_COUNT];
        for (v, f) in values.iter_mut().zip(STEP_FIELDS.iter()) {
            *v = match f.source {
                FieldSource::Position => Some(s.q),
                FieldSource::Velocity => Some(s.qd),
                FieldSource::ReferencePosition => Some(s.reference.q),
                FieldSource::ReferenceVelocity => Some(s.reference.qd),
                FieldSource::ReferenceAcceleration => Some(s.reference.qdd),
                FieldSource::Torque => Some(s.torque),
                FieldSource::RawTorque => Some(s.raw_torque),
                FieldSource::Disturbance => Some(s.disturbance),
                FieldSource::DisturbanceEstimate => internals.map(|i| i.disturbance_estimate),
                FieldSource::SlidingVariable => internals.map(|i| i.z),
                FieldSource::NetworkOutput => internals.map(|i| i.network_output),
                FieldSource::WeightNorm => internals.map(|i| SVector::from_element(i.weight_norm)),
                FieldSource::MeasuredPosition => hardware.map(|h| h.measured.q),
                FieldSource::EstimatedVelocity => hardware.map(|h| h.measured.qd),
                FieldSource::CommandedTorque => hardware.map(|h| h.commanded),
                FieldSource::Mode | FieldSource::Effort => None,
            };
        }
        Self { t: s.t, values }
    }

    /// This step with the mode and the patient-effort estimate of a controller with modes
    /// (`modal`: (mode number, τ̂_h N·m), as `AnyController::modal`; None leaves them out).
    pub fn with_modes(mut self, modal: Option<(f64, SVector<f64, N>)>) -> Self {
        if let Some((mode, effort)) = modal {
            for (v, f) in self.values.iter_mut().zip(STEP_FIELDS.iter()) {
                match f.source {
                    FieldSource::Mode => *v = Some(SVector::from_element(mode)),
                    FieldSource::Effort => *v = Some(effort),
                    _ => {}
                }
            }
        }
        self
    }

    /// The vector of a per-joint field, or the scalar of a scalar one (in entry 0).
    pub fn get(&self, source: FieldSource) -> Option<&SVector<f64, N>> {
        STEP_FIELDS
            .iter()
            .zip(self.values.iter())
            .find(|(f, _)| f.source == source)
            .and_then(|(_, v)| v.as_ref())
    }

    /// The scalar value of the scalar field `source`.
    pub fn scalar(&self, source: FieldSource) -> Option<f64> {
        self.get(source).and_then(|v| v.get(0).copied())
    }

    /// Which fields this step records.
    pub fn layout(&self) -> [bool; FIELD_COUNT] {
        let mut l = [false; FIELD_COUNT];
        for (b, v) in l.iter_mut().zip(self.values.iter()) {
            *b = v.is_some();
        }
        l
    }
}
