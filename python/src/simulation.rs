//! `cedem.Simulation`: one run in memory, stepped from Python.

use crate::convert::{array, json_to_py, set_args, str_array, xy_array};
use crate::rules::{CellData, PyRules, Rule};
use crate::{BlowUp, load, pool};
use cedem::measure::{self, Frame};
use cedem::model::Model;
use cedem::run::edit::CellEdit;
use cedem::run::runner::{act_at_point, step_to_point};
use cedem::run::simulation::Simulation as Engine;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Steps between calls of a rule of interval `every` [time]; `None`: the
/// division interval (the call then comes after each division check).
pub fn steps_of(engine: &Engine, every: Option<f64>) -> PyResult<u64> {
    match every {
        None => Ok(engine.steps_per_division),
        Some(t) if t.is_finite() && t > 0.0 => {
            Ok(cedem::run::simulation::steps_in(t, engine.model.dt))
        }
        Some(t) => Err(PyValueError::new_err(format!(
            "every must be a finite time > 0, not {t}"
        ))),
    }
}

/// 32-bit FNV-1a of a rule stream's name (for `Simulation.rng`).
fn name_key(name: &str) -> u64 {
    name.bytes()
        .fold(0x811c_9dc5u32, |h, b| {
            (h ^ u32::from(b)).wrapping_mul(0x0100_0193)
        })
        .into()
}

/// How long the step loop runs without the interpreter before it looks for
/// Ctrl-C (`KeyboardInterrupt`).
const SIGNAL_CHECK: Duration = Duration::from_millis(100);

/// How a stretch of steps without the interpreter ended.
enum Stretch {
    /// Reached the target step.
    Done,
    /// Ran [`SIGNAL_CHECK`]: look for signals, then go on.
    Paused,
    /// Stopped at the first confluent output frame (`run.stop_at_confluence`).
    Confluent,
    /// A rule raised: its exception goes to the caller.
    RuleFailed,
}

/// A simulation of a scenario, held in memory and stepped from Python.
///
/// Made with :meth:`Simulation.from_file`. Times are in the model's time
/// unit (the drag γ = 1 and bead mass set it), lengths in its length unit
/// (A_div = 1), forces in force units; see ``docs/python.md``.
///
/// Stepping gives the same bits as ``cedem run`` of the same scenario and
/// seed, at any thread count: ``sim.run()`` ends in the state that
/// ``cedem run`` writes as its last frame (``summary()["checksum"]`` equals
/// the ``checksum`` of its ``summary.json``).
#[pyclass(module = "cedem", name = "Simulation")]
pub struct PySimulation {
    sim: Engine,
    pool: Arc<rayon::ThreadPool>,
    /// The rules of :meth:`add_rule`, called by :meth:`step` and :meth:`run`.
    rules: Vec<Rule>,
    /// Whether a rule is being called: edits then wait for the end of the
    /// rule point, and stepping is refused.
    in_rule: bool,
    /// What `sim` is swapped with while the run loop holds the state.
    spare: Option<Engine>,
    /// A stop at confluence is still to come: `run.stop_at_confluence` is on
    /// and no output frame has been confluent yet (as `cedem run`, a tissue
    /// confluent at the start never stops).
    confluence_pending: bool,
}

impl PySimulation {
    /// A simulation object around `engine` (the one rules are given by
    /// `cedem.run` with rules).
    pub fn viewer(py: Python<'_>, engine: Engine, threads: usize) -> PyResult<Py<PySimulation>> {
        let me = PySimulation {
            sim: engine,
            pool: Arc::new(pool(threads)?),
            rules: Vec::new(),
            in_rule: false,
            spare: None,
            confluence_pending: false,
        };
        Py::new(py, me)
    }

    /// The state.
    pub fn engine(&self) -> &Engine {
        &self.sim
    }

    /// The state, to change.
    pub fn engine_mut(&mut self) -> &mut Engine {
        &mut self.sim
    }

