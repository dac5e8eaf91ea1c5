//! One instance's fatigue accumulators, fed with every end-of-step state like
//! [`crate::stats::window::InstanceStats`] (issue: fatigue library, items 1–3).
//!
//! Rainflow counts take the states of the window, `n_from ..= n_to`. Engagement trackers take
//! every state from the first on, so that an engagement that began before the window has its
//! whole peak; an engagement counts when it ends inside the window, i.e. at a state
//! `n_from < n ≤ n_to` (it ended in `((n − 1)·dt, n·dt]`, within `(t_from, t_to]`).

use super::engagement::{EngagementTracker, MeshTeeth};
use super::flanks::{StageTeeth, ToothDamageRecord, ToothGroup, ToothLoads, ToothSpectra};
use super::levels::Levels;
use super::rainflow::{RainflowCounter, SignalCycles};
use super::sn::{ShaftSn, ToothSn};
use crate::model::design::PlanetaryDesign;
use crate::model::initial::Start;
use crate::model::mesh::MeshState;
use crate::model::observe::Observation;
use crate::model::planetary::{Phasing, MAX_PLANETS};
use crate::model::real::Real;
use crate::stats::window::Window;

/// Seconds after a synchronous start within which the start transient rules out
/// extrapolating lives.
pub const START_TRANSIENT_S: f64 = 0.5;

/// Lives were asked for from a window beginning inside the synchronous start's transient.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "the window begins at t_from = {t_from} s, inside the synchronous start's transient (the \
     first {START_TRANSIENT_S} s): its damage cannot be extrapolated to a life"
)]
pub struct InsideStartTransient {
    pub t_from: f64,
}

/// Whether lives may be extrapolated from a window beginning at `t_from` (s) after `start`.
pub fn check_extrapolation(start: Start, t_from: f64) -> Result<(), InsideStartTransient> {
    if start == Start::Synchronous && t_from < START_TRANSIENT_S {
        Err(InsideStartTransient { t_from })
    } else {
        Ok(())
    }
}

/// Life in hours of a damage `d` accumulated over `window_s` seconds: `window_s/(3600·d)`
/// (+inf when `d = 0`).
pub fn life_h(window_s: f64, damage: f64) -> f64 {
    if damage > 0.0 {
        window_s / (3600.0 * damage)
    } else {
        f64::INFINITY
    }
}

/// What fatigue counts and damages, in library terms (the scenario's `[fatigue]` section
/// builds it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FatigueConfig {
    /// Levels of every mesh force (and of tooth peaks), N.
    pub mesh: Levels,
    /// Levels of the sun-shaft torque `Ts`, N·m.
    pub sun_shaft: Levels,
    /// Levels of the drum-shaft (carrier-to-drum) torque `Tc`, N·m.
    pub drum_shaft: Levels,
    /// Tooth damage, when asked for.
    pub tooth: Option<ToothSn>,
    /// Shaft damage, when asked for.
    pub shafts: Option<ShaftsSn>,
}

/// The S–N data of the sun and drum shafts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftsSn {
    pub sun: ShaftSn,
    pub drum: ShaftSn,
}

/// A rainflow-counted signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Sun–planet mesh force of planet n (0-based here).
    SunPlanet(u32),
    /// Planet–ring mesh force of planet n (0-based here).
    PlanetRing(u32),
    SunShaft,
    DrumShaft,
}

impl Signal {
    /// `sp_force_<n>`, `pr_force_<n>` (planets 1…N), `sun_shaft_torque`, `drum_shaft_torque`; the clamp count
    /// column is `clamped_<name>`.
    pub fn name(self) -> String {
        match self {
            Signal::SunPlanet(n) => format!("sp_force_{}", n + 1),
            Signal::PlanetRing(n) => format!("pr_force_{}", n + 1),
            Signal::SunShaft => "sun_shaft_torque".to_string(),
            Signal::DrumShaft => "drum_shaft_torque".to_string(),
        }
    }

    /// `clamped_<name>`.
    pub fn clamped_name(self) -> String {
        format!("clamped_{}", self.name())
    }

    /// The signals of a stage with `planets` planets in record order: the sun–planet meshes,
    /// the planet–ring meshes, the sun shaft, the drum shaft.
    pub fn all(planets: u32) -> Vec<Signal> {
        let mut out: Vec<Signal> = (0..planets).map(Signal::SunPlanet).collect();
        out.extend((0..planets).map(Signal::PlanetRing));
        out.extend([Signal::SunShaft, Signal::DrumShaft]);
        out
    }
}

/// Shaft Miner sums of the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftDamage {
    pub sun: f64,
    pub drum: f64,
}

/// One instance's own spectra.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceSpectra {
    /// Rainflow counts: the sun–planet meshes, the planet–ring meshes, then the two shafts.
    pub signals: Vec<(Signal, SignalCycles)>,
    pub teeth: ToothSpectra,
}

