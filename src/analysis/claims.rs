//! The paper's claims, each measured on frames of runs with a
//! criterion fixed here, beside the claim, before any run is looked at.
//! Nothing here knows the outcome: every verdict comes from the numbers.
//!
//! Each criterion is a conjunction of parts; a part that cannot be
//! evaluated (no cells of a kind, too few bins) makes the claim "cannot
//! tell" unless another part already fails.

use super::contacts::ContactGraph;
use super::dist::{self, Bins, Histogram};
use super::maps;
use super::shapes::{ClusterShape, FilamentShape, PERPENDICULAR_DEGREES};
use crate::measure::Frame;
use crate::model::Model;
use serde::Serialize;

/// A measured frame of a run, named for the report.
#[derive(Debug, Clone, Copy)]
pub struct Measured<'a> {
    /// Run name (its directory under `runs/`).
    pub run: &'a str,
    /// Seed of the run.
    pub seed: u64,
    /// Model of the run.
    pub model: &'a Model,
    /// The measured frame.
    pub frame: &'a Frame,
}

impl<'a> Measured<'a> {
    /// A frame of the run read back as `data`, named `run`.
    pub fn of(run: &'a str, data: &'a super::read::RunData, frame: &'a Frame) -> Self {
        Measured {
            run,
            seed: data.scenario.run.seed,
            model: &data.model,
            frame,
        }
    }

    fn tag(&self) -> String {
        format!(
            "{} (seed {}, t = {})",
            self.run,
            self.seed,
            num(self.frame.time)
        )
    }

    fn type_id(&self, name: &str) -> Option<u16> {
        self.model.type_index(name).map(|t| t as u16)
    }

    /// Per-cell values of the cells of type `t` (all cells for `None`).
    fn values(&self, t: Option<u16>, f: impl Fn(&crate::measure::CellMeasure) -> f64) -> Vec<f64> {
        self.frame
            .cells
            .iter()
            .filter(|c| t.is_none_or(|t| c.type_id == t))
            .map(f)
            .collect()
    }

    /// Largest division area over the types (the area scale).
    fn a_div(&self) -> f64 {
        self.model
            .types
            .iter()
            .map(|t| t.division_area)
            .fold(0.0, f64::max)
    }
}

/// One claim, measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Number (and letter) of the claim.
    pub id: String,
    /// The paper's statement.
    pub statement: String,
    /// The criterion used, in words.
    pub criterion: String,
    /// What was measured, each part marked ✓ / ✗ / ?.
    pub measured: String,
    /// The run(s), seed(s) and frame time(s).
    pub runs: String,
    /// Whether it holds (`None`: cannot tell).
    pub holds: Option<bool>,
}

/// Parts of a criterion: text and verdict (`None`: cannot tell), and
/// informative notes that take no part in the verdict.
#[derive(Default)]
struct Parts(Vec<(String, Option<Option<bool>>)>);