    /// Gives `view` the run loop's state `sim` for the rules' calls
    /// (`sim` holds `view`'s own until [`PySimulation::take_back`]).
    pub fn lend(view: &Bound<'_, PySimulation>, sim: &mut Engine) {
        let mut v = view.borrow_mut();
        std::mem::swap(&mut v.sim, sim);
        v.in_rule = true;
    }

    /// Takes the state lent by [`PySimulation::lend`] back into `sim`.
    pub fn take_back(view: &Bound<'_, PySimulation>, sim: &mut Engine) {
        let mut v = view.borrow_mut();
        std::mem::swap(&mut v.sim, sim);
        v.in_rule = false;
    }

    /// Steps until step `target` with the run loop of the crate
    /// ([`step_to_point`], [`act_at_point`]: the division checks and the
    /// rules of [`add_rule`](Self::add_rule) at their points), without the
    /// interpreter but for the rules, looking for signals every
    /// [`SIGNAL_CHECK`]; `confluence`: stop at the first confluent output
    /// frame if one is pending. Returns whether it stopped at confluence.
    fn advance(slf: &Bound<'_, Self>, target: u64, confluence: bool) -> PyResult<bool> {
        let py = slf.py();
        loop {
            let mut me = slf.borrow_mut();
            if me.in_rule {
                return Err(PyRuntimeError::new_err(
                    "a rule cannot step the simulation: it is called between two steps",
                ));
            }
            let mut rules = (!me.rules.is_empty()).then(|| PyRules {
                rules: me.rules.iter().map(|r| r.clone_ref(py)).collect(),
                view: slf.clone().unbind(),
                record: serde_json::Value::Null,
                error: None,
            });
            // The loop holds the state; the rules get it back for their calls.
            let spare = match me.spare.take() {
                Some(s) => s,
                None => me.sim.clone(),
            };
            let mut sim = std::mem::replace(&mut me.sim, spare);
            let (pool, mut pending) = (me.pool.clone(), me.confluence_pending);
            drop(me);
            let stretch = py.detach(|| {
                pool.install(|| {
                    let started = Instant::now();
                    while sim.tissue.step < target {
                        // Python sees the state after the last step, at a
                        // pause for signals (Ctrl-C leaves it there) and at
                        // a confluent frame: those steps record the contact
                        // forces (and end with the step's velocities); the
                        // others skip them, as `cedem run` between frames.
                        let next = sim.tissue.step + 1;
                        let pause = started.elapsed() >= SIGNAL_CHECK;
                        let observed = next >= target
                            || pause
                            || (confluence && pending && next.is_multiple_of(sim.steps_per_output));
                        let hook = rules.as_ref().map(|r| r as &dyn cedem::run::runner::Rules);
                        let point = match step_to_point(&mut sim, observed, hook) {
                            Ok(p) => p,
                            Err(b) => {
                                // The rolled-back state, with its contacts.
                                sim.refresh_contacts();
                                return Err(b);
                            }
                        };
                        let step = sim.tissue.step;
                        // As `cedem run`: a frame at a check shows the
                        // tissue before it.
                        if confluence && pending && step.is_multiple_of(sim.steps_per_output) {
                            let m = &sim.scenario.measure;
                            let c =
                                measure::coverage(&sim.tissue, &sim.model, m.coverage_resolution);
                            if c >= m.confluence_threshold {
                                pending = false;
                                return Ok(Stretch::Confluent);
                            }
                        }
                        let hook = rules
                            .as_mut()
                            .map(|r| r as &mut dyn cedem::run::runner::Rules);
                        if act_at_point(&mut sim, point, hook).rule_error.is_some() {
                            return Ok(Stretch::RuleFailed);
                        }
                        if pause {
                            return Ok(Stretch::Paused);
                        }
                    }
                    Ok::<_, cedem::run::simulation::BlowUp>(Stretch::Done)
                })
            });
            let mut me = slf.borrow_mut();
            let spare = std::mem::replace(&mut me.sim, sim);
            me.spare = Some(spare);
            me.confluence_pending = pending;
            drop(me);
            match stretch {
                Err(b) => return Err(BlowUp::new_err(b.to_string())),
                Ok(Stretch::Confluent) => return Ok(true),
                Ok(Stretch::Done) => return Ok(false),
                Ok(Stretch::RuleFailed) => {
                    let e = rules.and_then(|mut r| r.error.take());
                    return Err(e.unwrap_or_else(|| PyRuntimeError::new_err("a rule failed")));
                }
                Ok(Stretch::Paused) => py.check_signals()?,
            }
        }
    }

