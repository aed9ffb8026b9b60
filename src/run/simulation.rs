//! One run: the state, the neighbour list and the schedule of steps,
//! division checks and output frames. Knows nothing of files.

use crate::config::{DomainKind, Scenario};
use crate::growth::Depends;
use crate::model::Model;
use crate::model::initial::{self, InitialError};
use crate::model::pressure;
use crate::model::tissue::Tissue;
use crate::physics::forces::{self, Contacts, Fetch, ForceLoop, Kick, PairForces, Terms};
use crate::physics::integrator::{self, Kicks};
use crate::physics::lifecycle::{self, Events};
use crate::physics::neighbours::{BuildState, NeighbourList, PairRule};
use crate::run::selfcheck::{Fixture, Stepper};
use crate::simd::fetch::{FetchBy, FetchChoice};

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
    /// The step whose force evaluation `tissue.contact` holds (steps with
    /// [`Contacts::Skip`] leave it as it was).
    contacts_at: u64,
    /// The half kicks that the next step's opening pass owes
    /// ([`Simulation::step_with`]): [`Kicks::Opening`] when the velocities
    /// are the last step's end; [`Kicks::ClosingAndOpening`] when that step
    /// left its closing kick (`tissue.vel` holds the half-step velocities);
    /// [`Kicks::Done`] when its force loop also did the next opening kick
    /// (`tissue.vel` holds the next half-step velocities).
    owed: Kicks,
    /// How the lane loops fetch, and why ([`Simulation::fetch_choice`]);
    /// `None` until the first neighbour build.
    fetch: Option<FetchChoice>,
    /// The cell count before the first change of the cells (a division, a
    /// death, a rule's edit) not yet put in order ([`Simulation::apply_changes`]).
    pub(crate) changed_from: Option<usize>,
    /// Whether the forces and the list are those of the changed cells
    /// ([`Simulation::refresh_changes`]) with no edit since.
    pub(crate) refreshed: bool,
}

/// Chooses and checks the SIMD level of this process once
/// ([`crate::run::selfcheck::resolve`]), with the check's tissues stepped as
/// simulations. Every public constructor of [`Simulation`] calls it, so
/// no entry point runs an unchecked level.
pub fn resolve_kernel() -> &'static crate::simd::Choice {
    crate::run::selfcheck::resolve(Simulation::for_check)
}

/// Number of steps of `dt` in `interval` (at least 1).
pub fn steps_in(interval: f64, dt: f64) -> u64 {
    ((interval / dt).round() as u64).max(1)
}

impl Simulation {
    /// Sets up the initial state of a validated scenario.
    pub fn new(scenario: Scenario) -> Result<Simulation, InitialError> {
        let model = Model::from_scenario(&scenario);
        let mut tissue = initial::build(&scenario, &model)?;
        forces::terms::start(&mut tissue, &model, scenario.run.seed);
        Ok(Self::from_state(scenario, model, tissue))
    }

    /// A simulation from a given state.
    pub fn from_state(scenario: Scenario, model: Model, tissue: Tissue) -> Simulation {
        resolve_kernel();
        let mut sim = Self::assemble(scenario, model, tissue, Stats::default());
        sim.refresh();
        sim
    }

    /// A tissue of the SIMD self-check as a simulation, without the check
    /// (which is in progress).
    pub(crate) fn for_check(f: Fixture) -> Box<dyn Stepper> {
        let mut sim = Self::assemble(f.scenario, f.model, f.tissue, Stats::default());
        sim.terms = f.terms;
        sim.refresh();
        Box::new(sim)
    }

    /// The simulation around a state, with its schedule and an empty list.
    fn assemble(scenario: Scenario, model: Model, tissue: Tissue, stats: Stats) -> Simulation {
        let dt = scenario.run.dt;
        let rule = Self::rule_for(&scenario, &model);
        let tissue_step = tissue.step;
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
            // A checkpoint's contacts are those of its state (the runner
            // records them before it saves); a new state's come from
            // `refresh`.
            contacts_at: tissue_step,
            owed: Kicks::Opening,
            fetch: None,
            changed_from: None,
            refreshed: false,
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
        resolve_kernel();
        let model = Model::from_scenario(&scenario);
        let mut sim = Self::assemble(scenario, model, tissue, stats);
        let t = &sim.tissue;
        sim.neighbours
            .restore(list, &t.bead_cell, &t.rings, &sim.model.domain, sim.rule);
        sim.update_pressures();
        sim.choose_fetch();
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
        self.refresh_folding(true);
    }

