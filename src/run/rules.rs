//! Rules: code a run calls at fixed points between its steps (rules written
//! in Python), the step of a run's schedule that leads to such a point and
//! what is done there (the division check, the rules, the list and forces of
//! the changed cells), and the record of a run's rules (`rules.json`) that a
//! resume is checked against. The runner and Python's `Simulation.run` step
//! through [`step_to_point`] and [`act_at_point`].

use crate::physics::forces::Contacts;
use crate::run::simulation::{BlowUp, Simulation};
use std::path::Path;

/// Code that a run calls at fixed points between its steps: rules written
/// in Python (`cedem.run(..., rules=[...])`). A rule point falls at the end
/// of a step, after that step's frame and division check and before its
/// checkpoint; the step before it records the contact forces, so a rule
/// reads the state as a frame would.
pub trait Rules: Send {
    /// What the run directory records of the rules ([`RULES_FILE`]): a
    /// resume is refused unless its rules record the same.
    fn record(&self) -> serde_json::Value;
    /// Whether some rule is due at the end of step `step`.
    fn due(&self, step: u64) -> bool;
    /// Calls the rules due at the end of step `sim.tissue.step`, which may
    /// change the cells ([`crate::run::edit`]). The cells that the division
    /// check or an edit changed have no list and forces yet: a rule that
    /// reads forces calls [`Simulation::refresh_changes`] first (a rule that
    /// reads none then costs no rebuild). An error stops the run with a
    /// checkpoint of the state as the rules left it.
    fn call(&mut self, sim: &mut Simulation) -> Result<(), String>;
}

/// The file of a run directory that records its rules ([`Rules::record`]).
pub const RULES_FILE: &str = "rules.json";

/// What a step of a run's schedule leaves to do at its end ([`step_to_point`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Point {
    /// A division check is due.
    pub check: bool,
    /// Some rule is due.
    pub rules: bool,
}

/// One step of a run's schedule: records the contact forces when
/// `observed` or when a rule is due at its end (a rule reads them), and
/// says what is due at its end. The caller reads the state as the interval
/// ends (a frame), then calls [`act_at_point`].
pub fn step_to_point(
    sim: &mut Simulation,
    observed: bool,
    rules: Option<&dyn Rules>,
) -> Result<Point, BlowUp> {
    let next = sim.tissue.step + 1;
    let rules_due = rules.is_some_and(|r| r.due(next));
    let contacts = if observed || rules_due {
        Contacts::Record
    } else {
        Contacts::Skip
    };
    let check = sim.advance(contacts)?;
    Ok(Point {
        check,
        rules: rules_due,
    })
}

/// What [`act_at_point`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Acted {
    /// The division check's events.
    pub events: crate::physics::lifecycle::Events,
    /// Whether the cells changed (the check or the rules).
    pub changed: bool,
    /// A rule's error: the run stops.
    pub rule_error: Option<String>,
}

/// The end of a step: its division check, then its rules, then the list
/// and forces of the changed cells ([`Simulation::apply_changes`]).
pub fn act_at_point(sim: &mut Simulation, point: Point, rules: Option<&mut dyn Rules>) -> Acted {
    let mut acted = Acted::default();
    if point.check {
        acted.events = sim.divide_and_remove();
    }
    if point.rules
        && let Some(r) = rules
    {
        acted.rule_error = r.call(sim).err();
    }
    acted.changed = sim.apply_changes();
    acted
}

/// Refuses a resume whose rules are not those `dir` recorded.
pub(crate) fn check_rules(dir: &Path, rules: Option<&dyn Rules>) -> Result<(), String> {
    let path = dir.join(RULES_FILE);
    let recorded = match std::fs::read_to_string(&path) {
        Ok(text) => Some(
            serde_json::from_str::<serde_json::Value>(&text)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?,
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let names = |v: &serde_json::Value| {
        let list = v.as_array().map(|a| {
            a.iter()
                .map(|r| format!("{} (every {})", r["name"], r["every"]))
                .collect::<Vec<_>>()
        });
        list.unwrap_or_default().join(", ")
    };
    let given = rules.map(|r| r.record());
    let key = |v: &serde_json::Value| {
        let list = v.as_array().map(|a| {
            a.iter()
                .map(|r| (r["name"].clone(), r["every"].clone()))
                .collect::<Vec<_>>()
        });
        list.unwrap_or_default()
    };
    match (recorded, given) {
        (None, None) => Ok(()),
        (Some(r), None) => Err(format!(
            "{} was run with rules written in Python: {}. `cedem resume` cannot run them; \
             continue it from Python with the same rules: \
             `cedem.resume(\"{}\", rules=[...])` ({} lists them)",
            dir.display(),
            names(&r),
            dir.display(),
            path.display()
        )),
        (None, Some(g)) => Err(format!(
            "{} was run without rules, and this resume gives {}: a resumed run keeps its \
             biology; resume it without rules, or start a new run with them",
            dir.display(),
            names(&g)
        )),
        (Some(r), Some(g)) if key(&r) != key(&g) => Err(format!(
            "{} was run with the rules {}, and this resume gives {}: a resumed run keeps its \
             biology; give the same rules in the same order",
            dir.display(),
            names(&r),
            names(&g)
        )),
        _ => Ok(()),
    }
}
