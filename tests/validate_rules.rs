//! The pass/fail rules of `drumdrive validate` on made-up results: `|g − c| ≤ tol·|c| + floor`,
//! at least 99 % within and none beyond 5×, stalls and near-breakdown instances on flags only.

use drumdrive::stats::instance::{Extreme, StatRecord};
use drumdrive::study::outcome::{InstanceFate, InstanceResult};
use drumdrive::study::validate::{compare, f32_checks, Pair};

fn record(peak: f64) -> StatRecord {
    let e = |v: f64| {
        Some(Extreme {
            value: v,
            step: 10,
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
    }
}

fn result(peak: f64) -> InstanceResult {
    InstanceResult {
        fate: InstanceFate::Completed,
        stats: Some(record(peak)),
        static_force: 5.5e4,
        dt: 5e-6,
        fatigue: None,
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
    // Allowed: 1 % of 2e5 + 100 N = 2100 N.
    assert_eq!(line_for(|_| 2e5 + 2000.0), (true, 0, 0));
    assert_eq!(
        line_for(|i| if i < 2 { 2e5 + 3000.0 } else { 2e5 }),
        (true, 2, 0),
        "1 % may be beyond"
    );
    assert_eq!(
        line_for(|i| if i < 3 { 2e5 + 3000.0 } else { 2e5 }),
        (false, 3, 0),
        "more than 1 % beyond"
    );
    assert_eq!(
        line_for(|i| if i == 0 { 2e5 + 11_000.0 } else { 2e5 }),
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
        stats: Some(stalled),
        ..result(2e5)
    };
    let diverged = InstanceResult {
        fate: InstanceFate::Diverged { step: 7 },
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
        fate: InstanceFate::Diverged { step: 8 },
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
