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
    pub(crate) fn feed(&mut self, sequence: u64, stale_limit: u32) -> Result<(), (Check, u32)> {
        let result = match self.last {
            Some(last) if sequence < last => Err((Check::StaleReading, 0)),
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
