//! The measurements of `docs/hardware.md`: the paper's RBFNN-DOB (paper gains) and the tuned
//! PID on the default arm, periodic reference, the paper's disturbance, 10 s, seed 0, run
//! through `exo_core::simulate_with_hardware` with a range of sensing and actuation hardware.
//!
//! * `cargo run --release -p exo-core --example hardware_study -- table [FILTER…]` prints the
//!   findings table at 1 kHz as Markdown (rows whose name contains a FILTER, or all);
//! * `cargo run --release -p exo-core --example hardware_study -- map` prints the stability
//!   map data as CSV: control rate × velocity-filter cutoff (14-bit encoder, low-pass of the
//!   difference; cutoff 0 = the plain difference), control rate × encoder noise (backward
//!   difference), and control rate × the `typical` preset.
//!
//! RMS is of the true tracking error q_d − q over the whole run, rad.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use exo_core::{
    exoskeleton_arm, periodic_reference, simulate_with_hardware, Actuator, Chain, Controller, Encoder, Error,
    Estimator, Hardware, PaperDisturbance, Pid, PidGains, RbfInput, RbfnnDob, RbfnnDobGains, SVector,
    SimConfig, State, Status, Trajectory, PERIODIC_OFFSET, TUNED_EXTRA_DAMPING, TUNED_OMEGA,
};

/// How a run ended: RMS per joint, or where it stopped.
enum Outcome {
    Rms(SVector<f64, 4>),
    Diverged(f64),
    Failed(f64, Error),
}

fn run(
    plant: &Chain<f64, 4>,
    ctrl: &mut dyn Controller<f64, 4>,
    hw: &mut Hardware<f64, 4>,
    dt: f64,
) -> Outcome {
    let traj = periodic_reference();
    let initial = State::at_rest(traj.sample(0.0).q);
    let mut sum = SVector::<f64, 4>::zeros();
    let mut n = 0usize;
    ctrl.reset();
    let config = SimConfig { dt, ..SimConfig::default() };
    let out =
        simulate_with_hardware(plant, ctrl, &mut PaperDisturbance, &traj, initial, &config, hw, 0, |s| {
            let e = s.sample.reference.q - s.sample.q;
            sum += e.component_mul(&e);
            n += 1;
            true
        })
        .unwrap();
    match out.status {
        Status::Completed | Status::Stopped => Outcome::Rms((sum / n as f64).map(f64::sqrt)),
        Status::Diverged { t, .. } => Outcome::Diverged(t),
        Status::ControllerError { t, error } => Outcome::Failed(t, error),
    }
}

/// [`Hardware::typical`] with another velocity estimator (`None` = exact q̇).
fn typical_with(estimator: Option<Estimator<f64, 4>>) -> Result<Hardware<f64, 4>, Error> {
    let mut hw = Hardware::typical()?;
    hw.estimator = estimator;
    Ok(hw)
}

