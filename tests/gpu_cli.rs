//! The GPU backend through the command line, on lavapipe in CI: `validate` on the CI study in
//! f32 and f64, `study --backend gpu` (bitwise identical rows for any chunk size and shard
//! split, device provenance), `run --backend gpu`, precision rules and `adapters`. Without an
//! adapter these tests print a notice and pass, unless `CI` or `DRUMDRIVE_REQUIRE_GPU=1` is
//! set: then they fail.

mod common;

use common::{drumdrive, drumdrive_ok};
use drumdrive::backends::gpu::list_adapters;
use drumdrive::output::parquet::read_table;

fn gpu_present() -> bool {
    if !list_adapters().is_empty() {
        return true;
    }
    let required = std::env::var_os("CI").is_some() || std::env::var("DRUMDRIVE_REQUIRE_GPU").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "a GPU adapter is required (CI or DRUMDRIVE_REQUIRE_GPU=1) and none was found"
    );
    eprintln!("skipping: no GPU adapter");
    false
}

#[test]
fn validate_passes_the_ci_study_in_f32_and_f64() {
    if !gpu_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for precision in ["f32", "f64"] {
        let table = dir.path().join(format!("{precision}.parquet"));
        let out = drumdrive_ok(&[
            "validate",
            "scenarios/gpu-validate.toml",
            "--precision",
            precision,
            "--out",
            table.to_str().unwrap(),
        ]);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("256 instances"), "{text}");
        let t = read_table(&table).unwrap();
        let names = t.utf8_column("statistic").unwrap();
        assert!(names.contains(&"peak_sp_force_n".to_string()) && names.contains(&"peak_isd_a".to_string()));
        assert!(
            t.bool_column("passed").unwrap().iter().all(|&p| p),
            "{precision}:\n{text}"
        );
        let compared = t.i64_column("compared").unwrap();
        assert_eq!(compared[0], 256, "every instance compared on values");
        if precision == "f64" {
            // f64 shaders against the f64 reference: 1e-6 relative (form errors present).
            let worst = t.f64_column("worst_rel").unwrap();
            assert!(worst[0] < 1e-6, "f64 peak force differs by {}", worst[0]);
        }
    }
}

#[test]
fn validate_warns_of_a_step_above_the_recommended_one_and_says_the_exit_bound() {
    if !gpu_present() {
        return;
    }
    // 40 µs: under the stability limit, above the recommended 20.6 µs (issue 10 item 6).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("coarse.toml");
    let text = std::fs::read_to_string("scenarios/gpu-validate.toml")
        .unwrap()
        .replace("dt = 2.0e-5 ", "dt = 4.0e-5 ");
    std::fs::write(&path, text).unwrap();
    let r = drumdrive(&["validate", path.to_str().unwrap(), "--instances", "2"]);
    let (stdout, stderr) = (String::from_utf8_lossy(&r.stdout), String::from_utf8_lossy(&r.stderr));
    assert!(
        stderr.contains("warning: ") && stderr.contains("run.dt = 0.00004 s is above the recommended step"),
        "{stderr}"
    );
    assert!(
        stdout.contains("steps at the bound of 4 exits per step: reference 0 in 0 of 2 instances, candidate 0 in 0"),
        "{stdout}"
    );
}

