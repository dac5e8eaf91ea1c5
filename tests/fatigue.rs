//! Tests of `drumdrive::fatigue`: rainflow counting against ASTM E1049-85 and a plain
//! four-point implementation, stop/resume, the residue bound, engagement tracking, tooth and
//! shaft damage against closed forms, and the `[fatigue]` scenario section.

mod common;

use common::assert_rel;
use drumdrive::fatigue::engagement::{Engagement, EngagementTracker, MeshTeeth};
use drumdrive::fatigue::flanks::{StageTeeth, ToothGroup, ToothLoads};
use drumdrive::fatigue::histogram::{Cell, CycleHistogram};
use drumdrive::fatigue::levels::Levels;
use drumdrive::fatigue::rainflow::{Rainflow, RainflowCounter, ResidueError};
use drumdrive::fatigue::record::{check_extrapolation, life_h, FatigueConfig, InstanceFatigue, Signal};
use drumdrive::fatigue::sn::{goodman_amplitude, MinerRule, ShaftSn, SnCurve, ToothSn};
use drumdrive::fatigue::spectra::{spectrum_rows, SpectrumKind};
use drumdrive::model::initial::Start;
use drumdrive::model::mesh::{MeshState, MAX_PAIRS};
use drumdrive::model::observe::Observation;
use drumdrive::model::planetary::MAX_PLANETS;
use drumdrive::sampling::philox::Stream;
use drumdrive::scenario::fatigue::FatigueSection;
use drumdrive::scenario::Scenario;
use drumdrive::stats::window::Window;
use std::collections::BTreeMap;
use std::path::Path;

// ---------------------------------------------------------------------------------------------
// A plain rainflow count, written independently of the streaming one: turning points first
// (a point whose neighbours lie on the same side of it, after merging repeats), then the
// four-point rule on the whole list, then the residue as half cycles.

/// Cycles `(a, b, halves)` of the sequence `x`.
fn plain_rainflow(x: &[f64]) -> Vec<(f64, f64, u64)> {
    let mut merged: Vec<f64> = Vec::new();
    for &v in x {
        if merged.last() != Some(&v) {
            merged.push(v);
        }
    }
    let turning: Vec<f64> = (0..merged.len())
        .filter(|&i| i == 0 || i + 1 == merged.len() || (merged[i] - merged[i - 1]) * (merged[i + 1] - merged[i]) < 0.0)
        .map(|i| merged[i])
        .collect();
    let mut cycles = Vec::new();
    let mut stack: Vec<f64> = Vec::new();
    for p in turning {
        stack.push(p);
        while stack.len() >= 4 {
            let n = stack.len();
            let (s1, s2, s3, s4) = (stack[n - 4], stack[n - 3], stack[n - 2], stack[n - 1]);
            let inner = (s2 - s3).abs();
            if inner <= (s1 - s2).abs() && inner <= (s3 - s4).abs() {
                cycles.push((s2, s3, 2));
                stack.drain(n - 3..n - 1);
            } else {
                break;
            }
        }
    }
    for w in stack.windows(2) {
        cycles.push((w[0], w[1], 1));
    }
    cycles
}

/// The plain count of a level sequence as a histogram.
fn plain_histogram(levels: &[u32], l: u32) -> CycleHistogram {
    let x: Vec<f64> = levels.iter().map(|&q| f64::from(q)).collect();
    let mut h = CycleHistogram::new(l);
    for (a, b, halves) in plain_rainflow(&x) {
        h.add(a as u32, b as u32, halves);
    }
    h
}

/// The streaming count of a level sequence, checking the residue bound after every sample.
fn streaming_histogram(levels: &[u32], l: u32) -> CycleHistogram {
    let mut h = CycleHistogram::new(l);
    let mut rf = Rainflow::new();
    for &q in levels {
        rf.push(q, &mut h);
        assert!(
            rf.residue().len() < 2 * l as usize,
            "residue {} > 2L − 1 (L = {l})",
            rf.residue().len()
        );
    }
    rf.finish(&mut h);
    h
}

/// Signal `i` of `n` levels out of `l`: white noise, a reflected random walk or a noisy sine,
/// by `i mod 3`.
fn random_levels(stream: &Stream, i: u64, n: u32, l: u32) -> Vec<u32> {
    let lf = f64::from(l);
    let u = |k: u32| stream.uniform(i, k);
    match i % 3 {
        0 => (0..n).map(|k| (u(k) * lf) as u32).collect(),
        1 => {
            let mut q = (u(n) * lf) as i64;
            (0..n)
                .map(|k| {
                    q += (u(k) * 7.0) as i64 - 3;
                    q = q.clamp(0, i64::from(l) - 1);
                    q as u32
                })
                .collect()
        }
        _ => (0..n)
            .map(|k| {
                let s = (f64::from(k) * 0.05).sin() * 0.4 + 0.5 + (u(k) - 0.5) * 0.2;
                ((s * lf) as u32).min(l - 1)
            })
            .collect(),
    }
}