    /// [`Simulation::refresh`], folding the cells into a periodic box first
    /// or not.
    fn refresh_folding(&mut self, fold: bool) {
        self.settle();
        if fold && self.model.domain.kind == DomainKind::Periodic {
            self.tissue.fold_into_box(self.model.domain.size);
        }
        self.rebuild_list();
        pressure::set_pressures(&mut self.tissue, &self.model);
        self.choose_fetch();
        let terms = self.kernel_terms();
        forces::compute(
            &mut self.tissue,
            &self.model,
            &self.neighbours,
            self.scenario.run.seed,
            terms,
            &mut self.pairs,
        );
        self.contacts_at = self.tissue.step;
    }

    /// How the lane loops of this simulation fetch scattered values, and
    /// why: set by [`Terms::fetch`], forced by `CEDEM_FETCH`, or timed on
    /// the tissue at its first neighbour build and again whenever the bead
    /// count has doubled since ([`crate::simd::fetch`]). Both ways give the same
    /// bits, so the choice never changes a result.
    pub fn fetch_choice(&self) -> FetchChoice {
        self.fetch.unwrap_or(FetchChoice {
            fetch: self.terms.fetching(),
            by: FetchBy::NoLanes,
        })
    }

    /// Which kernel this simulation's steps run, for `summary.json` and
    /// `cedem bench`: the process's SIMD level and how its self-check went
    /// (`null` where no entry point has resolved it), the force loop, and
    /// the fetch with the timings behind it.
    pub fn kernel(&self) -> serde_json::Value {
        let how = self.force_loop();
        serde_json::json!({
            "simd": crate::simd::choice().map(|c| c.to_json()),
            "force_loop": how.name(),
            "fetch": self.fetch_choice().to_json(),
        })
    }

    /// The loop the next force evaluation takes ([`forces::force_loop_of`]).
    pub fn force_loop(&self) -> ForceLoop {
        forces::force_loop_of(&self.tissue, &self.model, &self.neighbours, self.terms)
    }

    /// The terms the force loop runs with: [`Simulation::terms`] with the
    /// chosen fetch.
    fn kernel_terms(&self) -> Terms {
        Terms {
            fetch: Some(self.fetch_choice().fetch),
            ..self.terms
        }
    }

    /// Makes or renews the fetch choice for the present state (the list
    /// built, the pressures set): keeps one that still holds; else a fetch
    /// set or forced; else, where a lane loop runs, times a few force
    /// evaluations of this very tissue each way, alternating, into scratch
    /// copies of the force arrays, so that the state is left as it was.
    fn choose_fetch(&mut self) {
        let beads = self.tissue.n_beads();
        let lanes = self.force_loop() != ForceLoop::Bead;
        if let Some(c) = self.fetch {
            let holds = match c.by {
                FetchBy::NoLanes => !lanes,
                FetchBy::Set => self.terms.fetch == Some(c.fetch),
                FetchBy::Environment => true,
                FetchBy::Timed { .. } => lanes && !c.stale_at(beads),
            };
            if holds {
                return;
            }
        }
        let choice = if let Some(f) = self.terms.fetch {
            FetchChoice {
                fetch: f,
                by: FetchBy::Set,
            }
        } else if let Some(f) = crate::simd::fetch::forced() {
            FetchChoice {
                fetch: f,
                by: FetchBy::Environment,
            }
        } else if !lanes {
            FetchChoice {
                fetch: Fetch::default(),
                by: FetchBy::NoLanes,
            }
        } else {
            let t = &mut self.tissue;
            let saved = (t.force.clone(), t.contact.clone());
            let (model, nl, seed, terms) = (
                &self.model,
                &self.neighbours,
                self.scenario.run.seed,
                self.terms,
            );
            let pairs = &mut self.pairs;
            let c = crate::simd::fetch::time_on(beads, |f| {
                let terms = Terms {
                    fetch: Some(f),
                    ..terms
                };
                forces::compute(t, model, nl, seed, terms, pairs);
            });
            (t.force, t.contact) = saved;
            tracing::debug!(
                "fetch: {} ({})",
                c.fetch.name(),
                c.to_json()["timed"].to_string()
            );
            c
        };
        self.neighbours.fetch = choice.fetch;
        self.fetch = Some(choice);
    }

    /// Whether `tissue.contact` holds the contact forces of the current
    /// state (of the last step's force evaluation).
    pub fn contacts_fresh(&self) -> bool {
        self.contacts_at == self.tissue.step
    }

