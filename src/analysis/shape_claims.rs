//! Fig. 2's claims (7a–7d): the shapes that the division-line rules give
//! to filaments and clusters, each measured with a criterion fixed here
//! (the claims of the stiff/soft experiments are in [`super::claims`]).

use super::dist;
use super::parts::{Claim, Op, Parts, Threshold, build as claim, num};
use super::shapes::{ClusterShape, FilamentShape, PERPENDICULAR_DEGREES};

/// Fewest cells a filament must have to judge its shape.
pub const MIN_FILAMENT: usize = 6;
/// Smallest straightness `R/L` of a straight filament (claim 7a).
pub const STRAIGHT: f64 = 0.9;
/// Largest |mean turning| of a straight filament, and smallest mean turning
/// of a turning one [degrees per cell] (claims 7a, 7d).
pub const TURNING_DEGREES: f64 = 2.0;
/// How much faster the second half of a curling filament turns than the
/// first, at least (claim 7b).
pub const CURLING: f64 = 1.5;
/// The range of the ratio of the two halves' turning of a filament that
/// turns at a constant rate (claim 7d).
pub const CONSTANT_TURNING: [f64; 2] = [2.0 / 3.0, 1.5];
/// Smallest share of perpendicular mother–daughter divisions (claim 7c).
pub const PERPENDICULAR_SHARE: f64 = 0.75;

fn filament_parts(p: &mut Parts, s: Option<&FilamentShape>) -> Option<FilamentShape> {
    match s {
        Some(s) => {
            p.cmp(
                "cells",
                format!(
                    "{} cells, R/L = {}, turning {}°/cell (first half {}°, second half {}°, slope {}°/cell²)",
                    s.cells,
                    num(s.straightness),
                    num(s.mean_turning),
                    num(s.turning_first_half),
                    num(s.turning_second_half),
                    num(s.turning_slope)
                ),
                &[
                    ("cells", s.cells as f64),
                    ("straightness", s.straightness),
                    ("mean_turning", s.mean_turning),
                    ("turning_first_half", s.turning_first_half),
                    ("turning_second_half", s.turning_second_half),
                    ("turning_slope", s.turning_slope),
                ],
                s.cells as f64,
                Op::AtLeast,
                Threshold::Value(MIN_FILAMENT as f64),
            );
            Some(s.clone())
        }
        None => {
            p.missing("cells", "fewer than 3 cells".into());
            None
        }
    }
}

/// Claim 7a: parallel division lines give a straight filament.
pub fn claim7a(s: Option<&FilamentShape>, runs: String) -> Claim {
    let criterion = format!(
        "chain of centroids by generation: ≥ {MIN_FILAMENT} cells, straightness R/L ≥ {STRAIGHT} and |mean turning| ≤ {TURNING_DEGREES}°/cell"
    );
    let mut p = Parts::default();
    if let Some(s) = filament_parts(&mut p, s) {
        p.cmp(
            "straight",
            format!("R/L ≥ {STRAIGHT}"),
            &[("straightness", s.straightness)],
            s.straightness,
            Op::AtLeast,
            Threshold::Value(STRAIGHT),
        );
        p.cmp(
            "not_turning",
            format!("|turning| ≤ {TURNING_DEGREES}°"),
            &[("mean_turning", s.mean_turning)],
            s.mean_turning.abs(),
            Op::AtMost,
            Threshold::Value(TURNING_DEGREES),
        );
    }
    claim(
        "7a",
        "Fig. 2a: parallel division lines give a straight filament",
        &criterion,
        p,
        runs,
    )
}

/// Claim 7b: a line turning at an increasing rate gives a filament curling
/// ever tighter.
pub fn claim7b(s: Option<&FilamentShape>, runs: String) -> Claim {
    let criterion = format!(
        "≥ {MIN_FILAMENT} cells; mean turning of the first half of the chain > 0 (left) and that of the second half ≥ {CURLING} × the first"
    );
    let mut p = Parts::default();
    if let Some(s) = filament_parts(&mut p, s) {
        p.cmp(
            "turns_left",
            "first half > 0".into(),
            &[("turning_first_half", s.turning_first_half)],
            s.turning_first_half,
            Op::Above,
            Threshold::Value(0.0),
        );
        p.cmp(
            "curls",
            format!("second ≥ {CURLING} × first"),
            &[
                ("turning_first_half", s.turning_first_half),
                ("turning_second_half", s.turning_second_half),
            ],
            s.turning_second_half,
            Op::AtLeast,
            Threshold::Value(CURLING * s.turning_first_half),
        );
    }
    claim(
        "7b",
        "Fig. 2b: a division line turning at an increasing rate gives a filament curling ever tighter",
        &criterion,
        p,
        runs,
    )
}