// ---------------------------------------------------------------------------------------------
// Rainflow

#[test]
fn astm_e1049_example_counts() {
    // ASTM E1049-85 §5.4.4, Fig. 6: peaks and valleys -2 1 -3 5 -1 3 -4 4 -2 give ranges
    // 3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5 cycles. With lo = -4.5 and w = 1, x sits at
    // level x + 4 (2 5 1 9 3 7 0 8 2), so a cycle's range level is its range.
    let levels = Levels::new(-4.5, 5.5, 10).unwrap();
    assert_eq!(levels.f32_constants(), (-4.5, 1.0));
    let mut counter = RainflowCounter::new(levels);
    for x in [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0] {
        counter.record(x);
    }
    let c = counter.finish();
    assert_eq!(c.clamped, 0);
    let mut by_range = BTreeMap::new();
    for cell in c.hist.cells() {
        *by_range.entry(cell.range_level).or_insert(0.0) += cell.halves as f64 / 2.0;
    }
    assert_eq!(
        by_range,
        BTreeMap::from([(3, 0.5), (4, 1.5), (6, 0.5), (8, 1.0), (9, 0.5)])
    );
    // With means: -2→1 (levels 2, 5), 1→-3 (5, 1), -1→3 full (3, 7), -3→5 (1, 9), 5→-4 (9, 0),
    // -4→4 (0, 8), 4→-2 (8, 2).
    let cell = |range_level, mean_level2, halves| Cell {
        range_level,
        mean_level2,
        halves,
    };
    let want = vec![
        cell(3, 7, 1),
        cell(4, 6, 1),
        cell(4, 10, 2),
        cell(6, 10, 1),
        cell(8, 8, 1),
        cell(8, 10, 1),
        cell(9, 9, 1),
    ];
    assert_eq!(c.hist.cells().collect::<Vec<_>>(), want);
    assert_eq!(c.hist.halves(4, 10), 2);
    assert_eq!(c.hist.total_halves(), 8);

    // The full cycle -1→3 in SI: range 4 ± 0.5, mean 1 ± 0.25; one per hour over an hour.
    let rows = spectrum_rows("x", SpectrumKind::Rainflow, &levels, c.hist.cells(), 3600.0);
    let r = rows.iter().find(|r| r.range_level == 4 && r.mean_level2 == 10).unwrap();
    assert_eq!((r.range_lo, r.range_hi, r.mean_lo, r.mean_hi), (3.5, 4.5, 0.75, 1.25));
    assert_eq!((r.cycles, r.cycles_per_hour, r.kind.name()), (1.0, 1.0, "rainflow"));
    assert_eq!(rows.iter().map(|r| r.cycles).sum::<f64>(), 4.0);
}

#[test]
fn samples_outside_the_range_are_clamped_and_counted() {
    let levels = Levels::new(0.0, 10.0, 10).unwrap();
    let mut counter = RainflowCounter::new(levels);
    for x in [5.0, -3.0, 5.0, 12.0, 9.5, 10.0, 0.0] {
        counter.record(x);
    }
    // -3 → level 0, 12 and 10 → level 9 (10 is hi: floor gives L, clamped).
    assert_eq!(counter.state().residue(), &[5, 0, 9, 0]);
    assert_eq!(counter.finish().clamped, 3);
}

#[test]
fn streaming_equals_plain_four_point_on_random_signals() {
    let stream = Stream::new(20_260_101, "fatigue.test.random_levels");
    for i in 0..1000u64 {
        let l = [2, 3, 10, 64, 256][(i / 3 % 5) as usize];
        let q = random_levels(&stream, i, 10_000, l);
        let (s, p) = (streaming_histogram(&q, l), plain_histogram(&q, l));
        assert_eq!(s, p, "signal {i} (L = {l})");
        assert!(s.total_halves() > 0);
    }
}

/// Σ cycles·range^m of cycles `(a, b, halves)`.
fn range_moment(cycles: impl Iterator<Item = (f64, f64)>, m: f64) -> f64 {
    cycles.map(|(range, c)| c * range.powf(m)).sum()
}

