//! The run-time check that earns the SIMD paths their place
//! ([`crate::simd`]): before the lane loops run for the first time, a small
//! built-in tissue is stepped with them and with the bead-by-bead loops,
//! and they are used only where every bit agrees.
//!
//! [`resolve`] chooses the level once per process:
//!
//! - `auto` (the default): the best level the CPU has whose check passes.
//!   The check steps two tissues of 16 rings ([`check`]) bead by bead and
//!   with the candidate's lanes, both ways of fetching, comparing positions,
//!   velocities, forces, contact forces and every neighbour row bit for bit
//!   after each step. On a difference it logs a warning that names the path
//!   (the integrator, the neighbour fill or the force loop), the step, the
//!   bead and the two values, and tries the next level down. It takes a few
//!   milliseconds.
//! - `scalar`, `avx2`, `avx512`, set by `CEDEM_SIMD` or `cedem --simd`:
//!   that level (capped at what the CPU has), so that a machine can run the
//!   whole test suite on each path. The check still runs and warns, but a
//!   forced level is used even where it fails, so that the tests show the
//!   difference.

use crate::config::{DomainKind, Scenario};
use crate::forces::{Contacts, Fetch, ForceLoop, Terms};
#[cfg(test)]
use crate::simd::Fault;
use crate::simd::{Choice, ENV, Request, Simd, TestFault, at_level};
use crate::simulation::Simulation;
use glam::DVec2;
use std::time::{Duration, Instant};

/// Chooses the SIMD level of this process, once ([`crate::simd::choice`]):
/// the check of the level asked for, or of each the CPU has from the best
/// down (see the module documentation). Every entry point calls it before
/// its first step.
pub fn resolve() -> &'static Choice {
    crate::simd::choose_once(|request| {
        // On a thread of its own, with a pool of its own: whatever pool
        // the caller works in is left alone.
        std::thread::spawn(move || choose(request, None))
            .join()
            .unwrap_or_else(|_| Choice {
                request,
                level: Simd::Scalar,
                failures: vec![(Simd::best_on_this_cpu(), "the check panicked".into())],
                took: Duration::ZERO,
            })
    })
}

/// Chooses the level for `request`, checking the candidates from the best
/// the CPU has (or the forced one) down, with `fault` injected (tests).
fn choose(request: Request, fault: Option<TestFault>) -> Choice {
    let started = Instant::now();
    let best = Simd::best_on_this_cpu();
    let mut failures = Vec::new();
    let level = match request {
        Request::Force(s) if !s.on_this_cpu() => {
            tracing::warn!(
                "{ENV}={}: this CPU does not have the instructions of {}; using {}",
                s.name(),
                s.paths(),
                best.name()
            );
            best
        }
        Request::Force(Simd::Scalar) => Simd::Scalar,
        Request::Force(s) => {
            if let Err(e) = run_check(s, fault) {
                tracing::warn!(
                    "{} differ from the bead-by-bead loops: {e}; used anyway, as {ENV} or \
                     --simd forces {}",
                    s.paths(),
                    s.name()
                );
                failures.push((s, e));
            }
            s
        }
        Request::Auto => {
            let mut chosen = Simd::Scalar;
            for s in Simd::ALL
                .into_iter()
                .filter(|&s| s <= best && s != Simd::Scalar)
            {
                match run_check(s, fault) {
                    Ok(_) => {
                        chosen = s;
                        break;
                    }
                    Err(e) => {
                        tracing::warn!(
                            "{} differ from the bead-by-bead loops: {e}; falling back to a \
                             lower level ({ENV}={} forces them)",
                            s.paths(),
                            s.name()
                        );
                        failures.push((s, e));
                    }
                }
            }
            chosen
        }
    };
    let took = started.elapsed();
    tracing::debug!(
        "SIMD level {} ({} checked in {:.1} ms)",
        level.name(),
        level.paths(),
        took.as_secs_f64() * 1e3
    );
    Choice {
        request,
        level,
        failures,
        took,
    }
}

/// What a check's tissues exercised, summed over them (for its tests).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Coverage {
    /// Steps compared.
    pub steps: u64,
    /// Steps where the candidate's force loop was its lane loop.
    pub lane_steps: u64,
    /// Partial rebuilds of the neighbour list.
    pub partial_rebuilds: u64,
    /// Full rebuilds (the first builds included).
    pub full_rebuilds: u64,
    /// Neighbour pairs of one ring (self-repulsion), at the last step.
    pub same_ring_pairs: u64,
    /// Neighbour pairs across a periodic edge, at the last step.
    pub periodic_pairs: u64,
    /// Pairs of different rings in the adhesion shell (between the
    /// repulsion and the adhesion range), at the last step.
    pub adhesive_pairs: u64,
    /// Steps of a tissue with friction.
    pub friction_steps: u64,
}

/// Steps of each tissue of the check.
const STEPS: u64 = 24;

