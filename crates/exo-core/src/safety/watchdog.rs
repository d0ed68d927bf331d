//! Deadline watchdog for real-time loops: the caller passes the measured cycle time; `limit`
//! overruns among the last `window` cycles, or one cycle beyond the maximum, trip it.

use nalgebra::RealField;

/// The overrun history of the last (up to 64) cycles, one bit per cycle (bit 0 = newest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Watchdog {
    history: u64,
}

/// Why the watchdog tripped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Trip {
    /// `limit` overruns within the window.
    Overruns,
    /// One cycle beyond `max_cycle_factor` × deadline (or a clock that cannot be trusted).
    LongCycle,
}

impl Watchdog {
    /// Feeds one measured cycle time (s) against `deadline` (s). Trips when `limit` of the last
    /// `window` (≤ 64) cycles overran, or when this cycle took longer than `max_cycle` (s).
    /// A non-finite or negative measurement is an overrun beyond the maximum (the clock itself
    /// cannot be trusted).
    pub(crate) fn feed<T: RealField + Copy>(
        &mut self,
        cycle_time: T,
        deadline: T,
        max_cycle: T,
        limit: u32,
        window: u32,
    ) -> Option<Trip> {
        let valid = cycle_time.is_finite() && cycle_time >= T::zero();
        let overrun = !(valid && cycle_time <= deadline);
        let mask = if window >= 64 { u64::MAX } else { (1u64 << window) - 1 };
        self.history = ((self.history << 1) | u64::from(overrun)) & mask;
        if !valid || cycle_time > max_cycle {
            Some(Trip::LongCycle)
        } else if self.history.count_ones() >= limit {
            Some(Trip::Overruns)
        } else {
            None
        }
    }

    /// Overruns among the cycles of the current window.
    pub(crate) fn overruns(&self) -> u32 {
        self.history.count_ones()
    }
}
