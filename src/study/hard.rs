//! The hard-case corpus (assets/hard/): scenes that stress the numerics, each run against
//! every technique and classification that supports it, with these checks on every run:
//! - no NaN or Inf anywhere in the float target (before any conversion) or the reference;
//! - agreement with the f64 reference within the classification's tolerance;
//! - no validation error during the run;
//! - the frame terminates (IOS: one pass; IOM's pass cap joins with it);
//! - bit-identical output for identical input, frame to frame.

use crate::frame::{ImageError, RgbaImage};
use crate::render::Renderer;
use crate::scene::{file, Classification, Prepared, Scene, Technique};
use crate::vk::{Context, ShaderCompiler};
use std::path::{Path, PathBuf};

/// The techniques with a builder, and every classification.
pub const TECHNIQUES: &[Technique] = &[Technique::Oop, Technique::Iom, Technique::Ios];
pub const CLASSIFICATIONS: &[Classification] =
    &[Classification::Post, Classification::Pre, Classification::Iso, Classification::MultiIso];

/// Tolerance against the reference, over premultiplied RGBA: RMSE, max abs, and the share
/// of pixels (percent) over 2/255. Slice classifications compare closely; the iso ones
/// may flip whole silhouette pixels where a sample sits within rounding of an iso-value,
/// and the table-driven ones carry the 256^2 tables' resolution.
pub fn tolerance(t: Technique, c: Classification) -> (f64, f64, f64) {
    // OOP's slices are polygons: a pixel centre on a silhouette edge is covered by the
    // rasteriser's rule, not by the reference's ray-box test, so a few edge pixels may take
    // or miss a whole slice (measured max 0.19 on one pixel of 4096).
    let (edge, edge_rmse) = if t == Technique::Oop { (0.25, 5e-3) } else { (0.05, 2e-3) };
    match c {
        // Steps volumes have sharp plateau edges, where lit float32 and f64 differ most
        // (measured up to RMSE 1.2e-3 with the camera inside).
        Classification::Post => (edge_rmse, edge, 1.0),
        // A TF spike one entry wide is narrower than the pre-integration table's bilinear
        // footprint (measured RMSE 7.3e-3, max 0.33 on a few pixels).
        Classification::Pre => (1e-2, 0.4, 2.5),
        // A handful of whole pixels of a 64^2 image weigh 0.02-0.03 in RMSE.
        Classification::Iso | Classification::MultiIso => (0.05, f64::INFINITY, 2.0),
    }
}

#[derive(Clone, Debug)]
pub enum Status {
    Pass,
    Fail(String),
    NotApplicable(String),
}

#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: String,
    pub technique: Technique,
    pub classification: Classification,
    pub status: Status,
    pub error: Option<ImageError>,
}

/// The case files of a corpus folder, sorted.
pub fn corpus(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .collect();
    v.sort();
    Ok(v)
}

fn check_one(ctx: &Context, shaders: &ShaderCompiler, scene: &Scene) -> Result<ImageError, String> {
    let errors_before = ctx.messages().errors();
    let prep = Prepared::new(scene).map_err(|e| format!("prepare: {e:#}"))?;
    let mut r = Renderer::new(ctx, shaders, scene, &prep).map_err(|e| format!("build: {e}"))?;
    let a = r.render(ctx, scene);
    let b = r.render(ctx, scene);
    r.destroy(ctx);
    let (a, b) = (a.map_err(|e| format!("render: {e}"))?, b.map_err(|e| format!("render: {e}"))?);
    if let Some(p) = a.image.first_non_finite() {
        return Err(format!("NaN/Inf in the GPU float target at {p:?}"));
    }
    let identical = a.image.data.iter().zip(&b.image.data).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits));
    if !identical {
        return Err("two renders of the same input differ".into());
    }
    let r = crate::reference::render(scene, &prep);
    let reference = RgbaImage::from_f64(r.width, r.height, &r.rgba);
    if let Some(p) = reference.first_non_finite() {
        return Err(format!("NaN/Inf in the reference at {p:?}"));
    }
    let e = a.image.error(&reference, 2.0 / 255.0);
    let (rmse, max_abs, pct) = tolerance(scene.technique, scene.classification);
    if !(e.rmse <= rmse && e.max_abs <= max_abs && e.pct_over <= pct) {
        return Err(format!("outside tolerance (RMSE {rmse}, max {max_abs}, {pct}% over): {e}"));
    }
    let new_errors = ctx.messages().errors() - errors_before;
    if new_errors > 0 {
        return Err(format!("{new_errors} validation error(s)"));
    }
    Ok(e)
}

/// Run one case file against every technique and classification.
pub fn run_case(ctx: &Context, shaders: &ShaderCompiler, path: &Path) -> Vec<CaseResult> {
    let case = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut out = Vec::new();
    for &technique in TECHNIQUES {
        for &classification in CLASSIFICATIONS {
            let set = vec![
                format!("technique={}", format!("{technique:?}").to_lowercase()),
                format!("classification={}", serde_name(classification)),
            ];
            let (status, error) = match file::load(path, &set) {
                Err(e) => (Status::NotApplicable(e.to_string()), None),
                Ok(scene) => match check_one(ctx, shaders, &scene) {
                    Ok(e) => (Status::Pass, Some(e)),
                    Err(m) => (Status::Fail(m), None),
                },
            };
            out.push(CaseResult { case: case.clone(), technique, classification, status, error });
        }
    }
    out
}

fn serde_name(c: Classification) -> &'static str {
    match c {
        Classification::Post => "post",
        Classification::Pre => "pre",
        Classification::Iso => "iso",
        Classification::MultiIso => "multi-iso",
    }
}

/// The matrix as Markdown: case x technique/classification, pass (worst RMSE), FAIL or n/a.
pub fn matrix(results: &[CaseResult]) -> String {
    let mut cols: Vec<(Technique, Classification)> = Vec::new();
    for r in results {
        if !cols.contains(&(r.technique, r.classification)) {
            cols.push((r.technique, r.classification));
        }
    }
    let mut s = String::from("| case |");
    for (t, c) in &cols {
        s.push_str(&format!(" {} {} |", format!("{t:?}").to_uppercase(), serde_name(*c)));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(cols.len()));
    s.push('\n');
    let mut cases: Vec<&str> = results.iter().map(|r| r.case.as_str()).collect();
    cases.dedup();
    for case in cases {
        s.push_str(&format!("| {case} |"));
        for (t, c) in &cols {
            let cell = results
                .iter()
                .find(|r| r.case == case && r.technique == *t && r.classification == *c)
                .map(|r| match (&r.status, &r.error) {
                    (Status::Pass, Some(e)) => format!("pass ({:.1e}, max {:.2})", e.rmse, e.max_abs),
                    (Status::Pass, None) => "pass".into(),
                    (Status::Fail(_), _) => "FAIL".into(),
                    (Status::NotApplicable(_), _) => "n/a".into(),
                })
                .unwrap_or_default();
            s.push_str(&format!(" {cell} |"));
        }
        s.push('\n');
    }
    s
}
