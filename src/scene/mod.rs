//! The scene: the single description of a frame. The GPU builders and the f64 reference
//! render it; a TOML scene file (see `file.rs` and assets/scenes/) fills it, and it prints
//! back fully resolved (`voltex render --print-scene`). The renderer builds exactly what a
//! scene names: shader variants, textures, tables and passes follow from it.

pub mod budget;
pub mod camera;
pub mod effects;
pub mod file;
pub mod inert;
pub mod keys;

use crate::classify::iso::{IsoSurface, IsoTables};
use crate::classify::preint::{self, PreTable};
use crate::classify::TransferFunction;
use crate::volume::raw::{self, Endian, RawSpec};
use crate::volume::texture::{Encoding, Precision};
use crate::volume::{gradient, synth, Field, Volume, VoxelType, Window};
pub use camera::{Camera, Projection};
pub use effects::EffectSpec;
pub use file::SceneError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Technique {
    /// Object-order proxy slices (thesis Sect. 3.4.1-3.4.4): not built yet.
    Oop,
    /// Image-order multi-pass ray casting (Sect. 3.4.5-3.4.8): not built yet.
    Iom,
    /// Image-order single-pass ray casting (Sect. 3.4.9-3.4.12).
    Ios,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Classification {
    /// Post-classification with a 1D TF, slice sampling (Fig 3.39).
    Post,
    /// Pre-integrated classification, slab sampling (Fig 3.40).
    Pre,
    /// The first sample at or above the iso-value, lit with deferred shading (Fig 3.41).
    Iso,
    /// Interpolated and multiple iso-surfaces, slab sampling (Fig 3.42, Eq 3.7).
    MultiIso,
}

/// Precision of a blend target, for the techniques that blend in hardware.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BlendPrecision {
    Rgba8,
    Rgba16f,
    Rgba32f,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DatasetKind {
    /// BuckyBall-like: 60 atoms of a truncated icosahedron (thesis: 32^3, 8 bit).
    Bucky,
    /// Hydrogen 3d_z2 orbital density (thesis AvsHydrogen: 64^3, 8 bit).
    Hydrogen,
    /// Signed distance to a sphere, float (thesis SphereDist: 256^3).
    SphereDist,
    /// A slab of small spheres as a distance field, float (thesis SphereMeso: 256x256x16).
    SphereMeso,
    /// A headerless file: `path`, `dims`, `type`, `endian`, `spacing`.
    Raw,
    /// Diagonal plateaus for hard cases: `dims`, `levels`, `type`, `offset`, `scale`.
    Steps,
    /// A volume file with a header: NIfTI-1 (.nii, .nii.gz) or NRRD (.nrrd, .nhdr), `path`.
    File,
}

/// `[dataset] distance = { threshold = 0.5, range = 32 }`: replace the (windowed) field by the
/// signed Euclidean distance to the region at or above `threshold`, in voxels of the finest
/// axis, positive outside, mapped to [0, 1] as d / (2 range) + 0.5 (so the surface is at
/// 0.5). A CTHeadDist-like field from a CT: threshold bone. Cached on disk by its inputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistanceOptions {
    pub threshold: f64,
    #[serde(default = "default_range")]
    pub range: f64,
}

fn default_range() -> f64 {
    32.0
}

/// `[dataset]`: a synthetic generator with its size, or a raw file with its loader options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetDesc {
    pub kind: DatasetKind,
    /// Edge length of a synthetic volume (bucky, hydrogen, sphere-dist).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size: Option<usize>,
    /// Dimensions of a raw file or of sphere-meso.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dims: Option<[usize; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    #[serde(rename = "type", skip_serializing_if = "Option::is_none")]
    pub voxel_type: Option<VoxelType>,
    pub endian: Endian,
    pub spacing: [f64; 3],
    /// Steps: number of plateaus (1: a constant volume).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levels: Option<u32>,
    /// Steps stored as f32: value = offset + scale * level.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Raw value window [lo, hi] mapped to [0, 1]; absent: the type range for u8/u16, the
    /// data range for i16/f32.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window: Option<[f64; 2]>,
    /// Map the windowed value v to 1 - v: turns a distance field (positive outside) into
    /// an inside-high field whose iso-surface `scalar >= iso` is the solid.
    pub invert: bool,
    /// Derive a distance field from the volume (applied before `invert`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<DistanceOptions>,
    /// Let an NRRD header name a detached data file outside its own folder.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub allow_external_data: bool,
}

