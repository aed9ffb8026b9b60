//! Trajectories that were cut or torn: the readers take their whole frames.

use crate::common::*;

#[test]
fn a_torn_trajectory_index_keeps_its_whole_frames() {
    let out = scratch("torn");
    let o = out.to_str().unwrap();
    run_filament(o, &["run.duration=0.01", "run.output_interval=0.002"]);
    let path = out.join("trajectory.gsd");
    let whole = gsd_read::open(&path).unwrap().whole_frames();
    assert_eq!(whole, 6);
    // Tear the index: half an entry after the last one, as a write cut by
    // a crash would leave it.
    let mut bytes = std::fs::read(&path).unwrap();
    let index_at = u64::from_ne_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let used = (0..)
        .take_while(|k| {
            let e = index_at + 32 * k;
            u64::from_ne_bytes(bytes[e + 16..e + 24].try_into().unwrap()) != 0
        })
        .count();
    let e = index_at + 32 * used;
    bytes[e..e + 8].copy_from_slice(&6u64.to_ne_bytes());
    let near_end = bytes.len() as u64 - 8;
    bytes[e + 16..e + 24].copy_from_slice(&near_end.to_ne_bytes());
    std::fs::write(&path, &bytes).unwrap();
    // (hoomd-gsd 1.4 refuses such a file as a whole: CorruptIndexEntry.)
    let r = gsd_read::open(&path).unwrap();
    assert!(!r.is_clean());
    assert_eq!(r.whole_frames(), 6);
    drop(r);
    checkpoint::trajectory::truncate(&path, 4, 60).unwrap();
    // In place: the file keeps its length, the index its four whole frames.
    assert_eq!(std::fs::metadata(&path).unwrap().len(), bytes.len() as u64);
    let r = gsd_read::open(&path).unwrap();
    assert!(r.is_clean());
    assert_eq!(r.whole_frames(), 4);
    let g = GsdFile::open(&path, Mode::Read).unwrap();
    assert_eq!(g.n_frames(), 4);
    drop(g);
    // Nothing left to drop: a second call changes nothing.
    let before = std::fs::read(&path).unwrap();
    checkpoint::trajectory::truncate(&path, 4, 60).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), before);
    // Asking for more frames than are whole, or a frame at another step, is refused.
    assert!(checkpoint::trajectory::truncate(&path, 5, 100).is_err());
    assert!(checkpoint::trajectory::truncate(&path, 3, 41).is_err());
    std::fs::remove_dir_all(&out).unwrap();
}

/// A trajectory cut to 60% of its size (a full disk, a copy in progress):
/// `cedem analyze`, `render` and `convert` read the frames that are whole,
/// say how many they skipped and why, and succeed.
#[test]
fn the_readers_take_the_whole_frames_of_a_cut_trajectory() {
    let out = scratch("cut");
    let o = out.to_str().unwrap();
    run_filament(o, &["run.duration=0.06", "run.output_interval=0.001"]);
    let path = out.join("trajectory.gsd");
    let all = gsd_read::open(&path).unwrap().whole_frames();
    let bytes = std::fs::read(&path).unwrap();
    let r = gsd_read::GsdReader::new(std::io::Cursor::new(bytes.clone())).unwrap();
    // Cut inside the frames' data, at 60% of its end (the file's index may
    // lie after it, and take more room as frames hold more chunks).
    let data_end = (0..all)
        .filter_map(|f| r.chunks(f).iter().map(|e| e.location + e.bytes()).max())
        .max()
        .unwrap() as usize;
    let cut = data_end * 6 / 10;
    std::fs::write(&path, &bytes[..cut]).unwrap();
    // The frames whose every chunk lies before the cut.
    let whole = {
        (0..all)
            .take_while(|&f| {
                r.chunks(f)
                    .iter()
                    .all(|e| e.location + e.bytes() <= cut as u64)
            })
            .count() as u64
    };
    assert!(whole > 10 && whole < all, "{whole} of {all}");
    let warning = format!("read {whole} frames, skipped ");
    let a = cedem(&["analyze", o, "--out", &format!("{o}/analysis")]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert!(stderr(&a).contains(&warning), "{}", stderr(&a));
    let analysis: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("analysis/analysis.json")).unwrap())
            .unwrap();
    assert_eq!(analysis["frame"], whole - 1);
    let r = cedem(&[
        "render",
        o,
        "--frames",
        "0,-1",
        "--out",
        &format!("{o}/render"),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(stderr(&r).contains(&warning), "{}", stderr(&r));
    assert!(
        out.join(format!("render/frame-{:05}.png", whole - 1))
            .exists()
    );
    let c = cedem(&[
        "convert",
        o,
        "--csv",
        "--vtk",
        "--out",
        &format!("{o}/converted"),
    ]);
    assert!(c.status.success(), "{}", stderr(&c));
    assert!(stderr(&c).contains(&warning), "{}", stderr(&c));
    let pvd = std::fs::read_to_string(out.join("converted/vtk/trajectory.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count() as u64, whole);
    std::fs::remove_dir_all(&out).unwrap();
}
