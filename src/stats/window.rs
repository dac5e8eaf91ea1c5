//! Per-instance statistics, accumulated step by step on end-of-step states (no time series
//! kept): peaks, minima, drops against the steady value before the window, recovery,
//! separations and stall (MODEL.md §9). Window extremes also take the values the backend
//! finds between grid points on the dense output ([`InstanceStats::offer`], MODEL.md §10);
//! means, separations, the stall and the recovery stay on the grid.

use crate::model::mesh::MeshState;
use crate::model::observe::Observation;
use crate::model::planetary::MAX_PLANETS;

/// The names of the study-row columns of these statistics that are numbers (the summary
/// describes each), in file order; thresholds may name them.
pub const NUMERIC_STATISTICS: [&str; 21] = [
    "peak_sp_force_n",
    "peak_sp_time_s",
    "peak_pr_force_n",
    "peak_pr_time_s",
    "dyn_factor_sp",
    "dyn_factor_pr",
    "min_motor_speed_rad_s",
    "min_drum_speed_rad_s",
    "motor_speed_drop_rad_s",
    "drum_speed_drop_rad_s",
    "motor_recovery_time_s",
    "peak_motor_torque_nm",
    "peak_sun_torque_nm",
    "peak_stator_current_amp_a",
    "peak_isd_a",
    "separations_sp",
    "separations_pr",
    "stall_time_s",
    "diverged_time_s",
    "peak_sp_planet",
    "peak_pr_planet",
];

/// The steps statistics look at: state indices `n_from ..= n_to` (state n is at `n·dt`), and
/// the steady reference over `n_pre .. n_from` (0.1 s before the window, or all states
/// before it if fewer; MODEL.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    pub n_pre: i64,
    pub n_from: i64,
    pub n_to: i64,
}

impl Window {
    /// The window `[n_from, n_to]` with the 0.1 s reference before it, for step `dt` (s).
    pub fn new(n_from: i64, n_to: i64, dt: f64) -> Self {
        let pre_steps = (0.1 / dt).round() as i64;
        Window {
            n_pre: (n_from - pre_steps).max(0),
            n_from,
            n_to,
        }
    }

    /// The window's length `(n_to − n_from)·dt`, s: what fatigue counts per machine-hour
    /// and lives are referred to.
    pub fn seconds(&self, dt: f64) -> f64 {
        (self.n_to - self.n_from) as f64 * dt
    }
}

/// A running maximum (or minimum) that keeps the first time reaching it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extreme {
    pub value: f64,
    /// The step at or before the extreme, and the fraction of a step past it (0 on the grid).
    pub step: i64,
    pub frac: f64,
    /// Which planet (0-based) for mesh forces, 0 otherwise.
    pub index: usize,
}

impl Extreme {
    /// The time of the extreme, s.
    pub fn seconds(&self, dt: f64) -> f64 {
        (self.step as f64 + self.frac) * dt
    }
    fn offer_max(slot: &mut Option<Extreme>, value: f64, (step, frac): (i64, f64), index: usize) {
        if slot.is_none_or(|e| value > e.value) {
            *slot = Some(Extreme {
                value,
                step,
                frac,
                index,
            });
        }
    }
    fn offer_min(slot: &mut Option<Extreme>, value: f64, (step, frac): (i64, f64)) {
        if slot.is_none_or(|e| value < e.value) {
            *slot = Some(Extreme {
                value,
                step,
                frac,
                index: 0,
            });
        }
    }
}

/// A window extreme the dense output refines (MODEL.md §10), with the planet of a mesh force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    SpForce(usize),
    PrForce(usize),
    MotorSpeed,
    DrumSpeed,
    MotorTorque,
    SunTorque,
    CurrentAmp,
    Isd,
}

impl Quantity {
    /// Whether the statistic is a minimum.
    pub fn is_min(&self) -> bool {
        matches!(self, Quantity::MotorSpeed | Quantity::DrumSpeed)
    }

