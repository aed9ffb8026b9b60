//! Changes of the cells by id, as rules make them between steps: a cell's
//! type, pressure and stiffness factors and whether it may divide; removal;
//! division now; the per-cell user columns. Each checks every argument
//! before it changes anything, so a refused edit leaves the state as it
//! was. The list and forces of the changed cells follow at
//! [`Simulation::apply_changes`] (a run calls it after its rules).

use crate::config::Error;
use crate::physics::lifecycle::{self, Events};
use crate::run::simulation::Simulation;
use std::collections::HashMap;

/// What [`Simulation::set_cells`] sets, one value per listed cell for each
/// field that is `Some`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellEdit {
    /// Type indices ([`crate::model::Model::types`]).
    pub type_id: Option<Vec<u16>>,
    /// Factors of the type's growth pressure (finite, ≥ 0).
    pub pressure_factor: Option<Vec<f64>>,
    /// Factors of the type's bond stiffness (finite, ≥ 0).
    pub stiffness_factor: Option<Vec<f64>>,
    /// Whether each cell may divide.
    pub can_divide: Option<Vec<bool>>,
}

/// Checks that `values` are finite and ≥ 0 (a factor) and one per cell.
fn check_factors(what: &str, values: &[f64], n: usize) -> Result<(), String> {
    if values.len() != n {
        return Err(format!("{what}: {} values for {n} cells", values.len()));
    }
    match values.iter().find(|v| !v.is_finite() || **v < 0.0) {
        Some(v) => Err(format!("{what}: {v} is not a finite factor ≥ 0")),
        None => Ok(()),
    }
}

impl Simulation {
    /// The storage indices of the cells with ids `ids`, in their order:
    /// refused for an unknown id or one listed twice.
    pub fn indices_of(&self, ids: &[u64]) -> Result<Vec<usize>, crate::config::Error> {
        let at: HashMap<u64, usize> = self
            .tissue
            .cells
            .iter()
            .enumerate()
            .map(|(c, cell)| (cell.id, c))
            .collect();
        let mut seen = std::collections::HashSet::with_capacity(ids.len());
        ids.iter()
            .map(|id| {
                if !seen.insert(*id) {
                    return Err(Error::Input(format!("cell id {id} is listed twice")));
                }
                at.get(id).copied().ok_or_else(|| {
                    Error::Input(format!("no cell has id {id} (at t = {})", self.tissue.time))
                })
            })
            .collect()
    }

    /// Sets the fields of `edit` for the cells `ids`.
    pub fn set_cells(&mut self, ids: &[u64], edit: &CellEdit) -> Result<(), crate::config::Error> {
        let at = self.indices_of(ids)?;
        let n = ids.len();
        let nt = self.model.types.len();
        if let Some(t) = &edit.type_id {
            if t.len() != n {
                return Err(format!("type: {} values for {n} cells", t.len()).into());
            }
            if let Some(bad) = t.iter().find(|&&t| t as usize >= nt) {
                return Err(format!("type: no cell type {bad} (there are {nt})").into());
            }
        }
        if let Some(f) = &edit.pressure_factor {
            check_factors("pressure_factor", f, n)?;
        }
        if let Some(f) = &edit.stiffness_factor {
            check_factors("stiffness_factor", f, n)?;
        }
        if let Some(d) = &edit.can_divide
            && d.len() != n
        {
            return Err(format!("can_divide: {} values for {n} cells", d.len()).into());
        }
        // Checked: now change.
        let before = self.tissue.n_cells();
        let mut physical = false;
        for (k, &c) in at.iter().enumerate() {
            let cell = &mut self.tissue.cells[c];
            if let Some(t) = &edit.type_id {
                physical |= cell.type_id != t[k];
                cell.type_id = t[k];
            }
            if let Some(f) = &edit.pressure_factor {
                physical |= cell.pressure_factor.to_bits() != f[k].to_bits();
                cell.pressure_factor = f[k];
            }
            if let Some(f) = &edit.stiffness_factor {
                physical |= cell.stiffness_factor.to_bits() != f[k].to_bits();
                cell.stiffness_factor = f[k];
            }
            if let Some(d) = &edit.can_divide {
                cell.can_divide = d[k];
            }
        }
        // Whether a cell may divide acts at the next check only; the others
        // change the forces.
        if physical {
            if edit.type_id.is_some() {
                self.tissue.rebuild_topology();
            }
            self.changed(before);
        }
        Ok(())
    }

    /// Removes the cells `ids` (counted with the deaths); returns how many.
    pub fn remove_cells(&mut self, ids: &[u64]) -> Result<u64, crate::config::Error> {
        let mut at = self.indices_of(ids)?;
        if at.is_empty() {
            return Ok(0);
        }
        at.sort_unstable();
        let before = self.tissue.n_cells();
        self.settle();
        self.tissue.remove_cells(&at);
        self.stats.deaths += at.len() as u64;
        self.changed(before);
        Ok(at.len() as u64)
    }

