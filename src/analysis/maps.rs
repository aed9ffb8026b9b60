//! Maps over the box (MODEL.md §8, paper Figs. 3c and 6e–h): a grid of
//! square-ish bins; per bin the mean of a per-cell value (area, contact
//! force) over the cells whose centroid falls in it. A bin that holds no
//! centroid is a void (drawn black). The force map is smoothed by a
//! normalised Gaussian over the non-void bins; voids stay voids.

use crate::measure::Frame;
use crate::model::Domain;
use glam::DVec2;
use serde::Serialize;

/// A grid of `nx × ny` bins over `[lo, lo + (nx, ny)·bin)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Grid {
    /// Bins along x.
    pub nx: usize,
    /// Bins along y.
    pub ny: usize,
    /// Lower corner.
    pub lo: [f64; 2],
    /// Bin size along x and y.
    pub bin: [f64; 2],
}

impl Grid {
    /// A grid over the box `[0, Lx) × [0, Ly)` with bins close to `side`
    /// (the box is cut into a whole number of bins along each axis).
    pub fn over_box(size: DVec2, side: f64) -> Grid {
        let nx = ((size.x / side).round() as usize).max(1);
        let ny = ((size.y / side).round() as usize).max(1);
        Grid {
            nx,
            ny,
            lo: [0.0, 0.0],
            bin: [size.x / nx as f64, size.y / ny as f64],
        }
    }

    /// The bin `(ix, iy)` of a point; periodic grids fold the point in,
    /// others give `None` outside.
    pub fn bin_of(&self, p: DVec2, periodic: bool) -> Option<(usize, usize)> {
        let fx = (p.x - self.lo[0]) / self.bin[0];
        let fy = (p.y - self.lo[1]) / self.bin[1];
        if !fx.is_finite() || !fy.is_finite() {
            return None;
        }
        let (ix, iy) = (fx.floor() as i64, fy.floor() as i64);
        if periodic {
            Some((
                ix.rem_euclid(self.nx as i64) as usize,
                iy.rem_euclid(self.ny as i64) as usize,
            ))
        } else if ix < 0 || iy < 0 || ix >= self.nx as i64 || iy >= self.ny as i64 {
            None
        } else {
            Some((ix as usize, iy as usize))
        }
    }

    /// Centre of bin `(ix, iy)`.
    pub fn centre(&self, ix: usize, iy: usize) -> DVec2 {
        DVec2::new(
            self.lo[0] + (ix as f64 + 0.5) * self.bin[0],
            self.lo[1] + (iy as f64 + 0.5) * self.bin[1],
        )
    }
}

/// A map: one value per bin, row-major from the lowest row; `NaN` = void.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Map {
    /// The grid.
    pub grid: Grid,
    /// Value per bin (`NaN` for a void).
    pub value: Vec<f64>,
    /// Cells whose centroid lies in each bin.
    pub count: Vec<u32>,
}

impl Map {
    /// Value of bin `(ix, iy)` (`None` for a void).
    pub fn get(&self, ix: usize, iy: usize) -> Option<f64> {
        let v = self.value[iy * self.grid.nx + ix];
        (!v.is_nan()).then_some(v)
    }

    /// Value of the bin that holds point `p` (`None` for a void, or for a
    /// point outside a grid that is not `periodic`).
    pub fn at(&self, p: DVec2, periodic: bool) -> Option<f64> {
        let (ix, iy) = self.grid.bin_of(p, periodic)?;
        self.get(ix, iy)
    }

    /// Number of void bins.
    pub fn voids(&self) -> usize {
        self.value.iter().filter(|v| v.is_nan()).count()
    }

    /// Smallest and largest non-void value.
    pub fn range(&self) -> Option<(f64, f64)> {
        let mut it = self.value.iter().copied().filter(|v| !v.is_nan());
        let first = it.next()?;
        Some(it.fold((first, first), |(l, h), v| (l.min(v), h.max(v))))
    }

