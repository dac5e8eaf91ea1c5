//! The pass/fail rules of `drumdrive validate` on made-up results: `|g − c| ≤ tol·|c| + floor`,
//! at least 99 % within and none beyond 5×, stalls and near-breakdown instances on flags only;
//! with fatigue, damage and total cycles.

use drumdrive::fatigue::flanks::{StageTeeth, ToothSpectra};
use drumdrive::fatigue::histogram::CycleHistogram;
use drumdrive::fatigue::levels::Levels;
use drumdrive::fatigue::rainflow::SignalCycles;
use drumdrive::fatigue::record::{FatigueConfig, FatigueRecord, InstanceSpectra, ShaftDamage, Signal};
use drumdrive::integration::{Fate, InstanceResult};
use drumdrive::output::spectra_table::SpectraTotals;
use drumdrive::stats::window::{Extreme, StatRecord};
use drumdrive::study::compare::{compare, f32_checks, fatigue_lines, Pair};

fn record(peak: f64) -> StatRecord {
    let e = |v: f64| {
        Some(Extreme {
            value: v,
            step: 10,
            frac: 0.0,
            index: 0,
        })
    };
    StatRecord {
        steady: None,
        peak_sp: e(peak),
        peak_pr: e(peak),
        min_motor_speed: e(150.0),
        min_drum_speed: e(3.0),
        peak_motor_torque: e(4000.0),
        peak_sun_torque: e(4.0e4),
        peak_current_amp: e(500.0),
        peak_isd: e(450.0),
        motor_speed_drop: Some(5.0),
        drum_speed_drop: Some(0.5),
        motor_recovery_steps: None,
        recovery_censored: false,
        separations_sp: 0,
        separations_pr: 0,
        stall_step: None,
        limited_steps: 0,
    }
}

fn result(peak: f64) -> InstanceResult {
    InstanceResult {
        fate: Fate::Completed,
        stats: Some(record(peak)),
        static_force: 5.5e4,
        dt: 5e-6,
        fatigue: None,
        reason: None,
    }
}

/// 200 instances with a 2e5 N CPU peak and the GPU peak given per instance.
fn line_for(gpu_peak: impl Fn(usize) -> f64) -> (bool, u64, u64) {
    let cpu: Vec<InstanceResult> = (0..200).map(|_| result(2e5)).collect();
    let gpu: Vec<InstanceResult> = (0..200).map(|i| result(gpu_peak(i))).collect();
    let pairs: Vec<Pair> = (0..200)
        .map(|i| Pair {
            instance: i as u64,
            cpu: &cpu[i],
            gpu: &gpu[i],
            cpu_max_slip: Some(0.01),
            breakdown_slip: 0.07,
        })
        .collect();
    let lines = compare(&pairs, &f32_checks());
    let l = &lines[0];
    assert_eq!(l.statistic, "peak_sp_force_n");
    (l.passed, l.beyond, l.beyond_5x)
}

#[test]
fn within_tolerance_passes_and_beyond_fails() {
    // Allowed: 2e-4 of 2e5 + 10 N = 50 N (`PEAK_FORCE_F32`).
    assert_eq!(line_for(|_| 2e5 + 45.0), (true, 0, 0));
    assert_eq!(
        line_for(|i| if i < 2 { 2e5 + 80.0 } else { 2e5 }),
        (true, 2, 0),
        "1 % may be beyond"
    );
    assert_eq!(
        line_for(|i| if i < 3 { 2e5 + 80.0 } else { 2e5 }),
        (false, 3, 0),
        "more than 1 % beyond"
    );
    assert_eq!(
        line_for(|i| if i == 0 { 2e5 + 300.0 } else { 2e5 }),
        (false, 1, 1),
        "one beyond 5×"
    );
}