    /// The quantity's value in an observation; `None` for currents a motor does not have.
    pub fn of(&self, o: &Observation) -> Option<f64> {
        match *self {
            Quantity::SpForce(k) => Some(o.sp[k]),
            Quantity::PrForce(k) => Some(o.pr[k]),
            Quantity::MotorSpeed => Some(o.motor_speed),
            Quantity::DrumSpeed => Some(o.drum_speed),
            Quantity::MotorTorque => Some(o.motor_torque),
            Quantity::SunTorque => Some(o.sun_torque),
            Quantity::CurrentAmp => o.currents.map(|c| c.amp),
            Quantity::Isd => o.currents.map(|c| c.d),
        }
    }

    /// Every quantity of an instance with `planets` planets, in a fixed order.
    pub fn all(planets: usize) -> impl Iterator<Item = Quantity> {
        (0..planets)
            .map(Quantity::SpForce)
            .chain((0..planets).map(Quantity::PrForce))
            .chain([
                Quantity::MotorSpeed,
                Quantity::DrumSpeed,
                Quantity::MotorTorque,
                Quantity::SunTorque,
                Quantity::CurrentAmp,
                Quantity::Isd,
            ])
    }
}

/// Means over the steady reference before the window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Steady {
    pub count: u64,
    pub motor_speed: f64,
    pub drum_speed: f64,
    pub motor_torque: f64,
    pub sun_torque: f64,
    /// Mean over the steps and planets.
    pub sp_force: f64,
    pub pr_force: f64,
    pub current_amp: f64,
    pub isd: f64,
}

impl Steady {
    fn add(&mut self, o: &Observation, planets: usize) {
        self.count += 1;
        self.motor_speed += o.motor_speed;
        self.drum_speed += o.drum_speed;
        self.motor_torque += o.motor_torque;
        self.sun_torque += o.sun_torque;
        self.sp_force += o.sp[..planets].iter().sum::<f64>() / planets as f64;
        self.pr_force += o.pr[..planets].iter().sum::<f64>() / planets as f64;
        if let Some(c) = o.currents {
            self.current_amp += c.amp;
            self.isd += c.d;
        }
    }

    /// The sums divided by the count; `None` when the reference is empty.
    fn means(&self) -> Option<Steady> {
        (self.count > 0).then(|| {
            let n = self.count as f64;
            Steady {
                count: self.count,
                motor_speed: self.motor_speed / n,
                drum_speed: self.drum_speed / n,
                motor_torque: self.motor_torque / n,
                sun_torque: self.sun_torque / n,
                sp_force: self.sp_force / n,
                pr_force: self.pr_force / n,
                current_amp: self.current_amp / n,
                isd: self.isd / n,
            }
        })
    }
}

/// Counts separations: a pair going from contact (`δj > 0`) to no contact while inside the
/// zone (MODEL.md §9). Pairs are followed across steps by the cycle in which they entered.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SeparationTracker {
    last: Option<MeshState<()>>,
}

impl SeparationTracker {
    /// Number of pairs of `now` that were in contact at the previous step end and are not now,
    /// though still in the zone. Remembers `now`.
    pub fn update<T: Copy>(&mut self, now: &MeshState<T>) -> u32 {
        let events = self.last.map_or(0, |prev| {
            separation_events(
                now.in_zone & !now.contact,
                prev.contact,
                now.cycle.wrapping_sub(prev.cycle),
            )
        });
        self.last = Some(MeshState {
            force: (),
            compression: (),
            pair_force: [(); crate::model::mesh::MAX_PAIRS],
            cycle: now.cycle,
            in_zone: now.in_zone,
            contact: now.contact,
        });
        events
    }
}

/// How many of the pairs `open` (bit j: pair j in the zone and out of contact now) were in
/// contact at the previous step end, when pair j now is pair `j − shift` then (`contact`, bit
/// j′), for j, j′ in 0…7: `popcount(open & (contact shifted by shift))`, as the WGSL twin
/// `separation_events` (shaders/stats/window.wgsl) counts them, in place of an eight-pair loop
/// (issue 12 item 3, `separations_match_the_pair_loop`).
#[inline]
fn separation_events(open: u8, contact: u8, shift: i64) -> u32 {
    let moved = match shift {
        0..=7 => (contact as u32) << shift,
        -7..=-1 => (contact as u32) >> -shift,
        _ => 0,
    };
    (open as u32 & moved).count_ones()
}

