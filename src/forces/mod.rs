//! The force field (MODEL.md §2): one file per term, and the gather loop
//! that sums them per bead.
//!
//! The loop runs in parallel over beads; each bead sums its own terms in a
//! fixed order (bonds, pressure, bending, drag, contacts in neighbour-list
//! order, walls, noise), so the forces are bit-identical at any thread count.

pub mod bending;
pub mod bonds;
pub mod contact;
pub mod drag;
pub mod friction;
pub mod lanes;
pub mod noise;
pub mod pressure;
pub mod walls;

use crate::config::DomainKind;
use crate::model::Model;
use crate::neighbours::{NeighbourList, ring_distance};
use crate::tissue::Tissue;
use contact::ContactLaw;
use glam::DVec2;
use rayon::prelude::*;

/// Which terms to evaluate: all of them normally; benchmarks and the LAMMPS
/// comparison switch friction and pressure off.
#[derive(Debug, Clone, Copy)]
pub struct Terms {
    /// Growth pressure.
    pub pressure: bool,
    /// Inter-membrane friction.
    pub friction: bool,
}

impl Default for Terms {
    fn default() -> Self {
        Terms {
            pressure: true,
            friction: true,
        }
    }
}

/// Evaluates every force on every bead into `tissue.force`, and the contact
/// part (terms 3 and 4 from other cells) into `tissue.contact`. Velocity
/// terms use `tissue.vel` as it stands (the half-step velocity in the
/// integrator).
pub fn compute(tissue: &mut Tissue, model: &Model, nl: &NeighbourList, seed: u64, terms: Terms) {
    kernel(tissue, model, nl, seed, terms, None);
}

/// [`compute`], then the closing half kick of velocity Verlet,
/// `v += h F`. When no force on a bead reads another bead's velocity (no
/// friction, no bond damping) the kick is done in the same pass as the
/// forces; otherwise every force must be computed from the half-step
/// velocities first. Either way the bits are those of `compute` followed by
/// [`crate::integrator::kick`].
pub fn compute_and_kick(
    tissue: &mut Tissue,
    model: &Model,
    nl: &NeighbourList,
    seed: u64,
    terms: Terms,
    h: f64,
) {
    if velocity_coupled(model, terms) {
        kernel(tissue, model, nl, seed, terms, None);
        crate::integrator::kick(&mut tissue.vel, &tissue.force, h);
    } else {
        kernel(tissue, model, nl, seed, terms, Some(h));
    }
}

/// Whether some bead's force depends on another bead's velocity.
fn velocity_coupled(model: &Model, terms: Terms) -> bool {
    model.bond_damping != 0.0 || friction_active(model, terms)
}

/// Whether friction acts between some pair of types.
fn friction_active(model: &Model, terms: Terms) -> bool {
    terms.friction && model.friction.iter().any(|&mu| mu != 0.0)
}

/// The gather loop. With `kick = Some(h)` (only when not
/// [`velocity_coupled`]) each bead also gets `v += h F` once its force is
/// known.
fn kernel(
    tissue: &mut Tissue,
    model: &Model,
    nl: &NeighbourList,
    seed: u64,
    terms: Terms,
    kick: Option<f64>,
) {
    let Tissue {
        pos,
        vel,
        force,
        contact,
        bead_cell,
        bead_type,
        prev,
        next,
        rings,
        cells,
        step,
        ..
    } = tissue;
    let (pos, bead_cell, bead_type, prev, next) = (&*pos, &*bead_cell, &*bead_type, &*prev, &*next);
    let (rings, cells, step) = (&*rings, &*cells, *step);
    let nt = model.types.len();
    let domain = model.domain;
    let rc2 = model.contact_range().powi(2);
    let rr2 = model.repulsion_range.powi(2);
    let self_law = ContactLaw {
        repulsion_stiffness: model.repulsion_stiffness,
        repulsion_range: model.repulsion_range,
        adhesion_stiffness: 0.0,
        adhesion_range: 0.0,
    };
    let noise_amp = noise::amplitude(model.drag, model.noise_temperature, model.dt);
    let walls = domain.kind == DomainKind::Walls;
    let friction_on = friction_active(model, terms);

    // The force on bead i, given its velocity and (when velocity coupled)
    // every bead's velocity.
    let bead = |i: usize, vi: DVec2, vel: Option<&[DVec2]>| -> (DVec2, DVec2) {
        let xi = pos[i];
        let c = bead_cell[i];
        let ti = bead_type[i] as usize;
        let tp = &model.types[ti];
        let (ip, inx) = (prev[i] as usize, next[i] as usize);
        let (xp, xn) = (pos[ip], pos[inx]);

        let mut f = bonds::spring_force_pair(xp - xi, xn - xi, tp.stiffness, tp.rest_length);
        if model.bond_damping != 0.0 {
            let vel = vel.expect("bond damping couples velocities");
            f += bonds::damping_force(xp - xi, vel[ip] - vi, model.bond_damping)
                + bonds::damping_force(xn - xi, vel[inx] - vi, model.bond_damping);
        }
        if terms.pressure {
            f += pressure::force(xn - xp, tp.pressure);
        }
        if model.bending != 0.0 {
            let (ipp, inn) = (prev[ip] as usize, next[inx] as usize);
            f += bending::force([pos[ipp], xp, xi, xn, pos[inn]], model.bending);
        }
        f += drag::force(vi, model.drag);

        let tangent = if friction_on {
            friction::tangent(xn - xp)
        } else {
            DVec2::ZERO
        };
        let mut fc = DVec2::ZERO;
        for &j in nl.of(i) {
            let j = j as usize;
            let d = domain.delta(xi, pos[j]);
            let r2 = d.length_squared();
            if bead_cell[j] == c {
                // The list holds only same-ring pairs more than 2 apart
                // along the ring (and none when self-repulsion is off).
                if r2 < rr2 {
                    f += contact::force(d, r2.sqrt(), &self_law);
                }
                continue;
            }
            if r2 >= rc2 {
                continue;
            }
            let pair = ti * nt + bead_type[j] as usize;
            let law = ContactLaw {
                repulsion_stiffness: model.repulsion_stiffness,
                repulsion_range: model.repulsion_range,
                adhesion_stiffness: model.adhesion[pair],
                adhesion_range: model.adhesion_range,
            };
            fc += contact::force(d, r2.sqrt(), &law);
            let mu = model.friction[pair];
            if friction_on && mu != 0.0 {
                let vel = vel.expect("friction couples velocities");
                fc += friction::force(vi - vel[j], tangent, mu);
            }
        }
        f += fc;
        if walls {
            f += walls::force(xi, domain.size, domain.wall_stiffness, domain.wall_range);
        }
        if noise_amp != 0.0 {
            let cell = &cells[c as usize];
            let local = i as u32 - rings[c as usize].start;
            f += noise::force(seed, step, cell.id, local, noise_amp);
        }
        (f, fc)
    };

    match kick {
        None => {
            let vel = &*vel;
            force
                .par_iter_mut()
                .zip(contact.par_iter_mut())
                .enumerate()
                .for_each(|(i, (f_out, c_out))| {
                    let (f, fc) = bead(i, vel[i], Some(vel));
                    *f_out = f;
                    *c_out = fc;
                });
        }
        Some(h) => {
            debug_assert!(!velocity_coupled(model, terms));
            force
                .par_iter_mut()
                .zip(contact.par_iter_mut())
                .zip(vel.par_iter_mut())
                .enumerate()
                .for_each(|(i, ((f_out, c_out), v))| {
                    let (f, fc) = bead(i, *v, None);
                    *f_out = f;
                    *c_out = fc;
                    *v += f * h;
                });
        }
    }
}

