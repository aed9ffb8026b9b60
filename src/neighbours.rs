//! Neighbour search: a cell list (uniform bins) feeding a Verlet list with a
//! skin, rebuilt when some bead has moved more than half the skin.
//!
//! The list is full (each pair appears in both beads' rows), so the force
//! loop can gather: each bead sums its own forces in a fixed order, and the
//! result does not depend on the number of threads. Where the CPU has
//! AVX-512 a half list ([`HalfList`]) is built with the rows: each pair of
//! beads of different rings once, and each row entry's place in it, so that
//! the force loop computes each pair once and still sums in row order. Rows are stored with a
//! fixed stride and grown on overflow, so a rebuild allocates nothing once
//! the buffers have reached their size.

use crate::model::Domain;
use glam::DVec2;
use rayon::prelude::*;
use std::ops::Range;
use std::time::Instant;

/// Uniform bins over the domain (periodic) or the beads' bounding box.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    bins: Bins,
    periodic: bool,
    /// Start of each bin's beads in `beads`, `nx·ny + 1` entries.
    start: Vec<u32>,
    /// Bead indices sorted by bin, then by index.
    beads: Vec<u32>,
    bin_of: Vec<u32>,
    fill: Vec<u32>,
}

impl CellGrid {
    /// Bins the positions with bins no smaller than `cutoff`.
    pub fn build(&mut self, pos: &[DVec2], domain: &Domain, cutoff: f64) {
        let n = pos.len();
        self.periodic = domain.periodic();
        let bins = Bins::layout(pos, domain, cutoff);
        self.bins = bins;
        let nb = bins.nx * bins.ny;
        self.start.clear();
        self.start.resize(nb + 1, 0);
        self.bin_of.resize(n, 0);
        self.bin_of
            .par_iter_mut()
            .zip(pos.par_iter())
            .with_min_len(4096)
            .for_each(|(b, &p)| *b = bins.index(domain.wrap(p)) as u32);
        for &b in &self.bin_of {
            self.start[b as usize + 1] += 1;
        }
        for b in 0..nb {
            self.start[b + 1] += self.start[b];
        }
        self.beads.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..nb]);
        for i in 0..n {
            let b = self.bin_of[i] as usize;
            self.beads[self.fill[b] as usize] = i as u32;
            self.fill[b] += 1;
        }
    }

    /// Whether [`CellGrid::build`] on `pos` would lay out the bins as they
    /// are (the same origin, bin size and counts, bit for bit): in a
    /// periodic box always, for the same box and cutoff; in an open domain
    /// while the positions' bounding box is the one of the last build.
    pub fn same_layout(&self, pos: &[DVec2], domain: &Domain, cutoff: f64) -> bool {
        self.periodic == domain.periodic()
            && self.start.len() == self.bins() + 1
            && Bins::layout(pos, domain, cutoff) == self.bins
    }

    /// The bin of bead `i`.
    pub fn bin_of(&self, i: usize) -> usize {
        self.bin_of[i] as usize
    }

    /// Moves bead `i` to the bin of position `p` (wrapped where periodic),
    /// keeping every bin's beads in index order: the grid is then the one
    /// [`CellGrid::build`] gives for the positions with bead `i` at `p`,
    /// where the layout does not change ([`CellGrid::same_layout`]).
    /// Shifts the beads between the two bins by one place.
    pub fn move_bead(&mut self, i: usize, p: DVec2, domain: &Domain) {
        let (old, new) = (self.bin_of[i] as usize, self.bins.index(domain.wrap(p)));
        if old == new {
            return;
        }
        let iu = i as u32;
        let (s, e) = (self.start[old] as usize, self.start[old + 1] as usize);
        let at = s + self.beads[s..e]
            .iter()
            .position(|&k| k == iu)
            .expect("bead in the bin it is recorded in");
        let (ns, ne) = (self.start[new] as usize, self.start[new + 1] as usize);
        // Where `i` goes among the new bin's beads, in index order.
        let q = ns + self.beads[ns..ne].partition_point(|&k| k < iu);
        if new > old {
            // `q > at`: the beads from `at + 1` to `q − 1` move down one
            // place, `i` to `q − 1`; the bins after `old` up to `new`
            // start one place earlier.
            self.beads[at..q].rotate_left(1);
            for b in old + 1..=new {
                self.start[b] -= 1;
            }
        } else {
            // `q ≤ at`: the beads from `q` to `at − 1` move up one place,
            // `i` to `q`.
            self.beads[q..=at].rotate_right(1);
            for b in new + 1..=old {
                self.start[b] += 1;
            }
        }
        self.bin_of[i] = new as u32;
    }

    /// Calls `f(beads)` with the beads of the bins around bead `i`'s bin
    /// (each bin once, in a fixed order; a bin's beads in index order),
    /// bins adjacent in storage joined into one slice.
    #[inline]
    pub fn for_each_bin(&self, i: usize, f: impl FnMut(&[u32])) {
        self.for_each_bin_around(self.bin_of[i] as usize, f);
    }

    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.bins.nx * self.bins.ny
    }

    /// The beads of bin `b`, in index order.
    #[inline]
    pub fn beads_of(&self, b: usize) -> &[u32] {
        &self.beads[self.start[b] as usize..self.start[b + 1] as usize]
    }

    /// [`CellGrid::for_each_bin`] for the beads of bin `b`: the bins around
    /// it, in the same order, joined the same way.
    #[inline]
    pub fn for_each_bin_around(&self, b: usize, mut f: impl FnMut(&[u32])) {
        let Bins { nx, ny, .. } = self.bins;
        let (x, y) = (b % nx, b / nx);
        if x >= 1 && x + 1 < nx && y >= 1 && y + 1 < ny {
            // Away from the edges: the three bins of each row are adjacent,
            // one slice per row, as the general path below joins them.
            for row in [b - nx, b, b + nx] {
                f(&self.beads[self.start[row - 1] as usize..self.start[row + 2] as usize]);
            }
            return;
        }
        self.for_each_bin_by_stencil(b, f);
    }

    /// [`CellGrid::for_each_bin_around`] by the general stencil: any bin,
    /// wrapped where periodic, adjacent bins joined.
    fn for_each_bin_by_stencil(&self, b: usize, mut f: impl FnMut(&[u32])) {
        let (nx, ny) = (self.bins.nx as i64, self.bins.ny as i64);
        let (bx, by) = (b as i64 % nx, b as i64 / nx);
        // In a periodic box with fewer than 3 bins along an axis, the 3-bin
        // stencil would visit a bin twice: visit each distinct bin once.
        let xs = stencil(bx, nx, self.periodic);
        let ys = stencil(by, ny, self.periodic);
        // Bins next to each other along x are contiguous in `beads`: they
        // are passed as one slice (the same beads in the same order).
        for &y in ys.iter().flatten() {
            let mut run: Option<(usize, usize)> = None;
            for &x in xs.iter().flatten() {
                let bin = (y * nx + x) as usize;
                run = match run {
                    Some((first, last)) if bin == last + 1 => Some((first, bin)),
                    Some((first, last)) => {
                        f(&self.beads[self.start[first] as usize..self.start[last + 1] as usize]);
                        Some((bin, bin))
                    }
                    None => Some((bin, bin)),
                };
            }
            if let Some((first, last)) = run {
                f(&self.beads[self.start[first] as usize..self.start[last + 1] as usize]);
            }
        }
    }

    /// Calls `f(j)` for every bead in the bins around bead `i`'s bin, each
    /// once, in a fixed order ([`CellGrid::for_each_bin`]'s).
    #[inline]
    pub fn for_each_candidate(&self, i: usize, mut f: impl FnMut(usize)) {
        self.for_each_bin(i, |beads| beads.iter().for_each(|&j| f(j as usize)));
    }
}

/// A grid's bins: where they start, their size and how many.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Bins {
    origin: DVec2,
    bin: DVec2,
    nx: usize,
    ny: usize,
}

impl Bins {
    /// The bins [`CellGrid::build`] lays over `pos`, no smaller than
    /// `cutoff`: the periodic box divided evenly, or the positions'
    /// bounding box in an open domain (at most ~4 bins per bead).
    fn layout(pos: &[DVec2], domain: &Domain, cutoff: f64) -> Bins {
        let n = pos.len();
        if domain.periodic() {
            let nx = ((domain.size.x / cutoff).floor() as usize).max(1);
            let ny = ((domain.size.y / cutoff).floor() as usize).max(1);
            return Bins {
                origin: DVec2::ZERO,
                bin: domain.size / DVec2::new(nx as f64, ny as f64),
                nx,
                ny,
            };
        }
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for &p in pos {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if n == 0 {
            lo = DVec2::ZERO;
            hi = DVec2::ONE;
        }
        let ext = (hi - lo).max(DVec2::splat(cutoff));
        // Never more bins than ~4 per bead, whatever the spread.
        let mut bin = cutoff;
        while (ext.x / bin).ceil() * (ext.y / bin).ceil() > 4.0 * n.max(16) as f64 {
            bin *= 1.5;
        }
        let nx = ((ext.x / bin).floor() as usize).max(1);
        let ny = ((ext.y / bin).floor() as usize).max(1);
        Bins {
            origin: lo,
            bin: ext / DVec2::new(nx as f64, ny as f64) * (1.0 + 1e-12),
            nx,
            ny,
        }
    }

    /// The bin of a point (of the domain, wrapped where periodic).
    #[inline]
    fn index(&self, p: DVec2) -> usize {
        let q = (p - self.origin) / self.bin;
        // `max(0) as usize` truncates toward zero: the floor of `max(q, 0)`,
        // which is `floor(q).max(0)` for every `q` (NaN included), without
        // a call to `floor`.
        let ix = (q.x.max(0.0) as usize).min(self.nx - 1);
        let iy = (q.y.max(0.0) as usize).min(self.ny - 1);
        iy * self.nx + ix
    }
}

#[inline]
fn stencil(b: i64, n: i64, periodic: bool) -> [Option<i64>; 3] {
    let mut out = [None; 3];
    let mut k = 0;
    for d in -1..=1 {
        let mut c = b + d;
        if periodic {
            // `b` is a bin, `d` ±1 or 0: one wrap at most (`rem_euclid`).
            if c < 0 {
                c += n;
            } else if c >= n {
                c -= n;
            }
        } else if c < 0 || c >= n {
            continue;
        }
        if out[..k].contains(&Some(c)) {
            continue;
        }
        out[k] = Some(c);
        k += 1;
    }
    out
}

/// Which pairs the list keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairRule {
    /// List radius (contact range plus skin).
    pub cutoff: f64,
    /// Whether pairs of one ring (more than 2 apart along it) are kept.
    pub same_ring: bool,
}

