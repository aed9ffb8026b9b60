//! The parts of a claim's criterion: each a name, the numbers measured,
//! the value compared, the comparison, the threshold and the verdict, so
//! that `claims.json` and `cedem compare --json` give numbers, not prose
//! (src/analysis/claims.rs builds them).

use serde::Serialize;
use std::collections::BTreeMap;

/// One claim, measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Number (and letter) of the claim.
    pub id: String,
    /// The paper's statement.
    pub statement: String,
    /// The criterion used, in words.
    pub criterion: String,
    /// What was measured, each part marked ✓ / ✗ / ?: the parts in words.
    pub measured: String,
    /// The criterion's parts with their numbers and verdicts, then the
    /// notes, which take no part in the verdict.
    pub parts: Vec<Part>,
    /// The run(s), seed(s) and frame time(s).
    pub runs: String,
    /// Whether it holds (`None`: cannot tell).
    pub holds: Option<bool>,
    /// For the claims this model does not reproduce over seeds (2, 4, 6):
    /// why, as the growth study measured it (docs/growth-study.md); `None`
    /// for the claims it reproduces.
    pub not_reproduced: Option<String>,
}

/// A number with three significant digits (or `n/a` for NaN).
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "n/a".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{x:.2e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

/// How a part's value is compared with its threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Op {
    /// `value < threshold`.
    #[serde(rename = "<")]
    Below,
    /// `value > threshold`.
    #[serde(rename = ">")]
    Above,
    /// `value ≥ threshold`.
    #[serde(rename = ">=")]
    AtLeast,
    /// `value ≤ threshold`.
    #[serde(rename = "<=")]
    AtMost,
    /// `value == threshold`.
    #[serde(rename = "==")]
    Equal,
    /// `threshold[0] ≤ value ≤ threshold[1]`.
    #[serde(rename = "in")]
    Within,
    /// The value was found (a second peak, a fit): the part holds when it
    /// is a number, and fails when it is not.
    #[serde(rename = "found")]
    Found,
}

impl Op {
    /// The verdict of `value op threshold` (`None`: a NaN on either side;
    /// [`Op::Found`] fails on a NaN value instead).
    pub fn judge(self, value: f64, threshold: &Threshold) -> Option<bool> {
        if self == Op::Found {
            return Some(!value.is_nan());
        }
        let (lo, hi) = match *threshold {
            Threshold::Value(t) => (t, t),
            Threshold::Range([lo, hi]) => (lo, hi),
            Threshold::None => return None,
        };
        if value.is_nan() || lo.is_nan() || hi.is_nan() {
            return None;
        }
        Some(match self {
            Op::Below => value < lo,
            Op::Above => value > lo,
            Op::AtLeast => value >= lo,
            Op::AtMost => value <= lo,
            Op::Equal => value == lo,
            Op::Within => (lo..=hi).contains(&value),
            Op::Found => unreachable!("judged above"),
        })
    }
}

/// What a part's value is compared with: a constant of the criterion or
/// another measured number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Threshold {
    /// One number.
    Value(f64),
    /// A closed range `[lo, hi]`.
    Range([f64; 2]),
    /// No threshold (a part found or not, a note).
    None,
}

/// One part of a claim's criterion (or a note beside it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Part {
    /// The part's key, unique within its claim (`stiff_area`, `count`, …).
    pub name: String,
    /// The part in words, with its numbers, as the report prints it.
    pub text: String,
    /// The numbers measured for it, by name (`NaN`, written `null`: not
    /// measurable, such as the mean of no cells).
    pub measured: BTreeMap<String, f64>,
    /// The number compared (one of `measured`, or a ratio of them).
    pub value: f64,
    /// The comparison (`None` for a note).
    pub comparison: Option<Op>,
    /// What `value` is compared with.
    pub threshold: Threshold,
    /// The verdict (`None`: cannot tell, or a note).
    pub holds: Option<bool>,
    /// A note: reported, never judged.
    pub note: bool,
}

impl Part {
    /// The verdict mark the words carry: ` ✓`, ` ✗`, ` ?`, or none for a note.
    fn mark(&self) -> &'static str {
        match (self.note, self.holds) {
            (true, _) => "",
            (false, Some(true)) => " ✓",
            (false, Some(false)) => " ✗",
            (false, None) => " ?",
        }
    }
}

/// The parts of a criterion as they are measured, then its notes.
#[derive(Default)]
pub(super) struct Parts(pub(super) Vec<Part>);

fn values(measured: &[(&str, f64)]) -> BTreeMap<String, f64> {
    measured.iter().map(|&(k, v)| (k.to_string(), v)).collect()
}