fn table(
    arm: &Chain<f64, 4>,
    ctrls: &mut [(&str, Box<dyn Controller<f64, 4>>)],
    filters: &[String],
) -> Result<(), Error> {
    let enc14 = Encoder::with_bits(14)?;
    let enc17 = Encoder::with_bits(17)?;
    let noisy = Encoder::ideal().with_noise(1e-3)?;
    let exact = Encoder::ideal();
    let act = Actuator::ideal();
    let delay1 = Actuator::ideal().with_delay(1)?;
    let diff = || Some(Estimator::backward_difference());
    let lp = |f: f64| Estimator::low_pass(f).map(Some);
    let ab = |f: f64| Estimator::alpha_beta(f).map(Some);
    let lev = |l: f64| Estimator::levant(l).map(Some);
    let mut rows: Vec<(&str, Hardware<f64, 4>)> = vec![
        ("ideal (exo's simulate)", Hardware::ideal()),
        ("14-bit, backward difference", Hardware::new(enc14, diff(), act)),
        ("14-bit, difference + 50 Hz low-pass", Hardware::new(enc14, lp(50.0)?, act)),
        ("14-bit, difference + 200 Hz low-pass", Hardware::new(enc14, lp(200.0)?, act)),
        ("14-bit, difference + 400 Hz low-pass", Hardware::new(enc14, lp(400.0)?, act)),
        ("17-bit, difference + 200 Hz low-pass", Hardware::new(enc17, lp(200.0)?, act)),
        ("14-bit, alpha-beta 100 Hz", Hardware::new(enc14, ab(100.0)?, act)),
        ("14-bit, alpha-beta 400 Hz", Hardware::new(enc14, ab(400.0)?, act)),
        ("exact q, Levant L = 1e3 rad/s²", Hardware::new(exact, lev(1e3)?, act)),
        ("exact q, Levant L = 1e4 rad/s²", Hardware::new(exact, lev(1e4)?, act)),
        ("1-sample (1 ms) actuation delay", Hardware::new(exact, None, delay1)),
        ("1 kHz current loop", Hardware::new(exact, None, Actuator::ideal().with_bandwidth(1000.0)?)),
        ("14-bit, difference, 1-sample delay", Hardware::new(enc14, diff(), delay1)),
        ("1e-3 rad noise, backward difference", Hardware::new(noisy, diff(), act)),
        ("1e-3 rad noise, difference + 200 Hz low-pass", Hardware::new(noisy, lp(200.0)?, act)),
        ("1e-3 rad noise, alpha-beta 400 Hz", Hardware::new(noisy, ab(400.0)?, act)),
        ("typical", Hardware::typical()?),
        ("typical, backward difference", typical_with(diff())?),
        ("typical, exact q̇", typical_with(None)?),
    ];
    if !filters.is_empty() {
        rows.retain(|(name, _)| filters.iter().any(|f| name.contains(f.as_str())));
    }
    let names: Vec<&str> = ctrls.iter().map(|(n, _)| *n).collect();
    let header: Vec<String> = names.iter().map(|n| format!("{n} RMS (SR, SP, EP, WY) rad")).collect();
    println!("| sensing / actuation (1 kHz) | {} |", header.join(" | "));
    println!("|---|{}", "---|".repeat(names.len()));
    for (name, hw) in rows.iter_mut() {
        let cells: Vec<String> = ctrls
            .iter_mut()
            .map(|(_, c)| match run(arm, c.as_mut(), hw, 1e-3) {
                Outcome::Rms(r) => format!("{:.1e}, {:.1e}, {:.1e}, {:.1e}", r[0], r[1], r[2], r[3]),
                Outcome::Diverged(t) => format!("**diverges at {t:.3} s**"),
                Outcome::Failed(t, e) => format!("controller error at {t:.3} s: {e}"),
            })
            .collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
    Ok(())
}

fn map(arm: &Chain<f64, 4>, ctrls: &mut [(&str, Box<dyn Controller<f64, 4>>)]) -> Result<(), Error> {
    const RATES: [f64; 5] = [500.0, 1000.0, 2000.0, 4000.0, 8000.0];
    const CUTOFFS: [f64; 8] = [0.0, 25.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1600.0];
    const NOISES: [f64; 6] = [0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2];
    println!("map,controller,rate_hz,parameter,status,diverged_at_s,rms_sr,rms_sp,rms_ep,rms_wy");
    let mut cases: Vec<(&str, f64, f64, Hardware<f64, 4>)> = Vec::new();
    for rate in RATES {
        for cutoff in CUTOFFS {
            let est =
                if cutoff > 0.0 { Estimator::low_pass(cutoff)? } else { Estimator::backward_difference() };
            cases.push((
                "rate_x_cutoff",
                rate,
                cutoff,
                Hardware::new(Encoder::with_bits(14)?, Some(est), Actuator::ideal()),
            ));
        }
        for noise in NOISES {
            let enc = Encoder::ideal().with_noise(noise)?;
            cases.push((
                "rate_x_noise",
                rate,
                noise,
                Hardware::new(enc, Some(Estimator::backward_difference()), Actuator::ideal()),
            ));
        }
        cases.push(("rate_x_typical", rate, 0.0, Hardware::typical()?));
    }
    for (name, rate, parameter, hw) in cases.iter_mut() {
        for (cname, ctrl) in ctrls.iter_mut() {
            let row = match run(arm, ctrl.as_mut(), hw, 1.0 / *rate) {
                Outcome::Rms(r) => format!("completed,,{:e},{:e},{:e},{:e}", r[0], r[1], r[2], r[3]),
                Outcome::Diverged(t) => format!("diverged,{t},,,,"),
                Outcome::Failed(t, _) => format!("controller_error,{t},,,,"),
            };
            println!("{name},{cname},{rate},{parameter},{row}");
        }
    }
    Ok(())
}

fn main() -> Result<(), Error> {
    let arm = exoskeleton_arm(1.75, 75.0)?;
    // The posture `exo.PidController.tuned` places its poles at: the periodic reference's middle.
    let q0 = SVector::<f64, 4>::from(PERIODIC_OFFSET);
    let rbf = RbfnnDob::<f64, 4, 4, 128>::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q)?;
    let pid = Pid::new(PidGains::tuned(&arm, &q0, TUNED_OMEGA, TUNED_EXTRA_DAMPING)?)?;
    let mut ctrls: Vec<(&str, Box<dyn Controller<f64, 4>>)> =
        vec![("RBFNN-DOB", Box::new(rbf)), ("tuned PID", Box::new(pid))];
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("map") => map(&arm, &mut ctrls),
        Some("table") | None => table(&arm, &mut ctrls, args.get(1..).unwrap_or(&[])),
        Some(other) => {
            eprintln!("unknown mode {other:?}: expected `table [FILTER…]` or `map`");
            std::process::exit(2)
        }
    }
}
