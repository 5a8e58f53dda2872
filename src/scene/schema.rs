//! The scene's schema below the top level: technique, classification and dataset
//! descriptions, viewport, light, the technique options and the accelerations, as a scene
//! file writes them (serde), with their defaults.

use super::*;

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
    /// Maximum intensity projection (Eq 2.21): the largest scalar over the ray's samples,
    /// coloured by the TF (its alpha uncorrected: one sample, nothing composited).
    Mip,
    /// Minimum intensity projection: Eq 2.21 with min, the smallest scalar, coloured alike.
    Minip,
}

impl Classification {
    /// Maximum or minimum intensity projection: the TF colours one extremum per ray.
    pub fn is_projection(self) -> bool {
        matches!(self, Classification::Mip | Classification::Minip)
    }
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
                } else if let Err(why) = super::validate::check_spacing(v.spacing) {
                    return Err(raw::LoadError {
                        file: self.path.clone().unwrap_or_default(),
                        field: "spacing",
                        message: format!("the header's voxel spacing {why} (override it with dataset.spacing)"),
                    });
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

/// How a lit pre-integrated slab is shaded (thesis Sect. 3.3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PreintLighting {
    /// The gradients of the slab's ends blended 50/50, lit once at the slab centre.
    Centre,
    /// Lum et al.'s front and back weighted lighting: each end lit with its own gradient,
    /// weighted by the back's share of the slab's opacity (a second table).
    Weighted,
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
    /// samples on the sample grid (Fig 3.9; to the first sample the free distance does not
    /// cover) and never past the surface.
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
    /// Empty-space leaping: "off" or "distance" (iso-surfaces with IOS or IOM, an effect's
    /// density with IOS).
    pub leaping: Leaping,
    pub leap_rule: LeapRule,
    /// Distance leaping through the thesis's precomputed 1D leap table (distance -> whole
    /// samples to leap, conservative) instead of in-shader arithmetic.
    pub leap_lut: bool,
    /// Voxels per edge of a leap cell: the distance texture holds, for each cell of
    /// leap_cell^3 voxels, the smallest distance of its voxels, and a sample reads the cell of
    /// its nearest voxel. 1, 2, 4 or 8. Default 2: with the texels in halves, a sixteenth of
    /// per-voxel float32's bytes, and on lavapipe the CT distance field took 0.64-0.79x the
    /// time (assets/evidence/where-the-time-goes.md, section 15); a leap is shorter by up to
    /// the cell's diagonal, never longer.
    pub leap_cell: u32,
    /// Transfer-function-driven skipping: "off" or "tf" (IOS, any classification; IOM, all
    /// but mip and minip).
    pub skipping: Skipping,
    /// Voxels per block edge of the skipping grid. Default 4: against 8 it took 0.83-0.99x
    /// the time on four volumes, lit composite and first-hit iso
    /// (assets/evidence/where-the-time-goes.md); 2 and 3 gained no more on three of them.
    pub skip_block: u32,
    /// Jittering (IOS): each pixel's ray starts a hashed fraction of a step in (the same hash
    /// in the reference), which turns the wood-grain rings of regular sampling into noise.
    pub jitter: bool,
}

impl Default for Accel {
    fn default() -> Self {
        Self {
            ert: 0.98,
            leaping: Leaping::Off,
            leap_rule: LeapRule::Max,
            leap_lut: false,
            leap_cell: 2,
            skipping: Skipping::Off,
            skip_block: 4,
            jitter: false,
        }
    }
}

/// How the volume is reconstructed between voxels (thesis Sect. 2.2): the filter every
/// volume read of every technique uses (glsl/lib/volume.glsl `reconstruct`, the reference's
/// `Setup::scalar`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reconstruction {
    /// The nearest voxel (Eq 2.3), a texel fetch.
    Nearest,
    /// Trilinear interpolation (Eq 2.4), the sampler's LINEAR filter.
    Trilinear,
    /// Mitchell-Netravali's BC cubic (Eq 2.5) over the 64-voxel neighbourhood, with
    /// `cubic_b` and `cubic_c`; B = 1, C = 0 (the cubic B-spline) from eight trilinear
    /// fetches (Sigg and Hadwiger, GPU Gems 2 ch. 20).
    Tricubic,
}

/// The memory order of the volume texture's axes (issue 21: what lavapipe rewards). The
/// image and every sample are the same in either; only the access pattern differs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VolumeLayout {
    /// `xyz` where the view's main axis is x or y, `zyx` where it is z, from the scene's
    /// camera when the renderer is built (a demo orbit keeps its renderer's layout until a
    /// change of another key rebuilds the renderer).
    Auto,
    /// The volume as stored: x fastest, z slowest. A ray marching along z steps a whole
    /// slice of texels per sample.
    Xyz,
    /// x and z exchanged in the texture: a ray marching along z walks along rows.
    Zyx,
}

/// The texel precision of the separate gradient texture (`gradient_storage = "separate"`),
/// apart from the scalar's `volume_precision`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GradientPrecision {
    /// The volume's precision, at most 16 bits: a float32 volume's normals in RGBA16 UNORM
    /// (a component off by at most 2^-16 after the remap), the scalar kept in float32
    /// (`Scene::gradient_texture_precision`).
    Auto,
    Unorm8,
    Unorm16,
    Float32,
}

/// Where a pre-computed gradient is stored (issue 21: fewer channels fetched per sample).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GradientStorage {
    /// `Separate` where only a ray's hit is lit (IOS first-hit iso, trilinear), `Interleaved`
    /// everywhere else: the choice measured faster, or about even, on each
    /// (`Scene::gradient_separate`).
    Auto,
    /// The thesis's layout (Sect. 3.4): the normal in RGB and the scalar in A of one texel,
    /// all four channels fetched at every sample.
    Interleaved,
    /// A single-channel scalar texture fetched at every sample and an RGBA gradient texture
    /// of the same precision fetched only where a sample is lit (the hit, for iso).
    Separate,
}

/// Where the lighting's gradient comes from (thesis Sect. 2.4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GradientEstimator {
    /// Pre-computed 6-neighbour central differences (Eq 2.9), stored in the volume's RGB.
    Central,
    /// Pre-computed 26-neighbour Sobel-weighted differences (Eq 2.10 with Sobel's 1-2-1
    /// weights), stored in the volume's RGB.
    Sobel,
    /// Central differences of the reconstruction in use, computed in the shader where a
    /// sample is lit (at the hit only for iso-surfaces): no gradient is stored, and the
    /// volume texture has the scalar channel only.
    OnTheFly,
}
