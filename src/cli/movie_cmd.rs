//! `granconv movie DIR`: GIF animations of a finished run (plot::movie).

use super::CliError;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct MovieArgs {
    /// A finished run's output folder.
    pub dir: PathBuf,
    /// Frames per second.
    #[arg(long, default_value_t = 8)]
    pub fps: u32,
    /// At most this many frames (longer series are averaged or subsampled).
    #[arg(long, default_value_t = 240)]
    pub max_frames: usize,
    /// Width of the frames in pixels.
    #[arg(long, default_value_t = 720)]
    pub width: u32,
    /// Also animate the disks from the run's snapshots (disks.gif).
    #[arg(long)]
    pub disks: bool,
}

pub fn run(args: MovieArgs) -> Result<(), CliError> {
    let options = granconv::plot::movie::MovieOptions {
        fps: args.fps,
        max_frames: args.max_frames,
        width: args.width,
        disks: args.disks,
    };
    let movies = granconv::plot::movie::write_movies(&args.dir, &options)?;
    for m in movies {
        println!("{} ({} frames at {} per second)", m.path.display(), m.frames, args.fps);
    }
    Ok(())
}
