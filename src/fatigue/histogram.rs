//! Cycle histograms: counts of load cycles by the two levels they run between, in half cycles
//! (issue: fatigue library, item 4).
//!
//! A cycle between levels `a ≠ b` has range level `r = |a − b|` and mean level2 `m2 = a + b`
//! (the mean is `m2/2` levels; doubling keeps it an integer). `(r, m2)` and the unordered pair
//! `{a, b}` determine each other, so the cells are stored as the triangle `a < b`:
//! `L(L − 1)/2` counters, index `b(b − 1)/2 + a` (the GPU twin uses the same layout with u32
//! atomics per chunk).

/// One occupied cell of a histogram: a cycle's range level, mean level2 and half-cycle count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cell {
    /// `|a − b|`, levels.
    pub range_level: u32,
    /// `a + b`, half levels.
    pub mean_level2: u32,
    /// Half cycles (a full cycle counts 2).
    pub halves: u64,
}

/// Half-cycle counts of the cycles between every two distinct levels of `L`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CycleHistogram {
    levels: u32,
    halves: Vec<u64>,
}

/// Triangle index of the pair `lo < hi`.
#[inline]
fn index(lo: u32, hi: u32) -> usize {
    (hi as usize * (hi as usize - 1)) / 2 + lo as usize
}

impl CycleHistogram {
    /// An empty histogram for `levels` levels (allocated once, never grown).
    pub fn new(levels: u32) -> CycleHistogram {
        let l = levels as usize;
        CycleHistogram {
            levels,
            halves: vec![0; l * l.saturating_sub(1) / 2],
        }
    }

    /// A histogram of `levels` levels from its half-cycle counts in the triangle layout
    /// (`L(L − 1)/2` of them, cell `b(b − 1)/2 + a` for `a < b`): what a GPU chunk counted.
    pub fn from_halves(levels: u32, halves: Vec<u64>) -> CycleHistogram {
        let l = levels as usize;
        assert_eq!(halves.len(), l * l.saturating_sub(1) / 2, "cells of {levels} levels");
        CycleHistogram { levels, halves }
    }

    /// Number of levels `L`.
    pub fn levels(&self) -> u32 {
        self.levels
    }

    /// Adds `halves` half cycles between levels `a` and `b` (`a ≠ b`, both `< L`).
    #[inline]
    pub fn add(&mut self, a: u32, b: u32, halves: u64) {
        debug_assert!(
            a != b && a.max(b) < self.levels,
            "cycle {a}–{b} on {} levels",
            self.levels
        );
        self.halves[index(a.min(b), a.max(b))] += halves;
    }

    /// Half cycles of range level `r ≥ 1` and mean level2 `m2` (0 where no such cycle exists).
    pub fn halves(&self, range_level: u32, mean_level2: u32) -> u64 {
        let (r, m2) = (range_level, mean_level2);
        if r == 0 || m2 < r || (m2 - r) % 2 != 0 || (m2 + r) / 2 >= self.levels {
            return 0;
        }
        self.halves[index((m2 - r) / 2, (m2 + r) / 2)]
    }

    /// The occupied cells, by increasing range level, then mean level2.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (1..self.levels)
            .flat_map(move |r| (0..self.levels - r).map(move |a| (r, a)))
            .filter_map(|(r, a)| {
                let halves = self.halves[index(a, a + r)];
                (halves > 0).then_some(Cell {
                    range_level: r,
                    mean_level2: 2 * a + r,
                    halves,
                })
            })
    }

    /// Adds every count of `other` (same number of levels): pools instances, signals or
    /// dispatch chunks.
    pub fn merge(&mut self, other: &CycleHistogram) {
        assert_eq!(
            self.levels, other.levels,
            "merging histograms of different level counts"
        );
        for (s, o) in self.halves.iter_mut().zip(&other.halves) {
            *s += o;
        }
    }

    /// All half cycles counted.
    pub fn total_halves(&self) -> u64 {
        self.halves.iter().sum()
    }
}