/// What a checkpoint saves of a [`NeighbourList`] to rebuild it exactly.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BuildState {
    /// Each bead's reference position (where it was at the last rebuild
    /// that moved it: every full one, a partial one for its movers).
    pub reference: Vec<DVec2>,
    /// Row stride reached.
    pub stride: usize,
    /// Rebuilds so far.
    pub rebuilds: u64,
}

/// A full Verlet neighbour list with a skin.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    grid: CellGrid,
    stride: usize,
    /// Neighbours of bead i: `list[i·stride .. i·stride + count[i]]`.
    list: Vec<u32>,
    count: Vec<u32>,
    reference: Vec<DVec2>,
    skin: f64,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
    /// Wall seconds spent in rebuilds so far (for benchmarks; no part of
    /// the state).
    pub build_seconds: f64,
    /// Fill rows bead by bead even where the CPU has AVX-512 (the same rows;
    /// for tests).
    scalar: bool,
    /// The rows' pairs of different rings, each once (built with the rows
    /// where the CPU has AVX-512 or AVX2, for the lane loops that compute
    /// each pair once: [`builds_half_list`]).
    half: HalfList,
    /// The pair rule of the last build (a partial rebuild keeps it).
    rule: Option<PairRule>,
    /// Of the rebuilds, how many were partial ([`NeighbourList::update`];
    /// for benchmarks, no part of the state).
    pub partial_rebuilds: u64,
    /// A partial rebuild's scratch: the beads it moves and the beads whose
    /// rows it refills.
    movers: Vec<u32>,
    affected: Vec<u32>,
}

/// A partial rebuild ([`NeighbourList::update`]) takes as movers the beads
/// farther than this fraction of the skin from their reference positions.
/// Half the skin is the limit that triggers a rebuild; moving also the
/// beads past a quarter gives them room for as many steps again, instead of
/// triggering the next rebuild a step later.
pub const MOVER_FRACTION_OF_SKIN: f64 = 0.25;

/// A partial rebuild is done while the movers are at most this fraction of
/// the beads; with more, the whole list is rebuilt.
pub const PARTIAL_REBUILD_LIMIT: f64 = 1.0 / 16.0;

/// A partial rebuild is done while the rows it would refill (counted with
/// repeats) are at most this fraction of the beads, plus 4 096 (a small
/// tissue's full build costs little either way); past it, refilling rows one
/// by one saves little over the fill by bins, and the full build keeps the
/// buffer of those rows small.
pub const REFILL_LIMIT: f64 = 0.25;

/// Whether rebuilds also build the rows' [`HalfList`]: where the CPU runs
/// one of the lane loops that sum it (AVX-512 or AVX2, `forces::wide` and
/// `forces::four`).
pub fn builds_half_list() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        crate::avx512::available() || crate::avx2::available()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Ring distance between beads `i` and `j` of a ring of `n` beads stored contiguously.
#[inline]
pub fn ring_distance(i: usize, j: usize, n: usize) -> usize {
    let d = i.abs_diff(j);
    d.min(n - d)
}

impl NeighbourList {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        NeighbourList {
            // Rows of a confluent tissue hold 2–3 beads; a longer one makes
            // the first build refill with a stride that fits.
            stride: 4,
            skin,
            ..Default::default()
        }
    }

    /// Neighbours of bead `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.list[i * self.stride..i * self.stride + self.count[i] as usize]
    }

    /// The raw rows: every row's storage (`stride` entries per bead), the
    /// number of entries in use per bead, and the stride; row `i` is
    /// `list[i·stride .. i·stride + count[i]]`, as [`NeighbourList::of`].
    #[inline]
    pub fn rows(&self) -> (&[u32], &[u32], usize) {
        (&self.list, &self.count, self.stride)
    }

    /// The cell grid of the last build.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Each bead's reference position, where it was at the last rebuild
    /// that moved it (a full rebuild moves every bead, a partial one its
    /// movers: [`NeighbourList::update`]): together with the topology, the
    /// domain and the rule they determine every row and its order exactly.
    pub fn reference(&self) -> &[DVec2] {
        &self.reference
    }

    /// The row stride (capacity per bead) reached so far.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// A copy of the build state, as a checkpoint saves it.
    pub fn build_state(&self) -> BuildState {
        BuildState {
            reference: self.reference.clone(),
            stride: self.stride,
            rebuilds: self.rebuilds,
        }
    }

    /// The skin of the list.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Restores the list of a checkpoint: rebuilds it from the saved
    /// reference positions (each bead's as the saved list had it),
    /// so every row holds the same beads in the same order as the saved list,
    /// then sets the stride and the rebuild count back to the saved values.
    /// The stride only sets the capacity (the rows do not depend on it) and
    /// is raised when a row needs more.
    pub fn restore(
        &mut self,
        state: &BuildState,
        bead_cell: &[u32],
        rings: &[Range<u32>],
        domain: &Domain,
        rule: PairRule,
    ) {
        self.stride = state.stride.max(1);
        self.build(&state.reference, bead_cell, rings, domain, rule);
        self.rebuilds = state.rebuilds;
    }

    /// The squared displacement from the reference positions beyond which
    /// the list must be rebuilt: (skin/2)², so no pair can have come from
    /// outside the list radius into the contact range.
    pub fn moved_limit2(&self) -> f64 {
        0.25 * self.skin * self.skin
    }

    /// Whether some bead moved more than half the skin since the last build
    /// (or the bead count changed).
    pub fn needs_rebuild(&self, pos: &[DVec2]) -> bool {
        if pos.len() != self.reference.len() {
            return true;
        }
        let lim = self.moved_limit2();
        pos.par_iter()
            .zip(self.reference.par_iter())
            .any(|(p, r)| (*p - *r).length_squared() > lim)
    }

    /// Rebuilds from scratch. `bead_cell` and `rings` say which beads share a ring.
    pub fn build(
        &mut self,
        pos: &[DVec2],
        bead_cell: &[u32],
        rings: &[Range<u32>],
        domain: &Domain,
        rule: PairRule,
    ) {
        let n = pos.len();
        let started = Instant::now();
        self.grid.build(pos, domain, rule.cutoff);
        self.reference.clear();
        self.reference.extend_from_slice(pos);
        self.count.resize(n, 0);
        let fill = RowFill {
            grid: &self.grid,
            pos,
            bead_cell,
            rings,
            domain,
            rule,
            lanes: !self.scalar && RowFill::lanes_available(n),
            four: !self.scalar && RowFill::four_available(n),
        };
        // The lanes' fill also counts the pairs each bead leads, for the
        // half list, while the row is in registers.
        self.half.led.resize(n, 0);
        loop {
            self.list.resize(n * self.stride, 0);
            let stride = self.stride;
            #[cfg(target_arch = "x86_64")]
            let overflow = if fill.lanes || fill.four {
                let rows = Rows {
                    list: Disjoint(self.list.as_mut_ptr()),
                    count: Disjoint(self.count.as_mut_ptr()),
                    led: Disjoint(self.half.led.as_mut_ptr()),
                    stride,
                };
                (0..self.grid.bins())
                    .into_par_iter()
                    .with_min_len(64)
                    // SAFETY: `lanes` (`four`) is set only where the CPU
                    // has AVX-512F/VL (AVX2) and indices fit; the buffers
                    // hold `n` rows, counts and counts of led pairs, and
                    // each bead is in one bin, so each row is written by
                    // one worker.
                    .map(|b| unsafe {
                        if fill.lanes {
                            wide::fill_bin(&fill, b, rows)
                        } else {
                            four::fill_bin(&fill, b, rows)
                        }
                    })
                    .max()
                    .unwrap_or(0)
            } else {
                let led = &mut self.half.led;
                Self::fill_rows(&fill, &mut self.list, &mut self.count, led, stride)
            };
            #[cfg(not(target_arch = "x86_64"))]
            let overflow = {
                let led = &mut self.half.led;
                Self::fill_rows(&fill, &mut self.list, &mut self.count, led, stride)
            };
            if overflow == 0 {
                break;
            }
            // Room for a little growth, so that a denser tissue rarely rebuilds twice.
            self.stride = overflow + overflow / 4 + 2;
        }
        self.rule = Some(rule);
        self.finish(bead_cell, rings, started);
    }

    /// Brings the list up to date once some bead has moved more than half
    /// the skin from its reference position (when
    /// [`crate::integrator::Drifted::beyond`] says so): a partial rebuild
    /// where few beads moved that far, else [`NeighbourList::build`].
    ///
    /// The partial rebuild gives only the movers (the beads farther than
    /// [`MOVER_FRACTION_OF_SKIN`] of the skin from their references) new
    /// reference positions, moves them in the cell grid, and refills the
    /// rows of the beads in the bins around each mover's old and new bin,
    /// which are all the rows a mover can enter, leave or change place in.
    /// Every row is then what a full build on the reference positions
    /// gives, entry for entry and in the same order, as is the half list
    /// (rebuilt from the rows): the list stays a function of the reference
    /// positions, the topology, the domain and the rule, so a checkpoint,
    /// which saves the references, restores it exactly. The list stays
    /// complete: every bead is within half the skin of its reference, so a
    /// pair outside the list radius at the references is still farther
    /// apart than the contact range. Where the movers are more than
    /// [`PARTIAL_REBUILD_LIMIT`] of the beads, the bead count or the rule
    /// changed, the open domain's bins would be laid out differently, or a
    /// refilled row outgrows the stride, or the rows to refill pass
    /// [`REFILL_LIMIT`], the whole list is rebuilt on the current positions
    /// instead.
    pub fn update(
        &mut self,
        pos: &[DVec2],
        bead_cell: &[u32],
        rings: &[Range<u32>],
        domain: &Domain,
        rule: PairRule,
    ) {
        let n = pos.len();
        if self.reference.len() != n || self.count.len() != n || self.rule != Some(rule) {
            return self.build(pos, bead_cell, rings, domain, rule);
        }
        let started = Instant::now();
        let lim = (MOVER_FRACTION_OF_SKIN * self.skin).powi(2);
        self.movers.clear();
        let movers = pos
            .iter()
            .zip(&self.reference)
            .enumerate()
            .filter(|(_, (p, r))| (**p - **r).length_squared() > lim)
            .map(|(i, _)| i as u32);
        self.movers.extend(movers);
        if self.movers.len() as f64 > PARTIAL_REBUILD_LIMIT * n as f64 {
            return self.build(pos, bead_cell, rings, domain, rule);
        }
        for &m in &self.movers {
            self.reference[m as usize] = pos[m as usize];
        }
        if !self.grid.same_layout(&self.reference, domain, rule.cutoff) {
            return self.build(pos, bead_cell, rings, domain, rule);
        }
        // The grid as a build on the new references gives it, and the rows
        // a mover can be in, before or after its move: those of the beads
        // of the bins around its old bin and around its new one. (Only the
        // movers change bins, and each is around its own new bin.)
        self.affected.clear();
        for &m in &self.movers {
            let m = m as usize;
            for moved in [false, true] {
                if moved {
                    self.grid.move_bead(m, self.reference[m], domain);
                }
                let affected = &mut self.affected;
                self.grid.for_each_bin_around(self.grid.bin_of(m), |beads| {
                    affected.extend_from_slice(beads)
                });
            }
            if self.affected.len() as f64 > REFILL_LIMIT * n as f64 + 4096.0 {
                return self.build(pos, bead_cell, rings, domain, rule);
            }
        }
        self.affected.sort_unstable();
        self.affected.dedup();
        let fill = RowFill {
            grid: &self.grid,
            pos: &self.reference,
            bead_cell,
            rings,
            domain,
            rule,
            lanes: !self.scalar && RowFill::lanes_available(n),
            four: !self.scalar && RowFill::four_available(n),
        };
        let rows = Rows {
            list: Disjoint(self.list.as_mut_ptr()),
            count: Disjoint(self.count.as_mut_ptr()),
            led: Disjoint(self.half.led.as_mut_ptr()),
            stride: self.stride,
        };
        let overflow = self
            .affected
            .par_iter()
            .with_min_len(64)
            .map(|&i| {
                let i = i as usize;
                // SAFETY: `affected` holds each bead once, so each row,
                // count and led count is written by one worker; the
                // buffers hold `n` of each (checked above).
                let row = unsafe { rows.row(i) };
                #[cfg(target_arch = "x86_64")]
                let (k, led) = if fill.lanes {
                    // SAFETY: `lanes` is set only where the CPU has
                    // AVX-512F/VL and indices fit; the grid is built on
                    // `fill.pos`.
                    unsafe { wide::fill_row(&fill, i, row) }
                } else if fill.four {
                    // SAFETY: as above, with AVX2.
                    unsafe { four::fill_row(&fill, i, row) }
                } else {
                    fill.scalar_row(i, row)
                };
                #[cfg(not(target_arch = "x86_64"))]
                let (k, led) = fill.scalar_row(i, row);
                // SAFETY: as above.
                unsafe { rows.put(i, k, led) }
            })
            .any(|over| over);
        if overflow {
            return self.build(pos, bead_cell, rings, domain, rule);
        }
        self.finish(bead_cell, rings, started);
        self.partial_rebuilds += 1;
    }

    /// The end of a rebuild, full or partial: the half list from the rows
    /// (where a force loop sums it: [`builds_half_list`], and not for
    /// `scalar` lists), and the count and time of rebuilds.
    fn finish(&mut self, bead_cell: &[u32], rings: &[Range<u32>], started: Instant) {
        let wanted = !self.scalar && builds_half_list();
        let mut half = std::mem::take(&mut self.half);
        half.build(self, bead_cell, rings, wanted);
        debug_assert!(
            half.built || !wanted || self.count.len() >= ENTRY_INDEX as usize,
            "the rows are not symmetric, or the counts of led pairs wrong"
        );
        self.half = half;
        self.rebuilds += 1;
        self.build_seconds += started.elapsed().as_secs_f64();
    }

    /// Fills the rows bead by bead (each worker a run of beads) at the
    /// stride of `list`'s rows, with the counts; returns the longest row
    /// beyond the stride (0 if none). The fill where lanes are not
    /// available, and the reference the lanes' fill by bins is tested
    /// against.
    fn fill_rows(
        fill: &RowFill,
        list: &mut [u32],
        count: &mut [u32],
        led: &mut [u16],
        stride: usize,
    ) -> usize {
        list.par_chunks_mut(stride)
            .zip(count.par_iter_mut())
            .zip(led.par_iter_mut())
            .enumerate()
            .map(|(i, ((row, count), led))| {
                let (k, l) = fill.scalar_row(i, row);
                *count = k.min(stride) as u32;
                *led = l.min(u16::MAX as usize) as u16;
                if k > stride { k } else { 0 }
            })
            .max()
            .unwrap_or(0)
    }

    /// The rows' pairs of beads of different rings, each once, where they
    /// were built (on CPUs with AVX-512 or AVX2, for `forces`' lane loops:
    /// [`builds_half_list`]).
    pub fn half(&self) -> Option<&HalfList> {
        self.half.built.then_some(&self.half)
    }
}

