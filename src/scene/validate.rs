//! Scene validation: every value a user can get wrong, each error naming the key as the
//! user writes it and the fix.

use super::*;

/// The largest `camera.zoom`. Measured with `voltex render --compare` (64x64 and 256x256,
/// hydrogen and steps, yaw/pitch 0 and 33/21, post and iso): the GPU agrees with the f64
/// reference on every pixel up to zoom 2e7, and at 3e7 a quarter of the pixels are holes
/// (the view, 3e-8 world units high, is below float32's resolution of the unit box's
/// coordinates, about 6e-8). 1e5 leaves a factor of 300.
pub const MAX_ZOOM: f64 = 1e5;
/// The smallest perspective `camera.fov`, degrees. Measured as above: every pixel agrees down
/// to 1e-4 degrees; at 1e-5, 0.5% of the pixels disagree, at 1e-6, 3%. 1e-3 leaves a factor
/// of 100.
pub const MIN_FOV: f64 = 1e-3;
/// The smallest half-height, in world units, a perspective camera may show at the volume's
/// centre (fov, distance and zoom together): 100 times the measured failure at fov 1e-5
/// (2.3e-7), and what zoom 1e5 shows orthographically (9e-6).
pub const MIN_VIEW_HALF_HEIGHT: f64 = 1e-5;
const FLOAT32_VIEW: &str = "the GPU computes rays in float32, and a narrower view than this makes its \
     image disagree with the f64 reference (holes, shifted edges)";

/// The largest ratio of the largest to the smallest voxel spacing. Measured with
/// `voltex render --compare` on hydrogen 64^3 viewed along each axis: spacing [1e-4, 1, 1]
/// agrees on every pixel, [1e-6, 1, 1] disagrees on 68% of the covered pixels, [1e-8, 1, 1]
/// on all (the thin axis falls below float32's resolution of the unit box).
pub const MAX_SPACING_RATIO: f64 = 1e4;
/// Spacings are bounded so that dims x spacing neither overflows nor underflows in f64.
const SPACING_RANGE: (f64, f64) = (1e-30, 1e30);

/// Why a voxel spacing is refused (`check_spacing`): the message of the scene's `Invalid` or
/// the volume header's `LoadError`.
#[derive(Debug, thiserror::Error)]
pub enum SpacingError {
    #[error("{spacing:?}: each spacing must be in [{lo:e}, {hi:e}]", lo = SPACING_RANGE.0, hi = SPACING_RANGE.1)]
    Range { spacing: [f64; 3] },
    #[error(
        "{spacing:?}: the largest spacing is {ratio:.1e} times the smallest, more than {MAX_SPACING_RATIO:e}: \
         the thin axis falls below float32's resolution and the GPU image disagrees with the f64 reference"
    )]
    Ratio { spacing: [f64; 3], ratio: f64 },
}

/// The rule for voxel spacings, a scene's or a file header's: finite, positive, within
/// `SPACING_RANGE`, and anisotropic by at most `MAX_SPACING_RATIO`. The error says why.
pub fn check_spacing(spacing: [f64; 3]) -> Result<(), SpacingError> {
    let (lo, hi) = SPACING_RANGE;
    if spacing.iter().any(|s| !(s.is_finite() && *s >= lo && *s <= hi)) {
        return Err(SpacingError::Range { spacing });
    }
    let ratio = spacing.iter().copied().fold(0.0, f64::max) / spacing.iter().copied().fold(f64::INFINITY, f64::min);
    if ratio > MAX_SPACING_RATIO {
        return Err(SpacingError::Ratio { spacing, ratio });
    }
    Ok(())
}