impl Parts {
    /// A judged part: `value op threshold`, a NaN on either side leaving
    /// it undecided ([`Op::judge`]).
    pub(super) fn cmp(
        &mut self,
        name: &str,
        text: String,
        measured: &[(&str, f64)],
        value: f64,
        op: Op,
        threshold: Threshold,
    ) {
        let holds = op.judge(value, &threshold);
        self.0.push(Part {
            name: name.into(),
            text,
            measured: values(measured),
            value,
            comparison: Some(op),
            threshold,
            holds,
            note: false,
        });
    }
    /// A part that cannot be judged (no cells of a kind): "cannot tell".
    pub(super) fn undecided(&mut self, name: &str, text: String) {
        self.cmp(name, text, &[], f64::NAN, Op::Above, Threshold::None);
    }
    /// A part that fails because what it needs is missing (a fit with too
    /// few bins, a filament of fewer than three cells).
    pub(super) fn missing(&mut self, name: &str, text: String) {
        self.cmp(name, text, &[], f64::NAN, Op::Found, Threshold::None);
    }
    /// A note with its numbers, reported but not judged.
    pub(super) fn note(&mut self, name: &str, text: String, measured: &[(&str, f64)]) {
        self.0.push(Part {
            name: name.into(),
            text,
            measured: values(measured),
            value: f64::NAN,
            comparison: None,
            threshold: Threshold::None,
            holds: None,
            note: true,
        });
    }
    pub(super) fn verdict(&self) -> Option<bool> {
        let judged = self.0.iter().filter(|p| !p.note).map(|p| p.holds);
        if judged.clone().any(|v| v == Some(false)) {
            Some(false)
        } else if judged.clone().any(|v| v.is_none()) {
            None
        } else {
            Some(true)
        }
    }
    pub(super) fn text(&self) -> String {
        self.0
            .iter()
            .map(|p| format!("{}{}", p.text, p.mark()))
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// A claim of `parts`, its words and verdict from them (`not_reproduced`
/// left `None`, for the caller to set).
pub(super) fn build(
    id: &str,
    statement: &str,
    criterion: &str,
    parts: Parts,
    runs: String,
) -> Claim {
    Claim {
        id: id.into(),
        statement: statement.into(),
        criterion: criterion.into(),
        measured: parts.text(),
        holds: parts.verdict(),
        parts: parts.0,
        runs,
        not_reproduced: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparisons_judge_their_numbers() {
        let t = Threshold::Value(1.0);
        assert_eq!(Op::Below.judge(0.5, &t), Some(true));
        assert_eq!(Op::Below.judge(1.0, &t), Some(false));
        assert_eq!(Op::AtMost.judge(1.0, &t), Some(true));
        assert_eq!(Op::Above.judge(1.0, &t), Some(false));
        assert_eq!(Op::AtLeast.judge(1.0, &t), Some(true));
        assert_eq!(Op::Equal.judge(1.0, &t), Some(true));
        let r = Threshold::Range([0.7, 1.0]);
        assert_eq!(Op::Within.judge(0.7, &r), Some(true));
        assert_eq!(Op::Within.judge(1.05, &r), Some(false));
        // A NaN on either side cannot be told; a thing not found fails.
        assert_eq!(Op::Below.judge(f64::NAN, &t), None);
        assert_eq!(Op::Below.judge(0.5, &Threshold::Value(f64::NAN)), None);
        assert_eq!(Op::Found.judge(f64::NAN, &Threshold::None), Some(false));
        assert_eq!(Op::Found.judge(0.2, &Threshold::None), Some(true));
    }

    #[test]
    fn notes_take_no_part_in_the_verdict() {
        let mut p = Parts::default();
        p.cmp(
            "a",
            "a 1 vs 2".into(),
            &[("x", 1.0)],
            1.0,
            Op::Below,
            Threshold::Value(2.0),
        );
        p.note("n", "(note: 3)".into(), &[("y", 3.0)]);
        assert_eq!(p.verdict(), Some(true));
        assert_eq!(p.text(), "a 1 vs 2 ✓; (note: 3)");
        p.undecided("b", "b unknown".into());
        assert_eq!(p.verdict(), None);
        p.missing("c", "c missing".into());
        assert_eq!(p.verdict(), Some(false));
        assert_eq!(p.text(), "a 1 vs 2 ✓; (note: 3); b unknown ?; c missing ✗");
        // As JSON: numbers, the comparison and the threshold; NaN as null.
        let j = serde_json::to_value(&p.0).unwrap();
        assert_eq!(j[0]["measured"]["x"], 1.0);
        assert_eq!(j[0]["comparison"], "<");
        assert_eq!(j[0]["threshold"], 2.0);
        assert_eq!(j[0]["holds"], true);
        assert_eq!(j[1]["note"], true);
        assert!(j[1]["comparison"].is_null() && j[1]["holds"].is_null());
        assert!(j[2]["value"].is_null() && j[2]["holds"].is_null());
        let r = serde_json::to_value(Threshold::Range([0.7, 1.0])).unwrap();
        assert_eq!(r, serde_json::json!([0.7, 1.0]));
    }
}