/// The pairs of the rows that join beads of different rings, each once (a
/// half list), and for every row entry, in row order, where its pair is.
///
/// Pair `p` is `(first[p], second[p])` with `first < second`; pairs come in
/// order of `first`, then of `first`'s row. Each row entry of
/// [`NeighbourList::of`] has an entry here: `p` where the bead is the pair's
/// first, `p | PARTNER` where it is the second, and `j | SAME_RING` for a
/// partner `j` of the bead's own ring (those pairs are not in the half
/// list). So a force loop can compute each pair once and still sum each
/// bead's contacts in its row order.
///
/// The entries are stored by groups of eight beads (`8g .. 8g + 8`), as the
/// eight-lane loop reads them: group `g` holds `steps` rows of eight, row
/// `t` the `t`-th entry of each bead in lane order, [`NO_ENTRY`] past a
/// bead's last; `steps` is the longest row of the group.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HalfList {
    first: Vec<u32>,
    second: Vec<u32>,
    /// First pair of each group of eight beads (`⌈n/8⌉ + 1` values), and
    /// of each bead counted from its group's first.
    group_pairs: Vec<u32>,
    lead_offset: Vec<u16>,
    /// The pairs each bead leads, as the row fill counted them (kept
    /// between builds: a partial rebuild refills some rows only).
    led: Vec<u16>,
    /// Start of each group's entries (`⌈n/8⌉ + 1` values).
    group_start: Vec<u32>,
    entries: Vec<u32>,
    /// Per bead, 1 where its row holds a bead of its own ring (a
    /// [`SAME_RING`] entry), else 0.
    same_ring: Vec<u8>,
    built: bool,
}

/// [`HalfList`] entry: no entry (past the end of a bead's row).
pub const NO_ENTRY: u32 = u32::MAX;
/// [`HalfList`] entry flag: the bead is its pair's second bead.
pub const PARTNER: u32 = 1 << 30;
/// [`HalfList`] entry flag: the entry is a bead of the same ring (its index
/// in the low bits), not a pair.
pub const SAME_RING: u32 = 1 << 31;
/// [`HalfList`] entry: the pair or bead index bits.
pub const ENTRY_INDEX: u32 = PARTNER - 1;

/// A pointer into a buffer that parallel workers fill at disjoint indices.
struct Disjoint<T>(*mut T);
// SAFETY: only used where every index is written by exactly one worker
// (`HalfList::build`, the rows' fill by bins).
unsafe impl<T> Send for Disjoint<T> {}
// SAFETY: as above.
unsafe impl<T> Sync for Disjoint<T> {}
impl<T> Clone for Disjoint<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Disjoint<T> {}

impl<T> Disjoint<T> {
    /// Writes `v` at index `k`.
    ///
    /// # Safety
    /// `k` is within the buffer, and no other worker touches index `k`.
    #[inline]
    unsafe fn write(&self, k: usize, v: T) {
        // SAFETY: by the caller's contract.
        unsafe { *self.0.add(k) = v };
    }

    /// The `len` values from index `k`.
    ///
    /// # Safety
    /// They are within the buffer, and no other worker touches them while
    /// the slice lives.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    unsafe fn slice(&self, k: usize, len: usize) -> &mut [T] {
        // SAFETY: by the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.0.add(k), len) }
    }
}

/// The row buffers a fill writes, each bead's by one worker: `stride`
/// entries per bead, the count of each bead's partners and of the pairs it
/// leads.
#[derive(Clone, Copy)]
struct Rows {
    list: Disjoint<u32>,
    count: Disjoint<u32>,
    led: Disjoint<u16>,
    stride: usize,
}

impl Rows {
    /// Bead `i`'s row storage.
    ///
    /// # Safety
    /// Bead `i` is within the buffers, and no other worker fills its row.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    unsafe fn row(&self, i: usize) -> &mut [u32] {
        // SAFETY: by the caller's contract.
        unsafe { self.list.slice(i * self.stride, self.stride) }
    }

    /// Records that bead `i` has `k` partners (as many as fit kept in its
    /// row) and leads `led` pairs; returns whether the row overflowed.
    ///
    /// # Safety
    /// As [`Rows::row`].
    #[inline]
    unsafe fn put(&self, i: usize, k: usize, led: usize) -> bool {
        // SAFETY: by the caller's contract.
        unsafe {
            self.count.write(i, k.min(self.stride) as u32);
            self.led.write(i, led.min(u16::MAX as usize) as u16);
        }
        k > self.stride
    }
}

