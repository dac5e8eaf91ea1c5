//! The paper's qualitative picture (MODEL.md §8) on the shipped paper scenarios: the claims
//! that hold with the baseline parameters, each with the number that shows it.

use drumdrive::backends::cpu::run::integrate_series;
use drumdrive::integration::{SeriesCase, SeriesOutput};
use drumdrive::model::initial::initial_state;
use drumdrive::scenario::Scenario;
use std::path::Path;

struct Run {
    out: SeriesOutput,
    dt: f64,
}

impl Run {
    fn new(name: &str) -> Run {
        let s = Scenario::from_path(Path::new(&format!("scenarios/{name}.toml"))).unwrap();
        let p = s.params();
        let steps = s.steps();
        let case = SeriesCase {
            params: p.clone(),
            initial: initial_state(&p, s.run().start).unwrap(),
            steps,
            record_every: Some(1),
            max_compression: 1e-3,
            fatigue: None,
            window: SeriesCase::default_window(&p, steps),
        };
        Run {
            out: integrate_series::<f64>(&case, &mut |_| {}),
            dt: p.dt,
        }
    }

    /// Samples of column `name` over [a, b) s.
    fn slice(&self, name: &str, a: f64, b: f64) -> &[f64] {
        let c = self.out.series.column(name).unwrap();
        &c[(a / self.dt).round() as usize..(b / self.dt).round() as usize]
    }

    fn time(&self, step: i64) -> f64 {
        step as f64 * self.dt
    }
}

/// Mean and standard deviation.
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt())
}

#[test]
fn the_paper_picture_where_it_holds_with_the_baseline() {
    let dynamic = Run::new("paper-dynamic");
    let steady = Run::new("paper-steady");
    let dynamic_mean = Run::new("paper-dynamic-mean-stiffness");
    let (d, s) = (&dynamic.out.stats, &steady.out.stats);

    // The motor settles by about 0.5 s: the speed stays within 0.05 % of its mean after it.
    let w = dynamic.slice("motor_speed_rad_s", 0.5, 1.0);
    let (wm, _) = mean_sd(w);
    assert!(
        w.iter().all(|v| (v - wm).abs() < 5e-4 * wm),
        "motor speed not settled after 0.5 s"
    );
    assert!(
        (wm * 60.0 / std::f64::consts::TAU - 1484.8).abs() < 0.2,
        "loaded speed {wm} rad/s"
    );

    // The dynamic motor falls further under the shock and has the larger torque peak.
    let (dd, ds) = (d.motor_speed_drop.unwrap(), s.motor_speed_drop.unwrap());
    assert!(dd > 1.5 * ds, "speed drop dynamic {dd} vs steady-state {ds} rad/s");
    let (td, ts) = (d.peak_motor_torque.unwrap(), s.peak_motor_torque.unwrap());
    assert!(
        td.value > 1.1 * ts.value,
        "torque peak dynamic {} vs steady-state {} N·m",
        td.value,
        ts.value
    );
    // ... and its peak comes before the load drops at 1.1 s, at 80–90 % of breakdown.
    assert!(
        dynamic.time(td.step) > 1.05 && dynamic.time(td.step) < 1.1,
        "torque peak at {} s",
        dynamic.time(td.step)
    );
    assert!(
        (0.8..0.9).contains(&(td.value / 5239.0)),
        "torque peak {} of breakdown",
        td.value / 5239.0
    );

    // Mesh forces rise at once: above the pre-pulse maximum within 20 ms of the shock.
    let pre_max = dynamic
        .slice("mesh_force_sp_1_n", 0.9, 1.0)
        .iter()
        .cloned()
        .fold(f64::MIN, f64::max);
    let after = dynamic.slice("mesh_force_sp_1_n", 1.0, 1.02);
    assert!(after.iter().any(|&f| f > pre_max), "no prompt rise of the mesh force");

    // The motor model hardly changes the sun–planet force: peaks within 5 %.
    let (pd, ps) = (d.peak_sp.unwrap().value, s.peak_sp.unwrap().value);
    assert!(
        (pd - ps).abs() < 0.05 * ps,
        "peak sun–planet force dynamic {pd} vs steady-state {ps} N"
    );

    // With the stiffness fluctuation ignored the mesh-force fluctuation nearly vanishes.
    let (_, sd_fluct) = mean_sd(dynamic.slice("mesh_force_sp_1_n", 0.9, 1.0));
    let (_, sd_mean) = mean_sd(dynamic_mean.slice("mesh_force_sp_1_n", 0.9, 1.0));
    assert!(
        sd_mean < 0.1 * sd_fluct,
        "force fluctuation {sd_mean} N with mean stiffness vs {sd_fluct} N"
    );

    // isd rises clearly and lags the mesh force.
    let (isd, sp) = (d.peak_isd.unwrap(), d.peak_sp.unwrap());
    assert!(
        isd.value > 2.0 * d.steady.unwrap().isd,
        "isd peak {} vs steady {}",
        isd.value,
        d.steady.unwrap().isd
    );
    assert!(
        isd.step > sp.step,
        "isd peaks at {} s, before the mesh force at {} s",
        dynamic.time(isd.step),
        dynamic.time(sp.step)
    );

    // The mesh-frequency perturbation barely reaches the stator current: its relative
    // fluctuation is far below the mesh force's.
    let (am, asd) = mean_sd(dynamic.slice("stator_current_amp_a", 0.9, 1.0));
    let (fm, fsd) = mean_sd(dynamic.slice("mesh_force_sp_1_n", 0.9, 1.0));
    assert!(
        asd / am < 0.01 * fsd / fm,
        "current {:.2e} vs mesh force {:.2e} relative fluctuation",
        asd / am,
        fsd / fm
    );

    // Where this baseline differs from the paper (MODEL.md §8): a motor loaded near its rating
    // draws mostly active current, so the phase-current amplitude does show the shock; and the
    // dynamic model does not run slower at steady load, since it settles to the exact circuit.
    assert!(d.peak_current_amp.unwrap().value > 2.0 * d.steady.unwrap().current_amp);
    let (wd, ws) = (d.steady.unwrap().motor_speed, s.steady.unwrap().motor_speed);
    assert!(
        (wd - ws).abs() < 1e-4 * ws,
        "steady speeds dynamic {wd} vs steady-state {ws}"
    );
    // The mesh forces come back within 5 % (one-mesh-period mean) about 0.25–0.3 s after the pulse.
    let per = (1.0 / 36.42 / dynamic.dt).round() as usize;
    let f = dynamic.out.series.column("mesh_force_sp_1_n").unwrap();
    let steady_f = d.steady.unwrap().sp_force;
    let i1 = (1.1 / dynamic.dt) as usize;
    let last_out = (i1..f.len() - per)
        .rfind(|&i| (f[i..i + per].iter().sum::<f64>() / per as f64 - steady_f).abs() > 0.05 * steady_f)
        .unwrap();
    let back = dynamic.time(last_out as i64) - 1.1;
    assert!(
        (0.2..0.32).contains(&back),
        "mesh force back within 5 % {back} s after the pulse"
    );
}