/// The two tissues of the check: 16 rings of 20 beads on a periodic
/// hexagonal lattice, in contact (repulsion, adhesion between two types),
/// two rings flattened (pairs of one ring: self-repulsion) and one moving
/// fast (its beads leave the skin first: partial rebuilds). The first has
/// friction, bond damping and pressure (the separate closing kick), in a
/// periodic box (minimum images); the second no friction and no damping
/// (the kick fused into the force loop), with walls, bending and noise.
fn tissue(second: bool) -> Simulation {
    let mut s = Scenario::default();
    s.mechanics.beads_per_cell = 20;
    if second {
        s.domain.kind = DomainKind::Walls;
        s.mechanics.bending = 0.01;
        s.mechanics.noise_temperature = 1e-5;
    } else {
        s.contact.friction = 5.0;
        s.mechanics.bond_damping = 0.5;
    }
    let mut sim = crate::bench::confluent_tissue(&s, 320, 11);
    let t = &mut sim.tissue;
    for c in [3, 9] {
        let ring = t.rings[c].clone();
        let centre = crate::geometry::centroid(&t.pos[ring.start as usize..ring.end as usize]);
        for b in ring {
            let p = &mut t.pos[b as usize];
            p.y = centre.y + 0.3 * (p.y - centre.y);
        }
    }
    for b in t.rings[6].clone() {
        t.vel[b as usize] = DVec2::new(30.0, -12.0);
    }
    sim.set_terms(sim.terms);
    sim
}

/// The first bead whose value differs in bits between `a` and `b`, with
/// the two values.
fn differs(a: &[DVec2], b: &[DVec2]) -> Option<(usize, DVec2, DVec2)> {
    if a.len() != b.len() {
        return Some((a.len().min(b.len()), DVec2::NAN, DVec2::NAN));
    }
    a.iter()
        .zip(b)
        .position(|(x, y)| x.x.to_bits() != y.x.to_bits() || x.y.to_bits() != y.y.to_bits())
        .map(|i| (i, a[i], b[i]))
}

/// Steps both tissues with the lane loops of `level` and bead by bead,
/// both ways of fetching, and compares every bit after each step: what
/// differs first (naming the path, the step, the bead and both values), or
/// what the tissues exercised. `level` must be one this CPU has.
pub fn check(level: Simd) -> Result<Coverage, String> {
    run_check(level, None)
}

/// [`check`] with `fault` injected (tests).
fn run_check(level: Simd, fault: Option<TestFault>) -> Result<Coverage, String> {
    // One thread: every pass of the lane loops runs where the level is set.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| format!("cannot start the check's thread: {e}"))?;
    pool.install(|| {
        let mut cover = Coverage::default();
        for second in [false, true] {
            for fetch in [Fetch::Gather, Fetch::Loads] {
                compare(level, fault, second, fetch, &mut cover)?;
            }
        }
        Ok(cover)
    })
}

