//! The study tool: what accuracy costs in time. A study file is a base scene plus axes;
//! an axis is any scene key (`technique`, `classification`, `samples`, `precision`,
//! `viewport.width`, `accel.ert`, `dataset.kind`, `effects`, ...) with a list of values, so a
//! new technique or effect joins a sweep without a change here. Every combination is
//! validated like a scene file; those that are not valid (IOS with an 8-bit blend target,
//! say) are recorded as not applicable, with the reason.
//!
//! Method, stated in the report: N frames after W warm-up frames; GPU time per pass and per
//! frame from timestamps (median, min, max, interquartile range) and the CPU wall time of
//! submit to fence; clock-free counters (fragment invocations, occlusion samples, samples
//! per ray, the latter counted by IOS in a separate untimed frame, so that no technique is
//! timed with the counter); error against the f64 reference at the same viewport. Lavapipe's timestamps are
//! CPU clock readings taken after flushes and shared with other processes, so the tool
//! refuses to time on a loaded host unless forced, and repeats a configuration whose spread
//! is too wide.

use super::StudyError;
use crate::frame::{ImageError, RgbaImage};
use crate::render::Renderer;
use crate::scene::{file, Prepared, Scene};
use crate::vk::{Context, ShaderCompiler};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[study]` settings.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    pub name: String,
    pub frames: u32,
    pub warmup: u32,
    /// Refuse to time when the 1-minute load average per core exceeds this.
    pub max_load: f64,
    /// Repeat a configuration whose (max - min) / median exceeds this...
    pub max_spread: f64,
    /// ...up to this many extra times.
    pub repeats: u32,
    /// The visible-difference level of the pixel-percentage metric.
    pub visible: f64,
    /// What the error is measured against: "converged" (the f64 reference of the same view
    /// at `converged_samples`, IOS sampling, no early termination, pre-integration's limit
    /// post-classification: the true image the techniques approximate) or "same" (the f64
    /// reference in the technique's own sampling: the implementation's error only).
    pub reference: ReferenceKind,
    pub converged_samples: u32,
    /// Whether the converged render also takes each effect's exact form (pre-computed noise
    /// -> local noise: the error of the approximation, thesis Table 4.1), or keeps the
    /// effects as configured (the error of sampling alone, Tables 4.2-4.4).
    pub converge_effects: bool,
    /// The reconstruction filter of the converged render (None: each configuration's own),
    /// e.g. "tricubic" to measure every filter against the converged tricubic image.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub converged_reconstruction: Option<crate::scene::Reconstruction>,
    /// The gradient estimator of the converged render (None: each configuration's own).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub converged_gradient: Option<crate::scene::GradientEstimator>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    Converged,
    Same,
    /// No f64 reference: a cost study (time and counts against work) has no error to report,
    /// and at 1024^2 and 1024 samples the references would cost more than the study.
    None,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            name: "study".into(),
            frames: 10,
            warmup: 2,
            max_load: 0.5,
            max_spread: 0.5,
            repeats: 2,
            visible: 2.0 / 255.0,
            reference: ReferenceKind::Converged,
            converged_samples: 2048,
            converge_effects: true,
            converged_reconstruction: None,
            converged_gradient: None,
        }
    }
}

/// A parsed study: settings, the base scene text and where it resolves paths, and the axes.
#[derive(Debug)]
pub struct Study {
    pub settings: Settings,
    base_text: String,
    base_dir: Option<PathBuf>,
    base_origin: String,
    pub axes: Vec<(String, Vec<String>)>,
}

/// The most configurations a study may have (the product of its axes' lengths).
pub const MAX_CONFIGURATIONS: usize = 10_000;
/// The most extra repeats of a configuration whose spread is too wide.
pub const MAX_REPEATS: u32 = 20;
/// The most frames (and warm-up frames) a configuration is timed over.
pub const MAX_FRAMES: u32 = 10_000;

/// A value as it is written inline in TOML (what `--set key=value` takes).
fn toml_value_text(v: &toml::Value) -> String {
    v.to_string()
}

impl Study {
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = crate::fsio::read_text(path, "study file")?;
        let dir = path.parent().map(Path::to_path_buf);
        Self::parse(&text, &path.display().to_string(), dir)
    }

    pub fn parse(text: &str, origin: &str, dir: Option<PathBuf>) -> Result<Self, StudyError> {
        let origin = origin.to_string();
        let table: toml::Table =
            text.parse().map_err(|source| StudyError::Syntax { origin: origin.clone(), source })?;
        if let Some(section) = table.keys().find(|k| !["study", "base", "axes"].contains(&k.as_str())) {
            return Err(StudyError::UnknownSection { origin, section: section.clone() });
        }
        let settings: Settings = match table.get("study") {
            Some(v) => {
                v.clone().try_into().map_err(|source| StudyError::Settings { origin: origin.clone(), source })?
            }
            None => Settings::default(),
        };
        let setting = |key: &'static str, problem: String| StudyError::Setting { origin: origin.clone(), key, problem };
        if settings.frames == 0 || settings.frames > MAX_FRAMES || settings.warmup > MAX_FRAMES {
            return Err(setting(
                "study.frames",
                format!("must be in 1..={MAX_FRAMES} and study.warmup at most {MAX_FRAMES}"),
            ));
        }
        if !(settings.max_spread.is_finite() && settings.max_spread >= 0.0) {
            return Err(setting(
                "study.max_spread",
                format!("is {}; give a finite spread >= 0, e.g. 0.5", settings.max_spread),
            ));
        }
        if !(1..=65536).contains(&settings.converged_samples) {
            return Err(setting(
                "study.converged_samples",
                format!(
                    "is {}; the converged reference needs 1..=65536 samples (as `samples`), e.g. 2048",
                    settings.converged_samples
                ),
            ));
        }
        if settings.repeats > MAX_REPEATS {
            return Err(setting("study.repeats", format!("is {}; at most {MAX_REPEATS}", settings.repeats)));
        }
        let (base_text, base_dir, base_origin) = match table.get("base") {
            None => (file::DEFAULT_SCENE.to_string(), None, "<embedded default scene>".to_string()),
            Some(toml::Value::String(p)) => {
                let p = dir.as_ref().map(|d| d.join(p)).unwrap_or_else(|| PathBuf::from(p));
                let t = crate::fsio::read_text(&p, "scene file")
                    .map_err(|e| StudyError::BaseFile { origin: origin.clone(), source: Box::new(e) })?;
                (t, p.parent().map(Path::to_path_buf), p.display().to_string())
            }
            Some(toml::Value::Table(t)) => {
                (toml::to_string(t).unwrap_or_default(), dir.clone(), format!("{origin} [base]"))
            }
            Some(_) => return Err(StudyError::BaseKind { origin }),
        };
        let mut axes: Vec<(String, Vec<String>)> = Vec::new();
        if let Some(a) = table.get("axes") {
            let a = a.as_table().ok_or_else(|| StudyError::AxesNotTable { origin: origin.clone() })?;
            for (key, v) in flatten_axes(a, "") {
                let Some(values) = v.as_array() else {
                    return Err(StudyError::AxisNotList { origin, key });
                };
                if values.is_empty() {
                    return Err(StudyError::AxisEmpty { origin, key });
                }
                axes.push((key, values.iter().map(toml_value_text).collect()));
            }
        }
        let count = axes.iter().try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()));
        if count.is_none_or(|n| n > MAX_CONFIGURATIONS) {
            let sizes = axes.iter().map(|(k, v)| (k.clone(), v.len())).collect();
            return Err(StudyError::TooManyConfigurations { origin, count, sizes });
        }
        let known = scene_keys();
        for (k, _) in &axes {
            let path = axis_key_path(k);
            if !known.contains(&path) {
                let suggestion = crate::scene::effects::suggest(&path, known.iter().map(String::as_str))
                    .map(|m| m.replace("[]", ".0"));
                return Err(StudyError::UnknownAxisKey { origin, key: k.clone(), suggestion });
            }
        }
        let study = Self { settings, base_text, base_dir, base_origin, axes };
        // The base itself must be a valid scene.
        if let Err(source) = study.scene(&[]) {
            return Err(StudyError::BaseScene { origin, source });
        }
        Ok(study)
    }

    /// The scene of one configuration (`set`: its overrides, as `configurations` gives them).
    pub fn scene(&self, set: &[String]) -> Result<Scene, file::SceneError> {
        file::parse(&self.base_text, &self.base_origin, self.base_dir.as_deref(), set)
    }

    /// Every combination of the axes, as `key=value` overrides.
    pub fn configurations(&self) -> Vec<Vec<String>> {
        let mut out = vec![Vec::new()];
        for (k, values) in &self.axes {
            out = out
                .into_iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push(format!("{k}={v}"));
                        c
                    })
                })
                .collect();
        }
        out
    }
}

/// Every key path a scene has (`camera.yaw`, `isos[].value`, `effects[].strength`), from the
/// schema's full scene.
fn scene_keys() -> Vec<String> {
    let full = toml::to_string(&crate::scene::keys::full_scene()).expect("a scene serialises");
    crate::scene::keys::key_paths(&full.parse().expect("and parses back"))
}

/// An axis key as `key_paths` spells it: list indices (`isos.0.value`) become `[]`.
fn axis_key_path(k: &str) -> String {
    let mut out = String::new();
    for part in k.split('.') {
        if !part.is_empty() && part.bytes().all(|b| b.is_ascii_digit()) {
            out.push_str("[]");
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(part);
        }
    }
    out
}

/// `[axes] camera = { yaw = [..] }` and `"camera.yaw" = [..]` both name camera.yaw.
fn flatten_axes(t: &toml::Table, prefix: &str) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(sub) => out.extend(flatten_axes(sub, &key)),
            other => out.push((key, other.clone())),
        }
    }
    out
}

/// Median, min, max and interquartile range.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Stats {
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub iqr: f64,
}

impl Stats {
    pub fn of(v: &[f64]) -> Self {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            return Self::default();
        }
        let q = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (i, f) = (x.floor() as usize, x - x.floor());
            v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * f
        };
        Self { median: q(0.5), min: v[0], max: v[v.len() - 1], iqr: q(0.75) - q(0.25) }
    }
    pub fn spread(&self) -> f64 {
        if self.median > 0.0 {
            (self.max - self.min) / self.median
        } else {
            0.0
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct PassRow {
    pub name: String,
    pub gpu_ms: Stats,
    pub fragment_invocations: Option<u64>,
    pub occlusion_samples: Option<u64>,
}

/// One configuration's record.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub index: usize,
    /// The overrides that made it.
    pub config: Vec<String>,
    pub technique: String,
    pub classification: String,
    pub dataset: String,
    pub viewport: String,
    pub samples: u32,
    pub precision: String,
    /// The volume texture as this configuration resolved it (`Scene::encoding`): `scalar`,
    /// `interleaved` (scalar and gradient in one RGBA texel) or `separate` (a scalar texture
    /// and the gradient's own), then its axis order (`xyz`, or `zyx` for `volume_layout`'s
    /// exchange). The `auto` defaults differ between rows of one sweep, and the layout is
    /// part of what a row's time measures.
    pub volume_texture: String,
    /// None when the configuration is not a valid scene; then `note` says why.
    pub frame_ms: Option<Stats>,
    pub cpu_submit_ms: Option<Stats>,
    pub passes: Vec<PassRow>,
    pub samples_per_ray_mean: Option<f64>,
    pub samples_per_ray_max: Option<u32>,
    /// IOS: the mean over the rays of the most samples any ray of its SIMD group took
    /// (`frame::group_sample_stats`), what the group's lanes ran.
    pub group_samples_per_ray_mean: Option<f64>,
    /// IOS that skips or leaps: the mean look-ups of the skip map and the leap distance a ray
    /// made (`FrameResult::lookup_counts`), and its SIMD group's most, over the same rays.
    pub lookups_per_ray_mean: Option<f64>,
    pub group_lookups_per_ray_mean: Option<f64>,
    /// Against the study's reference (converged or same-sampling).
    pub rmse: Option<f64>,
    /// Against the f64 reference in the technique's own sampling (implementation error).
    pub rmse_same_sampling: Option<f64>,
    pub psnr_db: Option<f64>,
    pub max_abs: Option<f64>,
    pub pct_over: Option<f64>,
    /// RMSE and the share of pixels over `visible` among the covered pixels only (either
    /// image's alpha above 1/255): the error of a small object, undiluted by background.
    pub rmse_covered: Option<f64>,
    pub pct_over_covered: Option<f64>,
    pub repeats: u32,
    /// Volume samples per second: the samples per ray summed (as counted above), over the median
    /// frame time.
    pub msamples_per_s: Option<f64>,
    /// The fetch-throughput ceiling for the same volume, view and samples (a plain IOS
    /// march with no classification), and this configuration's fraction of it.
    pub ceiling_msamples_per_s: Option<f64>,
    pub fraction_of_ceiling: Option<f64>,
    pub diff_image: Option<String>,
    pub note: String,
}

/// `Row::volume_texture` for a scene.
pub fn volume_texture(scene: &Scene) -> String {
    let enc = scene.encoding();
    let kind = if enc.gradient {
        "interleaved".to_string()
    } else if scene.gradient_separate() {
        format!("separate ({} gradient)", name(scene.gradient_texture_precision()))
    } else {
        "scalar".to_string()
    };
    format!("{kind} {}", name(enc.axes))
}

fn name<T: std::fmt::Debug>(v: T) -> String {
    format!("{v:?}").to_lowercase()
}

/// Time and measure one valid scene.
/// The converged counterpart of a scene: IOS sampling at `samples`, no early termination,
/// float32 throughout; pre-integration converges to post-classification, effects to their
/// exact forms (pre-computed noise to local noise).
pub fn converged_scene(scene: &Scene, samples: u32, converge_effects: bool) -> Scene {
    let mut c = scene.clone();
    // The scene's gradient storage, not the one auto would pick for IOS.
    c.gradient_storage = scene.resolved_gradient_storage();
    c.technique = crate::scene::Technique::Ios;
    c.precision = crate::scene::BlendPrecision::Rgba32f;
    c.samples = samples;
    c.accel.ert = 1.0;
    if converge_effects {
        c.effects = crate::scene::effects::converged(&c.effects);
    }
    if c.classification == crate::scene::Classification::Pre {
        c.classification = crate::scene::Classification::Post;
    }
    c
}

/// The scene a study times and the scene it counts samples with. Every technique is timed
/// without the sample counter (a storage write per ray and a counter per sample would be in
/// the timings of IOS alone); IOS counts the samples each ray takes itself (Fig 3.11, seeing
/// leaping and skipping) in a separate frame with the counter compiled in. The other
/// techniques have no counter: their samples per ray are the reference's model, except IOM
/// with TF skipping or distance leaping, whose culled passes the model does not follow
/// (`counts_samples`): those rows report no samples.
pub fn timed_and_counted(scene: &Scene) -> (Scene, Option<Scene>) {
    let timed = Scene { count_samples: false, ..scene.clone() };
    let counted =
        (scene.technique == crate::scene::Technique::Ios).then(|| Scene { count_samples: true, ..scene.clone() });
    (timed, counted)
}

/// Whether a study row can report the scene's samples per ray: IOS counts them, OOP and plain
/// IOM sample as the reference's model does; IOM culling passes (src/render/iom.rs) takes
/// fewer than the model says with TF skipping (the model does not skip) and more with leaping
/// (the model leaps within the pass, IOM only culls whole passes), so it claims none.
pub fn counts_samples(scene: &Scene) -> bool {
    !crate::render::iom::culls(scene)
}

#[derive(Default)]
struct Cache {
    converged: std::collections::HashMap<String, RgbaImage>,
    ceiling: std::collections::HashMap<String, f64>,
}

fn measure(
    ctx: &Context,
    shaders: &ShaderCompiler,
    scene: &Scene,
    s: &Settings,
    out_dir: &Path,
    index: usize,
    cache: &mut Cache,
) -> Result<Row, StudyError> {
    let prep = Prepared::new(scene)?;
    let (timed, counted) = timed_and_counted(scene);
    let mut r = Renderer::new(ctx, shaders, &timed, &prep)?;
    let mut attempt = 0;
    let result = loop {
        let mut frames = Vec::new();
        let mut err = None;
        for i in 0..(s.warmup + s.frames) {
            match r.render(ctx, &timed) {
                Ok(f) if i >= s.warmup => frames.push(f),
                Ok(_) => {}
                Err(e) => {
                    err = Some(e);
                    break;
                }
            }
        }
        if let Some(e) = err {
            break Err(e);
        }
        let total: Vec<f64> = frames.iter().map(|f| f.gpu_ms()).collect();
        let st = Stats::of(&total);
        if st.spread() <= s.max_spread || attempt >= s.repeats {
            break Ok((frames, attempt));
        }
        attempt += 1;
    };
    r.destroy(ctx);
    let (frames, repeats) = result?;
    let last = frames.last().expect("frames >= 1");
    if let Some(p) = last.image.first_non_finite() {
        return Err(StudyError::NonFinite { what: "the output", at: p });
    }
    let errors = match s.reference {
        ReferenceKind::None => None,
        _ => Some(errors(scene, &prep, last, s, out_dir, index, cache)?),
    };
    // The counting frame: rendered once, after the timed ones, and never timed.
    let counting = match &counted {
        Some(c) => {
            let counting = |source| StudyError::RenderStep { step: "counting frame", source };
            let mut rc = Renderer::new(ctx, shaders, c, &prep).map_err(counting)?;
            let f = rc.render(ctx, c);
            rc.destroy(ctx);
            Some(f.map_err(counting)?)
        }
        None => None,
    };
    let (counts, rays) = match counting.as_ref().and_then(|f| f.sample_counts.as_ref().map(|c| (f, c))) {
        // The GPU's counts over the rays that entered the volume (the pass's occlusion count).
        Some((f, c)) => (Some(c.clone()), f.passes.first().and_then(|p| p.occlusion_samples)),
        // OOP and IOM: the reference's count in their sampling model (none without a reference,
        // nor for IOM culling passes).
        None => (errors.as_ref().filter(|_| counts_samples(scene)).map(|(_, _, _, samples)| samples.clone()), None),
    };
    let (spr_mean, spr_max) = counts.as_ref().map(|c| crate::frame::sample_count_stats(c, rays)).unwrap_or((0.0, 0));
    let group_spr = counting
        .as_ref()
        .and_then(|f| {
            Some(crate::frame::group_sample_stats(f.sample_counts.as_ref()?, f.group_sample_counts.as_ref()?, rays).0)
        })
        .filter(|_| spr_max > 0);
    // Look-ups over the rays that entered the volume, as the samples.
    let looks = counting.as_ref().and_then(|f| {
        let (samples, looks) = (f.sample_counts.as_ref()?, f.lookup_counts.as_ref()?);
        let (mean, _, group) = crate::frame::lookup_stats(samples, looks, f.group_lookup_counts.as_deref(), rays);
        Some((mean, group))
    });
    // The ceiling depends on the volume texture, the view and the samples, not on the
    // technique or classification.
    let ceiling_key = {
        let mut c = scene.clone();
        c.gradient_storage = scene.resolved_gradient_storage();
        c.technique = crate::scene::Technique::Ios;
        c.effects.clear();
        format!("{:?}|{:?}|{}|{}", c.dataset, c.camera, c.samples, c.viewport.width * 100000 + c.viewport.height)
            + &format!("{:?}", c.encoding())
    };
    if !cache.ceiling.contains_key(&ceiling_key) {
        let (rate, _) = crate::study::ceiling::fetch_ceiling(ctx, shaders, scene, &prep, s.frames)?;
        cache.ceiling.insert(ceiling_key.clone(), rate);
    }
    let ceiling = cache.ceiling[&ceiling_key];
    let frame_median = Stats::of(&frames.iter().map(|f| f.gpu_ms()).collect::<Vec<_>>()).median.max(1e-6);
    let rate = counts.as_ref().map(|c| c.iter().map(|&n| n as f64).sum::<f64>() / (frame_median * 1e-3));
    let passes = (0..last.passes.len())
        .map(|i| PassRow {
            name: last.passes[i].name.clone(),
            gpu_ms: Stats::of(&frames.iter().map(|f| f.passes[i].gpu_ms).collect::<Vec<_>>()),
            fragment_invocations: last.passes[i].fragment_invocations,
            occlusion_samples: last.passes[i].occlusion_samples,
        })
        .collect();
    let (e, e_same, diff_name) = match errors {
        Some((e, e_same, d, _)) => (Some(e), Some(e_same), Some(d)),
        None => (None, None, None),
    };
    Ok(Row {
        index,
        config: Vec::new(),
        technique: name(scene.technique),
        classification: name(scene.classification),
        dataset: {
            let [x, y, z] = scene.dataset.dims();
            format!("{} {x}x{y}x{z}", name(scene.dataset.kind))
        },
        viewport: format!("{}x{}", scene.width(), scene.height()),
        samples: scene.samples,
        precision: name(scene.precision),
        volume_texture: volume_texture(scene),
        frame_ms: Some(Stats::of(&frames.iter().map(|f| f.gpu_ms()).collect::<Vec<_>>())),
        cpu_submit_ms: Some(Stats::of(&frames.iter().map(|f| f.cpu_submit_ms).collect::<Vec<_>>())),
        passes,
        samples_per_ray_mean: (spr_max > 0).then_some(spr_mean),
        samples_per_ray_max: (spr_max > 0).then_some(spr_max),
        group_samples_per_ray_mean: group_spr,
        lookups_per_ray_mean: looks.map(|l| l.0),
        group_lookups_per_ray_mean: looks.and_then(|l| l.1),
        rmse: e.as_ref().map(|e| e.rmse),
        rmse_same_sampling: e_same.as_ref().map(|e| e.rmse),
        psnr_db: e.as_ref().map(|e| e.psnr_db),
        max_abs: e.as_ref().map(|e| e.max_abs),
        pct_over: e.as_ref().map(|e| e.pct_over),
        rmse_covered: e.as_ref().map(|e| e.rmse_covered),
        pct_over_covered: e.as_ref().map(|e| e.pct_over_covered),
        repeats,
        msamples_per_s: rate.map(|r| r * 1e-6),
        ceiling_msamples_per_s: Some(ceiling * 1e-6),
        fraction_of_ceiling: rate.map(|r| r / ceiling),
        diff_image: diff_name,
        note: if counts_samples(scene) {
            String::new()
        } else {
            "IOM culls passes (TF skipping or leaping): samples per ray not counted, as the reference's model \
             does not follow the culled passes"
                .into()
        },
    })
}

/// The error of `last` against the study's reference and against the f64 reference in the
/// technique's own sampling, its difference image's name, and that reference's sample counts.
#[allow(clippy::too_many_arguments)]
fn errors(
    scene: &Scene,
    prep: &Prepared,
    last: &crate::render::FrameResult,
    s: &Settings,
    out_dir: &Path,
    index: usize,
    cache: &mut Cache,
) -> Result<(ImageError, ImageError, String, Vec<u32>), StudyError> {
    if let Some(why) = crate::reference::missing_twin(scene, prep) {
        return Err(StudyError::NoTwin(why));
    }
    let reference = crate::reference::render(scene, prep);
    let same = RgbaImage::from_f64(reference.width, reference.height, &reference.rgba);
    let ref_img = match s.reference {
        ReferenceKind::Same | ReferenceKind::None => same.clone(),
        ReferenceKind::Converged => {
            let mut c = converged_scene(scene, s.converged_samples, s.converge_effects);
            if let Some(r) = s.converged_reconstruction {
                // One converged image for every filter: Mitchell-Netravali's B = C = 1/3.
                let d = Scene::default();
                (c.reconstruction, c.cubic_b, c.cubic_c) = (r, d.cubic_b, d.cubic_c);
            }
            c.gradient = s.converged_gradient.unwrap_or(c.gradient);
            let key = crate::scene::file::to_toml(&c);
            if !cache.converged.contains_key(&key) {
                let p = Prepared::new(&c)
                    .map_err(|source| StudyError::PrepareStep { step: "converged reference", source })?;
                let r = crate::reference::render(&c, &p);
                cache.converged.insert(key.clone(), RgbaImage::from_f64(r.width, r.height, &r.rgba));
            }
            cache.converged[&key].clone()
        }
    };
    let e = last.image.error(&ref_img, s.visible);
    let e_same = last.image.error(&same, s.visible);
    let diff_name = format!("diff-{index:03}.png");
    let diff_path = out_dir.join(&diff_name);
    save_difference(&last.image, &ref_img, &diff_path)
        .map_err(|source| StudyError::DifferenceImage { path: diff_path, source })?;
    Ok((e, e_same, diff_name, reference.samples))
}

/// The difference image with an error key: |GPU - reference| (largest channel) through a
/// black-blue-red-yellow-white ramp scaled to the maximum, and a key bar along the bottom.
pub fn save_difference(a: &RgbaImage, b: &RgbaImage, path: &Path) -> Result<(), image::ImageError> {
    let (w, h) = (a.width, a.height);
    let d: Vec<f32> =
        a.data.iter().zip(&b.data).map(|(x, y)| (0..4).map(|k| (x[k] - y[k]).abs()).fold(0.0, f32::max)).collect();
    let max = d.iter().copied().fold(1e-12f32, f32::max);
    let ramp = |t: f32| -> [u8; 3] {
        let t = t.clamp(0.0, 1.0);
        let stops = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0]];
        let x = t * 4.0;
        let i = (x.floor() as usize).min(3);
        let f = x - i as f32;
        [0, 1, 2].map(|c| ((stops[i][c] * (1.0 - f) + stops[i + 1][c] * f) * 255.0) as u8)
    };
    let key_h = (h / 12).max(4);
    let mut img = image::RgbImage::new(w, h + key_h);
    for (i, v) in d.iter().enumerate() {
        img.put_pixel(i as u32 % w, i as u32 / w, image::Rgb(ramp(v / max)));
    }
    for x in 0..w {
        for y in h..h + key_h {
            img.put_pixel(x, y, image::Rgb(ramp(x as f32 / (w - 1).max(1) as f32)));
        }
    }
    img.save(path)
}

/// The host's 1-minute load average per core.
pub fn host_load() -> f64 {
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1) as f64;
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()))
        .map(|l| l / cores)
        .unwrap_or(0.0)
}

pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The environment of a study run.
#[derive(Clone, Debug, Serialize)]
pub struct Environment {
    pub device: String,
    pub device_type: String,
    pub driver: String,
    pub vulkan: String,
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub cpu: String,
    pub cores: usize,
    pub load_before: f64,
    pub load_after: f64,
    pub build_profile: String,
    pub validation: bool,
}

pub struct Outcome {
    pub env: Environment,
    pub settings: Settings,
    pub rows: Vec<Row>,
}

/// Run every configuration of a study, writing difference images into `out_dir`.
/// `progress(done, total, current)` is called before each configuration.
pub fn run(
    ctx: &Context,
    shaders: &ShaderCompiler,
    study: &Study,
    out_dir: &Path,
    force: bool,
    mut progress: impl FnMut(usize, usize, &str),
) -> Result<Outcome, StudyError> {
    std::fs::create_dir_all(out_dir).map_err(|source| StudyError::Io { path: out_dir.to_path_buf(), source })?;
    let load_before = host_load();
    if load_before > study.settings.max_load && !force {
        return Err(StudyError::HostLoaded { load: load_before, max_load: study.settings.max_load });
    }
    let configs = study.configurations();
    let mut rows = Vec::new();
    let mut cache = Cache::default();
    let repeats = repeated_configurations(study, &configs);
    for (i, set) in configs.iter().enumerate() {
        let label = if set.is_empty() { "base".to_string() } else { set.join(" ") };
        progress(i, configs.len(), &label);
        let repeated = repeats[i].clone();
        let mut row = match study.scene(set) {
            _ if repeated.is_some() => not_applicable(i, repeated.unwrap_or_default()),
            Err(e) => not_applicable(
                i,
                format!("not applicable: {}{}", e.key.map(|k| k + ": ").unwrap_or_default(), e.message),
            ),
            Ok(scene) => match measure(ctx, shaders, &scene, &study.settings, out_dir, i, &mut cache) {
                Ok(row) => row,
                Err(e) => not_applicable(i, format!("failed: {e}")),
            },
        };
        row.config = set.clone();
        rows.push(row);
    }
    progress(configs.len(), configs.len(), "done");
    let i = &ctx.info;
    let env = Environment {
        device: i.name.clone(),
        device_type: i.device_type.clone(),
        driver: format!("{} {}", i.driver_name, i.driver_info),
        vulkan: i.api_version.clone(),
        timestamp_period_ns: i.timestamp_period,
        timestamp_valid_bits: i.timestamp_valid_bits,
        cpu: cpu_model(),
        cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        load_before,
        load_after: host_load(),
        build_profile: if cfg!(debug_assertions) { "debug".into() } else { "release".into() },
        validation: ctx.validation_enabled,
    };
    Ok(Outcome { env, settings: study.settings.clone(), rows })
}

/// For each configuration, why it repeats an earlier one (None: it does not): its overrides
/// less those that are inert for its scene (`cubic_b` of a trilinear filter, see
/// `scene::inert`) are an earlier configuration's, so its frame is that one's.
pub fn repeated_configurations(study: &Study, configs: &[Vec<String>]) -> Vec<Option<String>> {
    let mut seen: std::collections::HashMap<Vec<String>, usize> = std::collections::HashMap::new();
    configs
        .iter()
        .enumerate()
        .map(|(i, set)| {
            let scene = study.scene(set).ok()?;
            let inert = crate::scene::inert::inert_keys(&scene);
            let is_inert = |o: &String| {
                let key = o.split_once('=').map_or(o.as_str(), |(k, _)| k);
                inert.iter().find(|x| crate::scene::inert::covers(x.key, key))
            };
            let live: Vec<String> = set.iter().filter(|o| is_inert(o).is_none()).cloned().collect();
            let why: Vec<String> =
                set.iter().filter_map(|o| is_inert(o).map(|x| format!("{o}: {}", x.reason))).collect();
            match seen.get(&live) {
                Some(&k) if !why.is_empty() => {
                    Some(format!("not applicable: the scene of configuration {k} ({})", why.join("; ")))
                }
                Some(_) => None,
                None => {
                    seen.insert(live, i);
                    None
                }
            }
        })
        .collect()
}

pub(crate) fn not_applicable(index: usize, note: String) -> Row {
    Row {
        index,
        config: Vec::new(),
        technique: String::new(),
        classification: String::new(),
        dataset: String::new(),
        viewport: String::new(),
        samples: 0,
        precision: String::new(),
        volume_texture: String::new(),
        frame_ms: None,
        cpu_submit_ms: None,
        passes: Vec::new(),
        samples_per_ray_mean: None,
        samples_per_ray_max: None,
        group_samples_per_ray_mean: None,
        lookups_per_ray_mean: None,
        group_lookups_per_ray_mean: None,
        rmse: None,
        rmse_same_sampling: None,
        psnr_db: None,
        max_abs: None,
        pct_over: None,
        rmse_covered: None,
        pct_over_covered: None,
        repeats: 0,
        msamples_per_s: None,
        ceiling_msamples_per_s: None,
        fraction_of_ceiling: None,
        diff_image: None,
        note,
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_converged_render_takes_exact_effects_only_when_asked() {
        let text = "classification = \"iso\"\n[[effects]]\nkind = \"solid-texture\"\nnoise = \"precomputed\"\n";
        let scene = crate::scene::file::parse(text, "t", None, &[]).unwrap();
        let noise = |s: &Scene| s.effects[0].params["noise"].as_str().unwrap().to_string();
        assert_eq!(noise(&converged_scene(&scene, 64, true)), "local");
        assert_eq!(noise(&converged_scene(&scene, 64, false)), "precomputed");
        // A boolean parameter converges as a boolean, and the converged scene validates.
        let text = "classification = \"iso\"\n[[effects]]\nkind = \"bump-2d\"\n";
        let scene = crate::scene::file::parse(text, "t", None, &[]).unwrap();
        let c = converged_scene(&scene, 64, true);
        assert_eq!(c.effects[0].params["precompute"], toml::Value::Boolean(false));
        assert!(crate::scene::effects::validate(&c).is_ok());
        assert!(!crate::scene::effects::active(&c)[0].values.boolean("precompute"));
    }

    use super::*;

    /// An axis value inert for a configuration repeats an earlier configuration: recorded, not
    /// measured again; every other configuration is measured.
    #[test]
    fn inert_axis_values_repeat_an_earlier_configuration() {
        let st = Study::parse(
            "[axes]\nreconstruction = [\"trilinear\", \"tricubic\"]\ncubic_b = [0.5, 1.0]\ncubic_c = [0.0, 0.5]\n",
            "t",
            None,
        )
        .unwrap();
        let c = st.configurations();
        assert_eq!(c.len(), 8);
        let r = repeated_configurations(&st, &c);
        // Trilinear: the first of its four B, C pairs is measured; tricubic: all four.
        assert_eq!(r.iter().filter(|x| x.is_none()).count(), 5, "{r:?}");
        let note = r.iter().flatten().next().unwrap();
        assert!(note.contains("the scene of configuration 0") && note.contains("cubic_b"), "{note}");
    }

    #[test]
    fn stats_and_configurations() {
        let s = Stats::of(&[4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!((s.median, s.min, s.max, s.iqr), (3.0, 1.0, 5.0, 2.0));
        let st = Study::parse(
            "[axes]\ntechnique = [\"ios\", \"oop\"]\nsamples = [32, 64, 128]\ncamera = { yaw = [0, 30] }\n",
            "t",
            None,
        )
        .unwrap();
        let c = st.configurations();
        assert_eq!(c.len(), 12);
        assert!(c.iter().any(|x| x.contains(&"camera.yaw=30".to_string())));
        let e = Study::parse("[axis]\n", "t", None).unwrap_err();
        assert!(matches!(&e, StudyError::UnknownSection { section, .. } if section == "axis"), "{e:?}");
        assert!(e.to_string().contains("unknown section `axis`"), "{e}");
    }

    /// Timings never include the sample counter, for any technique, even when the base scene
    /// asks for it; only IOS gets a counting frame.
    #[test]
    fn every_technique_is_timed_without_the_sample_counter() {
        use crate::scene::Technique;
        for technique in [Technique::Ios, Technique::Oop, Technique::Iom] {
            for count_samples in [false, true] {
                let scene = Scene { technique, count_samples, ..Scene::default() };
                let (timed, counted) = timed_and_counted(&scene);
                assert!(!timed.count_samples, "{technique:?} is timed with the counter");
                assert_eq!(timed, Scene { count_samples: false, ..scene.clone() }, "only the counter differs");
                match technique {
                    Technique::Ios => assert!(counted.is_some_and(|c| c.count_samples && c.technique == technique)),
                    _ => assert!(counted.is_none(), "{technique:?} has no counter"),
                }
            }
        }
        let e = Study::parse("[axes]\nsamples = []\n", "t", None).unwrap_err();
        assert!(matches!(&e, StudyError::AxisEmpty { key, .. } if key == "samples"), "{e:?}");
        assert!(e.to_string().contains("axes.samples is empty"), "{e}");
    }

    /// A row names the volume texture its scene resolved: auto's storage differs between
    /// first-hit iso and the composites of one sweep, and an unlit scene stores no gradient.
    #[test]
    fn rows_name_the_volume_texture_as_resolved() {
        use crate::scene::{Classification, GradientStorage, Technique, VolumeLayout};
        let lit = Scene { lighting: true, volume_layout: VolumeLayout::Xyz, ..Scene::default() };
        let iso = Scene { classification: Classification::Iso, ..lit.clone() };
        assert_eq!(volume_texture(&iso), "separate (unorm16 gradient) xyz");
        let f32_iso = Scene { volume_precision: crate::volume::texture::Precision::Float32, ..iso.clone() };
        assert_eq!(volume_texture(&f32_iso), "separate (unorm16 gradient) xyz", "auto: at most 16 bits");
        let full = Scene { gradient_precision: crate::scene::GradientPrecision::Float32, ..f32_iso };
        assert_eq!(volume_texture(&full), "separate (float32 gradient) xyz");
        assert_eq!(volume_texture(&Scene { technique: Technique::Oop, ..iso.clone() }), "interleaved xyz");
        assert_eq!(volume_texture(&lit), "interleaved xyz");
        let pinned = Scene { gradient_storage: GradientStorage::Interleaved, ..iso.clone() };
        assert_eq!(volume_texture(&pinned), "interleaved xyz");
        let unlit = Scene { lighting: false, ..lit.clone() };
        assert_eq!(volume_texture(&unlit), "scalar xyz");
        assert_eq!(volume_texture(&Scene { volume_layout: VolumeLayout::Zyx, ..unlit }), "scalar zyx");
    }

    /// IOM culling passes (TF skipping, distance leaping) samples what the reference's model
    /// does not follow: its rows claim no samples; every other row counts them.
    #[test]
    fn iom_culling_passes_claims_no_samples() {
        use crate::scene::{Leaping, Skipping, Technique};
        let mut s = Scene { technique: Technique::Iom, ..Scene::default() };
        assert!(counts_samples(&s));
        s.accel.skipping = Skipping::Tf;
        assert!(!counts_samples(&s));
        s.accel.skipping = Skipping::Off;
        s.accel.leaping = Leaping::Distance;
        assert!(!counts_samples(&s));
        s.technique = Technique::Ios;
        assert!(counts_samples(&s), "IOS counts its own samples, leaps included");
    }
}
