//! The scene: the single description of a frame. The GPU builders and the f64 reference
//! render it; a TOML scene file (see `file.rs` and assets/scenes/) fills it, and it prints
//! back fully resolved (`voltex render --print-scene`). The renderer builds exactly what a
//! scene names: shader variants, textures, tables and passes follow from it.

pub mod budget;
pub mod camera;
mod distance_cache;
pub mod effects;
pub mod file;
pub mod inert;
pub mod keys;
mod prepare;
mod progress;
mod schema;
pub mod template;
pub mod timeline;
mod validate;

use crate::classify::iso::{IsoSurface, IsoTables};
use crate::classify::preint::{self, PreTable};
use crate::classify::TransferFunction;
use crate::volume::raw::{self, Endian, RawSpec};
use crate::volume::texture::{Axes, Encoding, Precision};
use crate::volume::{gradient, synth, Field, Volume, VoxelType, Window};
pub use camera::{Camera, Projection};
pub use effects::EffectSpec;
pub use file::SceneError;
pub use prepare::{leap_cells, PrepareError, Prepared, LEAP_LUT_RANGE, LEAP_LUT_SIZE};
pub use schema::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    pub technique: Technique,
    pub classification: Classification,
    /// TF preset name (bucky, hydrogen, ramp, spiky) or .tf path (post-classification).
    pub tf: String,
    /// Opacity scale of the TF: every entry's alpha is multiplied by it, clamped to 1.
    pub tf_opacity: f64,
    /// Iso-value in the normalised [0, 1] scalar range.
    pub iso: f64,
    pub iso_color: [f64; 3],
    /// Iso-surfaces of multi-iso classification: `[[isos]] value = 0.5`, `front = [r, g, b]`,
    /// `back = [r, g, b]` (optional), `opacity = 1.0` (optional). At most 8.
    pub isos: Vec<IsoSurface>,
    /// Pre-integration table builder: "brute" (f64 numerical integration of Eq 3.5),
    /// "engel" (closed form, Eq 3.6) or "lum" (sub-range integration, Eq 3.8).
    pub preintegration: preint::Builder,
    /// Pre-integration table size n (an n x n table; 256 matches the TF).
    pub preint_size: u32,
    /// Lit pre-integrated slabs: "centre" (one lighting at the slab centre) or "weighted"
    /// (Lum et al.'s front and back weighted lighting).
    pub preint_lighting: PreintLighting,
    /// Multi-iso crossing lookup: "exact" (in the shader) or "table" (thesis Fig 3.15).
    pub multi_iso: MultiIsoLookup,
    /// Blinn-Phong lighting of post-classified samples (iso-surfaces are always lit).
    pub lighting: bool,
    /// Samples across the volume's largest axis: the step is 1 / samples in world units.
    pub samples: u32,
    /// Blend target precision; IOS blends in float32 in the shader, so only rgba32f.
    pub precision: BlendPrecision,
    /// Volume texel precision: unorm8, unorm16 or float32.
    pub volume_precision: Precision,
    /// Reconstruction filter of every volume read: nearest, trilinear or tricubic (Sect. 2.2).
    pub reconstruction: Reconstruction,
    /// Mitchell-Netravali's B of the tricubic filter (Eq 2.5).
    pub cubic_b: f64,
    /// Mitchell-Netravali's C of the tricubic filter (Eq 2.5).
    pub cubic_c: f64,
    /// Gradient estimator: central, sobel (both pre-computed) or on-the-fly (Sect. 2.4.1).
    pub gradient: GradientEstimator,
    /// Where a pre-computed gradient lives: interleaved with the scalar (RGBA), in its own
    /// texture fetched only where a sample is lit, or auto (`Scene::gradient_separate`).
    pub gradient_storage: GradientStorage,
    /// Texel precision of the separate gradient texture: auto (the volume's, at most 16
    /// bits), unorm8, unorm16 or float32 (`Scene::gradient_texture_precision`).
    pub gradient_precision: GradientPrecision,
    /// Memory order of the volume texture's axes: auto (from the camera), xyz or zyx.
    pub volume_layout: VolumeLayout,
    /// IOS: also count the samples each ray evaluates (thesis Fig 3.11), read back with the
    /// image (`voltex render --samples-out`; the study's work counter).
    pub count_samples: bool,
    /// Background colour the PNG is composited over.
    pub background: [f64; 3],
    pub dataset: DatasetDesc,
    pub viewport: Viewport,
    pub camera: Camera,
    pub light: Light,
    pub accel: Accel,
    pub oop: OopOptions,
    pub iom: IomOptions,
    pub effects: Vec<EffectSpec>,
    /// Scene time in seconds: every effect stage reads it (animation, 4D noise).
    pub time: f64,
}

