//! Reliability (docs/reliability.md): checkpoints that resume bit for bit,
//! `kill -9` / SIGINT / SIGTERM / a full disk / a power cut after any file
//! operation survived, an existing run never overwritten silently, one
//! process per run directory, a hand-edited scenario refused on resume,
//! the readers taking the whole frames of a cut trajectory, blow-ups that
//! save the last good state, refused checkpoints, every bad input of
//! `tests/bad/` refused, identical bits at 1, 2 and 4 threads and on every
//! SIMD level.

use cedem::checkpoint::{self, Schedule, Status};
use cedem::config::{DomainKind, Scenario};
use cedem::output::gsd_read;
use cedem::output::tables;
use cedem::simulation::Simulation;
use hoomd_gsd::file_layer::{GsdFile, Mode};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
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

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cedem-rel-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A small growing mixture: divisions, friction, noise, frequent frames and
/// checkpoints; about a second of work.
const SMALL: [&str; 16] = [
    "--set",
    "run.duration=0.3",
    "--set",
    "run.output_interval=0.01",
    "--set",
    "run.checkpoint_interval=0.015",
    "--set",
    "division.interval=0.01",
    "--set",
    "initial.count=16",
    "--set",
    "domain.size=[8,8]",
    "--set",
    "contact.friction=5",
    "--set",
    "mechanics.noise_temperature=0.0001",
];

/// `cedem run` of the one-cell filament scenario into `out`, with
/// `--set` of each of `sets`; asserts that it succeeds.
fn run_filament(out: &str, sets: &[&str]) {
    let mut args = vec![
        "run",
        "scenarios/filament-parallel.toml",
        "--out",
        out,
        "--quiet",
    ];
    for s in sets {
        args.extend_from_slice(&["--set", s]);
    }
    let r = cedem(&args);
    assert!(r.status.success(), "{}", stderr(&r));
}

fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["run", "scenarios/mixture.toml", "--out", out, "--quiet"];
    v.extend_from_slice(&SMALL);
    v.extend_from_slice(extra);
    v
}

/// The reference: the small run done in one go (`extra`: more arguments).
fn reference(name: &str, extra: &[&str]) -> (PathBuf, Duration) {
    let out = scratch(name);
    let t = Instant::now();
    let mut args = vec!["--threads", "2"];
    args.extend_from_slice(extra);
    let o = cedem(&run_args(out.to_str().unwrap(), &args));
    assert!(o.status.success(), "{}", stderr(&o));
    (out, t.elapsed())
}

/// Every frame of a trajectory, chunk by chunk (name, type, shape, bytes).
fn frames(path: &Path) -> Vec<Vec<gsd_read::Chunk>> {
    // hoomd-gsd (what Python's gsd and OVITO read alike) opens it too.
    let g = GsdFile::open(path, Mode::Read).expect("hoomd-gsd opens the trajectory");
    let r = gsd_read::open(path).unwrap();
    assert!(r.is_clean(), "{}: index not clean", path.display());
    assert_eq!(g.n_frames(), r.whole_frames(), "{}", path.display());
    (0..r.whole_frames()).map(|f| r.frame(f).unwrap()).collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The names and bytes of the files in `dir`, sorted.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

/// The outputs that must be bit-identical: final state checksum,
/// `cells.csv`, `timeseries.csv`, `cell_frames.csv`, every trajectory frame
/// and, when the runs wrote one, every file of the VTK series.
fn assert_same_run(a: &Path, b: &Path) {
    let (sa, sb) = (summary(a), summary(b));
    assert_eq!(
        sa["checksum"],
        sb["checksum"],
        "{} vs {}",
        a.display(),
        b.display()
    );
    assert_eq!(sa["steps"], sb["steps"]);
    assert_eq!(sa["divisions"], sb["divisions"]);
    assert_eq!(sa["neighbour_rebuilds"], sb["neighbour_rebuilds"]);
    for f in ["cells.csv", "timeseries.csv", "cell_frames.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs: {} vs {}", a.display(), b.display());
    }
    let (fa, fb) = (
        frames(&a.join("trajectory.gsd")),
        frames(&b.join("trajectory.gsd")),
    );
    assert_eq!(fa.len(), fb.len(), "frame counts");
    for (k, (x, y)) in fa.iter().zip(&fb).enumerate() {
        assert!(x == y, "trajectory frame {k} differs");
    }
    let (va, vb) = (a.join("vtk"), b.join("vtk"));
    assert_eq!(
        va.exists(),
        vb.exists(),
        "{} vs {}",
        va.display(),
        vb.display()
    );
    if va.exists() {
        let (xa, xb) = (files(&va), files(&vb));
        let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&xa), names(&xb), "VTK files");
        for ((name, x), (_, y)) in xa.iter().zip(&xb) {
            assert!(x == y, "vtk/{name} differs");
        }
    }
}

/// Waits until `path` exists (or the child ends).
fn wait_for(path: &Path, child: &mut Child) {
    let t = Instant::now();
    while !path.exists() {
        if child.try_wait().unwrap().is_some() {
            return;
        }
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "no {}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A small deterministic generator for kill delays; its seed is printed so
/// that a failing trial can be rerun (`CEDEM_KILL_SEED`).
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

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig}");
}

