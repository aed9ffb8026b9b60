//! Growth laws: the pressure each cell pushes with, as a function of its
//! state (MODEL.md §2.2 has one constant `P` per type; the laws here are
//! the options of docs/growth-study.md).
//!
//! A law multiplies the cell's type pressure `P` by a factor of the cell's
//! state: its age since birth (`quiescence`), its perimeter (`stretch`) or
//! its area (`osmotic`); `constant` is MODEL.md's law, factor 1. The law and
//! its numbers are the same for every type, so that stiffness remains the
//! one difference between the paper's two types. The force stays
//! `(P_c / 2) R(x_{i+1} − x_{i−1})` (`forces::pressure`) with the cell's
//! pressure `P_c`; the laws only set `P_c`, once per force evaluation, in
//! [`Tissue::pressure`]. Every law is a pure function of the state, so a
//! checkpoint needs nothing more and a resumed run gets the same bits.

pub mod crowding;
pub mod osmotic;
pub mod quiescence;
pub mod stretch;

use crate::config::{Growth, GrowthLawKind};
use crate::model::Model;
use crate::tissue::Tissue;
use rayon::prelude::*;

/// A resolved growth law (`[growth]` of the scenario).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GrowthLaw {
    /// Every cell pushes with its type's `P`.
    Constant,
    /// [`quiescence::factor`]: full `P` while the cell is young, fading
    /// once it has not divided for a while.
    Quiescence(quiescence::Quiescence),
    /// [`stretch::factor`]: `P` rising with the strain of the perimeter.
    Stretch(stretch::Stretch),
    /// [`osmotic::factor`]: `P` inversely proportional to the area.
    Osmotic(osmotic::Osmotic),
    /// [`crowding::factor`]: full `P` while young, then as hard as the
    /// membrane is stretched.
    Crowding(crowding::Crowding),
}

/// What a law's pressures depend on, and so when they must be set again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depends {
    /// The cell's type only: set again when the cells change.
    Type,
    /// The time (the cell's age): set before every force evaluation, one
    /// value per cell.
    Time,
    /// The cell's shape: set before every force evaluation, from a pass
    /// over its beads.
    Shape,
}

impl GrowthLaw {
    /// The law of a validated `[growth]` section.
    pub fn from_config(g: &Growth) -> GrowthLaw {
        match g.law {
            GrowthLawKind::Constant => GrowthLaw::Constant,
            GrowthLawKind::Quiescence => GrowthLaw::Quiescence(quiescence::Quiescence {
                active_time: g.active_time,
                fade_time: g.fade_time,
                floor: g.floor,
            }),
            GrowthLawKind::Stretch => GrowthLaw::Stretch(stretch::Stretch {
                gain: g.stretch_gain,
                max_factor: g.max_factor,
            }),
            GrowthLawKind::Osmotic => GrowthLaw::Osmotic(osmotic::Osmotic {
                reference_area: g.reference_area,
                max_factor: g.max_factor,
            }),
            GrowthLawKind::Crowding => GrowthLaw::Crowding(crowding::Crowding {
                youth: quiescence::Quiescence {
                    active_time: g.active_time,
                    fade_time: g.fade_time,
                    floor: 0.0,
                },
                floor: g.floor,
                stretch: stretch::Stretch {
                    gain: g.stretch_gain,
                    max_factor: g.max_factor,
                },
            }),
        }
    }

    /// The law's name as the scenario spells it.
    pub fn name(&self) -> &'static str {
        match self {
            GrowthLaw::Constant => "constant",
            GrowthLaw::Quiescence(_) => "quiescence",
            GrowthLaw::Stretch(_) => "stretch",
            GrowthLaw::Osmotic(_) => "osmotic",
            GrowthLaw::Crowding(_) => "crowding",
        }
    }

    /// What the pressures depend on.
    pub fn depends(&self) -> Depends {
        match self {
            GrowthLaw::Constant => Depends::Type,
            GrowthLaw::Quiescence(_) => Depends::Time,
            GrowthLaw::Stretch(_) | GrowthLaw::Osmotic(_) | GrowthLaw::Crowding(_) => {
                Depends::Shape
            }
        }
    }

    /// The factor of cell `c`'s type pressure in the state `tissue`.
    pub fn factor(&self, tissue: &Tissue, model: &Model, c: usize) -> f64 {
        match self {
            GrowthLaw::Constant => 1.0,
            GrowthLaw::Quiescence(q) => q.factor(tissue.time - tissue.cells[c].birth_time),
            GrowthLaw::Stretch(s) => {
                let (perimeter, rest) = perimeters(tissue, model, c);
                s.factor(perimeter, rest)
            }
            GrowthLaw::Osmotic(o) => o.factor(tissue.area(c)),
            GrowthLaw::Crowding(w) => {
                let age = tissue.time - tissue.cells[c].birth_time;
                // A young cell pushes with `P` whatever its shape: no
                // perimeter to take.
                if w.youth.factor(age) == 1.0 {
                    return 1.0;
                }
                let (perimeter, rest) = perimeters(tissue, model, c);
                w.factor(age, perimeter, rest)
            }
        }
    }
}

