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
use super::parts::{self, Parts};
pub use super::parts::{Claim, Op, Part, Threshold, num};
pub use super::shape_claims::{claim7a, claim7b, claim7c, claim7d};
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

fn claim(id: &str, statement: &str, criterion: &str, p: Parts, runs: String) -> Claim {
    let mut c = parts::build(id, statement, criterion, p, runs);
    c.not_reproduced = not_reproduced(id).map(String::from);
    c
}

fn missing(id: &str, statement: &str, criterion: &str, what: &str, runs: String) -> Claim {
    let mut p = Parts::default();
    p.undecided("measurable", format!("cannot measure: {what}"));
    let mut c = claim(id, statement, criterion, p, runs);
    c.measured = format!("cannot measure: {what}");
    c
}

/// Why this model does not give claims 2, 4 and 6 (6a, 6b, and `cedem
/// compare`'s 6), as the growth study measured it over seeds
/// (docs/growth-study.md, "What fails, and why"); `None` for the others.
pub fn not_reproduced(id: &str) -> Option<&'static str> {
    match id {
        "2" => Some(
            "across an interface the load per unit length is about equal on both sides, and a stiff cell squeezed into a vein has less interface than a soft one, so less total force",
        ),
        "4" => Some(
            "the two peaks need two rest lengths: at the rest length that makes the veins the fullest bin sits at the daughter size; at the default rest length no ring collapses",
        ),
        "6" | "6a" | "6b" => Some(
            "its two parts trade off as the tissue jams: at μ = 20 either fewer cells carry high forces or the largest force is larger, not both",
        ),
        _ => None,
    }
}

/// Mean stiff area below this fraction of `A_div` is "well below `A_div`".
pub const WELL_BELOW_ADIV: f64 = 0.5;
/// Mean stiff circularity below this is "low circularity".
pub const LOW_CIRCULARITY: f64 = 0.7;
/// At least this fraction of stiff cells in stiff–stiff clusters of three or
/// more cells is "connected".
pub const CONNECTED_FRACTION: f64 = 0.5;
/// Fewest cells of a stiff–stiff contact cluster that counts as connected.
pub const CLUSTER_CELLS: usize = 3;

/// Veins as Fig. 9 and `studies/phase_table.py` count them: claim 1's two
/// shape parts, a mean stiff area below [`WELL_BELOW_ADIV`]`·A_div` and a
/// mean stiff circularity below [`LOW_CIRCULARITY`] (`area` in units of
/// `A_div`); the run must also be clean, which the caller checks.
pub fn veins(area: f64, circularity: f64) -> bool {
    area < WELL_BELOW_ADIV && circularity < LOW_CIRCULARITY
}

