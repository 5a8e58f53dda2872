//! 2D texture mapping through an intermediate surface (thesis Sect. 5.1): a sample's
//! object-space position is mapped backward (5.1.2) onto a sphere (Eq 5.8) or a cylinder
//! (Eq 5.11) around `centre`, with `axis` as the pole or cylinder axis, and the (u, v) found
//! there looks up an image (PNG or JPEG, relative to the scene) or a procedural pattern; the
//! texel becomes the colour before lighting (an `albedo` stage, Figs 5.4-5.7).
//! Hard cases (thesis REFERENCE.md): atan2 instead of atan(x / z), a clamped acos, the centre
//! itself (no direction: u = v = 0.5), and the seam: u wraps with REPEAT addressing and the
//! image has one level, read with an explicit LOD, so no wrong mip or derivative draws a seam
//! line. GLSL: glsl/effects/texture_2d.glsl; the twin samples the same texels.

use super::{
    texture, EffectDef, EffectError, ImageWhy, ParamDef, ParamKind, SampleCtx, Stage, TextureData, TextureDecl, Twin,
    Values,
};
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::Arc;

/// Largest image edge accepted (a 8192^2 RGBA32F texture is 1 GiB).
pub const MAX_EDGE: u32 = 4096;
/// Largest image file read.
const MAX_FILE: u64 = 256 << 20;

const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "source",
        kind: ParamKind::Enum { default: "checker", options: &["checker", "image"] },
        doc: "a procedural pattern (smooth checker) or the image at `path`",
    },
    ParamDef {
        name: "path",
        kind: ParamKind::Path { extensions: &["png", "jpg", "jpeg"] },
        doc: "the image, relative to the scene (source = \"image\")",
    },
    MAPPING,
    AXIS,
    CENTRE,
    ParamDef {
        name: "repeat_u",
        kind: ParamKind::Float { default: 1.0, min: 1e-3, max: 1e3 },
        doc: "times the image repeats around",
    },
    ParamDef {
        name: "repeat_v",
        kind: ParamKind::Float { default: 1.0, min: 1e-3, max: 1e3 },
        doc: "times the image repeats from pole to pole (or along the cylinder's unit height)",
    },
    ParamDef {
        name: "checks",
        kind: ParamKind::Float { default: 12.0, min: 1.0, max: 1e3 },
        doc: "checker: squares around",
    },
    ParamDef { name: "color_a", kind: ParamKind::Color { default: [0.95, 0.95, 0.9] }, doc: "checker colour" },
    ParamDef { name: "color_b", kind: ParamKind::Color { default: [0.15, 0.3, 0.6] }, doc: "checker colour" },
    ParamDef {
        name: "strength",
        kind: ParamKind::Float { default: 1.0, min: 0.0, max: 1.0 },
        doc: "how far the texture colour replaces the classified colour",
    },
];

/// The intermediate surface, its axis and centre: the parameters of `intermediate_uv`,
/// shared with displacement mapping (Sect. 5.4).
pub const MAPPING: ParamDef = ParamDef {
    name: "mapping",
    kind: ParamKind::Enum { default: "sphere", options: &["sphere", "cylinder"] },
    doc: "the intermediate surface: sphere (Eq 5.8) or cylinder (Eq 5.11)",
};
pub const AXIS: ParamDef = ParamDef {
    name: "axis",
    kind: ParamKind::Enum { default: "y", options: &["x", "y", "z"] },
    doc: "the sphere's pole axis or the cylinder's axis",
};
/// How often a 2D map repeats over the intermediate surface, shared by the effects that
/// tile one (2D bump and displacement mapping).
pub const TILES_U: ParamDef = ParamDef {
    name: "tiles_u",
    kind: ParamKind::Float { default: 8.0, min: 1e-3, max: 1e3 },
    doc: "repeats of the map around (a whole number keeps the seam continuous; a checker: its squares around)",
};
pub const TILES_V: ParamDef = ParamDef {
    name: "tiles_v",
    kind: ParamKind::Float { default: 4.0, min: 1e-3, max: 1e3 },
    doc: "repeats of the map pole to pole (or along the cylinder's unit height)",
};
pub const CENTRE: ParamDef = ParamDef {
    name: "centre",
    kind: ParamKind::Vec3 { default: [0.0; 3], min: -2.0, max: 2.0 },
    doc: "centre of the intermediate surface, object space",
};