/// One instance's fatigue results.
#[derive(Debug, Clone, PartialEq)]
pub struct FatigueRecord {
    /// Window length `(n_to − n_from)·dt`, s.
    pub window_s: f64,
    /// `(clamped_<signal>, count)`: samples outside the range of each rainflow signal (the
    /// sun–planet meshes, the planet–ring meshes, the two shafts), then tooth peaks above the
    /// range of each tooth group ([`ToothGroup::ALL`] order).
    pub clamped: Vec<(String, u64)>,
    /// The instance's own spectra (CPU reference); `None` where the GPU backend summed a
    /// chunk's spectra on the device.
    pub spectra: Option<InstanceSpectra>,
    pub tooth_damage: Option<ToothDamageRecord>,
    pub shaft_damage: Option<ShaftDamage>,
}

impl FatigueRecord {
    /// Life of a damage of this window, h.
    pub fn life_h(&self, damage: f64) -> f64 {
        life_h(self.window_s, damage)
    }
}

/// The fatigue accumulators of one instance.
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceFatigue {
    window: Window,
    planets: usize,
    sp: Vec<RainflowCounter>,
    pr: Vec<RainflowCounter>,
    sun_shaft: RainflowCounter,
    drum_shaft: RainflowCounter,
    sp_tracks: [EngagementTracker; MAX_PLANETS],
    pr_tracks: [EngagementTracker; MAX_PLANETS],
    teeth: ToothLoads,
    shafts: Option<ShaftsSn>,
}

impl InstanceFatigue {
    /// Accumulators for the stage `d` over `window`.
    pub fn new(config: &FatigueConfig, d: &PlanetaryDesign, window: Window) -> InstanceFatigue {
        let planets = d.n as usize;
        let counters = || (0..planets).map(|_| RainflowCounter::new(config.mesh)).collect();
        let tracks = |teeth: fn(&PlanetaryDesign, &Phasing) -> MeshTeeth| {
            std::array::from_fn(|n| EngagementTracker::new(teeth(d, &Phasing::new(d, n as u32))))
        };
        InstanceFatigue {
            window,
            planets,
            sp: counters(),
            pr: counters(),
            sun_shaft: RainflowCounter::new(config.sun_shaft),
            drum_shaft: RainflowCounter::new(config.drum_shaft),
            sp_tracks: tracks(MeshTeeth::sun_planet),
            pr_tracks: tracks(MeshTeeth::planet_ring),
            teeth: ToothLoads::new(config.mesh, StageTeeth::new(d), config.tooth),
            shafts: config.shafts,
        }
    }

    /// Takes the state at index `n` (0 = initial; every state in order), observed as `o`,
    /// with its mesh states (their pair forces feed the engagement trackers).
    pub fn record<T: Real>(&mut self, n: i64, o: &Observation, sp: &[MeshState<T>], pr: &[MeshState<T>]) {
        let w = self.window;
        if n > w.n_to {
            return;
        }
        let counts = n > w.n_from;
        let teeth = &mut self.teeth;
        for k in 0..self.planets {
            self.sp_tracks[k].update(&sp[k], &sp[k].pair_force, |e| {
                if counts {
                    teeth.sun_planet(k, &e);
                }
            });
            self.pr_tracks[k].update(&pr[k], &pr[k].pair_force, |e| {
                if counts {
                    teeth.planet_ring(k, &e);
                }
            });
        }
        if n < w.n_from {
            return;
        }
        for k in 0..self.planets {
            self.sp[k].record(o.sp[k]);
            self.pr[k].record(o.pr[k]);
        }
        self.sun_shaft.record(o.sun_torque);
        self.drum_shaft.record(o.carrier_torque);
    }

    /// Ends the window (step `dt`, s): residues as half cycles, damages.
    pub fn finish(self, dt: f64) -> FatigueRecord {
        let window_s = self.window.seconds(dt);
        let mut signals: Vec<(Signal, SignalCycles)> = Vec::with_capacity(2 * self.planets + 2);
        for (k, c) in self.sp.into_iter().enumerate() {
            signals.push((Signal::SunPlanet(k as u32), c.finish()));
        }
        for (k, c) in self.pr.into_iter().enumerate() {
            signals.push((Signal::PlanetRing(k as u32), c.finish()));
        }
        let (sun, drum) = (self.sun_shaft.finish(), self.drum_shaft.finish());
        let shaft_damage = self.shafts.map(|sn| ShaftDamage {
            sun: sn.sun.damage(&sun.hist, &sun.levels),
            drum: sn.drum.damage(&drum.hist, &drum.levels),
        });
        signals.push((Signal::SunShaft, sun));
        signals.push((Signal::DrumShaft, drum));
        let (teeth, tooth_damage) = self.teeth.finish();
        let mut clamped: Vec<(String, u64)> = signals.iter().map(|(s, c)| (s.clamped_name(), c.clamped)).collect();
        clamped.extend(ToothGroup::ALL.map(|g| (g.clamped_name(), teeth.clamped(g))));
        FatigueRecord {
            window_s,
            clamped,
            spectra: Some(InstanceSpectra { signals, teeth }),
            tooth_damage,
            shaft_damage,
        }
    }
}