#[test]
fn stalls_and_near_breakdown_instances_are_compared_on_flags_only() {
    let cpu = result(2e5);
    let far = result(9e5);
    let mut stalled = record(2e5);
    stalled.stall_step = Some(100);
    let stalled = InstanceResult {
        fate: Fate::Stalled { step: 100 },
        stats: Some(stalled),
        ..result(2e5)
    };
    let diverged = InstanceResult {
        fate: Fate::Diverged { step: 7 },
        stats: None,
        ..result(2e5)
    };
    // Near breakdown: values are not compared even if far apart.
    let near = Pair {
        instance: 0,
        cpu: &cpu,
        gpu: &far,
        cpu_max_slip: Some(0.0690),
        breakdown_slip: 0.07,
    };
    let lines = compare(&[near], &f32_checks());
    assert!(lines.iter().all(|l| l.passed), "near breakdown compares flags only");
    assert_eq!(lines[0].compared, 0);
    // A stall on one side only, or a divergence on one side only, fails the flags line.
    for gpu in [&stalled, &diverged] {
        let p = Pair {
            instance: 1,
            cpu: &cpu,
            gpu,
            cpu_max_slip: Some(0.01),
            breakdown_slip: 0.07,
        };
        let lines = compare(&[p], &f32_checks());
        let flags = lines.last().unwrap();
        assert!(!flags.passed && flags.worst_instance == Some(1), "{flags:?}");
    }
    // Both diverged (a step apart): the flags agree.
    let other = InstanceResult {
        fate: Fate::Diverged { step: 8 },
        stats: None,
        ..result(2e5)
    };
    let p = Pair {
        instance: 2,
        cpu: &diverged,
        gpu: &other,
        cpu_max_slip: None,
        breakdown_slip: 0.07,
    };
    assert!(compare(&[p], &f32_checks()).iter().all(|l| l.passed));
}

// ---------------------------------------------------------------------------------------
// With fatigue: damage within 25 % for at least 99 % of the instances (no 5× rule), every
// signal's total cycles within 2 %.

fn damage_result(sun: f64) -> InstanceResult {
    InstanceResult {
        fatigue: Some(FatigueRecord {
            window_s: 0.1,
            clamped: vec![],
            spectra: None,
            tooth_damage: None,
            shaft_damage: Some(ShaftDamage { sun, drum: 1e-6 }),
        }),
        ..result(2e5)
    }
}

/// Spectra of one sun-shaft cell with `halves` half cycles.
fn one_cell(halves: u64) -> SpectraTotals {
    let levels = Levels::new(0.0, 1e4, 4).unwrap();
    let mut hist = CycleHistogram::new(4);
    hist.add(0, 3, halves);
    let teeth = StageTeeth {
        zs: 1,
        zp: 1,
        zr: 1,
        planets: 1,
    };
    let spectra = InstanceSpectra {
        signals: vec![(
            Signal::SunShaft,
            SignalCycles {
                levels,
                hist,
                clamped: 0,
            },
        )],
        teeth: ToothSpectra::from_counts(levels, teeth, [vec![0; 4], vec![0; 4], vec![0; 4], vec![0; 4]], [0; 4]),
    };
    let config = FatigueConfig {
        mesh: levels,
        sun_shaft: levels,
        drum_shaft: levels,
        tooth: None,
        shafts: None,
    };
    let mut t = SpectraTotals::new(config, 0.1, false);
    t.add_pooled(1, &spectra);
    t
}

/// The `damage_shaft_sun` line's (passed, beyond) and the `cycles_sun_shaft_torque` line's
/// passed, for GPU damages `gpu(i)` against 1e-3 on the CPU and `halves` GPU half cycles
/// against 1000.
fn fatigue_line_for(gpu: impl Fn(usize) -> f64, halves: u64) -> ((bool, u64), bool) {
    let cpu_results: Vec<InstanceResult> = (0..200).map(|_| damage_result(1e-3)).collect();
    let gpu_results: Vec<InstanceResult> = (0..200).map(|i| damage_result(gpu(i))).collect();
    let pairs: Vec<Pair> = (0..200)
        .map(|i| Pair {
            instance: i as u64,
            cpu: &cpu_results[i],
            gpu: &gpu_results[i],
            cpu_max_slip: Some(0.01),
            breakdown_slip: 0.07,
        })
        .collect();
    let lines = fatigue_lines(&pairs, &one_cell(1000), &one_cell(halves));
    let find = |name: &str| lines.iter().find(|l| l.statistic == name).unwrap();
    let damage = find("damage_shaft_sun");
    assert_eq!(damage.compared, 200);
    ((damage.passed, damage.beyond), find("cycles_sun_shaft_torque").passed)
}

#[test]
fn fatigue_damage_within_a_quarter_and_cycles_within_two_percent_pass() {
    assert_eq!(fatigue_line_for(|_| 1.24e-3, 1000), ((true, 0), true));
    // Two instances of 200 far out: within the 1 %, and damage has no 5× rule.
    assert_eq!(
        fatigue_line_for(|i| if i < 2 { 1e-2 } else { 1e-3 }, 1000),
        ((true, 2), true)
    );
    assert_eq!(
        fatigue_line_for(|i| if i < 3 { 1.3e-3 } else { 1e-3 }, 1000),
        ((false, 3), true)
    );
    assert_eq!(fatigue_line_for(|_| 1e-3, 1019), ((true, 0), true));
    assert_eq!(fatigue_line_for(|_| 1e-3, 1021), ((true, 0), false));
}
