//! The hard-case corpus (assets/hard/): scenes that stress the numerics, each run against
//! every technique and classification that supports it, with these checks on every run:
//! - no NaN or Inf anywhere in the float target (before any conversion) or the reference;
//! - agreement with the f64 reference within the classification's tolerance;
//! - no validation error during the run;
//! - the frame terminates (IOS: one pass; IOM's pass cap joins with it);
//! - bit-identical output for identical input, frame to frame.
//!
//! A cell (case x technique x classification) is not applicable only when the case file
//! declares it so, and the scene's validation then refuses it with the declared key:
//!     # n/a accel.leaping: oop/* iom/* ios/post ios/pre ios/multi-iso
//! Any other failure, a case file that does not load included, fails the matrix, and so does
//! a declared cell that turns out valid. A case may widen a bound for one cell, with the
//! reason, which the matrix prints:
//!     # bound */pre rmse=0.04 pct=20: why these cells' error is what it is
//!     # bound oop/iso max=1.0 face: why
//! With `face` (OOP) the wider max holds only on "face pixels" (a slice sample within rounding
//! of a box face, see `face_pixels`) and the classification's own bound holds on every other
//! pixel, so a widened bound never hides a real miss elsewhere in the image.

use super::StudyError;
use crate::frame::{ImageError, RgbaImage, Tolerance};
use crate::fsio::FileError;
use crate::render::Renderer;
use crate::scene::camera::{intersect_box, SlicePlanes};
use crate::scene::{file, Classification, Prepared, Scene, Technique};
use crate::vk::{Context, ShaderCompiler};
use glam::DVec3;
use std::path::{Path, PathBuf};

/// The techniques with a builder, and every classification.
pub const TECHNIQUES: &[Technique] = &[Technique::Oop, Technique::Iom, Technique::Ios];
pub const CLASSIFICATIONS: &[Classification] = &[
    Classification::Post,
    Classification::Pre,
    Classification::Iso,
    Classification::MultiIso,
    Classification::Mip,
    Classification::Minip,
];

/// The bound of a technique and classification against the reference, over premultiplied
/// RGBA (RMSE and the share of pixels over 2/255, both over the frame and over the covered
/// pixels; max abs), and why it is what it is (printed under the matrix).
pub fn tolerance(t: Technique, c: Classification) -> (Tolerance, &'static str) {
    let oop = t == Technique::Oop;
    match c {
        // OOP's slices are polygons: a pixel centre on a silhouette edge is covered by the
        // rasteriser's rule, not by the reference's ray-box test, so a few edge pixels may take
        // or miss a whole slice.
        Classification::Post if oop => (
            Tolerance { rmse: 5e-3, max_abs: 0.25, pct_over: 2.0 },
            "a silhouette pixel may take or miss one whole slice (rasterised polygon vs exact ray-box; \
             measured max 0.19)",
        ),
        Classification::Post => (
            Tolerance { rmse: 2e-3, max_abs: 0.05, pct_over: 1.0 },
            "lit float32 vs f64 at the steps volumes' sharp plateau edges (measured RMSE 1.2e-3, max 0.04)",
        ),
        Classification::Pre => (
            Tolerance { rmse: 1e-2, max_abs: 0.4, pct_over: 5.0 },
            "the 256^2 table read bilinearly vs the exact slab integral (measured max 0.33, on the one-entry TF \
             spike, which declares its own RMSE and share); OOP adds silhouette slices (max 0.19)",
        ),
        // OOP: a silhouette pixel may take or miss its only slice sample, and a slice sample
        // on a box face (where a distance field's maximum lies) may be dropped by the
        // rasterised polygon; the extremum moves with it.
        Classification::Mip | Classification::Minip if oop => (
            Tolerance { rmse: 5e-3, max_abs: 0.25, pct_over: 2.0 },
            "a silhouette or box-face pixel may take or miss one slice sample, and the extremum with it \
             (rasterised polygon vs exact ray-box; measured max 0.11)",
        ),
        Classification::Mip | Classification::Minip => (
            Tolerance { rmse: 1e-3, max_abs: 0.02, pct_over: 0.5 },
            "the TF at a float32 extremum vs the f64 one, over the same samples (measured RMSE <= 1.5e-4)",
        ),
        Classification::Iso | Classification::MultiIso => (
            Tolerance { rmse: 1e-2, max_abs: 0.05, pct_over: 2.0 },
            "float32 vs f64 of the same hit (measured max 0.01); where OOP drops a slice sample on a box face \
             the case declares a face bound",
        ),
    }
}