#[test]
fn kill_9_at_random_moments_then_resume_equals_the_uninterrupted_run() {
    // With the VTK series, which the resumed runs must continue alike.
    let (reference, took) = reference("kill-ref", &["--vtk"]);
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
    let trials = 6;
    let (mut mid_run, mut during_resume) = (0, 0);
    for trial in 0..trials {
        let out = scratch(&format!("kill-{trial}"));
        let o = out.to_str().unwrap();
        // Alternate thread counts: the result does not depend on them.
        let threads = ["1", "2", "4"][trial % 3];
        let mut child = spawn(&run_args(o, &["--threads", threads, "--vtk"]));
        wait_for(&out.join(checkpoint::FILE_NAME), &mut child);
        std::thread::sleep(took.mul_f64(0.9 * rng.next()));
        if child.try_wait().unwrap().is_none() {
            mid_run += 1;
        }
        child.kill().unwrap();
        child.wait().unwrap();
        if trial % 2 == 1 {
            // Kill the resumed run too.
            let mut again = spawn(&["resume", o, "--quiet", "--threads", "2"]);
            std::thread::sleep(took.mul_f64(0.5 * rng.next()));
            if again.try_wait().unwrap().is_none() {
                during_resume += 1;
            }
            again.kill().unwrap();
            again.wait().unwrap();
        }
        let r = cedem(&["resume", o, "--quiet", "--threads", threads]);
        assert!(
            r.status.success(),
            "trial {trial}: resume failed: {}",
            stderr(&r)
        );
        assert_same_run(&reference, &out);
        std::fs::remove_dir_all(&out).unwrap();
    }
    eprintln!(
        "kill/resume trials passed: {trials} ({mid_run} killed mid-run, {during_resume} killed again while resuming)"
    );
    assert!(mid_run >= 1, "no kill landed during a run");
    std::fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn sigint_and_sigterm_write_a_checkpoint_and_say_how_to_resume() {
    let (reference, took) = reference("sig-ref", &[]);
    for sig in ["-INT", "-TERM"] {
        let out = scratch(&format!("sig{sig}"));
        let o = out.to_str().unwrap();
        let mut child = spawn(&run_args(o, &["--threads", "2"]));
        wait_for(&out.join(checkpoint::FILE_NAME), &mut child);
        std::thread::sleep(took.mul_f64(0.3));
        signal(&child, sig);
        let done = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&done.stderr).to_string();
        if done.status.success() {
            // The run ended before the signal: nothing to test this time.
            eprintln!("{sig}: the run finished before the signal");
        } else {
            assert_eq!(done.status.code(), Some(130), "{sig}: {err}");
            assert!(err.contains(&format!("cedem resume {o}")), "{sig}: {err}");
            assert_eq!(summary(&out)["status"], "interrupted");
            let ck = checkpoint::read(&out.join(checkpoint::FILE_NAME)).unwrap();
            assert_eq!(ck.status, Status::Interrupted);
            assert_eq!(summary(&out)["steps"], ck.tissue.step);
        }
        let r = cedem(&["resume", o, "--quiet"]);
        assert!(r.status.success(), "{}", stderr(&r));
        assert_same_run(&reference, &out);
        std::fs::remove_dir_all(&out).unwrap();
    }
    std::fs::remove_dir_all(&reference).unwrap();
}

/// Resuming in process from a checkpoint taken after every kind of step (a
/// division check, a full or a partial neighbour-list rebuild, an ordinary step) gives the
/// bits of the uninterrupted run, in a periodic, an open and a walled
/// domain; restoring the list from the current positions instead of the
/// saved ones does not (the control that shows the test can fail).
#[test]
fn resume_in_process_is_bit_identical_after_any_step() {
    // A packed lattice just below the division area: many contacts per
    // bead (so the order of a row matters) and divisions early.
    let mut base = Scenario::default();
    base.domain.size = [6.0, 6.0];
    base.initial.kind = cedem::config::InitialKind::ClusterInMatrix;
    base.initial.inclusion_radius = 1.5;
    base.initial.area = 0.9;
    base.contact.friction = 10.0;
    base.mechanics.noise_temperature = 1e-4;
    base.division.interval = 0.005;
    base.run.duration = 0.05;
    let (mut controls_differ, mut points, mut partials) = (0, 0, 0);
    for kind in [DomainKind::Periodic, DomainKind::Open, DomainKind::Walls] {
        let mut s = base.clone();
        s.domain.kind = kind;
        let mut whole = Simulation::new(s.clone()).unwrap();
        let (mut rebuild_steps, mut partial_steps) = (Vec::new(), Vec::new());
        while whole.tissue.step < whole.total_steps {
            let before = whole.neighbours.rebuilds;
            let partial = whole.neighbours.partial_rebuilds;
            whole.step().unwrap();
            if whole.neighbours.partial_rebuilds != partial {
                partial_steps.push(whole.tissue.step);
            } else if whole.neighbours.rebuilds != before {
                rebuild_steps.push(whole.tissue.step);
            }
        }
        partials += partial_steps.len();
        assert!(
            whole.stats.divisions > 0,
            "{kind:?}: the test needs divisions"
        );
        let want = (whole.tissue.checksum(), whole.neighbours.rebuilds);
        let spo = whole.steps_per_output;
        let mut stops = vec![1, 50, 137, 250, 499, whole.total_steps - 1];
        stops.extend(rebuild_steps.iter().take(3));
        // After partial rebuilds too: the list is then the full build's on
        // reference positions that are not all of one step.
        stops.extend(partial_steps.iter().take(3));
        stops.extend(partial_steps.last());
        for stop in stops {
            let mut sim = Simulation::new(s.clone()).unwrap();
            while sim.tissue.step < stop {
                sim.step().unwrap();
            }
            let frames = sim.tissue.step / spo + 1;
            let schedule = Schedule {
                frames,
                last_frame_step: (frames - 1) * spo,
                confluence_time: None,
            };
            let mut series = tables::timeseries_header(&sim.model);
            for _ in 0..frames {
                series.push_str("row\n");
            }
            let bytes = checkpoint::encode(&sim, Status::Running, &schedule, &series).unwrap();
            let ck = checkpoint::decode(&bytes).unwrap();
            assert_eq!(ck.schedule, schedule);
            let mut back = ck.simulation();
            assert_eq!(back.tissue.checksum(), sim.tissue.checksum());
            for i in 0..sim.tissue.n_beads() {
                assert_eq!(back.neighbours.of(i), sim.neighbours.of(i), "row {i}");
            }
            // Control: the list rebuilt from the current positions.
            let mut control = ck.simulation();
            let mut state = control.neighbours.build_state();
            state.reference = control.tissue.pos.clone();
            let rule = control.pair_rule();
            let t = &control.tissue;
            control
                .neighbours
                .restore(&state, &t.bead_cell, &t.rings, &control.model.domain, rule);
            while control.tissue.step < control.total_steps {
                control.step().unwrap();
            }
            if control.tissue.checksum() != want.0 {
                controls_differ += 1;
            }
            while back.tissue.step < back.total_steps {
                back.step().unwrap();
            }
            assert_eq!(
                (back.tissue.checksum(), back.neighbours.rebuilds),
                want,
                "{kind:?}: resumed after step {stop}"
            );
            points += 1;
        }
    }
    eprintln!(
        "resumes in process: {points} bit-identical; {controls_differ} sloppy-list controls differed; \
         {partials} partial rebuilds"
    );
    assert!(partials > 0, "the runs need partial rebuilds");
    assert!(
        controls_differ > 0,
        "restoring the list from the current positions never changed the result: \
         the test could not tell an exact restore from a sloppy one"
    );
}

