//! One closed-loop run ([`run`], [`run_with`]) and many in parallel ([`run_batch`]).

use std::cell::Cell;

use exo_core::{
    simulate, simulate_with_hardware, Chain, Controller, Disturbance, Error, Hardware, RbfInternals,
    Reference, SVector, Scaled, SimConfig, SimOutcome, State, StepResult,
};
use rayon::prelude::*;

use crate::controller::AnyController;
use crate::disturbance::DisturbanceSource;
use crate::record::Record;
use crate::reference::ReferenceSource;
use crate::schema::Step;

/// Everything one run needs.
pub struct RunSpec<const N: usize> {
    /// The simulated arm.
    pub plant: Chain<f64, N>,
    /// The controller (reset before the run).
    pub controller: AnyController<N>,
    /// The disturbance d (reset before the run).
    pub disturbance: DisturbanceSource<N>,
    /// Factor on the disturbance (1: as modelled).
    pub disturbance_scale: f64,
    /// The reference.
    pub reference: ReferenceSource<N>,
    /// Initial state.
    pub initial: State<f64, N>,
    /// dt, substeps, speed bound, duration.
    pub config: SimConfig<f64>,
    /// The sensors, velocity estimator and actuators between the plant and the controller
    /// (`exo_core::simulate_with_hardware`). `None`: the controller gets the exact state and its
    /// torque is applied at once (`exo_core::simulate`, no hardware fields in the record);
    /// `Some(Hardware::ideal())` gives the same steps bit for bit, and records the hardware
    /// fields (then equal to q, q̇ and the applied torque).
    pub hardware: Option<Hardware<f64, N>>,
    /// Seed of the hardware's noise streams (xoshiro256++): the same seed gives the same run bit
    /// for bit, another seed other noise. Unused without hardware.
    pub seed: u64,
}

impl<const N: usize> RunSpec<N> {
    /// True when the run calls back into an interpreter (it then cannot run without its lock,
    /// nor in a batch).
    pub fn needs_gil(&self) -> bool {
        self.controller.needs_gil() || self.disturbance.needs_gil()
    }
}

/// What a run produced: the outcome, the record, and the controller and disturbance in their
/// final state.
pub struct RunOutput<const N: usize> {
    /// Status, steps, final state.
    pub outcome: SimOutcome<f64, N>,
    /// The per-step arrays.
    pub record: Record<N>,
    /// The controller after the run.
    pub controller: AnyController<N>,
    /// The disturbance after the run.
    pub disturbance: DisturbanceSource<N>,
}

impl<const N: usize> RunOutput<N> {
    /// The first failure kept by an external controller, else by an external disturbance
    /// ([`crate::External::failure`]), as `"controller: …"` / `"disturbance: …"`.
    pub fn external_failure(&self) -> Option<String> {
        let controller = match &self.controller {
            AnyController::Custom(c) => c.failure().map(|e| format!("controller: {e}")),
            AnyController::Builtin(_) => None,
        };
        controller.or_else(|| match &self.disturbance {
            DisturbanceSource::Custom(d) => d.failure().map(|e| format!("disturbance: {e}")),
            DisturbanceSource::Model(_) => None,
        })
    }
}

/// The controller's mode and effort estimate of its latest step (`AnyController::modal`).
type Modal<const N: usize> = Cell<Option<(f64, SVector<f64, N>)>>;

/// Keeps the controller's internals (and, where asked, its mode and effort estimate) of its
/// latest step, for the step record; and is the simulated bus's sequence counter where no
/// hardware gives one: without hardware every exact reading is a fresh frame (with hardware the
/// encoder's frame count is forwarded).
pub(crate) struct WithInternals<'a, const N: usize> {
    pub(crate) controller: &'a mut AnyController<N>,
    pub(crate) last: &'a Cell<Option<RbfInternals<f64, N>>>,
    /// Where the mode and effort go (the record's `mode` and `effort` columns), if anywhere.
    modal: Option<&'a Modal<N>>,
    /// Readings handed over so far, the counter of a run without hardware.
    readings: u64,
}

impl<'a, const N: usize> WithInternals<'a, N> {
    pub(crate) fn new(
        controller: &'a mut AnyController<N>,
        last: &'a Cell<Option<RbfInternals<f64, N>>>,
    ) -> Self {
        Self { controller, last, modal: None, readings: 0 }
    }

    /// Also keeps the mode and effort estimate of each step in `modal`.
    pub(crate) fn with_modes(mut self, modal: &'a Modal<N>) -> Self {
        self.modal = Some(modal);
        self
    }
}