/// A cell pattern of a case file's declarations: `oop/iso`, `*/multi-iso`, `ios/*`.
fn cell_matches(pattern: &str, t: Technique, c: Classification) -> bool {
    let (pt, pc) = pattern.split_once('/').unwrap_or((pattern, "*"));
    (pt == "*" || pt == technique_name(t)) && (pc == "*" || pc == serde_name(c))
}

fn technique_name(t: Technique) -> &'static str {
    match t {
        Technique::Oop => "oop",
        Technique::Iom => "iom",
        Technique::Ios => "ios",
    }
}

/// A case's own bounds for the cells matching `cell`, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct DeclaredBound {
    pub cell: String,
    pub max: Option<f64>,
    pub rmse: Option<f64>,
    pub pct: Option<f64>,
    /// The wider max holds on face pixels only, the class bound elsewhere (OOP).
    pub face: bool,
    pub reason: String,
}

impl DeclaredBound {
    fn over(&self, t: Tolerance) -> Tolerance {
        Tolerance {
            rmse: self.rmse.unwrap_or(t.rmse),
            max_abs: self.max.unwrap_or(t.max_abs),
            pct_over: self.pct.unwrap_or(t.pct_over),
        }
    }

    fn describe(&self) -> String {
        let mut v = Vec::new();
        if let Some(x) = self.rmse {
            v.push(format!("RMSE {x}"));
        }
        if let Some(x) = self.max {
            v.push(format!("max {x}{}", if self.face { " on face pixels only" } else { "" }));
        }
        if let Some(x) = self.pct {
            v.push(format!("{x}% over"));
        }
        v.join(", ")
    }
}

/// A case file's declarations (comment lines, which the scene parser ignores).
#[derive(Clone, Debug, Default)]
pub struct Declarations {
    /// `# n/a KEY: CELL...`: cells the scene's validation refuses, by KEY.
    pub not_applicable: Vec<(String, Vec<String>)>,
    /// `# bound CELL [rmse=X] [max=X] [pct=X] [face]: reason`: wider bounds for one cell
    /// pattern; with `face`, the max only for OOP's face pixels (see `face_pixels`).
    pub bounds: Vec<DeclaredBound>,
}

impl Declarations {
    /// The declarations of a case file's text; `origin` names the file in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, StudyError> {
        let mut d = Self::default();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            let bad = |problem: &'static str| StudyError::Declaration {
                origin: origin.to_string(),
                line: n + 1,
                problem,
                text: line.to_string(),
            };
            if let Some(rest) = line.strip_prefix("# n/a ") {
                let (key, cells) = rest.split_once(':').ok_or_else(|| bad("`# n/a KEY: CELL...`"))?;
                let cells: Vec<String> = cells.split_whitespace().map(str::to_string).collect();
                if key.trim().is_empty() || cells.is_empty() {
                    return Err(bad("`# n/a KEY: CELL...` needs a key and cells"));
                }
                d.not_applicable.push((key.trim().to_string(), cells));
            } else if let Some(rest) = line.strip_prefix("# bound ") {
                let (head, reason) = rest.split_once(':').ok_or_else(|| bad("`# bound CELL max=X: reason`"))?;
                let mut it = head.split_whitespace();
                let cell = it.next().ok_or_else(|| bad("no cell"))?.to_string();
                let mut b =
                    DeclaredBound { cell, max: None, rmse: None, pct: None, face: false, reason: String::new() };
                for tok in it {
                    let num = |p: &str| tok.strip_prefix(p).and_then(|v| v.parse::<f64>().ok());
                    match tok {
                        "face" => b.face = true,
                        _ if num("max=").is_some() => b.max = num("max="),
                        _ if num("rmse=").is_some() => b.rmse = num("rmse="),
                        _ if num("pct=").is_some() => b.pct = num("pct="),
                        _ => return Err(bad("expected rmse=X, max=X, pct=X or face")),
                    }
                }
                if b.face && b.max.is_none() {
                    return Err(bad("`face` widens max=X"));
                }
                if reason.trim().len() < 10 {
                    return Err(bad("a bound needs its reason"));
                }
                b.reason = reason.trim().to_string();
                d.bounds.push(b);
            }
        }
        Ok(d)
    }

    /// The key a declared not-applicable cell must be refused by.
    pub fn not_applicable_key(&self, t: Technique, c: Classification) -> Option<&str> {
        self.not_applicable
            .iter()
            .find(|(_, cells)| cells.iter().any(|p| cell_matches(p, t, c)))
            .map(|(k, _)| k.as_str())
    }

    pub fn bound(&self, t: Technique, c: Classification) -> Option<&DeclaredBound> {
        self.bounds.iter().find(|b| cell_matches(&b.cell, t, c))
    }

    /// How many of the technique x classification cells are declared not applicable.
    pub fn not_applicable_count(&self) -> usize {
        TECHNIQUES
            .iter()
            .flat_map(|&t| CLASSIFICATIONS.iter().map(move |&c| (t, c)))
            .filter(|&(t, c)| self.not_applicable_key(t, c).is_some())
            .count()
    }
}