impl HalfList {
    /// The pairs: first and second beads.
    pub fn pairs(&self) -> (&[u32], &[u32]) {
        (&self.first, &self.second)
    }

    /// Bead `i`'s row entries, in row order (see the type's documentation).
    pub fn entries(&self, i: usize) -> impl Iterator<Item = u32> + '_ {
        let (g, lane) = (i / 8, i % 8);
        let group = &self.entries[self.group_start[g] as usize..self.group_start[g + 1] as usize];
        group
            .chunks_exact(8)
            .map(move |row| row[lane])
            .take_while(|&e| e != NO_ENTRY)
    }

    /// Group `g`'s entries: `steps × 8` values, row `t` the `t`-th entry
    /// of the beads `8g .. 8g + 8` (see the type's documentation).
    #[inline]
    pub fn group(&self, g: usize) -> &[u32] {
        &self.entries[self.group_start[g] as usize..self.group_start[g + 1] as usize]
    }

    /// Where each group's entries start in [`HalfList::all_entries`]
    /// (`⌈n/8⌉ + 1` values, the last their end), for loops that walk the
    /// groups without slicing each.
    #[inline]
    pub fn group_starts(&self) -> &[u32] {
        &self.group_start
    }

    /// Per bead, 1 where its row holds a bead of its own ring (a
    /// [`SAME_RING`] entry), else 0.
    #[inline]
    pub fn same_ring(&self) -> &[u8] {
        &self.same_ring
    }

    /// All groups' entries, group after group (see [`HalfList::group`]).
    #[inline]
    pub fn all_entries(&self) -> &[u32] {
        &self.entries
    }

    /// Builds the half list of `nl`'s rows (complete, so symmetric: `j` is
    /// in `i`'s row exactly when `i` is in `j`'s) from the pairs each bead
    /// leads as the row fill counted them into `led`, if `wanted` and every
    /// index fits the entry bits; otherwise marks it unbuilt.
    fn build(&mut self, nl: &NeighbourList, bead_cell: &[u32], rings: &[Range<u32>], wanted: bool) {
        let n = nl.count.len();
        let groups = n.div_ceil(8);
        let (list, count, stride) = (&nl.list, &nl.count, nl.stride);
        self.built = false;
        if !wanted || n >= ENTRY_INDEX as usize {
            return;
        }
        // Each group's rows of eight (its longest row), and all the rows'
        // entries.
        self.group_start.resize(groups + 1, 0);
        let mut entries = 0usize;
        for g in 0..groups {
            let rows = &count[8 * g..(8 * g + 8).min(n)];
            entries += 8 * rows.iter().max().map_or(0, |&c| c as usize);
            self.group_start[g + 1] = entries.min(u32::MAX as usize) as u32;
        }
        if entries >= ENTRY_INDEX as usize {
            return;
        }
        // The pairs each bead leads (counted by the row fill), by groups of
        // eight: the first pair of bead `i` is its group's first plus the
        // pairs the beads before it in the group lead (`lead_offset[i]`,
        // converted from the counts here).
        self.group_pairs.resize(groups + 1, 0);
        self.lead_offset.resize(n, 0);
        let fits = self.group_pairs[1..]
            .par_iter_mut()
            .zip(self.lead_offset.par_chunks_mut(8))
            .zip(self.led.par_chunks(8))
            .all(|((c, offsets), led)| {
                let mut k = 0u32;
                for (o, &led) in offsets.iter_mut().zip(led) {
                    *o = k as u16;
                    k += led as u32;
                }
                *c = k;
                k <= u16::MAX as u32
            });
        if !fits {
            return;
        }
        for g in 0..groups {
            self.group_pairs[g + 1] += self.group_pairs[g];
        }
        let pairs = self.group_pairs[groups] as usize;
        self.first.resize(pairs, 0);
        self.second.resize(pairs, 0);
        // Every entry is written below (each bead writes its own, the
        // padding past its row included): no need to clear.
        self.entries.resize(entries, NO_ENTRY);
        self.same_ring.resize(n, 0);
        let fill = EntryFill {
            list,
            count,
            stride,
            bead_cell,
            rings,
            group_pairs: &self.group_pairs,
            lead_offset: &self.lead_offset,
            group_start: &self.group_start,
            n,
            first: Disjoint(self.first.as_mut_ptr()),
            second: Disjoint(self.second.as_mut_ptr()),
            out: Disjoint(self.entries.as_mut_ptr()),
            same_ring: Disjoint(self.same_ring.as_mut_ptr()),
        };
        // Every bead writes its entries and the pairs it leads, checks the
        // rows where it reads them, and counts its entries for pairs it is
        // second in: each pair is named by its second bead once (the pair
        // found from the first bead's row, so two entries name two pairs),
        // and then by both beads, where the counts of entries add up to the
        // pairs.
        let seconds = (0..n).into_par_iter().with_min_len(256).map(|i| {
            // SAFETY: the buffers are sized above, and bead `i` writes only
            // its own entries, pairs and flag.
            unsafe { fill.write_entries(i) }
        });
        self.built = seconds.sum::<Option<usize>>() == Some(pairs);
    }
}

/// What [`HalfList::build`] writes each bead's entries from: the rows, the
/// topology, where each group's and bead's pairs and entries start, and the
/// buffers, which every bead writes at its own places.
struct EntryFill<'a> {
    list: &'a [u32],
    count: &'a [u32],
    stride: usize,
    bead_cell: &'a [u32],
    rings: &'a [Range<u32>],
    group_pairs: &'a [u32],
    lead_offset: &'a [u16],
    group_start: &'a [u32],
    n: usize,
    first: Disjoint<u32>,
    second: Disjoint<u32>,
    out: Disjoint<u32>,
    same_ring: Disjoint<u8>,
}

impl EntryFill<'_> {
    /// Bead `i`'s row.
    #[inline]
    fn row(&self, i: usize) -> &[u32] {
        &self.list[i * self.stride..i * self.stride + self.count[i] as usize]
    }

    /// Bead `i`'s ring.
    #[inline]
    fn ring(&self, i: usize) -> &Range<u32> {
        &self.rings[self.bead_cell[i] as usize]
    }

    /// The pairs bead `i` leads: from its first to the next bead's first.
    #[inline]
    fn pairs_of(&self, i: usize) -> Range<usize> {
        let g = i / 8;
        let from = self.group_pairs[g] + self.lead_offset[i] as u32;
        let to = if i % 8 == 7 || i + 1 == self.n {
            self.group_pairs[g + 1]
        } else {
            self.group_pairs[g] + self.lead_offset[i + 1] as u32
        };
        from as usize..to as usize
    }

    /// Where bead `i`'s first entry is (its `t`-th is `8t` further on),
    /// and how many rows of eight its group has.
    #[inline]
    fn place(&self, i: usize) -> (usize, usize) {
        let g = i / 8;
        let steps = (self.group_start[g + 1] - self.group_start[g]) as usize / 8;
        (self.group_start[g] as usize + i % 8, steps)
    }

    /// The entry of bead `i` for its partner `j` of an earlier ring: the
    /// pair `(j, i)`, which is `j`'s pair for the `k`-th of the beads it
    /// leads in its row, `k` counted up to `i`; `None` if `i` is not in
    /// `j`'s row or the pair is not among `j`'s.
    #[inline]
    fn partner_entry(&self, i: usize, j: usize) -> Option<u32> {
        let (row, end) = (self.row(j), self.ring(j).end);
        let at = row.iter().position(|&k| k as usize == i)?;
        let k = row[..at].iter().filter(|&&k| k >= end).count();
        self.partner_pair(j, k)
    }

    /// `j`'s `k`-th pair as its partner's entry, if `j` leads that many.
    #[inline]
    fn partner_pair(&self, j: usize, k: usize) -> Option<u32> {
        let own = self.pairs_of(j);
        (own.start + k < own.end).then_some((own.start + k) as u32 | PARTNER)
    }

    /// Writes bead `i`'s entries, in row order, and the pairs it leads
    /// (bead `i` leads the pair with a partner `j` of another ring above
    /// it: rings being contiguous ranges of beads, `j` at or past the end
    /// of `i`'s ring, which is how the lanes' fill counts them,
    /// `wide::test16`); returns how many of its entries are for pairs it
    /// is second in, or `None` where the rows disagree with the counts (a
    /// partner of an earlier ring without `i` in its row, or not the pairs
    /// `i` was counted to lead).
    ///
    /// # Safety
    /// Bead `i`'s entries, pairs and flag are within the buffers, and no
    /// other worker writes them.
    unsafe fn write_entries(&self, i: usize) -> Option<usize> {
        let ring = self.ring(i).clone();
        let own = self.pairs_of(i);
        let (at, steps) = self.place(i);
        let (mut p, mut seconds, mut same_ring) = (own.start, 0, 0);
        let row = self.row(i);
        for t in 0..steps {
            let e = match row.get(t) {
                None => NO_ENTRY,
                Some(&j) if ring.contains(&j) => {
                    same_ring = 1;
                    j | SAME_RING
                }
                Some(&j) if j >= ring.end => {
                    if p == own.end {
                        return None;
                    }
                    // SAFETY: pair `p` is bead `i`'s own (checked above).
                    unsafe {
                        self.first.write(p, i as u32);
                        self.second.write(p, j);
                    }
                    p += 1;
                    (p - 1) as u32
                }
                Some(&j) => {
                    seconds += 1;
                    self.partner_entry(i, j as usize)?
                }
            };
            // SAFETY: entry `t` of bead `i` is within its group's.
            unsafe { self.out.write(at + 8 * t, e) };
        }
        // SAFETY: bead `i`'s flag, by the caller's contract.
        unsafe { self.same_ring.write(i, same_ring) };
        (p == own.end).then_some(seconds)
    }
}