#[test]
fn quantised_damage_sums_agree_with_an_unquantised_count() {
    // L = 64 over [-1, 1]: w = 1/32. White noise, a 3-point moving average of it, and a sine
    // with noise; each has a mean rainflow range of at least 10 w.
    let stream = Stream::new(7, "fatigue.test.unquantised");
    let levels = Levels::new(-1.0, 1.0, 64).unwrap();
    let w = levels.width();
    for i in 0..30u64 {
        let u = |k: u32| stream.uniform(i, k) * 1.9 - 0.95;
        let x: Vec<f64> = match i % 3 {
            0 => (0..10_000).map(u).collect(),
            1 => (0..10_000).map(|k| (u(k) + u(k + 1) + u(k + 2)) / 3.0).collect(),
            _ => (0..10_000)
                .map(|k| 0.8 * (f64::from(k) * 0.3).sin() + 0.1 * u(k))
                .collect(),
        };
        let exact = plain_rainflow(&x);
        let halves: u64 = exact.iter().map(|c| c.2).sum();
        let mean_range = exact.iter().map(|c| c.2 as f64 * (c.0 - c.1).abs()).sum::<f64>() / halves as f64;
        assert!(mean_range >= 10.0 * w, "signal {i}: mean range {mean_range} < 10 w");

        let mut counter = RainflowCounter::new(levels);
        x.iter().for_each(|&v| counter.record(v));
        let c = counter.finish();
        assert_eq!(c.clamped, 0);
        for m in [3.0, 8.738] {
            let want = range_moment(exact.iter().map(|c| ((c.0 - c.1).abs(), c.2 as f64 / 2.0)), m);
            let got = range_moment(
                c.hist
                    .cells()
                    .map(|c| (levels.range_of(c.range_level), c.halves as f64 / 2.0)),
                m,
            );
            assert_rel(got, want, 0.05, &format!("signal {i}, Σ n·Δ^{m}"));
        }
    }
}

#[test]
fn stopping_and_resuming_anywhere_changes_nothing() {
    let stream = Stream::new(99, "fatigue.test.split");
    let cuts = Stream::new(99, "fatigue.test.split.cuts");
    for i in 0..60u64 {
        let l = [3, 16, 64][(i % 3) as usize];
        let q = random_levels(&stream, i, 10_000, l);
        let whole = streaming_histogram(&q, l);

        // Dispatches of 1 to 1500 samples; between them only the residue survives, and
        // each dispatch counts into its own histogram (as GPU chunks do).
        let mut total = CycleHistogram::new(l);
        let mut stored: Vec<u8> = Vec::new();
        let (mut at, mut k) = (0, 0);
        while at < q.len() {
            let len = 1 + (cuts.uniform(i, k) * 1500.0) as usize;
            k += 1;
            let mut rf = Rainflow::from_residue(&stored).expect("a residue the count left");
            let mut chunk = CycleHistogram::new(l);
            for &v in &q[at..(at + len).min(q.len())] {
                rf.push(v, &mut chunk);
            }
            total.merge(&chunk);
            stored = rf.residue().to_vec();
            at += len;
        }
        Rainflow::from_residue(&stored).unwrap().finish(&mut total);
        assert_eq!(total, whole, "signal {i} split in {k} dispatches");
    }
}

#[test]
fn a_stored_residue_is_checked() {
    assert_eq!(
        Rainflow::from_residue(&[1, 4, 4]),
        Err(ResidueError::NotTurning { at: 2 })
    );
    assert_eq!(
        Rainflow::from_residue(&[1, 4, 6]),
        Err(ResidueError::NotTurning { at: 1 })
    );
    assert_eq!(
        Rainflow::from_residue(&[0, 9, 3, 5, 1]),
        Err(ResidueError::Closable { at: 1 })
    );
    assert!(Rainflow::from_residue(&[0, 9, 1, 8, 2]).is_ok());
}

/// Levels whose residue ranges are 1, 2, …, L − 1, L − 1, L − 2, …, 1: the 2L − 1 points of
/// the largest residue.
fn spiral(l: u32) -> Vec<u32> {
    let ranges: Vec<i64> = (1..l as i64).chain((1..l as i64).rev()).collect();
    let mut p = vec![0i64];
    for (i, r) in ranges.iter().enumerate() {
        let sign = if i % 2 == 0 { 1 } else { -1 };
        p.push(p[i] + sign * r);
    }
    let min = *p.iter().min().unwrap();
    let q: Vec<u32> = p.iter().map(|v| (v - min) as u32).collect();
    assert!(q.iter().all(|&v| v < l));
    q
}

#[test]
fn the_residue_never_exceeds_2l_minus_1_points() {
    let stream = Stream::new(5, "fatigue.test.adversarial");
    for l in [2, 3, 4, 10, 11, 64, 255, 256] {
        let mut seq = spiral(l);
        assert_eq!(seq.len(), 2 * l as usize - 1);
        let mut rf = Rainflow::new();
        let mut h = CycleHistogram::new(l);
        let mut deepest = 0;
        // The spiral, then: its own reversal repeated, then random levels, then the spiral
        // again from where the count stands.
        seq.extend(seq.clone().iter().rev());
        seq.extend((0..5000).map(|k| (stream.uniform(u64::from(l), k) * f64::from(l)) as u32));
        seq.extend(spiral(l));
        for (k, &q) in seq.iter().enumerate() {
            rf.push(q, &mut h);
            let n = rf.residue().len();
            assert!(n < 2 * l as usize, "L = {l}: {n} points after sample {k}");
            deepest = deepest.max(n);
        }
        assert_eq!(deepest, 2 * l as usize - 1, "L = {l}: the spiral reaches the bound");
        rf.finish(&mut h);
        assert_eq!(h, plain_histogram(&seq, l), "L = {l}");
    }
}