/// OOP pixels whose ray has a slice sample within `eps` steps of a box face (the distance to
/// the face's plane, where the slice polygon is clipped): whether the rasterised, clipped
/// polygon covers that sample is decided by rounding, so the GPU may take or drop it where the
/// reference's exact box keeps it.
pub fn face_pixels(scene: &Scene, prep: &Prepared, eps: f64) -> Vec<bool> {
    let (w, h) = (scene.width(), scene.height());
    let frame = scene.camera.frame(w, h);
    let e = prep.field.box_extent();
    let half = DVec3::new(e[0], e[1], e[2]) * 0.5;
    let tol = eps * scene.step();
    let planes = SlicePlanes::new(&frame, half.length(), scene.step());
    let grown = half + DVec3::splat(tol);
    let mut out = Vec::with_capacity((w * h) as usize);
    for py in 0..h {
        for px in 0..w {
            let (o, d) = frame.ray(px, py, w, h);
            // Samples in the box grown by the tolerance, near one of its faces.
            let (t0, t1) = intersect_box(o, d, -grown, grown);
            let near = t1 > t0
                && planes.ray_hits(&frame, o, d, t0, t1).iter().any(|t| {
                    let p = o + d * *t;
                    (0..3).any(|k| (half[k] - p[k].abs()).abs() <= tol)
                });
            out.push(near);
        }
    }
    out
}

/// Slice samples this close to a box face (in steps) are rounding's to take or drop.
pub const FACE_EPS: f64 = 0.01;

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
    /// The case's own bound for this cell, when it declares one.
    pub declared_bound: Option<DeclaredBound>,
    /// With a `face` bound: the face pixels, and how many of them exceed the class max.
    pub face_pixels: Option<(usize, usize)>,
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

fn check_one(
    ctx: &Context,
    shaders: &ShaderCompiler,
    scene: &Scene,
    declared: Option<&DeclaredBound>,
) -> Result<(ImageError, Option<(usize, usize)>), StudyError> {
    let errors_before = ctx.messages().errors();
    let prep = Prepared::new(scene).map_err(|source| StudyError::PrepareStep { step: "prepare", source })?;
    let mut r =
        Renderer::new(ctx, shaders, scene, &prep).map_err(|source| StudyError::RenderStep { step: "build", source })?;
    let a = r.render(ctx, scene);
    let b = r.render(ctx, scene);
    r.destroy(ctx);
    let render = |source| StudyError::RenderStep { step: "render", source };
    let (a, b) = (a.map_err(render)?, b.map_err(render)?);
    if let Some(at) = a.image.first_non_finite() {
        return Err(StudyError::NonFinite { what: "the GPU float target", at });
    }
    let identical = a.image.data.iter().zip(&b.image.data).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits));
    if !identical {
        return Err(StudyError::NotDeterministic);
    }
    if let Some(why) = crate::reference::missing_twin(scene, &prep) {
        return Err(StudyError::NoTwin(why));
    }
    let r = crate::reference::render(scene, &prep);
    let reference = RgbaImage::from_f64(r.width, r.height, &r.rgba);
    if let Some(at) = reference.first_non_finite() {
        return Err(StudyError::NonFinite { what: "the reference", at });
    }
    let e = a.image.error(&reference, 2.0 / 255.0);
    let (class_tol, _) = tolerance(scene.technique, scene.classification);
    let mut faces = None;
    match declared {
        Some(d) if d.face => {
            if scene.technique != Technique::Oop {
                return Err(StudyError::FaceBoundNotOop);
            }
            // Face pixels: within the declared max. Every other pixel: the class bound (the
            // image with the face pixels taken from the reference).
            let face = face_pixels(scene, &prep, FACE_EPS);
            let mut rest = a.image.clone();
            let mut face_max: f64 = 0.0;
            let mut face_over = 0;
            for ((p, r), f) in rest.data.iter_mut().zip(&reference.data).zip(&face) {
                if *f {
                    let d = (0..4).map(|k| (p[k] as f64 - r[k] as f64).abs()).fold(0.0, f64::max);
                    face_max = face_max.max(d);
                    face_over += (d > class_tol.max_abs) as usize;
                    *p = *r;
                }
            }
            faces = Some((face.iter().filter(|f| **f).count(), face_over));
            let max = d.max.unwrap_or(class_tol.max_abs);
            if face_max > max {
                return Err(StudyError::FacePixels { face_max, max, error: e });
            }
            let e_rest = rest.error(&reference, 2.0 / 255.0);
            let rest_tol = Tolerance { max_abs: class_tol.max_abs, ..d.over(class_tol) };
            if let Some(violations) = rest_tol.violations(&e_rest) {
                let faces = face.iter().filter(|f| **f).count();
                return Err(StudyError::AwayFromFaces { faces, violations, error: e_rest });
            }
        }
        _ => {
            let tol = declared.map_or(class_tol, |d| d.over(class_tol));
            if let Some(violations) = tol.violations(&e) {
                return Err(StudyError::Tolerance { violations, error: e });
            }
        }
    }
    let new_errors = ctx.messages().errors() - errors_before;
    if new_errors > 0 {
        return Err(StudyError::Validation { count: new_errors });
    }
    Ok((e, faces))
}