    /// After an edit: the list and forces of the changed cells, unless a
    /// rule is being called (the rule point completes them).
    fn changed(&mut self, py: Python<'_>) {
        if self.in_rule {
            return;
        }
        let (sim, pool) = (&mut self.sim, &self.pool);
        py.detach(|| pool.install(|| sim.apply_changes()));
    }

    /// The ids `ids` (an int or a sequence of ints) as a list.
    fn ids_of(ids: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
        if let Ok(one) = ids.extract::<u64>() {
            return Ok(vec![one]);
        }
        let np = ids.py().import("numpy")?;
        let arr = np.call_method1("asarray", (ids,))?;
        let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "i" | "u") && arr.len()? > 0 {
            return Err(PyValueError::new_err(format!(
                "ids must be cell ids (integers), not {kind:?} values"
            )));
        }
        arr.call_method0("ravel")?
            .call_method0("tolist")?
            .extract::<Vec<i64>>()?
            .into_iter()
            .map(|i| {
                u64::try_from(i).map_err(|_| PyValueError::new_err(format!("no cell has id {i}")))
            })
            .collect()
    }

    /// A field of `set_cells`: `None`, one value for every cell, or one per cell.
    fn per_cell<'py, T: FromPyObjectOwned<'py> + Clone>(
        what: &str,
        v: Option<&Bound<'py, PyAny>>,
        n: usize,
    ) -> PyResult<Option<Vec<T>>> {
        let Some(v) = v else { return Ok(None) };
        if let Ok(one) = v.extract::<T>() {
            return Ok(Some(vec![one; n]));
        }
        let list: Vec<T> = v
            .py()
            .import("numpy")?
            .call_method1("asarray", (v,))?
            .call_method0("tolist")?
            .extract()
            .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
        if list.len() != n {
            return Err(PyValueError::new_err(format!(
                "{what}: {} values for {n} cells",
                list.len()
            )));
        }
        Ok(Some(list))
    }

    /// The list and forces of the cells changed since they were last
    /// computed, for a read that needs them. Only inside a rule is there
    /// any to do (an edit elsewhere rebuilds them at once): the first such
    /// read of a rule point, or the first after an edit, rebuilds them
    /// ([`Engine::refresh_changes`]), so a rule that reads none pays none.
    fn fresh(&mut self, py: Python<'_>) {
        if self.sim.refresh_due() {
            let (sim, pool) = (&mut self.sim, &self.pool);
            py.detach(|| pool.install(|| sim.refresh_changes()));
        }
    }

    /// Measures the present state (MODEL.md §8), without the interpreter.
    fn measure(&mut self, py: Python<'_>) -> Frame {
        self.fresh(py);
        let (sim, pool) = (&self.sim, &self.pool);
        py.detach(|| {
            pool.install(|| {
                measure::measure(
                    &sim.tissue,
                    &sim.model,
                    sim.scenario.measure.coverage_resolution,
                )
            })
        })
    }

    fn model(&self) -> &Model {
        &self.sim.model
    }
}

