//! The scene: the single description of a frame that the GPU builders and the f64 reference
//! both render. (The TOML scene file that fills it arrives with the Scenes issue; the CLI
//! fills it from flags for now.)

pub mod camera;

use crate::classify::TransferFunction;
use crate::volume::raw::{self, RawSpec};
use crate::volume::texture::{Encoding, Precision};
use crate::volume::{gradient, synth, Field, Volume, Window};
pub use camera::{Camera, Projection};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// Image-order single-pass ray casting (thesis Sect. 3.4.9-3.4.12).
    Ios,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Classification {
    /// Post-classification with a 1D TF, slice sampling (Fig 3.39).
    Post,
    /// The first sample at or above the iso-value, lit with deferred shading (Fig 3.41).
    Iso,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Dataset {
    Bucky { size: usize },
    Hydrogen { size: usize },
    SphereDist { size: usize },
    SphereMeso { dims: [usize; 3] },
    Raw { path: PathBuf, spec: RawSpec },
}

impl Dataset {
    pub fn load(&self) -> Result<Volume, raw::LoadError> {
        Ok(match self {
            Dataset::Bucky { size } => synth::bucky_ball(*size),
            Dataset::Hydrogen { size } => synth::hydrogen(*size),
            Dataset::SphereDist { size } => synth::sphere_dist(*size),
            Dataset::SphereMeso { dims } => synth::sphere_meso(dims[0], dims[1], dims[2]),
            Dataset::Raw { path, spec } => raw::load(path, spec)?,
        })
    }
}

/// Blinn-Phong light and material of thesis Eq 3.9.
#[derive(Clone, Debug, PartialEq)]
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

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub dataset: Dataset,
    pub window: Window,
    pub technique: Technique,
    pub classification: Classification,
    /// TF preset name or .tf path (post-classification).
    pub tf: String,
    /// Iso-value in the normalised [0, 1] scalar range.
    pub iso: f64,
    pub iso_color: [f64; 3],
    pub lighting: bool,
    /// Samples across the volume's largest axis: the step is 1 / samples in world units.
    pub samples: u32,
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub light: Light,
    /// Early ray termination: stop once accumulated opacity exceeds this (thesis: 0.98).
    /// 1.0 or more disables it.
    pub ert: f64,
    pub volume_precision: Precision,
    pub background: [f64; 3],
}

impl Default for Scene {
    /// The embedded default: the hydrogen-like 64^3 dataset, IOS, lit post-classification.
    fn default() -> Self {
        Self {
            dataset: Dataset::Hydrogen { size: 64 },
            window: Window::Auto,
            technique: Technique::Ios,
            classification: Classification::Post,
            tf: "hydrogen".into(),
            iso: 0.5,
            iso_color: [0.9, 0.85, 0.7],
            lighting: true,
            samples: 256,
            width: 512,
            height: 512,
            camera: Camera {
                yaw: 30.0,
                pitch: 20.0,
                ..Camera::default()
            },
            light: Light::default(),
            ert: 0.98,
            volume_precision: Precision::Unorm16,
            background: [0.0; 3],
        }
    }
}

impl Scene {
    /// Whether the volume texture needs gradients: lit post-classification and iso-surfaces.
    pub fn needs_gradient(&self) -> bool {
        self.lighting || self.classification == Classification::Iso
    }

    pub fn encoding(&self) -> Encoding {
        Encoding {
            precision: self.volume_precision,
            gradient: self.needs_gradient(),
        }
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

    /// World-space step between samples.
    pub fn step(&self) -> f64 {
        1.0 / self.samples.max(1) as f64
    }

    /// Upper bound on samples per ray: the longest chord of a unit-max box is sqrt(3).
    pub fn max_samples_per_ray(&self) -> u32 {
        (3f64.sqrt() * self.samples.max(1) as f64).ceil() as u32 + 2
    }

    /// Check the values a user can get wrong; every message names the field and the fix.
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return Err(format!(
                "viewport {}x{}: width and height must be in 1..=8192",
                self.width, self.height
            ));
        }
        if self.samples == 0 || self.samples > 65536 {
            return Err(format!("samples = {}: must be in 1..=65536", self.samples));
        }
        if !(0.0..=1.0).contains(&self.iso) {
            return Err(format!(
                "iso = {}: the iso-value is a normalised scalar in [0, 1]",
                self.iso
            ));
        }
        if self.ert.is_nan() || self.ert <= 0.0 {
            return Err(format!(
                "ert = {}: the early-ray-termination threshold must be > 0 (>= 1 disables it)",
                self.ert
            ));
        }
        if !(self.camera.zoom > 0.0 && self.camera.zoom.is_finite()) {
            return Err(format!(
                "camera zoom = {}: must be positive",
                self.camera.zoom
            ));
        }
        if !(self.camera.fov_y > 0.0 && self.camera.fov_y < 179.0) {
            return Err(format!(
                "camera fov = {}: must be in (0, 179) degrees",
                self.camera.fov_y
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
}

impl Prepared {
    pub fn new(scene: &Scene) -> anyhow::Result<Self> {
        scene.validate().map_err(anyhow::Error::msg)?;
        let volume = scene.dataset.load()?;
        let field = volume.to_field(scene.window);
        let normals = scene.needs_gradient().then(|| gradient::normals(&field));
        let tf = TransferFunction::load(&scene.tf)?;
        Ok(Self {
            volume_name: volume.name,
            field,
            normals,
            tf,
        })
    }
}