/// Run one case file against every technique and classification. Only the cells the file
/// declares not applicable may be refused, and only by the declared key.
pub fn run_case(ctx: &Context, shaders: &ShaderCompiler, path: &Path) -> Vec<CaseResult> {
    let case = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let declared = std::fs::read_to_string(path)
        .map_err(|source| StudyError::File(FileError::Read { path: path.to_path_buf(), source }))
        .and_then(|t| Declarations::parse(&t, &path.display().to_string()));
    let mut out = Vec::new();
    for &technique in TECHNIQUES {
        for &classification in CLASSIFICATIONS {
            let set = vec![
                format!("technique={}", technique_name(technique)),
                format!("classification={}", serde_name(classification)),
            ];
            let mut declared_bound = None;
            let status = match &declared {
                Err(e) => Status::Fail(e.to_string()),
                Ok(d) => {
                    let na = d.not_applicable_key(technique, classification);
                    declared_bound = d.bound(technique, classification).cloned();
                    match (file::load(path, &set), na) {
                        (Err(e), Some(key)) if e.key.as_deref() == Some(key) => {
                            Status::NotApplicable(format!("{}: {}", key, e.message))
                        }
                        (Err(e), Some(key)) => {
                            Status::Fail(format!("declared n/a by {key}, but refused for another reason: {e}"))
                        }
                        (Err(e), None) => Status::Fail(format!("the scene does not load: {e}")),
                        (Ok(_), Some(key)) => {
                            Status::Fail(format!("declared n/a by {key}, but the scene is valid: run it"))
                        }
                        (Ok(scene), None) => match check_one(ctx, shaders, &scene, declared_bound.as_ref()) {
                            Ok((e, face_pixels)) => {
                                out.push(CaseResult {
                                    case: case.clone(),
                                    technique,
                                    classification,
                                    status: Status::Pass,
                                    error: Some(e),
                                    declared_bound,
                                    face_pixels,
                                });
                                continue;
                            }
                            Err(e) => Status::Fail(e.to_string()),
                        },
                    }
                }
            };
            out.push(CaseResult {
                case: case.clone(),
                technique,
                classification,
                status,
                error: None,
                declared_bound,
                face_pixels: None,
            });
        }
    }
    out
}

/// The cells a corpus must produce: every case x technique x classification, and how many of
/// them its files declare not applicable (a file that cannot be read declares none).
pub fn expected_cells(cases: &[PathBuf]) -> (usize, usize) {
    let total = cases.len() * TECHNIQUES.len() * CLASSIFICATIONS.len();
    let na = cases
        .iter()
        .filter_map(|p| std::fs::read_to_string(p).ok().map(|t| (p, t)))
        .filter_map(|(p, t)| Declarations::parse(&t, &p.display().to_string()).ok())
        .map(|d| d.not_applicable_count())
        .sum();
    (total, na)
}

