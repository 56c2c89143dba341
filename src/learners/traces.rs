//! Sparse eligibility traces shared by Sarsa(lambda) and Soft Q(lambda).

use std::collections::VecDeque;

use crate::actions::NUM_ACTIONS;

/// Sparse replacing traces with clearing (Singh and Sutton 1996, as in
/// Sutton and Barto's tile-coding Sarsa(lambda)): visiting a tile with
/// action `a` sets that tile's trace for `a` to 1 and clears its traces
/// for every other action, so each tile has at most one live trace.
///
/// All traces decay by gamma * lambda per step, so a trace's value is
/// `decay^age` of the step that set it. Traces are kept as a queue of
/// (row, action, step) entries, newest last, plus a per-row record of the
/// step that last set the row: an entry whose step is not its row's latest
/// was replaced or cleared and is skipped. Entries older than the horizon
/// (value below `trace_min`) fall off the front. The per-row record is
/// 4 bytes a row (0.5 MB for 2^17 rows), small enough to stay in cache,
/// which a per-weight record (81 times larger) would not.
#[derive(Debug)]
pub(crate) struct Traces {
    entries: VecDeque<TraceEntry>,
    // Per row: 1 + the step that last set a trace in it (0 = never).
    last_set: Vec<u32>,
    // decay^k for k in 0..horizon.
    powers: Vec<f32>,
    now: u32,
}

#[derive(Debug, Clone, Copy)]
struct TraceEntry {
    row: u32,
    action: u32,
    stamp: u32,
}

impl Traces {
    pub(crate) fn new(rows: usize, decay: f32, min: f32) -> Self {
        let mut powers = vec![1.0f32];
        while let Some(&last) = powers.last() {
            let next = last * decay;
            if next < min || powers.len() >= MAX_TRACE_HORIZON {
                break;
            }
            powers.push(next);
        }
        Self { entries: VecDeque::new(), last_set: vec![0; rows], powers, now: 0 }
    }

    /// Forgets all traces (start of an episode).
    pub(crate) fn clear(&mut self) {
        self.entries.clear();
        // Stamps only need to be unique among live entries; restart the
        // clock long before it could wrap.
        if self.now > u32::MAX / 2 {
            self.last_set.iter_mut().for_each(|s| *s = 0);
            self.now = 0;
        }
    }

    /// Sets the trace of (`row`, `action`) to 1 for the current step and
    /// clears the row's other traces.
    #[inline]
    pub(crate) fn replace(&mut self, row: u32, action: u32) {
        let stamp = self.now + 1;
        let last = &mut self.last_set[row as usize];
        // Two tiles of one state may hash to the same row: set it once.
        if *last != stamp {
            *last = stamp;
            self.entries.push_back(TraceEntry { row, action, stamp });
        }
    }

    /// w += step * z for every live trace, then ages all traces one step.
    pub(crate) fn update_and_decay(&mut self, table: &mut crate::qfunction::QTable, step: f32) {
        let current = self.now + 1;
        for e in &self.entries {
            if self.last_set[e.row as usize] == e.stamp {
                let age = (current - e.stamp) as usize;
                table.add_flat(e.row * NUM_ACTIONS as u32 + e.action, step * self.powers[age]);
            }
        }
        self.now += 1;
        // Entries whose next age would leave the horizon expire.
        let oldest_live = (self.now + 1).saturating_sub(self.powers.len() as u32 - 1);
        while self.entries.front().is_some_and(|e| e.stamp < oldest_live) {
            self.entries.pop_front();
        }
    }

    /// Live (not replaced, not expired) traces.
    pub(crate) fn live(&self) -> usize {
        self.entries.iter().filter(|e| self.last_set[e.row as usize] == e.stamp).count()
    }
}

/// Longest trace life in steps, whatever the decay (a safety bound for
/// gamma * lambda close to 1).
const MAX_TRACE_HORIZON: usize = 1000;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qfunction::QTable;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// Dense replacing traces with clearing, the textbook way: one trace
    /// per weight.
    fn dense_reference(steps: &[(Vec<u32>, u32, f32)], rows: usize, decay: f32, min: f32) -> Vec<f32> {
        let n = NUM_ACTIONS;
        let mut w = vec![0.0f32; rows * n];
        let mut z = vec![0.0f32; rows * n];
        for (tiles, action, step) in steps {
            for &r in tiles {
                for a in 0..n {
                    z[r as usize * n + a] = 0.0;
                }
                z[r as usize * n + *action as usize] = 1.0;
            }
            for (wi, zi) in w.iter_mut().zip(&z) {
                *wi += step * zi;
            }
            for zi in z.iter_mut() {
                *zi *= decay;
                // Same cut as the sparse horizon: drop below `min`.
                if *zi < min * 0.999 {
                    *zi = 0.0;
                }
            }
        }
        w
    }

    #[test]
    fn sparse_traces_match_dense_replacing_traces_with_clearing() {
        let mut rng = Pcg64::seed_from_u64(9);
        let rows = 12;
        let (decay, min) = (0.81f32, 0.01f32);
        // Few rows and actions, so that revisits, clearing and same-step
        // collisions all happen often.
        let steps: Vec<(Vec<u32>, u32, f32)> = (0..300)
            .map(|_| {
                let tiles = (0..4).map(|_| rng.random_range(0..rows as u32)).collect();
                (tiles, rng.random_range(0..3), rng.random_range(-1.0..1.0))
            })
            .collect();
        let mut table = QTable::new(rows, 0.0);
        let mut traces = Traces::new(rows, decay, min);
        for (tiles, action, step) in &steps {
            for &r in tiles {
                traces.replace(r, *action);
            }
            traces.update_and_decay(&mut table, *step);
        }
        let expected = dense_reference(&steps, rows, decay, min);
        for (i, (a, b)) in table.weights().iter().zip(&expected).enumerate() {
            assert!((a - b).abs() < 1e-4, "weight {i}: sparse {a}, dense {b}");
        }
        assert!(traces.live() <= rows);
    }
}
