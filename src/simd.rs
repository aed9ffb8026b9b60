//! The SIMD level of the process: which lane loops may run.
//!
//! The lane loops come in levels ([`Simd`]): `avx512` (eight lanes: the
//! force loop `forces::wide`, the neighbour fill `neighbours::wide`, the
//! integrator's eight-bead `kick_drift`), `avx2` (four lanes:
//! `forces::four`, `neighbours::four`, the integrator's two-bead
//! `kick_drift`) and `scalar` (bead by bead). [`crate::avx512::available`]
//! and [`crate::avx2::available`], which every lane loop asks before it
//! runs, answer from the level here ([`allows`]), so a level below the
//! CPU's keeps every loop of the levels above it off.
//!
//! The level is chosen once per process by [`crate::selfcheck::resolve`],
//! which checks the lane loops bit for bit against the bead-by-bead ones
//! first; every entry point resolves it before its first step (the
//! command line at start, `runner::run` and `runner::resume`, the Python
//! package at import). Until then (code that calls the kernels directly)
//! the level is the one asked for, capped at the CPU's, unchecked. What is
//! asked for: `cedem --simd LEVEL`, else `CEDEM_SIMD=LEVEL`, else `auto`.
//!
//! How the lane loops fetch scattered values ([`Fetch`]) is here too; which
//! way is faster on this machine is timed once per process by
//! [`crate::fetch::fastest`].
//!
//! This module depends on nothing else of the crate, so that the kernels
//! can ask it without an import circle through the check.

use std::cell::Cell;
use std::sync::OnceLock;
use std::time::Duration;

/// A level of SIMD paths, ordered: each allows the paths of those below.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// Bead by bead.
    Scalar,
    /// Four lanes with AVX2.
    Avx2,
    /// Eight lanes with AVX-512 (F, VL, and BMI2).
    Avx512,
}

impl Simd {
    /// Every level, from the best down.
    pub const ALL: [Simd; 3] = [Simd::Avx512, Simd::Avx2, Simd::Scalar];

    /// The name `CEDEM_SIMD` and `--simd` take.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Scalar => "scalar",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// The loops of this level, for messages.
    pub fn paths(self) -> &'static str {
        match self {
            Simd::Scalar => "the bead-by-bead loops",
            Simd::Avx2 => {
                "the AVX2 paths (forces::four, neighbours::four, the integrator's kick_drift)"
            }
            Simd::Avx512 => {
                "the AVX-512 paths (forces::wide, neighbours::wide, the integrator's kick_drift)"
            }
        }
    }

    /// Whether this CPU has the instructions of this level.
    pub fn on_this_cpu(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                Simd::Scalar => true,
                Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
                Simd::Avx512 => {
                    std::arch::is_x86_feature_detected!("avx512f")
                        && std::arch::is_x86_feature_detected!("avx512vl")
                        && std::arch::is_x86_feature_detected!("bmi2")
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Simd::Scalar
        }
    }

    /// The best level this CPU has.
    pub fn best_on_this_cpu() -> Simd {
        Simd::ALL
            .into_iter()
            .find(|s| s.on_this_cpu())
            .unwrap_or(Simd::Scalar)
    }
}

/// Which level is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// The best level the CPU has whose check passes.
    Auto,
    /// This level, even where its check fails.
    Force(Simd),
}

impl Request {
    /// Parses `auto`, `scalar`, `avx2` or `avx512`.
    pub fn parse(s: &str) -> Option<Request> {
        match s {
            "auto" => Some(Request::Auto),
            _ => Simd::ALL
                .into_iter()
                .find(|l| l.name() == s)
                .map(Request::Force),
        }
    }
}

/// The environment variable that sets the [`Request`].
pub const ENV: &str = "CEDEM_SIMD";

/// How the level of this process was chosen.
#[derive(Debug, Clone)]
pub struct Choice {
    /// What was asked for.
    pub request: Request,
    /// The level used.
    pub level: Simd,
    /// The levels whose check failed, with what differed.
    pub failures: Vec<(Simd, String)>,
    /// How long the checks took.
    pub took: Duration,
}

static REQUEST: OnceLock<Request> = OnceLock::new();
static CHOICE: OnceLock<Choice> = OnceLock::new();

/// Sets the request of this process (`cedem --simd`), before anything asks
/// for the level; wins over `CEDEM_SIMD`. Refused for a level this CPU
/// lacks, or once the level is chosen.
pub fn request(r: Request) -> Result<(), String> {
    if let Request::Force(s) = r
        && !s.on_this_cpu()
    {
        return Err(format!(
            "--simd {}: this CPU does not have the instructions of {} (it has {})",
            s.name(),
            s.paths(),
            Simd::best_on_this_cpu().name()
        ));
    }
    if CHOICE.get().is_some() || REQUEST.set(r).is_err() {
        return Err("the SIMD level is already chosen".into());
    }
    Ok(())
}

/// What this process asks for: `--simd` ([`request`]), else `CEDEM_SIMD`,
/// else [`Request::Auto`] (read once).
pub fn requested() -> Request {
    *REQUEST.get_or_init(|| {
        let env = std::env::var(ENV).ok();
        match env.as_deref().map(|v| (v, Request::parse(v.trim()))) {
            None | Some((_, Some(Request::Auto))) => Request::Auto,
            Some((_, Some(r))) => r,
            Some((v, None)) => {
                tracing::warn!(
                    "{ENV}={v} is not a level (auto, scalar, avx2 or avx512): using auto"
                );
                Request::Auto
            }
        }
    })
}

