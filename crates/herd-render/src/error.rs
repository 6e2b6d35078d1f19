//! The one error type of this crate.

use std::path::PathBuf;

/// What can go wrong when rendering recorded data.
///
/// Every variant carries the offending value or position so that the message alone says what
/// to fix. No renderer panics on bad input: it returns one of these.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The recording holds no frames, so there is nothing to draw.
    #[error("recording `{name}` has no frames")]
    NoFrames {
        /// Recording name.
        name: String,
    },
    /// The recording holds no metrics samples (needed by the error plot).
    #[error("recording `{name}` has no metrics samples")]
    NoMetrics {
        /// Recording name.
        name: String,
    },
    /// The virtual-rectangle figure needs a final virtual snapshot.
    #[error("recording `{name}` has no final virtual snapshot")]
    NoVirtualSnapshot {
        /// Recording name.
        name: String,
    },
    /// The ladder needs an even number of leaders, at least 4 (one mesh).
    #[error("leader count must be even and at least 4, got {count}")]
    LeaderCount {
        /// The declared leader count.
        count: usize,
    },
    /// A frame holds a different number of robots than the recording declares.
    #[error("frame {frame} (t = {t_s} s) has {found} {what}, expected {expected}")]
    FrameShape {
        /// Frame index.
        frame: usize,
        /// Frame time, seconds.
        t_s: f64,
        /// `"leaders"` or `"followers"`.
        what: &'static str,
        /// Declared count.
        expected: usize,
        /// Count found in the frame.
        found: usize,
    },
    /// A frame or metrics time is not finite, or times go backwards.
    #[error("{what} {index} has time {t_s} s, which is not finite or is before the previous one")]
    BadTime {
        /// `"frame"` or `"metrics sample"`.
        what: &'static str,
        /// Index of the offending entry.
        index: usize,
        /// Its time, seconds.
        t_s: f64,
    },
    /// The scene bounds are not a finite box with positive extents.
    #[error("scene bounds [{min_x}, {max_x}] x [{min_y}, {max_y}] are not a finite box of positive size")]
    BadBounds {
        /// Lower x.
        min_x: f64,
        /// Lower y.
        min_y: f64,
        /// Upper x.
        max_x: f64,
        /// Upper y.
        max_y: f64,
    },
    /// The virtual rectangle size is not finite and positive.
    #[error("virtual rectangle size ({length} m, {width} m) must be finite and positive")]
    BadVirtualSize {
        /// Length along u, metres.
        length: f64,
        /// Width along v, metres.
        width: f64,
    },
    /// There is nothing finite to plot (every value is NaN or infinite).
    #[error("no finite values to plot for {what}")]
    NoFiniteData {
        /// What was being plotted.
        what: &'static str,
    },
    /// The drawing backend failed (plotters).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The embedded font could not be registered.
    #[error("the embedded Noto Sans font could not be registered with plotters")]
    Font,
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// JSON encoding of the replay data failed.
    #[error("JSON encoding of the replay data failed: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl RenderError {
    /// Wraps any plotters drawing error (they are generic over the backend, so we keep text).
    pub(crate) fn draw(e: impl std::fmt::Display) -> Self {
        Self::Draw(e.to_string())
    }
}
