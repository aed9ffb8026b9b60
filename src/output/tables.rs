//! Text outputs: `scenario.toml`, `summary.json`, `timeseries.csv`,
//! `cells.csv`, and the atomic write they all go through.

use crate::config::Scenario;
use crate::measure::Frame;
use crate::model::Model;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// directory, fsync, then rename, so a reader never sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let fail = |what: &str, e: std::io::Error| format!("cannot {what} {}: {e}", path.display());
    let mut f = std::fs::File::create(&tmp).map_err(|e| fail("create", e))?;
    f.write_all(bytes).map_err(|e| fail("write", e))?;
    f.sync_all().map_err(|e| fail("sync", e))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| fail("rename onto", e))
}

/// The resolved scenario as TOML, every default filled in, with a header
/// recording the version and the seed.
pub fn scenario_toml(s: &Scenario) -> Result<String, String> {
    let body =
        toml::to_string(s).map_err(|e| format!("cannot write the resolved scenario: {e}"))?;
    Ok(format!(
        "# Resolved scenario written by cedem {} (seed {}): every default filled in, overrides applied.\n\
         # `cedem run` accepts this file as it is.\n\n{body}",
        crate::LONG_VERSION,
        s.run.seed
    ))
}

/// Column names of `timeseries.csv` for the given types.
pub fn timeseries_header(model: &Model) -> String {
    let mut h = String::from("time,step,cells");
    for t in &model.types {
        write!(h, ",{}", t.name).unwrap();
    }
    for t in &model.types {
        write!(h, ",mean_area_{}", t.name).unwrap();
    }
    h.push_str(",coverage,porosity,crossings,max_bond,divisions\n");
    h
}

/// One row of `timeseries.csv`.
pub fn timeseries_row(frame: &Frame, divisions: u64) -> String {
    let mut r = format!("{},{},{}", frame.time, frame.step, frame.cells.len());
    for n in &frame.count_by_type {
        write!(r, ",{n}").unwrap();
    }
    for a in &frame.mean_area_by_type {
        if a.is_nan() {
            r.push(',');
        } else {
            write!(r, ",{a}").unwrap();
        }
    }
    writeln!(
        r,
        ",{},{},{},{},{}",
        frame.coverage,
        1.0 - frame.coverage,
        frame.crossings.len(),
        frame.max_bond,
        divisions
    )
    .unwrap();
    r
}

/// `cells.csv`: one row per cell of the frame.
pub fn cells_csv(frame: &Frame, model: &Model) -> String {
    let mut s = String::from(
        "id,type,generation,parent,lineage,age,area,perimeter,circularity,x,y,neighbours,contact_force,can_divide\n",
    );
    for c in &frame.cells {
        writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.id,
            model.types[c.type_id as usize].name,
            c.generation,
            c.parent.map_or(String::new(), |p| p.to_string()),
            c.lineage,
            c.age,
            c.area,
            c.perimeter,
            c.circularity,
            c.centroid.x,
            c.centroid.y,
            c.neighbours,
            c.contact_force,
            c.can_divide
        )
        .unwrap();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolved_scenario_round_trips() {
        let mut s = Scenario::default();
        s.contact.friction = 20.0;
        s.initial.position = Some([1.0, 2.0]);
        let text = scenario_toml(&s).unwrap();
        let back = crate::config::load_str("scenario.toml", &text, &[]).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn atomic_write_replaces() {
        let dir = std::env::temp_dir().join(format!("cedem-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert!(!dir.join("a.json.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