/// Claim 1: at confluence soft cells outnumber and out-cover stiff cells;
/// stiff cells are compressed into thin, connected, vein-like structures.
pub fn claim1(m: Measured) -> Claim {
    let statement = "50/50 mixture at confluence: soft cells outnumber and out-cover stiff cells; stiff cells are compressed into thin, connected, vein-like structures";
    let criterion = format!(
        "N_soft > N_stiff; Σ A_soft > Σ A_stiff; mean stiff area < {WELL_BELOW_ADIV}·A_div; mean stiff circularity 4πA/L² < {LOW_CIRCULARITY}; ≥ {}% of stiff cells in stiff–stiff contact clusters of ≥ {CLUSTER_CELLS} cells",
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
    let in_big: usize = comps
        .iter()
        .filter(|c| c.len() >= CLUSTER_CELLS)
        .map(|c| c.len())
        .sum();
    let frac = if a_st.is_empty() {
        f64::NAN
    } else {
        in_big as f64 / a_st.len() as f64
    };
    let mut p = Parts::default();
    let (n_so, n_st) = (a_so.len() as f64, a_st.len() as f64);
    p.cmp(
        "count",
        format!("N_soft {} vs N_stiff {}", a_so.len(), a_st.len()),
        &[("soft", n_so), ("stiff", n_st)],
        n_so,
        Op::Above,
        Threshold::Value(n_st),
    );
    let (s_so, s_st) = (a_so.iter().sum::<f64>(), a_st.iter().sum::<f64>());
    p.cmp(
        "cover",
        format!("ΣA_soft {} vs ΣA_stiff {}", num(s_so), num(s_st)),
        &[("soft", s_so), ("stiff", s_st)],
        s_so,
        Op::Above,
        Threshold::Value(s_st),
    );
    let ma = dist::mean(&a_st);
    p.cmp(
        "stiff_area",
        format!("mean stiff A {} = {}·A_div", num(ma), num(ma / a_div)),
        &[("mean_area", ma), ("a_div", a_div)],
        ma / a_div,
        Op::Below,
        Threshold::Value(WELL_BELOW_ADIV),
    );
    let mc = dist::mean(&circ);
    p.cmp(
        "stiff_circularity",
        format!("mean stiff circularity {}", num(mc)),
        &[("mean_circularity", mc)],
        mc,
        Op::Below,
        Threshold::Value(LOW_CIRCULARITY),
    );
    let largest = comps.iter().map(|c| c.len()).max().unwrap_or(0);
    p.cmp(
        "connected",
        format!(
            "{}% of stiff cells in stiff clusters ≥ {CLUSTER_CELLS} (largest {largest})",
            num(100.0 * frac),
        ),
        &[("fraction", frac), ("largest_cluster", largest as f64)],
        frac,
        Op::AtLeast,
        Threshold::Value(CONNECTED_FRACTION),
    );
    claim("1", statement, &criterion, p, m.tag())
}

/// The share of the cells with the highest contact force that claim 2's
/// note counts (the top tenth).
pub const TOP_FORCE_QUANTILE: f64 = 0.9;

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
    let q90 = dist::quantile(&all, TOP_FORCE_QUANTILE);
    let top: Vec<_> = m
        .frame
        .cells
        .iter()
        .filter(|c| c.contact_force > q90)
        .collect();
    let top_st = top.iter().filter(|c| c.type_id == st).count();
    let mut p = Parts::default();
    p.cmp(
        "force",
        format!("mean F_c stiff {} vs soft {}", num(f_st), num(f_so)),
        &[("stiff", f_st), ("soft", f_so)],
        f_st,
        Op::Above,
        Threshold::Value(f_so),
    );
    p.note(
        "top_force",
        format!(
            "(note: of the {} cells with the top-10% F_c, {top_st} are stiff)",
            top.len()
        ),
        &[("cells", top.len() as f64), ("stiff", top_st as f64)],
    );
    let on_map = force_map_at_centroids(m);
    let (map_st, map_so) = (on_map[st as usize], on_map[so as usize]);
    p.note(
        "force_map",
        format!(
            "(note: Fig. 3c's smoothed force map at the stiff centroids {} vs the soft {})",
            num(map_st),
            num(map_so)
        ),
        &[("stiff", map_st), ("soft", map_so)],
    );
    // The cells' stress and the maps at bead resolution (notes only).
    let bin = maps::default_bin(m.a_div());
    let stress =
        super::fields::StressReading::of(m.frame, m.model, (st, so), bin, maps::FORCE_MAP_SIGMA);
    for (name, text, values) in stress.notes(num) {
        p.note(name, text, &values);
    }
    let loads = super::interfaces::by_type_pair(m.frame);
    if !loads.is_empty() {
        let name = |t: u16| m.model.types[t as usize].name.as_str();
        let numbers: Vec<(String, f64)> = loads
            .iter()
            .flat_map(|r| {
                let pair = format!("{}_from_{}", name(r.on), name(r.from));
                [
                    (format!("{pair}_per_length"), r.per_length()),
                    (format!("{pair}_length_per_cell"), r.length_per_cell()),
                ]
            })
            .collect();
        let numbers: Vec<(&str, f64)> = numbers.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        p.note(
            "interface_loads",
            format!(
                "(note: interface loads, on←from: {})",
                describe_loads(&loads, m.model)
            ),
            &numbers,
        );
    }
    claim("2", statement, criterion, p, m.tag())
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
    // The times the runs were measured at (10·T_div in `cedem figures`;
    // any two runs' last frames in `cedem compare`).
    let (t0, t20) = (mu0.frame.time, mu20.frame.time);
    let at = if t0 == t20 {
        format!("both at t = {}", num(t0))
    } else {
        format!("at t = {} (μ=0) and t = {} (μ=20)", num(t0), num(t20))
    };
    let criterion =
        format!("N(μ=20) < N(μ=0) and porosity 1 − coverage (μ=20) > porosity (μ=0), {at}");
    let (n0, n20) = (mu0.frame.cells.len(), mu20.frame.cells.len());
    let (p0, p20) = (1.0 - mu0.frame.coverage, 1.0 - mu20.frame.coverage);
    let mut p = Parts::default();
    p.cmp(
        "count",
        format!("N {n20} (μ=20) vs {n0} (μ=0)"),
        &[("mu0", n0 as f64), ("mu20", n20 as f64)],
        n20 as f64,
        Op::Below,
        Threshold::Value(n0 as f64),
    );
    p.cmp(
        "porosity",
        format!("porosity {} (μ=20) vs {} (μ=0)", num(p20), num(p0)),
        &[("mu0", p0), ("mu20", p20)],
        p20,
        Op::Above,
        Threshold::Value(p0),
    );
    claim(
        "3",
        statement,
        &criterion,
        p,
        format!("{}; {}", mu0.tag(), mu20.tag()),
    )
}