/// The statistics of one instance over its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstanceStats {
    pub window: Window,
    pub planets: usize,
    /// Breakdown slip `sk` of the characteristic in use.
    pub sk: f64,
    steady_sums: Steady,
    pub peak_sp: Option<Extreme>,
    pub peak_pr: Option<Extreme>,
    pub min_motor_speed: Option<Extreme>,
    pub min_drum_speed: Option<Extreme>,
    pub peak_motor_torque: Option<Extreme>,
    pub peak_sun_torque: Option<Extreme>,
    pub peak_current_amp: Option<Extreme>,
    pub peak_isd: Option<Extreme>,
    /// First step after the motor-speed minimum back within 10 % of the drop.
    recovery_step: Option<i64>,
    pub separations_sp: u64,
    pub separations_pr: u64,
    /// First step in the window whose slip exceeds `sk`.
    pub stall_step: Option<i64>,
    /// Steps that needed more exits than the backend steps to (issue 11 item 1), counted by
    /// the backend.
    pub limited_steps: u64,
    trackers_sp: [SeparationTracker; MAX_PLANETS],
    trackers_pr: [SeparationTracker; MAX_PLANETS],
}

impl InstanceStats {
    pub fn new(window: Window, planets: usize, sk: f64) -> Self {
        InstanceStats {
            window,
            planets,
            sk,
            steady_sums: Steady::default(),
            peak_sp: None,
            peak_pr: None,
            min_motor_speed: None,
            min_drum_speed: None,
            peak_motor_torque: None,
            peak_sun_torque: None,
            peak_current_amp: None,
            peak_isd: None,
            recovery_step: None,
            separations_sp: 0,
            separations_pr: 0,
            stall_step: None,
            limited_steps: 0,
            trackers_sp: [SeparationTracker::default(); MAX_PLANETS],
            trackers_pr: [SeparationTracker::default(); MAX_PLANETS],
        }
    }

    /// Takes the state at index `n` (0 = initial), observed as `o`, with its mesh states.
    pub fn record<T: Copy>(&mut self, n: i64, o: &Observation, sp: &[MeshState<T>], pr: &[MeshState<T>]) {
        let w = self.window;
        let (mut sep_sp, mut sep_pr) = (0, 0);
        for k in 0..self.planets {
            sep_sp += self.trackers_sp[k].update(&sp[k]);
            sep_pr += self.trackers_pr[k].update(&pr[k]);
        }
        if n >= w.n_pre && n < w.n_from {
            self.steady_sums.add(o, self.planets);
        }
        if n < w.n_from || n > w.n_to {
            return;
        }
        if n > 0 {
            self.separations_sp += sep_sp as u64;
            self.separations_pr += sep_pr as u64;
        }
        let before = self.min_motor_speed;
        for q in Quantity::all(self.planets) {
            if let Some(v) = q.of(o) {
                self.offer(q, v, n, 0.0);
            }
        }
        // A new minimum restarted the recovery (in `offer`); else it may recover here.
        if self.min_motor_speed == before && self.recovery_step.is_none() {
            if let (Some(reference), Some(min)) = (self.steady_sums.means(), self.min_motor_speed) {
                let ref_speed = reference.motor_speed;
                if o.motor_speed >= ref_speed - 0.1 * (ref_speed - min.value) {
                    self.recovery_step = Some(n);
                }
            }
        }
        if self.stall_step.is_none() && n > 0 && o.slip > self.sk {
            self.stall_step = Some(n);
        }
    }

