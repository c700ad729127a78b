//! `granconv movie`: the GIFs decoded frame by frame, their counts, sizes
//! and delays; bad input exits 2 with one line.

mod common;
use common::{granconv, ok};

use std::path::Path;

/// (frames, width, height, delay of the first frame in 1/100 s) of a GIF.
fn decode(path: &Path) -> (usize, u16, u16, u16) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(std::fs::File::open(path).unwrap()).expect("a GIF");
    let (w, h) = (decoder.width(), decoder.height());
    let mut frames = 0;
    let mut delay = 0;
    while let Some(frame) = decoder.read_next_frame().expect("frames decode") {
        assert_eq!((frame.width, frame.height), (w, h), "every frame fills the picture");
        assert_eq!(frame.buffer.len(), w as usize * h as usize);
        if frames == 0 {
            delay = frame.delay;
        }
        frames += 1;
    }
    (frames, w, h, delay)
}

const SHORT: [&str; 8] =
    ["--set", "system.n=400", "--set", "run.cycles=12", "--set", "run.cycle=40", "--set", "run.warmup_cycles=2"];

#[test]
fn a_box_movie_has_one_frame_per_window_and_the_disks_one_per_snapshot() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("box");
    let mut args = vec!["run", "-q", "--no-plots", "--out", run.to_str().unwrap(), "--set", "measure.snapshot_every=3"];
    args.extend(SHORT);
    ok(&granconv(&args));
    let out = granconv(&["movie", run.to_str().unwrap(), "--disks", "--fps", "5", "--width", "400"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let (frames, w, _, delay) = decode(&run.join("movie.gif"));
    assert_eq!((frames, w, delay), (12, 400, 20), "12 windows at 5 per second");
    // snapshots every 3 cycles of 12: 4 frames
    let (frames, _, _, _) = decode(&run.join("disks.gif"));
    assert_eq!(frames, 4);
    // fewer frames asked for: the windows are subsampled
    ok(&granconv(&["movie", run.to_str().unwrap(), "--max-frames", "5"]));
    assert_eq!(decode(&run.join("movie.gif")).0, 5);
}

#[test]
fn a_channel_movie_is_drawn_from_the_fine_roll_series() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("channel");
    let mut args = vec!["run", "-q", "--no-plots", "--out", run.to_str().unwrap(), "--set", "walls.sides=periodic"];
    args.extend(SHORT);
    ok(&granconv(&args));
    // the fine series has one block per 20 samples; at most 30 frames averaged from them
    let npz = std::fs::File::open(run.join("fields.npz")).unwrap();
    let mut reader = ndarray_npy::NpzReader::new(npz).unwrap();
    let flux: ndarray::Array2<f64> = reader.by_name("roll_flux").unwrap();
    let blocks = flux.dim().0;
    assert!(blocks > 30, "{blocks} blocks");
    ok(&granconv(&["movie", run.to_str().unwrap(), "--max-frames", "30"]));
    let (frames, _, h, _) = decode(&run.join("movie.gif"));
    let k = blocks.div_ceil(30);
    assert_eq!(frames, blocks / k);
    assert!(h > 600, "J(x) above the field: {h} px high");
}

#[test]
fn bad_movie_input_exits_2_with_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("box");
    let mut args = vec!["run", "-q", "--no-plots", "--out", run.to_str().unwrap()];
    args.extend(SHORT);
    ok(&granconv(&args));
    for (extra, expected) in [
        (vec!["--fps", "0"], "fps: 0 is not between 1 and 50"),
        (vec!["--disks"], "has no snapshots"),
        (vec!["--width", "50"], "width: 50 pixels"),
    ] {
        let mut a = vec!["movie", run.to_str().unwrap()];
        a.extend(extra);
        let out = granconv(&a);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(expected), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    }
    assert!(!run.join("movie.gif").exists(), "a refused movie leaves no file");
    let out = granconv(&["movie", tmp.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a finished run"));
}
