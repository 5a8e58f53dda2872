//! The study layer's error: a study file or hard-case file that is wrong (with the file, the
//! key as the user writes it and the fix), a configuration that cannot be prepared, built or
//! rendered (the lower layers' errors, with the step), a result outside its bound, a host
//! too loaded to time on, a plot not drawn.
//!
//! Every message is complete on its own: it includes its cause's text, as `FileError`'s do.
//! Print it with `{}`; printed with its chain of causes (anyhow's `{:#}`) the causes repeat.

use super::sweep::MAX_CONFIGURATIONS;
use crate::frame::ImageError;
use crate::fsio::FileError;
use crate::scene::file::SceneError;
use crate::scene::PrepareError;
use crate::vk::VkError;
use plotters::prelude::{BitMapBackend, DrawingAreaErrorKind, DrawingBackend};
use std::path::PathBuf;

/// What plotters' bitmap backend fails with.
pub type PlotError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    // ---- The study file (`Study::load`, `Study::parse`).
    /// The study file (or a hard-case file) cannot be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// Not TOML.
    #[error("{origin}: {}", .source.message())]
    Syntax { origin: String, source: toml::de::Error },
    /// A top-level section other than [study], base and [axes].
    #[error("{origin}: unknown section `{section}`; a study has [study], base and [axes]")]
    UnknownSection { origin: String, section: String },
    /// [study] does not deserialise (an unknown or mistyped setting).
    #[error("{origin}: [study]: {}", .source.message())]
    Settings { origin: String, source: toml::de::Error },
    /// A [study] setting out of its range: `key` as written (`study.frames`), then what is
    /// wrong and the fix.
    #[error("{origin}: {key} {problem}")]
    Setting { origin: String, key: &'static str, problem: String },
    /// `base = "scene.toml"` names a file that cannot be read (boxed: the largest variant).
    #[error("{origin}: base = {source}")]
    BaseFile { origin: String, source: Box<FileError> },
    /// `base` is neither a path nor a table.
    #[error("{origin}: base must be a scene file path or a [base] table")]
    BaseKind { origin: String },
    /// The base is not a valid scene.
    #[error("{origin}: base scene: {source}")]
    BaseScene { origin: String, source: SceneError },
    #[error("{origin}: [axes] must be a table of key = [values]")]
    AxesNotTable { origin: String },
    /// `key`: the axis as written (`camera.yaw`, `isos.0.value`).
    #[error("{origin}: axes.{key} must be a list of values")]
    AxisNotList { origin: String, key: String },
    #[error("{origin}: axes.{key} is empty")]
    AxisEmpty { origin: String, key: String },
    /// An axis that names no scene key, and the nearest one when there is one.
    #[error("{origin}: axes.{key}: `{key}` is not a scene key{}", hint(.suggestion))]
    UnknownAxisKey { origin: String, key: String, suggestion: Option<String> },
    /// The product of the axes' lengths (None: beyond usize) exceeds MAX_CONFIGURATIONS.
    #[error(
        "{origin}: [axes] make {} configurations ({}), more than {limit}; split the study",
        count_text(.count),
        sizes_text(.sizes),
        limit = MAX_CONFIGURATIONS
    )]
    TooManyConfigurations { origin: String, count: Option<usize>, sizes: Vec<(String, usize)> },

    // ---- Running a study (`sweep::run`).
    /// The output folder cannot be created.
    #[error("{}: {source}", .path.display())]
    Io { path: PathBuf, source: std::io::Error },
    /// The host's load per core is over study.max_load and --force was not given.
    #[error(
        "the host is loaded ({load:.2} per core > study.max_load {max_load}): timings would measure the other \
         processes; wait, raise max_load, or pass --force"
    )]
    HostLoaded { load: f64, max_load: f64 },

    // ---- One configuration or hard case (a row's note, a cell's failure).
    #[error(transparent)]
    Prepare(#[from] PrepareError),
    /// Building the renderer or rendering a frame (the Vulkan layer's error).
    #[error(transparent)]
    Render(#[from] VkError),
    /// Preparation for one step (`converged reference`; the hard cases' `prepare`).
    #[error("{step}: {source}")]
    PrepareStep { step: &'static str, source: PrepareError },
    /// A renderer or frame of one step (`counting frame`; the hard cases' `build`, `render`).
    #[error("{step}: {source}")]
    RenderStep { step: &'static str, source: VkError },
    /// A NaN or Inf pixel in `what` (the output, the GPU float target, the reference).
    #[error("NaN/Inf in {what} at {at:?}")]
    NonFinite { what: &'static str, at: (u32, u32) },
    /// The difference image cannot be written.
    #[error("{}: cannot be written: {source}", .path.display())]
    DifferenceImage { path: PathBuf, source: image::ImageError },

    // ---- The hard-case corpus (`hard`).
    /// A malformed `# n/a` or `# bound` declaration: the line, what is wrong, the line's text.
    #[error("{origin}: line {line}: {problem}: `{text}`")]
    Declaration { origin: String, line: usize, problem: &'static str, text: String },
    #[error("two renders of the same input differ")]
    NotDeterministic,
    #[error("a `face` bound is for OOP's slice polygons")]
    FaceBoundNotOop,
    /// Over the declared max on the face pixels.
    #[error("max {face_max:.4} on face pixels > the declared {max}: {error}")]
    FacePixels { face_max: f64, max: f64, error: ImageError },
    /// Away from the face pixels, outside the classification's bound.
    #[error("away from the {faces} face pixels, outside the class bound ({violations}): {error}")]
    AwayFromFaces { faces: usize, violations: String, error: ImageError },
    /// Outside the (class or declared) tolerance: the bounds exceeded, then the error.
    #[error("outside tolerance ({violations}): {error}")]
    Tolerance { violations: String, error: ImageError },
    /// The validation layer reported errors during the run.
    #[error("{count} validation error(s)")]
    Validation { count: u32 },

    // ---- The report's plots.
    /// An effect of the configuration has no f64 twin (user GLSL): no error can be measured.
    #[error("{0}")]
    NoTwin(String),
    #[error("no measured configuration")]
    NothingToPlot,
    #[error(transparent)]
    Plot(#[from] PlotError),
}

fn hint(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(m) => format!("; did you mean `{m}`?"),
        None => "; `voltex render --help` lists the scene keys".into(),
    }
}

fn count_text(count: &Option<usize>) -> String {
    count.map(|n| n.to_string()).unwrap_or_else(|| "more than 2^64".into())
}

fn sizes_text(sizes: &[(String, usize)]) -> String {
    sizes.iter().map(|(k, n)| format!("{k} {n}")).collect::<Vec<_>>().join(" x ")
}
