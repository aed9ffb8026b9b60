//! `cedem sweep` end to end (docs/ensembles.md): every run of a small sweep
//! equals the same `cedem run` done alone; the tables and plots; `kill -9`
//! and Ctrl-C in the middle, then the same command, give the table of a
//! sweep never stopped; failed runs stay failed unless `--retry-failed`;
//! a sweep directory is never overwritten; every bad spec of
//! `tests/bad/sweep/` is refused with its message and writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn cedem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cedem"))
        .args(args)
        .current_dir(ROOT)
        .output()
        .expect("the cedem binary runs")
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_cedem"))
        .args(args)
        .current_dir(ROOT)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the cedem binary starts")
}

/// `cedem sweep SPEC --out OUT --dry-run`.
fn dry_run(spec: &Path, out: &Path) -> Output {
    cedem(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--dry-run",
    ])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cedem-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `[set]` of the small sweep: eight cells of the mixture in a 6×6 box for
/// t = 0.05 (they grow and divide), a frame and a checkpoint every 0.01.
const SET: [(&str, &str); 6] = [
    ("run.duration", "0.05"),
    ("initial.count", "8"),
    // Near the division area: the cells touch and divide within the run
    // whatever the scenario file's calibration.
    ("initial.area", "0.95"),
    ("domain.size", "[6, 6]"),
    ("run.output_interval", "0.01"),
    ("run.checkpoint_interval", "0.01"),
];
const FRICTION: [&str; 2] = ["0.0", "20.0"];
const STIFFNESS: [&str; 2] = ["100.0", "250.0"];
const SEEDS: [u64; 2] = [1, 2];

/// Writes a spec into `dir` (created): the mixture, `SET` with `set`
/// replacing or adding entries, seeds and grid as given (TOML lines).
fn write_spec(dir: &Path, set: &[(&str, &str)], seeds: &str, grid: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let scenario = Path::new(ROOT).join("scenarios/mixture.toml");
    let mut text = format!(
        "scenario = \"{}\"\nseeds = {seeds}\n[set]\n",
        scenario.display()
    );
    for (k, v) in SET {
        let v = set.iter().find(|(x, _)| *x == k).map_or(v, |(_, v)| *v);
        text.push_str(&format!("\"{k}\" = {v}\n"));
    }
    for (k, v) in set.iter().filter(|(k, _)| !SET.iter().any(|(x, _)| x == k)) {
        text.push_str(&format!("\"{k}\" = {v}\n"));
    }
    text.push_str(&format!("[grid]\n{grid}"));
    let path = dir.join("spec.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The small sweep's spec: 2 friction values × 2 soft stiffnesses × 2 seeds.
fn small_spec(dir: &Path) -> PathBuf {
    write_spec(
        dir,
        &[],
        "[1, 2]",
        &format!(
            "\"contact.friction\" = [{}]\n\"cell_type.soft.stiffness\" = [{}]\n",
            FRICTION.join(", "),
            STIFFNESS.join(", ")
        ),
    )
}

/// A CSV table: header and rows (quoted fields as RFC 4180 writes them).
#[derive(Debug, Clone, PartialEq)]
struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn parse_csv(text: &str) -> Table {
    let mut records = Vec::new();
    let (mut rec, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => rec.push(std::mem::take(&mut field)),
            (false, '\n') => {
                rec.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut rec));
            }
            (false, c) => field.push(c),
        }
    }
    assert!(
        field.is_empty() && rec.is_empty(),
        "the table ends with a line break"
    );
    let head = records.remove(0);
    for r in &records {
        assert_eq!(r.len(), head.len(), "{r:?}");
    }
    Table {
        head,
        rows: records,
    }
}

fn read_table(path: &Path) -> Table {
    parse_csv(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

impl Table {
    fn col(&self, name: &str) -> usize {
        self.head
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.head))
    }
    fn get(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }
    /// The table less the columns of wall time.
    fn without_wall_times(&self) -> Table {
        let keep: Vec<usize> = (0..self.head.len())
            .filter(|&i| {
                !["wall_seconds", "bead_steps_per_second"].contains(&self.head[i].as_str())
            })
            .collect();
        let pick = |r: &Vec<String>| keep.iter().map(|&i| r[i].clone()).collect();
        Table {
            head: pick(&self.head),
            rows: self.rows.iter().map(pick).collect(),
        }
    }
}

