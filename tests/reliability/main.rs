//! Reliability (docs/reliability.md): checkpoints that resume bit for bit,
//! `kill -9` / SIGINT / SIGTERM / a full disk / a power cut after any file
//! operation survived, an existing run never overwritten silently, one
//! process per run directory, a hand-edited scenario refused on resume,
//! the readers taking the whole frames of a cut trajectory, blow-ups that
//! save the last good state, refused checkpoints, every bad input of
//! `tests/bad/` refused, identical bits at 1, 2 and 4 threads and on every
//! SIMD level.
//!
//! One test binary (`cargo test --test reliability`), one file per kind of
//! check.

mod bits;
mod common;
mod crashes;
mod readers;
mod refusals;
