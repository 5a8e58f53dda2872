//! 2D bump mapping (thesis Sect. 5.3.3, Figs 5.19-5.22, Table 5.3): Blinn's perturbation
//! (Eq 5.16-5.18) from a height map or a normal map laid over the iso-surface through the
//! sphere or cylinder intermediate surface of 2D texture mapping (Sect. 5.1, Eq 5.8, 5.11),
//! applied in the tangent frame of the gradient normal (Sect. 5.2, Eq 5.12-5.15). A `normal`
//! stage, so lighting (specular included) sees the bumped normal on every technique and lit
//! classification; IOS iso shades once after the loop (deferred, Fig 5.21), the slab
//! classifications at the interpolated hit (Fig 5.22).
//!
//! The tangent-space normal at tile coordinates (s, t) = (u tiles_u, v tiles_v) of a height
//! map H is (-dH/ds, dH/dt, 1) (x along +u, y along -v: the image's up, as the frame's B),
//! by central differences one texel apart; a normal map's texel is its RGB x 2 - 1. Its x
//! and y are scaled by `strength` and it is taken to object space by (T, B, N), the frame of
//! Eq 5.14 about the mapping's axis (`tangent_frame_axis`), whose T follows +u and B -v.
//! Two forms, as in the thesis: the tangent-space normals pre-computed once into a texture
//! (`precompute = true`, Table 5.3's accelerated version: one fetch a lit sample) or the
//! height map's central differences in the shader (four fetches). For an image the two
//! forms are the same function (a bilinear height's central difference one texel apart is
//! the bilinear interpolation of the texel centres' differences), so the pre-computed form
//! costs no accuracy; for the procedural bumps the map interpolates the normals between its
//! texel centres where the shader differentiates the bumps themselves. A normal map is
//! pre-computed by nature. The height is an image's red channel (0 low, 1 high) or procedural bumps.
//! GLSL: glsl/effects/bump_2d.glsl; the twin samples the same texels.

use super::tangent::tangent_frame_axis;
use super::texture_2d::{self, intermediate_u_dir, intermediate_uv};
use super::{texture, EffectDef, ParamDef, ParamKind, SampleCtx, Stage, TextureData, TextureDecl, Twin, Values};
use glam::DVec3;
use std::sync::Arc;

const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "map",
        kind: ParamKind::Enum { default: "bumps", options: &["bumps", "image", "normal"] },
        doc: "a height map (procedural bumps, or the image at `path`: its red channel) or a tangent-space normal \
              map image (RGB x 2 - 1, +y up)",
    },
    ParamDef {
        name: "path",
        kind: ParamKind::Path { extensions: &["png", "jpg", "jpeg"] },
        doc: "map = \"image\" or \"normal\": the image, relative to the scene",
    },
    texture_2d::MAPPING,
    texture_2d::AXIS,
    texture_2d::CENTRE,
    texture_2d::TILES_U,
    texture_2d::TILES_V,
    ParamDef {
        name: "strength",
        kind: ParamKind::Float { default: 0.15, min: -10.0, max: 10.0 },
        doc: "scale of the tangent-space normal's x and y (the height's slope per tile; negative: dents)",
    },
    ParamDef {
        name: "precompute",
        kind: ParamKind::Bool { default: true },
        doc: "height maps: tangent-space normals pre-computed into a texture (Table 5.3's form, one fetch) \
              instead of central differences in the shader (four fetches); a normal map is read as stored either \
              way",
    },
    ParamDef {
        name: "size",
        kind: ParamKind::Int { default: 256, min: 8, max: 2048 },
        doc: "map = \"bumps\": texels a tile of its height grid (the differences' step, the pre-computed map's \
              edge)",
    },
];

const NORMALS: &str = "bump_2d_normals";
const HEIGHT: &str = "bump_2d_height";

/// Whether the shader reads pre-computed tangent-space normals.
fn precomputed(v: &Values) -> bool {
    v.choice("map") == "normal" || v.boolean("precompute")
}

fn textures(v: &Values) -> Vec<TextureDecl> {
    let bumps = v.choice("map") == "bumps";
    let n = v.int("size") as u32;
    let grid = |name: &str| TextureDecl {
        name: name.into(),
        dim: texture::Dim::D2,
        extent: [n, n, 1],
        channels: 4,
        filter: texture::Filter::Linear,
        wrap: texture::Wrap::Repeat,
    };
    match (precomputed(v), bumps) {
        (true, true) => vec![grid(NORMALS)],
        (true, false) => vec![texture_2d::image_decl(NORMALS, v)],
        (false, false) => vec![texture_2d::image_decl(HEIGHT, v)],
        (false, true) => Vec::new(),
    }
}

