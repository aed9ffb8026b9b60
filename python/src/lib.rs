//! `cedem._cedem`: the compiled part of the Python package `cedem`. A thin
//! layer over the `cedem` crate: loading a scenario with overrides, stepping
//! a [`cedem::simulation::Simulation`], copying its state into numpy arrays,
//! running into a directory and reading a finished run back. The physics,
//! the schedule and the measures are the crate's; nothing here computes any.

mod convert;
mod simulation;
mod trajectory;

use cedem::config::{self, ConfigError, Scenario};
use cedem::tissue::Tissue;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::Path;

pyo3::create_exception!(
    cedem,
    BlowUp,
    pyo3::exceptions::PyRuntimeError,
    "A numerical blow-up: a bead moved more than r_R/2 in one step or became NaN. \
     The message names the parameter to change (usually run.dt); the simulation keeps \
     the last good state."
);

/// The message of scenario errors, as the command line prints them: one
/// `origin[:line]: key `k`: message` line per error, each with its hint.
fn config_message(errors: &[ConfigError]) -> String {
    errors
        .iter()
        .map(|e| match &e.help {
            Some(h) => format!("{e}\n  help: {h}"),
            None => e.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Loads a scenario with `--set` arguments and builds its initial state, as
/// `cedem run` does: a bad key or value, or an initial state that does not
/// fit, is a `ValueError` with the message of the command line.
fn load(path: &Path, set: &[String]) -> PyResult<(Scenario, Tissue)> {
    let scenario =
        config::load_file(path, set).map_err(|e| PyValueError::new_err(config_message(&e)))?;
    let model = cedem::model::Model::from_scenario(&scenario);
    match cedem::initial::build(&scenario, &model) {
        Ok(tissue) => Ok((scenario, tissue)),
        Err(e) => {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            let origin = path.display().to_string();
            let err = config::load::located(&origin, &text, set, &e.key, e.message);
            Err(PyValueError::new_err(config_message(&[err])))
        }
    }
}

/// A rayon pool of `threads` workers (0: one per core).
fn pool(threads: usize) -> PyResult<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start {threads} threads: {e}")))
}

/// The compiled module.
#[pymodule]
fn _cedem(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The lane loops checked against the bead-by-bead ones before anything
    // uses them (`CEDEM_SIMD` forces a level).
    cedem::selfcheck::resolve();
    m.add("__version__", cedem::VERSION)?;
    m.add("BlowUp", m.py().get_type::<BlowUp>())?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<trajectory::Trajectory>()?;
    m.add_function(wrap_pyfunction!(trajectory::run, m)?)?;
    Ok(())
}