#[test]
fn validate_exits_2_without_the_adapter_asked_for() {
    let r = drumdrive(&[
        "validate",
        "scenarios/gpu-validate.toml",
        "--instances",
        "4",
        "--adapter",
        "no-such-adapter",
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("no-such-adapter"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
}

#[test]
fn gpu_study_rows_are_identical_for_chunks_and_shards_and_carry_the_device() {
    if !gpu_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one");
    let sc = "scenarios/gpu-validate.toml";
    drumdrive_ok(&[
        "study",
        sc,
        "--out",
        one.to_str().unwrap(),
        "--backend",
        "gpu",
        "--instances",
        "40",
        "--chunk",
        "40",
    ]);
    let small = dir.path().join("small");
    drumdrive_ok(&[
        "study",
        sc,
        "--out",
        small.to_str().unwrap(),
        "--backend",
        "gpu",
        "--instances",
        "40",
        "--chunk",
        "7",
    ]);
    let split = dir.path().join("split");
    for k in 0..2 {
        drumdrive_ok(&[
            "study",
            sc,
            "--out",
            split.to_str().unwrap(),
            "--backend",
            "gpu",
            "--instances",
            "40",
            "--shard",
            &format!("{k}/2"),
        ]);
    }
    drumdrive_ok(&["summarize", split.to_str().unwrap()]);
    let peaks = |p: &std::path::Path| {
        let t = read_table(p).unwrap();
        let ids = t.i64_column("instance").unwrap();
        let v = t.opt_f64_column("peak_sp_force_n").unwrap();
        let d = t.opt_f64_column("motor_speed_drop_rad_s").unwrap();
        ids.into_iter()
            .zip(v.into_iter().zip(d))
            .map(|(i, (a, b))| (i, a.map(f64::to_bits), b.map(f64::to_bits)))
            .collect::<Vec<_>>()
    };
    let reference = peaks(&one.join("instances/part-0-of-1.parquet"));
    assert_eq!(peaks(&small.join("instances/part-0-of-1.parquet")), reference);
    let mut merged = peaks(&split.join("instances/part-0-of-2.parquet"));
    merged.extend(peaks(&split.join("instances/part-1-of-2.parquet")));
    merged.sort();
    assert_eq!(merged, reference);
    let summary = |p: &std::path::Path| {
        read_table(&p.join("summary.parquet"))
            .unwrap()
            .opt_f64_column("mean")
            .unwrap()
    };
    assert_eq!(
        summary(&split).iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>(),
        summary(&one).iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>()
    );
    // The scenario counts fatigue: spectra and damages do not depend on chunks or shards.
    let spectra = |p: &std::path::Path| {
        let t = read_table(&p.join("spectra.parquet")).unwrap();
        let (signal, range, mean) = (
            t.utf8_column("signal").unwrap(),
            t.i64_column("range_level").unwrap(),
            t.i64_column("mean_level2").unwrap(),
        );
        let cycles = t.f64_column("cycles").unwrap();
        let rows: Vec<(String, i64, i64, f64)> = (0..signal.len())
            .map(|i| (signal[i].clone(), range[i], mean[i], cycles[i]))
            .collect();
        rows
    };
    let reference_spectra = spectra(&one);
    assert!(reference_spectra.iter().any(|r| r.0 == "tooth_planet_ringflank"));
    assert_eq!(spectra(&small), reference_spectra);
    assert_eq!(spectra(&split), reference_spectra);
    let damage = |p: &std::path::Path| {
        let t = read_table(&p.join("instances/part-0-of-1.parquet")).unwrap();
        let d = t.opt_f64_column("damage_contact_sun").unwrap();
        d.into_iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>()
    };
    assert!(damage(&one).iter().all(|d| d.is_some_and(|b| f64::from_bits(b) > 0.0)));
    assert_eq!(damage(&small), damage(&one));
    let meta = read_table(&one.join("instances/part-0-of-1.parquet"))
        .unwrap()
        .metadata()
        .clone();
    assert_eq!(meta["drumdrive.backend"], "gpu");
    assert_eq!(meta["drumdrive.precision"], "f32");
    assert_eq!(meta["drumdrive.wgpu_version"], "30.0.2");
    for key in ["drumdrive.adapter", "drumdrive.driver", "drumdrive.shader_hash"] {
        assert!(!meta[key].is_empty(), "{key}");
    }
}

#[test]
fn run_on_the_gpu_writes_the_same_columns_and_close_values() {
    if !gpu_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("scenarios/paper-dynamic-loaded.toml")
        .unwrap()
        .replace("t_end = 2.0", "t_end = 0.02")
        .replace("record_every = 1 ", "record_every = 20 ");
    let sc = dir.path().join("short.toml");
    std::fs::write(&sc, text).unwrap();
    let (cpu, gpu) = (dir.path().join("cpu"), dir.path().join("gpu"));
    drumdrive_ok(&["run", sc.to_str().unwrap(), "--out", cpu.to_str().unwrap()]);
    drumdrive_ok(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        gpu.to_str().unwrap(),
        "--backend",
        "gpu",
    ]);
    let (c, g) = (
        read_table(&cpu.join("timeseries.parquet")).unwrap(),
        read_table(&gpu.join("timeseries.parquet")).unwrap(),
    );
    assert_eq!(c.column_names(), g.column_names());
    assert_eq!(c.f64_column("t_s").unwrap(), g.f64_column("t_s").unwrap());
    let (fc, fg) = (
        c.f64_column("mesh_force_sp_1_n").unwrap(),
        g.f64_column("mesh_force_sp_1_n").unwrap(),
    );
    for (a, b) in fc.iter().zip(&fg) {
        assert!((a - b).abs() < 0.01 * a.abs() + 100.0, "mesh force cpu {a} gpu {b}");
    }
    assert_eq!(g.metadata()["drumdrive.backend"], "gpu");
}

#[test]
fn precision_rules_and_adapters() {
    let r = drumdrive(&[
        "run",
        "scenarios/paper-dynamic.toml",
        "--out",
        "/nonexistent/x",
        "--precision",
        "f32",
    ]);
    assert_eq!(r.status.code(), Some(2), "f32 on the CPU is an error");
    assert!(String::from_utf8_lossy(&r.stderr).contains("f32"));
    if !gpu_present() {
        return;
    }
    let out = drumdrive_ok(&["adapters"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("SHADER_F64"));
}

#[test]
fn a_stopped_gpu_study_rounds_its_rounds_up_to_whole_chunks() {
    if !gpu_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut text = std::fs::read_to_string("scenarios/gpu-validate.toml").unwrap();
    text.push_str(
        "\n[study.stop]\nmean_rel_half_width = 1e-9\nstatistics = [\"peak_sp_force_n\"]\nmax_instances = 40\nround = 10\n",
    );
    let sc = dir.path().join("stop.toml");
    std::fs::write(&sc, text).unwrap();
    let out = dir.path().join("out");
    let o = drumdrive_ok(&[
        "study",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "gpu",
        "--chunk",
        "16",
    ]);
    // Rounds of 10 become whole chunks of 16; the rule cannot hold, so the study ends at 40.
    let rounds = read_table(&out.join("stop.parquet")).unwrap();
    assert_eq!(rounds.i64_column("n").unwrap(), vec![16, 32, 40]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("reached max_instances = 40"));
    assert_eq!(
        read_table(&out.join("instances/part-0-of-1.parquet"))
            .unwrap()
            .num_rows(),
        40
    );
}

/// `scenarios/gpu-validate.toml` as a subset study of `peak_sp_force_n > 2e5` with 10 samples
/// a level and at most two levels: 19 evaluations in 10 batches.
fn subset_validate_scenario(dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string("scenarios/gpu-validate.toml").unwrap();
    // Without [fatigue] (the last section), to keep lavapipe's time short.
    let text = text[..text.find("[fatigue]").unwrap()]
        .replace("instances = 256\n", "")
        .replace("design = \"random\"", "design = \"subset\"");
    let path = dir.join("subset.toml");
    std::fs::write(
        &path,
        format!(
            "{text}\n[study.subset]\nstatistic = \"peak_sp_force_n\"\nop = \">\"\nvalue = 2e5\n\
             samples_per_level = 10\nmax_levels = 2\n"
        ),
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn a_subset_study_runs_on_the_gpu_and_its_plain_level_matches_the_cpu() {
    if !gpu_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sc = subset_validate_scenario(dir.path());
    let (gpu, cpu) = (dir.path().join("gpu"), dir.path().join("cpu"));
    let said = drumdrive_ok(&[
        "study",
        &sc,
        "--out",
        gpu.to_str().unwrap(),
        "--backend",
        "gpu",
        "--precision",
        "f64",
    ]);
    assert!(String::from_utf8_lossy(&said.stdout).contains("subset simulation"));
    drumdrive_ok(&["study", &sc, "--out", cpu.to_str().unwrap()]);
    let rows = |d: &std::path::Path| read_table(&d.join("instances/part-0-of-1.parquet")).unwrap();
    let (g, c) = (rows(&gpu), rows(&cpu));
    assert_eq!(g.metadata()["drumdrive.backend"], "gpu");
    let evaluations = g.i64_column("instance").unwrap().len();
    assert_eq!(
        g.metadata()["drumdrive.evaluations"],
        evaluations.to_string(),
        "the part holds every evaluation"
    );
    // Level 0 is the same 10 plain draws on both backends: the same latent uniforms, and
    // peak forces within the f64 shaders' tolerance.
    let level = g.i64_column("level").unwrap();
    assert_eq!(&level[..10], &[0; 10][..]);
    assert_eq!(
        g.list_f64_column("latent").unwrap()[..10],
        c.list_f64_column("latent").unwrap()[..10]
    );
    let (gp, cp) = (
        g.f64_column("peak_sp_force_n").unwrap(),
        c.f64_column("peak_sp_force_n").unwrap(),
    );
    for k in 0..10 {
        assert!(
            (gp[k] - cp[k]).abs() <= 1e-6 * cp[k],
            "evaluation {k}: {} against {}",
            gp[k],
            cp[k]
        );
    }
    let levels = read_table(&gpu.join("subset.parquet")).unwrap();
    let cpu_levels = read_table(&cpu.join("subset.parquet")).unwrap();
    let (t, ct) = (
        levels.f64_column("threshold").unwrap(),
        cpu_levels.f64_column("threshold").unwrap(),
    );
    assert!(
        (t[0] - ct[0]).abs() <= 1e-6 * ct[0],
        "level 0 threshold {} against {}",
        t[0],
        ct[0]
    );
}