    /// Brings the state to a step's end with its contact forces: when the
    /// last step skipped them, computes them into `tissue.contact`; then
    /// settles ([`Simulation::settle`]). Positions and forces stay as they
    /// are. The velocity terms read the half-step velocities that the step
    /// read: as they stand while the closing kick is pending (the bits the
    /// step would have recorded), else recovered from the full-step ones as
    /// `v − h F`, exact up to rounding (after taking back an opening kick
    /// run ahead: [`Simulation::settle`]). That second case is the state a
    /// blow-up rolled back to without a checkpoint to replay from, itself
    /// exact up to rounding.
    pub fn refresh_contacts(&mut self) {
        if self.contacts_fresh() {
            self.settle();
            return;
        }
        // The half-step velocities stand as they are while the closing kick
        // is pending; otherwise they are recovered from the settled ones.
        let recover = self.owed != Kicks::ClosingAndOpening;
        if recover {
            self.settle();
        }
        let h = self.half_kick();
        self.update_pressures();
        let terms = self.kernel_terms();
        let t = &mut self.tissue;
        let (force, vel) = (t.force.clone(), t.vel.clone());
        if recover {
            integrator::kick(&mut t.vel, &force, -h);
        }
        forces::compute(
            t,
            &self.model,
            &self.neighbours,
            self.scenario.run.seed,
            terms,
            &mut self.pairs,
        );
        (t.force, t.vel) = (force, vel);
        self.contacts_at = t.step;
        self.settle();
    }

    /// Whether the velocities are a step's end: the last step did its
    /// closing half kick, and no more (a step with [`Contacts::Skip`]
    /// leaves the kick to the next step, or does the next step's too).
    pub fn settled(&self) -> bool {
        self.owed == Kicks::Opening
    }

    /// Brings the velocities to the last step's end. Where that step left
    /// its closing half kick (with friction or bond damping), applies it:
    /// the bits the step would have given them itself. Where its force
    /// loop also did the next step's opening kick (without them), takes
    /// that kick back, `v − h F`: exact up to rounding. A run never needs
    /// the second case: it records the steps whose state it reads
    /// ([`Simulation::step_with`]).
    pub fn settle(&mut self) {
        let h = self.half_kick();
        match std::mem::replace(&mut self.owed, Kicks::Opening) {
            Kicks::Opening => {}
            Kicks::ClosingAndOpening => {
                integrator::kick(&mut self.tissue.vel, &self.tissue.force, h)
            }
            Kicks::Done => integrator::kick(&mut self.tissue.vel, &self.tissue.force, -h),
        }
    }

    /// Sets the cells' growth pressures for the present state
    /// ([`pressure::set_pressures`]) where they may have changed since they
    /// were last set: always for a law of the time or the shape, and for
    /// every law when the cells are not those they were set for (a restored
    /// state's are not saved).
    fn update_pressures(&mut self) {
        let t = &self.tissue;
        if self.model.growth.depends() != Depends::Type || t.pressure.len() != t.n_cells() {
            pressure::set_pressures(&mut self.tissue, &self.model);
        }
    }

    /// A half kick's factor, `dt / 2m` (`v += h F`).
    fn half_kick(&self) -> f64 {
        self.model.dt / (2.0 * self.model.bead_mass)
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
        self.fetch = None;
        self.refresh();
    }

    /// One velocity-Verlet step, then a division check when one is due;
    /// records the contact forces ([`Simulation::step_with`]).
    pub fn step(&mut self) -> Result<Option<Events>, BlowUp> {
        self.step_with(Contacts::Record)
    }

    /// [`Simulation::step`] for a state that nothing reads before the next
    /// step, with [`Contacts::Skip`]: the contact forces are not written
    /// into `tissue.contact` (only measurements, outputs and checkpoints
    /// read them), and unless a division check is due the kicks run ahead
    /// ([`Kick::Ahead`]): where the forces read other beads' velocities
    /// (the closing half kick is then a pass of its own), the closing kick
    /// waits for the next step, which does it in its opening pass; where
    /// they do not, the force loop also does the next step's opening kick,
    /// and that step's opening pass only drifts ([`integrator::Kicks`]).
    /// The state is then the step's positions and forces with the
    /// velocities half a step behind or ahead of its end
    /// ([`Simulation::settled`], [`Simulation::settle`]). A run records on
    /// the steps before its frames, checkpoints and end
    /// ([`Simulation::contacts_fresh`]). Positions, the forces and, at the
    /// recorded steps, the velocities are the same bits either way.
    pub fn step_with(&mut self, contacts: Contacts) -> Result<Option<Events>, BlowUp> {
        if self.advance(contacts)? {
            return Ok(Some(self.division_check()));
        }
        Ok(None)
    }