/// What filling a row reads: the grid built on `pos`, the topology, the
/// domain and the pair rule; and whether the AVX-512 or the AVX2 fill may
/// be used.
struct RowFill<'a> {
    grid: &'a CellGrid,
    pos: &'a [DVec2],
    bead_cell: &'a [u32],
    rings: &'a [Range<u32>],
    domain: &'a Domain,
    rule: PairRule,
    lanes: bool,
    /// Whether the AVX2 fill ([`four`]) may be used (where `lanes` is not).
    four: bool,
}

impl RowFill<'_> {
    /// Whether the CPU has AVX2 (and not AVX-512: [`RowFill::lanes_available`]
    /// takes those) and `beads` fit 32-bit lanes.
    fn four_available(beads: usize) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            beads < (i32::MAX as usize) / 2
                && crate::avx2::available()
                && !Self::lanes_available(beads)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = beads;
            false
        }
    }

    /// Whether the CPU has AVX-512F/VL and `beads` fit 32-bit gather
    /// indices.
    fn lanes_available(beads: usize) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            beads < (i32::MAX as usize) / 2 && crate::avx512::available()
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = beads;
            false
        }
    }

    /// Fills bead `i`'s row with its partners in `rule` (as many as fit)
    /// and returns how many there are (the candidates of the grid in its
    /// order, less `i` itself and the pairs of one ring that `rule` drops,
    /// within the list radius) and how many of them are of later rings
    /// (the pairs `i` leads in the half list).
    fn scalar_row(&self, i: usize, row: &mut [u32]) -> (usize, usize) {
        let RowFill {
            grid,
            pos,
            bead_cell,
            rings,
            domain,
            rule,
            ..
        } = *self;
        let c2 = rule.cutoff * rule.cutoff;
        let ci = bead_cell[i];
        let xi = pos[i];
        let ring_end = rings[ci as usize].end as usize;
        let (mut k, mut led) = (0usize, 0usize);
        grid.for_each_candidate(i, |j| {
            if j == i {
                return;
            }
            if bead_cell[j] == ci {
                if !rule.same_ring {
                    return;
                }
                let r = &rings[ci as usize];
                if ring_distance(i, j, (r.end - r.start) as usize) <= 2 {
                    return;
                }
            }
            if domain.delta(xi, pos[j]).length_squared() < c2 {
                if k < row.len() {
                    row[k] = j as u32;
                }
                k += 1;
                led += usize::from(j >= ring_end);
            }
        });
        (k, led)
    }
}

/// Row filling sixteen candidates at a time with AVX-512: the candidates of
/// all the bins, in their order, are packed into sixteen-lane registers,
/// tested in lanes, and the kept ones stored in candidate order by a
/// compress, so each row is the one the bead-by-bead fill writes
/// (`tests::lanes_fill_the_same_rows`).
///
/// The rows are filled bin by bin ([`fill_bin`]): the beads of one bin
/// share their candidates (the bins around it), so the candidates' indices
/// and positions are copied once into contiguous arrays and each bead of
/// the bin tests them with plain loads, where a bead-by-bead fill gathers
/// the positions of every candidate for every bead.
#[cfg(target_arch = "x86_64")]
mod wide {
    use super::{RowFill, Rows};
    use crate::avx512::{fetch_xy, gather_xy, min_image};
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;

    /// Bead `i`'s side of the test: its index, ring and position in lanes.
    struct Bead {
        iv: __m512i,
        ring_start: __m512i,
        ring_len: __m512i,
        ring_end: __m512i,
        xiv: __m512d,
        yiv: __m512d,
    }

    impl Bead {
        #[target_feature(enable = "avx512f,avx512vl")]
        fn new(f: &RowFill, i: usize) -> Bead {
            let ring = &f.rings[f.bead_cell[i] as usize];
            let xi = f.pos[i];
            Bead {
                iv: _mm512_set1_epi32(i as i32),
                ring_start: _mm512_set1_epi32(ring.start as i32),
                ring_len: _mm512_set1_epi32((ring.end - ring.start) as i32),
                ring_end: _mm512_set1_epi32(ring.end as i32),
                xiv: _mm512_set1_pd(xi.x),
                yiv: _mm512_set1_pd(xi.y),
            }
        }
    }

    /// Tests sixteen candidates `j` (the lanes of `valid`, in lane order)
    /// against bead `b`, their positions given by `xy(half, lanes, j_half)`
    /// eight lanes at a time; appends the kept ones to `row` from `k` (as
    /// many as fit) and returns how many were kept and how many of those
    /// bead `b` leads (of a ring after its own: `EntryFill::write_entries`, rings
    /// being contiguous ranges of beads).
    #[target_feature(enable = "avx512f,avx512vl")]
    #[inline]
    fn test16(
        f: &RowFill,
        b: &Bead,
        j: __m512i,
        valid: __mmask16,
        row: &mut [u32],
        k: usize,
        xy: impl Fn(usize, __mmask8, __m256i) -> (__m512d, __m512d),
    ) -> (usize, usize) {
        let mut keep = valid & _mm512_cmpneq_epi32_mask(j, b.iv);
        let in_ring = _mm512_cmplt_epu32_mask(_mm512_sub_epi32(j, b.ring_start), b.ring_len);
        let excluded = if f.rule.same_ring {
            let diff = _mm512_abs_epi32(_mm512_sub_epi32(j, b.iv));
            let rd = _mm512_min_epu32(diff, _mm512_sub_epi32(b.ring_len, diff));
            in_ring & _mm512_cmple_epu32_mask(rd, _mm512_set1_epi32(2))
        } else {
            in_ring
        };
        keep &= !excluded;
        let c2 = _mm512_set1_pd(f.rule.cutoff * f.rule.cutoff);
        // Distances, eight lanes at a time.
        let mut near: __mmask16 = 0;
        for half in 0..2 {
            let lanes = (keep >> (8 * half)) as __mmask8;
            if lanes == 0 {
                continue;
            }
            let jh = if half == 0 {
                _mm512_castsi512_si256(j)
            } else {
                _mm512_extracti64x4_epi64::<1>(j)
            };
            let (xj, yj) = xy(half, lanes, jh);
            let (dx, dy) = min_image(
                f.domain,
                lanes,
                _mm512_sub_pd(b.xiv, xj),
                _mm512_sub_pd(b.yiv, yj),
            );
            let r2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
            let n8 = lanes & _mm512_cmp_pd_mask::<_CMP_LT_OQ>(r2, c2);
            near |= (n8 as __mmask16) << (8 * half);
        }
        let found = near.count_ones() as usize;
        let led = (near & _mm512_cmpge_epu32_mask(j, b.ring_end)).count_ones() as usize;
        if k + found <= row.len() {
            // SAFETY: `found` values from `k` fit in the row.
            unsafe {
                _mm512_mask_compressstoreu_epi32(row.as_mut_ptr().add(k) as *mut i32, near, j)
            };
        } else {
            // The row overflows: keep what fits, count the rest.
            let mut js = [0u32; 16];
            // SAFETY: the array holds 16 values.
            unsafe { _mm512_storeu_si512(js.as_mut_ptr() as *mut __m512i, j) };
            let kept = (0..16).filter(|l| near & (1 << l) != 0).map(|l| js[l]);
            for (q, jl) in (k..row.len()).zip(kept) {
                row[q] = jl;
            }
        }
        (found, led)
    }

    /// Bead indices packed sixteen to a register, in order: each slice's
    /// beads expanded into the lanes after those already there (a bead has
    /// ~1–3 candidates per bin, so a register per bin would leave most
    /// lanes idle).
    struct Packer {
        /// The register being filled, and how many of its lanes are.
        j: __m512i,
        filled: usize,
    }

    impl Packer {
        #[target_feature(enable = "avx512f")]
        fn new() -> Packer {
            Packer {
                j: _mm512_setzero_si512(),
                filled: 0,
            }
        }

        /// Adds the beads of `beads`, calling `full(register)` for each
        /// register filled.
        #[inline]
        #[target_feature(enable = "avx512f")]
        fn push(&mut self, beads: &[u32], mut full: impl FnMut(__m512i)) {
            let mut rest = beads;
            while !rest.is_empty() {
                let take = rest.len().min(16 - self.filled);
                let lanes = (((1u32 << take) - 1) << self.filled) as __mmask16;
                // SAFETY: the expand reads `take` contiguous values of `rest`.
                self.j = unsafe {
                    _mm512_mask_expandloadu_epi32(self.j, lanes, rest.as_ptr() as *const i32)
                };
                (self.filled, rest) = (self.filled + take, &rest[take..]);
                if self.filled == 16 {
                    full(self.j);
                    self.filled = 0;
                }
            }
        }
    }

    /// [`RowFill::scalar_row`], sixteen candidates at a time, gathering the
    /// candidates' positions; also returns how many pairs bead `i` leads.
    ///
    /// # Safety
    /// The CPU must have AVX-512F/VL and the bead count fit
    /// ([`RowFill::lanes_available`]); the grid must be built on `pos`;
    /// `bead_cell` and `rings` consistent.
    #[target_feature(enable = "avx512f,avx512vl")]
    pub(super) unsafe fn fill_row(f: &RowFill, i: usize, row: &mut [u32]) -> (usize, usize) {
        let b = Bead::new(f, i);
        let flat = f.pos.as_ptr() as *const f64;
        // SAFETY: every candidate is a bead index of `pos`.
        let xy = |_, lanes, jh| unsafe { gather_xy(flat, lanes, jh) };
        let (mut k, mut led) = (0usize, 0usize);
        // The candidates of all the bins, in their order, sixteen to a
        // register.
        let mut pack = Packer::new();
        f.grid.for_each_bin(i, |bin| {
            pack.push(bin, |j| {
                let (found, l) = test16(f, &b, j, 0xffff, row, k, xy);
                (k, led) = (k + found, led + l);
            });
        });
        let (j, filled) = (pack.j, pack.filled);
        if filled > 0 {
            let (found, l) = test16(f, &b, j, ((1u32 << filled) - 1) as __mmask16, row, k, xy);
            (k, led) = (k + found, led + l);
        }
        (k, led)
    }