impl Default for Scene {
    /// The embedded default (assets/scenes/default.toml): hydrogen 64^3, IOS, lit post.
    fn default() -> Self {
        Self {
            technique: Technique::Ios,
            classification: Classification::Post,
            tf: "hydrogen".into(),
            tf_opacity: 1.0,
            iso: 0.5,
            iso_color: [0.9, 0.85, 0.7],
            isos: Vec::new(),
            preintegration: preint::Builder::Lum,
            preint_size: 256,
            preint_lighting: PreintLighting::Centre,
            multi_iso: MultiIsoLookup::Exact,
            lighting: true,
            samples: 256,
            precision: BlendPrecision::Rgba32f,
            volume_precision: Precision::Unorm16,
            reconstruction: Reconstruction::Trilinear,
            cubic_b: 1.0 / 3.0,
            cubic_c: 1.0 / 3.0,
            gradient: GradientEstimator::Central,
            gradient_storage: GradientStorage::Auto,
            gradient_precision: GradientPrecision::Auto,
            volume_layout: VolumeLayout::Auto,
            count_samples: false,
            background: [0.0; 3],
            dataset: DatasetDesc::synthetic(DatasetKind::Hydrogen, 64),
            viewport: Viewport::default(),
            camera: Camera { yaw: 30.0, pitch: 20.0, ..Camera::default() },
            light: Light::default(),
            accel: Accel::default(),
            oop: OopOptions::default(),
            iom: IomOptions::default(),
            effects: Vec::new(),
            time: 0.0,
        }
    }
}

/// A scene value outside its range: the key path and what to do.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    pub key: String,
    pub message: String,
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

impl std::error::Error for Invalid {}

fn invalid(key: &str, message: String) -> Invalid {
    Invalid { key: key.into(), message }
}

impl Scene {
    /// Whether lit pre-integrated slabs take Lum's front and back weighted lighting (and its
    /// table).
    pub fn preint_weighted(&self) -> bool {
        self.classification == Classification::Pre && self.lighting && self.preint_lighting == PreintLighting::Weighted
    }

    pub fn width(&self) -> u32 {
        self.viewport.width
    }
    pub fn height(&self) -> u32 {
        self.viewport.height
    }

    /// Whether the volume texture needs gradients: lit post-classification and iso-surfaces
    /// (MIP / MinIP are never lit: `lighting` is inert there).
    pub fn needs_gradient(&self) -> bool {
        (self.lighting && !self.classification.is_projection())
            || matches!(self.classification, Classification::Iso | Classification::MultiIso)
            || effects::needs_gradient(self)
    }

    /// The iso-surfaces with their values rounded to float32, as the GPU and its tables
    /// hold them: an iso-value equal to a voxel value then compares equal everywhere.
    pub fn sorted_isos_f32(&self) -> Vec<IsoSurface> {
        let mut v = self.sorted_isos();
        v.iter_mut().for_each(|s| s.value = s.value as f32 as f64);
        v
    }

    /// The multi-iso surfaces in ascending value order.
    pub fn sorted_isos(&self) -> Vec<IsoSurface> {
        let mut v = self.isos.clone();
        v.sort_by(|a, b| a.value.total_cmp(&b.value));
        v
    }