fn serde_name(c: Classification) -> &'static str {
    match c {
        Classification::Post => "post",
        Classification::Pre => "pre",
        Classification::Iso => "iso",
        Classification::MultiIso => "multi-iso",
        Classification::Mip => "mip",
        Classification::Minip => "minip",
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
                    (Status::Pass, Some(e)) => format!(
                        "pass ({:.1e}, max {:.2}{})",
                        e.rmse,
                        e.max_abs,
                        if r.declared_bound.is_some() { " *" } else { "" }
                    ),
                    (Status::Pass, None) => "pass".into(),
                    (Status::Fail(_), _) => "FAIL".into(),
                    (Status::NotApplicable(_), _) => "n/a".into(),
                })
                .unwrap_or_default();
            s.push_str(&format!(" {cell} |"));
        }
        s.push('\n');
    }
    // Why each bound is what it is.
    s.push_str("\nBounds (RMSE and share over 2/255 over the frame and over the covered pixels; max abs):\n");
    for &c in CLASSIFICATIONS {
        // The techniques that share a bound, on one line.
        let mut groups: Vec<(Vec<&str>, String)> = Vec::new();
        for &t in TECHNIQUES.iter().filter(|&&t| cols.contains(&(t, c))) {
            let (tol, why) = tolerance(t, c);
            let text = format!("RMSE {}, max {}, {}% over: {why}", tol.rmse, tol.max_abs, tol.pct_over);
            let name = match t {
                Technique::Oop => "OOP",
                Technique::Iom => "IOM",
                Technique::Ios => "IOS",
            };
            match groups.iter_mut().find(|(_, x)| *x == text) {
                Some(g) => g.0.push(name),
                None => groups.push((vec![name], text)),
            }
        }
        for (names, text) in groups {
            s.push_str(&format!("- {} {}: {text}\n", names.join(", "), serde_name(c)));
        }
    }
    let mut seen = Vec::new();
    for r in results {
        if let Some(b) = &r.declared_bound {
            let key = (r.case.clone(), b.reason.clone());
            if !seen.contains(&key) {
                let faces = r
                    .face_pixels
                    .map(|(n, over)| format!(" [{n} face pixels, {over} of them over the class max]"))
                    .unwrap_or_default();
                s.push_str(&format!(
                    "- * {} {}: {} (declared by the case): {}{faces}\n",
                    r.case,
                    b.cell,
                    b.describe(),
                    b.reason
                ));
                seen.push(key);
            }
        }
    }
    let mut na: Vec<(String, usize, String)> = Vec::new();
    for r in results {
        if let Status::NotApplicable(why) = &r.status {
            match na.iter_mut().find(|(c, _, _)| *c == r.case) {
                Some(x) => x.1 += 1,
                None => na.push((r.case.clone(), 1, why.clone())),
            }
        }
    }
    let na: Vec<String> = na
        .into_iter()
        .map(|(case, n, why)| format!("- n/a {case}: {n} cells, refused as the case declares (e.g. {why})\n"))
        .collect();
    na.iter().for_each(|l| s.push_str(l));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declarations_parse_and_match_cells() {
        let d = Declarations::parse(
            "# a comment\n# n/a accel.leaping: oop/* iom/* ios/post\n# bound oop/iso max=1.0 face: a reason long enough\n\
             # bound */pre rmse=0.04 pct=20: another reason here\nsamples = 3\n",
            "t.toml",
        )
        .unwrap();
        assert_eq!(d.not_applicable_key(Technique::Oop, Classification::MultiIso), Some("accel.leaping"));
        assert_eq!(d.not_applicable_key(Technique::Ios, Classification::Post), Some("accel.leaping"));
        assert_eq!(d.not_applicable_key(Technique::Ios, Classification::Iso), None);
        assert_eq!(d.not_applicable_count(), 13);
        let b = d.bound(Technique::Oop, Classification::Iso).unwrap();
        assert_eq!((b.max, b.face, b.rmse), (Some(1.0), true, None));
        let b = d.bound(Technique::Iom, Classification::Pre).unwrap();
        assert_eq!((b.rmse, b.pct, b.max, b.face), (Some(0.04), Some(20.0), None, false));
        assert!(d.bound(Technique::Ios, Classification::Iso).is_none());
        // Malformed declarations are errors, never ignored: each names the file, the line, what
        // is wrong and the line as written.
        for (bad, problem) in [
            ("# n/a accel.leaping\n", "`# n/a KEY: CELL...`"),
            ("# n/a : oop/*\n", "`# n/a KEY: CELL...` needs a key and cells"),
            ("# bound oop/iso max=x: reason long enough\n", "expected rmse=X, max=X, pct=X or face"),
            ("# bound oop/iso max=1: short\n", "a bound needs its reason"),
            ("# bound oop/iso face: a reason long enough\n", "`face` widens max=X"),
            ("# bound oop/iso max=1 wide: a reason long enough\n", "expected rmse=X, max=X, pct=X or face"),
        ] {
            let e = Declarations::parse(&format!("samples = 3\n{bad}"), "t.toml").unwrap_err();
            assert!(
                matches!(&e, StudyError::Declaration { line: 2, problem: p, text, .. }
                    if *p == problem && text == bad.trim()),
                "{bad}: {e:?}"
            );
            assert_eq!(e.to_string(), format!("t.toml: line 2: {problem}: `{}`", bad.trim()));
        }
    }
}