impl Default for DatasetDesc {
    fn default() -> Self {
        Self {
            kind: DatasetKind::Hydrogen,
            size: None,
            dims: None,
            path: None,
            voxel_type: None,
            endian: Endian::Little,
            spacing: [1.0; 3],
            window: None,
            invert: false,
            distance: None,
            levels: None,
            offset: None,
            scale: None,
            allow_external_data: false,
        }
    }
}

impl DatasetDesc {
    pub fn synthetic(kind: DatasetKind, size: usize) -> Self {
        Self { kind, size: Some(size), ..Self::default() }
    }

    /// The thesis size of each synthetic dataset.
    pub fn default_size(kind: DatasetKind) -> usize {
        match kind {
            DatasetKind::Bucky => 32,
            DatasetKind::Hydrogen => 64,
            DatasetKind::SphereDist | DatasetKind::SphereMeso => 256,
            DatasetKind::Raw | DatasetKind::File => 0,
            DatasetKind::Steps => 32,
        }
    }

    /// Dimensions without loading anything (what `voltex check` reports).
    pub fn dims(&self) -> [usize; 3] {
        let n = self.size.unwrap_or(Self::default_size(self.kind));
        match self.kind {
            DatasetKind::SphereMeso => self.dims.unwrap_or([n, n, (n / 16).max(1)]),
            DatasetKind::Raw | DatasetKind::File => self.dims.unwrap_or([0; 3]),
            DatasetKind::Steps => self.dims.unwrap_or([n; 3]),
            _ => [n; 3],
        }
    }

    pub fn raw_spec(&self) -> Option<RawSpec> {
        Some(RawSpec { dims: self.dims?, ty: self.voxel_type?, endian: self.endian, spacing: self.spacing })
    }

    pub fn window(&self) -> Window {
        self.window.map(|w| Window::Range(w[0], w[1])).unwrap_or(Window::Auto)
    }

    pub fn load(&self) -> Result<Volume, raw::LoadError> {
        let [nx, ny, nz] = self.dims();
        let mut v = match self.kind {
            DatasetKind::Bucky => synth::bucky_ball(nx),
            DatasetKind::Hydrogen => synth::hydrogen(nx),
            DatasetKind::SphereDist => synth::sphere_dist(nx),
            DatasetKind::SphereMeso => synth::sphere_meso(nx, ny, nz),
            DatasetKind::Steps => synth::steps(
                [nx, ny, nz],
                self.levels.unwrap_or(4),
                self.voxel_type.unwrap_or(VoxelType::F32),
                self.offset.unwrap_or(0.0),
                self.scale.unwrap_or(1.0),
            ),
            DatasetKind::File => {
                let opts = crate::volume::io::LoadOptions { allow_external_data: self.allow_external_data };
                let mut v = crate::volume::io::load_file_with(&self.path.clone().unwrap_or_default(), opts)?;
                // A spacing given in the scene overrides the file's.
                if self.spacing != [1.0; 3] {
                    v.spacing = self.spacing;
                }
                return Ok(v);
            }
            DatasetKind::Raw => {
                let path = self.path.clone().unwrap_or_default();
                let spec = self.raw_spec().ok_or_else(|| raw::LoadError {
                    file: path.clone(),
                    field: "dataset",
                    message: "a raw dataset needs `dims` and `type`".into(),
                })?;
                return raw::load(&path, &spec);
            }
        };
        v.spacing = self.spacing;
        Ok(v)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Viewport {
    pub width: u32,
    pub height: u32,
}

impl Default for Viewport {
    fn default() -> Self {
        Self { width: 512, height: 512 }
    }
}

/// Blinn-Phong light and material of thesis Eq 3.9.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Light {
    /// Direction toward the light in view space (x right, y up, z toward the viewer).
    pub direction: [f64; 3],
    pub color: [f64; 3],
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    pub shininess: f64,
}

impl Default for Light {
    fn default() -> Self {
        Self {
            direction: [0.4, 0.5, 1.0],
            color: [1.0; 3],
            ambient: 0.25,
            diffuse: 0.75,
            specular: 0.35,
            shininess: 24.0,
        }
    }
}

/// How multi-iso finds the surface crossed in a slab.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MultiIsoLookup {
    /// Compare the slab's scalars with the sorted iso-values in the shader: exact, also
    /// for iso-values equal to voxel values.
    Exact,
    /// The thesis's 2D weight and colour tables (Fig 3.15), read with nearest filtering:
    /// a slab within half a table cell of an iso-value may be classified on its other side.
    Table,
}