/// The height grid of the map at its texel centres, row-major: an image's red channel or
/// the procedural bumps at ((i + 0.5) / n, (j + 0.5) / n).
fn height_grid(d: &TextureDecl, v: &Values) -> Vec<f64> {
    let [w, h, _] = d.extent.map(|e| e as usize);
    if v.choice("map") == "bumps" {
        let c = |i: usize, n: usize| (i as f64 + 0.5) / n as f64;
        return (0..w * h).map(|k| super::displacement::bumps(c(k % w, w), c(k / w, h))).collect();
    }
    let img = texture_2d::build_texture(d, v);
    img.texels.chunks(4).map(|t| t[0] as f64).collect()
}

/// The tangent-space normal (-dH/ds, dH/dt, 1) by central differences one texel apart, at
/// the texel centres of a height grid of w x h, repeating (t grows with the image's rows).
fn tangent_normals(heights: &[f64], w: usize, h: usize) -> Vec<f32> {
    let at = |x: usize, y: usize| heights[(y % h) * w + (x % w)];
    let mut out = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        for x in 0..w {
            let ds = (at(x + 1, y) - at(x + w - 1, y)) * w as f64 / 2.0;
            let dt = (at(x, y + 1) - at(x, y + h - 1)) * h as f64 / 2.0;
            out.extend_from_slice(&[-ds as f32, dt as f32, 1.0, at(x, y) as f32]);
        }
    }
    out
}

fn build_texture(d: &TextureDecl, v: &Values) -> TextureData {
    if d.name == HEIGHT {
        return texture_2d::build_texture(d, v);
    }
    if v.choice("map") == "normal" {
        let mut img = texture_2d::build_texture(d, v);
        for t in img.texels.chunks_mut(4) {
            for c in &mut t[..3] {
                *c = *c * 2.0 - 1.0;
            }
        }
        return img;
    }
    let [w, h, _] = d.extent.map(|e| e as usize);
    TextureData { decl: d.clone(), texels: tangent_normals(&height_grid(d, v), w, h) }
}

fn check(v: &Values) -> Result<(), (&'static str, String)> {
    texture_2d::check_image(v, v.choice("map") != "bumps", "map", "\"image\" or \"normal\"")
}

/// The twin of glsl/effects/bump_2d.glsl.
struct Bump2d {
    /// The pre-computed tangent-space normals, or the height image of the shader's route.
    normals: Option<Arc<TextureData>>,
    height: Option<Arc<TextureData>>,
    cylinder: bool,
    axis: &'static str,
    centre: DVec3,
    tiles: [f64; 2],
    strength: f64,
    size: f64,
}

impl Bump2d {
    /// The height at tile coordinates st: the image bilinear with REPEAT, or the bumps.
    fn height(&self, st: [f64; 2]) -> f64 {
        match &self.height {
            Some(img) => img.sample([st[0], st[1], 0.0])[0],
            None => super::displacement::bumps(st[0], st[1]),
        }
    }

    /// The tangent-space normal at tile coordinates st, before `strength`.
    fn tangent_normal(&self, st: [f64; 2]) -> DVec3 {
        if let Some(n) = &self.normals {
            let t = n.sample([st[0], st[1], 0.0]);
            return DVec3::new(t[0], t[1], t[2]);
        }
        let (ex, ey) = match &self.height {
            Some(img) => (1.0 / img.decl.extent[0] as f64, 1.0 / img.decl.extent[1] as f64),
            None => (1.0 / self.size, 1.0 / self.size),
        };
        let ds = (self.height([st[0] + ex, st[1]]) - self.height([st[0] - ex, st[1]])) / (2.0 * ex);
        let dt = (self.height([st[0], st[1] + ey]) - self.height([st[0], st[1] - ey])) / (2.0 * ey);
        DVec3::new(-ds, dt, 1.0)
    }
}

impl Twin for Bump2d {
    fn normal(&self, n: DVec3, x: &SampleCtx) -> DVec3 {
        let d = x.p - self.centre;
        let [u, v] = intermediate_uv(d, self.axis, self.cylinder);
        let ts = self.tangent_normal([u * self.tiles[0], v * self.tiles[1]]);
        let (t, b, nn) = tangent_frame_axis(n, self.axis);
        // T follows +u for an outward normal, -u for an inward one: tangent x along +u.
        let su = if t.dot(intermediate_u_dir(d, self.axis)) < 0.0 { -1.0 } else { 1.0 };
        let m = t * (self.strength * su * ts.x) + b * (self.strength * ts.y) + nn * ts.z;
        if m.length() > 1e-12 {
            m.normalize()
        } else {
            n
        }
    }
}

fn twin(v: &Values, textures: &[Arc<TextureData>]) -> Box<dyn Twin> {
    Box::new(bump_2d(v, textures))
}

