//! Statistics of simulation results: pure functions, deterministic (fixed summation order).
//!
//! - [`window`]: per-instance accumulators over a window (peaks, drops, separations, stall);
//! - [`quantile`]: Hyndman–Fan type-7 sample quantiles (numpy's default);
//! - [`sample`]: [`Summary`] of a sample, with the Student-t interval for the mean;
//! - [`student_t`]: Student's t quantiles;
//! - [`binomial`]: binomial tails, Clopper–Pearson intervals, order-statistic intervals for
//!   quantiles;
//! - [`rank`]: Spearman's rank correlation, its interval, and partial rank correlations;
//! - [`sobol`]: first-order and total Sobol indices of a Saltelli design, bootstrapped;
//! - [`subset`]: subset simulation of rare exceedances over a batch evaluator;
//! - [`beta`]: the regularised incomplete beta function and its inverse, on which the last two
//!   rest.

pub mod beta;
pub mod binomial;
pub mod quantile;
pub mod rank;
pub mod sample;
pub mod sobol;
pub mod student_t;
pub mod subset;
pub mod window;

pub use sample::Summary;
