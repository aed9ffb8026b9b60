//! Force terms outside the fused loops: each is one file that declares its
//! per-bead formula ([`Term`]), plus one line in [`registered!`]'s list at
//! the foot of this file.
//!
//! The lane loops (`forces::wide`, `forces::four`) and the bead-by-bead
//! loop evaluate the terms they fuse (bonds, pressure, bending, drag,
//! contacts, walls, noise). Every registered term that is active in the
//! model then runs in a scalar pass over the same chunk of beads, right
//! after the chunk's fused terms, adding its force to each bead's sum
//! (`forces::kernel`). The pass is the same code whichever loop ran before
//! it, so a new term has the same bits on every CPU and at any thread
//! count from its first line, and the SIMD self-check covers it. While a
//! registered term is active the closing half kick is a pass of its own
//! (as with friction), so the fused kicks never see a partial force. A
//! term that is inactive costs one test per force evaluation.
//!
//! `docs/extending.md` walks through adding a term and the tests it needs.

use crate::model::Model;
use crate::tissue::{Cell, Tissue};
use glam::DVec2;
use std::ops::Range;

/// What a term's formula reads: the state of the force evaluation. The
/// velocities are those the fused terms read (the half-step velocities in
/// a step).
#[derive(Clone, Copy)]
pub struct Beads<'a> {
    /// Bead positions (each ring unwrapped).
    pub pos: &'a [DVec2],
    /// Bead velocities.
    pub vel: &'a [DVec2],
    /// The cell index of each bead.
    pub bead_cell: &'a [u32],
    /// The type index of each bead's cell.
    pub bead_type: &'a [u32],
    /// Each cell's bead range.
    pub rings: &'a [Range<u32>],
    /// The cell records (ids, types, polarities, …).
    pub cells: &'a [Cell],
    /// The resolved parameters.
    pub model: &'a Model,
    /// The run's seed, for keyed draws ([`crate::random::Stream`]).
    pub seed: u64,
    /// The step whose forces these are.
    pub step: u64,
}

/// A force term evaluated in the scalar pass after the fused loops.
///
/// The formula is split in two so that what a whole cell shares (a
/// direction, a sine and cosine) is worked out once per cell and chunk:
/// [`Term::per_cell`] then [`Term::force`] for each of the cell's beads.
pub trait Term: Sync {
    /// What [`Term::per_cell`] hands to [`Term::force`].
    type PerCell: Copy;
    /// Whether the term acts in this model (an inactive term is skipped,
    /// and the run's bits are those without it).
    fn active(&self, model: &Model) -> bool;
    /// What every bead of cell `c` shares.
    fn per_cell(&self, b: &Beads, c: usize) -> Self::PerCell;
    /// The term's force on bead `i` of a cell, given the cell's
    /// [`Term::per_cell`].
    fn force(&self, b: &Beads, i: usize, cell: &Self::PerCell) -> DVec2;
    /// Sets the term's per-cell state of a fresh run (its initial cells),
    /// once, before the first force evaluation; nothing by default.
    fn start(&self, _tissue: &mut Tissue, _model: &Model, _seed: u64) {}
    /// Advances the term's per-cell state by one time step, at the step
    /// `tissue.step` (already counted), after the drift and before the
    /// step's forces; nothing by default.
    fn advance(&self, _tissue: &mut Tissue, _model: &Model, _seed: u64) {}
}

/// Adds `term`'s force to the chunk of beads from `i0` (`f` is their sum
/// so far).
fn add_one<T: Term>(term: &T, b: &Beads, i0: usize, f: &mut [DVec2]) {
    let mut cell = None;
    for (k, f) in f.iter_mut().enumerate() {
        let i = i0 + k;
        let c = b.bead_cell[i] as usize;
        let shared = match cell {
            Some((last, shared)) if last == c => shared,
            _ => {
                let shared = term.per_cell(b, c);
                cell = Some((c, shared));
                shared
            }
        };
        *f += term.force(b, i, &shared);
    }
}

/// The registry: one line per term. It makes [`active`], [`add`],
/// [`start`] and [`advance`], each going through the terms in this order.
macro_rules! registered {
    ($($term:expr),* $(,)?) => {
        /// Whether some registered term acts in this model.
        pub fn active(model: &Model) -> bool {
            false $(|| $term.active(model))*
        }

        /// Adds every active registered term's force to the chunk of beads
        /// from `i0`, in the registry's order.
        pub(super) fn add(b: &Beads, i0: usize, f: &mut [DVec2]) {
            $(if $term.active(b.model) {
                add_one(&$term, b, i0, f);
            })*
        }

        /// [`Term::start`] of every active registered term: a fresh run's
        /// initial per-cell state.
        pub fn start(tissue: &mut Tissue, model: &Model, seed: u64) {
            $(if $term.active(model) {
                $term.start(tissue, model, seed);
            })*
        }

        /// [`Term::advance`] of every active registered term, once per step.
        pub fn advance(tissue: &mut Tissue, model: &Model, seed: u64) {
            $(if $term.active(model) {
                $term.advance(tissue, model, seed);
            })*
        }
    };
}

registered![super::motility::Motility];