/// Fewest mother–daughter division pairs needed to judge claim 7c.
pub const MIN_DIVISION_PAIRS: usize = 4;

/// Claim 7c: perpendicular alternation gives clusters.
pub fn claim7c(s: &ClusterShape, runs: String) -> Claim {
    let criterion = format!(
        "≥ {MIN_DIVISION_PAIRS} divisions whose mother's division was seen; ≥ {}% of them with the angle between the two division normals (daughter-centroid separations just after division) ≥ {PERPENDICULAR_DEGREES}° (random lines: 22%); every lineage one connected cluster",
        100.0 * PERPENDICULAR_SHARE
    );
    let mut p = Parts::default();
    let n = s.division_angles.len();
    let frac = if n > 0 {
        s.perpendicular as f64 / n as f64
    } else {
        f64::NAN
    };
    p.cmp(
        "pairs",
        format!("{n} mother–daughter division pairs"),
        &[("pairs", n as f64)],
        n as f64,
        Op::AtLeast,
        Threshold::Value(MIN_DIVISION_PAIRS as f64),
    );
    let mean_angle = dist::mean(&s.division_angles);
    p.cmp(
        "perpendicular",
        format!(
            "{}% perpendicular (mean angle {}°)",
            num(100.0 * frac),
            num(mean_angle)
        ),
        &[("fraction", frac), ("mean_angle", mean_angle)],
        frac,
        Op::AtLeast,
        Threshold::Value(PERPENDICULAR_SHARE),
    );
    p.cmp(
        "connected",
        format!(
            "{} of {} lineages connected, compactness {}, {} components",
            s.lineages_connected,
            s.lineages,
            num(s.compactness),
            s.components
        ),
        &[
            ("lineages", s.lineages as f64),
            ("connected", s.lineages_connected as f64),
            ("compactness", s.compactness),
            ("components", s.components as f64),
        ],
        s.lineages_connected as f64,
        Op::Equal,
        // No lineage at all cannot be "every lineage connected".
        Threshold::Value(if s.lineages > 0 {
            s.lineages as f64
        } else {
            f64::INFINITY
        }),
    );
    claim(
        "7c",
        "Fig. 2c: perpendicular alternation of division lines gives small clusters",
        &criterion,
        p,
        runs,
    )
}

/// Claim 7d: a line turning at a constant rate gives a filament turning at a
/// constant rate.
pub fn claim7d(s: Option<&FilamentShape>, runs: String) -> Claim {
    let criterion = format!(
        "≥ {MIN_FILAMENT} cells; mean turning ≥ {TURNING_DEGREES}°/cell (left); both halves' mean turning > 0 and their ratio in [{}, {}]",
        num(CONSTANT_TURNING[0]),
        num(CONSTANT_TURNING[1])
    );
    let mut p = Parts::default();
    if let Some(s) = filament_parts(&mut p, s) {
        p.cmp(
            "turning",
            format!("turning ≥ {TURNING_DEGREES}°"),
            &[("mean_turning", s.mean_turning)],
            s.mean_turning,
            Op::AtLeast,
            Threshold::Value(TURNING_DEGREES),
        );
        let halves = [
            ("turning_first_half", s.turning_first_half),
            ("turning_second_half", s.turning_second_half),
        ];
        let least = s.turning_first_half.min(s.turning_second_half);
        p.cmp(
            "halves_left",
            "both halves > 0".into(),
            &halves,
            least,
            Op::Above,
            Threshold::Value(0.0),
        );
        let r = s.turning_second_half / s.turning_first_half;
        p.cmp(
            "halves_ratio",
            format!("halves ratio {}", num(r)),
            &halves,
            r,
            Op::Within,
            Threshold::Range(CONSTANT_TURNING),
        );
    }
    claim(
        "7d",
        "Fig. 2d: a division line turning at a constant rate gives a filament turning at a constant rate",
        &criterion,
        p,
        runs,
    )
}