/// Area bin width as a fraction of `A_div` (claim 4, Fig. 5a).
pub const AREA_BIN: f64 = 0.05;
/// Areas below this fraction of `A_div` count as collapsed (claim 4).
pub const COLLAPSED: f64 = 0.4;
/// "Just below `A_div`": the range of the fullest area bin's centre, in
/// units of `A_div` (claim 4).
pub const MAIN_PEAK: [f64; 2] = [0.7, 1.0];
/// Fewest cells in the bin of a second peak (claim 4).
pub const SECOND_PEAK_CELLS: usize = 2;

/// A second peak below `COLLAPSED·A_div`: a bin that is a local maximum with
/// at least [`SECOND_PEAK_CELLS`] cells, and a lower bin between it and the
/// main mode.
fn second_peak(h: &Histogram, a_div: f64) -> Option<f64> {
    let mode = h.mode()?;
    let c = &h.counts;
    for k in 0..mode {
        if h.bins.centre(k) >= COLLAPSED * a_div || (c[k] as usize) < SECOND_PEAK_CELLS {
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
        "areas of all cells in bins of {AREA_BIN}·A_div: the fullest bin's centre in [{}, {}]·A_div at both μ; at μ=0 a local maximum (≥ {SECOND_PEAK_CELLS} cells) below {COLLAPSED}·A_div with a lower bin between it and the main peak; at μ=20 no such peak, or a smaller fraction of cells below {COLLAPSED}·A_div than at μ=0",
        MAIN_PEAK[0], MAIN_PEAK[1]
    );
    let a_div = mu0.a_div();
    let h0 = area_histogram(mu0);
    let h20 = area_histogram(mu20);
    let mut p = Parts::default();
    for (name, key, h) in [
        ("μ=0", "main_peak_mu0", &h0),
        ("μ=20", "main_peak_mu20", &h20),
    ] {
        match h.mode() {
            Some(k) => {
                let c = h.bins.centre(k) / a_div;
                p.cmp(
                    key,
                    format!("{name} main peak at {}·A_div", num(c)),
                    &[("centre", c)],
                    c,
                    Op::Within,
                    Threshold::Range(MAIN_PEAK),
                );
            }
            None => p.undecided(key, format!("{name}: no cells")),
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
    let s0v = s0.map_or(f64::NAN, |x| x / a_div);
    p.cmp(
        "second_peak_mu0",
        match s0 {
            Some(x) => format!("μ=0 second peak at A = {}", num(x)),
            None => "μ=0 no second peak".into(),
        },
        &[("centre", s0v)],
        s0v,
        Op::Found,
        Threshold::None,
    );
    // At μ = 20: no second peak at all, or fewer collapsed cells than at
    // μ = 0.
    let s20v = s20.map_or(f64::NAN, |x| x / a_div);
    p.cmp(
        "weaker_mu20",
        format!(
            "μ=20 {}; collapsed fraction {}% (μ=20) vs {}% (μ=0)",
            match s20 {
                Some(x) => format!("second peak at A = {}", num(x)),
                None => "no second peak".into(),
            },
            num(100.0 * f20),
            num(100.0 * f0)
        ),
        &[
            ("second_peak_mu20", s20v),
            ("collapsed_fraction_mu0", f0),
            ("collapsed_fraction_mu20", f20),
        ],
        f20,
        Op::Below,
        Threshold::Value(f0),
    );
    if s20.is_none() {
        // No peak to be weaker than μ = 0's: the part holds whatever the
        // fractions.
        p.0.last_mut().expect("pushed above").holds = Some(true);
    }
    claim(
        "4",
        statement,
        &criterion,
        p,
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
    let t = g0.time.min(g20.time);
    p.cmp(
        "growth",
        format!(
            "soft growth ×{} (μ=0) vs ×{} (μ=20) at t = {}",
            num(r(g0)),
            num(r(g20)),
            num(t)
        ),
        &[("mu0", r(g0)), ("mu20", r(g20)), ("time", t)],
        r(g0),
        Op::Above,
        Threshold::Value(r(g20)),
    );
    for (name, mu, m) in [("μ=0", "mu0", mu0), ("μ=20", "mu20", mu20)] {
        let g = ContactGraph::of(m.frame);
        let (on, off, n_on, n_off) = boundary_means(m, &g, st, so, |c| c.area);
        p.cmp(
            &format!("stiff_area_{mu}"),
            format!(
                "{name} stiff A at boundary {} (n={n_on}) vs away {} (n={n_off})",
                num(on),
                num(off)
            ),
            &[
                ("boundary", on),
                ("away", off),
                ("boundary_cells", n_on as f64),
                ("away_cells", n_off as f64),
            ],
            on,
            Op::Below,
            Threshold::Value(off),
        );
        let (on, off, n_on, n_off) = boundary_means(m, &g, so, st, |c| c.area);
        p.cmp(
            &format!("soft_area_{mu}"),
            format!(
                "{name} soft A at boundary {} (n={n_on}) vs inside {} (n={n_off})",
                num(on),
                num(off)
            ),
            &[
                ("boundary", on),
                ("inside", off),
                ("boundary_cells", n_on as f64),
                ("inside_cells", n_off as f64),
            ],
            on,
            Op::Above,
            Threshold::Value(off),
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
            &format!("force_{mu}"),
            format!("{name} F_c at boundary {} vs elsewhere {}", num(a), num(b)),
            &[("boundary", a), ("elsewhere", b)],
            a,
            Op::Above,
            Threshold::Value(b),
        );
    }
    claim("5", statement, criterion, p, tags)
}

/// Bins of the force histograms (claim 6, Figs. 5b, 7).
pub const FORCE_BINS: usize = 25;
/// Smallest R² of the tail fit that counts as an exponential tail.
pub const MIN_R2: f64 = 0.9;
/// Fewest fitted bins that count as a tail.
pub const MIN_TAIL_BINS: usize = 5;
/// The quantile of μ = 0's forces above which a cell carries a "high"
/// force (claim 6).
pub const HIGH_FORCE_QUANTILE: f64 = 0.9;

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
        "all cells' F_c in {FORCE_BINS} bins from 0 to the largest F_c of both runs; exponential fit of the log-counts from the mode on: R² ≥ {MIN_R2} over ≥ {MIN_TAIL_BINS} bins at both μ, decaying; fraction of cells with F_c above the {}th percentile of μ=0 smaller at μ=20; max F_c (μ=20) > max F_c (μ=0)",
        100.0 * HIGH_FORCE_QUANTILE
    );
    let f0 = mu0.values(None, |c| c.contact_force);
    let f20 = mu20.values(None, |c| c.contact_force);
    let max = dist::max(&f0).max(dist::max(&f20));
    let mut p = Parts::default();
    for (name, mu, m) in [("μ=0", "mu0", mu0), ("μ=20", "mu20", mu20)] {
        match dist::exp_tail_fit(&force_histogram(m, max)) {
            Some(fit) => {
                let numbers = [
                    ("decay", fit.decay),
                    ("r2", fit.r2),
                    ("bins", fit.bins as f64),
                ];
                p.cmp(
                    &format!("tail_r2_{mu}"),
                    format!(
                        "{name} fit λ = {} (1/λ = {}), R² = {} over {} bins",
                        num(fit.decay),
                        num(1.0 / fit.decay),
                        num(fit.r2),
                        fit.bins
                    ),
                    &numbers,
                    fit.r2,
                    Op::AtLeast,
                    Threshold::Value(MIN_R2),
                );
                p.cmp(
                    &format!("tail_bins_{mu}"),
                    format!("{name} {} bins fitted", fit.bins),
                    &numbers,
                    fit.bins as f64,
                    Op::AtLeast,
                    Threshold::Value(MIN_TAIL_BINS as f64),
                );
                p.cmp(
                    &format!("tail_decays_{mu}"),
                    format!("{name} λ = {} > 0", num(fit.decay)),
                    &numbers,
                    fit.decay,
                    Op::Above,
                    Threshold::Value(0.0),
                );
            }
            None => p.missing(
                &format!("tail_r2_{mu}"),
                format!("{name}: too few bins to fit"),
            ),
        }
    }
    let q = dist::quantile(&f0, HIGH_FORCE_QUANTILE);
    let frac = |f: &[f64]| {
        if f.is_empty() {
            f64::NAN
        } else {
            f.iter().filter(|&&x| x > q).count() as f64 / f.len() as f64
        }
    };
    let (h0, h20) = (frac(&f0), frac(&f20));
    let n_high = f20.iter().filter(|&&x| x > q).count();
    p.cmp(
        "high_force",
        format!(
            "cells with F_c > {}: {}% (μ=20, {n_high} cells) vs {}% (μ=0)",
            num(q),
            num(100.0 * h20),
            num(100.0 * h0)
        ),
        &[
            ("force", q),
            ("fraction_mu0", h0),
            ("fraction_mu20", h20),
            ("cells_mu20", n_high as f64),
        ],
        h20,
        Op::Below,
        Threshold::Value(h0),
    );
    let (m0, m20) = (dist::max(&f0), dist::max(&f20));
    p.cmp(
        "max_force",
        format!("max F_c {} (μ=20) vs {} (μ=0)", num(m20), num(m0)),
        &[("mu0", m0), ("mu20", m20)],
        m20,
        Op::Above,
        Threshold::Value(m0),
    );
    claim(
        id,
        &statement,
        &criterion,
        p,
        format!("{}; {}", mu0.tag(), mu20.tag()),
    )
}

/// A claim's verdict in words: `yes`, `**no**`, `cannot tell`.
pub fn verdict(holds: Option<bool>) -> &'static str {
    match holds {
        Some(true) => "yes",
        Some(false) => "**no**",
        None => "cannot tell",
    }
}

/// The claims this model does not reproduce over seeds, each with its
/// verdict on these runs and the reason ([`not_reproduced`]), as a Markdown
/// section (empty when none of `claims` is one of them).
pub fn settled(claims: &[Claim]) -> String {
    let mut s = String::new();
    for c in claims {
        if let Some(why) = &c.not_reproduced {
            if s.is_empty() {
                s.push_str("\n### Claims this model does not reproduce\n\n");
                s.push_str("Settled over seeds (README.md's claims table, `studies/claims_table.py`): whatever a single run gives, these do not come out of the model.\n\n");
            }
            s.push_str(&format!(
                "- **{}**: {}; on these runs: {}.\n",
                c.id,
                why,
                match c.holds {
                    Some(true) => "holds",
                    Some(false) => "does not hold",
                    None => "cannot tell",
                }
            ));
        }
    }
    s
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
            verdict(c.holds)
        ));
    }
    s
}