    /// Most candidates a bin's copy holds; a bin with more around it
    /// (a very dense tissue) fills its beads' rows with [`fill_row`].
    /// Tests hold fewer, so that their tissues (~36 candidates per bin)
    /// take both ways.
    #[cfg(not(test))]
    const CANDIDATES: usize = 256;
    #[cfg(test)]
    const CANDIDATES: usize = 40;

    /// Fills the rows of the beads of bin `bin` ([`RowFill::scalar_row`]'s
    /// rows) and their counts into `out`; returns the longest row beyond
    /// the stride (0 if none).
    ///
    /// # Safety
    /// As [`fill_row`]; `out` holds a row, a count and a led count for
    /// every bead, and no other worker writes those of this bin's beads.
    #[target_feature(enable = "avx512f,avx512vl")]
    pub(super) unsafe fn fill_bin(f: &RowFill, bin: usize, out: Rows) -> usize {
        let members = f.grid.beads_of(bin);
        if members.is_empty() {
            return 0;
        }
        // The candidates of the bins around, in their order: indices and
        // positions, contiguous. They are put together sixteen to a
        // register (expanded from the bins' slices) and stored a register
        // at a time, as the beads' tests below load them: a register loaded
        // from values just stored one by one waits for those stores to
        // leave the core, where one stored whole is forwarded to it.
        let mut cj = [MaybeUninit::<u32>::uninit(); CANDIDATES];
        let mut cx = [MaybeUninit::<f64>::uninit(); CANDIDATES];
        let mut cy = [MaybeUninit::<f64>::uninit(); CANDIDATES];
        let mut m = 0usize;
        let mut pack = Packer::new();
        let mut fits = true;
        let fetch = crate::forces::Fetch::fastest();
        let flat = f.pos.as_ptr() as *const f64;
        // Stores the register's `filled` candidates (and their positions)
        // at `m`.
        let mut store = |j: __m512i, filled: usize, m: usize| {
            let lanes = ((1u32 << filled) - 1) as __mmask16;
            // SAFETY: `m + 16 <= CANDIDATES` (checked by the callers); the
            // lanes' indices are bead indices of `pos`.
            unsafe {
                _mm512_storeu_si512(cj.as_mut_ptr().add(m) as *mut __m512i, j);
                for half in 0..2 {
                    let (xj, yj) = fetch_xy(
                        fetch,
                        flat,
                        (lanes >> (8 * half)) as __mmask8,
                        if half == 0 {
                            _mm512_castsi512_si256(j)
                        } else {
                            _mm512_extracti64x4_epi64::<1>(j)
                        },
                    );
                    _mm512_storeu_pd(cx.as_mut_ptr().add(m + 8 * half) as *mut f64, xj);
                    _mm512_storeu_pd(cy.as_mut_ptr().add(m + 8 * half) as *mut f64, yj);
                }
            }
        };
        f.grid.for_each_bin_around(bin, |beads| {
            if !fits || m + pack.filled + beads.len() + 16 > CANDIDATES {
                fits = false;
                return;
            }
            pack.push(beads, |j| {
                store(j, 16, m);
                m += 16;
            });
        });
        if fits && pack.filled > 0 {
            store(pack.j, pack.filled, m);
            m += pack.filled;
        }
        let mut longest = 0usize;
        for &i in members {
            let i = i as usize;
            // SAFETY: bead `i`'s row and counts are within the buffers and
            // written by this worker alone (by the caller's contract).
            let row = unsafe { out.row(i) };
            let (k, led) = if fits {
                let b = Bead::new(f, i);
                let (mut k, mut led) = (0usize, 0usize);
                for c in (0..m).step_by(16) {
                    let valid = if m - c >= 16 {
                        0xffff
                    } else {
                        ((1u32 << (m - c)) - 1) as __mmask16
                    };
                    // SAFETY: lanes `c .. c + 16` of `valid` are within the
                    // `m` written candidates; masked-off lanes are not read.
                    let j = unsafe {
                        _mm512_maskz_loadu_epi32(valid, cj.as_ptr().add(c) as *const i32)
                    };
                    let xy = |half: usize, lanes: __mmask8, _| {
                        let at = c + 8 * half;
                        // SAFETY: as above, eight lanes from `at`.
                        unsafe {
                            (
                                _mm512_maskz_loadu_pd(lanes, cx.as_ptr().add(at) as *const f64),
                                _mm512_maskz_loadu_pd(lanes, cy.as_ptr().add(at) as *const f64),
                            )
                        }
                    };
                    let (found, l) = test16(f, &b, j, valid, row, k, xy);
                    (k, led) = (k + found, led + l);
                }
                (k, led)
            } else {
                // SAFETY: by the caller's contract.
                unsafe { fill_row(f, i, row) }
            };
            // SAFETY: as above.
            if unsafe { out.put(i, k, led) } {
                longest = longest.max(k);
            }
        }
        longest
    }
}

/// Row filling four candidates at a time with AVX2, bin by bin as
/// [`wide::fill_bin`]: the candidates of the bins around a bin (indices
/// and positions) are copied once into contiguous arrays, each bead of the
/// bin tests them four to a register with plain loads, and the kept ones
/// are packed in candidate order by a byte shuffle (AVX2 has no compress
/// store), so each row is the one the bead-by-bead fill writes
/// (`tests::lanes_fill_the_same_rows`).
#[cfg(target_arch = "x86_64")]
mod four {
    use super::{RowFill, Rows};
    use crate::avx2::{Images, bits, bits32, first_lanes, wide};
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;

    /// Most candidates a bin's copy holds; a bin with more around it fills
    /// its beads' rows bead by bead. Tests hold fewer, so that their
    /// tissues (~36 candidates per bin) take both ways.
    #[cfg(not(test))]
    const CANDIDATES: usize = 256;
    #[cfg(test)]
    const CANDIDATES: usize = 40;

    /// The byte shuffle that packs the 32-bit lanes of each 4-bit mask to
    /// the front, in lane order.
    const PACK: [[u8; 16]; 16] = {
        let mut t = [[0x80u8; 16]; 16];
        let mut m = 0;
        while m < 16 {
            let (mut lane, mut to) = (0, 0);
            while lane < 4 {
                if m & (1 << lane) != 0 {
                    let mut b = 0;
                    while b < 4 {
                        t[m][4 * to + b] = (4 * lane + b) as u8;
                        b += 1;
                    }
                    to += 1;
                }
                lane += 1;
            }
            m += 1;
        }
        t
    };

    /// Candidates copied contiguously, in their order, with three lanes of
    /// padding (never kept: `first_lanes` masks them). (Their count is kept
    /// apart: a zeroed count beside the arrays let the compiler clear an
    /// array with it.)
    struct Candidates {
        j: [MaybeUninit<u32>; CANDIDATES + 3],
        x: [MaybeUninit<f64>; CANDIDATES + 3],
        y: [MaybeUninit<f64>; CANDIDATES + 3],
    }

    impl Candidates {
        /// Room for the candidates (nothing written yet).
        fn new() -> Candidates {
            Candidates {
                j: [MaybeUninit::uninit(); CANDIDATES + 3],
                x: [MaybeUninit::uninit(); CANDIDATES + 3],
                y: [MaybeUninit::uninit(); CANDIDATES + 3],
            }
        }

        /// Copies the beads of the bins around bin `bin`, in their order,
        /// and returns how many; `None` if there are more than
        /// [`CANDIDATES`].
        fn around(&mut self, f: &RowFill, bin: usize) -> Option<usize> {
            let c = self;
            let (mut m, mut fits) = (0, true);
            f.grid.for_each_bin_around(bin, |beads| {
                if !fits || m + beads.len() > CANDIDATES {
                    fits = false;
                    return;
                }
                for &j in beads {
                    let p = f.pos[j as usize];
                    (c.j[m], c.x[m], c.y[m]) = (
                        MaybeUninit::new(j),
                        MaybeUninit::new(p.x),
                        MaybeUninit::new(p.y),
                    );
                    m += 1;
                }
            });
            for q in m..m + 3 {
                (c.j[q], c.x[q], c.y[q]) = (
                    MaybeUninit::new(0),
                    MaybeUninit::new(0.0),
                    MaybeUninit::new(0.0),
                );
            }
            fits.then_some(m)
        }
    }