/// The small sweep run once, uninterrupted: its directory, how long it
/// took, and its `sweep.csv` as it was then.
fn reference() -> &'static (PathBuf, Duration, Table) {
    static REF: OnceLock<(PathBuf, Duration, Table)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = scratch("ref");
        let spec = small_spec(&dir);
        let out = dir.join("out");
        let t = Instant::now();
        let o = cedem(&[
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let took = t.elapsed();
        let table = read_table(&out.join("sweep.csv"));
        (out, took, table)
    })
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The name of a run directory, written out as docs/ensembles.md says.
fn run_name(friction: &str, stiffness: &str, seed: u64) -> String {
    let short = |v: &str| v.strip_suffix(".0").unwrap_or(v).to_string();
    format!(
        "contact.friction={}__cell_type.soft.stiffness={}__seed={seed}",
        short(friction),
        short(stiffness)
    )
}

#[test]
fn every_run_of_a_sweep_is_the_cedem_run_done_alone() {
    let (out, _, table) = reference();
    assert_eq!(
        table.head[..6],
        [
            "contact.friction",
            "cell_type.soft.stiffness",
            "seed",
            "status",
            "dir",
            "message"
        ]
    );
    assert!(!table.head.contains(&"resumed_from_step".to_string()));
    assert_eq!(table.rows.len(), 8);
    let alone = scratch("alone");
    let mut k = 0;
    for f in FRICTION {
        for s in STIFFNESS {
            for seed in SEEDS {
                // Grid order, then seed order.
                assert_eq!(
                    table.get(k, "contact.friction").parse::<f64>().unwrap(),
                    f.parse::<f64>().unwrap()
                );
                assert_eq!(
                    table
                        .get(k, "cell_type.soft.stiffness")
                        .parse::<f64>()
                        .unwrap(),
                    s.parse::<f64>().unwrap()
                );
                assert_eq!(table.get(k, "seed"), seed.to_string());
                assert_eq!(table.get(k, "status"), "completed");
                let name = run_name(f, s, seed);
                assert_eq!(table.get(k, "dir"), format!("runs/{name}"));
                // The same run by `cedem run`, alone.
                let dir = alone.join(&name);
                let mut args = vec![
                    "run".to_string(),
                    "scenarios/mixture.toml".into(),
                    "--out".into(),
                    dir.to_str().unwrap().into(),
                    "--quiet".into(),
                    "--seed".into(),
                    seed.to_string(),
                    "--set".into(),
                    format!("contact.friction={f}"),
                    "--set".into(),
                    format!("cell_type.soft.stiffness={s}"),
                ];
                for (key, v) in SET {
                    args.extend(["--set".to_string(), format!("{key}={v}")]);
                }
                let args: Vec<&str> = args.iter().map(String::as_str).collect();
                let o = cedem(&args);
                assert!(o.status.success(), "{}", stderr(&o));
                let mine = summary(&dir);
                let swept = summary(&out.join("runs").join(&name));
                assert_eq!(swept["checksum"], mine["checksum"], "{name}");
                assert_eq!(table.get(k, "checksum"), mine["checksum"].as_str().unwrap());
                assert_eq!(
                    table.get(k, "cells.total"),
                    mine["cells"]["total"].to_string()
                );
                assert_eq!(
                    table.get(k, "cells.soft"),
                    mine["cells"]["soft"].to_string()
                );
                assert_eq!(
                    table.get(k, "mean_area.stiff"),
                    mine["mean_area"]["stiff"].to_string()
                );
                assert_eq!(table.get(k, "coverage"), mine["coverage"].to_string());
                k += 1;
            }
        }
    }
    // The tissue grew: the table is not of initial states.
    assert!((0..8).any(|k| table.get(k, "cells.total").parse::<u64>().unwrap() > 8));
    std::fs::remove_dir_all(&alone).unwrap();
}