// ---------------------------------------------------------------------------------------------
// S–N curves and Miner damage

fn curve(miner: MinerRule) -> SnCurve {
    SnCurve {
        k: 5.0,
        n_knee: 2e6,
        limit: 1e8,
        miner,
    }
}

/// Closed form `n/N` of `n` cycles at stress `s` on [`curve`].
fn closed_form(miner: MinerRule, n: f64, s: f64) -> f64 {
    let c = curve(miner);
    let above = s >= c.limit;
    match (miner, above) {
        (_, true) | (MinerRule::Elementary, false) => n * (s / c.limit).powf(c.k) / c.n_knee,
        (MinerRule::Original, false) => 0.0,
        (MinerRule::Haibach, false) => n * (s / c.limit).powf(2.0 * c.k - 1.0) / c.n_knee,
    }
}

const RULES: [MinerRule; 3] = [MinerRule::Original, MinerRule::Elementary, MinerRule::Haibach];

#[test]
fn shaft_damage_of_a_constant_amplitude_signal_is_its_closed_form() {
    // A triangle wave between -75 and 75 N·m sampled every 5 N·m, 400 periods: on levels of
    // width 2 over [-100, 100] its extremes are the midpoints of levels 12 and 87, so its
    // cycles are 400 of range 150 N·m about mean 0 (no Goodman correction).
    let levels = Levels::new(-100.0, 100.0, 100).unwrap();
    let mut counter = RainflowCounter::new(levels);
    counter.record(-75.0);
    for _ in 0..400 {
        (1..=30).for_each(|k| counter.record(-75.0 + 5.0 * f64::from(k)));
        (1..=30).for_each(|k| counter.record(75.0 - 5.0 * f64::from(k)));
    }
    let c = counter.finish();
    assert_eq!(
        c.hist.cells().collect::<Vec<_>>(),
        vec![Cell {
            range_level: 75,
            mean_level2: 99,
            halves: 800
        }]
    );
    for miner in RULES {
        for factor in [1.3, 0.7] {
            // Amplitude 75 N·m · shear = factor · limit.
            let shear = factor * 1e8 / 75.0;
            let sn = ShaftSn {
                shear,
                curve: curve(miner),
                ultimate: 1e12,
            };
            let want = closed_form(miner, 400.0, factor * 1e8);
            let got = sn.damage(&c.hist, &levels);
            if want == 0.0 {
                assert_eq!(got, 0.0, "{miner:?} below the knee");
            } else {
                assert_rel(got, want, 1e-6, &format!("{miner:?}, amplitude {factor}·limit"));
            }
        }
    }
}

#[test]
fn tooth_damage_of_constant_engagements_is_its_closed_form() {
    // 40 engagements of 1e5 N on each of the 4 sun teeth (and the 3 planet teeth).
    let teeth = StageTeeth {
        zs: 4,
        zp: 3,
        zr: 10,
        planets: 1,
    };
    let levels = Levels::new(0.0, 2e5, 64).unwrap();
    let f = 1e5;
    for miner in RULES {
        for factor in [1.2, 0.8] {
            let sn = ToothSn {
                c_f: factor * 1e8 / f,
                c_h: factor * 1e8 / f.sqrt(),
                bending: curve(miner),
                contact: SnCurve { k: 9.0, ..curve(miner) },
            };
            let mut loads = ToothLoads::new(levels, teeth, Some(sn));
            for e in 0..160u32 {
                let e = Engagement {
                    tooth1: e % 4,
                    tooth2: e % 3,
                    peak: f,
                };
                loads.sun_planet(0, &e);
            }
            let (spectra, damage) = loads.finish();
            let d = damage.unwrap();
            let want = closed_form(miner, 40.0, factor * 1e8);
            let contact_want = {
                let c = SnCurve { k: 9.0, ..curve(miner) };
                let s = factor * 1e8;
                match (miner, s >= c.limit) {
                    (MinerRule::Original, false) => 0.0,
                    (MinerRule::Haibach, false) => 40.0 * (s / c.limit).powf(17.0) / c.n_knee,
                    _ => 40.0 * (s / c.limit).powf(9.0) / c.n_knee,
                }
            };
            for (got, want, what) in [
                (d.bending_sun.damage, want, "bending"),
                (d.contact_sun.damage, contact_want, "contact"),
            ] {
                if want == 0.0 {
                    assert_eq!(got, 0.0, "{miner:?} {what} below the knee");
                } else {
                    assert_rel(got, want, 1e-12, &format!("{miner:?} {what}, {factor}·limit"));
                }
            }
            assert_eq!((d.bending_sun.tooth, d.bending_sun.planet), (0, None));
            // Sun-flank planet engagements without ring-flank partners are half cycles; planet
            // tooth 0 has 54 of the 160.
            let planet = 0.5 * closed_form(miner, 54.0, factor * 1e8);
            if planet == 0.0 {
                assert_eq!(d.bending_planet.damage, 0.0);
            } else {
                assert_rel(
                    d.bending_planet.damage,
                    planet,
                    1e-12,
                    &format!("{miner:?} planet bending"),
                );
                assert_eq!((d.bending_planet.tooth, d.bending_planet.planet), (0, Some(1)));
            }
            let pooled = spectra.pooled(ToothGroup::Sun);
            assert_eq!(pooled.len(), 1);
            assert_eq!(pooled[0].halves, 320);
        }
    }
}