impl<const N: usize> Controller<f64, N> for WithInternals<'_, N> {
    fn reset(&mut self) {
        self.controller.reset();
    }

    fn step(&mut self, t: f64, s: &State<f64, N>, r: &Reference<f64, N>, dt: f64) -> StepResult<f64, N> {
        self.readings = self.readings.wrapping_add(1);
        self.step_with_sequence(t, s, r, dt, self.readings)
    }

    fn step_with_sequence(
        &mut self,
        t: f64,
        s: &State<f64, N>,
        r: &Reference<f64, N>,
        dt: f64,
        sequence: u64,
    ) -> StepResult<f64, N> {
        let tau = self.controller.step_with_sequence(t, s, r, dt, sequence)?;
        self.last.set(self.controller.internals());
        if let Some(modal) = self.modal {
            modal.set(self.controller.modal());
        }
        Ok(tau)
    }

    fn brake(&self) -> bool {
        self.controller.brake()
    }
}

/// Runs `spec`: resets its controller and disturbance, runs the closed loop and records every
/// step. Errors only on an invalid configuration or initial state (before any step).
pub fn run<const N: usize>(spec: RunSpec<N>) -> Result<RunOutput<N>, Error> {
    run_with(spec, |_| true)
}

/// Like [`run`], calling `on_step(step)` after every step (e.g. to stream it to a recorder);
/// returning false stops the run (status `Stopped`).
pub fn run_with<const N: usize>(
    spec: RunSpec<N>,
    mut on_step: impl FnMut(&Step<N>) -> bool,
) -> Result<RunOutput<N>, Error> {
    let RunSpec {
        plant,
        mut controller,
        mut disturbance,
        disturbance_scale,
        reference,
        initial,
        config,
        hardware,
        seed,
    } = spec;
    let mut record = Record::with_capacity(config.steps());
    let last = Cell::new(None);
    let modal = Cell::new(None);
    let mut ctrl = WithInternals::new(&mut controller, &last).with_modes(&modal);
    ctrl.reset();
    disturbance.reset();
    let mut scaled = Scaled::new(&mut disturbance, disturbance_scale);
    let outcome = match hardware {
        None => simulate(&plant, &mut ctrl, &mut scaled, &reference, initial, &config, |s| {
            let step = Step::from_sample(s, last.get().as_ref()).with_modes(modal.get());
            record.push(&step);
            on_step(&step)
        })?,
        Some(mut hw) => simulate_with_hardware(
            &plant,
            &mut ctrl,
            &mut scaled,
            &reference,
            initial,
            &config,
            &mut hw,
            seed,
            |h| {
                let step = Step::from_hardware(h, last.get().as_ref()).with_modes(modal.get());
                record.push(&step);
                on_step(&step)
            },
        )?,
    };
    record.drop_incomplete();
    Ok(RunOutput { outcome, record, controller, disturbance })
}

/// Runs every spec of `specs` (e.g. a Monte Carlo study: the same spec with other plants and
/// other [`RunSpec::seed`]s) on a rayon pool of `workers` threads (None: one per core; never
/// more than there are specs) and
/// returns their outputs in the order of `specs`. A spec that needs an interpreter lock
/// ([`RunSpec::needs_gil`]) must not be given here (it would run without the lock): such specs
/// are refused up front with their index.
pub fn run_batch<const N: usize>(
    specs: Vec<RunSpec<N>>,
    workers: Option<usize>,
) -> Result<Vec<Result<RunOutput<N>, Error>>, BatchError> {
    on_pool(specs, workers, RunSpec::needs_gil, run)
}

/// `run` on every spec of `specs` on a rayon pool of `workers` threads (None: one per core; never
/// more than there are specs), in order; refuses 0 workers and, with its index, a spec that
/// `needs_gil`. The one pool of both batch APIs (typed and `any`).
pub(crate) fn on_pool<S: Send, O: Send>(
    specs: Vec<S>,
    workers: Option<usize>,
    needs_gil: impl Fn(&S) -> bool,
    run: impl Fn(S) -> O + Send + Sync,
) -> Result<Vec<O>, BatchError> {
    if workers == Some(0) {
        return Err(BatchError::Workers("expected None or an integer >= 1, got 0".into()));
    }
    if let Some(i) = specs.iter().position(needs_gil) {
        return Err(BatchError::NeedsGil(i));
    }
    // No more threads than runs: a pool starts all of its threads up front.
    let threads = workers.map_or(0, |w| w.min(specs.len().max(1)));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BatchError::Workers(format!("cannot start {workers:?} threads: {e}")))?;
    Ok(pool.install(|| specs.into_par_iter().map(run).collect()))
}

/// Why [`run_batch`] refused a batch.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BatchError {
    /// The worker count: what is wrong with it.
    Workers(String),
    /// The spec at this index calls back into an interpreter.
    NeedsGil(usize),
}

impl core::fmt::Display for BatchError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Workers(m) => write!(f, "workers: {m}"),
            Self::NeedsGil(i) => write!(
                f,
                "configs[{i}]: controller, reference and disturbance: expected built-in ones (a Python callback cannot run in a batch)"
            ),
        }
    }
}

impl std::error::Error for BatchError {}