impl Scene {
    /// Check every value a user can get wrong; each error names the key and the fix.
    pub fn validate(&self) -> Result<(), Invalid> {
        let v = &self.viewport;
        if v.width == 0 || v.width > 8192 {
            return Err(invalid("viewport.width", format!("{} is outside 1..=8192", v.width)));
        }
        if v.height == 0 || v.height > 8192 {
            return Err(invalid("viewport.height", format!("{} is outside 1..=8192", v.height)));
        }
        if self.samples == 0 || self.samples > 65536 {
            return Err(invalid("samples", format!("{} is outside 1..=65536", self.samples)));
        }
        if !(0.0..=64.0).contains(&self.tf_opacity) {
            return Err(invalid("tf_opacity", format!("{} is outside [0, 64]", self.tf_opacity)));
        }
        if !(0.0..=1.0).contains(&self.iso) {
            return Err(invalid("iso", format!("{} is outside [0, 1]: iso-values are normalised scalars", self.iso)));
        }
        for (key, c) in
            [("iso_color", self.iso_color), ("background", self.background), ("light.color", self.light.color)]
        {
            if c.iter().any(|x| !(0.0..=1.0).contains(x)) {
                return Err(invalid(key, format!("{c:?}: colour components must be in [0, 1]")));
            }
        }
        if self.accel.ert.is_nan() || self.accel.ert <= 0.0 {
            return Err(invalid("accel.ert", format!("{} must be > 0 (1 or more disables ERT)", self.accel.ert)));
        }
        let c = &self.camera;
        if let Some(t) = &c.template {
            if self.technique != Technique::Ios {
                return Err(invalid(
                    "camera.template",
                    "a template casts its rays from the intermediate surface (forward mapping, Sect. 5.1.1), which \
                     only IOS's per-pixel rays can; set technique = \"ios\""
                        .to_string(),
                ));
            }
            if t.centre.iter().any(|x| !(-2.0..=2.0).contains(x)) {
                return Err(invalid("camera.template.centre", format!("{:?} must lie in [-2, 2] per axis", t.centre)));
            }
        }
        if !(c.zoom > 0.0 && c.zoom <= MAX_ZOOM) {
            return Err(invalid("camera.zoom", format!("{:e} is outside (0, {MAX_ZOOM:e}]: {FLOAT32_VIEW}", c.zoom)));
        }
        if !(c.fov_y >= MIN_FOV && c.fov_y < 179.0) {
            return Err(invalid(
                "camera.fov",
                format!("{:e} is outside [{MIN_FOV:e}, 179) degrees: {FLOAT32_VIEW}", c.fov_y),
            ));
        }
        if !(c.distance > 0.0 && c.distance.is_finite()) {
            return Err(invalid("camera.distance", format!("{} must be positive", c.distance)));
        }
        if c.projection == camera::Projection::Perspective {
            // The half-height the perspective camera shows at the volume's centre.
            let tan = (c.fov_y.to_radians() / 2.0).tan();
            let half = tan * c.distance / c.zoom;
            if half < MIN_VIEW_HALF_HEIGHT {
                return Err(invalid(
                    "camera.zoom",
                    format!(
                        "{} with camera.fov = {} and camera.distance = {} shows {half:.1e} world units \
                         (half-height) at the volume's centre; zoom must be at most {:.3e} here: {FLOAT32_VIEW}",
                        c.zoom,
                        c.fov_y,
                        c.distance,
                        tan * c.distance / MIN_VIEW_HALF_HEIGHT
                    ),
                ));
            }
        }
        if !(c.yaw.is_finite() && c.pitch.is_finite()) {
            return Err(invalid("camera", "yaw and pitch must be finite".into()));
        }
        if c.pan.iter().any(|p| !(p.is_finite() && p.abs() <= 100.0)) {
            return Err(invalid("camera.pan", format!("{:?}: must be finite, within 100", c.pan)));
        }
        let l = &self.light;
        for (key, x) in [("light.ambient", l.ambient), ("light.diffuse", l.diffuse), ("light.specular", l.specular)] {
            if !(0.0..=4.0).contains(&x) {
                return Err(invalid(key, format!("{x} is outside [0, 4]")));
            }
        }
        if !(l.shininess >= 1.0 && l.shininess <= 1024.0) {
            return Err(invalid("light.shininess", format!("{} is outside [1, 1024]", l.shininess)));
        }
        if l.direction.iter().all(|x| *x == 0.0) || l.direction.iter().any(|x| !x.is_finite()) {
            return Err(invalid("light.direction", format!("{:?} must be a finite non-zero vector", l.direction)));
        }
        if !(self.time.is_finite() && self.time.abs() <= 1e6) {
            return Err(invalid("time", format!("{} must be finite, within 1e6 seconds", self.time)));
        }
        self.validate_dataset()?;
        self.validate_technique()?;
        self.validate_reconstruction()?;
        effects::validate(self)
    }

