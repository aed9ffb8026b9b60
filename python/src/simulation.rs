//! `cedem.Simulation`: one run in memory, stepped from Python.

use crate::convert::{array, json_to_py, set_args, str_array, xy_array};
use crate::{BlowUp, load, pool};
use cedem::forces::Contacts;
use cedem::measure::{self, Frame};
use cedem::model::Model;
use cedem::simulation::Simulation as Engine;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    pool: rayon::ThreadPool,
    /// A stop at confluence is still to come: `run.stop_at_confluence` is on
    /// and no output frame has been confluent yet (as `cedem run`, a tissue
    /// confluent at the start never stops).
    confluence_pending: bool,
}

impl PySimulation {
    /// Steps until step `target`, without the interpreter, looking for
    /// signals every [`SIGNAL_CHECK`]; `confluence`: stop at the first
    /// confluent output frame if one is pending. Returns whether it stopped
    /// at confluence.
    fn advance(&mut self, py: Python<'_>, target: u64, confluence: bool) -> PyResult<bool> {
        loop {
            let (sim, pool, pending) = (&mut self.sim, &self.pool, &mut self.confluence_pending);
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
                            || (confluence
                                && *pending
                                && next.is_multiple_of(sim.steps_per_output));
                        let contacts = if observed {
                            Contacts::Record
                        } else {
                            Contacts::Skip
                        };
                        if let Err(b) = sim.step_with(contacts) {
                            // The rolled-back state, with its contacts.
                            sim.refresh_contacts();
                            return Err(b);
                        }
                        let step = sim.tissue.step;
                        if confluence && *pending && step.is_multiple_of(sim.steps_per_output) {
                            let m = &sim.scenario.measure;
                            let c =
                                measure::coverage(&sim.tissue, &sim.model, m.coverage_resolution);
                            if c >= m.confluence_threshold {
                                *pending = false;
                                return Ok(Stretch::Confluent);
                            }
                        }
                        if pause {
                            return Ok(Stretch::Paused);
                        }
                    }
                    Ok::<_, cedem::simulation::BlowUp>(Stretch::Done)
                })
            });
            match stretch {
                Err(b) => return Err(BlowUp::new_err(b.to_string())),
                Ok(Stretch::Confluent) => return Ok(true),
                Ok(Stretch::Done) => return Ok(false),
                Ok(Stretch::Paused) => py.check_signals()?,
            }
        }
    }

    /// Measures the present state (MODEL.md §8), without the interpreter.
    fn measure(&self, py: Python<'_>) -> Frame {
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
            pool,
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
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let target = self.sim.tissue.step.saturating_add(n);
        self.advance(py, target, false).map(|_| ())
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
    fn run(&mut self, py: Python<'_>, duration: Option<f64>) -> PyResult<&'static str> {
        let target = match duration {
            None => self.sim.total_steps,
            Some(d) if d.is_finite() && d >= 0.0 => {
                self.sim.tissue.step + (d / self.sim.model.dt).round() as u64
            }
            Some(d) => {
                return Err(PyValueError::new_err(format!(
                    "duration must be a finite time ≥ 0, not {d}"
                )));
            }
        };
        let confluent = self.advance(py, target, true)?;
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
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        xy_array(py, self.sim.tissue.force.iter().map(|p| p.to_array()))
    }

    /// Contact force on each bead from other cells (repulsion, adhesion,
    /// friction) [force], an ``(N, 2)`` float64 array.
    fn contact_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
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
    fn cells<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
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
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let frame = self.measure(py);
        let s = cedem::runner::state_summary(&self.sim, &frame);
        json_to_py(py, &serde_json::Value::Object(s))
    }

    /// The resolved scenario as TOML text: every default filled in, the
    /// overrides applied (what ``cedem run`` writes as ``scenario.toml``;
    /// ``cedem run`` accepts it).
    fn scenario(&self) -> PyResult<String> {
        cedem::output::tables::scenario_toml(&self.sim.scenario).map_err(PyRuntimeError::new_err)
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
