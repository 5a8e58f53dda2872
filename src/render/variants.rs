//! The shader-variant defines every technique's fragment shader shares: the volume layout,
//! the classification, lighting and leaping, and the effects. Each builder adds its own.

use crate::scene::{effects, Classification, MultiIsoLookup, Reconstruction, Scene};
use crate::vk::Variant;

/// Distance-field leaping's defines (glsl/lib/leap.glsl), where the scene leaps: the leap
/// table, and the cell's edge as a shift (`accel.leap_cell`, a power of two).
pub fn leaping_defines(v: Variant, scene: &Scene) -> Variant {
    if scene.accel.leaping != crate::scene::Leaping::Distance {
        return v;
    }
    v.define("LEAPING", 1)
        .define("LEAP_LUT", scene.accel.leap_lut as u32)
        .define("LEAP_CELL_SHIFT", scene.accel.leap_cell.trailing_zeros())
}

/// The defines shared by the builders' fragment shaders: volume layout, classification,
/// lighting, effects.
pub fn classification_defines(fs: Variant, scene: &Scene) -> Variant {
    let enc = scene.encoding();
    let mut fs = fs
        .define("VOLUME_GRADIENT", enc.gradient as u32)
        .define("VOLUME_REMAPPED", (enc.gradient && enc.precision.remapped()) as u32)
        .define("VOLUME_AXES_ZYX", (enc.axes == crate::volume::texture::Axes::Zyx) as u32);
    // Reconstruction and gradient estimator (lib/volume.glsl); the defaults (trilinear,
    // a stored gradient) add no define, so their shaders are today's.
    fs = match scene.reconstruction {
        Reconstruction::Trilinear => fs,
        Reconstruction::Nearest => fs.define("RECONSTRUCTION", "RECON_NEAREST"),
        Reconstruction::Tricubic if scene.cubic_is_bspline() => fs.define("RECONSTRUCTION", "RECON_BSPLINE"),
        Reconstruction::Tricubic => fs
            .define("RECONSTRUCTION", "RECON_TRICUBIC")
            .define("CUBIC_B", format!("{:e}", scene.cubic_b as f32))
            .define("CUBIC_C", format!("{:e}", scene.cubic_c as f32)),
    };
    if scene.gradient_on_the_fly() {
        fs = fs.define("GRADIENT_ON_THE_FLY", 1);
    }
    if scene.gradient_separate() {
        let remapped = scene.gradient_texture_precision().remapped();
        fs = fs.define("GRADIENT_SEPARATE", 1).define("GRADIENT_REMAPPED", remapped as u32);
    }
    fs = match scene.classification {
        Classification::Post => fs.define("CLASSIFY_POST", 1).define("LIGHTING", scene.lighting as u32),
        Classification::Iso => fs.define("CLASSIFY_ISO", 1),
        Classification::Pre => fs
            .define("CLASSIFY_PRE", 1)
            .define("LIGHTING", scene.lighting as u32)
            .define("PREINT_SIZE", format!("{}.0", scene.preint_size))
            .define("PREINT_WEIGHTED", scene.preint_weighted() as u32),
        Classification::MultiIso => {
            fs.define("CLASSIFY_MULTI_ISO", 1).define("ISO_TABLES", (scene.multi_iso == MultiIsoLookup::Table) as u32)
        }
        // Eq 2.21: the extremum, then the TF (glsl/lib/mip.glsl); never lit.
        Classification::Mip => fs.define("CLASSIFY_MIP", 1).define("MIP_MIN", 0),
        Classification::Minip => fs.define("CLASSIFY_MIP", 1).define("MIP_MIN", 1),
    };
    // Distance-field leaping: an iso-surface, or a post-classified effect density (validated).
    fs = leaping_defines(fs, scene);
    if let Some(list) = effects::effects_define(scene) {
        fs = fs.define("EFFECTS", list);
    }
    if let Some(sources) = effects::user_sources_define(scene) {
        fs = fs.define("USER_SOURCES", sources);
    }
    fs
}