/// How OOP keeps its view-aligned slices inside the volume (thesis Sect. 3.4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OopClip {
    /// Each slice clipped to the bounding box on the CPU, as a convex polygon.
    Cpu,
    /// Slices the size of the box's bounding sphere, clipped by six hardware clip planes
    /// (gl_ClipDistance).
    Planes,
    /// Oversized slices, no clipping: fragments outside the box are discarded in the
    /// fragment shader (the thesis's "no clipping" comparison).
    None,
}

/// How OOP segments an iso-surface (thesis Figs 3.25, 3.26).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OopIsoTest {
    /// Light only the samples at or above the iso-value; discard the rest (Fig 3.25).
    Discard,
    /// Light every sample, carry the scalar in alpha, discard below the iso-value: the
    /// alpha test, which Vulkan has not, as a fragment discard on alpha (Fig 3.26).
    Alpha,
}

/// `[oop]`: options of the object-order proxy-slice builder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OopOptions {
    pub clip: OopClip,
    pub iso_test: OopIsoTest,
}

impl Default for OopOptions {
    fn default() -> Self {
        Self { clip: OopClip::Cpu, iso_test: OopIsoTest::Discard }
    }
}

/// `[iom]`: options of the multi-pass ray caster (thesis Sect. 3.4.5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IomOptions {
    /// Samples per main pass, m (the thesis found about 8 best).
    pub steps: u32,
    /// Read the occlusion query (which stalls the CPU) every this many passes.
    pub query_every: u32,
    /// Skip the two ray set-up passes when the view has not changed since the last frame.
    pub reuse_setup: bool,
    /// How the frame stops once no ray is alive: "host" reads the occlusion query on the CPU
    /// every `query_every` passes (a stall each time); "conditional" records every pass up to
    /// the cap in one submission, each predicated on the previous main pass's live-ray count
    /// (VK_EXT_conditional_rendering), so the CPU never waits mid-frame.
    pub stop: IomStop,
    /// Sample order within a main pass for iso and multi-iso: "front-to-back" (stop at the
    /// first hit) or "back-to-front" (the thesis's Figs 3.37, 3.38: no branch out of the
    /// loop, the last hit recorded is the first along the ray).
    pub order: IomOrder,
}

impl Default for IomOptions {
    fn default() -> Self {
        Self { steps: 8, query_every: 1, reuse_setup: false, stop: IomStop::Host, order: IomOrder::FrontToBack }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IomOrder {
    FrontToBack,
    BackToFront,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IomStop {
    Host,
    Conditional,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Leaping {
    Off,
    /// Distance-field empty-space leaping for iso-surfaces (thesis Sect. 3.2.4): the
    /// Euclidean distance from each voxel to the iso-surface's voxels lets a ray skip whole
    /// samples, rounded down to the sample grid (Fig 3.9) and never past the surface.
    Distance,
}

/// Which of the thesis's step rules leaping uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LeapRule {
    /// Eq 3.3: the larger of the leap and the step.
    Max,
    /// Eq 3.4: leap only where the free distance exceeds one voxel, else step.
    Threshold,
}

/// Transfer-function-driven empty-space skipping (beyond the thesis, as VkVolume does).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Skipping {
    Off,
    /// A block grid of scalar ranges (`skip_block` voxels a side, CPU, per dataset); a
    /// compute shader marks the blocks the classification makes empty and builds their
    /// Chebyshev distance map; rays jump over the empty box around each sample, landing on
    /// the same sample grid (glsl/lib/skip.glsl).
    Tf,
}

/// `[accel]`: accelerations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Accel {
    /// Early ray termination: stop once accumulated opacity exceeds this (thesis: 0.98).
    /// 1.0 or more disables it.
    pub ert: f64,
    /// Empty-space leaping: "off" or "distance" (iso-surfaces with IOS).
    pub leaping: Leaping,
    pub leap_rule: LeapRule,
    /// Distance leaping through the thesis's precomputed 1D leap table (distance -> whole
    /// samples to leap, conservative) instead of in-shader arithmetic.
    pub leap_lut: bool,
    /// Transfer-function-driven skipping: "off" or "tf" (IOS, any classification).
    pub skipping: Skipping,
    /// Voxels per block edge of the skipping grid.
    pub skip_block: u32,
}

impl Default for Accel {
    fn default() -> Self {
        Self {
            ert: 0.98,
            leaping: Leaping::Off,
            leap_rule: LeapRule::Max,
            leap_lut: false,
            skipping: Skipping::Off,
            skip_block: 8,
        }
    }
}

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
            multi_iso: MultiIsoLookup::Exact,
            lighting: true,
            samples: 256,
            precision: BlendPrecision::Rgba32f,
            volume_precision: Precision::Unorm16,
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

fn invalid(key: &str, message: String) -> Invalid {
    Invalid { key: key.into(), message }
}

impl Scene {
    pub fn width(&self) -> u32 {
        self.viewport.width
    }
    pub fn height(&self) -> u32 {
        self.viewport.height
    }

