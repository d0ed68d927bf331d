//! [`HardwareConfig`]: exo-core's hardware models (encoder, velocity estimator, actuator) as
//! plain numbers, independent of the joint count, built into `exo_core::Hardware<f64, N>` for
//! the plant of a run when it starts. Every parameter is checked by exo-core's own setter; the
//! presets are exo-core's `Hardware::ideal()` and `Hardware::typical()`, not retyped here.
//!
//! The parameters are the same for every joint but the encoder offsets and the brakes' holding
//! torques: a config without them serves a plant of any joint count, one with them only a plant
//! of as many joints. A brake without holding torques holds the effort limits of the plant it
//! runs on (`exo_core::Brake::of` with None, resolved when the run starts).

use exo_core::{Actuator, Brake, Encoder, Estimator, Hardware, SVector};

/// The velocity estimators by name (`HardwareConfig::estimator`).
pub const ESTIMATOR_NAMES: [&str; 4] = ["backward_difference", "low_pass", "alpha_beta", "levant"];

/// The parameters of the hardware of a run, as the Python `exo.Hardware` takes them.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct HardwareConfig {
    /// Encoder resolution, rad per count (0: continuous).
    pub sensor_resolution: f64,
    /// Encoder noise, rad (standard deviation).
    pub sensor_noise: f64,
    /// Encoder offsets, rad per joint (its length is the joint count), or None: zero for every
    /// joint count.
    pub sensor_offset: Option<Vec<f64>>,
    /// Probability that a sample is lost, in [0, 1).
    pub sensor_dropout: f64,
    /// Sensor delay, samples.
    pub sensor_delay: usize,
    /// The velocity estimator, one of [`ESTIMATOR_NAMES`], or None (the exact q̇).
    pub estimator: Option<&'static str>,
    /// The estimator's parameter: low_pass cutoff Hz, alpha_beta bandwidth Hz, levant Lipschitz
    /// constant of q̈ rad/s²; None for backward_difference.
    pub estimator_param: Option<f64>,
    /// Actuator delay, samples.
    pub actuator_delay: usize,
    /// Current-loop bandwidth, Hz (None: infinite).
    pub current_loop_hz: Option<f64>,
    /// Torque resolution, N·m per LSB (0: continuous).
    pub torque_resolution: f64,
    /// Torque noise, N·m (standard deviation).
    pub torque_noise: f64,
    /// The joints' holding brakes (`exo_core::Brake`), or None: no brakes. They engage only
    /// when the safety layer asks (its `brake` setting, latched).
    pub brake: Option<BrakeConfig>,
}

/// A holding brake on every joint as plain numbers (`exo_core::Brake`).
#[derive(Clone, PartialEq, Debug)]
pub struct BrakeConfig {
    /// Time from the layer's request to the brake holding, s (finite, ≥ 0; usual 0.005 – 0.1,
    /// default `exo_core::BRAKE_ENGAGE_TIME` = 0.02).
    pub engage_time: f64,
    /// Largest torque each engaged brake holds, N·m per joint (finite, ≥ 0; its length is the
    /// joint count; usual 0.5 – 2 × the effort limit), or None: the effort limits of the plant
    /// of the run.
    pub holding_torque: Option<Vec<f64>>,
}

/// Why a [`HardwareConfig`] cannot be built for a plant.
#[derive(Clone, PartialEq, Debug)]
pub enum HardwareError {
    /// A parameter out of range: the message names it, what was expected and what was given.
    Invalid(String),
    /// Per-joint values (`part`: `sensor_offset` or `brake_holding_torque`) for `given` joints,
    /// the plant has another count.
    JointCount {
        /// The parameter, as the Python `exo.Hardware` names it.
        part: &'static str,
        /// Its joint count.
        given: usize,
    },
}

/// `arg: expected <what>, got <v>` when exo-core's setter refused `v`.
fn refused<T>(
    r: Result<T, exo_core::Error>,
    arg: &str,
    what: &str,
    got: impl std::fmt::Display,
) -> Result<T, HardwareError> {
    r.map_err(|_| HardwareError::Invalid(format!("{arg}: expected {what}, got {got}")))
}

/// The estimator named `kind` as one of [`ESTIMATOR_NAMES`] (None stays None).
pub fn estimator_name(kind: Option<&str>) -> Result<Option<&'static str>, String> {
    match kind {
        None => Ok(None),
        Some(k) => ESTIMATOR_NAMES.iter().find(|n| **n == k).copied().map(Some).ok_or_else(|| {
            format!("estimator: expected None or one of {}, got {k:?}", ESTIMATOR_NAMES.join(", "))
        }),
    }
}

