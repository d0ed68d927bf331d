//! Hardware in the loop: what lies between a controller and a real joint.
//!
//! The closed loop of [`crate::simulate`] hands the controller the exact state and applies its
//! torque exactly and at once. A device reads encoders ([`Encoder`]: resolution, noise, offset,
//! dropout, delay), estimates q̇ from them ([`VelocityEstimator`]: [`BackwardDifference`],
//! [`LowPassDifference`], [`AlphaBeta`], [`Levant`]) and drives its motors through current
//! loops ([`Actuator`]: delay, bandwidth, torque resolution, noise, cogging [`Ripple`]).
//! [`Hardware`] bundles one of each for a run and [`simulate_with_hardware`] runs a controller
//! through it; `docs/hardware.md` has the models, their sources and what they do to the
//! paper's controller.
//!
//! One control step at t_k with true state x_k (the steps of [`crate::sim`] otherwise):
//!
//! 1. the encoder reads q̃_k from q_k; the estimator turns q̃_k into q̂̇_k (or the true q̇_k is
//!    passed through when [`Hardware::estimator`] is `None`);
//! 2. the controller computes τ_raw from (q̃_k, q̂̇_k) and the reference; τ_c = saturated τ_raw;
//! 3. the actuator turns τ_c into the applied τ_a (saturated again), held over [t_k, t_k + dt];
//! 4. with a holding brake ([`Hardware::with_brake`]), the brake is asked for while the
//!    controller asks ([`Controller::brake`]: the safety layer, latched with `brake` set) and
//!    acts on the plant as a torque from its engage time on ([`crate::Braked`]).
//!
//! Everything is deterministic given the seed of [`simulate_with_hardware`] (xoshiro256++
//! streams, [`NoiseSource`]); [`Hardware::ideal`] reproduces [`crate::simulate`] bit for bit.

use core::cell::Cell;

use nalgebra::{RealField, SVector};

use crate::controller::{saturate, Controller, Reference, StepResult};
use crate::disturbance::Disturbance;
use crate::error::{check_finite, Error, Input};
use crate::integrate::State;
use crate::model::Chain;
use crate::safety::{update_brake_request, Brake, Braked};
use crate::sim::{check_start, simulate, Sample, SimConfig, SimOutcome};
use crate::trajectory::Trajectory;

mod actuator;
mod delay;
mod encoder;
mod rng;
mod velocity;

pub use actuator::{Actuator, Ripple, RIPPLE_HARMONICS};
pub use delay::{DelayLine, MAX_DELAY_SAMPLES};
pub use encoder::Encoder;
pub use rng::NoiseSource;
pub use velocity::{
    AlphaBeta, BackwardDifference, Estimator, Levant, LowPassDifference, VelocityEstimator, LEVANT_LAMBDA0,
    LEVANT_LAMBDA1,
};

/// Encoder bits of [`Hardware::typical`]: 14, the single-turn resolution of the magnetic
/// absolute encoders common on exoskeleton joints (ams AS5048A / AS5047P, 16 384 counts per
/// revolution, Δ = 3.8e-4 rad).
pub const TYPICAL_ENCODER_BITS: u32 = 14;

/// Actuator delay of [`Hardware::typical`], samples: 1, the command computed from the readings
/// of one bus cycle (EtherCAT, CAN) is applied by the drives in the next.
pub const TYPICAL_ACTUATOR_DELAY: usize = 1;

/// Current-loop bandwidth of [`Hardware::typical`], Hz: 1 kHz, the low end of what servo
/// drives for small brushless motors achieve (0.5 – 4 kHz); an assumption, not one
/// datasheet's number (see `docs/hardware.md`).
pub const TYPICAL_CURRENT_LOOP_HZ: f64 = 1000.0;

/// Torque resolution of [`Hardware::typical`], N·m per LSB: 0.01, a 1 mA current set-point
/// step through k_t · gear = 10 N·m/A (e.g. k_t = 0.1 N·m/A and a 100:1 harmonic drive).
pub const TYPICAL_TORQUE_RESOLUTION: f64 = 0.01;

/// Velocity-estimator bandwidth of [`Hardware::typical`], Hz: a critically damped
/// [`AlphaBeta`] tracker at 400 Hz (chosen by the measurements in `docs/hardware.md`).
pub const TYPICAL_ESTIMATOR_HZ: f64 = 400.0;

