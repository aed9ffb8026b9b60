//! cedem: the 2D cellular discrete element model (CeDEM) of proliferating
//! tissue. Cells are rings of beads joined by springs, grown by an internal
//! pressure, divided along chosen lines once they pass an area, and in
//! contact through repulsion, adhesion and inter-membrane friction.
//!
//! The model, every term with its formula, units, default and source, is
//! `docs/model.md` (the "MODEL.md §N" of comments: the spec it was written
//! from, whose section numbers docs/model.md keeps); `ARCHITECTURE.md`
//! describes the data flow.

pub mod analysis;
#[cfg(target_arch = "x86_64")]
pub mod avx2;
#[cfg(target_arch = "x86_64")]
pub mod avx512;
pub mod bench;
pub mod checkpoint;
pub mod config;
pub mod convert;
pub mod division;
pub mod edit;
pub mod export;
pub mod fetch;
pub mod figures;
pub mod forces;
pub mod geometry;
pub mod growth;
pub mod initial;
pub mod integrator;
pub mod lifecycle;
pub mod lock;
pub mod measure;
pub mod model;
pub mod neighbours;
pub mod orientation;
pub mod output;
pub mod random;
pub mod rules;
pub mod runner;
pub mod selfcheck;
pub mod simd;
pub mod simulation;
pub mod sweep;
pub mod tissue;

/// The version of cedem, recorded in every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit cedem was built from (`unknown` outside a git checkout),
/// recorded in every output beside [`VERSION`].
pub const GIT_COMMIT: &str = env!("CEDEM_GIT_COMMIT");

/// `VERSION (commit GIT_COMMIT)`, what `cedem --version` prints.
pub const LONG_VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("CEDEM_GIT_COMMIT"),
    ")"
);
