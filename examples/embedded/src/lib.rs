//! A firmware-style use of exo-core: the paper's controller (eq. 58) on the default arm, in
//! single precision, behind a C ABI, with neither `std` nor `alloc` — with the rehabilitation
//! modes of `ModalController` (tracking, transparent, impedance, assist-as-needed) switched at
//! run time by `exo_set_mode`, and the patient's estimated torque read by `exo_effort`.
//!
//! The controller lives in a `static` (its 128-unit network is a few kilobytes, fixed size);
//! `exo_step` is what a 1 kHz control interrupt would call.
//!
//! The library is `no_std` and has no allocator; only its own host test (`cargo test`, which
//! needs the test harness's `std`) runs the C functions through every mode on a simulated arm.
#![cfg_attr(not(test), no_std)]

#[cfg(not(test))]
use core::panic::PanicInfo;
use exo_core::{
    device_arm, exoskeleton_arm, AssistAsNeeded, Controller, Impedance, ModalController, Mode, RbfInput,
    RbfnnDob, RbfnnDobGains, Reference, SVector, State,
};

type Ctrl = ModalController<f32, 4, 4, 128>;

static mut CTRL: Option<Ctrl> = None;

/// Builds the controller for a subject of `height` m and `mass` kg with the paper's gains.
/// Returns 0 on success, −1 on invalid arguments.
#[no_mangle]
pub extern "C" fn exo_init(height: f32, mass: f32) -> i32 {
    let built = exoskeleton_arm(height, mass)
        .and_then(|arm| RbfnnDob::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q))
        .and_then(|inner| device_arm(height, mass).map(|device| Ctrl::new(inner, device)));
    match built {
        Ok(ctrl) => {
            // SAFETY: called once at start-up, before the control loop runs (single thread).
            unsafe { *core::ptr::addr_of_mut!(CTRL) = Some(ctrl) };
            0
        }
        Err(_) => -1,
    }
}

/// One control step at time `t` (s) with period `dt` (s): measured `q`, `qd`, reference
/// `q_ref`, `qd_ref`, `qdd_ref` (4 floats each) in, torque `tau` (N·m, within the effort limits)
/// out. Returns 0 on success, −1 before `exo_init`, −2 on invalid input (NaN, dt ≤ 0): then
/// `tau` is zero and the controller state is unchanged.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub extern "C" fn exo_step(
    t: f32,
    q: &[f32; 4],
    qd: &[f32; 4],
    q_ref: &[f32; 4],
    qd_ref: &[f32; 4],
    qdd_ref: &[f32; 4],
    dt: f32,
    tau: &mut [f32; 4],
) -> i32 {
    // SAFETY: only the control loop touches CTRL after exo_init (single thread).
    let Some(ctrl) = (unsafe { (*core::ptr::addr_of_mut!(CTRL)).as_mut() }) else {
        return -1;
    };
    let state = State { q: SVector::from(*q), qd: SVector::from(*qd) };
    let reference =
        Reference { q: SVector::from(*q_ref), qd: SVector::from(*qd_ref), qdd: SVector::from(*qdd_ref) };
    match ctrl.step(t, &state, &reference, dt) {
        Ok(out) => {
            tau.iter_mut().zip(out.iter()).for_each(|(t, o)| *t = *o);
            0
        }
        Err(_) => {
            *tau = [0.0; 4];
            -2
        }
    }
}

