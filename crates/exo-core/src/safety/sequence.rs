//! The caller's per-reading sequence counter (or timestamp): it must advance with every reading.
//! A frozen bus frame repeats its counter even when the arm moves, which no plausibility check
//! on the values themselves can see at standstill.

use crate::safety::fault::Check;

/// The last counter and how many consecutive readings repeated it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct SequenceMonitor {
    last: Option<u64>,
    stale: u32,
}

impl SequenceMonitor {
    /// Feeds the counter of one reading: `stale_limit` consecutive readings that did not
    /// advance, or one that went backwards, is [`Check::StaleReading`] with the count of
    /// stale readings (or 0 for a counter going backwards).
    /// The counter counts modulo 2^`bits` (8 – 64): a step of less than half the modulus is an
    /// advance (a wrap from 2^bits − 1 to 0 included), of half or more a step backwards.
    pub(crate) fn feed(&mut self, sequence: u64, stale_limit: u32, bits: u32) -> Result<(), (Check, u32)> {
        let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits.max(1)) - 1 };
        let sequence = sequence & mask;
        let half = mask / 2 + 1;
        let result = match self.last {
            Some(last) if sequence.wrapping_sub(last) & mask >= half => Err((Check::StaleReading, 0)),
            Some(last) if sequence == last => {
                self.stale = self.stale.saturating_add(1);
                if self.stale >= stale_limit {
                    Err((Check::StaleReading, self.stale))
                } else {
                    Ok(())
                }
            }
            _ => {
                self.stale = 0;
                Ok(())
            }
        };
        self.last = Some(sequence);
        result
    }

    /// Whether the counter advanced at the last reading (true without a counter).
    pub(crate) fn fresh(&self) -> bool {
        self.stale == 0
    }
}

/// Without a sequence counter: how many consecutive readings repeated the whole frame exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FrameMonitor<T: nalgebra::RealField + Copy, const N: usize> {
    last: Option<crate::integrate::State<T, N>>,
    repeats: u32,
}

impl<T: nalgebra::RealField + Copy, const N: usize> FrameMonitor<T, N> {
    pub(crate) fn new() -> Self {
        Self { last: None, repeats: 0 }
    }

    /// Feeds one reading: `limit` (≥ 1) consecutive readings equal to the previous one in every
    /// position and velocity are [`Check::StaleReading`] with the count; 0 disables.
    pub(crate) fn feed(
        &mut self,
        state: &crate::integrate::State<T, N>,
        limit: u32,
    ) -> Result<(), (Check, u32)> {
        let same = self.last.is_some_and(|l| l.q == state.q && l.qd == state.qd);
        self.repeats = if same { self.repeats.saturating_add(1) } else { 0 };
        self.last = Some(*state);
        if limit > 0 && self.repeats >= limit {
            Err((Check::StaleReading, self.repeats))
        } else {
            Ok(())
        }
    }
}