    /// Bead `i`'s row from the `m` candidates `c` of its bin
    /// ([`RowFill::scalar_row`]'s row and counts), folding separations by
    /// `images` (`f.domain`'s).
    ///
    /// # Safety
    /// The CPU must have AVX2; `c` must hold the candidates of bead `i`'s
    /// bin.
    #[target_feature(enable = "avx2")]
    unsafe fn row_of(
        f: &RowFill,
        images: &Images,
        i: usize,
        c: &Candidates,
        m: usize,
        row: &mut [u32],
    ) -> (usize, usize) {
        let c2 = _mm256_set1_pd(f.rule.cutoff * f.rule.cutoff);
        let ring = &f.rings[f.bead_cell[i] as usize];
        let xi = f.pos[i];
        let iv = _mm_set1_epi32(i as i32);
        let (start, end) = (
            _mm_set1_epi32(ring.start as i32),
            _mm_set1_epi32(ring.end as i32),
        );
        let len = _mm_set1_epi32((ring.end - ring.start) as i32);
        let (xiv, yiv) = (_mm256_set1_pd(xi.x), _mm256_set1_pd(xi.y));
        let (mut k, mut led) = (0usize, 0usize);
        for q in (0..m).step_by(4) {
            // SAFETY: lanes `q .. q + 4` are within the `m + 3` values
            // written.
            let (j, xj, yj) = unsafe {
                (
                    _mm_loadu_si128(c.j.as_ptr().add(q) as *const __m128i),
                    _mm256_loadu_pd(c.x.as_ptr().add(q) as *const f64),
                    _mm256_loadu_pd(c.y.as_ptr().add(q) as *const f64),
                )
            };
            // Candidates other than `i`, less the pairs of its ring that
            // the rule drops (ring distance ≤ 2, or all).
            let mut keep = _mm_andnot_si128(_mm_cmpeq_epi32(j, iv), first_lanes(m - q));
            let in_ring = _mm_andnot_si128(_mm_cmpgt_epi32(start, j), _mm_cmpgt_epi32(end, j));
            let excluded = if f.rule.same_ring {
                let diff = _mm_abs_epi32(_mm_sub_epi32(j, iv));
                let rd = _mm_min_epi32(diff, _mm_sub_epi32(len, diff));
                _mm_and_si128(in_ring, _mm_cmpgt_epi32(_mm_set1_epi32(3), rd))
            } else {
                in_ring
            };
            keep = _mm_andnot_si128(excluded, keep);
            let lanes = wide(keep);
            let (dx, dy) = images.fold(lanes, _mm256_sub_pd(xiv, xj), _mm256_sub_pd(yiv, yj));
            let r2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
            let near = bits(_mm256_and_pd(lanes, _mm256_cmp_pd::<_CMP_LT_OQ>(r2, c2)));
            if near == 0 {
                continue;
            }
            let found = near.count_ones() as usize;
            let later = bits32(_mm_cmpgt_epi32(j, _mm_sub_epi32(end, _mm_set1_epi32(1))));
            led += (near & later).count_ones() as usize;
            // SAFETY: the table has a shuffle for every 4-bit mask.
            let packed = unsafe {
                let shuffle = _mm_loadu_si128(PACK[near as usize].as_ptr() as *const __m128i);
                _mm_shuffle_epi8(j, shuffle)
            };
            if k + found <= row.len() {
                // SAFETY: the `found` values from `k` fit in the row; the
                // masked store writes no other (as the bead-by-bead fill,
                // which leaves the rest as is).
                unsafe {
                    _mm_maskstore_epi32(
                        row.as_mut_ptr().add(k) as *mut i32,
                        first_lanes(found),
                        packed,
                    )
                };
            } else {
                // Near the row's end: keep what fits, count the rest.
                let mut js = [0u32; 4];
                // SAFETY: the array holds 4 values.
                unsafe { _mm_storeu_si128(js.as_mut_ptr() as *mut __m128i, packed) };
                for (q, &jl) in (k..row.len()).zip(&js[..found]) {
                    row[q] = jl;
                }
            }
            k += found;
        }
        (k, led)
    }