#[test]
fn iso6336_defaults_from_their_life_factors() {
    use drumdrive::fatigue::sn::{ISO6336_BENDING, ISO6336_CONTACT};
    // Y_NT = 2.5 at 1e3 cycles, Z_NT = 1.6 at 1e5 cycles (case-hardened steel); the slopes are
    // rounded to four digits.
    let (bending, contact) = (ISO6336_BENDING, ISO6336_CONTACT);
    assert_rel(bending.cycles_to_failure(2.5 * bending.limit), 1e3, 2e-3, "Y_NT");
    assert_rel(contact.cycles_to_failure(1.6 * contact.limit), 1e5, 2e-3, "Z_NT");
    assert_eq!(ISO6336_BENDING.damage(0.99e9), 0.0);
}

#[test]
fn goodman_correction_by_hand() {
    // τa = 1e7 Pa about τm = 5e7 Pa, τu = 2e8 Pa: τa/(1 − 5e7/2e8) = 1e7/0.75 = 1.33333e7 Pa.
    assert_rel(
        goodman_amplitude(1e7, 5e7, 2e8),
        13_333_333.333_333_334,
        1e-15,
        "Goodman",
    );
    assert_eq!(goodman_amplitude(1e7, -5e7, 2e8), goodman_amplitude(1e7, 5e7, 2e8));
    assert_eq!(goodman_amplitude(1e7, 2e8, 2e8), f64::INFINITY);
    // Shear 1e4 Pa/(N·m): a 2000 N·m range about 5000 N·m is that cycle; with k = 5,
    // N_knee = 1e6, limit 1e7 Pa, N = 1e6·0.75⁵ = 237 304.6875 cycles.
    let sn = ShaftSn {
        shear: 1e4,
        curve: SnCurve {
            k: 5.0,
            n_knee: 1e6,
            limit: 1e7,
            miner: MinerRule::Original,
        },
        ultimate: 2e8,
    };
    assert_rel(
        sn.cycle_damage(2000.0, 5000.0),
        1.0 / 237_304.687_5,
        1e-12,
        "cycle damage",
    );
    // Through a rainflow count: 10 cycles between 4050 and 6050 N·m (midpoints of levels 40
    // and 60 of width 100 over [0, 1e4]): mean 5050 N·m, τeq = 1e7/(1 − 0.2525) Pa,
    // N = 1e6·0.7475⁵ = 233 375.888 818 cycles.
    let levels = Levels::new(0.0, 1e4, 100).unwrap();
    let mut counter = RainflowCounter::new(levels);
    for _ in 0..10 {
        counter.record(4050.0);
        counter.record(6050.0);
    }
    counter.record(4050.0);
    let c = counter.finish();
    assert_rel(
        sn.damage(&c.hist, &levels),
        10.0 / 233_375.888_818_261_8,
        1e-12,
        "rainflow damage",
    );
    assert_eq!(sn.cycle_damage(100.0, 2.5e4), f64::INFINITY, "mean beyond the ultimate");
}

#[test]
fn lives_and_the_start_transient() {
    assert_eq!(life_h(7200.0, 0.5), 4.0);
    assert_eq!(life_h(7200.0, 0.0), f64::INFINITY);
    assert!(check_extrapolation(Start::Synchronous, 0.4).is_err());
    assert!(check_extrapolation(Start::Synchronous, 0.5).is_ok());
    assert!(check_extrapolation(Start::Loaded, 0.0).is_ok());
}

// ---------------------------------------------------------------------------------------------
// Engagements

fn mesh_state(cycle: i64, in_zone: u8, contact: u8) -> MeshState<f64> {
    MeshState {
        force: 0.0,
        compression: 0.0,
        pair_force: [0.0; drumdrive::model::mesh::MAX_PAIRS],
        cycle,
        in_zone,
        contact,
    }
}