    pub fn encoding(&self) -> Encoding {
        Encoding {
            precision: self.volume_precision,
            gradient: self.stores_gradient() && !self.gradient_separate(),
            axes: self.volume_axes(),
        }
    }

    /// The volume texture's axis order `volume_layout` resolves to. Auto: x and z exchanged
    /// where the camera looks mainly along z, so that rays walk along texel rows rather than
    /// from slice to slice (measured on lavapipe: a march along z took 1.3-1.6x the time of
    /// one along x or y; assets/evidence/where-the-time-goes.md). A template camera keeps xyz.
    pub fn volume_axes(&self) -> Axes {
        match self.volume_layout {
            VolumeLayout::Xyz => Axes::Xyz,
            VolumeLayout::Zyx => Axes::Zyx,
            VolumeLayout::Auto if self.camera.template.is_some() => Axes::Xyz,
            VolumeLayout::Auto => {
                let f = self.camera.frame(self.width(), self.height()).forward;
                if f.z.abs() > f.x.abs().max(f.y.abs()) {
                    Axes::Zyx
                } else {
                    Axes::Xyz
                }
            }
        }
    }

    /// Whether the pre-computed gradient has a texture of its own (`gradient_storage =
    /// "separate"`): the volume texture is then the scalar alone. Auto: separate for IOS
    /// first-hit iso with the trilinear filter, where only a ray's hit is lit and every other
    /// sample needs the scalar alone; on lavapipe that took 0.72-0.74x the time on the peers
    /// volume, 0.62-0.87x on the CT bone and 0.56-0.90x on SphereDist, with identical images
    /// (with skipping, where a ray fetches few samples: 0.90-1.25x; on the float32 CT distance
    /// field plain 0.95-1.37x, median 1.02, and leaping 0.91-1.07x). Interleaved elsewhere:
    /// IOM and OOP iso took 1.05-1.50x with separate, multi-iso 1.08-1.21x, and a lit
    /// composite, whose every visible sample is lit, 1.32-1.36x
    /// (assets/evidence/where-the-time-goes.md, section 16).
    pub fn gradient_separate(&self) -> bool {
        self.stores_gradient()
            && match self.gradient_storage {
                GradientStorage::Separate => true,
                GradientStorage::Interleaved => false,
                GradientStorage::Auto => {
                    self.technique == Technique::Ios
                        && self.classification == Classification::Iso
                        && self.reconstruction == Reconstruction::Trilinear
                }
            }
    }

    /// The separate gradient texture's texel precision (`gradient_precision`): auto takes the
    /// volume's precision but stores a float32 volume's normals in 16-bit UNORM, whose error
    /// (a component off by at most 2^-16) is far below what a colour channel shows, and the
    /// texture takes half the memory (no time saving is claimed: evidence section 20).
    pub fn gradient_texture_precision(&self) -> Precision {
        match self.gradient_precision {
            GradientPrecision::Auto if self.volume_precision == Precision::Float32 => Precision::Unorm16,
            GradientPrecision::Auto => self.volume_precision,
            GradientPrecision::Unorm8 => Precision::Unorm8,
            GradientPrecision::Unorm16 => Precision::Unorm16,
            GradientPrecision::Float32 => Precision::Float32,
        }
    }

    /// `gradient_storage` as resolved for this scene (auto never comes out): for a scene that
    /// is changed into another technique or classification but must keep this one's textures
    /// (the study's fetch ceiling and converged reference).
    pub fn resolved_gradient_storage(&self) -> GradientStorage {
        if self.gradient_separate() {
            GradientStorage::Separate
        } else {
            GradientStorage::Interleaved
        }
    }

    /// Whether the volume texture stores the gradient: the scene needs one and it is
    /// pre-computed (central or sobel), not computed on the fly in the shader.
    pub fn stores_gradient(&self) -> bool {
        self.needs_gradient() && self.gradient != GradientEstimator::OnTheFly
    }