    /// Fills the rows of the beads of bin `bin` ([`RowFill::scalar_row`]'s
    /// rows) and their counts into `out`; returns the longest row beyond
    /// the stride (0 if none).
    ///
    /// # Safety
    /// The CPU must have AVX2 and the bead count fit
    /// ([`RowFill::four_available`]); the grid must be built on `f.pos`;
    /// `out` holds a row, a count and a led count for every bead, and no
    /// other worker writes those of this bin's beads.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn fill_bin(f: &RowFill, bin: usize, out: Rows) -> usize {
        let members = f.grid.beads_of(bin);
        if members.is_empty() {
            return 0;
        }
        let mut c = Candidates::new();
        let m = c.around(f, bin);
        let images = Images::of(f.domain);
        let mut longest = 0usize;
        for &i in members {
            let i = i as usize;
            // SAFETY: bead `i`'s row and counts are within the buffers and
            // written by this worker alone (by the caller's contract); the
            // candidates are those of its bin.
            let row = unsafe { out.row(i) };
            let (k, led) = match m {
                Some(m) => unsafe { row_of(f, &images, i, &c, m, row) },
                None => f.scalar_row(i, row),
            };
            // SAFETY: as above.
            if unsafe { out.put(i, k, led) } {
                longest = longest.max(k);
            }
        }
        longest
    }

    /// Bead `i`'s row alone ([`RowFill::scalar_row`]), for partial
    /// rebuilds: the candidates of its bin copied, then tested.
    ///
    /// # Safety
    /// As [`fill_bin`].
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn fill_row(f: &RowFill, i: usize, row: &mut [u32]) -> (usize, usize) {
        let mut c = Candidates::new();
        match c.around(f, f.grid.bin_of[i] as usize) {
            // SAFETY: the candidates are those of bead `i`'s bin.
            Some(m) => unsafe { row_of(f, &Images::of(f.domain), i, &c, m, row) },
            None => f.scalar_row(i, row),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DomainKind;
    use crate::random::{Event, Stream};

    #[test]
    fn lanes_fill_the_same_rows() {
        // Rows must be equal entry for entry (their order fixes the order of
        // the force sums), with the same overflow and stride growth: a
        // confluent tissue, a random periodic mixture (pairs across the
        // boundary), an open one, with and without same-ring pairs, and a
        // small starting stride that overflows.
        use crate::config::Scenario;
        let confluent = crate::bench::confluent_tissue(&Scenario::default(), 3000, 2);
        let mut mixture = crate::bench::growing_tissue(&Scenario::default(), 3000, 3).unwrap();
        let mut open = Scenario::default();
        open.domain.kind = DomainKind::Open;
        let mut open = crate::simulation::Simulation::new(open).unwrap();
        for sim in [&mut mixture, &mut open] {
            for _ in 0..200 {
                sim.step().unwrap();
            }
        }
        // Rings flattened to a third of their height: pairs of one ring at
        // every distance along it come within range.
        let mut flat = crate::bench::confluent_tissue(&Scenario::default(), 3000, 4);
        for p in &mut flat.tissue.pos {
            p.y *= 0.3;
        }
        for sim in [&confluent, &mixture, &open, &flat] {
            let t = &sim.tissue;
            for same_ring in [true, false] {
                let rule = PairRule {
                    same_ring,
                    ..sim.pair_rule()
                };
                for stride in [8, 1] {
                    let build = |scalar: bool| {
                        let mut nl = NeighbourList::new(sim.neighbours.skin());
                        nl.stride = stride;
                        nl.scalar = scalar;
                        nl.build(&t.pos, &t.bead_cell, &t.rings, &sim.model.domain, rule);
                        nl
                    };
                    let (a, b) = (build(true), build(false));
                    // Where the CPU has AVX-512 or AVX2, the second build
                    // took a lane fill (else the test compares one fill
                    // with itself).
                    let n = t.n_beads();
                    #[cfg(target_arch = "x86_64")]
                    assert_eq!(
                        RowFill::lanes_available(n) || RowFill::four_available(n),
                        crate::avx512::available() || crate::avx2::available()
                    );
                    assert!(a.count.iter().any(|&c| c > 0));
                    assert_eq!(a.stride, b.stride);
                    assert_eq!(a.count, b.count);
                    assert_eq!(a.list, b.list);
                }
            }
        }
    }

    #[test]
    fn the_half_list_holds_each_pair_of_different_rings_once() {
        // Every row entry names its pair (or its same-ring partner), each
        // pair is named by exactly its two beads, first < second, in order
        // of the first bead and its row: a random periodic mixture (pairs
        // across the boundary) and flattened rings (same-ring entries).
        use crate::config::Scenario;
        let mut mixture = crate::bench::growing_tissue(&Scenario::default(), 3000, 3).unwrap();
        for _ in 0..200 {
            mixture.step().unwrap();
        }
        let mut flat = crate::bench::confluent_tissue(&Scenario::default(), 3000, 4);
        for p in &mut flat.tissue.pos {
            p.y *= 0.3;
        }
        flat.set_terms(flat.terms);
        if !builds_half_list() {
            assert!(mixture.neighbours.half().is_none());
            return;
        }
        for sim in [&mixture, &flat] {
            let (nl, t) = (&sim.neighbours, &sim.tissue);
            let h = nl.half().expect("built where the CPU has AVX-512 or AVX2");
            let (first, second) = h.pairs();
            let mut named = vec![0u8; first.len()];
            let (mut same, mut expected) = (0, 0);
            for i in 0..t.n_beads() {
                assert_eq!(h.entries(i).count(), nl.of(i).len());
                for (&j, en) in nl.of(i).iter().zip(h.entries(i)) {
                    if t.bead_cell[i] == t.bead_cell[j as usize] {
                        assert_eq!(en, j | SAME_RING);
                        same += 1;
                        continue;
                    }
                    let p = (en & ENTRY_INDEX) as usize;
                    let pair = (first[p] as usize, second[p]);
                    if en & PARTNER == 0 {
                        assert_eq!(pair, (i, j), "bead {i}");
                        expected += 1;
                        // In order of the first bead, then of its row.
                        assert_eq!(p, expected - 1);
                    } else {
                        assert_eq!((pair.0 as u32, pair.1 as usize), (j, i), "bead {i}");
                    }
                    named[p] += 1;
                }
            }
            assert!(first.iter().zip(second).all(|(a, b)| a < b));
            assert!(
                named.iter().all(|&k| k == 2),
                "each pair named by its two beads"
            );
            assert!(!first.is_empty());
            if std::ptr::eq(sim, &flat) {
                assert!(same > 0, "flattened rings have same-ring entries");
            }
        }
    }

    #[test]
    fn a_partial_rebuild_gives_the_list_of_a_full_build() {
        // A few beads moved past a quarter of the skin (some across bins),
        // in a confluent tissue (every bead in contact) in its periodic box
        // and in an open domain, and in a periodic mixture (pairs across
        // the boundary), rows filled in lanes and bead by bead: the partial
        // rebuild must give the grid, the rows and the half list that a
        // full build on its reference positions gives, entry for entry.
        use crate::config::Scenario;
        let confluent = crate::bench::confluent_tissue(&Scenario::default(), 3000, 2);
        let mut mixture = crate::bench::growing_tissue(&Scenario::default(), 3000, 3).unwrap();
        for _ in 0..200 {
            mixture.step().unwrap();
        }
        let open = Domain {
            kind: DomainKind::Open,
            ..confluent.model.domain
        };
        let mut s = Stream::new(7, Event::Placement, 0, 0);
        for (sim, domain) in [
            (&confluent, confluent.model.domain),
            (&confluent, open),
            (&mixture, mixture.model.domain),
        ] {
            let t = &sim.tissue;
            let n = t.n_beads();
            let skin = sim.neighbours.skin();
            let (lo, hi) = t.pos.iter().fold(
                (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            );
            for scalar in [false, true] {
                let mut nl = NeighbourList::new(skin);
                nl.scalar = scalar;
                // Room for the rows a far jump lengthens (a row past the
                // stride makes a full build instead).
                nl.stride = 16;
                let rule = sim.pair_rule();
                nl.build(&t.pos, &t.bead_cell, &t.rings, &domain, rule);
                // Two rounds of moves: 1% of the beads (away from the open
                // tissue's edges, whose bounding box would change) by 0.3
                // to 2 skins, one in ten of them by 1 to 3 list radii (out
                // of the rows around its old place), and some beads by less
                // than a quarter skin.
                let mut pos = t.pos.clone();
                for round in 0..2 {
                    for k in 0..n / 100 {
                        let i = (s.uniform() * n as f64) as usize % n;
                        let p = pos[i];
                        let edge = 4.0 * rule.cutoff;
                        if (p - lo).min_element() < edge || (hi - p).min_element() < edge {
                            continue;
                        }
                        let a = s.uniform() * std::f64::consts::TAU;
                        let r = if k % 10 == 0 {
                            rule.cutoff * (1.0 + 2.0 * s.uniform())
                        } else {
                            skin * (0.3 + 1.7 * s.uniform())
                        };
                        pos[i] += DVec2::new(a.cos(), a.sin()) * r;
                        let j = (s.uniform() * n as f64) as usize % n;
                        let q = pos[j];
                        if (q - lo).min_element() > edge && (hi - q).min_element() > edge {
                            pos[j] += DVec2::splat(0.1 * skin);
                        }
                    }
                    let before = nl.partial_rebuilds;
                    nl.update(&pos, &t.bead_cell, &t.rings, &domain, rule);
                    assert_eq!(nl.partial_rebuilds, before + 1, "round {round}: partial");
                    assert!((0..n).any(|i| nl.reference[i] != t.pos[i]));
                    let mut full = NeighbourList::new(skin);
                    full.scalar = scalar;
                    full.build(&nl.reference, &t.bead_cell, &t.rings, &domain, rule);
                    // (Compared without printing the arrays.)
                    let grid = |l: &NeighbourList| {
                        (
                            l.grid.start.clone(),
                            l.grid.beads.clone(),
                            l.grid.bin_of.clone(),
                        )
                    };
                    assert!(grid(&nl) == grid(&full), "grids differ, round {round}");
                    for i in 0..n {
                        assert_eq!(nl.of(i), full.of(i), "bead {i}, round {round}");
                    }
                    assert!(nl.half() == full.half(), "half lists differ, round {round}");
                    assert_eq!(nl.half().is_some(), !scalar && builds_half_list());
                }
            }
        }
    }

    #[test]
    fn an_asymmetric_list_leaves_the_half_list_unbuilt() {
        // Each bead writes its own entries, finding the pairs it is second
        // in from its partners' rows: a row that lost a partner of an
        // earlier ring (whose row still names the bead), or that names a
        // partner whose row does not name it, must leave the half list
        // unbuilt (the force loop then takes the rows), and the intact list
        // builds it.
        use crate::config::Scenario;
        if !builds_half_list() {
            return;
        }
        let sim = crate::bench::confluent_tissue(&Scenario::default(), 3000, 2);
        let t = &sim.tissue;
        let nl = sim.neighbours.clone();
        assert!(nl.half().is_some());
        let earlier = |i: usize| {
            let ring = &t.rings[t.bead_cell[i] as usize];
            nl.of(i).iter().position(|&j| j < ring.start)
        };
        let i = (0..t.n_beads())
            .find(|&i| earlier(i).is_some())
            .expect("a bead with a partner of an earlier ring");
        let ring = t.rings[t.bead_cell[i] as usize].clone();
        let k = i * nl.stride + earlier(i).unwrap();
        let partner = nl.list[k] as usize;
        // The partner replaced by a bead of its own ring; then the partner's
        // row, which names `i`, replaced by the row without it.
        let own = ring.end - 1 - (ring.end - 1 == i as u32) as u32;
        let mut lost = nl.clone();
        lost.list[k] = own;
        let mut unnamed = nl.clone();
        let pk = partner * nl.stride;
        let at = nl
            .of(partner)
            .iter()
            .position(|&j| j as usize == i)
            .unwrap();
        unnamed.list[pk + at] = t.rings[t.bead_cell[partner] as usize].start;
        for (what, mut broken) in [("lost", lost), ("unnamed", unnamed), ("intact", nl.clone())] {
            let mut h = std::mem::take(&mut broken.half);
            h.build(&broken, &t.bead_cell, &t.rings, true);
            assert_eq!(h.built, what == "intact", "{what}");
        }
    }

    #[test]
    fn the_grid_holds_beads_by_bin_then_index() {
        // What `CellGrid::move_bead` keeps and the rows' candidate order
        // rests on: the beads come by bin and, within a bin, by index, and
        // each bin's slice holds exactly its beads.
        let domain = Domain {
            kind: DomainKind::Periodic,
            size: DVec2::new(40.0, 30.0),
            wall_stiffness: 0.0,
            wall_range: 0.0,
        };
        let mut s = Stream::new(13, Event::Placement, 0, 0);
        let pos: Vec<DVec2> = (0..30_000)
            .map(|_| DVec2::new(s.uniform() * 44.0 - 2.0, s.uniform() * 33.0 - 1.5))
            .collect();
        let mut grid = CellGrid::default();
        grid.build(&pos, &domain, 0.19);
        let mut want: Vec<u32> = (0..pos.len() as u32).collect();
        want.sort_by_key(|&i| (grid.bin_of[i as usize], i));
        assert!(grid.beads == want, "beads out of order");
        for b in 0..grid.bins() {
            assert!(
                grid.beads_of(b)
                    .iter()
                    .all(|&i| grid.bin_of[i as usize] as usize == b)
            );
        }
        assert_eq!(grid.start[grid.bins()] as usize, pos.len());
    }

    #[test]
    fn moving_a_bead_keeps_the_grid_a_build_gives() {
        // Beads moved one by one to random places (any bin, up or down the
        // storage): after each move the grid equals a fresh build.
        let domain = Domain {
            kind: DomainKind::Periodic,
            size: DVec2::new(3.0, 2.0),
            wall_stiffness: 0.0,
            wall_range: 0.0,
        };
        let mut s = Stream::new(9, Event::Placement, 0, 0);
        let mut pos: Vec<DVec2> = (0..500)
            .map(|_| DVec2::new(s.uniform(), s.uniform()) * domain.size)
            .collect();
        let mut grid = CellGrid::default();
        grid.build(&pos, &domain, 0.19);
        for _ in 0..300 {
            let i = (s.uniform() * 500.0) as usize % 500;
            pos[i] = DVec2::new(s.uniform() * 3.6 - 0.3, s.uniform() * 2.4 - 0.2);
            grid.move_bead(i, pos[i], &domain);
            let mut fresh = CellGrid::default();
            fresh.build(&pos, &domain, 0.19);
            assert!(grid.same_layout(&pos, &domain, 0.19));
            let same = (&grid.start, &grid.beads, &grid.bin_of)
                == (&fresh.start, &fresh.beads, &fresh.bin_of);
            assert!(same, "the grid after moving bead {i} is not a build's");
        }
    }

    fn brute(pos: &[DVec2], domain: &Domain, cutoff: f64, i: usize) -> Vec<u32> {
        let mut v: Vec<u32> = (0..pos.len())
            .filter(|&j| j != i && domain.delta(pos[i], pos[j]).length() < cutoff)
            .map(|j| j as u32)
            .collect();
        v.sort();
        v
    }

    #[test]
    fn interior_bins_give_the_stencils_slices() {
        let domain = Domain {
            kind: DomainKind::Periodic,
            size: DVec2::new(3.0, 2.0),
            wall_stiffness: 0.0,
            wall_range: 0.0,
        };
        let mut s = Stream::new(5, Event::Placement, 0, 0);
        let pos: Vec<DVec2> = (0..900)
            .map(|_| DVec2::new(s.uniform(), s.uniform()) * domain.size)
            .collect();
        for kind in [DomainKind::Periodic, DomainKind::Open] {
            let mut grid = CellGrid::default();
            grid.build(&pos, &Domain { kind, ..domain }, 0.19);
            assert!(grid.bins.nx > 3 && grid.bins.ny > 3);
            for b in 0..grid.bins() {
                let (mut fast, mut general) = (vec![], vec![]);
                grid.for_each_bin_around(b, |s| fast.push(s.to_vec()));
                grid.for_each_bin_by_stencil(b, |s| general.push(s.to_vec()));
                assert_eq!(fast, general, "{kind:?} bin {b}");
            }
        }
    }

    #[test]
    fn cell_list_equals_brute_force() {
        for (kind, size) in [
            (DomainKind::Periodic, DVec2::new(3.0, 2.0)),
            (DomainKind::Periodic, DVec2::new(0.5, 2.0)), // fewer than 3 bins along x
            (DomainKind::Open, DVec2::new(3.0, 2.0)),
        ] {
            let domain = Domain {
                kind,
                size,
                wall_stiffness: 0.0,
                wall_range: 0.0,
            };
            let mut s = Stream::new(11, Event::Placement, 0, 0);
            let n = 600;
            // Some beads outside the box, to exercise wrapping.
            let pos: Vec<DVec2> = (0..n)
                .map(|_| DVec2::new(s.uniform() * 1.2 - 0.1, s.uniform() * 1.2 - 0.1) * size)
                .collect();
            let bead_cell: Vec<u32> = (0..n as u32).collect(); // every bead its own cell
            let rings: Vec<Range<u32>> = (0..n as u32).map(|i| i..i + 1).collect();
            let cutoff = 0.19;
            let mut nl = NeighbourList::new(0.0);
            nl.build(
                &pos,
                &bead_cell,
                &rings,
                &domain,
                PairRule {
                    cutoff,
                    same_ring: true,
                },
            );
            for i in 0..n {
                let mut got = nl.of(i).to_vec();
                got.sort();
                assert_eq!(got, brute(&pos, &domain, cutoff, i), "{kind:?} bead {i}");
            }
        }
    }
}