#[test]
fn engagements_give_their_teeth_and_peaks() {
    // A mesh of contact ratio 1.6 (two pairs) at u = 0.3 + 0.07·n, pair j at
    // ξ = (frac(u) + j)/1.6; pair force (100 + 37·(m mod 11))·sin(πξ) for the pair that entered
    // at cycle m. Expected: for each m, the largest sampled force, ending at the first step at
    // which m is no longer in the zone.
    let teeth = MeshTeeth {
        z1: 97,
        offset1: 5,
        z2: 89,
        offset2: -13,
    };
    let eps = 1.6;
    let force = |m: i64, xi: f64| (100.0 + 37.0 * m.rem_euclid(11) as f64) * (std::f64::consts::PI * xi).sin();
    let mut tracker = EngagementTracker::new(teeth);
    let mut got = Vec::new();
    let mut peaks: BTreeMap<i64, f64> = BTreeMap::new();
    let mut want = Vec::new();
    for n in 0..400 {
        let u = 0.3 + 0.07 * f64::from(n);
        let (cycle, frac) = (u.floor() as i64, u - u.floor());
        let (mut in_zone, mut pair_force) = (0u8, [0.0; MAX_PAIRS]);
        let mut present = Vec::new();
        for (j, f) in pair_force.iter_mut().enumerate().take(2) {
            let xi = (frac + j as f64) / eps;
            if xi < 1.0 {
                in_zone |= 1 << j;
                *f = force(cycle - j as i64, xi);
                present.push(cycle - j as i64);
                let p = peaks.entry(cycle - j as i64).or_insert(0.0);
                *p = p.max(*f);
            }
        }
        let ended: Vec<i64> = peaks.keys().copied().filter(|m| !present.contains(m)).collect();
        for m in ended {
            let (t1, t2) = (((m + 5).rem_euclid(97)) as u32, ((m - 13).rem_euclid(89)) as u32);
            want.push((t1, t2, peaks.remove(&m).unwrap()));
        }
        tracker.update(&mesh_state(cycle, in_zone, in_zone), &pair_force, |e| {
            got.push((e.tooth1, e.tooth2, e.peak))
        });
    }
    got.sort_by_key(|e| e.0);
    want.sort_by_key(|e| e.0);
    assert_eq!(want.len(), 28);
    assert_eq!(got, want);
    assert_eq!(teeth.teeth(-20), (82, 56));
}

#[test]
fn a_separation_and_re_contact_is_one_engagement() {
    let teeth = MeshTeeth {
        z1: 7,
        offset1: 0,
        z2: 9,
        offset2: 2,
    };
    let mut tracker = EngagementTracker::new(teeth);
    let mut got = Vec::new();
    // Cycle 3: the pair loads to 50 N, separates (force 0, contact bit clear), re-contacts
    // to 80 N; at cycle 4 it has left the zone (and a new pair has entered).
    let steps = [
        (3, 10.0),
        (3, 50.0),
        (3, 0.0),
        (3, 0.0),
        (3, 80.0),
        (3, 30.0),
        (4, 20.0),
    ];
    for (cycle, f) in steps {
        let contact = if f > 0.0 { 1 } else { 0 };
        tracker.update(&mesh_state(cycle, 1, contact), &[f, 0.0, 0.0, 0.0], |e| got.push(e));
    }
    assert_eq!(
        got,
        vec![Engagement {
            tooth1: 3,
            tooth2: 5,
            peak: 80.0
        }]
    );
}

/// The planetary design of the shipped paper scenario (zs 16, zp 26, zr 68, N = 4).
fn paper_planetary() -> drumdrive::model::design::PlanetaryDesign {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-dynamic.toml");
    Scenario::from_path(&path).unwrap().design().planetary
}

fn observation(sun_torque: f64, carrier_torque: f64) -> Observation {
    Observation {
        t: 0.0,
        motor_speed: 0.0,
        drum_speed: 0.0,
        motor_torque: 0.0,
        drum_load: 0.0,
        sun_torque,
        carrier_torque,
        sp: [1000.0; MAX_PLANETS],
        pr: [1000.0; MAX_PLANETS],
        currents: None,
        slip: 0.0,
    }
}