#[test]
fn a_full_disk_stops_the_run_and_keeps_the_checkpoint_and_whole_frames() {
    let (reference, _) = reference("disk-ref", &["--vtk"]);
    let out = scratch("disk");
    std::fs::create_dir_all(&out).unwrap();
    let o = out.join("run");
    let os = o.to_str().unwrap();
    // A size-limited file: no file of the run may exceed 600 KiB (the
    // trajectory reaches that after about a dozen frames, a checkpoint never).
    // SIGXFSZ is ignored so that the write fails with EFBIG instead.
    let mut cmd = format!(
        "trap '' XFSZ; ulimit -f 1200; exec '{}'",
        env!("CARGO_BIN_EXE_cedem")
    );
    for a in run_args(os, &["--threads", "2", "--vtk"]) {
        cmd.push_str(&format!(" '{a}'"));
    }
    let r = Command::new("sh")
        .args(["-c", &cmd])
        .current_dir(ROOT)
        .output()
        .unwrap();
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("File too large") || err.contains("No space left"),
        "{err}"
    );
    assert!(err.contains(&format!("cedem resume {os}")), "{err}");
    // The last checkpoint reads, the trajectory opens and holds every frame
    // the checkpoint counts, whole.
    let ck = checkpoint::read(&o.join(checkpoint::FILE_NAME)).unwrap();
    assert!(
        ck.schedule.frames > 1,
        "the run stopped before its first frames"
    );
    let g = GsdFile::open(o.join("trajectory.gsd"), Mode::Read).unwrap();
    assert!(g.n_frames() >= ck.schedule.frames);
    let tr = gsd_read::open(&o.join("trajectory.gsd")).unwrap();
    assert!(tr.whole_frames() >= ck.schedule.frames);
    for f in 0..tr.whole_frames() {
        assert_eq!(
            tr.frame(f).unwrap().len(),
            gsd_read::LAYOUT.len(),
            "frame {f}"
        );
    }
    drop(g);
    // With room again, resuming finishes the run as if nothing happened.
    let r = cedem(&["resume", os, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_same_run(&reference, &o);
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn an_existing_run_is_refused_naming_force_and_resume() {
    let out = scratch("exists");
    let o = out.to_str().unwrap();
    let args = [
        "run",
        "scenarios/filament-parallel.toml",
        "--out",
        o,
        "--set",
        "run.duration=0.002",
    ];
    assert!(cedem(&args).status.success());
    let before = std::fs::read(out.join("trajectory.gsd")).unwrap();
    let r = cedem(&args);
    assert_eq!(r.status.code(), Some(1));
    let err = stderr(&r);
    assert!(err.contains("--force"), "{err}");
    assert!(err.contains(&format!("cedem resume {o}")), "{err}");
    assert_eq!(std::fs::read(out.join("trajectory.gsd")).unwrap(), before);
    // A directory holding only a checkpoint is a run too.
    for f in ["summary.json", "trajectory.gsd", "scenario.toml"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    let r = cedem(&args);
    assert!(stderr(&r).contains("checkpoint.ckpt"), "{}", stderr(&r));
    // --force starts afresh and removes the stale checkpoint first.
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(cedem(&forced).status.success());
    // Resume of nothing: refused as bad input.
    let r = cedem(&["resume", "no/such/run"]);
    assert_eq!(r.status.code(), Some(2));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_blow_up_names_dt_and_a_stiffness_and_saves_the_last_good_state() {
    let out = scratch("blowup");
    let o = out.to_str().unwrap();
    // dt·sqrt(k_R/m) far above 0.2.
    let r = cedem(&[
        "run",
        "scenarios/mixture.toml",
        "--out",
        o,
        "--set",
        "initial.count=16",
        "--set",
        "domain.size=[8,8]",
        "--set",
        "run.dt=0.0008",
        "--set",
        "run.output_interval=0.008",
        "--set",
        "run.checkpoint_interval=0.016",
        "--set",
        "contact.repulsion_stiffness=100000",
    ]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(3), "{err}");
    assert!(err.contains("run.dt"), "{err}");
    assert!(err.contains("repulsion_stiffness"), "{err}");
    assert!(err.contains("blowup.ckpt"), "{err}");
    let ck = checkpoint::read(&out.join(checkpoint::BLOWUP_FILE_NAME)).unwrap();
    assert_eq!(ck.status, Status::BlewUp);
    let step = ck.tissue.step;
    eprintln!("blew up after step {step}");
    // It is exactly the state after the last good step of the same run.
    let mut s = ck.scenario.clone();
    s.run.duration = step as f64 * s.run.dt;
    let mut sim = Simulation::new(s).unwrap();
    while sim.tissue.step < step {
        sim.step().unwrap();
    }
    assert_eq!(sim.tissue.checksum(), ck.tissue.checksum());
    // The trajectory ends with that state.
    let tr = gsd_read::open(&out.join("trajectory.gsd")).unwrap();
    assert_eq!(tr.step(tr.whole_frames() - 1).unwrap(), Some(step));
    assert_eq!(summary(&out)["status"], "blew_up");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn truncated_corrupted_and_other_version_checkpoints_are_refused() {
    let out = scratch("refuse");
    let o = out.to_str().unwrap();
    run_filament(o, &["run.duration=0.01", "run.output_interval=0.002"]);
    let path = out.join(checkpoint::FILE_NAME);
    let good = std::fs::read(&path).unwrap();
    let outputs = |d: &Path| {
        [
            "trajectory.gsd",
            "timeseries.csv",
            "cells.csv",
            "summary.json",
        ]
        .map(|f| std::fs::read(d.join(f)).unwrap())
    };
    let before = outputs(&out);
    let payload = checkpoint::unseal(&good).unwrap().1.to_vec();
    let mut cases: Vec<(String, Vec<u8>, &str)> = vec![
        ("empty".into(), vec![], "truncated"),
        (
            "other file".into(),
            b"[run]\nseed = 1\n".to_vec(),
            "not a cedem checkpoint",
        ),
        (
            "older format".into(),
            checkpoint::seal(checkpoint::OLDEST_READABLE - 1, &payload),
            "no longer reads",
        ),
        (
            "newer format".into(),
            checkpoint::seal(checkpoint::FORMAT_VERSION + 1, &payload),
            "newer cedem",
        ),
    ];
    for cut in [10, 24, good.len() / 2, good.len() - 1] {
        cases.push((format!("cut at {cut}"), good[..cut].to_vec(), "truncated"));
    }
    for at in [30, good.len() / 3, good.len() - 20] {
        let mut b = good.clone();
        b[at] ^= 0x04;
        cases.push((format!("bit flip at {at}"), b, "checksum"));
    }
    for (name, bytes, needle) in &cases {
        std::fs::write(&path, bytes).unwrap();
        let r = cedem(&["resume", o, "--quiet"]);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: no `{needle}` in: {err}");
        assert!(outputs(&out) == before, "{name}: outputs changed");
    }
    eprintln!("refused checkpoints: {}", cases.len());
    // The good one resumes (a finished run: the final outputs are rewritten alike).
    std::fs::write(&path, &good).unwrap();
    let r = cedem(&["resume", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let after = outputs(&out);
    assert!(after[..3] == before[..3]);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_torn_trajectory_index_keeps_its_whole_frames() {
    let out = scratch("torn");
    let o = out.to_str().unwrap();
    run_filament(o, &["run.duration=0.01", "run.output_interval=0.002"]);
    let path = out.join("trajectory.gsd");
    let whole = gsd_read::open(&path).unwrap().whole_frames();
    assert_eq!(whole, 6);
    // Tear the index: half an entry after the last one, as a write cut by
    // a crash would leave it.
    let mut bytes = std::fs::read(&path).unwrap();
    let index_at = u64::from_ne_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let used = (0..)
        .take_while(|k| {
            let e = index_at + 32 * k;
            u64::from_ne_bytes(bytes[e + 16..e + 24].try_into().unwrap()) != 0
        })
        .count();
    let e = index_at + 32 * used;
    bytes[e..e + 8].copy_from_slice(&6u64.to_ne_bytes());
    let near_end = bytes.len() as u64 - 8;
    bytes[e + 16..e + 24].copy_from_slice(&near_end.to_ne_bytes());
    std::fs::write(&path, &bytes).unwrap();
    // (hoomd-gsd 1.4 refuses such a file as a whole: CorruptIndexEntry.)
    let r = gsd_read::open(&path).unwrap();
    assert!(!r.is_clean());
    assert_eq!(r.whole_frames(), 6);
    drop(r);
    checkpoint::trajectory::truncate(&path, 4, 60).unwrap();
    // In place: the file keeps its length, the index its four whole frames.
    assert_eq!(std::fs::metadata(&path).unwrap().len(), bytes.len() as u64);
    let r = gsd_read::open(&path).unwrap();
    assert!(r.is_clean());
    assert_eq!(r.whole_frames(), 4);
    let g = GsdFile::open(&path, Mode::Read).unwrap();
    assert_eq!(g.n_frames(), 4);
    drop(g);
    // Nothing left to drop: a second call changes nothing.
    let before = std::fs::read(&path).unwrap();
    checkpoint::trajectory::truncate(&path, 4, 60).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), before);
    // Asking for more frames than are whole, or a frame at another step, is refused.
    assert!(checkpoint::trajectory::truncate(&path, 5, 100).is_err());
    assert!(checkpoint::trajectory::truncate(&path, 3, 41).is_err());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn same_seed_same_bits_at_1_2_4_threads_and_other_seeds_differ() {
    let mut dirs = Vec::new();
    for threads in ["1", "2", "4"] {
        let out = scratch(&format!("threads-{threads}"));
        let o = out.to_str().unwrap().to_string();
        let r = cedem(&run_args(
            &o,
            &["--threads", threads, "--set", "run.duration=0.1"],
        ));
        assert!(r.status.success(), "{}", stderr(&r));
        dirs.push(out);
    }
    assert!(summary(&dirs[0])["divisions"].as_u64().unwrap() > 0);
    assert_same_run(&dirs[0], &dirs[1]);
    assert_same_run(&dirs[0], &dirs[2]);
    let out = scratch("seed-2");
    let o = out.to_str().unwrap().to_string();
    let r = cedem(&run_args(&o, &["--set", "run.duration=0.1", "--seed", "2"]));
    assert!(r.status.success(), "{}", stderr(&r));
    assert_ne!(summary(&out)["checksum"], summary(&dirs[0])["checksum"]);
    for d in dirs.iter().chain([&out]) {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Compares the final checksum with a run by another build of cedem (e.g.
/// `CEDEM_OTHER_BINARY=target/release/cedem cargo test -- --ignored`).
#[test]
#[ignore = "needs CEDEM_OTHER_BINARY, another build of cedem"]
fn another_build_gives_the_same_bits() {
    let other = std::env::var("CEDEM_OTHER_BINARY").expect("set CEDEM_OTHER_BINARY");
    let a = scratch("build-a");
    let b = scratch("build-b");
    let (ao, bo) = (a.to_str().unwrap(), b.to_str().unwrap());
    assert!(cedem(&run_args(ao, &[])).status.success());
    let r = Command::new(other)
        .args(run_args(bo, &[]))
        .current_dir(ROOT)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", stderr(&r));
    assert_same_run(&a, &b);
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

/// One case of `tests/bad/`: the file, its `--set` arguments and the error
/// it must give, from its header comments.
struct BadCase {
    file: PathBuf,
    set: Vec<String>,
    error: String,
}

fn bad_cases() -> Vec<BadCase> {
    let dir = Path::new(ROOT).join("tests/bad");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|file| {
            let text = std::fs::read_to_string(&file).unwrap();
            let mut error = None;
            let mut set = Vec::new();
            for line in text.lines() {
                if let Some(e) = line.strip_prefix("# error: ") {
                    error = Some(e.trim().to_string());
                }
                if let Some(s) = line.strip_prefix("# set: ")
                    && s.trim() != "(none)"
                {
                    set.extend(s.split_whitespace().map(str::to_string));
                }
            }
            BadCase {
                error: error.unwrap_or_else(|| panic!("{}: no `# error:` line", file.display())),
                file,
                set,
            }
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
fn every_bad_input_gives_status_2_with_file_line_and_key_and_writes_nothing() {
    let cases = bad_cases();
    assert!(cases.len() >= 30, "only {} bad inputs", cases.len());
    let work = scratch("bad");
    std::fs::create_dir_all(&work).unwrap();
    for (k, c) in cases.iter().enumerate() {
        let name = c.file.file_name().unwrap().to_str().unwrap();
        // Where: the file and line, or the --set argument at fault.
        let located = c.error.starts_with("--set ")
            || c.error
                .strip_prefix(name)
                .and_then(|r| r.strip_prefix(':'))
                .is_some_and(|r| r.starts_with(|ch: char| ch.is_ascii_digit()));
        assert!(
            located,
            "{name}: the expected error names no place: {}",
            c.error
        );
        let out = work.join(format!("out-{k}"));
        let rel = format!("tests/bad/{name}");
        for cmd in ["run", "check"] {
            let mut args = vec![cmd, rel.as_str()];
            if cmd == "run" {
                args.extend(["--out", out.to_str().unwrap()]);
            }
            for s in &c.set {
                args.extend(["--set", s.as_str()]);
            }
            let r = cedem(&args);
            let err = stderr(&r);
            assert_eq!(r.status.code(), Some(2), "{cmd} {name}: {err}");
            assert!(
                flatten(&err).contains(&c.error),
                "{cmd} {name}: expected\n  {}\ngot\n{err}",
                c.error
            );
            assert!(!out.exists(), "{name}: wrote {}", out.display());
        }
    }
    eprintln!("bad inputs refused: {}", cases.len());
    std::fs::remove_dir_all(&work).unwrap();
}

/// A stop that lands between frames saves the state it stops at with that
/// state's contact forces and end-of-step velocities, although the steps
/// between frames skip the contacts and, with friction, leave their closing
/// kick to the next step: the checkpoint holds the bits of a run that
/// records every step (with and without friction).
#[test]
fn a_stop_between_frames_saves_the_contacts_and_velocities_of_its_state() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    for scenario in ["scenarios/mixture.toml", "scenarios/mixture-friction.toml"] {
        let out = scratch("stop-contacts");
        let s = cedem::config::load_file(
            &Path::new(ROOT).join(scenario),
            &[
                "domain.size=[6.0,6.0]".into(),
                "initial.count=8".into(),
                "run.duration=1000".into(),
                "run.output_interval=500".into(),
                "run.checkpoint_interval=0".into(),
            ],
        )
        .unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let opts = cedem::runner::RunOptions {
            out: out.clone(),
            force: false,
            threads: 2,
            progress: false,
            stop: stop.clone(),
            vtk: false,
        };
        let signal = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(300));
                stop.store(true, Ordering::Relaxed);
            })
        };
        cedem::runner::run(s, &opts).unwrap();
        signal.join().unwrap();
        let ck = checkpoint::read(&out.join(checkpoint::FILE_NAME)).unwrap();
        assert_eq!(ck.status, Status::Interrupted);
        let step = ck.tissue.step;
        assert!(step > 1, "{scenario}: stopped at step {step}");
        eprintln!("{scenario}: stopped after step {step}");
        let mut sim = Simulation::new(ck.scenario.clone()).unwrap();
        while sim.tissue.step < step {
            sim.step().unwrap();
        }
        let bits = |v: &[glam::DVec2]| -> Vec<[u64; 2]> {
            v.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
        };
        let (a, b) = (&sim.tissue, &ck.tissue);
        assert!(a.contact.iter().any(|f| *f != glam::DVec2::ZERO));
        for (what, x, y) in [
            ("positions", &a.pos, &b.pos),
            ("velocities", &a.vel, &b.vel),
            ("forces", &a.force, &b.force),
            ("contact forces", &a.contact, &b.contact),
        ] {
            assert_eq!(bits(x), bits(y), "{scenario}: {what} after step {step}");
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
}

/// Two processes cannot hold one run directory: while a run holds it, a
/// `resume` and a `run --force` of the same directory are refused (status
/// 2, naming the directory and the holder's process id); a `kill -9`'d
/// holder leaves no stale lock, and the run resumes.
#[test]
fn a_run_directory_is_held_by_one_process_and_released_when_it_dies() {
    let out = scratch("locked");
    let o = out.to_str().unwrap();
    let mut args = run_args(o, &["--threads", "1"]);
    // Long enough to be caught running.
    args.extend_from_slice(&["--set", "run.duration=30"]);
    let mut holder = spawn(&args);
    wait_for(&out.join(checkpoint::FILE_NAME), &mut holder);
    assert!(holder.try_wait().unwrap().is_none(), "the run ended early");
    let pid = holder.id().to_string();
    let before = std::fs::read(out.join(checkpoint::FILE_NAME)).unwrap();
    let mut forced = run_args(o, &["--force"]);
    forced.extend_from_slice(&["--set", "run.duration=30"]);
    for second in [vec!["resume", o], forced] {
        let r = cedem(&second);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{second:?}: {err}");
        assert!(err.contains(&format!("cannot lock {o}")), "{err}");
        assert!(err.contains(&format!("process {pid}")), "{err}");
    }
    // The refused processes changed nothing: the holder's checkpoint is its own.
    assert!(holder.try_wait().unwrap().is_none());
    let now = std::fs::read(out.join(checkpoint::FILE_NAME)).unwrap();
    assert!(checkpoint::decode(&now).is_ok() && checkpoint::decode(&before).is_ok());
    holder.kill().unwrap();
    holder.wait().unwrap();
    // Nothing holds it now: a new run takes it, and a resume after it.
    let r = cedem(&run_args(o, &["--force", "--threads", "2"]));
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(summary(&out)["status"], "completed");
    let r = cedem(&["resume", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    std::fs::remove_dir_all(&out).unwrap();
}

/// `DIR/scenario.toml` edited by hand, then `cedem resume DIR`: an edit
/// that breaks the file is refused with exactly the errors `cedem run`
/// gives for it (status 2, file, line, key), one that changes a value is
/// refused naming the key and both values, and neither writes anything; an
/// edit that changes no value resumes, and a missing file is written again.
#[test]
fn a_hand_edited_scenario_in_a_run_directory_is_refused_like_cedem_run_or_resumed() {
    let out = scratch("edited");
    let o = out.to_str().unwrap();
    run_filament(o, &["run.duration=0.01", "run.checkpoint_interval=0.004"]);
    let path = out.join("scenario.toml");
    let original = std::fs::read_to_string(&path).unwrap();
    let p = path.to_str().unwrap();
    // The outputs, less the lock file (which every resume rewrites).
    let outputs = || {
        let mut f = files(&out);
        f.retain(|(name, _)| name != cedem::lock::FILE_NAME);
        f
    };
    // What each edit replaces, and with what.
    let edits = [
        ("syntax", "[run]", "[run"),
        ("unknown key", "[run]", "[run]\nseeed = 4"),
        ("out of range", "dt = 0.0001", "dt = -0.0001"),
    ];
    for (what, from, to) in edits {
        let text = original.replacen(from, to, 1);
        assert_ne!(text, original, "{what}");
        std::fs::write(&path, &text).unwrap();
        let before = outputs();
        let r = cedem(&["resume", o]);
        assert_eq!(r.status.code(), Some(2), "{what}: {}", stderr(&r));
        assert!(
            stderr(&r).contains(&format!("{p}:")),
            "{what}: {}",
            stderr(&r)
        );
        // The errors `cedem run` gives for the same file, word for word.
        let run = cedem(&["run", p, "--out", &format!("{o}-never")]);
        assert_eq!(run.status.code(), Some(2));
        assert_eq!(stderr(&r), stderr(&run), "{what}");
        assert!(!Path::new(&format!("{o}-never")).exists());
        assert!(outputs() == before, "{what}: resume wrote something");
    }
    // A changed value that loads: refused, naming the key and both values.
    let text = original.replacen("dt = 0.0001", "dt = 0.00005", 1);
    assert_ne!(text, original);
    std::fs::write(&path, &text).unwrap();
    let before = outputs();
    let r = cedem(&["resume", o]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("run.dt") && err.contains("0.00005") && err.contains("0.0001"),
        "{err}"
    );
    assert!(err.contains(&format!("{p}:")), "{err}");
    assert!(outputs() == before, "a refused resume wrote something");
    // A comment and spacing change nothing: resumed.
    std::fs::write(&path, format!("# edited by hand\n\n{original}")).unwrap();
    let r = cedem(&["resume", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    // A missing file is written again from the checkpoint.
    std::fs::remove_file(&path).unwrap();
    let r = cedem(&["resume", o, "--quiet"]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(stderr(&r).contains("written again"), "{}", stderr(&r));
    assert_eq!(
        cedem::config::load_file(&path, &[]).unwrap(),
        cedem::config::load_str("x", &original, &[]).unwrap()
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// A trajectory cut to 60% of its size (a full disk, a copy in progress):
/// `cedem analyze`, `render` and `convert` read the frames that are whole,
/// say how many they skipped and why, and succeed.
#[test]
fn the_readers_take_the_whole_frames_of_a_cut_trajectory() {
    let out = scratch("cut");
    let o = out.to_str().unwrap();
    run_filament(o, &["run.duration=0.06", "run.output_interval=0.001"]);
    let path = out.join("trajectory.gsd");
    let all = gsd_read::open(&path).unwrap().whole_frames();
    let bytes = std::fs::read(&path).unwrap();
    let cut = bytes.len() * 6 / 10;
    std::fs::write(&path, &bytes[..cut]).unwrap();
    // The frames whose every chunk lies before the cut.
    let whole = {
        let r = gsd_read::GsdReader::new(std::io::Cursor::new(bytes.clone())).unwrap();
        (0..all)
            .take_while(|&f| {
                r.chunks(f)
                    .iter()
                    .all(|e| e.location + e.bytes() <= cut as u64)
            })
            .count() as u64
    };
    assert!(whole > 10 && whole < all, "{whole} of {all}");
    let warning = format!("read {whole} frames, skipped ");
    let a = cedem(&["analyze", o, "--out", &format!("{o}/analysis")]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(stderr(&a).contains(&warning), "{}", stderr(&a));
    let analysis: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("analysis/analysis.json")).unwrap())
            .unwrap();
    assert_eq!(analysis["frame"], whole - 1);
    let r = cedem(&[
        "render",
        o,
        "--frames",
        "0,-1",
        "--out",
        &format!("{o}/render"),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(stderr(&r).contains(&warning), "{}", stderr(&r));
    assert!(
        out.join(format!("render/frame-{:05}.png", whole - 1))
            .exists()
    );
    let c = cedem(&[
        "convert",
        o,
        "--csv",
        "--vtk",
        "--out",
        &format!("{o}/converted"),
    ]);
    assert!(c.status.success(), "{}", stderr(&c));
    assert!(stderr(&c).contains(&warning), "{}", stderr(&c));
    let pvd = std::fs::read_to_string(out.join("converted/vtk/trajectory.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count() as u64, whole);
    std::fs::remove_dir_all(&out).unwrap();
}

/// A power cut after any file operation of a short run with checkpoints
/// and a VTK series. The run's file operations are recorded
/// (`cedem::output::oplog`); every prefix of them, and every prefix
/// followed by half of the next write into a file written in place, is
/// replayed into a fresh directory, and resuming it (`runner::resume`, what
/// `cedem resume` runs) must finish the run with the bits of the run done
/// in one go (checksum, tables, every trajectory frame and VTK file), or,
/// where no checkpoint was written yet, refuse saying so. Of the states
/// inside an atomic write, the one with the temporary file written but not
/// renamed stands for the others (an empty or half-written temporary file
/// is never read either).
#[test]
fn a_power_cut_after_any_file_operation_resumes_to_the_same_bits_or_is_refused() {
    use cedem::output::oplog::{self, Op};
    use cedem::runner::{ResumeError, RunOptions};
    use std::sync::atomic::{AtomicUsize, Ordering};
    // In memory where the system has it: the states are made by replaying
    // the operations, not by the disk, and the fsyncs of a hundred resumes
    // cost seconds on a disk.
    let shm = Path::new("/dev/shm");
    let root = if shm.is_dir() && std::fs::metadata(shm).is_ok_and(|m| !m.permissions().readonly())
    {
        shm.join(format!("cedem-rel-{}-power", std::process::id()))
    } else {
        scratch("power")
    };
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let scenario = cedem::config::load_file(
        &Path::new(ROOT).join("scenarios/mixture.toml"),
        &[
            "initial.count=4".into(),
            "domain.size=[4.0,4.0]".into(),
            "run.duration=0.02".into(),
            "run.output_interval=0.004".into(),
            "run.checkpoint_interval=0.008".into(),
            "division.interval=0.004".into(),
            "contact.friction=5".into(),
        ],
    )
    .unwrap();
    let reference = root.join("run");
    let opts = |out: PathBuf| RunOptions {
        threads: 1,
        vtk: true,
        ..RunOptions::new(out)
    };
    oplog::start(&root).unwrap();
    let ran = cedem::runner::run(scenario, &opts(reference.clone()));
    let ops = oplog::finish();
    ran.unwrap();
    let temporary = |op: &Op| match op {
        Op::Create(p) | Op::Write { path: p, .. } => p.to_string_lossy().ends_with(".tmp"),
        _ => false,
    };
    // The states a cut can leave: after k operations, or inside the next
    // write (its first half written).
    let mut states: Vec<(usize, bool)> = (0..=ops.len())
        .filter(|&k| {
            k == 0 || !temporary(&ops[k - 1]) || matches!(ops.get(k), Some(Op::Rename { .. }))
        })
        .map(|k| (k, false))
        .collect();
    for (k, op) in ops.iter().enumerate() {
        if !temporary(op) && matches!(op, Op::Write { bytes, .. } if bytes.len() > 1) {
            states.push((k, true));
        }
    }
    states.sort();
    let next = AtomicUsize::new(0);
    let counts: Vec<(usize, usize, usize)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2)
            .map(|w| {
                let (states, ops, next, root, reference) =
                    (&states, &ops, &next, &root, &reference);
                scope.spawn(move || {
                    let (mut resumed, mut refused, mut tmp_left) = (0, 0, 0);
                    let replay = root.join(format!("replay-{w}"));
                    let dir = replay.join("run");
                    while let Some(&(k, torn)) = states.get(next.fetch_add(1, Ordering::Relaxed)) {
                        let _ = std::fs::remove_dir_all(&replay);
                        std::fs::create_dir_all(&replay).unwrap();
                        for op in &ops[..k] {
                            op.apply(&replay).unwrap();
                        }
                        if torn && let Op::Write { path, at, bytes } = &ops[k] {
                            let half = bytes[..bytes.len() / 2].to_vec();
                            let half = Op::Write {
                                path: path.clone(),
                                at: *at,
                                bytes: half,
                            };
                            half.apply(&replay).unwrap();
                        }
                        let state = format!(
                            "after {k} of {} operations{} (next: {})",
                            ops.len(),
                            if torn { " and half of the next" } else { "" },
                            ops.get(k).map_or("none".into(), Op::describe)
                        );
                        let has_tmp = |p: &Path| {
                            std::fs::read_dir(p).is_ok_and(|mut r| {
                                r.any(|e| {
                                    e.unwrap().file_name().to_string_lossy().ends_with(".tmp")
                                })
                            })
                        };
                        tmp_left += usize::from(has_tmp(&dir) || has_tmp(&dir.join("vtk")));
                        let had_checkpoint = dir.join(checkpoint::FILE_NAME).exists();
                        match cedem::runner::resume(&opts(dir.clone())) {
                            Ok(_) if had_checkpoint => {
                                assert_same_run(reference, &dir);
                                resumed += 1;
                            }
                            Err(ResumeError::Refused(e)) if !had_checkpoint => {
                                assert!(
                                    e.contains("holds no checkpoint")
                                        || e.contains("is not a directory"),
                                    "{state}: {e}"
                                );
                                refused += 1;
                            }
                            other => panic!(
                                "{state}: {} checkpoint, resume gave {:?}",
                                if had_checkpoint { "with a" } else { "without" },
                                other.map(|r| r.outcome)
                            ),
                        }
                    }
                    (resumed, refused, tmp_left)
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    let (resumed, refused, tmp_left) = counts
        .iter()
        .fold((0, 0, 0), |a, c| (a.0 + c.0, a.1 + c.1, a.2 + c.2));
    eprintln!(
        "power cuts: {} operations, {} states ({} inside a write; {resumed} resumed to the same \
         bits, {refused} refused before the first checkpoint, {tmp_left} with a temporary file \
         written but not renamed)",
        ops.len(),
        states.len(),
        states.iter().filter(|s| s.1).count()
    );
    assert_eq!(resumed + refused, states.len());
    assert!(resumed > refused && refused > 0 && tmp_left > 0);
    std::fs::remove_dir_all(&root).unwrap();
}

/// Every SIMD level this CPU has can be forced (`--simd`, `CEDEM_SIMD`):
/// `cedem bench` then reports its force loop, and a run gives the same bits
/// on each (checksum, tables, every trajectory frame). A level the CPU
/// lacks is refused by `--simd` (status 2) and capped by `CEDEM_SIMD`.
#[test]
fn every_simd_level_can_be_forced_and_gives_the_same_bits() {
    use cedem::simd::Simd;
    let mut runs = Vec::new();
    for (level, force_loop) in [
        (Simd::Scalar, "bead by bead"),
        (Simd::Avx2, "four lanes (AVX2)"),
        (Simd::Avx512, "eight lanes (AVX-512)"),
    ] {
        let bench = ["bench", "--beads", "1500", "--steps", "4", "--threads", "1"];
        if !level.on_this_cpu() {
            let mut args = vec!["--simd", level.name()];
            args.extend_from_slice(&bench);
            let r = cedem(&args);
            assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
            assert!(stderr(&r).contains(&format!("--simd {}", level.name())));
            let r = Command::new(env!("CARGO_BIN_EXE_cedem"))
                .args(bench)
                .env("CEDEM_SIMD", level.name())
                .output()
                .unwrap();
            assert!(r.status.success() && stderr(&r).contains("does not have"));
            continue;
        }
        let r = Command::new(env!("CARGO_BIN_EXE_cedem"))
            .args(bench)
            .env("CEDEM_SIMD", level.name())
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", stderr(&r));
        let line: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
        let ran = line["force_loop"].as_str().unwrap();
        assert!(ran.starts_with(force_loop), "{level:?}: {ran}");
        let out = scratch(&format!("simd-{}", level.name()));
        let o = out.to_str().unwrap().to_string();
        let mut args = vec!["--simd", level.name()];
        args.extend(run_args(
            &o,
            &["--set", "run.duration=0.05", "--threads", "2"],
        ));
        let r = cedem(&args);
        assert!(r.status.success(), "{level:?}: {}", stderr(&r));
        runs.push(out);
    }
    assert!(runs.len() >= 2, "this CPU has no SIMD level to compare");
    for other in &runs[1..] {
        assert_same_run(&runs[0], other);
    }
    for out in runs {
        std::fs::remove_dir_all(out).unwrap();
    }
}
