//! Reading a finished run back: the resolved scenario and the frames of its
//! GSD trajectory (layout in [`crate::output::gsd`]).
//!
//! A frame is rebuilt as a [`Tissue`]: the beads of each cell are found by
//! `log/particles/cell_id`, put in ring order by following `bonds/group`,
//! and unwrapped with the minimum image along the ring (positions in the file
//! are folded into the box and centred on 0). Each ring is then shifted by a
//! box vector so that its centroid lies in `[0, Lx) × [0, Ly)`, the storage
//! convention of the simulation. With the rebuilt tissue, every measure of
//! [`crate::measure`] applies to any frame.

use crate::config::{self, Scenario};
use crate::model::Model;
use crate::output::record::FrameRecord;
use crate::tissue::{Cell, Tissue};
use glam::DVec2;
use hoomd_gsd::file_layer::{GsdFile, Mode};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// An open run directory: its scenario, model and trajectory.
pub struct RunData {
    /// The run directory.
    pub dir: PathBuf,
    /// The resolved scenario (`scenario.toml`).
    pub scenario: Scenario,
    /// The model resolved from it.
    pub model: Model,
    /// The trajectory, read-only.
    gsd: GsdFile,
}

impl std::fmt::Debug for RunData {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunData")
            .field("dir", &self.dir)
            .field("frames", &self.n_frames())
            .finish()
    }
}

/// The cheap per-frame scalars: time, step, cell count by type, coverage.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameHeader {
    /// Simulated time.
    pub time: f64,
    /// Step.
    pub step: u64,
    /// Cells per type index.
    pub count_by_type: Vec<usize>,
    /// Covered fraction of the box, as measured by the run.
    pub coverage: f64,
}

use crate::output::gsd::chain;

/// Loads a resolved scenario file (as `cedem run` writes it).
pub fn load_scenario(path: &Path) -> Result<Scenario, String> {
    config::load_file(path, &[]).map_err(|errors| {
        let text: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
        format!("cannot read {}: {}", path.display(), text.join("; "))
    })
}

impl RunData {
    /// Opens the run in `dir` (needs `scenario.toml` and `trajectory.gsd`).
    pub fn open(dir: &Path) -> Result<RunData, String> {
        let scenario = load_scenario(&dir.join("scenario.toml"))?;
        let model = Model::from_scenario(&scenario);
        let path = dir.join("trajectory.gsd");
        let gsd = GsdFile::open(&path, Mode::Read)
            .map_err(|e| format!("cannot open {}: {}", path.display(), chain(&e)))?;
        if gsd.n_frames() == 0 {
            return Err(format!("{} holds no frame", path.display()));
        }
        Ok(RunData {
            dir: dir.to_path_buf(),
            scenario,
            model,
            gsd,
        })
    }

    /// Number of frames in the trajectory.
    pub fn n_frames(&self) -> usize {
        self.gsd.n_frames() as usize
    }

    /// Path of the trajectory, `DIR/trajectory.gsd`.
    pub fn gsd_path(&self) -> PathBuf {
        self.dir.join("trajectory.gsd")
    }

    /// The trajectory file, read-only.
    pub fn gsd(&self) -> &GsdFile {
        &self.gsd
    }

    /// Frame `frame` as stored: the values of every chunk.
    pub fn record(&self, frame: usize) -> Result<FrameRecord, String> {
        FrameRecord::read(&self.gsd, frame as u64, &self.gsd_path())
    }

    /// The frame index for `i`: `0..n` as is, negative counted from the end
    /// (`-1` is the last frame).
    pub fn frame_index(&self, i: i64) -> Result<usize, String> {
        let n = self.n_frames() as i64;
        let k = if i < 0 { n + i } else { i };
        if (0..n).contains(&k) {
            Ok(k as usize)
        } else {
            Err(format!(
                "frame {i} is not in {} (it has {n} frames: 0..{} or -1..-{n})",
                self.dir.display(),
                n - 1
            ))
        }
    }

    fn err(&self, frame: usize, e: &dyn std::error::Error) -> String {
        format!(
            "cannot read frame {frame} of {}: {}",
            self.dir.join("trajectory.gsd").display(),
            chain(e)
        )
    }

    /// The first value of chunk `name` (e.g. `log/time`) of frame `frame`.
    pub fn scalar<T: hoomd_gsd::file_layer::Type>(
        &self,
        frame: usize,
        name: &str,
    ) -> Result<T, String> {
        self.gsd
            .iter_scalars::<T>(frame as u64, name)
            .map_err(|e| self.err(frame, &e))?
            .next()
            .ok_or_else(|| format!("chunk {name} of frame {frame} is empty"))
    }

