//! The RBFNN-DOB as its sampled loop sees it: the gains of eq. (58) with the loop gain of its
//! network's adaptation (eq. (59)), for [`crate::hardware_margins`] and the fit.
//!
//! Near a posture the basis Φ(x) is almost constant, and eq. (59),
//! ω̂' = −Ξ_j (Φ α_j z_j + σ ω̂), makes the network's output W_j = Φᵀω̂_j a leaky integral of z:
//!
//! W_j' = −Ξ_j S α_j z_j − Ξ_j σ W_j,   S = ΦᵀΦ,   z = Λe + ė (eq. (15)),
//!
//! so the network adds to the torque −Ξ_j S α_j (Λ_j e + ė) / (s + Ξ_j σ): an integral action on
//! the error of gain Ξ S α Λ. With the default basis ([`crate::RbfNetwork::spread`], widths twice
//! the centres' spacing) S is large — ≈ (2π)^(IN/2) inside the box, ≈ 40 for four joints — so a
//! learning rate Ξ that is slow next to the paper's feedback on a human shoulder can outrun the
//! much smaller feedback gains a light joint behind real hardware is fitted with: the network
//! then drives the loop unstable although every margin without it is ≥ 2 (issue 29: on the
//! verdict survey's desk4 through `Hardware::typical` the fitted Ξ of joint 1 was 80× its
//! feedback gain K_l, and the joint ran at 9× its velocity limit; Ξ × 0.3 ran).
//!
//! [`RbfnnDobLoop`] carries S next to the gains; its [`LoopGains::network`] is what the loop
//! model integrates.

use nalgebra::{RealField, SVector};

use crate::controller::rbfnn_dob::{RbfnnDob, RbfnnDobGains};
use crate::controller::stability::LoopGains;
use crate::effective_inertia::posture;
use crate::error::Error;
use crate::integrate::State;
use crate::model::Chain;
use crate::rbf::RbfNetwork;
use crate::FIT_POSTURES;

/// Hidden units of the network [`RbfnnDobLoop::for_default_network`] assumes: exo's default
/// grid (the paper's 128).
pub const DEFAULT_RBF_UNITS: usize = 128;

/// The RBFNN-DOB's gains with the largest ΦᵀΦ of its network (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfnnDobLoop<T: RealField + Copy, const N: usize> {
    /// The gains of eq. (58).
    pub gains: RbfnnDobGains<T, N>,
    /// S: the largest ΦᵀΦ = Σ_h Φ_h(x)² of the network over the joint ranges, dimensionless
    /// (0 – H; ≈ (2π)^(IN/2) for the default basis inside its box; 0 with the network off).
    pub network_energy: T,
}

impl<T: RealField + Copy, const N: usize> RbfnnDobLoop<T, N> {
    /// The gains with the default network the controller builds from `chain`
    /// ([`RbfnnDob::with_default_network`], inputs q, [`DEFAULT_RBF_UNITS`] units): what the
    /// fit ([`RbfnnDobGains::for_arm_through`]) assumes.
    ///
    /// Errors as [`RbfNetwork::spread`] (a joint range that is empty or not finite).
    pub fn for_default_network(gains: RbfnnDobGains<T, N>, chain: &Chain<T, N>) -> Result<Self, Error> {
        let lower = SVector::<T, N>::from_iterator(chain.joints().iter().map(|j| j.limits.lower));
        let upper = SVector::<T, N>::from_iterator(chain.joints().iter().map(|j| j.limits.upper));
        let network = RbfNetwork::<T, N, DEFAULT_RBF_UNITS, N>::spread(&lower, &upper)?;
        let energy = (0..FIT_POSTURES).fold(T::zero(), |s, k| s.max(network.energy(&posture(chain, k))));
        Ok(Self { gains, network_energy: energy })
    }
}

impl<T: RealField + Copy, const N: usize, const IN: usize, const H: usize> RbfnnDob<T, N, IN, H> {
    /// This controller's loop: its gains and the largest ΦᵀΦ of its own network over the
    /// nominal model's joint ranges (at rest: q̇ = 0 for [`crate::RbfInput::QQd`], e = ė = 0 for
    /// [`crate::RbfInput::EEd`]); S = 0 with the network off.
    pub fn loop_gains(&self) -> RbfnnDobLoop<T, N> {
        let energy = if self.use_rbf {
            (0..FIT_POSTURES).fold(T::zero(), |s, k| {
                let q = posture(&self.nominal, k);
                let state = State { q, qd: SVector::zeros() };
                let zero = SVector::zeros();
                s.max(self.network.energy(&self.network_input(&state, &zero, &zero)))
            })
        } else {
            T::zero()
        };
        RbfnnDobLoop { gains: self.gains, network_energy: energy }
    }
}