    /// Offers `value` of `q` at fraction `frac` of a step past state `n`, found between grid
    /// points on the dense output (MODEL.md §10): it counts when it lies in the window.
    pub fn offer(&mut self, q: Quantity, value: f64, n: i64, frac: f64) {
        let w = self.window;
        // n + frac in [n_from, n_to], compared on the integer step first (as the shader does).
        let before = n < w.n_from - 1 || (n == w.n_from - 1 && frac < 1.0);
        let after = n > w.n_to || (n == w.n_to && frac > 0.0);
        if before || after {
            return;
        }
        let at = (n, frac);
        match q {
            Quantity::SpForce(k) => Extreme::offer_max(&mut self.peak_sp, value, at, k),
            Quantity::PrForce(k) => Extreme::offer_max(&mut self.peak_pr, value, at, k),
            Quantity::MotorSpeed => {
                let before = self.min_motor_speed;
                Extreme::offer_min(&mut self.min_motor_speed, value, at);
                if self.min_motor_speed != before {
                    self.recovery_step = None;
                }
            }
            Quantity::DrumSpeed => Extreme::offer_min(&mut self.min_drum_speed, value, at),
            Quantity::MotorTorque => Extreme::offer_max(&mut self.peak_motor_torque, value, at, 0),
            Quantity::SunTorque => Extreme::offer_max(&mut self.peak_sun_torque, value, at, 0),
            Quantity::CurrentAmp => Extreme::offer_max(&mut self.peak_current_amp, value, at, 0),
            Quantity::Isd => Extreme::offer_max(&mut self.peak_isd, value, at, 0),
        }
    }

    /// The running extreme of the statistic `q` feeds, if any yet.
    pub fn current(&self, q: Quantity) -> Option<f64> {
        let e = match q {
            Quantity::SpForce(_) => self.peak_sp,
            Quantity::PrForce(_) => self.peak_pr,
            Quantity::MotorSpeed => self.min_motor_speed,
            Quantity::DrumSpeed => self.min_drum_speed,
            Quantity::MotorTorque => self.peak_motor_torque,
            Quantity::SunTorque => self.peak_sun_torque,
            Quantity::CurrentAmp => self.peak_current_amp,
            Quantity::Isd => self.peak_isd,
        };
        e.map(|e| e.value)
    }

    /// Means over the steady reference; `None` when the window starts at step 0.
    pub fn steady(&self) -> Option<Steady> {
        self.steady_sums.means()
    }
}

/// The statistics of one completed instance as plain values: what a study row holds. The CPU
/// accumulator ([`InstanceStats::finish`]) and the GPU readback both produce it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatRecord {
    /// Means over the steady reference; `None` when the window starts at step 0.
    pub steady: Option<Steady>,
    pub peak_sp: Option<Extreme>,
    pub peak_pr: Option<Extreme>,
    pub min_motor_speed: Option<Extreme>,
    pub min_drum_speed: Option<Extreme>,
    pub peak_motor_torque: Option<Extreme>,
    pub peak_sun_torque: Option<Extreme>,
    pub peak_current_amp: Option<Extreme>,
    pub peak_isd: Option<Extreme>,
    /// Steady motor (drum) speed minus the window's minimum, rad/s.
    pub motor_speed_drop: Option<f64>,
    pub drum_speed_drop: Option<f64>,
    /// Steps from the first step at the motor-speed minimum to recovery within 10 % of the drop.
    pub motor_recovery_steps: Option<i64>,
    /// The motor speed dropped but did not recover by the window's end.
    pub recovery_censored: bool,
    pub separations_sp: u64,
    pub separations_pr: u64,
    /// First step in the window whose slip exceeds the breakdown slip.
    pub stall_step: Option<i64>,
    /// Steps that needed more exits than `MAX_EVENT_SPLITS` and took the rest of the step on
    /// the branches they held (issue 11 item 1).
    pub limited_steps: u64,
}

/// The statistics derived from the accumulated ones, by one rule for both backends
/// (MODEL.md §9): a speed drop is the steady mean before the window minus the window's
/// minimum; the motor's recovery counts the steps from the first step at its minimum to the
/// first step back within 10 % of the drop; a drop without recovery by the window's end is
/// censored. Means and minima may be absolute (CPU) or deviations from one reference (GPU):
/// the reference cancels in the difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    pub motor_speed_drop: Option<f64>,
    pub drum_speed_drop: Option<f64>,
    pub motor_recovery_steps: Option<i64>,
    pub recovery_censored: bool,
}