/// The level of this process: the one chosen ([`choice`]), or before the
/// choice the one asked for, capped at the CPU's.
pub fn level() -> Simd {
    match CHOICE.get() {
        Some(c) => c.level,
        None => match requested() {
            Request::Force(s) if s.on_this_cpu() => s,
            _ => Simd::best_on_this_cpu(),
        },
    }
}

/// How the level of this process was chosen, once it is.
pub fn choice() -> Option<&'static Choice> {
    CHOICE.get()
}

/// Chooses the level once per process with `choose` (given the request);
/// the choice made the first time.
pub(crate) fn choose_once(choose: impl FnOnce(Request) -> Choice) -> &'static Choice {
    CHOICE.get_or_init(|| choose(requested()))
}

/// Whether the lane loops of `s` may run: the CPU has them and the level
/// allows them (the level of a check in progress on this thread, else the
/// process's).
#[inline]
pub fn allows(s: Simd) -> bool {
    let level = TRIAL.with(Cell::get).map_or_else(level, |t| t.level);
    s <= level && s.on_this_cpu()
}

/// A deliberate error in one lane result, for the tests of the check: the
/// lowest bit of the first lane's value flipped in the trial of one level.
#[cfg(test)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fault {
    /// In the force loop's lanes (`forces::lane_chunk`).
    Forces(Simd),
    /// In the integrator's lanes (`integrator::kick_drift_chunk`).
    KickDrift(Simd),
}

/// The level a check steps a tissue with, on its thread.
#[derive(Debug, Clone, Copy)]
struct Trial {
    level: Simd,
    #[cfg(test)]
    fault: Option<Fault>,
}

thread_local! {
    static TRIAL: Cell<Option<Trial>> = const { Cell::new(None) };
}

/// Flips the lowest bit of `x` where the check in progress on this thread
/// injects `fault` (tests only).
#[cfg(test)]
pub(crate) fn tamper(fault: fn(Simd) -> Fault, x: &mut f64) {
    if let Some(t) = TRIAL.with(Cell::get)
        && t.fault == Some(fault(t.level))
    {
        *x = f64::from_bits(x.to_bits() ^ 1);
    }
}

/// Runs `f` with the lane loops of `level` on this thread (and `fault`).
pub(crate) fn at_level<T>(level: Simd, fault: Option<TestFault>, f: impl FnOnce() -> T) -> T {
    let before = TRIAL.with(|t| {
        t.replace(Some(Trial {
            level,
            #[cfg(test)]
            fault,
        }))
    });
    #[cfg(not(test))]
    let _ = fault;
    let out = f();
    TRIAL.with(|t| t.set(before));
    out
}

/// What a check may inject: a [`Fault`] in the tests.
#[cfg(test)]
pub(crate) type TestFault = Fault;
/// Outside the tests there is nothing to inject.
#[cfg(not(test))]
pub(crate) type TestFault = std::convert::Infallible;

/// How the lane loops fetch a register's values from as many places: by the
/// CPU's gather instructions, or by plain loads assembled in a register. Both give
/// the same values, so the same bits; which is faster depends on the
/// machine (on CPUs whose microcode mitigates Gather Data Sampling a gather
/// costs several times eight loads).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fetch {
    /// `vgatherdpd` and `vpgatherdd`.
    Gather,
    /// One 16-byte (or 4-byte) load per lane.
    Loads,
}

impl Fetch {
    /// The name `cedem bench` reports.
    pub fn name(self) -> &'static str {
        match self {
            Fetch::Gather => "gathers",
            Fetch::Loads => "loads",
        }
    }

    /// The faster of the two by `pass`, which fetches the positions of the
    /// beads `order` (2 048 beads, 32 KiB, scattered) from `positions` once
    /// and returns a checksum: the best of five passes each way. Panics if
    /// the two checksums differ.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn faster_by(pass: impl Fn(Fetch, &[f64], &[u32]) -> f64) -> Fetch {
        const BEADS: usize = 2048;
        let positions: Vec<f64> = (0..2 * BEADS).map(|k| k as f64).collect();
        let order: Vec<u32> = (0..BEADS as u32)
            .map(|k| k.wrapping_mul(2_654_435_761) % BEADS as u32)
            .collect();
        let time = |how: Fetch| {
            let mut best = std::time::Duration::MAX;
            let mut sum = 0.0;
            for _ in 0..5 {
                let t = std::time::Instant::now();
                sum = pass(how, &positions, &order);
                best = best.min(t.elapsed());
            }
            (best, sum)
        };
        let (gather, a) = time(Fetch::Gather);
        let (loads, b) = time(Fetch::Loads);
        assert_eq!(a.to_bits(), b.to_bits(), "the two fetches disagree");
        if loads < gather {
            Fetch::Loads
        } else {
            Fetch::Gather
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_parse_and_a_level_the_cpu_lacks_is_refused() {
        assert_eq!(Request::parse("auto"), Some(Request::Auto));
        assert_eq!(Request::parse("avx2"), Some(Request::Force(Simd::Avx2)));
        assert_eq!(Request::parse("avx512"), Some(Request::Force(Simd::Avx512)));
        assert_eq!(Request::parse("scalar"), Some(Request::Force(Simd::Scalar)));
        assert_eq!(Request::parse("sse"), None);
        if !Simd::Avx512.on_this_cpu() {
            let e = request(Request::Force(Simd::Avx512)).unwrap_err();
            assert!(e.contains("--simd avx512"), "{e}");
        }
        assert!(Simd::Scalar < Simd::Avx2 && Simd::Avx2 < Simd::Avx512);
    }
}