fn at<T: RealField + Copy, const N: usize>(v: &SVector<T, N>, i: usize) -> T {
    v.get(i).copied().unwrap_or_else(T::zero)
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for RbfnnDobLoop<T, N> {
    fn plant_damping(&self, joint: usize, m_diag: T) -> T {
        self.gains.plant_damping(joint, m_diag)
    }

    fn position_margin(&self, joint: usize, m_diag: T, m_eff: T, dt: T) -> T {
        self.gains.position_margin(joint, m_diag, m_eff, dt)
    }

    fn stiffness(&self, joint: usize) -> T {
        LoopGains::<T, N>::stiffness(&self.gains, joint)
    }

    /// g_v = Ξ_j S α_j, g_x = Λ_j g_v, ℓ = Ξ_j σ (module docs).
    fn network(&self, joint: usize) -> (T, T, T) {
        let g = &self.gains;
        let xi = at(&g.xi, joint);
        let g_v = xi * self.network_energy * at(&g.alpha, joint);
        (at(&g.lambda, joint) * g_v, g_v, xi * g.sigma)
    }

    fn check(&self) -> Result<(), Error> {
        self.gains.validate()?;
        if self.network_energy.is_finite() && self.network_energy >= T::zero() {
            Ok(())
        } else {
            Err(Error::InvalidGain { gain: crate::error::Gain::Width, joint: 0 })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{exoskeleton_arm, hardware_margins, LoopEstimator, LoopHardware, RbfInput, DEFAULT_BODY};

    fn typical_loop() -> LoopHardware<f64> {
        LoopHardware {
            actuator_delay: 1,
            estimator: LoopEstimator::AlphaBeta(400.0),
            current_loop_hz: Some(1000.0),
            ..LoopHardware::ideal()
        }
    }

    /// The default basis has S well above 1 (module docs: ≈ (2π)² inside a 4-d box, less at its
    /// edges), and the controller's own network gives the figure the fit assumes.
    #[test]
    fn the_default_network_has_a_large_loop_gain() {
        let arm = exoskeleton_arm::<f64>(DEFAULT_BODY.0, DEFAULT_BODY.1).unwrap();
        let assumed = RbfnnDobLoop::for_default_network(RbfnnDobGains::paper(), &arm).unwrap();
        let bound = (2.0 * core::f64::consts::PI).powi(2);
        let s = assumed.network_energy;
        assert!(s > 0.25 * bound && s < 1.2 * bound, "S = {s}, (2π)² = {bound}");
        let c = RbfnnDob::<f64, 4, 4, DEFAULT_RBF_UNITS>::with_default_network(
            arm,
            RbfnnDobGains::paper(),
            RbfInput::Q,
        )
        .unwrap();
        assert!((c.loop_gains().network_energy - s).abs() <= 1e-9 * s);
        let mut off = c;
        off.set_use_rbf(false);
        assert_eq!(off.loop_gains().network_energy, 0.0);
    }

    /// Through typical hardware the fit keeps the network's loop at margin ≥ 2; a faster
    /// network (Ξ × 20) lowers every joint's margin and takes some below the fit's 2. (The
    /// margin is a factor on the network's gain at a fixed leak Ξσ, not on Ξ: a very fast
    /// network tends to the proportional gain S α / σ on z.)
    #[test]
    fn the_fit_caps_the_network_and_a_faster_one_loses_margin() {
        let arm = exoskeleton_arm::<f64>(DEFAULT_BODY.0, DEFAULT_BODY.1).unwrap();
        let hw = typical_loop();
        let gains = RbfnnDobGains::for_arm_through(&arm, 1e-3, &hw).unwrap();
        let fitted = RbfnnDobLoop::for_default_network(gains, &arm).unwrap();
        let m = hardware_margins(&fitted, &arm, 1e-3, &hw).unwrap();
        for j in 0..4 {
            assert!(m.network[j] >= 2.0 * (1.0 - 1e-6), "joint {j}: network margin {}", m.network[j]);
        }
        let fast = RbfnnDobLoop { gains: RbfnnDobGains { xi: gains.xi * 20.0, ..gains }, ..fitted };
        let f = hardware_margins(&fast, &arm, 1e-3, &hw).unwrap();
        for j in 0..4 {
            assert!(f.network[j] < m.network[j], "joint {j}: {} !< {}", f.network[j], m.network[j]);
        }
        assert!(f.network.iter().any(|x| *x < 2.0), "Ξ × 20: {:?}", f.network);
        let plain = hardware_margins(&gains, &arm, 1e-3, &hw).unwrap();
        assert!(plain.network.iter().all(|m| *m >= 1e5), "no network, no limit: {:?}", plain.network);
    }
}