    /// The values of chunk `name` (e.g. `log/cells/area`) of frame `frame`,
    /// one per row; the chunks are listed in [`crate::output::gsd`].
    pub fn scalars<T: hoomd_gsd::file_layer::Type>(
        &self,
        frame: usize,
        name: &str,
    ) -> Result<Vec<T>, String> {
        Ok(self
            .gsd
            .iter_scalars::<T>(frame as u64, name)
            .map_err(|e| self.err(frame, &e))?
            .collect())
    }

    /// The rows of chunk `name` (e.g. `log/cells/centroid`) of frame
    /// `frame`, `M` values each.
    pub fn arrays<T: hoomd_gsd::file_layer::Type, const M: usize>(
        &self,
        frame: usize,
        name: &str,
    ) -> Result<Vec<[T; M]>, String> {
        Ok(self
            .gsd
            .iter_arrays::<T, M>(frame as u64, name)
            .map_err(|e| self.err(frame, &e))?
            .collect())
    }

    /// Time, step, counts by type and coverage of a frame, without reading
    /// the beads.
    pub fn header(&self, frame: usize) -> Result<FrameHeader, String> {
        let types: Vec<u32> = self.scalars(frame, "log/cells/type_id")?;
        let mut count_by_type = vec![0usize; self.model.types.len()];
        for t in types {
            if let Some(c) = count_by_type.get_mut(t as usize) {
                *c += 1;
            }
        }
        Ok(FrameHeader {
            time: self.scalar(frame, "log/time")?,
            step: self.scalar(frame, "configuration/step")?,
            count_by_type,
            coverage: self.scalar(frame, "log/coverage")?,
        })
    }

    /// The parent of every cell that appears in any frame (`None` for an
    /// initial cell): the lineage tree, including cells that divided since.
    pub fn parents(&self) -> Result<HashMap<u64, Option<u64>>, String> {
        let mut out = HashMap::new();
        for f in 0..self.n_frames() {
            let ids: Vec<u64> = self.scalars(f, "log/cells/id")?;
            let parents: Vec<i64> = self.scalars(f, "log/cells/parent")?;
            for (id, p) in ids.into_iter().zip(parents) {
                out.entry(id)
                    .or_insert(if p < 0 { None } else { Some(p as u64) });
            }
        }
        Ok(out)
    }

    /// The normal of each division seen in the trajectory: for every mother
    /// id whose two daughters both appear in a frame, the separation of the
    /// daughters' centroids (minimum image) in the first frame that holds
    /// both, i.e. at most one output interval after the division. A budding
    /// mother keeps its id, so it has no two daughters and no entry.
    pub fn division_normals(&self) -> Result<HashMap<u64, DVec2>, String> {
        let mut out: HashMap<u64, DVec2> = HashMap::new();
        for f in 0..self.n_frames() {
            let ids: Vec<u64> = self.scalars(f, "log/cells/id")?;
            let parents: Vec<i64> = self.scalars(f, "log/cells/parent")?;
            let cen: Vec<[f64; 2]> = self.arrays(f, "log/cells/centroid")?;
            let mut kids: HashMap<u64, Vec<usize>> = HashMap::new();
            for (k, &p) in parents.iter().enumerate() {
                if p >= 0 {
                    kids.entry(p as u64).or_default().push(k);
                }
            }
            for (mother, k) in kids {
                if k.len() != 2 || out.contains_key(&mother) {
                    continue;
                }
                let (a, b) = if ids[k[0]] < ids[k[1]] {
                    (k[0], k[1])
                } else {
                    (k[1], k[0])
                };
                let d = self
                    .model
                    .domain
                    .delta(DVec2::from(cen[b]), DVec2::from(cen[a]));
                out.insert(mother, d);
            }
        }
        Ok(out)
    }

