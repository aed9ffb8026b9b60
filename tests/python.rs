//! The Python package (`python/`) end to end: runs its pytest suite, which
//! includes the smoke tests of `examples/` and `studies/`, with the interpreter named by
//! `CEDEM_PYTHON` (default `python3`). The package must be installed there
//! (`pip install ./python`); the binary of this build is passed as
//! `CEDEM_BIN` so that a test compares the package's bits with `cedem run`.
//!
//! Without `cedem`, `numpy` or `pytest` in that interpreter the test says
//! so and passes, unless `CEDEM_REQUIRE_PYTHON=1` (as in CI), where it fails.

use std::io::Write as _;
use std::process::Command;

const INSTALL: &str = "python3 -m venv .venv && .venv/bin/pip install './python[test]', \
     then CEDEM_PYTHON=.venv/bin/python";

#[test]
fn python_package_tests_pass() {
    let python = std::env::var("CEDEM_PYTHON").unwrap_or_else(|_| "python3".into());
    let required = std::env::var("CEDEM_REQUIRE_PYTHON").is_ok_and(|v| v == "1");
    let root = env!("CARGO_MANIFEST_DIR");
    let probe = Command::new(&python)
        .args(["-c", "import cedem, numpy, pytest"])
        .current_dir(root)
        .output();
    let missing = match &probe {
        Err(e) => Some(format!("cannot start {python}: {e}")),
        Ok(o) if !o.status.success() => Some(format!(
            "{python} lacks cedem, numpy or pytest: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .trim()
        )),
        Ok(_) => None,
    };
    if let Some(why) = missing {
        if required {
            panic!("CEDEM_REQUIRE_PYTHON=1 but {why}\ninstall with: {INSTALL}");
        }
        // Straight to stderr, past the test harness's capture, so that a
        // skip is seen in a plain `cargo test`.
        let _ = writeln!(
            std::io::stderr(),
            "skipped: the Python package tests ({why}; install with: {INSTALL})"
        );
        return;
    }
    let out = Command::new(&python)
        .args([
            "-m",
            "pytest",
            "python/tests",
            "-q",
            "-p",
            "no:cacheprovider",
        ])
        .current_dir(root)
        .env("CEDEM_BIN", env!("CARGO_BIN_EXE_cedem"))
        .output()
        .expect("pytest starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "pytest failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    // Passed: its summary line shows with `cargo test -- --nocapture`.
    println!("{stdout}");
    assert!(
        !stdout.contains(" skipped") || !required,
        "CEDEM_REQUIRE_PYTHON=1 but pytest skipped tests:\n{stdout}"
    );
}
