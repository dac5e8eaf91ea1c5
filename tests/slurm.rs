//! Issue 15 item 5: `deploy/slurm/submit.sh` on a real single-node Slurm cluster. The test
//! starts its own `munged`, `slurmctld` and `slurmd` under a temporary directory (own munge
//! key and socket, own ports, state and spool directories, `SLURM_CONF` pointing at a
//! generated `slurm.conf`), then:
//!
//! 1. submits a 24-instance study as 4 array tasks and a summarize job, and checks that every
//!    task exited 0, that summarize ran after them, and that the rows and the summary files
//!    are bit-equal to the same study run unsharded, directly;
//! 2. requeues a finished task (`scontrol requeue`): `--resume` leaves its part and the
//!    summary files untouched (same bytes, same mtime);
//! 3. cancels a task mid-run (`scancel`): nothing of its part remains and the summarize job
//!    never starts; resubmitting the whole array redoes only that shard, and the summaries are
//!    again bit-equal to the unsharded run.
//!
//! It prints the wall times of the cluster phases and of the unsharded study. Without the
//! Slurm and munge binaries, or not as root, it prints why and passes, unless `CI` or
//! `DRUMDRIVE_REQUIRE_SLURM=1` is set: then it fails. The daemons are stopped by their pids
//! when the test ends, also when it fails.
#![cfg(unix)]

mod common;

use drumdrive::output::parquet::read_table;
use std::collections::BTreeMap;
use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

/// The study: the loaded paper case with its pulse at 30 ms, 24 instances over a window of
/// 0.02–2 s, long enough (about 2 s a task) to cancel a task while it integrates.
const STUDY: &str = r#"
[study]
instances = 24
seed = 7
design = "random"
t_from = 0.02
t_to = 2.0
max_compression_m = 1e-3

[study.tolerances]
"planetary.k_sp" = { dist = "normal", rel_sd = 0.05, min = 1.8e9 }
"load.m0" = { dist = "normal", rel_sd = 0.1, min = 50000.0, max = 90000.0 }

[study.errors]
grade = 7

[[study.threshold]]
statistic = "peak_sp_force_n"
op = ">"
value = 1.2e5
"#;

const SHARDS: usize = 4;
/// The longest any wait for the cluster may take.
const PATIENCE: Duration = Duration::from_secs(300);

/// Printed at once, also when the test passes (the test harness captures `eprintln!`).
fn say(text: &str) {
    let _ = writeln!(std::io::stderr(), "tests/slurm.rs: {text}");
}

fn required() -> bool {
    std::env::var_os("CI").is_some() || std::env::var("DRUMDRIVE_REQUIRE_SLURM").is_ok_and(|v| v == "1")
}