impl Derived {
    /// From the steady means and window minima of the motor and drum speeds (each `None`
    /// when there is none), the motor minimum's step and the recovery step.
    pub fn new(
        motor: (Option<f64>, Option<f64>),
        drum: (Option<f64>, Option<f64>),
        min_motor_step: Option<i64>,
        recovery_step: Option<i64>,
    ) -> Derived {
        let drop = |(steady, min): (Option<f64>, Option<f64>)| steady.zip(min).map(|(s, m)| s - m);
        let motor_speed_drop = drop(motor);
        let motor_recovery_steps = recovery_step.zip(min_motor_step).map(|(r, m)| r - m);
        Derived {
            motor_speed_drop,
            drum_speed_drop: drop(drum),
            motor_recovery_steps,
            recovery_censored: motor_speed_drop.is_some() && motor_recovery_steps.is_none(),
        }
    }
}

impl InstanceStats {
    /// The values of the statistics.
    pub fn finish(&self) -> StatRecord {
        let steady = self.steady();
        let min = |e: Option<Extreme>| e.map(|e| e.value);
        let d = Derived::new(
            (steady.map(|s| s.motor_speed), min(self.min_motor_speed)),
            (steady.map(|s| s.drum_speed), min(self.min_drum_speed)),
            self.min_motor_speed.map(|e| e.step),
            self.recovery_step,
        );
        StatRecord {
            steady,
            peak_sp: self.peak_sp,
            peak_pr: self.peak_pr,
            min_motor_speed: self.min_motor_speed,
            min_drum_speed: self.min_drum_speed,
            peak_motor_torque: self.peak_motor_torque,
            peak_sun_torque: self.peak_sun_torque,
            peak_current_amp: self.peak_current_amp,
            peak_isd: self.peak_isd,
            motor_speed_drop: d.motor_speed_drop,
            drum_speed_drop: d.drum_speed_drop,
            motor_recovery_steps: d.motor_recovery_steps,
            recovery_censored: d.recovery_censored,
            separations_sp: self.separations_sp,
            separations_pr: self.separations_pr,
            stall_step: self.stall_step,
            limited_steps: self.limited_steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{separation_events, Derived};

    /// The eight-pair loop `separation_events` replaced: pair j of `open` separated if pair
    /// `j − shift` was in `contact`.
    fn separations_by_pairs(open: u8, contact: u8, shift: i64) -> u32 {
        let mut events = 0;
        for j in 0..8i64 {
            let jp = j - shift;
            if open >> j & 1 == 1 && (0..8).contains(&jp) && contact >> jp & 1 == 1 {
                events += 1;
            }
        }
        events
    }

    #[test]
    fn separations_match_the_pair_loop() {
        for shift in [-9, -8, -7, -3, -1, 0, 1, 2, 5, 7, 8, 9, i64::MIN, i64::MAX] {
            for open in 0..=255u8 {
                for contact in 0..=255u8 {
                    assert_eq!(
                        separation_events(open, contact, shift),
                        separations_by_pairs(open, contact, shift),
                        "open {open:#010b}, contact {contact:#010b}, shift {shift}"
                    );
                }
            }
        }
        assert_eq!(separation_events(0b0000_0110, 0b0000_0011, 1), 2);
    }

    #[test]
    fn derived_statistics_follow_one_rule_in_either_frame() {
        // Absolute speeds (the CPU) and deviations from a reference of 150 rad/s (the GPU).
        let cpu = Derived::new((Some(155.0), Some(150.0)), (Some(3.5), Some(3.0)), Some(40), Some(90));
        let gpu = Derived::new((Some(5.0), Some(0.0)), (Some(0.5), Some(0.0)), Some(40), Some(90));
        assert_eq!(cpu, gpu);
        assert_eq!(cpu.motor_speed_drop, Some(5.0));
        assert_eq!(cpu.motor_recovery_steps, Some(50));
        assert!(!cpu.recovery_censored);
        let censored = Derived::new((Some(155.0), Some(150.0)), (None, None), Some(40), None);
        assert!(censored.recovery_censored && censored.drum_speed_drop.is_none());
        let no_reference = Derived::new((None, Some(150.0)), (None, Some(3.0)), Some(40), None);
        assert_eq!(no_reference.motor_speed_drop, None);
        assert!(!no_reference.recovery_censored, "no drop, nothing to censor");
    }
}