#[pymethods]
impl PySimulation {
    /// Loads a scenario file and sets up its initial state.
    ///
    /// Args:
    ///     path: the scenario file (TOML), e.g. ``"scenarios/mixture.toml"``.
    ///     overrides: scenario keys to change, as ``cedem run --set`` does:
    ///         a dict of dotted keys to values, ``{"contact.friction": 20,
    ///         "domain.size": [30, 30], "initial.kind": "row",
    ///         "cell_type.soft.stiffness": 300}`` (each value is written as a
    ///         TOML literal, strings quoted), or a list of ``"KEY=VALUE"``
    ///         strings taken as they are.
    ///     seed: the seed of every random draw (same as ``run.seed``).
    ///     threads: worker threads (0: one per core); any count gives the
    ///         same bits.
    ///
    /// Raises:
    ///     ValueError: a bad key or value, or an initial state that does not
    ///         fit, with the command line's message (file, line and key, and
    ///         the nearest valid key for a typo).
    #[staticmethod]
    #[pyo3(signature = (path, overrides=None, seed=None, threads=0))]
    fn from_file(
        py: Python<'_>,
        path: PathBuf,
        overrides: Option<&Bound<'_, PyAny>>,
        seed: Option<u64>,
        threads: usize,
    ) -> PyResult<PySimulation> {
        let set = set_args(overrides, seed)?;
        let (scenario, tissue) = load(&path, &set)?;
        let pool = pool(threads)?;
        let model = Model::from_scenario(&scenario);
        let sim = py.detach(|| pool.install(|| Engine::from_state(scenario, model, tissue)));
        let confluence_pending = sim.scenario.run.stop_at_confluence && {
            let m = &sim.scenario.measure;
            measure::coverage(&sim.tissue, &sim.model, m.coverage_resolution)
                < m.confluence_threshold
        };
        Ok(PySimulation {
            sim,
            pool: Arc::new(pool),
            rules: Vec::new(),
            in_rule: false,
            spare: None,
            confluence_pending,
        })
    }

    /// Takes ``n`` time steps of ``dt`` (velocity Verlet), with a division
    /// check every ``division.interval`` of simulated time, as ``cedem run``
    /// does. Does not stop at confluence.
    ///
    /// Raises:
    ///     cedem.BlowUp: a numerical blow-up (a ``RuntimeError``); the
    ///         message names the parameter to change and the simulation keeps
    ///         the last good state.
    ///     KeyboardInterrupt: Ctrl-C; the state is the one after the last
    ///         whole step.
    #[pyo3(signature = (n=1))]
    fn step(slf: &Bound<'_, Self>, n: u64) -> PyResult<()> {
        let target = slf.borrow().sim.tissue.step.saturating_add(n);
        Self::advance(slf, target, false).map(|_| ())
    }

    /// Runs for ``duration`` of simulated time [time], or, by default, up
    /// to the scenario's ``run.duration`` from the start (as ``cedem run``;
    /// nothing when already there). With ``run.stop_at_confluence`` it
    /// stops at the first output frame (every ``run.output_interval``) whose
    /// covered fraction reaches ``measure.confluence_threshold``, as
    /// ``cedem run`` does.
    ///
    /// Returns:
    ///     ``"completed"``, or ``"confluent"`` when it stopped at confluence.
    ///
    /// Raises:
    ///     cedem.BlowUp, KeyboardInterrupt: as :meth:`step`.
    ///     ValueError: a negative or non-finite duration.
    #[pyo3(signature = (duration=None))]
    fn run(slf: &Bound<'_, Self>, duration: Option<f64>) -> PyResult<&'static str> {
        let me = slf.borrow();
        let target = match duration {
            None => me.sim.total_steps,
            Some(d) if d.is_finite() && d >= 0.0 => {
                me.sim.tissue.step + (d / me.sim.model.dt).round() as u64
            }
            Some(d) => {
                return Err(PyValueError::new_err(format!(
                    "duration must be a finite time ≥ 0, not {d}"
                )));
            }
        };
        drop(me);
        let confluent = Self::advance(slf, target, true)?;
        Ok(if confluent { "confluent" } else { "completed" })
    }

    /// Simulated time [time]: ``step_count · dt``.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.tissue.time
    }

    /// Steps taken since the start.
    #[getter]
    fn step_count(&self) -> u64 {
        self.sim.tissue.step
    }