impl Parts {
    fn add(&mut self, text: String, ok: Option<bool>) {
        self.0.push((text, Some(ok)));
    }
    /// A note, reported but not judged.
    fn info(&mut self, text: String) {
        self.0.push((text, None));
    }
    /// A comparison `a op b` that is undefined when either is NaN.
    fn cmp(&mut self, text: String, a: f64, b: f64, ok: fn(f64, f64) -> bool) {
        let v = if a.is_nan() || b.is_nan() {
            None
        } else {
            Some(ok(a, b))
        };
        self.add(text, v);
    }
    fn verdict(&self) -> Option<bool> {
        let judged = self.0.iter().filter_map(|(_, v)| *v);
        if judged.clone().any(|v| v == Some(false)) {
            Some(false)
        } else if judged.clone().any(|v| v.is_none()) {
            None
        } else {
            Some(true)
        }
    }
    fn text(&self) -> String {
        self.0
            .iter()
            .map(|(t, v)| {
                let m = match v {
                    Some(Some(true)) => " ✓",
                    Some(Some(false)) => " ✗",
                    Some(None) => " ?",
                    None => "",
                };
                format!("{t}{m}")
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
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

fn claim(id: &str, statement: &str, criterion: &str, parts: &Parts, runs: String) -> Claim {
    Claim {
        id: id.into(),
        statement: statement.into(),
        criterion: criterion.into(),
        measured: parts.text(),
        runs,
        holds: parts.verdict(),
    }
}

fn missing(id: &str, statement: &str, criterion: &str, what: &str, runs: String) -> Claim {
    Claim {
        id: id.into(),
        statement: statement.into(),
        criterion: criterion.into(),
        measured: format!("cannot measure: {what}"),
        runs,
        holds: None,
    }
}

/// Mean stiff area below this fraction of `A_div` is "well below `A_div`".
pub const WELL_BELOW_ADIV: f64 = 0.5;
/// Mean stiff circularity below this is "low circularity".
pub const LOW_CIRCULARITY: f64 = 0.7;
/// At least this fraction of stiff cells in stiff–stiff clusters of three or
/// more cells is "connected".
pub const CONNECTED_FRACTION: f64 = 0.5;

/// Claim 1: at confluence soft cells outnumber and out-cover stiff cells;
/// stiff cells are compressed into thin, connected, vein-like structures.
pub fn claim1(m: Measured) -> Claim {
    let statement = "50/50 mixture at confluence: soft cells outnumber and out-cover stiff cells; stiff cells are compressed into thin, connected, vein-like structures";
    let criterion = format!(
        "N_soft > N_stiff; Σ A_soft > Σ A_stiff; mean stiff area < {WELL_BELOW_ADIV}·A_div; mean stiff circularity 4πA/L² < {LOW_CIRCULARITY}; ≥ {}% of stiff cells in stiff–stiff contact clusters of ≥ 3 cells",
        CONNECTED_FRACTION * 100.0
    );
    let (Some(st), Some(so)) = (m.type_id("stiff"), m.type_id("soft")) else {
        return missing(
            "1",
            statement,
            &criterion,
            "no `stiff` and `soft` types",
            m.tag(),
        );
    };
    let a_st = m.values(Some(st), |c| c.area);
    let a_so = m.values(Some(so), |c| c.area);
    let circ = m.values(Some(st), |c| c.circularity);
    let a_div = m.model.types[st as usize].division_area;
    let g = ContactGraph::of(m.frame);
    let cells = &m.frame.cells;
    let comps = g.components(|k| cells[k].type_id == st);
    let in_big: usize = comps.iter().filter(|c| c.len() >= 3).map(|c| c.len()).sum();
    let frac = if a_st.is_empty() {
        f64::NAN
    } else {
        in_big as f64 / a_st.len() as f64
    };
    let mut p = Parts::default();
    p.add(
        format!("N_soft {} vs N_stiff {}", a_so.len(), a_st.len()),
        Some(a_so.len() > a_st.len()),
    );
    let (s_so, s_st) = (a_so.iter().sum::<f64>(), a_st.iter().sum::<f64>());
    p.add(
        format!("ΣA_soft {} vs ΣA_stiff {}", num(s_so), num(s_st)),
        Some(s_so > s_st),
    );
    let ma = dist::mean(&a_st);
    p.cmp(
        format!("mean stiff A {} = {}·A_div", num(ma), num(ma / a_div)),
        ma / a_div,
        WELL_BELOW_ADIV,
        |a, b| a < b,
    );
    let mc = dist::mean(&circ);
    p.cmp(
        format!("mean stiff circularity {}", num(mc)),
        mc,
        LOW_CIRCULARITY,
        |a, b| a < b,
    );
    p.cmp(
        format!(
            "{}% of stiff cells in stiff clusters ≥ 3 (largest {})",
            num(100.0 * frac),
            comps.iter().map(|c| c.len()).max().unwrap_or(0)
        ),
        frac,
        CONNECTED_FRACTION,
        |a, b| a >= b,
    );
    claim("1", statement, &criterion, &p, m.tag())
}

/// Claim 2: contact-force peaks sit on stiff cells.
pub fn claim2(m: Measured) -> Claim {
    let statement = "Contact-force peaks sit on stiff cells";
    let criterion = "mean contact force F_c of stiff cells > that of soft cells; also reported: the type of the 10% of cells with the highest F_c";
    let (Some(st), Some(so)) = (m.type_id("stiff"), m.type_id("soft")) else {
        return missing(
            "2",
            statement,
            criterion,
            "no `stiff` and `soft` types",
            m.tag(),
        );
    };
    let f_st = dist::mean(&m.values(Some(st), |c| c.contact_force));
    let f_so = dist::mean(&m.values(Some(so), |c| c.contact_force));
    let all = m.values(None, |c| c.contact_force);
    let q90 = dist::quantile(&all, 0.9);
    let top: Vec<_> = m
        .frame
        .cells
        .iter()
        .filter(|c| c.contact_force > q90)
        .collect();
    let top_st = top.iter().filter(|c| c.type_id == st).count();
    let mut p = Parts::default();
    p.cmp(
        format!("mean F_c stiff {} vs soft {}", num(f_st), num(f_so)),
        f_st,
        f_so,
        |a, b| a > b,
    );
    p.info(format!(
        "(note: of the {} cells with the top-10% F_c, {top_st} are stiff)",
        top.len()
    ));
    let on_map = force_map_at_centroids(m);
    p.info(format!(
        "(note: Fig. 3c's smoothed force map at the stiff centroids {} vs the soft {})",
        num(on_map[st as usize]),
        num(on_map[so as usize])
    ));
    // The cells' stress and the maps at bead resolution (notes only).
    let bin = maps::default_bin(m.a_div());
    let stress =
        super::fields::StressReading::of(m.frame, m.model, (st, so), bin, maps::FORCE_MAP_SIGMA);
    stress.notes(num).into_iter().for_each(|n| p.info(n));
    let loads = super::interfaces::by_type_pair(m.frame);
    if !loads.is_empty() {
        p.info(format!(
            "(note: interface loads, on←from: {})",
            describe_loads(&loads, m.model)
        ));
    }
    claim("2", statement, criterion, &p, m.tag())
}

/// Fig. 3c's contact-force map of the frame (bins of
/// [`maps::default_bin`], smoothed over [`maps::FORCE_MAP_SIGMA`] bins, as
/// `cedem figures` draws it) read at the centroids of the cells of each type: per
/// type, the mean over its cells of the value of the bin that holds the
/// cell's centroid (`NaN` for a type with no cell). The paper reads claim 2
/// off this map ("the peaks in the contact force distribution correlate
/// highly with the locations of the stiff cells"), which also counts the
/// forces on the cells around a stiff one.
pub fn force_map_at_centroids(m: Measured) -> Vec<f64> {
    let domain = &m.model.domain;
    let map = maps::force_map(
        m.frame,
        domain,
        maps::default_bin(m.a_div()),
        maps::FORCE_MAP_SIGMA,
    );
    (0..m.model.types.len())
        .map(|t| {
            let v: Vec<f64> = m
                .frame
                .cells
                .iter()
                .filter(|c| c.type_id as usize == t)
                .filter_map(|c| map.at(c.centroid, domain.periodic()))
                .collect();
            dist::mean(&v)
        })
        .collect()
}

/// Interface loads in words, for a report: for each pair of types, the load
/// per unit length and the interface length per cell, joined by "; ".
fn describe_loads(table: &[super::interfaces::TypePairLoad], model: &Model) -> String {
    let name = |t: u16| model.types[t as usize].name.as_str();
    table
        .iter()
        .map(|r| {
            format!(
                "{on}←{} {} per unit length over {} per {on} cell",
                name(r.from),
                num(r.per_length()),
                num(r.length_per_cell()),
                on = name(r.on),
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Claim 3: after 10 division cycles, μ = 20 gives fewer cells and a more
/// porous tissue than μ = 0.
pub fn claim3(mu0: Measured, mu20: Measured) -> Claim {
    let statement =
        "After 10 division cycles, μ = 20 gives fewer cells and a more porous tissue than μ = 0";
    let criterion =
        "N(μ=20) < N(μ=0) and porosity 1 − coverage (μ=20) > porosity (μ=0), both at t = 10·T_div";
    let (n0, n20) = (mu0.frame.cells.len(), mu20.frame.cells.len());
    let (p0, p20) = (1.0 - mu0.frame.coverage, 1.0 - mu20.frame.coverage);
    let mut p = Parts::default();
    p.add(format!("N {n20} (μ=20) vs {n0} (μ=0)"), Some(n20 < n0));
    p.add(
        format!("porosity {} (μ=20) vs {} (μ=0)", num(p20), num(p0)),
        Some(p20 > p0),
    );
    claim(
        "3",
        statement,
        criterion,
        &p,
        format!("{}; {}", mu0.tag(), mu20.tag()),
    )
}

/// Area bin width as a fraction of `A_div` (claim 4, Fig. 5a).
pub const AREA_BIN: f64 = 0.05;
/// Areas below this fraction of `A_div` count as collapsed (claim 4).
pub const COLLAPSED: f64 = 0.4;

/// A second peak below `COLLAPSED·A_div`: a bin that is a local maximum with
/// at least two cells, and a lower bin between it and the main mode.
fn second_peak(h: &Histogram, a_div: f64) -> Option<f64> {
    let mode = h.mode()?;
    let c = &h.counts;
    for k in 0..mode {
        if h.bins.centre(k) >= COLLAPSED * a_div || c[k] < 2 {
            continue;
        }
        let left = if k == 0 { 0 } else { c[k - 1] };
        let local = c[k] >= left && c[k] >= c[k + 1];
        let dip = (k + 1..mode).any(|j| c[j] < c[k]);
        if local && dip {
            return Some(h.bins.centre(k));
        }
    }
    None
}

/// The area histogram of a frame in bins of `AREA_BIN·A_div` from 0.
pub fn area_histogram(m: Measured) -> Histogram {
    let a = m.values(None, |c| c.area);
    Histogram::new(&a, Bins::covering(&a, 0.0, AREA_BIN * m.a_div()))
}

/// Claim 4: the area distribution peaks just below `A_div`; at μ = 0 a
/// second peak at small areas that μ = 20 lacks or shows weaker.
pub fn claim4(mu0: Measured, mu20: Measured) -> Claim {
    let statement = "The area distribution peaks just below A_div; at μ = 0 a second peak at small areas (collapsed cells, A ≈ 0.2) that μ = 20 lacks or shows weaker";
    let criterion = format!(
        "areas of all cells in bins of {AREA_BIN}·A_div: the fullest bin's centre in [0.7, 1.0]·A_div at both μ; at μ=0 a local maximum (≥ 2 cells) below {COLLAPSED}·A_div with a lower bin between it and the main peak; at μ=20 no such peak, or a smaller fraction of cells below {COLLAPSED}·A_div than at μ=0"
    );
    let a_div = mu0.a_div();
    let h0 = area_histogram(mu0);
    let h20 = area_histogram(mu20);
    let mut p = Parts::default();
    for (name, h) in [("μ=0", &h0), ("μ=20", &h20)] {
        match h.mode() {
            Some(k) => {
                let c = h.bins.centre(k) / a_div;
                p.add(
                    format!("{name} main peak at {}·A_div", num(c)),
                    Some((0.7..=1.0).contains(&c)),
                );
            }
            None => p.add(format!("{name}: no cells"), None),
        }
    }
    let frac = |m: Measured| {
        let a = m.values(None, |c| c.area);
        if a.is_empty() {
            f64::NAN
        } else {
            a.iter().filter(|&&x| x < COLLAPSED * a_div).count() as f64 / a.len() as f64
        }
    };
    let (f0, f20) = (frac(mu0), frac(mu20));
    let s0 = second_peak(&h0, a_div);
    let s20 = second_peak(&h20, a_div);
    p.add(
        match s0 {
            Some(x) => format!("μ=0 second peak at A = {}", num(x)),
            None => "μ=0 no second peak".into(),
        },
        Some(s0.is_some()),
    );
    let weaker = s20.is_none() || f20 < f0;
    p.add(
        format!(
            "μ=20 {}; collapsed fraction {}% (μ=20) vs {}% (μ=0)",
            match s20 {
                Some(x) => format!("second peak at A = {}", num(x)),
                None => "no second peak".into(),
            },
            num(100.0 * f20),
            num(100.0 * f0)
        ),
        Some(weaker),
    );
    claim(
        "4",
        statement,
        &criterion,
        &p,
        format!("{}; {}", mu0.tag(), mu20.tag()),
    )
}

/// Growth of the soft cells of an inclusion run up to a common time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SoftGrowth {
    /// Soft cells in the first frame.
    pub initial: usize,
    /// Soft cells at `time`.
    pub at: usize,
    /// The common time compared.
    pub time: f64,
}

/// Mean of `value` over the cells of type `t` that touch (or not) a cell of
/// type `other`.
fn boundary_means(
    m: Measured,
    g: &ContactGraph,
    t: u16,
    other: u16,
    value: impl Fn(&crate::measure::CellMeasure) -> f64,
) -> (f64, f64, usize, usize) {
    let cells = &m.frame.cells;
    let (mut on, mut off) = (Vec::new(), Vec::new());
    for (k, c) in cells.iter().enumerate() {
        if c.type_id != t {
            continue;
        }
        if g.touches(k, |d| cells[d].type_id == other) {
            on.push(value(c));
        } else {
            off.push(value(c));
        }
    }
    (dist::mean(&on), dist::mean(&off), on.len(), off.len())
}

/// Claim 5: a soft inclusion in a stiff matrix multiplies faster at μ = 0;
/// at the boundary matrix cells are smaller and tumour cells larger than
/// away from it; contact forces are highest on the boundary.
pub fn claim5(mu0: Measured, g0: SoftGrowth, mu20: Measured, g20: SoftGrowth) -> Claim {
    let statement = "Soft inclusion in a stiff matrix: the soft cells multiply faster at μ = 0 than at μ = 20; at the tumour boundary, matrix cells are smaller and tumour cells larger than away from it; contact forces are highest on the boundary";
    let criterion = "soft-cell growth factor N_soft(t)/N_soft(0) at μ=0 > at μ=20 at the same t; at each μ: mean area of stiff cells touching a soft cell < that of the other stiff cells, mean area of soft cells touching a stiff cell > that of the other soft cells, mean F_c of cells touching the other type > that of the other cells";
    let tags = format!("{}; {}", mu0.tag(), mu20.tag());
    let (Some(st), Some(so)) = (mu0.type_id("stiff"), mu0.type_id("soft")) else {
        return missing(
            "5",
            statement,
            criterion,
            "no `stiff` and `soft` types",
            tags,
        );
    };
    let mut p = Parts::default();
    let r = |g: SoftGrowth| {
        if g.initial == 0 {
            f64::NAN
        } else {
            g.at as f64 / g.initial as f64
        }
    };
    p.cmp(
        format!(
            "soft growth ×{} (μ=0) vs ×{} (μ=20) at t = {}",
            num(r(g0)),
            num(r(g20)),
            num(g0.time.min(g20.time))
        ),
        r(g0),
        r(g20),
        |a, b| a > b,
    );
    for (name, m) in [("μ=0", mu0), ("μ=20", mu20)] {
        let g = ContactGraph::of(m.frame);
        let (on, off, n_on, n_off) = boundary_means(m, &g, st, so, |c| c.area);
        p.cmp(
            format!(
                "{name} stiff A at boundary {} (n={n_on}) vs away {} (n={n_off})",
                num(on),
                num(off)
            ),
            on,
            off,
            |a, b| a < b,
        );
        let (on, off, n_on, n_off) = boundary_means(m, &g, so, st, |c| c.area);
        p.cmp(
            format!(
                "{name} soft A at boundary {} (n={n_on}) vs inside {} (n={n_off})",
                num(on),
                num(off)
            ),
            on,
            off,
            |a, b| a > b,
        );
        let cells = &m.frame.cells;
        let (mut on, mut off) = (Vec::new(), Vec::new());
        for (k, c) in cells.iter().enumerate() {
            let other = if c.type_id == st { so } else { st };
            if g.touches(k, |d| cells[d].type_id == other) {
                on.push(c.contact_force);
            } else {
                off.push(c.contact_force);
            }
        }
        let (a, b) = (dist::mean(&on), dist::mean(&off));
        p.cmp(
            format!("{name} F_c at boundary {} vs elsewhere {}", num(a), num(b)),
            a,
            b,
            |a, b| a > b,
        );
    }
    claim("5", statement, criterion, &p, tags)
}

/// Bins of the force histograms (claim 6, Figs. 5b, 7).
pub const FORCE_BINS: usize = 25;
/// Smallest R² of the tail fit that counts as an exponential tail.
pub const MIN_R2: f64 = 0.9;
/// Fewest fitted bins that count as a tail.
pub const MIN_TAIL_BINS: usize = 5;

/// The force histogram of a frame: `FORCE_BINS` bins from 0 to `max`.
pub fn force_histogram(m: Measured, max: f64) -> Histogram {
    let f = m.values(None, |c| c.contact_force);
    let bins = Bins {
        lo: 0.0,
        width: if max > 0.0 {
            max * (1.0 + 1e-9) / FORCE_BINS as f64
        } else {
            1.0
        },
        n: FORCE_BINS,
    };
    Histogram::new(&f, bins)
}

/// Claim 6: force distributions have an exponential tail at both μ; at
/// μ = 20 fewer cells carry high forces, but the highest forces are larger.
pub fn claim6(id: &str, what: &str, mu0: Measured, mu20: Measured) -> Claim {
    let statement = format!(
        "Force distributions have an exponential tail, at both μ; at μ = 20 fewer cells carry high forces, but the highest forces are larger ({what})"
    );
    let criterion = format!(
        "all cells' F_c in {FORCE_BINS} bins from 0 to the largest F_c of both runs; exponential fit of the log-counts from the mode on: R² ≥ {MIN_R2} over ≥ {MIN_TAIL_BINS} bins at both μ; fraction of cells with F_c above the 90th percentile of μ=0 smaller at μ=20; max F_c (μ=20) > max F_c (μ=0)"
    );
    let f0 = mu0.values(None, |c| c.contact_force);
    let f20 = mu20.values(None, |c| c.contact_force);
    let max = dist::max(&f0).max(dist::max(&f20));
    let mut p = Parts::default();
    for (name, m) in [("μ=0", mu0), ("μ=20", mu20)] {
        match dist::exp_tail_fit(&force_histogram(m, max)) {
            Some(fit) => p.add(
                format!(
                    "{name} fit λ = {} (1/λ = {}), R² = {} over {} bins",
                    num(fit.decay),
                    num(1.0 / fit.decay),
                    num(fit.r2),
                    fit.bins
                ),
                Some(fit.r2 >= MIN_R2 && fit.bins >= MIN_TAIL_BINS && fit.decay > 0.0),
            ),
            None => p.add(format!("{name}: too few bins to fit"), Some(false)),
        }
    }
    let q = dist::quantile(&f0, 0.9);
    let frac = |f: &[f64]| {
        if f.is_empty() {
            f64::NAN
        } else {
            f.iter().filter(|&&x| x > q).count() as f64 / f.len() as f64
        }
    };
    let (h0, h20) = (frac(&f0), frac(&f20));
    p.cmp(
        format!(
            "cells with F_c > {}: {}% (μ=20, {} cells) vs {}% (μ=0)",
            num(q),
            num(100.0 * h20),
            f20.iter().filter(|&&x| x > q).count(),
            num(100.0 * h0)
        ),
        h20,
        h0,
        |a, b| a < b,
    );
    let (m0, m20) = (dist::max(&f0), dist::max(&f20));
    p.cmp(
        format!("max F_c {} (μ=20) vs {} (μ=0)", num(m20), num(m0)),
        m20,
        m0,
        |a, b| a > b,
    );
    claim(
        id,
        &statement,
        &criterion,
        &p,
        format!("{}; {}", mu0.tag(), mu20.tag()),
    )
}

/// Fewest cells a filament must have to judge its shape.
pub const MIN_FILAMENT: usize = 6;

fn filament_parts(p: &mut Parts, s: Option<&FilamentShape>) -> Option<FilamentShape> {
    match s {
        Some(s) => {
            p.add(
                format!(
                    "{} cells, R/L = {}, turning {}°/cell (first half {}°, second half {}°, slope {}°/cell²)",
                    s.cells,
                    num(s.straightness),
                    num(s.mean_turning),
                    num(s.turning_first_half),
                    num(s.turning_second_half),
                    num(s.turning_slope)
                ),
                Some(s.cells >= MIN_FILAMENT),
            );
            Some(s.clone())
        }
        None => {
            p.add("fewer than 3 cells".into(), Some(false));
            None
        }
    }
}

/// Claim 7a: parallel division lines give a straight filament.
pub fn claim7a(s: Option<&FilamentShape>, runs: String) -> Claim {
    let criterion = format!(
        "chain of centroids by generation: ≥ {MIN_FILAMENT} cells, straightness R/L ≥ 0.9 and |mean turning| ≤ 2°/cell"
    );
    let mut p = Parts::default();
    if let Some(s) = filament_parts(&mut p, s) {
        p.add("R/L ≥ 0.9".into(), Some(s.straightness >= 0.9));
        p.add("|turning| ≤ 2°".into(), Some(s.mean_turning.abs() <= 2.0));
    }
    claim(
        "7a",
        "Fig. 2a: parallel division lines give a straight filament",
        &criterion,
        &p,
        runs,
    )
}

/// Claim 7b: a line turning at an increasing rate gives a filament curling
/// ever tighter.
pub fn claim7b(s: Option<&FilamentShape>, runs: String) -> Claim {
    let criterion = format!(
        "≥ {MIN_FILAMENT} cells; mean turning of the first half of the chain > 0 (left) and that of the second half ≥ 1.5 × the first"
    );
    let mut p = Parts::default();
    if let Some(s) = filament_parts(&mut p, s) {
        p.add("first half > 0".into(), Some(s.turning_first_half > 0.0));
        p.add(
            "second ≥ 1.5 × first".into(),
            Some(s.turning_second_half >= 1.5 * s.turning_first_half),
        );
    }
    claim(
        "7b",
        "Fig. 2b: a division line turning at an increasing rate gives a filament curling ever tighter",
        &criterion,
        &p,
        runs,
    )
}

/// Fewest mother–daughter division pairs needed to judge claim 7c.
pub const MIN_DIVISION_PAIRS: usize = 4;

/// Claim 7c: perpendicular alternation gives clusters.
pub fn claim7c(s: &ClusterShape, runs: String) -> Claim {
    let criterion = format!(
        "≥ {MIN_DIVISION_PAIRS} divisions whose mother's division was seen; ≥ 75% of them with the angle between the two division normals (daughter-centroid separations just after division) ≥ {PERPENDICULAR_DEGREES}° (random lines: 22%); every lineage one connected cluster"
    );
    let mut p = Parts::default();
    let n = s.division_angles.len();
    let frac = if n > 0 {
        s.perpendicular as f64 / n as f64
    } else {
        f64::NAN
    };
    p.add(
        format!("{n} mother–daughter division pairs"),
        Some(n >= MIN_DIVISION_PAIRS),
    );
    p.cmp(
        format!(
            "{}% perpendicular (mean angle {}°)",
            num(100.0 * frac),
            num(dist::mean(&s.division_angles))
        ),
        frac,
        0.75,
        |a, b| a >= b,
    );
    p.add(
        format!(
            "{} of {} lineages connected, compactness {}, {} components",
            s.lineages_connected,
            s.lineages,
            num(s.compactness),
            s.components
        ),
        Some(s.lineages > 0 && s.lineages_connected == s.lineages),
    );
    claim(
        "7c",
        "Fig. 2c: perpendicular alternation of division lines gives small clusters",
        &criterion,
        &p,
        runs,
    )
}

/// Claim 7d: a line turning at a constant rate gives a filament turning at a
/// constant rate.
pub fn claim7d(s: Option<&FilamentShape>, runs: String) -> Claim {
    let criterion = format!(
        "≥ {MIN_FILAMENT} cells; mean turning ≥ 2°/cell (left); both halves' mean turning > 0 and their ratio in [2/3, 3/2]"
    );
    let mut p = Parts::default();
    if let Some(s) = filament_parts(&mut p, s) {
        p.add("turning ≥ 2°".into(), Some(s.mean_turning >= 2.0));
        let r = s.turning_second_half / s.turning_first_half;
        p.add(
            format!("halves ratio {}", num(r)),
            Some(
                s.turning_first_half > 0.0
                    && s.turning_second_half > 0.0
                    && (2.0 / 3.0..=1.5).contains(&r),
            ),
        );
    }
    claim(
        "7d",
        "Fig. 2d: a division line turning at a constant rate gives a filament turning at a constant rate",
        &criterion,
        &p,
        runs,
    )
}

/// The claims as a Markdown table.
pub fn table(claims: &[Claim]) -> String {
    let esc = |s: &str| s.replace('|', "\\|");
    let mut s = String::from(
        "| # | the paper's statement | criterion | measured | run (seed, frame time) | holds |\n|---|---|---|---|---|---|\n",
    );
    for c in claims {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            c.id,
            esc(&c.statement),
            esc(&c.criterion),
            esc(&c.measured),
            esc(&c.runs),
            match c.holds {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "cannot tell",
            }
        ));
    }
    s
}