    /// The reconstruction filter and gradient estimator (thesis Sect. 2.2, 2.4.1).
    fn validate_reconstruction(&self) -> Result<(), Invalid> {
        for (key, x) in [("cubic_b", self.cubic_b), ("cubic_c", self.cubic_c)] {
            if !(0.0..=1.0).contains(&x) {
                return Err(invalid(
                    key,
                    format!(
                        "{x} is outside [0, 1]: Mitchell-Netravali's B and C (Eq 2.5) lie in the unit square \
                         (B = C = 1/3 their recommendation, B = 1, C = 0 the cubic B-spline, B = 0, C = 0.5 \
                         Catmull-Rom)"
                    ),
                ));
            }
        }
        if self.gradient_separate() && self.reconstruction != Reconstruction::Trilinear {
            return Err(invalid(
                "gradient_storage",
                format!(
                    "\"separate\" samples the gradient texture with the trilinear filter, and {:?} reconstructs \
                     the interleaved gradient with its own: use gradient_storage = \"interleaved\" or \
                     reconstruction = \"trilinear\"",
                    self.reconstruction
                )
                .to_lowercase(),
            ));
        }
        if self.reconstruction == Reconstruction::Tricubic {
            // The cubic's 4-voxel support (and its overshoot where C > 0) reaches past what the
            // block ranges and the voxel-mask distance field bound.
            let why = "the tricubic filter reads 4 voxels a side and can overshoot them, which the trilinear \
                       bounds of this acceleration do not cover, so it could skip visible samples";
            if self.accel.skipping == Skipping::Tf {
                return Err(invalid(
                    "accel.skipping",
                    format!("{why}: set accel.skipping = \"off\" or reconstruction = \"trilinear\""),
                ));
            }
            if self.accel.leaping == Leaping::Distance {
                return Err(invalid(
                    "accel.leaping",
                    format!("{why}: set accel.leaping = \"off\" or reconstruction = \"trilinear\""),
                ));
            }
        }
        Ok(())
    }