const IMAGE: &str = "texture_2d_image";

fn image(v: &Values) -> bool {
    v.choice("source") == "image"
}

/// The image's size from its header (no pixels decoded); (1, 1) without a path, as the
/// generated GLSL needs only the declaration.
fn image_size(v: &Values) -> Result<[u32; 2], EffectError> {
    let Some(p) = v.path("path") else { return Ok([1, 1]) };
    crate::fsio::check_input(p, "texture image", MAX_FILE)?;
    let (w, h) = image::image_dimensions(p).map_err(|e| EffectError::Image { path: p.into(), why: e.into() })?;
    if w == 0 || h == 0 || w > MAX_EDGE || h > MAX_EDGE {
        return Err(EffectError::Image { path: p.into(), why: ImageWhy::Size { width: w, height: h } });
    }
    Ok([w, h])
}

fn textures(v: &Values) -> Vec<TextureDecl> {
    if !image(v) {
        return Vec::new();
    }
    vec![image_decl(IMAGE, v)]
}

/// The RGBA32F, linear, repeating 2D texture named `name` of the image at `path`, at its
/// size (shared with displacement mapping's height map).
pub fn image_decl(name: &str, v: &Values) -> TextureDecl {
    let [w, h] = image_size(v).unwrap_or([1, 1]);
    TextureDecl {
        name: name.into(),
        dim: texture::Dim::D2,
        extent: [w, h, 1],
        channels: 4,
        filter: texture::Filter::Linear,
        wrap: texture::Wrap::Repeat,
    }
}

/// The texels of `image_decl`'s texture: the image at `path`, decoded to RGBA32F.
pub fn build_texture(d: &TextureDecl, v: &Values) -> TextureData {
    let path = v.path("path").expect("validated: an image has a path");
    // Validated before (check): the file is a bounded regular file with a readable header.
    let img = image::open(path).map(|i| i.to_rgba32f()).unwrap_or_else(|_| image::Rgba32FImage::new(1, 1));
    let mut texels: Vec<f32> = img.into_raw();
    texels.resize(d.texel_count() * 4, 0.0);
    TextureData { decl: d.clone(), texels }
}

fn check(v: &Values) -> Result<(), (&'static str, String)> {
    check_image(v, image(v), "source", "\"image\"")
}

/// `path` present, readable and of a bounded size exactly where `image` is chosen; `key`
/// and `choice` name the parameter (and its options) that read an image, for the message.
pub fn check_image(v: &Values, image: bool, key: &str, choice: &str) -> Result<(), (&'static str, String)> {
    if image {
        if v.path("path").is_none() {
            return Err(("path", format!("{key} = {choice} needs `path`, an image file relative to the scene")));
        }
        image_size(v).map_err(|e| ("path", e.to_string()))?;
    } else if v.path("path").is_some() {
        return Err(("path", format!("a path is read only with {key} = {choice}")));
    }
    Ok(())
}

struct Texture2d {
    image: Option<Arc<TextureData>>,
    cylinder: bool,
    axis: &'static str,
    centre: DVec3,
    repeat: [f64; 2],
    checks: f64,
    a: DVec3,
    b: DVec3,
    strength: f64,
}

/// d in the mapping's (around, along, across) order for pole `axis` ("x", "y", "z"): a
/// rotation (twin of intermediate_to in glsl/lib/intermediate.glsl).
pub fn to_mapping(d: DVec3, axis: &str) -> DVec3 {
    match axis {
        "x" => DVec3::new(d.z, d.x, d.y),
        "z" => DVec3::new(d.y, d.z, d.x),
        _ => d,
    }
}