/// The hardware of one run: sensor, velocity estimator and actuator, and their noise streams.
#[derive(Debug, Clone, PartialEq)]
pub struct Hardware<T: RealField + Copy, const N: usize> {
    /// The joint encoders.
    pub encoder: Encoder<T, N>,
    /// The velocity estimator run on the encoder readings; `None` hands the controller the
    /// plant's exact q̇ (as [`crate::simulate`] does).
    pub estimator: Option<Estimator<T, N>>,
    /// The joint actuators.
    pub actuator: Actuator<T, N>,
    /// The joints' holding brakes, engaged when the controller asks (`None`: no brakes).
    pub brake: Option<Brake<T, N>>,
    sensor_noise: NoiseSource,
    actuator_noise: NoiseSource,
}

impl<T: RealField + Copy, const N: usize> Hardware<T, N> {
    /// A bundle of the given parts (noise streams of seed 0 until [`Hardware::reset`]).
    pub fn new(encoder: Encoder<T, N>, estimator: Option<Estimator<T, N>>, actuator: Actuator<T, N>) -> Self {
        let sensor_noise = NoiseSource::from_seed(0);
        let actuator_noise = sensor_noise.independent();
        Self { encoder, estimator, actuator, brake: None, sensor_noise, actuator_noise }
    }

    /// Perfect hardware: exact q and q̇, the commanded torque applied at once. Runs through it
    /// are bit-identical to [`crate::simulate`].
    pub fn ideal() -> Self {
        Self::new(Encoder::ideal(), None, Actuator::ideal())
    }

    /// Typical exoskeleton hardware: a [`TYPICAL_ENCODER_BITS`]-bit encoder, an
    /// [`AlphaBeta`] tracker at [`TYPICAL_ESTIMATOR_HZ`], and an actuator with
    /// [`TYPICAL_ACTUATOR_DELAY`] sample of delay, a [`TYPICAL_CURRENT_LOOP_HZ`] current
    /// loop and [`TYPICAL_TORQUE_RESOLUTION`] N·m per LSB. Sources in `docs/hardware.md`.
    ///
    /// Through it the paper-gain RBFNN-DOB (and the tuned PID) diverge at 1 kHz — the sample of
    /// delay plus any velocity estimator uses up the wrist's margin — and track from 2 kHz on
    /// (`docs/hardware.md`, tested in `tests/integration/hardware.rs`).
    pub fn typical() -> Result<Self, Error> {
        let c = |x: f64| nalgebra::convert::<f64, T>(x);
        Ok(Self::new(
            Encoder::with_bits(TYPICAL_ENCODER_BITS)?,
            Some(Estimator::alpha_beta(c(TYPICAL_ESTIMATOR_HZ))?),
            Actuator::ideal()
                .with_delay(TYPICAL_ACTUATOR_DELAY)?
                .with_bandwidth(c(TYPICAL_CURRENT_LOOP_HZ))?
                .with_resolution(c(TYPICAL_TORQUE_RESOLUTION))?,
        ))
    }

    /// Starts a run from the true state `initial` with noise streams of `seed`: the encoder and
    /// estimator start at the noise-free reading of `initial.q`, the actuator with zero torque.
    pub fn reset(&mut self, initial: &State<T, N>, seed: u64) {
        self.sensor_noise = NoiseSource::from_seed(seed);
        self.actuator_noise = self.sensor_noise.independent();
        self.encoder.reset(&initial.q);
        if let Some(est) = self.estimator.as_mut() {
            est.reset(&self.encoder.noise_free(&initial.q));
        }
        self.actuator.reset();
        if let Some(b) = self.brake.as_mut() {
            b.release();
        }
    }

    /// The same hardware with holding brakes on every joint (see [`Brake`]; the brake's RK4
    /// step is set from the run's `dt / substeps` when the run starts, and so are its holding
    /// torques from the plant's effort limits for a brake made by [`Brake::of`] with None:
    /// [`Brake::for_run`]).
    pub fn with_brake(mut self, brake: Brake<T, N>) -> Self {
        self.brake = Some(brake);
        self
    }

    /// What the controller sees of the true `state` this sample: (q̃, q̂̇), `dt` s after the
    /// previous sample. Errors as [`VelocityEstimator::update`].
    pub fn measure(&mut self, state: &State<T, N>, dt: T) -> Result<State<T, N>, Error> {
        let q = self.encoder.measure(&state.q, &mut self.sensor_noise);
        let qd = match self.estimator.as_mut() {
            Some(est) => est.update(&q, dt)?,
            None => state.qd,
        };
        Ok(State { q, qd })
    }

    /// The torque applied over the coming period for the commanded (saturated) `torque` at the
    /// true joint angles `q`, never beyond ±`limit`, N·m.
    pub fn actuate(
        &mut self,
        torque: &SVector<T, N>,
        q: &SVector<T, N>,
        limit: &SVector<T, N>,
        dt: T,
    ) -> SVector<T, N> {
        self.actuator.apply(torque, q, limit, dt, &mut self.actuator_noise)
    }
}

