//! Full-torque chatter: the wanted torque (controller + soft zones, before saturation) jumping
//! between +limit and −limit from one step to the next, the signature of a loop that is not
//! stable at this dt (e.g. a huge K_l of eq. (58), or gains tuned for a faster loop). Each
//! such reversal is one bit in a per-joint window of the last `chatter_window` steps.

use nalgebra::{RealField, SVector};

use crate::safety::config::SafetyConfig;

/// Per joint: the reversal history (bit 0 = this step) and the sign of the last step's torque
/// if it was at the limit (0 otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ChatterMonitor<const N: usize> {
    history: [u64; N],
    last_sign: [i8; N],
}

impl<const N: usize> ChatterMonitor<N> {
    pub(crate) fn new() -> Self {
        Self { history: [0; N], last_sign: [0; N] }
    }

    /// Feeds the wanted torque of one step. Returns the joint with the most reversals within
    /// the window and their number.
    pub(crate) fn feed<T: RealField + Copy>(
        &mut self,
        cfg: &SafetyConfig<T, N>,
        wanted: &SVector<T, N>,
    ) -> (usize, u32) {
        let w = cfg.chatter_window.min(64);
        let mask = if w >= 64 { u64::MAX } else { (1u64 << w) - 1 };
        let mut worst = (0, 0);
        let rows = wanted
            .iter()
            .zip(cfg.effort_limit.iter())
            .zip(self.history.iter_mut().zip(self.last_sign.iter_mut()));
        for (i, ((&x, &l), (h, s))) in rows.enumerate() {
            let sign: i8 = if x >= l {
                1
            } else if x <= -l {
                -1
            } else {
                0
            };
            let reversal = sign != 0 && *s == -sign;
            *h = ((*h << 1) | u64::from(reversal)) & mask;
            *s = sign;
            let n = h.count_ones();
            if n > worst.1 {
                worst = (i, n);
            }
        }
        worst
    }
}