/// Cell `c`'s perimeter and the sum of its bonds' rest lengths, `N_b l0`.
fn perimeters(tissue: &Tissue, model: &Model, c: usize) -> (f64, f64) {
    let ring = tissue.ring(c);
    let tp = &model.types[tissue.cells[c].type_id as usize];
    (
        crate::geometry::perimeter(ring),
        ring.len() as f64 * tp.rest_length,
    )
}

/// Sets [`Tissue::pressure`]: each cell's growth pressure in the present
/// state, its type's `P` times the law's factor ([`GrowthLaw::factor`]),
/// in parallel over cells (each value depends on its own cell only, so the
/// bits do not depend on the thread count).
pub fn set_pressures(tissue: &mut Tissue, model: &Model) {
    let mut p = std::mem::take(&mut tissue.pressure);
    p.resize(tissue.n_cells(), 0.0);
    let law = model.growth;
    let t = &*tissue;
    let one = |(c, p): (usize, &mut f64)| {
        let base = model.types[t.cells[c].type_id as usize].pressure;
        *p = match law {
            // The type's `P` itself, not `P · 1.0`: the same bits either way,
            // but no multiplication to reason about.
            GrowthLaw::Constant => base,
            _ => base * law.factor(t, model, c),
        };
    };
    if law.depends() == Depends::Shape {
        p.par_iter_mut().enumerate().with_min_len(256).for_each(one);
    } else {
        p.iter_mut().enumerate().for_each(one);
    }
    tissue.pressure = p;
}

/// Potential energy of the growth pressure on a ring of area `area` at
/// the present state, where the law has one at fixed time (`constant`,
/// `quiescence`: `−P_c A`; `osmotic`: [`osmotic::energy`]); `None` for
/// `stretch` and `crowding`, whose forces are not gradients.
pub fn energy(law: &GrowthLaw, type_pressure: f64, age: f64, area: f64) -> Option<f64> {
    match law {
        GrowthLaw::Constant => Some(-type_pressure * area),
        GrowthLaw::Quiescence(q) => Some(-type_pressure * q.factor(age) * area),
        GrowthLaw::Osmotic(o) => Some(o.energy(type_pressure, area)),
        GrowthLaw::Stretch(_) | GrowthLaw::Crowding(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;
    use crate::simulation::Simulation;

    fn sim(law: GrowthLawKind) -> Simulation {
        let mut s = Scenario::default();
        s.growth.law = law;
        s.initial.count = 6;
        s.domain.size = [6.0, 6.0];
        Simulation::new(s).unwrap()
    }

    #[test]
    fn constant_sets_each_cells_type_pressure() {
        let mut s = sim(GrowthLawKind::Constant);
        s.tissue.pressure.clear();
        set_pressures(&mut s.tissue, &s.model);
        assert_eq!(s.tissue.pressure.len(), s.tissue.n_cells());
        for (c, cell) in s.tissue.cells.iter().enumerate() {
            let p = s.model.types[cell.type_id as usize].pressure;
            assert_eq!(s.tissue.pressure[c].to_bits(), p.to_bits());
        }
    }

    #[test]
    fn each_law_sets_the_type_pressure_times_its_factor() {
        for law in [
            GrowthLawKind::Quiescence,
            GrowthLawKind::Stretch,
            GrowthLawKind::Osmotic,
            GrowthLawKind::Crowding,
        ] {
            let mut s = sim(law);
            s.tissue.time = 0.7; // into the fade of the default quiescence
            set_pressures(&mut s.tissue, &s.model);
            for c in 0..s.tissue.n_cells() {
                let p = s.model.types[s.tissue.cells[c].type_id as usize].pressure;
                let f = s.model.growth.factor(&s.tissue, &s.model, c);
                assert_eq!(s.tissue.pressure[c], p * f, "{law:?}, cell {c}");
                assert!(f > 0.0 && f.is_finite());
            }
        }
    }
}