fn bump_2d(v: &Values, textures: &[Arc<TextureData>]) -> Bump2d {
    let named = |name: &str| textures.iter().find(|t| t.decl.name == name).cloned();
    Bump2d {
        normals: named(NORMALS),
        height: named(HEIGHT),
        cylinder: v.choice("mapping") == "cylinder",
        axis: v.choice("axis"),
        centre: DVec3::from(v.vec3("centre")),
        tiles: [v.float("tiles_u"), v.float("tiles_v")],
        strength: v.float("strength"),
        size: v.int("size") as f64,
    }
}

pub const DEF: EffectDef = EffectDef {
    kind: "bump-2d",
    summary: "2D bump mapping: a height or normal map through a sphere or cylinder intermediate surface, in the \
              gradient's tangent frame (thesis Sect. 5.3.3, Figs 5.19-5.22)",
    glsl: "effects/bump_2d.glsl",
    prefix: "bump_2d",
    stages: &[Stage::Normal],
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
    converged: &[("precompute", "false")],
    twin,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_normals_tilt_away_from_rising_height_and_wrap() {
        // A ramp in s (rising to the right) and a bump row in t.
        let (w, h) = (8, 4);
        let heights: Vec<f64> =
            (0..w * h).map(|k| (k % w) as f64 / w as f64 + if k / w == 2 { 0.5 } else { 0.0 }).collect();
        let n = tangent_normals(&heights, w, h);
        let at = |x: usize, y: usize| &n[(y * w + x) * 4..(y * w + x) * 4 + 4];
        // Interior of the ramp: dH/ds = 1 per tile, so x = -1.
        assert!((at(3, 0)[0] + 1.0).abs() < 1e-6);
        // The wrap joins the last texel to the first (a drop of 7/8 over two texels).
        assert!(at(0, 0)[0] > 0.0 && at(7, 0)[0] > 0.0);
        // Row 2 is higher than rows 1 and 3: t rising to it gives y > 0 above, < 0 below.
        assert!(at(3, 1)[1] > 0.0 && at(3, 3)[1] < 0.0 && at(3, 2)[1].abs() < 1e-6);
        assert!(n.chunks(4).all(|t| t[2] == 1.0 && t.iter().all(|c| c.is_finite())));
    }

    fn bumps(precompute: bool) -> Bump2d {
        let mut v = Values(PARAMS.iter().map(|p| (p.name, p.default_value())).collect());
        v.0.iter_mut().find(|(n, _)| *n == "precompute").unwrap().1 = super::super::Value::Bool(precompute);
        let tex: Vec<Arc<TextureData>> = textures(&v).iter().map(|d| Arc::new(build_texture(d, &v))).collect();
        bump_2d(&v, &tex)
    }

    #[test]
    fn the_two_forms_agree_at_texel_centres_and_the_bump_tilts_toward_lower_height() {
        let (pre, local) = (bumps(true), bumps(false));
        for (i, j) in [(3, 5), (100, 17), (255, 0), (0, 128)] {
            let st = [(i as f64 + 0.5) / 256.0, (j as f64 + 0.5) / 256.0];
            let (a, b) = (pre.tangent_normal(st), local.tangent_normal(st));
            assert!((a - b).length() < 1e-5, "{a} against {b} at {st:?}");
        }
        // On the sphere about y: a point where the height rises toward +u tilts the normal
        // toward -u (the frame's -T).
        let p = DVec3::new(0.3, 0.1, 0.2);
        let x = SampleCtx {
            p,
            tc: DVec3::ZERO,
            s: 0.5,
            g: DVec3::ZERO,
            v: DVec3::Z,
            l: DVec3::Z,
            eye: DVec3::ZERO,
            forward: DVec3::Z,
            time: 0.0,
        };
        let n = p.normalize();
        let m = local.normal(n, &x);
        assert!((m.length() - 1.0).abs() < 1e-12 && (m - n).length() > 1e-6);
        let e = 1e-4;
        let h = |q: DVec3| {
            let [u, v] = intermediate_uv(q, "y", false);
            local.height([u * 8.0, v * 4.0])
        };
        let d = (m - n).normalize() * e;
        assert!(h(p + d) < h(p - d), "the bumped normal leans toward rising height");
        // An inward normal (a back face, a field high outside) is bumped by the same slope:
        // its tilt in the tangent plane is the outward one's, not mirrored in u.
        let mi = local.normal(-n, &x);
        let (tilt, tilt_in) = (m - n * m.dot(n), mi - n * mi.dot(n));
        assert!((tilt / m.dot(n) - tilt_in / -mi.dot(n)).length() < 1e-9, "{tilt} against {tilt_in}");
    }
}