/// Total potential energy of the conservative terms (bonds, pressure,
/// contacts, self-repulsion, bending, walls), for tests.
pub fn potential_energy(tissue: &Tissue, model: &Model, nl: &NeighbourList) -> f64 {
    let nt = model.types.len();
    let mut e = 0.0;
    for (c, r) in tissue.rings.iter().enumerate() {
        let tp = &model.types[tissue.cells[c].type_id as usize];
        let ring = tissue.ring(c);
        let n = ring.len();
        for k in 0..n {
            e += bonds::spring_energy(
                (ring[(k + 1) % n] - ring[k]).length(),
                tp.stiffness,
                tp.rest_length,
            );
        }
        e += pressure::energy(crate::geometry::signed_area(ring), tp.pressure);
        if model.bending != 0.0 {
            e += bending::energy(ring, model.bending);
        }
        let _ = r;
    }
    for i in 0..tissue.n_beads() {
        for &j in nl.of(i) {
            let j = j as usize;
            if j <= i {
                continue;
            }
            let r = model.domain.delta(tissue.pos[i], tissue.pos[j]).length();
            let (ci, cj) = (tissue.bead_cell[i], tissue.bead_cell[j]);
            let law = if ci == cj {
                let rg = &tissue.rings[ci as usize];
                if ring_distance(i, j, (rg.end - rg.start) as usize) <= 2 {
                    continue;
                }
                ContactLaw {
                    repulsion_stiffness: model.repulsion_stiffness,
                    repulsion_range: model.repulsion_range,
                    adhesion_stiffness: 0.0,
                    adhesion_range: 0.0,
                }
            } else {
                ContactLaw {
                    repulsion_stiffness: model.repulsion_stiffness,
                    repulsion_range: model.repulsion_range,
                    adhesion_stiffness: model.adhesion
                        [tissue.bead_type[i] as usize * nt + tissue.bead_type[j] as usize],
                    adhesion_range: model.adhesion_range,
                }
            };
            e += contact::energy(r, &law);
        }
    }
    if model.domain.kind == DomainKind::Walls {
        for &p in &tissue.pos {
            e += walls::energy(
                p,
                model.domain.size,
                model.domain.wall_stiffness,
                model.domain.wall_range,
            );
        }
    }
    e
}

#[cfg(test)]
pub(crate) mod test_support {
    use glam::DVec2;

    /// Central finite-difference gradient of `e` at `x`.
    pub fn fd_gradient(x: DVec2, e: impl Fn(DVec2) -> f64) -> DVec2 {
        let h = 1e-6;
        DVec2::new(
            (e(x + DVec2::X * h) - e(x - DVec2::X * h)) / (2.0 * h),
            (e(x + DVec2::Y * h) - e(x - DVec2::Y * h)) / (2.0 * h),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fused_kick_gives_the_bits_of_compute_then_kick() {
        let mut sim = crate::bench::confluent_tissue(&crate::config::Scenario::default(), 2000, 3);
        for _ in 0..30 {
            sim.step().unwrap();
        }
        assert!(!velocity_coupled(&sim.model, Terms::default()));
        let seed = sim.scenario.run.seed;
        let h = 0.37 * sim.model.dt;
        let mut a = sim.tissue.clone();
        compute(&mut a, &sim.model, &sim.neighbours, seed, Terms::default());
        crate::integrator::kick(&mut a.vel, &a.force, h);
        let mut b = sim.tissue.clone();
        compute_and_kick(
            &mut b,
            &sim.model,
            &sim.neighbours,
            seed,
            Terms::default(),
            h,
        );
        assert!(a.vel.iter().any(|v| *v != DVec2::ZERO));
        assert_eq!(a.force, b.force);
        assert_eq!(a.contact, b.contact);
        assert_eq!(a.vel, b.vel);
    }
}