    /// Whether the volume texture needs gradients: lit post-classification and iso-surfaces.
    pub fn needs_gradient(&self) -> bool {
        self.lighting || matches!(self.classification, Classification::Iso | Classification::MultiIso)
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
        Encoding { precision: self.volume_precision, gradient: self.needs_gradient() }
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
            _ => self.accel.ert,
        }
    }

    /// The leaping safety margin in world units: 1.5 voxel diagonals, covering the gap
    /// between the voxel mask and the trilinear iso-surface and the interpolation of the
    /// distance field.
    pub fn leap_margin(&self, field: &Field) -> f64 {
        let world = field.physical_extent().iter().copied().fold(0.0, f64::max);
        1.5 * (field.spacing.iter().map(|s| s * s).sum::<f64>()).sqrt() / world
    }

    /// World-space step between samples.
    pub fn step(&self) -> f64 {
        1.0 / self.samples.max(1) as f64
    }

    /// Upper bound on samples per ray: the longest chord of a unit-max box is sqrt(3).
    pub fn max_samples_per_ray(&self) -> u32 {
        (3f64.sqrt() * self.samples.max(1) as f64).ceil() as u32 + 2
    }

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
        if !(c.zoom > 0.0 && c.zoom.is_finite()) {
            return Err(invalid("camera.zoom", format!("{} must be positive", c.zoom)));
        }
        if !(c.fov_y > 0.0 && c.fov_y < 179.0) {
            return Err(invalid("camera.fov", format!("{} must be in (0, 179) degrees", c.fov_y)));
        }
        if !(c.distance > 0.0 && c.distance.is_finite()) {
            return Err(invalid("camera.distance", format!("{} must be positive", c.distance)));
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
        effects::validate(self)
    }

