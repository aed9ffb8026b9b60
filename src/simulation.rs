//! One run: the state, the neighbour list and the schedule of steps,
//! division checks and output frames. Knows nothing of files.

use crate::config::{DomainKind, Scenario};
use crate::forces::{self, PairForces, Terms};
use crate::initial::{self, InitialError};
use crate::integrator;
use crate::lifecycle::{self, Events};
use crate::model::Model;
use crate::neighbours::{BuildState, NeighbourList, PairRule};
use crate::tissue::Tissue;

/// A numerical blow-up: what happened, and which parameter to change.
#[derive(Debug, Clone, PartialEq)]
pub struct BlowUp {
    /// Simulated time of the bad step.
    pub time: f64,
    /// Step number of the bad step.
    pub step: u64,
    /// Explanation with the parameter to change.
    pub message: String,
}

impl std::fmt::Display for BlowUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "numerical blow-up at t = {:.6} (step {}): {}",
            self.time, self.step, self.message
        )
    }
}

/// Counters of what happened during the run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Stats {
    /// Divisions done.
    pub divisions: u64,
    /// Divisions skipped (ring could not be cut).
    pub failed_divisions: u64,
    /// Cells removed by death.
    pub deaths: u64,
}

/// A running simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The resolved scenario.
    pub scenario: Scenario,
    /// The resolved parameters.
    pub model: Model,
    /// The state.
    pub tissue: Tissue,
    /// The neighbour list.
    pub neighbours: NeighbourList,
    /// Terms switched on.
    pub terms: Terms,
    /// Counters.
    pub stats: Stats,
    rule: PairRule,
    /// The force loop's buffer for the pair forces (scratch).
    pairs: PairForces,
    /// Steps between division checks.
    pub steps_per_division: u64,
    /// Steps between output frames.
    pub steps_per_output: u64,
    /// Total steps of the run.
    pub total_steps: u64,
}

/// Number of steps of `dt` in `interval` (at least 1).
pub fn steps_in(interval: f64, dt: f64) -> u64 {
    ((interval / dt).round() as u64).max(1)
}

impl Simulation {
    /// Sets up the initial state of a validated scenario.
    pub fn new(scenario: Scenario) -> Result<Simulation, InitialError> {
        let model = Model::from_scenario(&scenario);
        let tissue = initial::build(&scenario, &model)?;
        Ok(Self::from_state(scenario, model, tissue))
    }

    /// A simulation from a given state.
    pub fn from_state(scenario: Scenario, model: Model, tissue: Tissue) -> Simulation {
        let mut sim = Self::assemble(scenario, model, tissue, Stats::default());
        sim.refresh();
        sim
    }

    /// The simulation around a state, with its schedule and an empty list.
    fn assemble(scenario: Scenario, model: Model, tissue: Tissue, stats: Stats) -> Simulation {
        let dt = scenario.run.dt;
        let rule = Self::rule_for(&scenario, &model);
        Simulation {
            steps_per_division: steps_in(scenario.division.interval, dt),
            steps_per_output: steps_in(scenario.run.output_interval, dt),
            total_steps: (scenario.run.duration / dt).round() as u64,
            neighbours: NeighbourList::new(scenario.contact.neighbour_skin),
            scenario,
            model,
            tissue,
            terms: Terms::default(),
            stats,
            rule,
            pairs: PairForces::default(),
        }
    }

    /// A simulation from a state saved between two steps (a checkpoint):
    /// `tissue` with its forces of the last evaluation, the counters, and the
    /// neighbour list's build state. Nothing is recomputed but the list rows,
    /// which are rebuilt from the saved reference positions exactly as they
    /// were; the forces are taken as saved, so the next step is the one the
    /// saved run would have taken. The topology (`bead_cell`, `bead_type`,
    /// `prev`, `next`) must be consistent with `tissue.rings` and `tissue.cells`.
    pub fn restore(
        scenario: Scenario,
        tissue: Tissue,
        stats: Stats,
        list: &BuildState,
    ) -> Simulation {
        let model = Model::from_scenario(&scenario);
        let mut sim = Self::assemble(scenario, model, tissue, stats);
        let t = &sim.tissue;
        sim.neighbours
            .restore(list, &t.bead_cell, &t.rings, &sim.model.domain, sim.rule);
        sim
    }

    /// The pairs the neighbour list keeps.
    pub fn pair_rule(&self) -> PairRule {
        self.rule
    }

    /// The pairs the neighbour list keeps for a scenario.
    fn rule_for(scenario: &Scenario, model: &Model) -> PairRule {
        PairRule {
            cutoff: model.contact_range().max(model.repulsion_range)
                + scenario.contact.neighbour_skin,
            same_ring: model.self_repulsion,
        }
    }

    /// Steps between checkpoints (`run.checkpoint_interval`), `None` when
    /// checkpoints are only written at the start, the end and on a signal.
    pub fn steps_per_checkpoint(&self) -> Option<u64> {
        let i = self.scenario.run.checkpoint_interval;
        (i > 0.0).then(|| steps_in(i, self.model.dt))
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.tissue.n_cells()
    }