/// Switches the mode, bumplessly (the torque jump is absorbed at 1 × effort limit per second):
/// 0 tracking (eq. 58), 1 transparent, 2 impedance (K = 40, 40, 20, 2 N·m/rad, D = 4, 4, 2,
/// 0.1 N·m·s/rad, inertia feed-forward), 3 assist-as-needed (σ_a = 0.3, tunnel 0.05 rad,
/// bound 30, 30, 15, 5 N·m, a wall of 200 1/s). Returns 0 on success, −1 before `exo_init`, −2
/// for another `mode`.
#[no_mangle]
pub extern "C" fn exo_set_mode(mode: i32) -> i32 {
    // SAFETY: only the control loop touches CTRL after exo_init (single thread).
    let Some(ctrl) = (unsafe { (*core::ptr::addr_of_mut!(CTRL)).as_mut() }) else {
        return -1;
    };
    let chosen = match mode {
        0 => Mode::Tracking,
        1 => Mode::transparent(),
        2 => Mode::Impedance(Impedance {
            stiffness: SVector::from([40.0, 40.0, 20.0, 2.0]),
            damping: SVector::from([4.0, 4.0, 2.0, 0.1]),
            inertia_feedforward: true,
        }),
        3 => Mode::AssistAsNeeded(AssistAsNeeded {
            forgetting: 0.3,
            tunnel: SVector::repeat(0.05),
            bound: SVector::from([30.0, 30.0, 15.0, 5.0]),
            wall: 200.0,
        }),
        _ => return -2,
    };
    match ctrl.set_mode(chosen) {
        Ok(()) => 0,
        Err(_) => -2,
    }
}

/// The patient's estimated joint torque of the last step (N·m, 4 floats) into `effort`.
/// Returns 0, or −1 before `exo_init`.
#[no_mangle]
pub extern "C" fn exo_effort(effort: &mut [f32; 4]) -> i32 {
    // SAFETY: only the control loop touches CTRL after exo_init (single thread).
    let Some(ctrl) = (unsafe { (*core::ptr::addr_of!(CTRL)).as_ref() }) else {
        return -1;
    };
    effort.iter_mut().zip(ctrl.effort().iter()).for_each(|(e, x)| *e = *x);
    0
}

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use exo_core::{periodic_reference, Trajectory};

    /// The firmware's C functions, called as a control loop would, on the default arm simulated
    /// in f32 (semi-implicit Euler at 1 kHz, the subject's arm and the device: the lumped plant),
    /// along the paper's periodic reference, switching tracking → transparent → impedance →
    /// assist-as-needed → tracking every 0.5 s: every step succeeds with a finite torque within
    /// the effort limits, the effort estimate is finite, and tracking keeps the path.
    #[test]
    fn every_mode_runs_through_the_c_functions() {
        assert_eq!(exo_set_mode(1), -1, "before exo_init");
        assert_eq!(exo_init(1.75, 75.0), 0);
        assert_eq!(exo_set_mode(7), -2);
        let arm = exoskeleton_arm(1.75_f32, 75.0).unwrap();
        let limits = arm.effort_limits();
        let traj = periodic_reference::<f32>();
        let dt = 1e-3_f32;
        let start = traj.sample(0.0);
        let (mut q, mut qd) = (start.q, start.qd);
        let mut tau = [0.0_f32; 4];
        for (k, mode) in [0, 1, 2, 3, 0].iter().enumerate() {
            assert_eq!(exo_set_mode(*mode), 0, "mode {mode}");
            let mut worst = 0.0_f32;
            for i in 0..500 {
                let t = (k * 500 + i) as f32 * dt;
                let r = traj.sample(t);
                let rc = exo_step(
                    t,
                    &q.into(),
                    &qd.into(),
                    &r.q.into(),
                    &r.qd.into(),
                    &r.qdd.into(),
                    dt,
                    &mut tau,
                );
                assert_eq!(rc, 0, "mode {mode}, t = {t}");
                let applied = SVector::from(tau);
                assert!(applied.iter().zip(limits.iter()).all(|(x, l)| x.is_finite() && x.abs() <= *l));
                let qdd = arm.forward_dynamics(&q, &qd, &applied).unwrap();
                qd += qdd * dt;
                q += qd * dt;
                worst = worst.max((q - r.q).amax());
            }
            let mut effort = [0.0_f32; 4];
            assert_eq!(exo_effort(&mut effort), 0);
            assert!(effort.iter().all(|e| e.is_finite()));
            // Tracking from the start keeps the path. The other modes leave the subject's own
            // limb to the subject (a passive one here: in Transparent the limb's weight drops
            // the arm 1.3 rad in 0.5 s), so only their torques are checked above.
            if k == 0 {
                assert!(worst < 0.1, "tracking: |q − q_ref| reached {worst} rad");
            }
        }
    }
}