#[test]
fn aggregate_plots_report_and_a_rerun_that_runs_nothing() {
    // A sweep of its own: this test rewrites the tables.
    let dir = scratch("report");
    let spec = small_spec(&dir);
    let out = dir.join("out");
    let args = [
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    let o = cedem(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = read_table(&out.join("sweep.csv"));
    let agg = read_table(&out.join("aggregate.csv"));
    assert_eq!(
        agg.head[..3],
        ["contact.friction", "cell_type.soft.stiffness", "runs"]
    );
    assert_eq!(agg.rows.len(), 4);
    for p in 0..4 {
        assert_eq!(agg.get(p, "runs"), "2");
        // Mean and sample standard deviation of the point's two seeds.
        for metric in ["cells.total", "coverage", "mean_area.soft"] {
            let x: Vec<f64> = (2 * p..2 * p + 2)
                .map(|k| table.get(k, metric).parse().unwrap())
                .collect();
            let mean: f64 = agg.get(p, &format!("{metric}.mean")).parse().unwrap();
            let std: f64 = agg.get(p, &format!("{metric}.std")).parse().unwrap();
            assert!(
                (mean - (x[0] + x[1]) / 2.0).abs() <= 1e-12 * mean.abs(),
                "{metric}"
            );
            let sd = (x[0] - x[1]).abs() / 2f64.sqrt();
            assert!(
                (std - sd).abs() <= 1e-9 * sd.max(1e-300),
                "{metric}: {std} vs {sd}"
            );
        }
        assert_eq!(
            agg.get(p, "contact.friction"),
            table.get(2 * p, "contact.friction")
        );
    }
    assert!(!agg.head.iter().any(|h| h.starts_with("wall_seconds")));
    // A plot per metric that varies over the runs.
    for metric in ["coverage", "mean_area.soft", "mean_area.stiff", "max_bond"] {
        let png = std::fs::read(out.join(format!("plots/{metric}.png"))).unwrap();
        assert_eq!(png[..8], *b"\x89PNG\r\n\x1a\n", "{metric}");
        let svg = std::fs::read_to_string(out.join(format!("plots/{metric}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("contact.friction"),
            "{metric}"
        );
    }
    // --report rebuilds the tables and plots from the run directories.
    let (csv, aggregate) = (
        std::fs::read(out.join("sweep.csv")).unwrap(),
        std::fs::read(out.join("aggregate.csv")).unwrap(),
    );
    std::fs::remove_file(out.join("sweep.csv")).unwrap();
    std::fs::remove_file(out.join("aggregate.csv")).unwrap();
    std::fs::remove_dir_all(out.join("plots")).unwrap();
    let o = cedem(&["sweep", "--report", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(out.join("sweep.csv")).unwrap() == csv);
    assert!(std::fs::read(out.join("aggregate.csv")).unwrap() == aggregate);
    assert!(out.join("plots/coverage.svg").is_file());
    assert!(
        !out.join("plots/time.png").exists(),
        "time is 0.05 in every run"
    );
    // The same command again runs nothing: every summary stays as it was.
    let summaries = |out: &Path| -> Vec<Vec<u8>> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(out.join("runs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v.iter()
            .map(|d| std::fs::read(d.join("summary.json")).unwrap())
            .collect()
    };
    let before = summaries(&out);
    let o = cedem(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(summaries(&out) == before);
    assert!(std::fs::read(out.join("sweep.csv")).unwrap() == csv);
    // A grid value more: only its runs run.
    let spec = small_spec(&dir);
    let text = std::fs::read_to_string(&spec)
        .unwrap()
        .replace("[0.0, 20.0]", "[0.0, 20.0, 5.0]");
    std::fs::write(&spec, text).unwrap();
    let o = cedem(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let after = summaries(&out);
    assert_eq!(after.len(), 12);
    let grown = read_table(&out.join("sweep.csv"));
    assert_eq!(grown.rows.len(), 12);
    assert_eq!(
        grown.rows[..8],
        table.rows[..],
        "the old rows are unchanged"
    );
    assert!(grown.get(8, "dir").starts_with("runs/contact.friction=5__"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small deterministic generator for kill delays (its seed is printed).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn kill_9_in_the_middle_then_the_same_command_gives_the_same_table() {
    let (_, took, table) = reference();
    let seed = std::env::var("CEDEM_KILL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
        });
    eprintln!("kill delays from CEDEM_KILL_SEED={seed}");
    let mut rng = Rng(seed);
    let trials = 3;
    let mut mid = 0;
    for trial in 0..trials {
        let dir = scratch(&format!("kill-{trial}"));
        let spec = small_spec(&dir);
        let out = dir.join("out");
        let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
        let jobs = ["1", "2"][trial % 2];
        let mut child = spawn(&["sweep", s, "--out", o, "--jobs", jobs, "--quiet"]);
        let t = Instant::now();
        while !out.join("sweep.csv").exists() && child.try_wait().unwrap().is_none() {
            assert!(t.elapsed() < Duration::from_secs(60));
            std::thread::sleep(Duration::from_millis(1));
        }
        std::thread::sleep(took.mul_f64(0.8 * rng.next()));
        if child.try_wait().unwrap().is_none() {
            mid += 1;
        }
        child.kill().unwrap();
        child.wait().unwrap();
        if trial == 1 {
            // Killed again while going on.
            let mut again = spawn(&["sweep", s, "--out", o, "--quiet"]);
            std::thread::sleep(took.mul_f64(0.5 * rng.next()));
            again.kill().unwrap();
            again.wait().unwrap();
        }
        let r = cedem(&["sweep", s, "--out", o, "--quiet", "--jobs", "2"]);
        assert!(r.status.success(), "trial {trial}: {}", stderr(&r));
        let after = read_table(&out.join("sweep.csv"));
        assert_eq!(
            after.without_wall_times(),
            table.without_wall_times(),
            "trial {trial}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
    eprintln!("kill -9 trials passed: {trials} ({mid} killed in the middle)");
    assert!(mid >= 1, "no kill landed in the middle of the sweep");
}

#[test]
fn ctrl_c_checkpoints_the_running_runs_and_the_same_command_goes_on() {
    let dir = scratch("sigint");
    // Two runs of 3000 steps at once, a checkpoint every 500.
    let spec = write_spec(
        &dir,
        &[("run.duration", "0.3"), ("run.checkpoint_interval", "0.05")],
        "[1]",
        "\"contact.friction\" = [0.0, 20.0]\n",
    );
    let out = dir.join("out");
    let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
    let mut child = spawn(&["sweep", s, "--out", o, "--jobs", "2", "--quiet"]);
    let started = |k: &str| {
        out.join("runs")
            .join(format!("contact.friction={k}__seed=1"))
            .join("checkpoint.ckpt")
    };
    let t = Instant::now();
    while !(started("0").exists() && started("20").exists()) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before the signal"
        );
        assert!(t.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(1));
    }
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    let end = child.wait_with_output().unwrap();
    let err = stderr(&end);
    assert_eq!(end.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted") && err.contains("run the same command again"),
        "{err}"
    );
    let table = read_table(&out.join("sweep.csv"));
    let stopped: Vec<usize> = (0..2)
        .filter(|&k| table.get(k, "status") == "unfinished")
        .collect();
    assert!(!stopped.is_empty(), "no run was stopped: {table:?}");
    if table.head.iter().any(|h| h == "checksum") {
        for &k in &stopped {
            assert_eq!(
                table.get(k, "checksum"),
                "",
                "an unfinished run has no results"
            );
        }
    }
    let r = cedem(&["sweep", s, "--out", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let table = read_table(&out.join("sweep.csv"));
    for &k in &stopped {
        assert_eq!(table.get(k, "status"), "completed");
        let run = out.join(table.get(k, "dir"));
        assert!(
            summary(&run)["resumed_from_step"].is_u64(),
            "{}",
            run.display()
        );
        // The resumed run is the run done in one go.
        let alone = dir.join(format!("alone-{k}"));
        let mut args = vec![
            "run",
            "scenarios/mixture.toml",
            "--out",
            alone.to_str().unwrap(),
            "--quiet",
        ];
        let sets: Vec<String> = [("contact.friction", table.get(k, "contact.friction"))]
            .into_iter()
            .chain(SET.iter().map(|&(key, v)| (key, v)))
            .map(|(key, v)| match key {
                "run.duration" => "run.duration=0.3".to_string(),
                "run.checkpoint_interval" => "run.checkpoint_interval=0.05".to_string(),
                _ => format!("{key}={v}"),
            })
            .collect();
        for x in &sets {
            args.extend(["--set", x.as_str()]);
        }
        let a = cedem(&args);
        assert!(a.status.success(), "{}", stderr(&a));
        assert_eq!(
            summary(&alone)["checksum"].as_str().unwrap(),
            table.get(k, "checksum")
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn failed_runs_stay_failed_unless_retry_failed() {
    let dir = scratch("failed");
    // run.dt = 0.004 blows up within a few steps; 0.0001 does not.
    let spec = write_spec(
        &dir,
        &[
            ("run.output_interval", "0.008"),
            ("run.checkpoint_interval", "0.016"),
        ],
        "[1]",
        "\"run.dt\" = [0.0001, 0.004]\n",
    );
    let out = dir.join("out");
    let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
    let blown = out.join("runs/run.dt=4e-3__seed=1");
    let good = out.join("runs/run.dt=1e-4__seed=1");
    let r = cedem(&["sweep", s, "--out", o, "--quiet"]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("failed: runs/run.dt=4e-3__seed=1: numerical blow-up"),
        "{err}"
    );
    assert!(err.contains("--retry-failed"), "{err}");
    let table = read_table(&out.join("sweep.csv"));
    assert_eq!(table.get(0, "status"), "completed");
    assert_eq!(table.get(1, "status"), "blew_up");
    assert!(table.get(1, "message").contains("Reduce run.dt"));
    assert_eq!(table.get(1, "checksum"), "");
    // Left failed: the run is not run again.
    std::fs::remove_file(blown.join("final.png")).unwrap();
    let r = cedem(&["sweep", s, "--out", o, "--quiet"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(!blown.join("final.png").exists(), "a failed run ran again");
    // --retry-failed runs it again (and it blows up again).
    let r = cedem(&["sweep", s, "--out", o, "--quiet", "--retry-failed"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        blown.join("final.png").exists(),
        "--retry-failed did not run it"
    );
    // A run stopped by an error (error.txt) is failed too, and resumes from
    // its checkpoint on --retry-failed.
    // (As an error leaves it: a checkpoint, no summary.)
    std::fs::remove_file(good.join("summary.json")).unwrap();
    std::fs::write(
        good.join("error.txt"),
        "cannot write: no space left on device\n",
    )
    .unwrap();
    let r = cedem(&["sweep", s, "--out", o, "--quiet"]);
    assert_eq!(r.status.code(), Some(1));
    let table = read_table(&out.join("sweep.csv"));
    assert_eq!(table.get(0, "status"), "failed");
    assert_eq!(
        table.get(0, "message"),
        "cannot write: no space left on device"
    );
    let r = cedem(&["sweep", s, "--out", o, "--quiet", "--retry-failed"]);
    assert_eq!(r.status.code(), Some(1), "the blow-up stays");
    let table = read_table(&out.join("sweep.csv"));
    assert_eq!(table.get(0, "status"), "completed");
    assert!(!good.join("error.txt").exists());
    assert!(summary(&good)["resumed_from_step"].is_u64());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sweep_directory_is_never_overwritten() {
    let dir = scratch("never");
    let spec = write_spec(&dir, &[], "[1]", "\"contact.friction\" = [0.0]\n");
    let out = dir.join("out");
    let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
    // A directory of other files.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let r = cedem(&["sweep", s, "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("holds files that are not a sweep's"),
        "{}",
        stderr(&r)
    );
    let names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["notes.txt"], "nothing written");
    std::fs::remove_dir_all(&out).unwrap();
    // A finished sweep, then the spec changes what its run holds.
    let r = cedem(&["sweep", s, "--out", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let csv = std::fs::read(out.join("sweep.csv")).unwrap();
    let copy = std::fs::read(out.join("sweep.toml")).unwrap();
    let changed = std::fs::read_to_string(&spec)
        .unwrap()
        .replace("\"run.duration\" = 0.05", "\"run.duration\" = 0.06");
    std::fs::write(&spec, changed).unwrap();
    let r = cedem(&["sweep", s, "--out", o]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a run of another scenario")
            && err.contains("`run.duration` is 0.05 there, 0.06 now"),
        "{err}"
    );
    assert!(std::fs::read(out.join("sweep.csv")).unwrap() == csv);
    assert!(std::fs::read(out.join("sweep.toml")).unwrap() == copy);
    // Another process running a sweep in it.
    let lock = std::fs::File::open(out.join("sweep.lock")).unwrap();
    lock.try_lock().unwrap();
    let r = cedem(&["sweep", "--report", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("is running a sweep in"),
        "{}",
        stderr(&r)
    );
    drop(lock);
    let r = cedem(&["sweep", "--report", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One case of `tests/bad/sweep/`: its error and hint, from its header.
fn bad_cases() -> Vec<(PathBuf, String, Option<String>)> {
    let dir = Path::new(ROOT).join("tests/bad/sweep");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let text = std::fs::read_to_string(&f).unwrap();
            let line = |p: &str| {
                text.lines()
                    .find_map(|l| l.strip_prefix(p))
                    .map(|s| s.trim().to_string())
            };
            let error =
                line("# error: ").unwrap_or_else(|| panic!("{}: no `# error:` line", f.display()));
            (f.clone(), error, line("# help: "))
        })
        .collect()
}

/// The report as one line: miette's frame characters and line wrapping removed.
fn flatten(s: &str) -> String {
    s.split_whitespace()
        .filter(|w| *w != "│" && *w != "×")
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn every_bad_spec_gives_status_2_with_file_line_and_key_and_writes_nothing() {
    let cases = bad_cases();
    assert!(cases.len() >= 15, "only {} bad specs", cases.len());
    let work = scratch("bad");
    std::fs::create_dir_all(&work).unwrap();
    for (k, (file, error, help)) in cases.iter().enumerate() {
        let name = file.file_name().unwrap().to_str().unwrap();
        assert!(
            error.starts_with(&format!("{name}:")),
            "{name}: the expected error names another file"
        );
        let out = work.join(format!("out-{k}"));
        let rel = format!("tests/bad/sweep/{name}");
        for dry in [false, true] {
            let mut args = vec!["sweep", rel.as_str(), "--out", out.to_str().unwrap()];
            if dry {
                args.push("--dry-run");
            }
            let r = cedem(&args);
            let err = stderr(&r);
            assert_eq!(r.status.code(), Some(2), "{name}: {err}");
            let flat = flatten(&err);
            assert!(
                flat.contains(error.as_str()),
                "{name}: expected\n  {error}\ngot\n{err}"
            );
            if let Some(h) = help {
                assert!(
                    flat.contains(&format!("help: {h}")),
                    "{name}: expected the hint {h}, got\n{err}"
                );
            }
            assert!(!out.exists(), "{name}: wrote {}", out.display());
        }
    }
    eprintln!("bad sweep specs refused: {}", cases.len());
    std::fs::remove_dir_all(&work).unwrap();
}

#[test]
fn the_example_spec_checks_and_lists_its_runs() {
    let out = scratch("example");
    let r = dry_run(Path::new("examples/mixture_sweep.toml"), &out);
    assert!(r.status.success(), "{}", stderr(&r));
    let listing = String::from_utf8_lossy(&r.stdout);
    let lines: Vec<&str> = listing.lines().collect();
    assert_eq!(lines.len(), 20, "{listing}");
    assert!(lines[0].contains("runs/contact.friction=0__cell_type.soft.stiffness=100__seed=1: pending: --set run.duration=0.5"), "{}", lines[0]);
    assert!(
        lines[19].contains("contact.friction=20__cell_type.soft.stiffness=250__seed=5"),
        "{}",
        lines[19]
    );
    assert!(!out.exists(), "a dry run wrote {}", out.display());
}

/// Every sweep spec of `studies/` (the files with a `scenario` key; the others
/// are growth-study files, read by `studies/growth_study.py`) still resolves:
/// its keys and values are checked as a sweep checks them before it starts,
/// so a key renamed or a value refused breaks this test, not a study.
#[test]
fn every_sweep_spec_of_the_studies_checks() {
    let mut checked = Vec::new();
    let mut dir: Vec<_> = std::fs::read_dir("studies")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    dir.sort();
    for spec in dir {
        let text = std::fs::read_to_string(&spec).unwrap();
        let table: toml::Table = text
            .parse()
            .unwrap_or_else(|e| panic!("{}: {e}", spec.display()));
        if !table.contains_key("scenario") {
            continue;
        }
        let out = scratch(&format!(
            "study-{}",
            spec.file_stem().unwrap().to_string_lossy()
        ));
        let r = dry_run(&spec, &out);
        assert!(r.status.success(), "{}: {}", spec.display(), stderr(&r));
        assert!(!out.exists(), "a dry run wrote {}", out.display());
        checked.push(spec);
    }
    assert!(
        checked.iter().any(|p| p.ends_with("phase-diagram.toml")),
        "found {checked:?}"
    );
    eprintln!("study sweep specs checked: {}", checked.len());
}