fn estimator<const N: usize>(
    kind: Option<&str>,
    param: Option<f64>,
) -> Result<Option<Estimator<f64, N>>, HardwareError> {
    let need = |what: &str| {
        param.ok_or_else(|| {
            HardwareError::Invalid(format!(
                "estimator_param: expected {what} for estimator {kind:?}, got None"
            ))
        })
    };
    Ok(match kind {
        None => None,
        Some("backward_difference") => {
            if let Some(v) = param {
                return Err(HardwareError::Invalid(format!(
                    "estimator_param: expected None for 'backward_difference' (it has no parameter), got {v}"
                )));
            }
            Some(Estimator::backward_difference())
        }
        Some("low_pass") => {
            let v = need("the cutoff, Hz")?;
            Some(refused(Estimator::low_pass(v), "estimator_param", "a cutoff > 0 Hz", v)?)
        }
        Some("alpha_beta") => {
            let v = need("the bandwidth, Hz")?;
            Some(refused(Estimator::alpha_beta(v), "estimator_param", "a bandwidth > 0 Hz", v)?)
        }
        Some("levant") => {
            let v = need("the Lipschitz constant of q̈, rad/s²")?;
            Some(refused(Estimator::levant(v), "estimator_param", "a Lipschitz constant > 0 rad/s²", v)?)
        }
        Some(other) => {
            return Err(HardwareError::Invalid(estimator_name(Some(other)).err().unwrap_or_default()))
        }
    })
}

impl HardwareConfig {
    /// The parameters of exo-core's `h` (the offsets kept only when one is not zero).
    pub fn of<const N: usize>(h: &Hardware<f64, N>) -> Self {
        let e = &h.encoder;
        let (estimator, estimator_param) = match &h.estimator {
            None => (None, None),
            Some(Estimator::BackwardDifference(_)) => (Some("backward_difference"), None),
            Some(Estimator::LowPass(x)) => (Some("low_pass"), Some(x.cutoff())),
            Some(Estimator::AlphaBeta(x)) => (Some("alpha_beta"), Some(x.bandwidth())),
            Some(Estimator::Levant(x)) => (Some("levant"), Some(x.lipschitz())),
        };
        let offset = e.offset();
        let a = &h.actuator;
        Self {
            sensor_resolution: e.resolution(),
            sensor_noise: e.noise(),
            sensor_offset: offset.iter().any(|x| *x != 0.0).then(|| offset.iter().copied().collect()),
            sensor_dropout: e.dropout(),
            sensor_delay: e.delay(),
            estimator,
            estimator_param,
            actuator_delay: a.delay(),
            current_loop_hz: a.bandwidth(),
            torque_resolution: a.resolution(),
            torque_noise: a.noise(),
            brake: h.brake.as_ref().map(|b| BrakeConfig {
                engage_time: b.engage_time,
                holding_torque: (!b.holds_effort_limits())
                    .then(|| b.holding_torque.iter().copied().collect()),
            }),
        }
    }

    /// exo-core's hardware for `N` joints, every parameter checked by its setter (an error
    /// naming the parameter); offsets for another joint count are refused.
    pub fn build<const N: usize>(&self) -> Result<Hardware<f64, N>, HardwareError> {
        let max = exo_core::MAX_DELAY_SAMPLES;
        let enc = Encoder::ideal().with_resolution(self.sensor_resolution);
        let mut enc = refused(
            enc,
            "sensor_resolution",
            "a finite resolution >= 0 rad per count",
            self.sensor_resolution,
        )?;
        enc = refused(
            enc.with_noise(self.sensor_noise),
            "sensor_noise",
            "a finite std dev >= 0 rad",
            self.sensor_noise,
        )?;
        if let Some(off) = &self.sensor_offset {
            if off.len() != N {
                return Err(HardwareError::JointCount { part: "sensor_offset", given: off.len() });
            }
            let off = SVector::<f64, N>::from_row_slice(off);
            enc = refused(enc.with_offset(off), "sensor_offset", "finite offsets, rad", off.transpose())?;
        }
        let dropout = self.sensor_dropout;
        enc = refused(enc.with_dropout(dropout), "sensor_dropout", "a probability in [0, 1)", dropout)?;
        let at_most = format!("at most {max} samples");
        enc = refused(enc.with_delay(self.sensor_delay), "sensor_delay", &at_most, self.sensor_delay)?;
        let est = estimator::<N>(self.estimator, self.estimator_param)?;
        let act = Actuator::ideal().with_delay(self.actuator_delay);
        let mut act = refused(act, "actuator_delay", &at_most, self.actuator_delay)?;
        if let Some(hz) = self.current_loop_hz {
            act = refused(act.with_bandwidth(hz), "current_loop_hz", "None or a bandwidth > 0 Hz", hz)?;
        }
        let res = self.torque_resolution;
        act = refused(
            act.with_resolution(res),
            "torque_resolution",
            "a finite resolution >= 0 N·m per LSB",
            res,
        )?;
        let noise = self.torque_noise;
        act = refused(act.with_noise(noise), "torque_noise", "a finite std dev >= 0 N·m", noise)?;
        let hw = Hardware::new(enc, est, act);
        Ok(match &self.brake {
            None => hw,
            Some(b) => hw.with_brake(b.build::<N>()?),
        })
    }
}