    /// Divides the cells `ids` now, whatever their area, in order of id:
    /// along the line at `angle` [degrees from x] through each centroid, or
    /// by the scenario's orientation rule with `None`. A cell whose ring
    /// cannot be cut is left whole (counted as a failed division).
    pub fn divide_cells(
        &mut self,
        ids: &[u64],
        angle: Option<f64>,
    ) -> Result<Events, crate::config::Error> {
        if let Some(a) = angle
            && !a.is_finite()
        {
            return Err(format!("angle: {a} is not a finite angle in degrees").into());
        }
        let at = self.indices_of(ids)?;
        if at.is_empty() {
            return Ok(Events::default());
        }
        let before = self.tissue.n_cells();
        self.settle();
        let seed = self.scenario.run.seed;
        let rule = &self.scenario.division;
        let ev = lifecycle::divide_these(&mut self.tissue, &self.model, rule, seed, &at, angle);
        self.stats.divisions += ev.divisions;
        self.stats.failed_divisions += ev.failed;
        if ev.divisions > 0 {
            self.changed(before);
        }
        Ok(ev)
    }

    /// The values of user column `name` (float64, one per cell in storage
    /// order), `None` if there is no such column.
    pub fn user_column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.tissue.user_names.iter().position(|n| n == name)?;
        Some(self.tissue.cells.iter().map(|c| c.user[k]).collect())
    }

    /// Sets user column `name` (made if new) to `values`, one per cell in
    /// storage order. Refused for an empty name or one with a comma, quote or
    /// line break (it heads a CSV column), or a wrong length.
    pub fn set_user_column(
        &mut self,
        name: &str,
        values: &[f64],
    ) -> Result<(), crate::config::Error> {
        let n = self.tissue.n_cells();
        if values.len() != n {
            return Err(
                format!("cell_data[{name:?}]: {} values for {n} cells", values.len()).into(),
            );
        }
        if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
            return Err(format!(
                "cell_data: {name:?} is not a column name (non-empty, no comma, quote or line break)"
            ).into());
        }
        let t = &mut self.tissue;
        let k = match t.user_names.iter().position(|x| x == name) {
            Some(k) => k,
            None => {
                t.user_names.push(name.to_string());
                for c in &mut t.cells {
                    c.user.push(f64::NAN);
                }
                t.user_names.len() - 1
            }
        };
        for (c, &v) in t.cells.iter_mut().zip(values) {
            c.user[k] = v;
        }
        Ok(())
    }

    /// Removes user column `name`; returns whether there was one.
    pub fn remove_user_column(&mut self, name: &str) -> bool {
        let t = &mut self.tissue;
        let Some(k) = t.user_names.iter().position(|x| x == name) else {
            return false;
        };
        t.user_names.remove(k);
        for c in &mut t.cells {
            c.user.remove(k);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;

    fn sim() -> Simulation {
        let mut s = Scenario::default();
        s.initial.count = 6;
        s.domain.size = [6.0, 6.0];
        Simulation::new(s).unwrap()
    }

    #[test]
    fn a_rule_that_flips_can_divide_changes_the_checksum() {
        let mut s = sim();
        let id = s.tissue.cells[0].id;
        let sum = s.tissue.checksum();
        let set = |s: &mut Simulation, v: bool| {
            let edit = CellEdit {
                can_divide: Some(vec![v]),
                ..Default::default()
            };
            s.set_cells(&[id], &edit).unwrap();
        };
        set(&mut s, false);
        let stopped = s.tissue.checksum();
        assert_ne!(stopped, sum, "a cell a rule stopped");
        set(&mut s, true);
        assert_eq!(
            s.tissue.checksum(),
            sum,
            "set back as the built-in laws imply"
        );
        // A budding mother that has budded: false by the built-in law is not
        // hashed; a rule that lets it divide again is.
        s.tissue.cells[0].budded = true;
        s.tissue.cells[0].can_divide = false;
        assert_eq!(s.tissue.checksum(), sum);
        set(&mut s, true);
        let again = s.tissue.checksum();
        assert!(again != sum && again != stopped);
    }

    #[test]
    fn every_bad_edit_is_refused_and_changes_nothing() {
        let mut s = sim();
        let ids: Vec<u64> = s.tissue.cells.iter().map(|c| c.id).collect();
        let sum = s.tissue.checksum();
        let cells = s.tissue.cells.clone();
        let one = |v| Some(vec![v; 2]);
        let bad = [
            CellEdit {
                type_id: Some(vec![0, 9]),
                ..Default::default()
            },
            CellEdit {
                pressure_factor: one(-1.0),
                ..Default::default()
            },
            CellEdit {
                stiffness_factor: one(f64::NAN),
                ..Default::default()
            },
            CellEdit {
                pressure_factor: Some(vec![1.0; 3]),
                ..Default::default()
            },
            CellEdit {
                can_divide: Some(vec![true]),
                ..Default::default()
            },
        ];
        for e in &bad {
            assert!(s.set_cells(&ids[..2], e).is_err(), "{e:?}");
        }
        let good = CellEdit {
            pressure_factor: one(2.0),
            ..Default::default()
        };
        assert!(s.set_cells(&[ids[0], 999], &good).is_err());
        assert!(s.set_cells(&[ids[0], ids[0]], &good).is_err());
        assert!(s.remove_cells(&[ids[1], 999]).is_err());
        assert!(s.divide_cells(&[ids[1]], Some(f64::INFINITY)).is_err());
        assert!(s.set_user_column("a,b", &[0.0; 6]).is_err());
        assert!(s.set_user_column("a", &[0.0; 5]).is_err());
        assert_eq!(s.tissue.checksum(), sum);
        assert_eq!(s.tissue.cells, cells);
        assert!(!s.apply_changes(), "nothing to apply");
        // A good edit changes the checksum (the factor is in it).
        s.set_cells(&ids[..2], &good).unwrap();
        assert!(s.apply_changes());
        assert_ne!(s.tissue.checksum(), sum);
    }

    /// Rules that change nothing, due every `every` steps.
    struct Nothing {
        every: u64,
        calls: u64,
    }

    impl crate::run::runner::Rules for Nothing {
        fn record(&self) -> serde_json::Value {
            serde_json::Value::Null
        }
        fn due(&self, step: u64) -> bool {
            step.is_multiple_of(self.every)
        }
        fn call(&mut self, sim: &mut Simulation) -> Result<(), String> {
            // Every other call reads forces (the changed cells' list and
            // forces are computed for it), the others read nothing.
            if self.calls % 2 == 1 {
                sim.refresh_changes();
            }
            self.calls += 1;
            Ok(())
        }
    }

    #[test]
    fn rules_that_change_nothing_leave_the_bits() {
        use crate::run::runner::{Rules, act_at_point, step_to_point};
        // A growing cluster in a periodic box, with noise: divisions,
        // re-sorts and cells folded back into the box.
        let grow = || {
            let mut base = Scenario::default();
            base.domain.size = [6.0, 6.0];
            base.initial.kind = crate::config::InitialKind::ClusterInMatrix;
            base.initial.inclusion_radius = 1.5;
            base.initial.area = 0.9;
            base.mechanics.noise_temperature = 1e-3;
            base.division.interval = 0.005;
            Simulation::new(base).unwrap()
        };
        let (mut plain, mut ruled) = (grow(), grow());
        let per_check = plain.steps_per_division;
        for every in [per_check, 7] {
            let mut rules = Nothing { every, calls: 0 };
            for _ in 0..600 {
                plain
                    .step_with(crate::physics::forces::Contacts::Skip)
                    .unwrap();
                let point = step_to_point(&mut ruled, false, Some(&rules as &dyn Rules)).unwrap();
                let acted = act_at_point(&mut ruled, point, Some(&mut rules));
                assert!(acted.rule_error.is_none());
                // Positions at every step; velocities where both are a
                // step's end (a step that skips the contacts runs its kicks
                // ahead, and a rule point records them).
                let pos = |s: &Simulation| {
                    s.tissue
                        .pos
                        .iter()
                        .map(|p| p.to_array())
                        .collect::<Vec<_>>()
                };
                assert_eq!(pos(&plain), pos(&ruled));
                if plain.settled() && ruled.settled() {
                    assert_eq!(plain.tissue.checksum(), ruled.tissue.checksum());
                }
            }
            assert!(rules.calls >= 600 / every);
            plain.settle();
            ruled.settle();
            assert_eq!(plain.tissue.checksum(), ruled.tissue.checksum());
        }
        assert!(
            plain.n_cells() > grow().n_cells() * 11 / 10,
            "it grew past a re-sort"
        );
    }

    #[test]
    fn divided_cells_pass_on_their_factors_and_columns() {
        let mut s = sim();
        let id = s.tissue.cells[2].id;
        let edit = CellEdit {
            stiffness_factor: Some(vec![0.5]),
            ..Default::default()
        };
        s.set_cells(&[id], &edit).unwrap();
        let mut col = vec![0.0; 6];
        col[2] = 7.0;
        s.set_user_column("dose", &col).unwrap();
        let ev = s.divide_cells(&[id], Some(30.0)).unwrap();
        assert_eq!(ev.divisions, 1);
        s.apply_changes();
        assert_eq!(s.n_cells(), 7);
        let kids: Vec<_> = s
            .tissue
            .cells
            .iter()
            .filter(|c| c.parent == Some(id))
            .collect();
        assert_eq!(kids.len(), 2);
        for k in kids {
            assert_eq!((k.stiffness_factor, k.user[0]), (0.5, 7.0));
        }
        let removed = s.remove_cells(&[s.tissue.cells[0].id]).unwrap();
        assert_eq!((removed, s.stats.deaths), (1, 1));
        s.apply_changes();
        assert_eq!(s.user_column("dose").unwrap().len(), 6);
    }
}