/// `name` on PATH or in the sbin directories (daemons, often not on a user's PATH).
fn find(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin", "/usr/local/sbin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A free TCP port on this host (bound and released; nothing else here picks ports).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Polls `done` every 50 ms until it gives a value or `PATIENCE` has passed.
fn poll<T>(what: &str, mut done: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = done() {
            return v;
        }
        assert!(
            start.elapsed() < PATIENCE,
            "gave up after {PATIENCE:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// One field set of `scontrol -o show job`: a job, or one task of an array.
type Job = BTreeMap<String, String>;

/// A running single-node cluster; dropping it cancels its jobs and stops its daemons.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    node: String,
    /// The daemons in the order they started, by name.
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    /// Starts munged, slurmctld and slurmd; `Err` says why it could not.
    fn start() -> Result<Cluster, String> {
        let mut bins = BTreeMap::new();
        for b in [
            "munged",
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
            "scontrol",
            "scancel",
            "sinfo",
        ] {
            bins.insert(b, find(b).ok_or(format!("no `{b}` (apt-get install slurm-wlm munge)"))?);
        }
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err("slurmd must run as root (SlurmUser=root)".into());
        }
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let d = dir.path().to_path_buf();
        // munged wants its socket directory reachable by all and its key readable by it alone.
        let mode = |p: &Path, m: u32| std::fs::set_permissions(p, std::fs::Permissions::from_mode(m));
        mode(&d, 0o755).map_err(|e| e.to_string())?;
        for sub in ["munge", "key", "state", "spool", "log"] {
            std::fs::create_dir(d.join(sub)).map_err(|e| e.to_string())?;
        }
        mode(&d.join("key"), 0o700).map_err(|e| e.to_string())?;
        let mut key = vec![0u8; 1024];
        std::io::Read::read_exact(&mut std::fs::File::open("/dev/urandom").unwrap(), &mut key)
            .map_err(|e| e.to_string())?;
        let key_file = d.join("key/munge.key");
        std::fs::write(&key_file, key).map_err(|e| e.to_string())?;
        mode(&key_file, 0o600).map_err(|e| e.to_string())?;

        // The node as slurmd sees it: its CPU layout line, with RealMemory as reported.
        let probe = Command::new(&bins["slurmd"])
            .arg("-C")
            .output()
            .map_err(|e| e.to_string())?;
        let first = String::from_utf8_lossy(&probe.stdout)
            .lines()
            .next()
            .unwrap_or("")
            .to_string();
        let node = first
            .split_whitespace()
            .find_map(|f| f.strip_prefix("NodeName="))
            .ok_or(format!("`slurmd -C` printed no NodeName: {}", text(&probe)))?
            .to_string();
        let layout: Vec<&str> = first
            .split_whitespace()
            .filter(|f| !f.starts_with("NodeName="))
            .collect();

        let mut cluster = Cluster {
            conf: d.join("slurm.conf"),
            dir,
            node,
            daemons: Vec::new(),
        };
        let socket = d.join("munge/munge.socket");
        let mut munged = Command::new(&bins["munged"]);
        munged
            .arg("--foreground")
            .arg(format!("--socket={}", socket.display()))
            .arg(format!("--key-file={}", key_file.display()))
            .arg(format!("--pid-file={}", d.join("munge/munged.pid").display()))
            .arg(format!("--log-file={}", d.join("munge/munged.log").display()))
            .arg(format!("--seed-file={}", d.join("munge/munged.seed").display()));
        cluster.spawn("munged", &mut munged)?;
        cluster.await_up("munged", |_| socket.exists())?;

        let (ctl_port, d_port) = (free_port(), free_port());
        std::fs::write(d.join("plugstack.conf"), "").map_err(|e| e.to_string())?;
        let conf = format!(
            "ClusterName=drumdrive-test\n\
             SlurmctldHost={node}(127.0.0.1)\n\
             SlurmctldPort={ctl_port}\n\
             SlurmdPort={d_port}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             CredType=cred/munge\n\
             AuthInfo=socket={socket}\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/log/slurmctld.log\n\
             SlurmdLogFile={d}/log/slurmd.log\n\
             PlugStackConfig={d}/plugstack.conf\n\
             MailProg=/bin/true\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             MpiDefault=none\n\
             ReturnToService=2\n\
             MinJobAge=3600\n\
             KillWait=10\n\
             NodeName={node} NodeAddr=127.0.0.1 {layout} State=UNKNOWN\n\
             PartitionName=main Nodes={node} Default=YES MaxTime=INFINITE State=UP\n",
            node = cluster.node,
            socket = socket.display(),
            d = d.display(),
            layout = layout.join(" "),
        );
        std::fs::write(&cluster.conf, conf).map_err(|e| e.to_string())?;

        let mut ctld = Command::new(&bins["slurmctld"]);
        ctld.arg("-D").env("SLURM_CONF", &cluster.conf);
        cluster.spawn("slurmctld", &mut ctld)?;
        cluster.await_up("slurmctld", |cluster| {
            let o = cluster.slurm("scontrol", &["ping"]);
            o.status.success() && String::from_utf8_lossy(&o.stdout).contains("UP")
        })?;
        let mut slurmd = Command::new(&bins["slurmd"]);
        slurmd
            .args(["-D", "-N", &cluster.node])
            .env("SLURM_CONF", &cluster.conf);
        cluster.spawn("slurmd", &mut slurmd)?;
        cluster.await_up("slurmd", |cluster| {
            let o = cluster.slurm("sinfo", &["-h", "-n", &cluster.node, "-o", "%T"]);
            String::from_utf8_lossy(&o.stdout).trim() == "idle"
        })?;
        Ok(cluster)
    }

    fn spawn(&mut self, name: &'static str, cmd: &mut Command) -> Result<(), String> {
        let log = |ext: &str| std::fs::File::create(self.dir.path().join(format!("log/{name}.{ext}"))).unwrap();
        let child = cmd
            .stdin(Stdio::null())
            .stdout(log("out"))
            .stderr(log("err"))
            .spawn()
            .map_err(|e| format!("cannot start {name}: {e}"))?;
        self.daemons.push((name, child));
        Ok(())
    }

    /// Waits up to 30 s for `up`, failing early when the daemon `name` exits.
    fn await_up(&mut self, name: &str, up: impl Fn(&Cluster) -> bool) -> Result<(), String> {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(30) {
            if up(self) {
                return Ok(());
            }
            let (_, child) = self.daemons.last_mut().unwrap();
            if let Ok(Some(status)) = child.try_wait() {
                return Err(format!("{name} exited ({status}):\n{}", self.logs()));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        Err(format!("{name} was not up after 30 s:\n{}", self.logs()))
    }

    /// The last lines of every daemon log.
    fn logs(&self) -> String {
        let mut all = String::new();
        let mut files: Vec<PathBuf> = ["log", "munge"]
            .iter()
            .flat_map(|sub| std::fs::read_dir(self.dir.path().join(sub)).into_iter().flatten())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "log" || x == "out" || x == "err"))
            .collect();
        files.sort();
        for f in files {
            let t = std::fs::read_to_string(&f).unwrap_or_default();
            let tail: Vec<&str> = t.lines().rev().take(15).collect();
            all += &format!("--- {}\n", f.display());
            for l in tail.iter().rev() {
                all += &format!("{l}\n");
            }
        }
        all
    }

    /// A Slurm client command against this cluster.
    fn slurm(&self, prog: &str, args: &[&str]) -> Output {
        Command::new(prog)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap()
    }

    /// A Slurm client command that must succeed; its stdout.
    fn slurm_ok(&self, prog: &str, args: &[&str]) -> String {
        let o = self.slurm(prog, args);
        assert!(o.status.success(), "{prog} {args:?}: {}", text(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    /// Runs `deploy/slurm/submit.sh SCENARIO OUT 4 --cpus-per-task=1`: the array job id and
    /// the summarize job id it printed.
    fn submit(&self, scenario: &Path, out: &Path) -> (String, String) {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/slurm/submit.sh");
        let o = Command::new(&script)
            .arg(scenario)
            .arg(out)
            .arg(SHARDS.to_string())
            .arg("--cpus-per-task=1")
            .env("SLURM_CONF", &self.conf)
            .env("DRUMDRIVE", env!("CARGO_BIN_EXE_drumdrive"))
            .env_remove("ARRAY")
            .env_remove("BACKEND")
            .env_remove("DRUMDRIVE_SHARDS")
            .output()
            .unwrap();
        let printed = text(&o);
        assert!(o.status.success(), "submit.sh: {printed}");
        let id = |what: &str| {
            printed
                .lines()
                .find_map(|l| l.strip_prefix(&format!("{what} job ")))
                .and_then(|rest| rest.split_whitespace().next())
                .filter(|id| id.chars().all(|c| c.is_ascii_digit()))
                .unwrap_or_else(|| panic!("submit.sh printed no {what} job id: {printed}"))
                .to_string()
        };
        (id("study"), id("summarize"))
    }

    /// `scontrol -o show job ID`: one field set per job, or per task of an array.
    fn jobs(&self, id: &str) -> Vec<Job> {
        self.slurm_ok("scontrol", &["-o", "show", "job", id])
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                l.split_whitespace()
                    .filter_map(|f| f.split_once('='))
                    .map(|(k, v)| (k.to_string(), v.to_string()))
                    .collect()
            })
            .collect()
    }

    fn job(&self, id: &str) -> Job {
        let mut j = self.jobs(id);
        assert_eq!(j.len(), 1, "scontrol show job {id}: {j:?}");
        j.remove(0)
    }

    /// The tasks of array `id`, by task index, once each has a record of its own.
    fn tasks(&self, id: &str) -> BTreeMap<usize, Job> {
        self.jobs(id)
            .into_iter()
            .map(|j| (j["ArrayTaskId"].parse().expect("one task per record"), j))
            .collect()
    }

    /// Waits until no job of this cluster is pending or running.
    fn await_empty(&self) {
        poll("the queue to empty", || {
            let q = self.slurm_ok("squeue", &["-h", "-o", "%i %T"]);
            q.trim().is_empty().then_some(())
        })
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if std::thread::panicking() {
            say(&format!("the daemons' logs:\n{}", self.logs()));
        }
        // Jobs first (their steps would outlive slurmd), then the daemons, newest first.
        if self.daemons.len() == 3 {
            let _ = self.slurm("scancel", &["--user=root"]);
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(20) {
                let o = self.slurm("squeue", &["-h", "-o", "%i"]);
                if !o.status.success() || o.stdout.iter().all(|b| b.is_ascii_whitespace()) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(200));
            }
        }
        while let Some((name, mut child)) = self.daemons.pop() {
            // SAFETY: kill has no memory preconditions; the pid is our own child's.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            let start = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if start.elapsed() > Duration::from_secs(10) {
                    say(&format!("{name} ignored SIGTERM for 10 s: killing it"));
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

/// `drumdrive args`, outside any scheduler array, which must succeed.
fn drumdrive_ok(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_drumdrive"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("DRUMDRIVE_SHARDS")
        .output()
        .unwrap();
    assert!(o.status.success(), "drumdrive {args:?}: {}", text(&o));
}

/// Every row of the instance parts of `dir` as exact text, in instance order, with the
/// column names.
fn rows(dir: &Path) -> (Vec<String>, Vec<(i64, Vec<String>)>) {
    let mut names = None;
    let mut rows = Vec::new();
    for part in parts(dir) {
        let instance = read_table(&part).unwrap().opt_i64_column("instance").unwrap();
        let cols = common::file_text(&part, &[], |_| true);
        let these: Vec<String> = cols.iter().map(|(n, _)| n.clone()).collect();
        assert_eq!(
            names.get_or_insert(these.clone()),
            &these,
            "{}: columns",
            part.display()
        );
        for (r, i) in instance.iter().enumerate() {
            rows.push((i.unwrap(), cols.iter().map(|(_, c)| c[r].clone()).collect()));
        }
    }
    rows.sort_by_key(|(i, _)| *i);
    (names.unwrap_or_default(), rows)
}

/// The instance parts of `dir`, by name.
fn parts(dir: &Path) -> Vec<PathBuf> {
    let mut p: Vec<PathBuf> = std::fs::read_dir(dir.join("instances"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("part-"))
        .collect();
    p.sort();
    p
}

fn part(dir: &Path, k: usize) -> PathBuf {
    dir.join(format!("instances/part-{k}-of-{SHARDS}.parquet"))
}

/// A file's bytes and modification time.
fn snapshot(path: &Path) -> (Vec<u8>, SystemTime) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (bytes, std::fs::metadata(path).unwrap().modified().unwrap())
}

/// Dot-temp files that a writer of part `k` left in `dir/instances`.
fn temps(dir: &Path, k: usize) -> Vec<String> {
    let prefix = format!(".part-{k}-of-{SHARDS}.parquet.");
    std::fs::read_dir(dir.join("instances"))
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default()
}

fn log(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join("logs").join(name)).unwrap_or_default()
}

/// `out` holds the study of `whole`: the same rows, and summary files with the same bytes.
fn assert_same_study(out: &Path, whole: &Path) {
    assert_eq!(parts(out).len(), SHARDS, "{}: parts", out.display());
    let (names, got) = rows(out);
    let (want_names, want) = rows(whole);
    assert_eq!(names, want_names, "{}: instance columns", out.display());
    assert_eq!(got.len(), 24, "{}: rows", out.display());
    assert!(
        got == want,
        "{}: the rows differ from the unsharded study's",
        out.display()
    );
    for f in [
        "summary.parquet",
        "exceedance.parquet",
        "categories.parquet",
        "sensitivity.parquet",
    ] {
        assert!(
            snapshot(&out.join(f)).0 == snapshot(&whole.join(f)).0,
            "{}: {f} differs from the unsharded study's",
            out.display()
        );
    }
}

/// A job state after which Slurm does no more with the job (unless it is requeued).
fn ended(state: &str) -> bool {
    let states = [
        "COMPLETED",
        "FAILED",
        "CANCELLED",
        "TIMEOUT",
        "NODE_FAIL",
        "OUT_OF_MEMORY",
        "BOOT_FAIL",
    ];
    states.contains(&state) || state == "DEADLINE" || state == "PREEMPTED"
}

fn field<'a>(job: &'a Job, key: &str) -> &'a str {
    job.get(key).map_or("", |v| v.as_str())
}

/// Every task of array `id` completed with exit code 0; the tasks by index.
fn assert_all_completed(cluster: &Cluster, id: &str) -> BTreeMap<usize, Job> {
    let tasks = cluster.tasks(id);
    assert_eq!(
        tasks.keys().copied().collect::<Vec<_>>(),
        (0..SHARDS).collect::<Vec<_>>()
    );
    for (k, t) in &tasks {
        assert_eq!(field(t, "JobState"), "COMPLETED", "task {id}_{k}: {t:?}");
        assert_eq!(field(t, "ExitCode"), "0:0", "task {id}_{k}: {t:?}");
    }
    tasks
}

/// The summarize job `id` completed with exit code 0 after every task of `tasks` ended.
fn assert_summarized_after(cluster: &Cluster, id: &str, tasks: &BTreeMap<usize, Job>, out: &Path) {
    let s = cluster.job(id);
    assert_eq!(field(&s, "JobState"), "COMPLETED", "summarize {id}: {s:?}");
    assert_eq!(field(&s, "ExitCode"), "0:0", "summarize {id}: {s:?}");
    // Slurm's times are whole seconds (ISO 8601, ordered as text); the files' are finer.
    for (k, t) in tasks {
        assert!(
            field(&s, "StartTime") >= field(t, "EndTime"),
            "summarize {s:?} before task {k} {t:?}"
        );
    }
    let summary = std::fs::metadata(out.join("summary.parquet"))
        .unwrap()
        .modified()
        .unwrap();
    for p in parts(out) {
        assert!(
            std::fs::metadata(&p).unwrap().modified().unwrap() <= summary,
            "{}",
            p.display()
        );
    }
}

#[test]
fn submit_sh_runs_a_study_on_a_real_slurm_cluster() {
    let started = Instant::now();
    let cluster = match Cluster::start() {
        Ok(c) => c,
        Err(why) if required() => panic!("Slurm is required (CI or DRUMDRIVE_REQUIRE_SLURM=1): {why}"),
        Err(why) => {
            say(&format!("skipped: no Slurm cluster: {why}"));
            return;
        }
    };
    let up = started.elapsed();
    let work = tempfile::tempdir().unwrap();
    let scenario = work.path().join("study.toml");
    std::fs::write(&scenario, common::early_pulse_paper_case() + STUDY).unwrap();
    let sc = scenario.to_str().unwrap();

    // The same study, unsharded and directly.
    let whole = work.path().join("whole");
    let t = Instant::now();
    drumdrive_ok(&[
        "study",
        sc,
        "--out",
        whole.to_str().unwrap(),
        "--backend",
        "cpu",
        "--quiet",
    ]);
    let unsharded = t.elapsed();

    // 1. The array and its summarize job.
    let t = Instant::now();
    let a = work.path().join("a");
    let (array, summarize) = cluster.submit(&scenario, &a);
    cluster.await_empty();
    let tasks = assert_all_completed(&cluster, &array);
    assert_summarized_after(&cluster, &summarize, &tasks, &a);
    assert_same_study(&a, &whole);
    let first = t.elapsed();

    // 2. A finished task requeued: --resume leaves its part and the summary set as they are.
    let t = Instant::now();
    let k = 1;
    let (bytes, mtime) = snapshot(&part(&a, k));
    let summary = snapshot(&a.join("summary.parquet"));
    let log_name = format!("drumdrive-study-{array}_{k}.out");
    let before = log(&a, &log_name);
    let task = format!("{array}_{k}");
    cluster.slurm_ok("scontrol", &["requeue", &task]);
    // A requeued job waits 120 s (its BeginTime); start it now.
    cluster.slurm_ok("scontrol", &["update", &format!("JobId={task}"), "StartTime=now"]);
    let again = poll("the requeued task", || {
        let j = cluster.job(&task);
        (field(&j, "Restarts") == "1" && ended(field(&j, "JobState"))).then_some(j)
    });
    assert_eq!(field(&again, "JobState"), "COMPLETED", "requeued {task}: {again:?}");
    assert_eq!(field(&again, "ExitCode"), "0:0", "requeued {task}: {again:?}");
    let after = log(&a, &log_name);
    let added = after.strip_prefix(before.as_str()).unwrap_or(&after);
    assert!(
        added.contains("complete"),
        "the requeued task's log says nothing of a complete part: {added:?}"
    );
    let (bytes2, mtime2) = snapshot(&part(&a, k));
    assert!(bytes2 == bytes, "the requeued task rewrote its part");
    assert_eq!(mtime2, mtime, "the requeued task touched its part");
    assert!(
        snapshot(&a.join("summary.parquet")) == summary,
        "the requeued task touched summary.parquet"
    );
    let requeue = t.elapsed();

    // 3. A task cancelled while it integrates, then the array resubmitted.
    let t = Instant::now();
    let c = work.path().join("c");
    let (array, summarize) = cluster.submit(&scenario, &c);
    let task = format!("{array}_{k}");
    poll("the task to write its temporary part", || {
        (field(&cluster.job(&task), "JobState") == "RUNNING" && !temps(&c, k).is_empty()).then_some(())
    });
    cluster.slurm_ok("scancel", &[&task]);
    cluster.await_empty();
    let tasks = cluster.tasks(&array);
    assert_eq!(
        field(&tasks[&k], "JobState"),
        "CANCELLED",
        "{task} ran to its end before scancel: {:?}",
        tasks[&k]
    );
    for (j, t) in tasks.iter().filter(|(j, _)| **j != k) {
        assert_eq!(
            (field(t, "JobState"), field(t, "ExitCode")),
            ("COMPLETED", "0:0"),
            "task {j}: {t:?}"
        );
    }
    assert!(!part(&c, k).exists(), "the cancelled task left a part");
    assert_eq!(
        temps(&c, k),
        Vec::<String>::new(),
        "the cancelled task left temporary files"
    );
    let s = cluster.job(&summarize);
    assert_eq!(
        field(&s, "JobState"),
        "CANCELLED",
        "summarize after a cancelled task: {s:?}"
    );
    assert!(
        !c.join("summary.parquet").exists(),
        "summarize ran after a cancelled task"
    );
    assert_eq!(
        log(&c, &format!("drumdrive-summarize-{summarize}.out")),
        "",
        "summarize started"
    );

    let kept: Vec<_> = (0..SHARDS)
        .filter(|j| *j != k)
        .map(|j| (j, snapshot(&part(&c, j))))
        .collect();
    let (array, summarize) = cluster.submit(&scenario, &c);
    cluster.await_empty();
    let tasks = assert_all_completed(&cluster, &array);
    assert_summarized_after(&cluster, &summarize, &tasks, &c);
    for (j, snap) in &kept {
        assert!(
            snapshot(&part(&c, *j)) == *snap,
            "the resubmitted task {j} touched its complete part"
        );
        let l = log(&c, &format!("drumdrive-study-{array}_{j}.out"));
        assert!(
            l.contains("complete") && !l.contains("wrote"),
            "task {array}_{j}: {l:?}"
        );
    }
    let l = log(&c, &format!("drumdrive-study-{array}_{k}.out"));
    assert!(
        l.contains("wrote"),
        "the resubmitted task {array}_{k} wrote no part: {l:?}"
    );
    assert_same_study(&c, &whole);
    let cancel = t.elapsed();

    drop(cluster);
    say(&format!(
        "wall times: Slurm test {:.1} s (cluster up {:.1} s, array + summarize {:.1} s, \
         requeue {:.1} s, cancel + resubmit {:.1} s); the same study unsharded, directly: {:.1} s",
        started.elapsed().as_secs_f64(),
        up.as_secs_f64(),
        first.as_secs_f64(),
        requeue.as_secs_f64(),
        cancel.as_secs_f64(),
        unsharded.as_secs_f64()
    ));
}