#[test]
fn only_engagements_ending_inside_the_window_count() {
    let d = paper_planetary();
    let planets = d.n as usize;
    let config = FatigueConfig {
        mesh: Levels::new(0.0, 1e5, 100).unwrap(),
        sun_shaft: Levels::new(0.0, 1e4, 64).unwrap(),
        drum_shaft: Levels::new(0.0, 1e4, 64).unwrap(),
        tooth: None,
        shafts: None,
    };
    let window = Window {
        n_pre: 0,
        n_from: 22,
        n_to: 60,
    };
    let mut fatigue = InstanceFatigue::new(&config, &d, window);
    // One pair in each zone, a new one every 5 steps. Sun meshes: engagements end at n = 5,
    // 10, …; those ending at 25, …, 60 (= n_to) count, 8 per mesh; the one ending at 25 began
    // at n = 20, before the window, with its peak 50 kN there. Ring meshes: they end at n = 2,
    // 7, …, 22 (= n_from, not counted: the 50 kN one), 27, …, 57: 7 per mesh. Torques outside
    // the range come only before the window (sun) and at its first state (drum).
    for n in 0..=80i64 {
        let f = if n == 20 { 50_000.0 } else { 1000.0 + n as f64 };
        let with_pair = |mut m: MeshState<f64>| {
            m.pair_force[0] = f;
            m
        };
        let sp = [with_pair(mesh_state(n / 5, 1, 1)); MAX_PLANETS];
        let pr = [with_pair(mesh_state((n + 3) / 5, 1, 1)); MAX_PLANETS];
        let sun = if n < 22 { 1e9 } else { 5000.0 };
        let drum = if n == 22 {
            -1.0
        } else {
            5000.0 + (n % 2) as f64 * 1000.0
        };
        let o = observation(sun, drum);
        fatigue.record(n, &o, &sp[..planets], &pr[..planets]);
    }
    let r = fatigue.finish(1e-3);
    let teeth = &r.spectra.as_ref().unwrap().teeth;
    assert_rel(r.window_s, 0.038, 1e-12, "window length");
    for (g, ends, top) in [
        (ToothGroup::Sun, 8, 50),
        (ToothGroup::PlanetSunFlank, 8, 50),
        (ToothGroup::PlanetRingFlank, 7, 1),
        (ToothGroup::Ring, 7, 1),
    ] {
        let cells = teeth.pooled(g);
        let total: u64 = cells.iter().map(|c| c.halves / 2).sum();
        assert_eq!(total, ends * planets as u64, "{g:?}");
        // 50 kN is level 50, 1.0xx kN level 1, zero force level 0.
        assert_eq!(cells.last().unwrap().range_level, top, "{g:?}");
    }
    let top = *teeth.pooled(ToothGroup::Sun).last().unwrap();
    assert_eq!((top.mean_level2, top.halves), (50, 2 * planets as u64));
    assert_eq!(teeth.clamped(ToothGroup::Sun), 0);
    // As a spectrum row: the cycle from the midpoint of level 0 (500 N) to that of level 50
    // (50.5 kN), range 50 ± 0.5 kN about 25.5 ± 0.25 kN, 4 in 0.038 s.
    let rows = spectrum_rows(
        &ToothGroup::Sun.signal(),
        SpectrumKind::Engagement,
        &config.mesh,
        [top],
        r.window_s,
    );
    let row = &rows[0];
    assert_eq!((row.signal.as_str(), row.kind.name()), ("tooth_sun", "engagement"));
    assert_eq!(
        (row.range_lo, row.range_hi, row.mean_lo, row.mean_hi),
        (49_500.0, 50_500.0, 25_250.0, 25_750.0)
    );
    assert_eq!(row.cycles, planets as f64);
    assert_rel(
        row.cycles_per_hour,
        planets as f64 * 3600.0 / 0.038,
        1e-12,
        "cycles per hour",
    );
    assert_eq!(r.life_h(0.0), f64::INFINITY);
    let per_tooth: Vec<_> = teeth.per_tooth(ToothGroup::PlanetRingFlank).collect();
    assert_eq!(per_tooth.len(), 7 * planets);
    assert_eq!(per_tooth[0].0.signal(), "tooth_planet_1_ringflank_18");
    let clamped: BTreeMap<String, u64> = r.clamped.iter().cloned().collect();
    assert_eq!(clamped["clamped_sun_shaft_torque"], 0);
    assert_eq!(clamped["clamped_drum_shaft_torque"], 1);
    assert_eq!(clamped["clamped_sp_force_4"], 0);
    assert_eq!(clamped["clamped_tooth_sun"], 0);
    assert_eq!(r.clamped.len(), 2 * planets + 2 + 4);
    let signals = &r.spectra.as_ref().unwrap().signals;
    assert_eq!(signals.len(), 2 * planets + 2);
    assert_eq!(signals[planets].0, Signal::PlanetRing(0));
    assert!(r.tooth_damage.is_none() && r.shaft_damage.is_none());
}

#[test]
fn planet_teeth_bend_both_ways() {
    let teeth = StageTeeth {
        zs: 5,
        zp: 7,
        zr: 19,
        planets: 2,
    };
    let sn = ToothSn {
        c_f: 2e3,
        c_h: 1e6,
        bending: curve(MinerRule::Elementary),
        contact: curve(MinerRule::Elementary),
    };
    let mut loads = ToothLoads::new(Levels::new(0.0, 2e5, 64).unwrap(), teeth, Some(sn));
    let (fr0, fs1, fr1, fs2) = (3.0e4, 5.0e4, 4.0e4, 6.0e4);
    let at = |tooth, peak| Engagement {
        tooth1: tooth,
        tooth2: tooth,
        peak,
    };
    // Planet 2 (index 1), tooth 3: ring flank first (its sun partner before the window), then
    // a sun/ring pair, then a sun-flank engagement whose ring partner comes after the window.
    loads.planet_ring(1, &at(3, fr0));
    loads.sun_planet(1, &at(3, fs1));
    loads.planet_ring(1, &at(3, fr1));
    loads.sun_planet(1, &at(3, fs2));
    // Planet 1 (index 0), tooth 3: one smaller pair.
    loads.sun_planet(0, &at(3, 1e4));
    loads.planet_ring(0, &at(3, 1e4));
    let d = loads.finish().1.unwrap();
    let bend = |f: f64| sn.bending.damage(2e3 * f);
    let contact = |f: f64| sn.contact.damage(1e6 * f.sqrt());
    let want = 0.5 * bend(fr0) + bend(fs1 + fr1) + 0.5 * bend(fs2);
    assert_rel(d.bending_planet.damage, want, 1e-12, "reversed bending");
    assert_eq!((d.bending_planet.tooth, d.bending_planet.planet), (3, Some(2)));
    assert_rel(
        d.contact_planet_sunflank.damage,
        contact(fs1) + contact(fs2),
        1e-12,
        "sun flank",
    );
    assert_rel(
        d.contact_planet_ringflank.damage,
        contact(fr0) + contact(fr1),
        1e-12,
        "ring flank",
    );
    assert_rel(
        d.bending_sun.damage,
        bend(fs1) + bend(fs2) + bend(1e4),
        1e-12,
        "sun tooth 3",
    );
    assert_rel(
        d.bending_ring.damage,
        bend(fr0) + bend(fr1) + bend(1e4),
        1e-12,
        "ring tooth 3",
    );
    assert_eq!(d.columns()[1].0, "bending_planet");
}