    fn validate_dataset(&self) -> Result<(), Invalid> {
        let d = &self.dataset;
        if let Err(why) = check_spacing(d.spacing) {
            return Err(invalid("dataset.spacing", why.to_string()));
        }
        if let Some(w) = d.window {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0] && (w[1] - w[0]).is_finite()) {
                return Err(invalid("dataset.window", format!("{w:?}: needs lo < hi")));
            }
        }
        if let Some(dist) = &d.distance {
            if !(0.0..=1.0).contains(&dist.threshold) {
                return Err(invalid(
                    "dataset.distance.threshold",
                    format!("{} is outside [0, 1] (a windowed scalar)", dist.threshold),
                ));
            }
            if !(dist.range > 0.0 && dist.range <= 4096.0) {
                return Err(invalid("dataset.distance.range", format!("{} must be in (0, 4096] voxels", dist.range)));
            }
        }
        match d.kind {
            DatasetKind::File => {
                if d.path.is_none() {
                    return Err(invalid("dataset.path", "a file dataset needs `path = \"volume.nii.gz\"`".into()));
                }
                if d.dims.is_some() || d.voxel_type.is_some() || d.size.is_some() {
                    return Err(invalid(
                        "dataset",
                        "a file dataset takes dims and type from its header; remove them".into(),
                    ));
                }
                return Ok(());
            }
            DatasetKind::Raw => {
                if d.path.is_none() {
                    return Err(invalid("dataset.path", "a raw dataset needs `path = \"file.raw\"`".into()));
                }
                if d.dims.is_none() {
                    return Err(invalid("dataset.dims", "a raw dataset needs `dims = [x, y, z]`".into()));
                }
                if d.voxel_type.is_none() {
                    return Err(invalid(
                        "dataset.type",
                        "a raw dataset needs `type = \"u8\" | \"u16\" | \"i16\" | \"f32\"`".into(),
                    ));
                }
                if d.size.is_some() {
                    return Err(invalid(
                        "dataset.size",
                        "`size` is for synthetic datasets; a raw one uses `dims`".into(),
                    ));
                }
            }
            kind => {
                if let Some(n) = d.size {
                    if !(2..=1024).contains(&n) {
                        return Err(invalid("dataset.size", format!("{n} is outside 2..=1024")));
                    }
                }
                if d.path.is_some() {
                    return Err(invalid("dataset.path", format!("`path` is for kind = \"raw\", not {kind:?}")));
                }
                if d.voxel_type.is_some() && kind != DatasetKind::Steps {
                    return Err(invalid("dataset.type", format!("`type` is for raw and steps datasets, not {kind:?}")));
                }
                if d.dims.is_some() && !matches!(kind, DatasetKind::SphereMeso | DatasetKind::Steps) {
                    return Err(invalid(
                        "dataset.dims",
                        "`dims` is for raw, steps and sphere-meso datasets; use `size`".into(),
                    ));
                }
                if (d.levels.is_some() || d.offset.is_some() || d.scale.is_some()) && kind != DatasetKind::Steps {
                    return Err(invalid("dataset", "`levels`, `offset` and `scale` are for kind = \"steps\"".into()));
                }
                if let Some(l) = d.levels {
                    if !(1..=1024).contains(&l) {
                        return Err(invalid("dataset.levels", format!("{l} is outside 1..=1024")));
                    }
                }
                for (k, v) in [("dataset.offset", d.offset), ("dataset.scale", d.scale)] {
                    if let Some(v) = v.filter(|v| !(v.is_finite() && v.abs() <= f32::MAX as f64 / 2.0)) {
                        return Err(invalid(
                            k,
                            format!(
                                "{v:e} is outside [-{m:e}, {m:e}]: steps are stored as float32 \
                                 (offset + scale * level, at most {:e})",
                                f32::MAX,
                                m = f32::MAX as f64 / 2.0
                            ),
                        ));
                    }
                }
                if d.voxel_type.unwrap_or(VoxelType::F32) == VoxelType::F32 {
                    let (offset, scale, levels) =
                        (d.offset.unwrap_or(0.0), d.scale.unwrap_or(1.0), d.levels.unwrap_or(4));
                    // The float32 values the generator stores for each level: they must stay
                    // distinct, or the plateaus merge (a constant volume renders empty).
                    let value = |l: u32| (offset + scale * l as f64 / (levels.max(2) - 1) as f64) as f32;
                    if levels > 1 && (1..levels).any(|l| value(l) == value(l - 1)) {
                        return Err(invalid(
                            "dataset.scale",
                            format!(
                                "{scale:e} over {levels} levels from offset {offset:e}: neighbouring levels \
                                 round to the same float32 (its precision is 1 part in 2^24); \
                                 use a larger |scale| or a smaller |offset|"
                            ),
                        ));
                    }
                }
            }
        }
        let dims = d.dims();
        if dims.contains(&0) || dims.iter().any(|&n| n > 4096) {
            return Err(invalid("dataset.dims", format!("{dims:?}: each axis must be in 1..=4096")));
        }
        Ok(())
    }

    /// MIP / MinIP (Eq 2.21): what stays exact. TF skipping on IOS does (a block that cannot
    /// beat the running extremum changes nothing); distance leaping does not, and the effect
    /// stages are not built for a projection.
    fn validate_projection(&self) -> Result<(), Invalid> {
        let c = format!("{:?}", self.classification).to_lowercase();
        if self.accel.leaping == Leaping::Distance {
            return Err(invalid(
                "accel.leaping",
                format!(
                    "{c} must consider every sample (Eq 2.21): distance leaping skips the space in front of a                      surface, where the ray's extremum may lie; set accel.leaping = \"off\" (on IOS,                      accel.skipping = \"tf\" skips only blocks that cannot beat the running extremum)"
                ),
            ));
        }
        if !self.effects.is_empty() {
            return Err(invalid(
                "effects[0]",
                format!(
                    "{c} colours one extremum per ray with the TF; the effect stages (position, density, albedo, \
                     normal, shade) are not built for a projection: remove the [[effects]] or use \
                     classification = \"post\""
                ),
            ));
        }
        Ok(())
    }

    fn validate_technique(&self) -> Result<(), Invalid> {
        match self.technique {
            Technique::Ios | Technique::Oop => {}
            Technique::Iom => {
                if !(1..=256).contains(&self.iom.steps) {
                    return Err(invalid("iom.steps", format!("{} is outside 1..=256", self.iom.steps)));
                }
                if !(1..=1024).contains(&self.iom.query_every) {
                    return Err(invalid("iom.query_every", format!("{} is outside 1..=1024", self.iom.query_every)));
                }
                if self.precision == BlendPrecision::Rgba8 {
                    return Err(invalid(
                        "precision",
                        "rgba8: IOM ping-pongs between float targets; use rgba16f (the thesis's) or rgba32f".into(),
                    ));
                }
            }
        }
        // Leaping is exact for a first-hit iso-surface, and for a post-classified density or
        // an iso-surface of a density that an effect declares zero below a level
        // (hypertexture's soft region, Sect. 4.3.6; displacement's region, Sect. 5.4).
        let leap_post = matches!(self.classification, Classification::Post | Classification::Iso)
            && effects::leap_level(self).is_some();
        if self.accel.leaping == Leaping::Distance && self.technique == Technique::Ios && !leap_post {
            if let Some(kind) = effects::density_effect(self) {
                return Err(invalid(
                    "accel.leaping",
                    format!(
                        "effect `{kind}` here has no level below which its density is 0 (a DMF that looks the \
                         volume up again at a displaced point, like melt or perlin-fire, or a classification other \
                         than post or iso), so leaping could skip visible samples: set accel.leaping = \"off\""
                    ),
                ));
            }
        }
        if self.classification.is_projection() {
            self.validate_projection()?;
        }
        // IOM leaps in its intermediate passes, culling a main pass whose samples are all free
        // (Sect. 3.4.7): exact for a first-hit iso-surface (src/render/iom.rs).
        let leap_ok = match self.technique {
            Technique::Ios => self.classification == Classification::Iso || leap_post,
            Technique::Iom => self.classification == Classification::Iso,
            Technique::Oop => false,
        };
        if self.accel.leaping == Leaping::Distance && !leap_ok {
            return Err(invalid(
                "accel.leaping",
                format!(
                    "distance leaping is for iso-surfaces (or an effect's density region, post-classified or \
                     iso) ray cast by IOS, or iso-surfaces ray cast by IOM, not {:?} with {:?}",
                    self.technique, self.classification
                )
                .to_lowercase(),
            ));
        }
        if self.accel.leaping == Leaping::Distance && ![1, 2, 4, 8].contains(&self.accel.leap_cell) {
            return Err(invalid(
                "accel.leap_cell",
                format!(
                    "{} is not 1, 2, 4 or 8 (voxels per edge of a leap cell): use 2, the default, or 1 for a \
                     distance a voxel",
                    self.accel.leap_cell
                ),
            ));
        }
        if self.iom.order == IomOrder::BackToFront
            && !matches!(self.classification, Classification::Iso | Classification::MultiIso)
        {
            return Err(invalid(
                "iom.order",
                format!(
                    "back-to-front order within a pass is the thesis's iso-surface variant (Figs 3.37, 3.38), not for {:?}",
                    self.classification
                )
                .to_lowercase(),
            ));
        }
        if self.accel.skipping == Skipping::Tf {
            if self.technique == Technique::Oop {
                return Err(invalid(
                    "accel.skipping",
                    "TF skipping is built for ray casting (IOS, IOM), not oop: use technique = \"ios\" or \"iom\", \
                     or accel.skipping = \"off\""
                        .into(),
                ));
            }
            if self.technique == Technique::Iom && self.classification.is_projection() {
                // IOM culls a pass only where it composites nothing; a MIP block is empty only
                // relative to the running extremum, which the intermediate pass does not test.
                return Err(invalid(
                    "accel.skipping",
                    format!(
                        "TF skipping on IOM culls passes of empty space, and {:?} has none (a block is skippable \
                         only against the running extremum): use technique = \"ios\" (which skips blocks that \
                         cannot beat it) or accel.skipping = \"off\"",
                        self.classification
                    )
                    .to_lowercase(),
                ));
            }
            if self.classification == Classification::MultiIso && self.multi_iso == MultiIsoLookup::Table {
                return Err(invalid(
                    "accel.skipping",
                    "the nearest-filtered iso tables report crossings a block's range excludes; \
                     use multi_iso = \"exact\" with TF skipping"
                        .into(),
                ));
            }
            if !(2..=64).contains(&self.accel.skip_block) {
                return Err(invalid("accel.skip_block", format!("{} is outside 2..=64", self.accel.skip_block)));
            }
        }
        if self.count_samples && self.technique != Technique::Ios {
            return Err(invalid(
                "count_samples",
                format!("samples per ray are counted by IOS, not {:?}", self.technique).to_lowercase(),
            ));
        }
        if !(2..=2048).contains(&self.preint_size) {
            return Err(invalid("preint_size", format!("{} is outside 2..=2048", self.preint_size)));
        }
        if self.classification == Classification::Pre
            && self.preintegration == preint::Builder::Brute
            && self.preint_size > preint::MAX_BRUTE_SIZE
        {
            let n = self.preint_size as usize;
            return Err(invalid(
                "preint_size",
                format!(
                    "{n} with preintegration = \"brute\" integrates {} entries numerically, about {:.0} s here \
                     (the measured rate); brute force is the reference, at most {} (about {:.0} s): use \
                     preintegration = \"engel\" or \"lum\" for a larger table",
                    n * n,
                    PreTable::brute_seconds(n),
                    preint::MAX_BRUTE_SIZE,
                    PreTable::brute_seconds(preint::MAX_BRUTE_SIZE as usize)
                ),
            ));
        }
        if self.classification == Classification::MultiIso && (self.isos.is_empty() || self.isos.len() > 8) {
            return Err(invalid(
                "isos",
                format!("multi-iso needs 1 to 8 `[[isos]]` entries, found {}", self.isos.len()),
            ));
        }
        for (k, s) in self.isos.iter().enumerate() {
            if !(0.0..=1.0).contains(&s.value) {
                return Err(invalid(&format!("isos[{k}].value"), format!("{} is outside [0, 1]", s.value)));
            }
            if !(0.0..=1.0).contains(&s.opacity) {
                return Err(invalid(&format!("isos[{k}].opacity"), format!("{} is outside [0, 1]", s.opacity)));
            }
            for c in [Some(s.front), s.back].into_iter().flatten() {
                if c.iter().any(|x| !(0.0..=1.0).contains(x)) {
                    return Err(invalid(&format!("isos[{k}]"), format!("{c:?}: colour components must be in [0, 1]")));
                }
            }
        }
        if self.technique == Technique::Ios && self.precision != BlendPrecision::Rgba32f {
            return Err(invalid(
                "precision",
                format!(
                    "{:?}: IOS blends in float32 inside the shader and has no blend-target choice; use \"rgba32f\" (the choice is OOP's)",
                    self.precision
                )
                .to_lowercase(),
            ));
        }
        Ok(())
    }
}