impl BrakeConfig {
    /// exo-core's brake for `N` joints (holding torques of another count refused), checked by
    /// `exo_core::Brake::of`: the error names the parameter.
    pub fn build<const N: usize>(&self) -> Result<Brake<f64, N>, HardwareError> {
        let t = self.engage_time;
        let engage = "a finite engage time >= 0 s";
        let holding = match &self.holding_torque {
            None => None,
            Some(h) if h.len() != N => {
                return Err(HardwareError::JointCount { part: "brake_holding_torque", given: h.len() })
            }
            Some(h) => {
                let v = SVector::<f64, N>::from_row_slice(h);
                if !v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    return Err(HardwareError::Invalid(format!(
                        "brake_holding_torque: expected finite torques >= 0 N·m per joint, got {h:?}"
                    )));
                }
                Some(v)
            }
        };
        refused(Brake::of(t, holding), "brake_engage_time", engage, t)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip() {
        let typical = HardwareConfig::of(&Hardware::<f64, 1>::typical().unwrap());
        assert_eq!(HardwareConfig::of(&typical.build::<3>().unwrap()), typical);
        assert_eq!(HardwareConfig::of(&Hardware::<f64, 2>::ideal()), HardwareConfig::default());
    }

    #[test]
    fn errors_name_the_parameter() {
        let bad = HardwareConfig { sensor_dropout: 1.5, ..Default::default() };
        let e = HardwareError::Invalid("sensor_dropout: expected a probability in [0, 1), got 1.5".into());
        assert_eq!(bad.build::<2>().unwrap_err(), e);
        let bad = HardwareConfig { estimator: Some("low_pass"), ..Default::default() };
        let e = "estimator_param: expected the cutoff, Hz for estimator Some(\"low_pass\"), got None";
        assert_eq!(bad.build::<2>().unwrap_err(), HardwareError::Invalid(e.into()));
        let offsets = HardwareConfig { sensor_offset: Some(vec![0.1, 0.2]), ..Default::default() };
        assert!(offsets.build::<2>().is_ok());
        assert_eq!(
            offsets.build::<3>().unwrap_err(),
            HardwareError::JointCount { part: "sensor_offset", given: 2 }
        );
        assert!(estimator_name(Some("kalman")).unwrap_err().contains("one of backward_difference, low_pass"));
    }

    #[test]
    fn brakes_round_trip_and_errors_name_the_parameter() {
        let brake = |engage_time, holding_torque| HardwareConfig {
            brake: Some(BrakeConfig { engage_time, holding_torque }),
            ..Default::default()
        };
        // Holding torques left to the plant serve any joint count; given, only as many joints.
        let any = brake(0.02, None);
        let built = any.build::<3>().unwrap();
        assert!(built.brake.is_some_and(|b| b.holds_effort_limits() && b.engage_time == 0.02));
        assert_eq!(HardwareConfig::of(&built), any);
        let two = brake(0.01, Some(vec![5.0, 2.0]));
        assert_eq!(HardwareConfig::of(&two.build::<2>().unwrap()), two);
        let e = HardwareError::JointCount { part: "brake_holding_torque", given: 2 };
        assert_eq!(two.build::<4>().unwrap_err(), e);
        let e = "brake_engage_time: expected a finite engage time >= 0 s, got -1";
        assert_eq!(brake(-1.0, None).build::<2>().unwrap_err(), HardwareError::Invalid(e.into()));
        let e = "brake_holding_torque: expected finite torques >= 0 N·m per joint, got [1.0, NaN]";
        let nan = brake(0.02, Some(vec![1.0, f64::NAN]));
        assert_eq!(nan.build::<2>().unwrap_err(), HardwareError::Invalid(e.into()));
    }
}