// ---------------------------------------------------------------------------------------------
// The [fatigue] section

const SECTION: &str = r#"
[range]
mesh_n = [0.0, 2.0e5]
sun_shaft_nm = [-2.0e3, 8.0e3]
drum_shaft_nm = [-5.0e4, 2.5e5]
"#;

fn section(extra: &str) -> FatigueSection {
    toml::from_str(&format!("{SECTION}{extra}")).unwrap()
}

#[test]
fn fatigue_section_defaults_and_config() {
    let s = section("[tooth]\nc_f = 4.0e3\nc_h = 3.0e6\n");
    assert_eq!(s.levels, 64);
    let t = s.tooth.as_ref().unwrap();
    assert_eq!(t.miner, MinerRule::Original);
    assert_eq!(
        (t.bending_k, t.bending_n_knee, t.bending_sigma_lim),
        (8.738, 3e6, 1.0e9)
    );
    assert_eq!(
        (t.contact_k, t.contact_n_knee, t.contact_sigma_lim),
        (13.22, 5e7, 1.5e9)
    );
    let c = s.config().unwrap();
    assert_eq!(c.mesh.count(), 64);
    assert_eq!(c.drum_shaft.width(), 3.0e5 / 64.0);
    assert_eq!(c.tooth.unwrap().c_h, 3.0e6);
    assert!(c.shafts.is_none());
    assert!(s.validate(Start::Loaded, 0.0).is_empty());
    assert!(
        section("").validate(Start::Synchronous, 0.0).is_empty(),
        "spectra only: no lives"
    );
}

#[test]
fn fatigue_section_issues_name_field_and_value() {
    let messages = |s: &FatigueSection, start, t_from| -> Vec<String> {
        s.validate(start, t_from).0.iter().map(|i| i.to_string()).collect()
    };
    let s = section("[tooth]\nc_h = 3.0e6\nbending_k = -1.0\n");
    assert_eq!(
        messages(&s, Start::Synchronous, 0.2),
        vec![
            "fatigue.tooth.c_f = (missing): required for tooth damage, no default (bending stress per pair \
             force, Pa/N)",
            "fatigue.tooth.bending_k = -1: must be finite and > 0",
            "study.t_from = 0.2: the window begins at t_from = 0.2 s, inside the synchronous start's \
             transient (the first 0.5 s): its damage cannot be extrapolated to a life",
        ]
    );
    let s: FatigueSection = toml::from_str(
        "levels = 1\ntarget_life_h = 1e4\n[range]\nmesh_n = [5.0, 1.0]\nsun_shaft_nm = [1.0, 2.0]\n\
         drum_shaft_nm = [1.0, 2.0]\n",
    )
    .unwrap();
    let m = messages(&s, Start::Loaded, 0.0);
    assert_eq!(m[0], "fatigue.levels = 1: must be within 2 ..= 256");
    assert_eq!(
        m[1],
        "fatigue.range.mesh_n = [5, 1]: must be [lo, hi], finite, with lo < hi"
    );
    assert!(
        m[2].starts_with("fatigue.target_life_h = 10000: needs damage"),
        "{}",
        m[2]
    );
    assert_eq!(m.len(), 3);
    let s = section(concat!(
        "[shaft]\nsun_shear_per_nm = 4e4\ndrum_shear_per_nm = 0.0\nk = 5.0\nn_knee = 2e6\n",
        "endurance_limit = 1.2e8\nultimate_strength = 6e8\nminer = \"haibach\"\n",
    ));
    assert_eq!(
        messages(&s, Start::Loaded, 0.0),
        vec!["fatigue.shaft.drum_shear_per_nm = 0: must be finite and > 0"]
    );
    assert!(toml::from_str::<FatigueSection>(&format!("{SECTION}[tooth]\ncf = 1.0\n")).is_err());
}