/// One tissue of [`check`], one way of fetching.
fn compare(
    level: Simd,
    fault: Option<TestFault>,
    second: bool,
    fetch: Fetch,
    cover: &mut Coverage,
) -> Result<(), String> {
    let terms = Terms {
        fetch: Some(fetch),
        ..Terms::default()
    };
    let build = || {
        let mut sim = tissue(second);
        sim.set_terms(terms);
        sim
    };
    let mut scalar = at_level(Simd::Scalar, None, build);
    let mut lanes = at_level(level, fault, build);
    let lane_loop = match level {
        Simd::Avx512 => ForceLoop::Eight,
        Simd::Avx2 => ForceLoop::Four,
        Simd::Scalar => ForceLoop::Bead,
    };
    let fetching = fetch.name();
    for step in 1..=STEPS {
        // Contact forces recorded on every third step, skipped (the kicks
        // run ahead) on the others.
        let contacts = if step % 3 == 0 {
            Contacts::Record
        } else {
            Contacts::Skip
        };
        let blown = |e: crate::simulation::BlowUp| format!("the check's tissue blew up: {e}");
        at_level(Simd::Scalar, None, || scalar.step_with(contacts)).map_err(blown)?;
        let how = at_level(level, fault, || {
            let t = &lanes.tissue;
            let how =
                crate::forces::force_loop(&lanes.model, &lanes.neighbours, t.n_beads(), terms);
            lanes.step_with(contacts).map(|_| how)
        })
        .map_err(blown)?;
        cover.steps += 1;
        cover.lane_steps += u64::from(how == lane_loop);
        cover.friction_steps += u64::from(!second);
        let (a, b) = (&scalar.tissue, &lanes.tissue);
        let at = |what: &str, path: &str, (i, x, y): (usize, DVec2, DVec2)| {
            format!(
                "{path}: step {step} of the check's {} tissue ({fetching}): the {what} of bead {i} \
                 is ({:#018x}, {:#018x}), bead by bead ({:#018x}, {:#018x})",
                if second { "walled" } else { "periodic" },
                y.x.to_bits(),
                y.y.to_bits(),
                x.x.to_bits(),
                x.y.to_bits()
            )
        };
        if let Some(d) = differs(&a.pos, &b.pos) {
            return Err(at("position", "the integrator's kick_drift", d));
        }
        let (na, nb) = (&scalar.neighbours, &lanes.neighbours);
        if let Some(i) = (0..a.n_beads()).find(|&i| na.of(i) != nb.of(i)) {
            return Err(format!(
                "the neighbour list's fill: step {step} of the check's tissue: the row of bead {i} \
                 is {:?}, bead by bead {:?}",
                nb.of(i),
                na.of(i)
            ));
        }
        if (na.rebuilds, na.partial_rebuilds) != (nb.rebuilds, nb.partial_rebuilds) {
            return Err(format!(
                "the neighbour list: step {step} of the check's tissue: {} rebuilds ({} partial), \
                 bead by bead {} ({})",
                nb.rebuilds, nb.partial_rebuilds, na.rebuilds, na.partial_rebuilds
            ));
        }
        if let Some(d) = differs(&a.force, &b.force) {
            return Err(at("force", "the force loop", d));
        }
        if let Some(d) = differs(&a.contact, &b.contact) {
            return Err(at("contact force", "the force loop", d));
        }
        if let Some(d) = differs(&a.vel, &b.vel) {
            return Err(at(
                "velocity",
                "the force loop's kick or the integrator's kick_drift",
                d,
            ));
        }
    }
    let nl = &lanes.neighbours;
    cover.partial_rebuilds += nl.partial_rebuilds;
    cover.full_rebuilds += nl.rebuilds - nl.partial_rebuilds;
    let (t, m) = (&lanes.tissue, &lanes.model);
    let (rr, ra) = (m.repulsion_range, m.adhesion_range);
    for i in 0..t.n_beads() {
        for &j in nl.of(i) {
            let j = j as usize;
            let d = m.domain.delta(t.pos[i], t.pos[j]);
            if t.bead_cell[i] == t.bead_cell[j] {
                cover.same_ring_pairs += 1;
            } else if (rr..ra).contains(&d.length()) {
                cover.adhesive_pairs += 1;
            }
            if (t.pos[i] - t.pos[j] - d).length() > 1e-9 {
                cover.periodic_pairs += 1;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every level this CPU has agrees with the bead-by-bead loops, and
    /// the check's tissues exercise what the lanes compute: the lane force
    /// loop itself, friction, self-repulsion, adhesion, periodic images and
    /// partial rebuilds.
    #[test]
    fn the_levels_of_this_cpu_pass_and_the_check_covers_every_term() {
        let best = Simd::best_on_this_cpu();
        for level in Simd::ALL.into_iter().filter(|&l| l <= best) {
            let c = check(level).unwrap_or_else(|e| panic!("{level:?}: {e}"));
            eprintln!("{level:?}: {c:?}");
            assert_eq!(c.steps, 4 * STEPS, "{level:?}");
            if level != Simd::Scalar {
                assert_eq!(c.lane_steps, c.steps, "{level:?}: {c:?}");
            }
            assert!(c.partial_rebuilds > 0, "{level:?}: {c:?}");
            assert!(c.full_rebuilds > 0, "{level:?}: {c:?}");
            assert!(c.same_ring_pairs > 0, "{level:?}: {c:?}");
            assert!(c.periodic_pairs > 0, "{level:?}: {c:?}");
            assert!(c.adhesive_pairs > 0, "{level:?}: {c:?}");
            assert!(c.friction_steps > 0, "{level:?}: {c:?}");
        }
    }

    /// A wrong bit in one lane of the best level's force loop, or of its
    /// integrator, is caught, named, and the level falls back to the next
    /// one down, which agrees; a forced level is kept despite it.
    #[test]
    fn a_wrong_lane_is_caught_named_and_the_level_falls_back() {
        let best = Simd::best_on_this_cpu();
        if best == Simd::Scalar {
            eprintln!("skipped: this CPU has no SIMD level to check");
            return;
        }
        let below = if best == Simd::Avx512 {
            Simd::Avx2
        } else {
            Simd::Scalar
        };
        for (fault, path) in [
            (Fault::Forces(best), "the force loop"),
            (Fault::KickDrift(best), "kick_drift"),
        ] {
            let e = run_check(best, Some(fault)).unwrap_err();
            eprintln!("{fault:?}: {e}");
            assert!(e.contains(path), "{fault:?}: {e}");
            assert!(e.contains("bead"), "{e}");
            let c = choose(Request::Auto, Some(fault));
            assert_eq!(c.level, below, "{fault:?}: {c:?}");
            assert_eq!(c.failures.len(), 1, "{c:?}");
            assert_eq!(c.failures[0].0, best);
            let forced = choose(Request::Force(best), Some(fault));
            assert_eq!(forced.level, best);
            assert_eq!(forced.failures.len(), 1);
        }
        // Without a fault the best level is chosen.
        let c = choose(Request::Auto, None);
        assert_eq!((c.level, c.failures.len()), (best, 0));
        assert_eq!(
            choose(Request::Force(Simd::Scalar), None).level,
            Simd::Scalar
        );
    }
}
