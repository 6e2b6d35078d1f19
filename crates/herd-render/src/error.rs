//! The one error type of this crate.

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
    /// The discovery times are not one per obstacle.
    #[error("the scene has {expected} obstacles but {found} discovery times (give one per obstacle, or none)")]
    DiscoveryCount {
        /// Obstacles in the scene.
        expected: usize,
        /// Discovery times given.
        found: usize,
    },
    /// A moving obstacle's track is malformed.
    #[error("obstacle track {track} {problem}")]
    ObstacleTrack {
        /// Index into `RunRecording::obstacle_tracks`.
        track: usize,
        /// What is wrong.
        problem: &'static str,
    },
    /// The strain bound e* is not finite and positive.
    #[error("strain bound e* = {value} must be finite and positive")]
    BadStrainBound {
        /// The value given.
        value: f64,
    },
    /// A snapshot time cannot be used.
    #[error("snapshot time {index} ({t_s} s) {problem}")]
    SnapshotTimes {
        /// Index into the snapshot times.
        index: usize,
        /// The time, seconds.
        t_s: f64,
        /// What is wrong: not finite, outside the run, not after the previous one, or a bad
        /// count.
        problem: &'static str,
    },
    /// The GIF options cannot be used.
    #[error("GIF {what} = {value} is out of range ({range})")]
    GifOptions {
        /// `"fps"` or `"width_px"`.
        what: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        range: &'static str,
    },
    /// GIF encoding failed.
    #[error("GIF encoding failed: {0}")]
    Gif(#[from] gif::EncodingError),
    /// There is nothing finite to plot (every value is NaN or infinite).
    #[error("no finite values to plot for {what}")]
    NoFiniteData {
        /// What was being plotted.
        what: &'static str,
    },
    /// The drawing backend failed (plotters; the cause is kept as the source).
    #[error("drawing failed: {source}")]
    Draw {
        /// The plotters error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The data of a sweep figure do not have the declared shape.
    #[error("sweep data: {0}")]
    SweepData(SweepDataError),
    /// The embedded font could not be registered.
    #[error("the embedded Noto Sans font could not be registered with plotters")]
    Font,
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// JSON encoding of the replay data failed.
    #[error("JSON encoding of the replay data failed: {0}")]
    Json(#[from] serde_json::Error),
}

impl RenderError {
    /// Wraps any plotters drawing error as the source of [`RenderError::Draw`].
    pub(crate) fn draw(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Draw { source: Box::new(e) }
    }
}

/// What is wrong with a [`crate::sweep::SweepPlot`] (the payload of [`RenderError::SweepData`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SweepDataError {
    /// No swept key or no metric.
    #[error("needs at least one key and one metric, got {keys} and {metrics}")]
    Empty {
        /// Swept keys given.
        keys: usize,
        /// Metrics given.
        metrics: usize,
    },
    /// A swept key without values.
    #[error("key `{key}` has no values")]
    NoValues {
        /// The dotted key.
        key: String,
    },
    /// Numeric values that are not finite or not one per label.
    #[error("key `{key}`: numeric values must be finite, one per label")]
    BadNumeric {
        /// The dotted key.
        key: String,
    },
    /// A point with the wrong number of levels or values.
    #[error("point {point} has {levels} levels and {values} values, expected {keys} and {metrics}")]
    PointShape {
        /// Index of the point.
        point: usize,
        /// Levels given.
        levels: usize,
        /// Values given.
        values: usize,
        /// Swept keys.
        keys: usize,
        /// Metrics.
        metrics: usize,
    },
    /// A level beyond the key's values.
    #[error("point {point}: level {level} of key `{key}` is out of range")]
    LevelOutOfRange {
        /// Index of the point.
        point: usize,
        /// The level given.
        level: usize,
        /// The dotted key.
        key: String,
    },
}
