//! The volume's textures: the volume itself (thesis Sect. 2.3-2.4: the gradient normal in RGB
//! and the scalar in A, Eq 2.9, or the scalar alone) and, with `gradient_storage =
//! "separate"`, the gradient in a texture of its own. They are built from the prepared field,
//! its normals and the scene's encoding, and from nothing else of the scene: renderers of one
//! prepared volume at other viewports, sample counts, TFs or cameras with the same layout (the
//! demo's interactive levels) share one copy (`Renderer::new_sharing`), released by the last
//! renderer that holds it. At 512^3 in RGBA16 that copy is 1 GiB.

use super::shared::volume_format;
use crate::scene::{Prepared, Scene, VolumeLayout};
use crate::vk::memory::STAGING_BYTES;
use crate::vk::{Context, Destroy, Image, VkError};
use crate::volume::texture::{self, Axes, Encoding, Precision};
use ash::vk;
use std::sync::Arc;

pub struct VolumeTextures {
    pub volume: Image,
    /// `gradient_storage = "separate"`: the normals at `gradient_precision` (RGBA).
    pub gradient: Option<Image>,
    source: Source,
}

/// What the textures were built from: the encoding, the `Prepared` (its process-unique id)
/// and its field's and normals' storage (address and length), so that a renderer given another
/// preparation (another dataset, or one derived again with other gradients) never takes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Source {
    enc: Encoding,
    dims: [usize; 3],
    prepared: u64,
    field: (usize, usize),
    normals: Option<(usize, usize)>,
    /// The separate gradient texture's precision, None without one.
    gradient: Option<Precision>,
}

impl Source {
    fn of(scene: &Scene, prep: &Prepared) -> Self {
        let addr = |p: *const u8, n: usize| (p as usize, n);
        Self {
            enc: scene.encoding(),
            dims: prep.field.dims,
            prepared: prep.id(),
            field: addr(prep.field.values.as_ptr().cast(), prep.field.values.len()),
            normals: prep.normals.as_ref().map(|n| addr(n.as_ptr().cast(), n.len())),
            gradient: scene.gradient_separate().then(|| scene.gradient_texture_precision()),
        }
    }
}

impl VolumeTextures {
    /// Upload the volume (and the separate gradient) of `prep` as `scene` encodes it.
    pub fn new(ctx: &Context, scene: &Scene, prep: &Prepared) -> Result<Self, VkError> {
        let enc = scene.encoding();
        let [nx, ny, nz] = prep.field.dims;
        let max_dim = ctx.limits.max_image_dimension3_d as usize;
        if nx.max(ny).max(nz) > max_dim {
            return Err(VkError::Memory(format!(
                "volume {nx}x{ny}x{nz} exceeds this device's maxImageDimension3D {max_dim}"
            )));
        }
        // The texture's extent in its axis order (`volume_layout`).
        let [tx, ty, tz] = enc.axes.extent(prep.field.dims);
        let extent = vk::Extent3D { width: tx as u32, height: ty as u32, depth: tz as u32 };
        let image = |name: &str, precision: Precision, gradient: bool| {
            Image::new(
                ctx,
                name,
                vk::ImageType::TYPE_3D,
                volume_format(precision, gradient),
                extent,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            )
        };
        // Every object is guarded until `Self` owns it: an error on the way releases them.
        let volume = ctx.guard(image("volume", enc.precision, enc.gradient)?);
        // Packed slab by slab straight into the staging memory (Image::upload_slices).
        let normals = prep.normals.as_deref();
        volume.upload_slices(ctx, STAGING_BYTES, |z, dst| texture::pack_into(&prep.field, normals, enc, z, dst))?;
        // gradient_storage = "separate": the normals in a texture of their own, read only
        // where a sample is lit.
        let gradient = ctx.guard(match (scene.gradient_separate(), normals) {
            (true, Some(normals)) => {
                let p = scene.gradient_texture_precision();
                let g = ctx.guard(image("gradient", p, true)?);
                let (dims, axes) = (prep.field.dims, enc.axes);
                g.upload_slices(ctx, STAGING_BYTES, |z, dst| {
                    texture::pack_gradient_into(normals, dims, p, axes, z, dst)
                })?;
                Some(g.into_inner())
            }
            (true, None) => {
                return Err(VkError::Setup("a separate gradient texture needs the prepared normals".into()))
            }
            (false, _) => None,
        });
        Ok(Self { volume: volume.into_inner(), gradient: gradient.into_inner(), source: Source::of(scene, prep) })
    }

    /// The axis order the volume was uploaded in, as a `volume_layout` a scene can name.
    pub fn layout(&self) -> VolumeLayout {
        match self.source.enc.axes {
            Axes::Xyz => VolumeLayout::Xyz,
            Axes::Zyx => VolumeLayout::Zyx,
        }
    }

    /// Whether these are the textures `scene` needs of `prep`: built from the same preparation,
    /// field and normals with the same encoding and gradient texture. (A field or normals
    /// changed in place after the build are stale for every renderer built from them.)
    pub fn serve(&self, scene: &Scene, prep: &Prepared) -> bool {
        self.source == Source::of(scene, prep)
    }
}

impl Destroy for VolumeTextures {
    fn destroy(self, ctx: &Context) {
        self.volume.destroy(ctx);
        self.gradient.destroy(ctx);
    }
}

/// One holder's share (a renderer's, or a guard's while one is built): the last destroys the
/// textures.
impl Destroy for Arc<VolumeTextures> {
    fn destroy(self, ctx: &Context) {
        if let Ok(t) = Arc::try_unwrap(self) {
            t.destroy(ctx);
        }
    }
}