    /// After a topology change: rebuild the list and recompute forces.
    fn refresh(&mut self) {
        if self.model.domain.kind == DomainKind::Periodic {
            self.tissue.fold_into_box(self.model.domain.size);
        }
        self.rebuild_list();
        forces::compute(
            &mut self.tissue,
            &self.model,
            &self.neighbours,
            self.scenario.run.seed,
            self.terms,
            &mut self.pairs,
        );
    }

    fn rebuild_list(&mut self) {
        let t = &self.tissue;
        self.neighbours.build(
            &t.pos,
            &t.bead_cell,
            &t.rings,
            &self.model.domain,
            self.rule,
        );
    }

    /// Switches terms on or off (benchmarks); recomputes the forces.
    pub fn set_terms(&mut self, terms: Terms) {
        self.terms = terms;
        self.refresh();
    }

    /// One velocity-Verlet step, then a division check when one is due.
    pub fn step(&mut self) -> Result<Option<Events>, BlowUp> {
        let dt = self.model.dt;
        let h = dt / (2.0 * self.model.bead_mass);
        let t = &mut self.tissue;
        let moved = integrator::kick_drift(
            &mut t.pos,
            &mut t.vel,
            &t.force,
            h,
            dt,
            self.neighbours.reference(),
            self.neighbours.moved_limit2(),
        );
        let limit = 0.5 * self.model.repulsion_range;
        if moved.max_d2.is_nan() || moved.max_d2 > limit * limit {
            // Keep the last good state: undo this drift and half kick.
            integrator::undo_drift(&mut t.pos, &t.vel, dt);
            integrator::kick(&mut t.vel, &t.force, -h);
            return Err(self.blow_up(moved.max_d2.sqrt()));
        }
        if moved.beyond {
            let t = &self.tissue;
            self.neighbours.update(
                &t.pos,
                &t.bead_cell,
                &t.rings,
                &self.model.domain,
                self.rule,
            );
        }
        let t = &mut self.tissue;
        t.step += 1;
        t.time = t.step as f64 * dt;
        forces::compute_and_kick(
            t,
            &self.model,
            &self.neighbours,
            self.scenario.run.seed,
            self.terms,
            h,
            &mut self.pairs,
        );
        if t.step.is_multiple_of(self.steps_per_division) {
            return Ok(Some(self.division_check()));
        }
        Ok(None)
    }

    /// Divides and removes cells as due; rebuilds the list if anything changed.
    pub fn division_check(&mut self) -> Events {
        let seed = self.scenario.run.seed;
        let before = self.tissue.n_cells();
        let mut ev =
            lifecycle::divide(&mut self.tissue, &self.model, &self.scenario.division, seed);
        ev.deaths = lifecycle::remove_dead(&mut self.tissue, &self.scenario.death);
        self.stats.divisions += ev.divisions;
        self.stats.failed_divisions += ev.failed;
        self.stats.deaths += ev.deaths;
        if ev.divisions > 0 || ev.deaths > 0 {
            // Keep beads in spatial order as the tissue grows: re-sort each
            // time the cell count passes a power of 1.1. The rule depends on
            // the state only, so a resumed run sorts at the same checks.
            let bucket = |n: usize| ((n.max(1) as f64).ln() / 1.1f64.ln()).floor() as i64;
            if bucket(before) != bucket(self.tissue.n_cells()) {
                let order = self.tissue.spatial_order(1.0);
                self.tissue.reorder_cells(&order);
            }
            self.refresh();
        }
        ev
    }

    fn blow_up(&self, displacement: f64) -> BlowUp {
        let m = &self.model;
        let dt = m.dt;
        let k_max = m.types.iter().map(|t| t.stiffness).fold(0.0, f64::max);
        let mu_max = m.friction.iter().copied().fold(0.0, f64::max);
        // Stability numbers of MODEL.md §4; the largest names the culprit.
        let candidates = [
            (
                dt * (m.repulsion_stiffness / m.bead_mass).sqrt() / 0.2,
                "contact.repulsion_stiffness (k_R)",
            ),
            (
                dt * (4.0 * k_max / m.bead_mass).sqrt() / 0.4,
                "the bond stiffness of a cell_type (K)",
            ),
            (
                dt * (m.drag + 4.0 * mu_max) / m.bead_mass,
                "contact.friction (μ) or mechanics.drag (γ)",
            ),
        ];
        let (ratio, culprit) = candidates
            .iter()
            .copied()
            .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a });
        let what = if displacement.is_nan() {
            "a bead position became NaN".to_string()
        } else {
            format!(
                "a bead moved {displacement:.4} in one step, more than r_R/2 = {:.4}",
                0.5 * m.repulsion_range
            )
        };
        BlowUp {
            time: self.tissue.time,
            step: self.tissue.step,
            message: format!(
                "{what}. Reduce run.dt (now {dt:e}); the stiffest term is {culprit} \
                 (stability ratio {ratio:.2}, should be below 1). The last good state is kept."
            ),
        }
    }
}
