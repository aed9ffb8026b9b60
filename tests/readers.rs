//! The output formats end to end: `run --vtk` and `convert` of the same run
//! give the same files, and the real readers open them: Python's `gsd`,
//! VTK's XML reader, `pandas` (and OVITO when installed), through
//! `tests/readers/test_readers.py`.
//!
//! The Python is `CEDEM_PYTHON` if set, else `python3`. Without the
//! packages (`gsd`, `vtk`, `pandas`, `pytest`, `numpy`) the Python part is
//! skipped with a `skipped:` line on stderr that shows in a plain `cargo test`, unless `CEDEM_REQUIRE_PYTHON=1`, when it
//! fails and says how to install them.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn cedem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cedem"))
        .args(args)
        .current_dir(ROOT)
        .output()
        .expect("the cedem binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cedem-readers-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A small periodic mixture that grows and divides, with cells across the
/// box edges: 11 frames.
const SMALL: [&str; 14] = [
    "--set",
    "run.duration=0.1",
    "--set",
    "run.output_interval=0.01",
    "--set",
    "division.interval=0.01",
    "--set",
    "initial.count=12",
    "--set",
    "domain.size=[8,8]",
    "--set",
    "contact.friction=5",
    "--threads",
    "2",
];

fn run(out: &Path, vtk: bool) {
    let o = out.to_str().unwrap();
    let mut args = vec!["run", "scenarios/mixture.toml", "--out", o, "--quiet"];
    args.extend_from_slice(&SMALL);
    if vtk {
        args.push("--vtk");
    }
    let r = cedem(&args);
    assert!(r.status.success(), "{}", stderr(&r));
}

/// The names and bytes of the files of a directory, sorted.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "{} vs {}", a.display(), b.display());
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{name} differs: {} vs {}", a.display(), b.display());
    }
}

#[test]
fn run_vtk_equals_convert_and_the_real_readers_open_every_format() {
    let out = scratch("run");
    run(&out, true);
    let vdir = out.join("vtk");
    let vtps = files(&vdir);
    // 11 frames and the series.
    assert_eq!(
        vtps.len(),
        12,
        "{:?}",
        vtps.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    let csv = std::fs::read_to_string(out.join("cell_frames.csv")).unwrap();
    let frames: std::collections::BTreeSet<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(frames.len(), 11);

    // convert into another directory: the same bytes.
    let conv = scratch("convert");
    let (o, c) = (out.to_str().unwrap(), conv.to_str().unwrap());
    let r = cedem(&["convert", o, "--vtk", "--csv", "--out", c]);
    assert!(r.status.success(), "{}", stderr(&r));
    // It says what it wrote, and where.
    let said = stderr(&r);
    let pvd = conv.join("vtk").join("trajectory.pvd");
    assert!(said.contains("wrote 11 frames as VTK PolyData"), "{said}");
    assert!(
        said.contains("frame_000000.vtp … frame_000010.vtp"),
        "{said}"
    );
    assert!(said.contains(&pvd.display().to_string()), "{said}");
    let table = conv.join("cell_frames.csv");
    assert!(
        said.contains(&format!("wrote {}", table.display())),
        "{said}"
    );
    assert_same_files(&vdir, &conv.join("vtk"));
    assert_eq!(
        std::fs::read(conv.join("cell_frames.csv")).unwrap(),
        csv.as_bytes()
    );
    // In place (the default --out), over the run's own files: unchanged.
    let r = cedem(&["convert", o, "--vtk"]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_same_files(&vdir, &conv.join("vtk"));
    // Nothing asked: an error that says what to pass.
    let r = cedem(&["convert", o]);
    assert_eq!(r.status.code(), Some(1));
    assert!(stderr(&r).contains("--vtk"), "{}", stderr(&r));

    // A run without --vtk writes no series, the same cell table, and
    // converts to the same series.
    let plain = scratch("plain");
    run(&plain, false);
    assert!(!plain.join("vtk").exists());
    assert_eq!(
        std::fs::read(plain.join("cell_frames.csv")).unwrap(),
        csv.as_bytes()
    );
    let p = plain.to_str().unwrap();
    let r = cedem(&["convert", p, "--vtk"]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_same_files(&vdir, &plain.join("vtk"));

    python_readers(&out);
    for d in [out, conv, plain] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// Overwriting a run that wrote VTK with one that does not removes the old
/// series, so that a resume does not take it for this run's.
#[test]
fn force_removes_a_stale_series() {
    let out = scratch("force");
    run(&out, true);
    assert!(out.join("vtk/trajectory.pvd").exists());
    let o = out.to_str().unwrap();
    let mut args = vec![
        "run",
        "scenarios/mixture.toml",
        "--out",
        o,
        "--quiet",
        "--force",
    ];
    args.extend_from_slice(&SMALL);
    let r = cedem(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(!out.join("vtk").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

/// Runs the pytest file on the run in `dir` (see the module documentation).
fn python_readers(dir: &Path) {
    let python = std::env::var("CEDEM_PYTHON").unwrap_or_else(|_| "python3".into());
    let required = std::env::var("CEDEM_REQUIRE_PYTHON").is_ok_and(|v| v == "1");
    let probe = Command::new(&python)
        .args(["-c", "import gsd.hoomd, vtk, pandas, numpy, pytest"])
        .output();
    let missing = match &probe {
        Ok(o) if o.status.success() => None,
        Ok(o) => Some(stderr(o).trim().lines().last().unwrap_or("").to_string()),
        Err(e) => Some(format!("cannot start {python}: {e}")),
    };
    if let Some(why) = missing {
        let how = format!(
            "{python} lacks the readers ({why}); install them with \
             `{python} -m pip install gsd vtk pandas numpy pytest` (ovito optional), \
             or set CEDEM_PYTHON to a Python that has them"
        );
        if required {
            panic!("CEDEM_REQUIRE_PYTHON=1: {how}");
        }
        // Straight to stderr, past the test harness's capture, so that a
        // skip is seen in a plain `cargo test` (as tests/python.rs does).
        let _ = writeln!(std::io::stderr(), "skipped: the Python readers test: {how}");
        return;
    }
    let o = Command::new(&python)
        .args([
            "-m",
            "pytest",
            "tests/readers",
            "-q",
            "-rs",
            "-p",
            "no:cacheprovider",
        ])
        .env("CEDEM_RUN_DIR", dir)
        .current_dir(ROOT)
        .output()
        .expect("pytest runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("{text}");
    assert!(o.status.success(), "pytest tests/readers failed:\n{text}");
}