    /// Whether the shader computes the gradient from the reconstruction (no gradient texture).
    pub fn gradient_on_the_fly(&self) -> bool {
        self.needs_gradient() && self.gradient == GradientEstimator::OnTheFly
    }

    /// The tricubic filter is the cubic B-spline (B = 1, C = 0), which the shader evaluates
    /// from eight trilinear fetches instead of 64 texel fetches.
    pub fn cubic_is_bspline(&self) -> bool {
        self.cubic_b == 1.0 && self.cubic_c == 0.0
    }

    /// Length below which an interpolated gradient normal counts as zero (then the view
    /// vector is the normal). A zero normal stored in 8-bit UNORM decodes to length 0.007,
    /// so the threshold follows the volume precision.
    pub fn normal_epsilon(&self) -> f64 {
        match self.volume_precision {
            Precision::Unorm8 => 0.02,
            Precision::Unorm16 | Precision::Float32 => 1e-3,
        }
    }

    /// The ERT threshold the technique honours: OOP composites back to front in
    /// fixed-function blending and cannot terminate (thesis Table 3.5).
    pub fn effective_ert(&self) -> f64 {
        match self.technique {
            Technique::Oop => f64::INFINITY,
            // A projection accumulates no opacity, and every sample may hold the extremum.
            _ if self.classification.is_projection() => f64::INFINITY,
            _ => self.accel.ert,
        }
    }

    /// The scalar level distance leaping leaps toward: the iso-value, or for a density from
    /// an effect (post-classified, or an iso-surface of it: displacement mapping, Sect. 5.4)
    /// the stored scalar at or below which that density is 0 (`EffectDef::leap_level`); None
    /// where an effect's density has no such level.
    pub fn leap_level(&self) -> Option<f64> {
        match self.classification {
            Classification::Iso if effects::density_effect(self).is_some() => effects::leap_level(self),
            Classification::Iso => Some(self.iso),
            Classification::Post => effects::leap_level(self),
            _ => None,
        }
    }

    /// The leaping safety margin in world units: 1.5 voxel diagonals. The leap reads a lower
    /// bound of the distance at the voxel nearest to the sample (its leap cell's smallest, in
    /// a half rounded down: glsl/lib/leap.glsl leap_distance), whose centre is at most half a
    /// diagonal from it; a point of the trilinear iso-surface lies in a cell with a corner in
    /// the voxel mask, at most a diagonal from that corner. The distance to the nearest mask
    /// voxel is 1-Lipschitz, so the sample is at least the stored value less 1.5 diagonals
    /// from the surface.
    pub fn leap_margin(&self, field: &Field) -> f64 {
        let world = field.physical_extent().iter().copied().fold(0.0, f64::max);
        1.5 * (field.spacing.iter().map(|s| s * s).sum::<f64>()).sqrt() / world
    }

    /// The samples a free distance covers (glsl/lib/leap.glsl leap_at, the leap table and the
    /// reference share this rule): `f` is the free distance in steps, and the samples
    /// i .. i + k - 1 lie closer than it for k = ceil(f), less a guard for the shader's f32
    /// arithmetic of 1e-4 steps and a millionth of f (the f32 error of f grows with it: the
    /// stored distance, the reciprocal step and the product each round by 6e-8 relative).
    /// A result below 1 means that no sample is known free.
    pub fn leap_ceil(f: f64) -> f64 {
        (f * (1.0 - 1e-6) - 1e-4).ceil()
    }

    /// World-space step between samples.
    pub fn step(&self) -> f64 {
        1.0 / self.samples.max(1) as f64
    }

    /// Upper bound on samples per ray: the longest chord of a unit-max box is sqrt(3).
    pub fn max_samples_per_ray(&self) -> u32 {
        (3f64.sqrt() * self.samples.max(1) as f64).ceil() as u32 + 2
    }
}
