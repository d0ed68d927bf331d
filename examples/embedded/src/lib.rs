//! A firmware-style use of exo-core: the paper's controller (eq. 58) on the default arm, in
//! single precision, behind a C ABI, with neither `std` nor `alloc` — with the rehabilitation
//! modes of `ModalController` (tracking, transparent, impedance, assist-as-needed) switched at
//! run time by `exo_set_mode`, and the patient's estimated torque read by `exo_effort`.
//!
//! The controller lives in a `static` (its 128-unit network is a few kilobytes, fixed size);
//! `exo_step` is what a 1 kHz control interrupt would call.
#![no_std]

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

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