/// One emitted step of [`simulate_with_hardware`]: the true sample and what the hardware made
/// of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardwareSample<T: RealField + Copy, const N: usize> {
    /// The step as in [`crate::simulate`]: `sample.q`, `sample.qd` are the TRUE state,
    /// `sample.torque` the APPLIED torque τ_a, `sample.raw_torque` the controller's raw torque.
    pub sample: Sample<T, N>,
    /// What the controller was given: measured q̃ (rad) and estimated q̂̇ (rad/s).
    pub measured: State<T, N>,
    /// The commanded torque τ_c: the controller's torque saturated at the effort limits, N·m.
    pub commanded: SVector<T, N>,
}

#[derive(Debug, Clone, Copy)]
struct Record<T: RealField + Copy, const N: usize> {
    measured: State<T, N>,
    raw: SVector<T, N>,
    commanded: SVector<T, N>,
}

/// The controller as the plant sees it: measurement, controller, actuator.
struct InLoop<'a, T: RealField + Copy, const N: usize, C: ?Sized> {
    ctrl: &'a mut C,
    hardware: &'a mut Hardware<T, N>,
    limit: SVector<T, N>,
    record: &'a Cell<Record<T, N>>,
    /// When the controller first asked for the brake (None: it does not ask now).
    brake_request: &'a Cell<Option<T>>,
}

impl<T: RealField + Copy, const N: usize, C: Controller<T, N> + ?Sized> Controller<T, N>
    for InLoop<'_, T, N, C>
{
    fn reset(&mut self) {
        self.ctrl.reset();
    }

    fn step(&mut self, t: T, state: &State<T, N>, reference: &Reference<T, N>, dt: T) -> StepResult<T, N> {
        let measured = self.hardware.measure(state, dt)?;
        // The simulated bus carries a frame counter: a lost frame repeats it (see
        // `Controller::step_with_sequence`).
        let frame = self.hardware.encoder.frames();
        let raw = self.ctrl.step_with_sequence(t, &measured, reference, dt, frame)?;
        check_finite(&raw, Input::Torque)?;
        let commanded = saturate(&raw, &self.limit);
        let applied = self.hardware.actuate(&commanded, &state.q, &self.limit, dt);
        update_brake_request(self.brake_request, t, self.ctrl.brake());
        self.record.set(Record { measured, raw, commanded });
        Ok(applied)
    }
}

/// Runs the closed loop of [`crate::simulate`] with `hardware` between the plant and `ctrl`
/// (see the module docs), its noise drawn from `seed`, calling `on_step` with every
/// [`HardwareSample`] (return `false` to stop).
///
/// `hardware` is reset first ([`Hardware::reset`] with `initial` and `seed`); `ctrl` and `dist`
/// are not. Errors (before any step) if `config` is invalid or `initial` is not finite; every
/// later failure — including an estimator error, reported as the controller's — is in
/// [`SimOutcome::status`]. With [`Hardware::ideal`] the samples are bit-identical to
/// [`crate::simulate`]'s.
#[allow(clippy::too_many_arguments)]
pub fn simulate_with_hardware<T, const N: usize, C, D, R>(
    plant: &Chain<T, N>,
    ctrl: &mut C,
    dist: &mut D,
    traj: &R,
    initial: State<T, N>,
    config: &SimConfig<T>,
    hardware: &mut Hardware<T, N>,
    seed: u64,
    mut on_step: impl FnMut(&HardwareSample<T, N>) -> bool,
) -> Result<SimOutcome<T, N>, Error>
where
    T: RealField + Copy,
    C: Controller<T, N> + ?Sized,
    D: Disturbance<T, N> + ?Sized,
    R: Trajectory<T, N> + ?Sized,
{
    check_start(config, &initial)?;
    hardware.reset(&initial, seed);
    let step = config.dt / nalgebra::convert::<f64, T>(config.substeps.max(1) as f64);
    let brake = hardware.brake.map(|b| b.for_run(plant, step)).transpose()?;
    let record = Cell::new(Record { measured: initial, raw: SVector::zeros(), commanded: SVector::zeros() });
    let request = Cell::new(None);
    let mut in_loop =
        InLoop { ctrl, hardware, limit: plant.effort_limits(), record: &record, brake_request: &request };
    let emit = |s: &Sample<T, N>| {
        let r = record.get();
        let mut sample = *s;
        sample.raw_torque = r.raw;
        on_step(&HardwareSample { sample, measured: r.measured, commanded: r.commanded })
    };
    match brake {
        None => simulate(plant, &mut in_loop, dist, traj, initial, config, emit),
        Some(brake) => {
            let mut braked = Braked { inner: dist, brake, plant: *plant, request: &request };
            simulate(plant, &mut in_loop, &mut braked, traj, initial, config, emit)
        }
    }
}