/// The inverse of `to_mapping` (twin of intermediate_from).
pub fn from_mapping(r: DVec3, axis: &str) -> DVec3 {
    match axis {
        "x" => DVec3::new(r.y, r.z, r.x),
        "z" => DVec3::new(r.z, r.x, r.y),
        _ => r,
    }
}

/// The direction in which u grows at d (relative to the centre): the azimuth's tangent
/// (twin of intermediate_u_dir).
pub fn intermediate_u_dir(d: DVec3, axis: &str) -> DVec3 {
    let r = to_mapping(d, axis);
    from_mapping(DVec3::new(r.z, 0.0, -r.x), axis)
}

/// Backward mapping of d (relative to the surface's centre) onto the intermediate surface:
/// Eq 5.8 (sphere) or 5.11 (cylinder), twin of glsl/lib/intermediate.glsl; shared with
/// displacement mapping (Sect. 5.4).
pub fn intermediate_uv(d: DVec3, axis: &str, cylinder: bool) -> [f64; 2] {
    let DVec3 { x: a, y: h, z: b } = to_mapping(d, axis);
    let u = a.atan2(b) / (2.0 * PI) + 0.5;
    let v = if cylinder {
        0.5 - h
    } else {
        let r = (a * a + h * h + b * b).sqrt();
        if r > 1e-12 {
            (h / r).clamp(-1.0, 1.0).acos() / PI
        } else {
            0.5
        }
    };
    [u, v]
}

impl Texture2d {
    fn uv(&self, p: DVec3) -> [f64; 2] {
        intermediate_uv(p - self.centre, self.axis, self.cylinder)
    }
}

pub fn smooth_checker(u: f64, v: f64, checks: f64) -> f64 {
    let s = (2.0 * PI * u * checks).sin() * (PI * v * checks).sin();
    super::solid_texture::smoothstep(-0.2, 0.2, s)
}

impl Twin for Texture2d {
    fn albedo(&self, c: [f64; 4], x: &SampleCtx) -> [f64; 4] {
        let [u, v] = self.uv(x.p);
        let tex = match &self.image {
            Some(img) => {
                let t = img.sample([u * self.repeat[0], v * self.repeat[1], 0.0]);
                DVec3::new(t[0], t[1], t[2])
            }
            None => self.a.lerp(self.b, smooth_checker(u, v, self.checks)),
        };
        let rgb = DVec3::new(c[0], c[1], c[2]).lerp(tex, self.strength);
        [rgb.x, rgb.y, rgb.z, c[3]]
    }
}

fn twin(v: &Values, textures: &[Arc<TextureData>]) -> Box<dyn Twin> {
    Box::new(Texture2d {
        image: textures.first().cloned(),
        cylinder: v.choice("mapping") == "cylinder",
        axis: v.choice("axis"),
        centre: DVec3::from(v.vec3("centre")),
        repeat: [v.float("repeat_u"), v.float("repeat_v")],
        checks: v.float("checks"),
        a: DVec3::from(v.vec3("color_a")),
        b: DVec3::from(v.vec3("color_b")),
        strength: v.float("strength"),
    })
}

pub const DEF: EffectDef = EffectDef {
    kind: "texture-2d",
    summary: "2D texture mapping through a sphere or cylinder intermediate surface (thesis Sect. 5.1)",
    glsl: "effects/texture_2d.glsl",
    prefix: "texture_2d",
    stages: &[Stage::Albedo],
    params: PARAMS,
    techniques: super::ALL_TECHNIQUES,
    classifications: super::ALL_CLASSIFICATIONS,
    textures,
    build_texture,
    check,
    uniforms: super::same_uniforms,
    leap_level: super::no_leap_level,
    gradient: super::no_gradient,
    transfer: super::no_transfer,
    prepared: &[],
    rates: &[],
    converged: &[],
    twin,
};