    /// The time step ``run.dt`` [time].
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.model.dt
    }

    /// The scenario's ``run.duration`` [time]: where :meth:`run` stops by
    /// default.
    #[getter]
    fn duration(&self) -> f64 {
        self.sim.scenario.run.duration
    }

    /// The seed of the run (``run.seed``).
    #[getter]
    fn seed(&self) -> u64 {
        self.sim.scenario.run.seed
    }

    /// Worker threads stepping the simulation.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Number of beads ``N``.
    #[getter]
    fn n_beads(&self) -> usize {
        self.sim.tissue.n_beads()
    }

    /// Number of cells.
    #[getter]
    fn n_cells(&self) -> usize {
        self.sim.n_cells()
    }

    /// Names of the cell types (``cell_type[*].name``), in type-index order:
    /// ``cells()["type_id"]`` indexes this list.
    #[getter]
    fn types(&self) -> Vec<String> {
        self.model().types.iter().map(|t| t.name.clone()).collect()
    }

    /// Bead positions [length], an ``(N, 2)`` float64 array (a copy).
    ///
    /// The beads of cell ``c`` are contiguous and counter-clockwise; each
    /// ring is unwrapped (continuous across a periodic boundary), with its
    /// centroid kept near the box ``[0, Lx) × [0, Ly)``. Fold into the box
    /// with ``positions % domain.size`` when needed.
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        xy_array(py, self.sim.tissue.pos.iter().map(|p| p.to_array()))
    }

    /// Bead velocities [length/time], an ``(N, 2)`` float64 array.
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        xy_array(py, self.sim.tissue.vel.iter().map(|p| p.to_array()))
    }

    /// Total force on each bead from the last force evaluation [force],
    /// an ``(N, 2)`` float64 array.
    fn forces<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.fresh(py);
        xy_array(py, self.sim.tissue.force.iter().map(|p| p.to_array()))
    }

    /// Contact force on each bead from other cells (repulsion, adhesion,
    /// friction) [force], an ``(N, 2)`` float64 array.
    fn contact_forces<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.fresh(py);
        xy_array(py, self.sim.tissue.contact.iter().map(|p| p.to_array()))
    }

    /// Index of each bead's cell, an ``(N,)`` int64 array: row of
    /// :meth:`cells`' arrays (``cells()["id"][bead_cell()]`` are the ids).
    fn bead_cell<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        array(
            py,
            self.sim
                .tissue
                .bead_cell
                .iter()
                .map(|&c| c as i64)
                .collect(),
        )
    }

    /// The measures of every cell (MODEL.md §8), a dict of arrays with one
    /// row per cell, in storage order (the order of :meth:`bead_cell`):
    ///
    /// - ``id`` (int64): unique cell id, never reused
    /// - ``type_id`` (int64): index into :attr:`types`; ``type`` (str): its name
    /// - ``generation`` (int64): 0 for initial cells, mother's + 1
    /// - ``parent`` (int64): the mother's id, −1 for an initial cell
    /// - ``lineage`` (int64): id of the root ancestor
    /// - ``age`` (float64): time since birth [time]
    /// - ``area`` [length²], ``perimeter`` [length] (float64)
    /// - ``centroid`` (float64, ``(n, 2)``): folded into the box when periodic [length]
    /// - ``circularity`` (float64): ``4πA/L²``
    /// - ``neighbours`` (int64): cells sharing a side (docs/analysis.md)
    /// - ``contacts`` (int64): other cells with a bead within ``r_c``
    /// - ``contact_force`` (float64): ``F_c``, the sum over the cell's beads
    ///   of the magnitude of the contact force from other cells [force]
    /// - ``can_divide`` (bool): whether the cell may still divide
    /// - ``stress`` (float64, ``(n, 3)``): ``[σ_xx, σ_xy, σ_yy]``, the cell's
    ///   stress from the contact forces on its beads, tension positive
    ///   [force/length] (docs/formats.md, ``cells.csv``)
    /// - ``stress_pressure`` (float64): ``−tr σ / 2`` [force/length]
    /// - ``stress_shear`` (float64): the largest shear stress [force/length]
    /// - ``pressure_factor``, ``stiffness_factor`` (float64): the cell's
    ///   factors of its type's ``P`` and ``K`` (1 unless a rule set them)
    /// - one float64 array per registered measure, under its name
    ///   (docs/extending.md)
    ///
    /// The user columns are in :attr:`cell_data`.
    fn cells<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let frame = self.measure(py);
        let c = &frame.cells;
        let d = PyDict::new(py);
        let ints = |f: &dyn Fn(&measure::CellMeasure) -> i64| c.iter().map(f).collect::<Vec<_>>();
        let floats = |f: &dyn Fn(&measure::CellMeasure) -> f64| c.iter().map(f).collect::<Vec<_>>();
        d.set_item("id", array(py, ints(&|m| m.id as i64)))?;
        d.set_item("type_id", array(py, ints(&|m| i64::from(m.type_id))))?;
        let names: Vec<&str> = c
            .iter()
            .map(|m| self.model().types[m.type_id as usize].name.as_str())
            .collect();
        d.set_item("type", str_array(py, names)?)?;
        d.set_item("generation", array(py, ints(&|m| i64::from(m.generation))))?;
        d.set_item(
            "parent",
            array(py, ints(&|m| m.parent.map_or(-1, |p| p as i64))),
        )?;
        d.set_item("lineage", array(py, ints(&|m| m.lineage as i64)))?;
        d.set_item("age", array(py, floats(&|m| m.age)))?;
        d.set_item("area", array(py, floats(&|m| m.area)))?;
        d.set_item("perimeter", array(py, floats(&|m| m.perimeter)))?;
        d.set_item(
            "centroid",
            xy_array(py, c.iter().map(|m| m.centroid.to_array())),
        )?;
        d.set_item("circularity", array(py, floats(&|m| m.circularity)))?;
        d.set_item("neighbours", array(py, ints(&|m| i64::from(m.neighbours))))?;
        d.set_item("contacts", array(py, ints(&|m| i64::from(m.contacts))))?;
        d.set_item("contact_force", array(py, floats(&|m| m.contact_force)))?;
        d.set_item(
            "can_divide",
            array(py, c.iter().map(|m| m.can_divide).collect()),
        )?;
        crate::trajectory::stress_items(
            py,
            &d,
            c.iter().map(|m| m.stress).collect(),
            floats(&|m| m.stress_pressure()),
            floats(&|m| m.stress_shear()),
        )?;
        let cells = &self.sim.tissue.cells;
        d.set_item(
            "pressure_factor",
            array(py, cells.iter().map(|c| c.pressure_factor).collect()),
        )?;
        d.set_item(
            "stiffness_factor",
            array(py, cells.iter().map(|c| c.stiffness_factor).collect()),
        )?;
        // The registered measures (`cedem::measure::measures`), by name.
        for (name, v) in measure::measures::columns(&self.sim.tissue, self.model(), &frame) {
            d.set_item(name, array(py, v))?;
        }
        Ok(d)
    }

    /// The state in the words of ``summary.json``, a dict: ``seed``,
    /// ``steps``, ``time`` [time], ``beads``, ``cells`` (``total`` and per
    /// type), ``mean_area`` per type [length²] (``None`` for an absent
    /// type), ``coverage`` and ``porosity`` (fractions of the box),
    /// ``confluent``, ``crossings`` (crossing membrane segments),
    /// ``divisions``, ``failed_divisions``, ``deaths``, ``max_bond``
    /// [length], ``neighbour_rebuilds`` and ``checksum`` (hex, of the bits of
    /// positions, velocities and cells).
    fn summary<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let frame = self.measure(py);
        let s = cedem::run::runner::state_summary(&self.sim, &frame);
        json_to_py(py, &serde_json::Value::Object(s))
    }

    /// The resolved scenario as TOML text: every default filled in, the
    /// overrides applied (what ``cedem run`` writes as ``scenario.toml``;
    /// ``cedem run`` accepts it).
    fn scenario(&self) -> PyResult<String> {
        cedem::output::tables::scenario_toml(&self.sim.scenario).map_err(crate::runtime_err)
    }

    /// The resolved scenario as a dict of its tables, e.g.
    /// ``parameters()["contact"]["friction"]``.
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::trajectory::scenario_dict(py, &self.sim.scenario)
    }

    /// Checksum of the state (bits of positions, velocities and cell
    /// records), 16 hex digits: equal checksums mean identical states.
    fn checksum(&self) -> String {
        format!("{:016x}", self.sim.tissue.checksum())
    }

    /// Sets per-cell state of the cells ``ids`` (an id or a sequence of
    /// ids); each field is one value for all of them or one per id:
    ///
    /// - ``type``: a type name or index (:attr:`types`)
    /// - ``pressure_factor``, ``stiffness_factor``: finite factors ≥ 0 of
    ///   the type's growth pressure ``P`` and bond stiffness ``K``
    /// - ``can_divide``: whether the cell may divide at the division checks
    ///
    /// Raises:
    ///     ValueError: an unknown id (or one listed twice), an unknown type,
    ///         a negative or non-finite factor, or a wrong number of values;
    ///         nothing is changed.
    #[pyo3(signature = (ids, r#type=None, pressure_factor=None, stiffness_factor=None, can_divide=None))]
    fn set_cells(
        &mut self,
        py: Python<'_>,
        ids: &Bound<'_, PyAny>,
        r#type: Option<&Bound<'_, PyAny>>,
        pressure_factor: Option<&Bound<'_, PyAny>>,
        stiffness_factor: Option<&Bound<'_, PyAny>>,
        can_divide: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let ids = Self::ids_of(ids)?;
        let n = ids.len();
        let names: Vec<String> = self.types();
        let type_id = match r#type {
            None => None,
            Some(t) => {
                let one = |v: &Bound<'_, PyAny>| -> PyResult<u16> {
                    if let Ok(name) = v.extract::<String>() {
                        return names
                            .iter()
                            .position(|x| *x == name)
                            .map(|k| k as u16)
                            .ok_or_else(|| {
                                PyValueError::new_err(format!(
                                    "type: no cell type {name:?} (types: {})",
                                    names.join(", ")
                                ))
                            });
                    }
                    let k: i64 = v
                        .extract()
                        .map_err(|_| PyValueError::new_err("type: a type name or index"))?;
                    u16::try_from(k)
                        .ok()
                        .filter(|&k| (k as usize) < names.len())
                        .ok_or_else(|| PyValueError::new_err(format!("type: no cell type {k}")))
                };
                if t.extract::<String>().is_ok() || t.extract::<i64>().is_ok() {
                    Some(vec![one(t)?; n])
                } else {
                    let list: Vec<Bound<'_, PyAny>> = t.try_iter()?.collect::<PyResult<_>>()?;
                    if list.len() != n {
                        return Err(PyValueError::new_err(format!(
                            "type: {} values for {n} cells",
                            list.len()
                        )));
                    }
                    Some(list.iter().map(one).collect::<PyResult<Vec<_>>>()?)
                }
            }
        };
        let edit = CellEdit {
            type_id,
            pressure_factor: Self::per_cell("pressure_factor", pressure_factor, n)?,
            stiffness_factor: Self::per_cell("stiffness_factor", stiffness_factor, n)?,
            can_divide: Self::per_cell("can_divide", can_divide, n)?,
        };
        self.sim.set_cells(&ids, &edit).map_err(crate::value_err)?;
        self.changed(py);
        Ok(())
    }

    /// Removes the cells ``ids`` (an id or a sequence of ids), counted with
    /// the deaths (``summary()["deaths"]``). Returns how many.
    ///
    /// Raises:
    ///     ValueError: an unknown id or one listed twice; nothing is removed.
    fn remove_cells(&mut self, py: Python<'_>, ids: &Bound<'_, PyAny>) -> PyResult<u64> {
        let ids = Self::ids_of(ids)?;
        let n = self.sim.remove_cells(&ids).map_err(crate::value_err)?;
        self.changed(py);
        Ok(n)
    }

    /// Divides the cells ``ids`` now, whatever their area, in order of id:
    /// through each centroid along the line at ``angle`` [degrees from the
    /// x axis], or with ``angle=None`` along the scenario's orientation rule
    /// (``division.orientation``). The daughters copy the mother's type,
    /// factors and :attr:`cell_data`. Returns the number of divisions (a
    /// ring that cannot be cut stays whole).
    ///
    /// Raises:
    ///     ValueError: an unknown id (or one listed twice), or an angle that
    ///         is not finite; nothing is divided.
    #[pyo3(signature = (ids, angle=None))]
    fn divide_cells(
        &mut self,
        py: Python<'_>,
        ids: &Bound<'_, PyAny>,
        angle: Option<f64>,
    ) -> PyResult<u64> {
        let ids = Self::ids_of(ids)?;
        let ev = self
            .sim
            .divide_cells(&ids, angle)
            .map_err(crate::value_err)?;
        self.changed(py);
        Ok(ev.divisions)
    }

    /// The cells' ids, an ``(n,)`` int64 array in the order of :meth:`cells`
    /// (without measuring anything: for rules that need only ids and areas).
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        array(
            py,
            self.sim.tissue.cells.iter().map(|c| c.id as i64).collect(),
        )
    }

    /// The cells' areas [length²], an ``(n,)`` float64 array in the order of
    /// :meth:`cells` (the bits of ``cells()["area"]``, without the other
    /// measures).
    fn areas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t = &self.sim.tissue;
        array(py, (0..t.n_cells()).map(|c| t.area(c)).collect())
    }

    /// The per-cell user columns, float64 arrays by name (:class:`CellData`):
    /// a rule's memory, which daughters copy and checkpoints carry.
    #[getter]
    fn cell_data(slf: &Bound<'_, Self>) -> CellData {
        CellData {
            sim: slf.clone().unbind(),
        }
    }

    /// A random generator (``numpy.random.Generator``) keyed by the run's
    /// seed, ``name`` and the present step: the same draws at the same
    /// point of the same run, on resume too.
    fn rng<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let key = vec![
            self.sim.scenario.run.seed,
            name_key(name),
            self.sim.tissue.step,
        ];
        py.import("numpy.random")?
            .call_method1("default_rng", (key,))
    }

    /// Adds a rule: ``fn(sim)`` is called every ``every`` of simulated time
    /// [time] by :meth:`step` and :meth:`run`, at the end of a step; by
    /// default every ``division.interval``, after the division check. Rules
    /// due at the same step are called in the order they were added. A rule
    /// reads the state (:meth:`cells`, :meth:`positions`,
    /// :meth:`contact_forces`, ...) and may change it (:meth:`set_cells`,
    /// :meth:`remove_cells`, :meth:`divide_cells`, :attr:`cell_data`); the
    /// list and forces of changed cells are rebuilt once the rules of the
    /// step have returned. An exception in a rule stops the stepping there
    /// and reaches the caller.
    ///
    /// Raises:
    ///     ValueError: ``every`` not a finite time > 0, or ``fn`` not callable.
    #[pyo3(signature = (func, every=None))]
    fn add_rule(&mut self, py: Python<'_>, func: Py<PyAny>, every: Option<f64>) -> PyResult<()> {
        if !func.bind(py).is_callable() {
            return Err(PyValueError::new_err(
                "a rule is a function of the simulation",
            ));
        }
        let name = func
            .bind(py)
            .getattr("__qualname__")
            .and_then(|n| n.extract::<String>())
            .unwrap_or_else(|_| "rule".into());
        let every = steps_of(&self.sim, every)?;
        self.rules.push(Rule { func, every, name });
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "<cedem.Simulation t={} step={} cells={} beads={}>",
            self.sim.tissue.time,
            self.sim.tissue.step,
            self.sim.n_cells(),
            self.sim.tissue.n_beads()
        )
    }
}