    /// [`Simulation::step_with`] without its division check: one step, and
    /// whether a check is due at its end. The caller then runs
    /// [`Simulation::division_check`] before the next step, after reading
    /// the state as the interval ends if it likes (a run records its frames
    /// there: a frame at a check shows the tissue before the check acts).
    pub fn advance(&mut self, contacts: Contacts) -> Result<bool, BlowUp> {
        let (dt, h) = (self.model.dt, self.half_kick());
        let owed = std::mem::replace(&mut self.owed, Kicks::Opening);
        let t = &mut self.tissue;
        let moved = integrator::kick_drift(
            &mut t.pos,
            &mut t.vel,
            &t.force,
            h,
            dt,
            self.neighbours.reference(),
            self.neighbours.moved_limit2(),
            owed,
        );
        let limit = 0.5 * self.model.repulsion_range;
        if moved.max_d2.is_nan() || moved.max_d2 > limit * limit {
            // Keep the last good state: undo this drift and the opening
            // half kick, wherever it was done (a deferred closing kick
            // stays done): the state is the last step's end, up to
            // rounding.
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
        let divides = t.step.is_multiple_of(self.steps_per_division);
        // A state that nothing reads before the next step may run its
        // kicks ahead: the force loop does the next step's opening kick
        // too, or a closing kick that would be a pass of its own waits for
        // that step's opening pass.
        let kick = if contacts == Contacts::Skip && !divides {
            Kick::Ahead
        } else {
            Kick::Now
        };
        forces::terms::advance(&mut self.tissue, &self.model, self.scenario.run.seed);
        self.update_pressures();
        let terms = self.kernel_terms();
        let t = &mut self.tissue;
        self.owed = forces::compute_and_kick(
            t,
            &self.model,
            &self.neighbours,
            self.scenario.run.seed,
            terms,
            h,
            contacts,
            kick,
            &mut self.pairs,
        );
        if contacts == Contacts::Record {
            self.contacts_at = t.step;
        }
        Ok(divides)
    }

    /// Divides and removes cells as due; rebuilds the list if anything changed.
    pub fn division_check(&mut self) -> Events {
        let ev = self.divide_and_remove();
        self.apply_changes();
        ev
    }

    /// The divisions and deaths of a division check, without the list and
    /// forces of the new cells: [`Simulation::apply_changes`] (or
    /// [`Simulation::refresh_changes`] to read them first) follows.
    pub fn divide_and_remove(&mut self) -> Events {
        // The new rings' beads take their velocities from the step's end.
        self.settle();
        let seed = self.scenario.run.seed;
        let before = self.tissue.n_cells();
        let mut ev =
            lifecycle::divide(&mut self.tissue, &self.model, &self.scenario.division, seed);
        ev.deaths = lifecycle::remove_dead(&mut self.tissue, &self.scenario.death);
        self.stats.divisions += ev.divisions;
        self.stats.failed_divisions += ev.failed;
        self.stats.deaths += ev.deaths;
        if ev.divisions > 0 || ev.deaths > 0 {
            self.changed(before);
        }
        ev
    }

    /// Notes a change of the cells, made from a state of `before` cells.
    pub(crate) fn changed(&mut self, before: usize) {
        self.changed_from.get_or_insert(before);
        self.refreshed = false;
    }

    /// Whether cells changed since the list and forces were last computed
    /// ([`Simulation::refresh_changes`] has work to do).
    pub fn refresh_due(&self) -> bool {
        self.changed_from.is_some() && !self.refreshed
    }

    /// Gives the changed cells their list and forces (and contact forces)
    /// for reading, without putting them in order or folding them into the
    /// box (the order is taken from the centroids as they are): the state
    /// that [`Simulation::apply_changes`] then completes.
    pub fn refresh_changes(&mut self) {
        if self.refresh_due() {
            self.refresh_folding(false);
            self.refreshed = true;
        }
    }

    /// After changes of the cells (divisions, deaths, edits): keeps the beads
    /// in spatial order as the tissue grows, rebuilds the list and
    /// recomputes the forces. Returns whether anything had changed.
    pub fn apply_changes(&mut self) -> bool {
        let Some(before) = self.changed_from.take() else {
            return false;
        };
        // Re-sort each time the cell count passes a power of 1.1. The rule
        // depends on the state only, so a resumed run sorts at the same
        // checks.
        let bucket = |n: usize| ((n.max(1) as f64).ln() / 1.1f64.ln()).floor() as i64;
        let sort = bucket(before) != bucket(self.tissue.n_cells());
        if sort {
            let order = self.tissue.spatial_order(1.0);
            self.tissue.reorder_cells(&order);
        }
        let periodic = self.model.domain.kind == DomainKind::Periodic;
        // Refreshed for reading and unchanged since: only a cell folded
        // back into the box needs the list and forces again.
        let folded = !sort
            && self.refreshed
            && periodic
            && self.tissue.fold_into_box(self.model.domain.size);
        if sort || !self.refreshed || folded {
            self.refresh();
        }
        self.refreshed = false;
        true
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

impl Stepper for Simulation {
    fn step(&mut self, contacts: Contacts) -> Result<(), String> {
        self.step_with(contacts)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn tissue(&self) -> &Tissue {
        &self.tissue
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }
    fn force_loop(&self) -> ForceLoop {
        Simulation::force_loop(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn bits(v: &[DVec2]) -> Vec<[u64; 2]> {
        v.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
    }

    /// The largest difference between `a` and `b`, bead by bead, and the
    /// largest magnitude in `a` (for comparisons up to rounding).
    fn off_and_scale(a: &[DVec2], b: &[DVec2]) -> (f64, f64) {
        let scale = a.iter().map(|v| v.length()).fold(0.0, f64::max);
        let off = a
            .iter()
            .zip(b)
            .map(|(x, y)| (*x - *y).length())
            .fold(0.0, f64::max);
        (off, scale)
    }

    /// A packed lattice just below the division area, with friction
    /// (velocity coupled: the forces are computed before the kick) and
    /// noise: many contacts, and divisions within the first steps.
    fn growing() -> Simulation {
        growing_with(10.0)
    }

    /// A cluster in a matrix that grows and divides, with noise and the
    /// inter-membrane friction `mu`.
    fn growing_with(mu: f64) -> Simulation {
        let mut base = Scenario::default();
        base.domain.size = [6.0, 6.0];
        base.initial.kind = crate::config::InitialKind::ClusterInMatrix;
        base.initial.inclusion_radius = 1.5;
        base.initial.area = 0.9;
        base.contact.friction = mu;
        base.mechanics.noise_temperature = 1e-4;
        base.division.interval = 0.005;
        Simulation::new(base).unwrap()
    }

    #[test]
    fn skipping_the_contacts_changes_nothing_else_and_recording_catches_up() {
        // With friction a skipped step leaves its closing kick to the next
        // step; without, its force loop does the next step's opening kick.
        for mu in [10.0, 0.0] {
            let (mut every, mut some) = (growing_with(mu), growing_with(mu));
            let (mut stale, mut unsettled, mut divisions) = (0, 0, 0);
            for k in 1..=400u64 {
                let record = k.is_multiple_of(7);
                let ev = every.step().unwrap();
                let contacts = if record {
                    Contacts::Record
                } else {
                    Contacts::Skip
                };
                some.step_with(contacts).unwrap();
                let (a, b) = (&every.tissue, &some.tissue);
                assert_eq!(bits(&a.pos), bits(&b.pos), "μ {mu}: positions, step {k}");
                assert_eq!(bits(&a.force), bits(&b.force), "μ {mu}: forces, step {k}");
                // The kicks run ahead unless the state is recorded or a
                // division check was due. Settling gives the step's bits
                // where the closing kick waited, and takes the opening kick
                // back up to rounding where it ran ahead.
                let checked = k.is_multiple_of(some.steps_per_division);
                assert_eq!(some.settled(), record || checked, "μ {mu}: step {k}");
                let mut settled = some.clone();
                settled.settle();
                if mu != 0.0 || some.settled() {
                    let v = bits(&settled.tissue.vel);
                    assert_eq!(bits(&a.vel), v, "μ {mu}: velocities, step {k}");
                } else {
                    let (off, scale) = off_and_scale(&a.vel, &settled.tissue.vel);
                    assert!(
                        off <= 1e-12 * scale,
                        "μ {mu}: velocities off by {off}, step {k}"
                    );
                }
                if !some.settled() {
                    unsettled += 1;
                    let what = "the velocities are not the step's end";
                    assert_ne!(bits(&a.vel), bits(&b.vel), "μ {mu}: {what}, step {k}");
                }
                assert!(every.contacts_fresh() && every.settled());
                // A division refreshes every force, the contacts with them.
                let divided = ev.is_some_and(|e| e.divisions > 0);
                divisions += divided as u64;
                assert_eq!(some.contacts_fresh(), record || divided, "μ {mu}: step {k}");
                if some.contacts_fresh() {
                    let what = "contacts";
                    assert_eq!(
                        bits(&a.contact),
                        bits(&b.contact),
                        "μ {mu}: {what}, step {k}"
                    );
                } else {
                    stale += (bits(&a.contact) != bits(&b.contact)) as u32;
                }
            }
            let n0 = growing_with(mu).tissue.n_beads();
            assert!(divisions > 0 && every.tissue.n_beads() > n0);
            // The skipped steps did leave the array as it was, and the
            // kicks ahead of or behind the steps' ends.
            assert!(stale > 300, "μ {mu}: {stale} stale steps");
            assert!(unsettled > 250, "μ {mu}: {unsettled} unsettled steps");
        }
    }

    #[test]
    fn refresh_contacts_recomputes_a_skipped_steps_contacts() {
        let (mut every, mut some) = (growing(), growing());
        for _ in 0..23 {
            every.step().unwrap();
            some.step_with(Contacts::Skip).unwrap();
        }
        // With the closing kick pending, the half-step velocities are at
        // hand: the contacts and, settled, the velocities have the bits of
        // the recorded run.
        let mut pending = some.clone();
        assert!(!pending.contacts_fresh() && !pending.settled());
        pending.refresh_contacts();
        assert!(pending.contacts_fresh() && pending.settled());
        let a = &every.tissue;
        for (what, x, y) in [
            ("contacts", &a.contact, &pending.tissue.contact),
            ("positions", &a.pos, &pending.tissue.pos),
            ("velocities", &a.vel, &pending.tissue.vel),
            ("forces", &a.force, &pending.tissue.force),
        ] {
            assert_eq!(bits(x), bits(y), "{what}");
        }
        // Nor can such a state be saved: a checkpoint is a step's end.
        use crate::run::checkpoint::{Schedule, Status, encode};
        let refused = encode(&some, Status::Running, &Schedule::default(), "");
        assert!(refused.unwrap_err().to_string().contains("behind or ahead"));
        assert!(encode(&pending, Status::Running, &Schedule::default(), "").is_ok());
        // Settled first (as after a blow-up's roll-back), the half-step
        // velocities are recovered up to rounding, and with them the
        // friction.
        some.settle();
        assert!(!some.contacts_fresh());
        let before = some.tissue.clone();
        assert!(encode(&some, Status::Running, &Schedule::default(), "").is_err());
        some.refresh_contacts();
        assert!(some.contacts_fresh());
        let b = &some.tissue;
        assert_eq!(bits(&b.pos), bits(&before.pos));
        assert_eq!(bits(&b.vel), bits(&before.vel));
        assert_eq!(bits(&b.force), bits(&before.force));
        let (worst, scale) = off_and_scale(&a.contact, &b.contact);
        assert!(scale > 0.0);
        assert!(worst <= 1e-12 * scale, "{worst} against {scale}");
        assert_ne!(bits(&before.contact), bits(&b.contact));
        // Without friction the skipped steps ran the opening kick ahead:
        // taken back, the state and its contacts are the recorded run's,
        // the velocities up to rounding.
        let (mut every, mut some) = (growing_with(0.0), growing_with(0.0));
        for _ in 0..23 {
            every.step().unwrap();
            some.step_with(Contacts::Skip).unwrap();
        }
        assert!(!some.contacts_fresh() && !some.settled());
        assert!(encode(&some, Status::Running, &Schedule::default(), "").is_err());
        some.refresh_contacts();
        assert!(some.contacts_fresh() && some.settled());
        let (a, b) = (&every.tissue, &some.tissue);
        assert_eq!(bits(&a.pos), bits(&b.pos));
        assert_eq!(bits(&a.force), bits(&b.force));
        for (what, x, y) in [
            ("velocities", &a.vel, &b.vel),
            ("contacts", &a.contact, &b.contact),
        ] {
            let (worst, scale) = off_and_scale(x, y);
            assert!(
                scale > 0.0 && worst <= 1e-12 * scale,
                "{what}: {worst} against {scale}"
            );
        }
    }
}
