//! Output files for ParaView: VTK XML PolyData (`.vtp`) point sets and `.pvd` time series;
//! and [`log_line`], the engine's log lines on stderr.

pub mod pvd;
pub mod vtk;

/// Errors while writing output files.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file could not be created or written.
    #[error("cannot write {path}: {source} (check that the folder exists and is writable)")]
    Io { path: String, source: std::io::Error },
    /// A point array with a different length than the points.
    #[error("point array '{name}' has {len} values but there are {points} points")]
    LengthMismatch { name: String, len: usize, points: usize },
}

/// Writes `line` and a newline to stderr in one `write` call. `eprintln!` writes each piece of
/// its format string separately (stderr is unbuffered), and under `mpirun` the pieces of a
/// line on stderr and OpenFOAM's `Info` lines on stdout are forwarded separately: a line such
/// as `erodem: restarted from <path>: ...` then came out split around a solver line in
/// log.demPimpleFoam (tests/parallel_elbow.rs reads it whole). A log line is a few hundred
/// bytes, below PIPE_BUF (4096), so the one write reaches a pipe in one piece.
pub fn log_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut text = line.to_string();
    text.push('\n');
    // A log line that cannot be written (stderr closed) is not worth failing the run for.
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}