    /// Rebuilds frame `frame` as a tissue (see the module documentation).
    /// Cell birth times are not in the trajectory: they are set to the
    /// frame's time (age 0).
    pub fn tissue(&self, frame: usize) -> Result<Tissue, String> {
        let position: Vec<[f32; 3]> = self.arrays(frame, "particles/position")?;
        let bonds: Vec<[u32; 2]> = self.arrays(frame, "bonds/group")?;
        let bead_cell_id: Vec<u64> = self.scalars(frame, "log/particles/cell_id")?;
        let velocity: Vec<[f64; 2]> = self.arrays(frame, "log/particles/velocity")?;
        let contact: Vec<[f64; 2]> = self.arrays(frame, "log/particles/contact_force")?;
        let ids: Vec<u64> = self.scalars(frame, "log/cells/id")?;
        let type_id: Vec<u32> = self.scalars(frame, "log/cells/type_id")?;
        let generation: Vec<u32> = self.scalars(frame, "log/cells/generation")?;
        let parent: Vec<i64> = self.scalars(frame, "log/cells/parent")?;
        let lineage: Vec<u64> = self.scalars(frame, "log/cells/lineage")?;
        let time: f64 = self.scalar(frame, "log/time")?;
        let step: u64 = self.scalar(frame, "configuration/step")?;
        let raw = RawFrame {
            position: position
                .iter()
                .map(|p| DVec2::new(f64::from(p[0]), f64::from(p[1])))
                .collect(),
            bonds,
            bead_cell_id,
            velocity: velocity.iter().map(|v| DVec2::from(*v)).collect(),
            contact: contact.iter().map(|v| DVec2::from(*v)).collect(),
            cells: (0..ids.len())
                .map(|c| Cell {
                    id: ids[c],
                    type_id: type_id.get(c).copied().unwrap_or(0) as u16,
                    generation: generation.get(c).copied().unwrap_or(0),
                    birth_time: time,
                    parent: parent
                        .get(c)
                        .and_then(|&p| if p < 0 { None } else { Some(p as u64) }),
                    lineage: lineage.get(c).copied().unwrap_or(ids[c]),
                    can_divide: true,
                    collapsed_since: None,
                })
                .collect(),
            time,
            step,
        };
        raw.into_tissue(&self.model)
            .map_err(|e| format!("frame {frame} of {}: {e}", self.dir.display()))
    }
}

/// One frame as stored: positions in box coordinates (centred on 0), bonds
/// `(i, next[i])`, the cell id of each bead, and the cell records.
#[derive(Debug, Clone, Default)]
pub struct RawFrame {
    /// Bead positions, box centred on 0.
    pub position: Vec<DVec2>,
    /// Ring bonds `(i, next[i])`.
    pub bonds: Vec<[u32; 2]>,
    /// Cell id of each bead.
    pub bead_cell_id: Vec<u64>,
    /// Bead velocities (may be empty).
    pub velocity: Vec<DVec2>,
    /// Bead contact forces (may be empty).
    pub contact: Vec<DVec2>,
    /// Cell records, in the order of `log/cells/id`.
    pub cells: Vec<Cell>,
    /// Simulated time.
    pub time: f64,
    /// Step.
    pub step: u64,
}

impl RawFrame {
    /// The tissue of this frame: rings in bond order, unwrapped by minimum
    /// image, each shifted so that its centroid is in the box.
    pub fn into_tissue(self, model: &Model) -> Result<Tissue, String> {
        let n = self.position.len();
        if self.bead_cell_id.len() != n {
            return Err(format!(
                "{} beads but {} cell ids",
                n,
                self.bead_cell_id.len()
            ));
        }
        let dom = &model.domain;
        let half = 0.5 * dom.size;
        let ids: Vec<u64> = self.cells.iter().map(|c| c.id).collect();
        let rings = crate::output::record::ring_order(n, &self.bonds, &self.bead_cell_id, &ids)?;
        let mut t = Tissue {
            time: self.time,
            step: self.step,
            ..Tissue::default()
        };
        let vel = |b: usize| self.velocity.get(b).copied().unwrap_or(DVec2::ZERO);
        let con = |b: usize| self.contact.get(b).copied().unwrap_or(DVec2::ZERO);
        for (cell, ring) in self.cells.into_iter().zip(&rings) {
            let start = t.pos.len();
            // Unwrapped along the ring by minimum image from its first bead.
            let mut p = self.position[ring[0] as usize] + half;
            for (k, &b) in ring.iter().enumerate() {
                let b = b as usize;
                t.pos.push(p);
                t.vel.push(vel(b));
                t.contact.push(con(b));
                if let Some(&nb) = ring.get(k + 1) {
                    p += dom.delta(self.position[nb as usize], self.position[b]);
                }
            }
            if dom.periodic() {
                let cen = crate::geometry::centroid(&t.pos[start..]);
                let shift = -dom.size * (cen / dom.size).floor();
                for q in &mut t.pos[start..] {
                    *q += shift;
                }
            }
            t.rings.push(start as u32..t.pos.len() as u32);
            t.next_id = t.next_id.max(cell.id + 1);
            t.cells.push(cell);
        }
        t.force = vec![DVec2::ZERO; t.pos.len()];
        t.rebuild_topology();
        Ok(t)
    }
}