    /// The map as CSV: `ix,iy,x,y,cells,value` (value empty for a void).
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::from("ix,iy,x,y,cells,value\n");
        for iy in 0..self.grid.ny {
            for ix in 0..self.grid.nx {
                let c = self.grid.centre(ix, iy);
                let k = iy * self.grid.nx + ix;
                let v = self.value[k];
                let v = if v.is_nan() {
                    String::new()
                } else {
                    v.to_string()
                };
                writeln!(s, "{ix},{iy},{},{},{},{v}", c.x, c.y, self.count[k]).unwrap();
            }
        }
        s
    }
}

/// Per bin, the mean of the values of the points that fall in it (MODEL.md
/// §8); a bin with no point is a void.
pub fn bin_mean(points: &[(DVec2, f64)], grid: Grid, periodic: bool) -> Map {
    let nb = grid.nx * grid.ny;
    let mut sum = vec![0.0; nb];
    let mut count = vec![0u32; nb];
    for &(p, v) in points {
        if !v.is_finite() {
            continue;
        }
        if let Some((ix, iy)) = grid.bin_of(p, periodic) {
            sum[iy * grid.nx + ix] += v;
            count[iy * grid.nx + ix] += 1;
        }
    }
    let value = sum
        .iter()
        .zip(&count)
        .map(|(&s, &n)| if n > 0 { s / f64::from(n) } else { f64::NAN })
        .collect();
    Map { grid, value, count }
}

/// Gaussian smoothing of the non-void bins with standard deviation `sigma`
/// bins, normalised by the summed weight of the non-void bins reached (so a
/// uniform map stays uniform next to voids); voids stay voids. The kernel
/// reaches `3σ` and wraps around a periodic grid.
pub fn smooth(map: &Map, sigma: f64, periodic: bool) -> Map {
    if sigma <= 0.0 {
        return map.clone();
    }
    let g = map.grid;
    let reach = (3.0 * sigma).ceil() as i64;
    let w = |d: i64| (-(d * d) as f64 / (2.0 * sigma * sigma)).exp();
    let mut value = vec![f64::NAN; map.value.len()];
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let k = iy * g.nx + ix;
            if map.value[k].is_nan() {
                continue;
            }
            let (mut s, mut ws) = (0.0, 0.0);
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let (x, y) = (ix as i64 + dx, iy as i64 + dy);
                    let (x, y) = if periodic {
                        (x.rem_euclid(g.nx as i64), y.rem_euclid(g.ny as i64))
                    } else if x < 0 || y < 0 || x >= g.nx as i64 || y >= g.ny as i64 {
                        continue;
                    } else {
                        (x, y)
                    };
                    let v = map.value[y as usize * g.nx + x as usize];
                    if v.is_nan() {
                        continue;
                    }
                    let wt = w(dx) * w(dy);
                    s += wt * v;
                    ws += wt;
                }
            }
            value[k] = s / ws;
        }
    }
    Map {
        grid: g,
        value,
        count: map.count.clone(),
    }
}

/// The width of the force map's Gaussian smoothing, in bins, as `cedem
/// analyze` and `cedem figures` draw Fig. 3c and claim 2 reads it.
pub const FORCE_MAP_SIGMA: f64 = 1.0;

/// The default side of map bins for division area `a_div`: `1.5·√A_div`
/// (about three confluent cells per bin, so that a void is a pore, not a
/// gap between centroids).
pub fn default_bin(a_div: f64) -> f64 {
    1.5 * a_div.sqrt()
}

/// The size map (mean area per bin) of a frame.
pub fn size_map(frame: &Frame, domain: &Domain, bin: f64) -> Map {
    let pts: Vec<(DVec2, f64)> = frame.cells.iter().map(|c| (c.centroid, c.area)).collect();
    bin_mean(&pts, Grid::over_box(domain.size, bin), domain.periodic())
}

/// The contact-force map of a frame (paper Fig. 3c): mean `F_c` per bin,
/// smoothed with a Gaussian of `sigma` bins.
pub fn force_map(frame: &Frame, domain: &Domain, bin: f64, sigma: f64) -> Map {
    let pts: Vec<(DVec2, f64)> = frame
        .cells
        .iter()
        .map(|c| (c.centroid, c.contact_force))
        .collect();
    let raw = bin_mean(&pts, Grid::over_box(domain.size, bin), domain.periodic());
    smooth(&raw, sigma, domain.periodic())
}