    fn validate_dataset(&self) -> Result<(), Invalid> {
        let d = &self.dataset;
        if d.spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(invalid("dataset.spacing", format!("{:?}: spacings must be finite and positive", d.spacing)));
        }
        if let Some(w) = d.window {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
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
                    if v.is_some_and(|v| !v.is_finite()) {
                        return Err(invalid(k, "must be finite".into()));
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
        if self.accel.leaping == Leaping::Distance
            && (self.technique != Technique::Ios || self.classification != Classification::Iso)
        {
            return Err(invalid(
                "accel.leaping",
                format!(
                    "distance leaping is for iso-surfaces ray cast by IOS, not {:?} with {:?}",
                    self.technique, self.classification
                )
                .to_lowercase(),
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
            if self.technique != Technique::Ios {
                return Err(invalid(
                    "accel.skipping",
                    format!("TF skipping is built for IOS ray casting, not {:?}", self.technique).to_lowercase(),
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

/// Everything the renderers derive from a scene on the CPU: the normalised field, its
/// gradient normals (only when the scene needs them) and the transfer function.
pub struct Prepared {
    pub volume_name: String,
    pub field: Field,
    pub normals: Option<Vec<[f32; 3]>>,
    pub tf: TransferFunction,
    /// Pre-integration table for the scene's step ratio (pre only).
    pub preint: Option<PreTable>,
    /// Iso weight and colour tables (multi-iso only).
    pub iso_tables: Option<IsoTables>,
    /// Leaping with `accel.leap_lut`: whole samples to leap for each of LEAP_LUT_SIZE
    /// distance bins over [0, LEAP_LUT_RANGE) world units.
    pub leap_lut: Option<Vec<f32>>,
    /// TF skipping: the block grid of scalar ranges (skipping only).
    pub blocks: Option<crate::volume::blocks::BlockGrid>,
    /// Distance-field leaping: world-space distance from each voxel centre to the nearest
    /// voxel at or above the iso-value (leaping only).
    pub leap_distance: Option<Vec<f32>>,
    /// The textures each of the scene's effects owns, built on the CPU (cached), in scene
    /// order: what the builders upload and the reference's twins sample.
    pub effect_textures: Vec<Vec<std::sync::Arc<effects::TextureData>>>,
}

impl Prepared {
    pub fn new(scene: &Scene) -> anyhow::Result<Self> {
        scene.validate().map_err(|e| anyhow::anyhow!("{}: {}", e.key, e.message))?;
        let (dims, ty) = budget::volume_shape(scene)?;
        budget::check(scene, dims, ty)?;
        let volume = scene.dataset.load()?;
        let mut field = volume.to_field(scene.dataset.window());
        if let Some(d) = &scene.dataset.distance {
            field.values = distance_field_cached(&scene.dataset, &field, d);
        }
        if scene.dataset.invert {
            field.values.iter_mut().for_each(|v| *v = 1.0 - *v);
        }
        Self::from_field(scene, volume.name, field)
    }

    /// Everything but the field again, for a scene over the same dataset as `self`: what the
    /// demo does when a control changes the classification, the TF or the sample count.
    pub fn rederive(&self, scene: &Scene) -> anyhow::Result<Self> {
        scene.validate().map_err(|e| anyhow::anyhow!("{}: {}", e.key, e.message))?;
        Self::from_field(scene, self.volume_name.clone(), self.field.clone())
    }

    fn from_field(scene: &Scene, volume_name: String, field: Field) -> anyhow::Result<Self> {
        let normals = scene.needs_gradient().then(|| gradient::normals(&field));
        let mut tf = TransferFunction::load(&scene.tf)?;
        tf.scale_opacity(scene.tf_opacity);
        let ratio = scene.step() / field.reference_step();
        let preint = (scene.classification == Classification::Pre)
            .then(|| PreTable::build(&tf, ratio, scene.preintegration, scene.preint_size as usize));
        let iso_tables = (scene.classification == Classification::MultiIso && scene.multi_iso == MultiIsoLookup::Table)
            .then(|| IsoTables::build(&scene.sorted_isos_f32(), crate::classify::tf::TF_SIZE));
        let leap_distance = (scene.accel.leaping == Leaping::Distance).then(|| {
            let iso = scene.iso as f32;
            let mask: Vec<bool> = field.values.iter().map(|v| *v >= iso).collect();
            let world = field.physical_extent().iter().copied().fold(0.0, f64::max);
            let mut bar = TransformProgress::new("leap distance", mask.len());
            crate::volume::distance::distance_to_with(&mask, field.dims, field.spacing, &mut |f| bar.set(f))
                .into_iter()
                .map(|d| (d as f64 / world).min(4.0) as f32)
                .collect()
        });
        let leap_lut =
            (scene.accel.leaping == Leaping::Distance && scene.accel.leap_lut).then(|| leap_table(scene, &field));
        let blocks = (scene.accel.skipping == Skipping::Tf)
            .then(|| crate::volume::blocks::BlockGrid::new(&field, scene.accel.skip_block as usize));
        let effect_textures = effects::active(scene).iter().map(effects::Active::build_textures).collect();
        Ok(Self {
            volume_name,
            field,
            normals,
            tf,
            preint,
            iso_tables,
            blocks,
            leap_distance,
            leap_lut,
            effect_textures,
        })
    }
}

/// Entries of the leap table (`accel.leap_lut`).
pub const LEAP_LUT_SIZE: usize = 4096;
/// The distances the leap table covers, world units (the leap distance field is clamped to
/// 4, see `Prepared::leap_distance`).
pub const LEAP_LUT_RANGE: f64 = 4.0;

/// The thesis's precomputed leap (Sect. 3.2.4): bin j covers distances
/// [j, j + 1) * RANGE / SIZE and holds the leap, in whole samples, of the bin's lower end
/// (a hair below it), so that a lookup never leaps further than the in-shader arithmetic of
/// glsl/ios.frag would for the same distance: the safety margin subtracted, rounded down to
/// the sample grid (Fig 3.9), Eq 3.3 or Eq 3.4, at least one sample.
fn leap_table(scene: &Scene, field: &Field) -> Vec<f32> {
    let margin = scene.leap_margin(field);
    let world = field.physical_extent().iter().copied().fold(0.0, f64::max);
    let voxel = field.spacing.iter().copied().fold(f64::INFINITY, f64::min) / world;
    let dt = scene.step();
    (0..LEAP_LUT_SIZE)
        .map(|j| {
            let d = (j as f64 * LEAP_LUT_RANGE / LEAP_LUT_SIZE as f64 - 1e-6).max(0.0);
            let free = d - margin;
            let k = (free / dt).floor();
            let leap = k > 1.0 && (scene.accel.leap_rule == LeapRule::Max || free > voxel);
            if leap {
                k as f32
            } else {
                1.0
            }
        })
        .collect()
}

/// The distance field of `DistanceOptions`, read from the on-disk cache when the same inputs
/// made it before (`$XDG_CACHE_HOME/voltex` or `~/.cache/voltex`, a NIfTI file named by a
/// hash of the dataset description, the field's size and the source file's length and
/// modification time).
fn distance_field_cached(desc: &DatasetDesc, field: &Field, opts: &DistanceOptions) -> Vec<f32> {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{desc:?}|{:?}|{:?}|v1", field.dims, field.spacing).hash(&mut h);
    if let Some(p) = &desc.path {
        if let Ok(m) = std::fs::metadata(p) {
            m.len().hash(&mut h);
            m.modified().ok().hash(&mut h);
        }
    }
    let dir = std::env::var_os("XDG_CACHE_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|d| std::path::PathBuf::from(d).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("voltex");
    let path = dir.join(format!("distance-{:016x}.nii", h.finish()));
    if let Ok(v) = crate::volume::io::load_nifti(&path) {
        if v.dims == field.dims {
            if let crate::volume::Voxels::F32(d) = v.voxels {
                return d;
            }
        }
    }
    let mask: Vec<bool> = field.values.iter().map(|v| *v as f64 >= opts.threshold).collect();
    let voxel = field.spacing.iter().copied().fold(f64::INFINITY, f64::min);
    let mut bar = TransformProgress::new("distance field", mask.len());
    let values: Vec<f32> =
        crate::volume::distance::signed_distance_with(&mask, field.dims, field.spacing, &mut |f| bar.set(f))
            .into_iter()
            .map(|d| ((d as f64 / voxel) / (2.0 * opts.range) + 0.5).clamp(0.0, 1.0) as f32)
            .collect();
    let vol = Volume {
        name: "distance".into(),
        dims: field.dims,
        spacing: field.spacing,
        voxels: crate::volume::Voxels::F32(values.clone()),
    };
    // The cache is an optimisation: failing to write it is not an error.
    let _ = std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&path, crate::volume::io::nifti_bytes(&vol)));
    values
}

/// A progress bar on stderr for distance transforms of volumes with at least 2^22 voxels
/// (seconds of work; smaller ones finish too fast to need one). Hidden when stderr is not a
/// terminal (indicatif's default).
struct TransformProgress(Option<indicatif::ProgressBar>);

impl TransformProgress {
    fn new(what: &str, voxels: usize) -> Self {
        Self((voxels >= 1 << 22).then(|| {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} {bar:30} {percent}% ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message(format!("{what}: exact Euclidean distance transform of {voxels} voxels"));
            bar
        }))
    }

    fn set(&mut self, fraction: f64) {
        if let Some(b) = &self.0 {
            b.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }
}

impl Drop for TransformProgress {
    fn drop(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}
