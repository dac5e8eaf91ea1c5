//! Window extremes from dense output (MODEL.md §10, issue 11 item 2).
//!
//! CPU twin of `shaders/stats/crest.wgsl`.
//!
//! The end-of-step values miss a crest that falls between grid points (by `1 − cos(π·f·dt)`
//! for a mode of frequency f). Each accepted (sub-)step is a piece with a cubic Hermite
//! interpolant of the state; where three consecutive piece ends bracket an extreme of a
//! quantity (the middle one is at least as high as both neighbours, for a maximum), the
//! quantity is evaluated on the interpolated state at the vertex of the parabola through the
//! three, and [`CREST_ITERATIONS`] times more at the vertex through the best three, each value
//! offered to the statistics. A bracket whose middle value plus its rise over the lower
//! neighbour cannot reach the running extreme is skipped: a crest exceeds the middle sample by
//! less than that rise while a step samples a mode at least four times per period.

use super::step::{Dense, Piece};
use crate::model::observe::{observe, Observation};
use crate::model::params::Params;
use crate::model::real::Real;
use crate::stats::window::{InstanceStats, Quantity};

/// Parabolic refinements after the first vertex.
pub const CREST_ITERATIONS: u32 = 0;

/// A piece kept for the bracket at its end: its dense output and its end observations (the
/// bracket's first two samples).
#[derive(Clone, Copy)]
struct Kept<T> {
    o0: Observation,
    o1: Observation,
    dense: Dense<T>,
}

/// The refinement state of one instance: the previous piece.
pub struct Crests<T> {
    prev: Option<Kept<T>>,
}

impl<T: Real> Default for Crests<T> {
    fn default() -> Self {
        Crests { prev: None }
    }
}

/// A time as steps past state `base` (small, exact for the fractions used).
#[inline]
fn at(base: i64, n: i64, c: f64) -> f64 {
    (n - base) as f64 + c
}

/// The vertex of the parabola through three points with `x1 < x2 < x3`, or `None` when they
/// are collinear.
#[inline]
fn vertex((x1, f1): (f64, f64), (x2, f2): (f64, f64), (x3, f3): (f64, f64)) -> Option<f64> {
    let a = (x2 - x1) * (f2 - f3);
    let b = (x2 - x3) * (f2 - f1);
    let den = a - b;
    (den != 0.0).then(|| x2 - 0.5 * ((x2 - x1) * a - (x2 - x3) * b) / den)
}

impl<T: Real> Crests<T> {
    /// Takes the next accepted piece: offers the values at its ends that lie off the grid
    /// (the grid states are recorded by the caller) and refines every extreme bracketed at the
    /// junction with the previous piece.
    pub fn offer(&mut self, p: &Params<T>, piece: &Piece<T>, stats: &mut InstanceStats) {
        // A piece that ends more than a step before the window can be neither in a bracket
        // that reaches it nor the previous piece of one (pieces are at most a step long):
        // nothing it would offer counts (issue 12 item 3).
        if ((piece.n - (stats.window.n_from - 1)) as f64) + piece.c1 < 0.0 {
            self.prev = None;
            return;
        }
        let planets = p.planets;
        let o0 = observe(p, piece.f0, 0.0, false);
        let o1 = observe(p, piece.f1, 0.0, false);
        for q in Quantity::all(planets) {
            if piece.c0 > 0.0 {
                if let Some(v) = q.of(&o0) {
                    stats.offer(q, v, piece.n, piece.c0);
                }
            }
            if piece.c1 < 1.0 {
                if let Some(v) = q.of(&o1) {
                    stats.offer(q, v, piece.n, piece.c1);
                }
            }
        }
        if let Some(prev) = &self.prev {
            let (a, b) = (&prev.o0, &prev.o1);
            for q in Quantity::all(planets) {
                let (Some(qa), Some(qb), Some(qc)) = (q.of(a), q.of(b), q.of(&o1)) else {
                    continue;
                };
                // Maxima as they are, minima negated.
                let s = if q.is_min() { -1.0 } else { 1.0 };
                let (va, vb, vc) = (s * qa, s * qb, s * qc);
                if vb < va || vb < vc {
                    continue;
                }
                let reach = vb + (vb - va.min(vc));
                if stats.current(q).is_some_and(|m| reach < s * m) {
                    continue;
                }
                refine(p, q, s, prev, piece, (qa, qb, qc), stats);
            }
        }
        self.prev = Some(Kept {
            o0,
            o1,
            dense: piece.dense(),
        });
    }
}

/// Refines the extreme of `q` (sign `s`: 1 for maxima, −1 for minima) bracketed by the ends
/// of `prev` and `cur`, offering every value found.
fn refine<T: Real>(
    p: &Params<T>,
    q: Quantity,
    s: f64,
    prev: &Kept<T>,
    cur: &Piece<T>,
    (qa, qb, qc): (f64, f64, f64),
    stats: &mut InstanceStats,
) {
    let prev = &prev.dense;
    let base = prev.n;
    let (ta, tb, tc) = (
        at(base, prev.n, prev.c0),
        at(base, prev.n, prev.c1),
        at(base, cur.n, cur.c1),
    );
    let cur = cur.dense();
    let value_at = |t: f64| {
        let (piece, t0, t1) = if t <= tb { (prev, ta, tb) } else { (&cur, tb, tc) };
        let theta = (t - t0) / (t1 - t0);
        let value = q.of(&observe(p, &piece.eval_at(p, T::of(theta)), 0.0, false))?;
        Some((value, piece.n, piece.c0 + theta * (piece.c1 - piece.c0)))
    };
    refine_bracket([(ta, qa), (tb, qb), (tc, qc)], s, &mut |t| {
        let (value, n, c) = value_at(t)?;
        stats.offer(q, value, n, c);
        Some(value)
    });
}

/// The parabolic refinement of an extreme (sign `s`: 1 for a maximum, −1 for a minimum)
/// bracketed by three samples `(t, value)` with increasing `t`, the middle one at least as
/// extreme as both neighbours: the quantity is evaluated (`value_at`, `None` to stop) at the
/// vertex of the parabola through the three, then [`CREST_ITERATIONS`] times at the vertex
/// through the best three. Returns the most extreme value found, samples included.
pub fn refine_bracket(samples: [(f64, f64); 3], s: f64, value_at: &mut dyn FnMut(f64) -> Option<f64>) -> f64 {
    let mut pts = samples.map(|(t, v)| (t, s * v));
    let mut best = pts[1].1;
    for _ in 0..=CREST_ITERATIONS {
        let Some(v) = vertex(pts[0], pts[1], pts[2]) else {
            break;
        };
        if !(v > pts[0].0 && v < pts[2].0) || v == pts[1].0 {
            break;
        }
        let Some(value) = value_at(v) else {
            break;
        };
        let fv = s * value;
        best = best.max(fv);
        pts = if fv >= pts[1].1 {
            if v < pts[1].0 {
                [pts[0], (v, fv), pts[1]]
            } else {
                [pts[1], (v, fv), pts[2]]
            }
        } else if v < pts[1].0 {
            [(v, fv), pts[1], pts[2]]
        } else {
            [pts[0], pts[1], (v, fv)]
        };
    }
    s * best
}
