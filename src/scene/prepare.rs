//! CPU preparation: everything the renderers derive from a scene before a device sees it
//! (the normalised field, gradients, the TF, the classification's tables, the leap and skip
//! structures, the effects' textures).

use super::distance_cache::distance_field_cached;
use super::progress::TransformProgress;
use super::*;

/// Why a scene could not be prepared: the errors of the layers below, each already naming
/// the file or key and the fix.
#[derive(Debug, thiserror::Error)]
pub enum PrepareError {
    #[error(transparent)]
    Invalid(#[from] Invalid),
    #[error(transparent)]
    Load(#[from] raw::LoadError),
    #[error(transparent)]
    Budget(#[from] super::budget::OverBudget),
    #[error(transparent)]
    Tf(#[from] crate::classify::tf::TfError),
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
    /// Lum's weighted lighting of lit pre-integrated slabs: the back's share of each slab's
    /// opacity, n x n like the table (`preint::back_share_table`).
    pub preint_weights: Option<Vec<f32>>,
    /// Iso weight and colour tables (multi-iso only).
    pub iso_tables: Option<IsoTables>,
    /// Leaping with `accel.leap_lut`: whole samples to leap for each of LEAP_LUT_SIZE
    /// distance bins over [0, LEAP_LUT_RANGE) world units.
    pub leap_lut: Option<Vec<f32>>,
    /// TF skipping: the block grid of scalar ranges (skipping only).
    pub blocks: Option<crate::volume::blocks::BlockGrid>,
    /// Distance-field leaping: world-space distance from each voxel centre to the nearest
    /// voxel at or above the iso-value, each voxel holding the smallest of its leap cell's
    /// (`accel.leap_cell`, `leap_cells`), rounded down to a float16 as the GPU's texture holds
    /// it (leaping only).
    pub leap_distance: Option<Vec<f32>>,
    /// The textures each of the scene's effects owns, built on the CPU (cached), in scene
    /// order: what the builders upload and the reference's twins sample.
    pub effect_textures: Vec<Vec<std::sync::Arc<effects::TextureData>>>,
    /// This preparation's number, never given twice in a process (`id`).
    id: u64,
}

impl Prepared {
    pub fn new(scene: &Scene) -> Result<Self, PrepareError> {
        scene.validate()?;
        let (dims, ty) = budget::volume_shape(scene)?;
        budget::check(scene, dims, ty)?;
        let volume = scene.dataset.load()?;
        let mut field = volume.to_field(scene.dataset.window());
        check_finite(scene, &field, "the normalised field (volume -> [0, 1] through dataset.window)")?;
        if let Some(d) = &scene.dataset.distance {
            field.values = distance_field_cached(&scene.dataset, &field, d);
            check_finite(scene, &field, "the distance field (dataset.distance)")?;
        }
        if scene.dataset.invert {
            field.values.iter_mut().for_each(|v| *v = 1.0 - *v);
        }
        Self::from_field(scene, volume.name, field)
    }

    /// Everything but the field again, for a scene over the same dataset as `self`: what the
    /// demo does when a control changes the classification, the TF or the sample count.
    pub fn rederive(&self, scene: &Scene) -> Result<Self, PrepareError> {
        scene.validate()?;
        Self::from_field(scene, self.volume_name.clone(), self.field.clone())
    }

    /// The TF and the tables built from it again, from the TF `base` (before the scene's
    /// opacity scale and the effects' changes), everything else kept: what the demo's TF
    /// editor does, followed by `Renderer::update_tf`.
    pub fn with_tf(&mut self, scene: &Scene, base: TransferFunction) -> Result<(), PrepareError> {
        let tf = classified_tf(scene, base)?;
        let ratio = scene.step() / self.field.reference_step();
        self.preint = (scene.classification == Classification::Pre)
            .then(|| PreTable::build(&tf, ratio, scene.preintegration, scene.preint_size as usize));
        self.preint_weights = scene
            .preint_weighted()
            .then(|| crate::classify::preint::back_share_table(&tf, ratio, scene.preint_size as usize));
        self.tf = tf;
        Ok(())
    }

    fn from_field(scene: &Scene, volume_name: String, field: Field) -> Result<Self, PrepareError> {
        let normals = scene.stores_gradient().then(|| match scene.gradient {
            GradientEstimator::Sobel => gradient::normals_sobel(&field),
            _ => gradient::normals(&field),
        });
        let tf = classified_tf(scene, TransferFunction::load(&scene.tf)?)?;
        let ratio = scene.step() / field.reference_step();
        let preint = (scene.classification == Classification::Pre)
            .then(|| PreTable::build(&tf, ratio, scene.preintegration, scene.preint_size as usize));
        let preint_weights = scene
            .preint_weighted()
            .then(|| crate::classify::preint::back_share_table(&tf, ratio, scene.preint_size as usize));
        let iso_tables = (scene.classification == Classification::MultiIso && scene.multi_iso == MultiIsoLookup::Table)
            .then(|| IsoTables::build(&scene.sorted_isos_f32(), crate::classify::tf::TF_SIZE));
        let leap_level = scene.leap_level();
        let leap_distance = (scene.accel.leaping == Leaping::Distance).then(|| {
            let level = leap_level.unwrap_or(scene.iso) as f32;
            // The GPU tests its hits on texels quantised to volume_precision: a voxel just
            // below the level may round up to it, so it joins the mask too.
            let p = scene.encoding().precision;
            let mask: Vec<bool> =
                field.values.iter().map(|&v| v >= level || crate::volume::texture::quantize(v, p) >= level).collect();
            let world = field.physical_extent().iter().copied().fold(0.0, f64::max);
            let mut bar = TransformProgress::new("leap distance", mask.len());
            let d: Vec<f32> =
                crate::volume::distance::distance_to_with(&mask, field.dims, field.spacing, &mut |f| bar.set(f))
                    .into_iter()
                    .map(|d| (d as f64 / world).min(4.0) as f32)
                    .collect();
            // Halves rounded down, as the GPU's R16_SFLOAT texture holds them (never longer).
            leap_cells(&d, field.dims, scene.accel.leap_cell as usize)
                .into_iter()
                .map(crate::volume::texture::f16_down)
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
            preint_weights,
            iso_tables,
            blocks,
            leap_distance,
            leap_lut,
            effect_textures,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        })
    }

    /// A number no other `Prepared` of this process has (`rederive` gives a new one; `with_tf`
    /// keeps it, the field and normals being kept): what the GPU textures built from this
    /// field are matched on (src/render/volume_textures.rs), where an address could be reused.
    pub fn id(&self) -> u64 {
        self.id
    }
}

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The TF the renderers sample from the scene's TF `base`: its opacity scale, then the
/// effects' changes (lumpy fire's post-DMF opacity, Eq 4.14); refused where leaping would
/// skip samples this TF makes visible.
fn classified_tf(scene: &Scene, base: TransferFunction) -> Result<TransferFunction, PrepareError> {
    let mut tf = base;
    tf.scale_opacity(scene.tf_opacity);
    for a in effects::active(scene) {
        (a.def.transfer)(&a.base, &mut tf);
    }
    if scene.accel.leaping == Leaping::Distance && scene.classification == Classification::Post {
        // Below the effect's level its density is 0: leaping skips only transparent
        // samples if the TF is transparent there.
        let a0 = tf.lookup(0.0)[3];
        if a0 > 0.0 {
            return Err(Invalid {
                key: "accel.leaping".into(),
                message: format!(
                    "the effect's density is 0 outside its region, which the TF `{}` makes visible (alpha {a0:.3} \
                     at 0): leaping would skip visible samples; use a TF transparent at 0 or leaping = \"off\"",
                    scene.tf
                ),
            }
            .into());
        }
    }
    Ok(tf)
}

/// Every value of `field` finite, or an error naming the dataset, the conversion and the
/// count: a NaN in the field renders as empty space with no word.
fn check_finite(scene: &Scene, field: &Field, stage: &str) -> Result<(), raw::LoadError> {
    let bad = field.values.iter().filter(|v| !v.is_finite()).count();
    if bad == 0 {
        return Ok(());
    }
    let file =
        scene.dataset.path.clone().unwrap_or_else(|| format!("{:?} dataset", scene.dataset.kind).to_lowercase().into());
    Err(raw::LoadError {
        file,
        field: "field",
        message: format!("{bad} of {} values of {stage} are not finite", field.values.len()),
    })
}

/// Every voxel's distance replaced by the smallest of its leap cell's (`accel.leap_cell`
/// voxels a side, the last cells along an axis cut by the field's edge): the value the GPU's
/// cell texture holds for the cell of a sample's nearest voxel (glsl/lib/leap.glsl
/// leap_distance), kept per voxel so that the reference reads it as it reads any field.
/// Never more than the voxel's own distance, so every leap the margin allows stays safe.
pub fn leap_cells(d: &[f32], dims: [usize; 3], cell: usize) -> Vec<f32> {
    use crate::volume::texture::{cell_minima, cell_of};
    if cell <= 1 {
        return d.to_vec();
    }
    let min = cell_minima(d, dims, cell);
    (0..d.len()).map(|i| min[cell_of(i, dims, cell)]).collect()
}

/// Entries of the leap table (`accel.leap_lut`).
pub const LEAP_LUT_SIZE: usize = 4096;
/// The distances the leap table covers, world units (the leap distance field is clamped to
/// 4, see `Prepared::leap_distance`).
pub const LEAP_LUT_RANGE: f64 = 4.0;

/// The thesis's precomputed leap (Sect. 3.2.4): bin j covers distances
/// [j, j + 1) * RANGE / SIZE and holds the leap, in whole samples, of the bin's lower end
/// (a hair below it, more than the f32 error of the shader's bin index), so that a lookup
/// never leaps further than the rule would in exact arithmetic for the true distance: the
/// safety margin subtracted, the samples the free distance covers (`Scene::leap_ceil`),
/// Eq 3.3 or Eq 3.4, 0 where none is free. Computed in f64, it may pass one sample more than
/// the shader's f32 arithmetic where a free distance lies within f32 rounding of a whole
/// number of steps (tests/leaping.rs).
fn leap_table(scene: &Scene, field: &Field) -> Vec<f32> {
    let margin = scene.leap_margin(field);
    let world = field.physical_extent().iter().copied().fold(0.0, f64::max);
    let voxel = field.spacing.iter().copied().fold(f64::INFINITY, f64::min) / world;
    let dt = scene.step();
    (0..LEAP_LUT_SIZE)
        .map(|j| {
            let d = (j as f64 * LEAP_LUT_RANGE / LEAP_LUT_SIZE as f64 - 1e-6).max(0.0);
            let free = d - margin;
            let k = Scene::leap_ceil(free / dt);
            let leap = k >= 1.0 && (scene.accel.leap_rule == LeapRule::Max || free > voxel);
            if leap {
                k as f32
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_field_is_refused_with_its_count() {
        let scene = Scene::default();
        let mut field = Field { dims: [2, 2, 1], spacing: [1.0; 3], values: vec![0.0, 0.5, 1.0, 0.25] };
        assert!(check_finite(&scene, &field, "the normalised field").is_ok());
        field.values[1] = f32::NAN;
        field.values[3] = f32::INFINITY;
        let e = check_finite(&scene, &field, "the normalised field").unwrap_err().to_string();
        assert!(e.contains("2 of 4 values of the normalised field are not finite"), "{e}");
    }
}
