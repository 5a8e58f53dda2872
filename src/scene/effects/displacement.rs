//! Displacement mapping of a distance field (thesis Sect. 5.4, Eq 5.20-5.22, Figs 5.25-5.32):
//! a `density` stage that segments a field high inside into the object (at or above `r_i`,
//! density 1), the outside (at or below `r_o`, density 0) and the displacement region between
//! (Eq 5.20), where a sample's normalised height is h = (r_i - s) / (r_i - r_o) (0 at the
//! original surface, 1 at r_o).
//!   2D displacement (Eq 5.21): p' = the sample's projection onto the surface r_i along the
//!   field's gradient (one Newton step, shared with hypertexture: src/reference/distance.rs),
//!   (u, v) = the sphere or cylinder intermediate surface's mapping of p' (Sect. 5.1, shared
//!   with texture-2d), T = `height` times the height map there (an image's red channel, or
//!   procedural bumps or checker). Eq 5.21's binary test T > h becomes a density that crosses
//!   the iso-value 0.5 exactly where T = h and is linear in T - h near it:
//!   density = 0.5 + 0.5 clamp(k (T - h), -1, 1), k = `sharpness`, so that first-hit iso
//!   finds the displaced surface and multi-iso (Eq 3.7) places it between samples.
//!   Volume displacement (Eq 5.22, `map = "meso"`): the density is the mesostructure's,
//!   T(uv(p'), h): a 64x64x16 tile of the SphereMeso generator (src/volume/synth.rs) as a
//!   density high inside its spheres (0.5 on their surfaces), repeated `tiles_u` x `tiles_v`
//!   times over (u, v), h its third coordinate.
//! Lighting (Figs 5.26, 5.27's tangent-space normal map): a `normal` stage perturbs the
//! stored gradient normal N in its tangent frame (T, B, N) (Eq 5.12-5.15, lib/tangent.glsl) by
//! the height map's derivatives along T and B, n = normalize(N - bump (dH/dT T + dH/dB B)),
//! the thesis's normal map computed by central differences instead of stored, taken at the
//! lit point's projection p' onto r_i (where the density stage reads the map). The meso
//! route is lit by the outward normal of the mesostructure's density itself (central
//! differences of the density stage, as hypertexture's soft_normal = "density").
//! The density also reaches the TF (post-classified or pre-integrated: the region's soft
//! edge around the displaced surface, lit by the same normal). It is 0 at or below r_o, so
//! distance leaping toward r_o stays exact with iso and post classification. The proxy is the volume's box and the region lies inside the field, so
//! nothing displaced outward is clipped (tests/displacement.rs). GLSL:
//! glsl/effects/displacement.glsl.

use super::texture_2d::{self, intermediate_uv, smooth_checker};
use super::{distance, tangent::tangent_frame};
use super::{texture, EffectDef, ParamDef, ParamKind, SampleCtx, Stage, TextureData, TextureDecl, Twin, Values};
use crate::scene::Technique;
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::Arc;

/// Central-difference step of the normal stage's height derivatives, world units (GLSL
/// DISP_NORMAL_STEP).
pub const NORMAL_STEP: f64 = 1.0 / 256.0;
/// Edge of the mesostructure tile (x, y) and its depth (the SphereMeso slab's 16).
pub const MESO_DIMS: [u32; 3] = [64, 64, 16];
/// Voxels of the SphereMeso distance over which its density falls from 1 to 0 (0.5 on the
/// spheres' surfaces).
const MESO_RAMP: f64 = 4.0;

pub const MAPS: &[&str] = &["bumps", "checker", "image", "meso"];

const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "map",
        kind: ParamKind::Enum { default: "bumps", options: MAPS },
        doc: "the height map of 2D displacement (Eq 5.21): procedural bumps, a smooth checker or the image at \
              `path`; or meso: volume displacement with the SphereMeso mesostructure (Eq 5.22)",
    },
    ParamDef {
        name: "path",
        kind: ParamKind::Path { extensions: &["png", "jpg", "jpeg"] },
        doc: "map = \"image\": the height map (its red channel, 0 low to 1 high), relative to the scene",
    },
    texture_2d::MAPPING,
    texture_2d::AXIS,
    texture_2d::CENTRE,
    ParamDef {
        name: "r_i",
        kind: ParamKind::Float { default: 0.59, min: 0.0, max: 1.0 },
        doc: "the field's value at the original surface (Eq 5.20's r_i; the field is high inside)",
    },
    ParamDef {
        name: "r_o",
        kind: ParamKind::Float { default: 0.5, min: 0.0, max: 1.0 },
        doc: "the field's value at the displacement region's outer boundary (Eq 5.20's r_o), at most r_i",
    },
    ParamDef {
        name: "height",
        kind: ParamKind::Float { default: 1.0, min: -1.0, max: 1.0 },
        doc: "the share of the region the highest texel reaches (T = height x map)",
    },
    ParamDef {
        name: "sharpness",
        kind: ParamKind::Float { default: 4.0, min: 1.0, max: 1e3 },
        doc: "k of the region's density 0.5 + 0.5 clamp(k (T - h), -1, 1): linear within 1/k of the surface",
    },
    texture_2d::TILES_U,
    texture_2d::TILES_V,
    ParamDef {
        name: "bump",
        kind: ParamKind::Float { default: 0.05, min: -10.0, max: 10.0 },
        doc: "2D maps: world units of displacement the lighting normal sees per unit of T (about height x the \
              region's width; 0: lit by the stored gradient)",
    },
];

const IMAGE: &str = "displacement_height";
const MESO: &str = "displacement_meso";

fn textures(v: &Values) -> Vec<TextureDecl> {
    match v.choice("map") {
        "image" => vec![texture_2d::image_decl(IMAGE, v)],
        "meso" => vec![TextureDecl {
            name: MESO.into(),
            dim: texture::Dim::D3,
            extent: MESO_DIMS,
            channels: 1,
            filter: texture::Filter::Linear,
            wrap: texture::Wrap::Repeat,
        }],
        _ => Vec::new(),
    }
}

/// The mesostructure tile: the SphereMeso distance (voxels, positive outside) as a density,
/// 1 inside its spheres falling to 0 outside over MESO_RAMP voxels, 0.5 on their surfaces.
fn meso_texels() -> Vec<f32> {
    let [nx, ny, nz] = MESO_DIMS.map(|n| n as usize);
    let vol = crate::volume::synth::sphere_meso(nx, ny, nz);
    let crate::volume::Voxels::F32(d) = vol.voxels else { unreachable!("sphere-meso is float") };
    d.iter().map(|&d| (0.5 - d as f64 / MESO_RAMP).clamp(0.0, 1.0) as f32).collect()
}

fn build_texture(d: &TextureDecl, v: &Values) -> TextureData {
    if d.name == MESO {
        return TextureData { decl: d.clone(), texels: meso_texels() };
    }
    texture_2d::build_texture(d, v)
}

fn check(v: &Values) -> Result<(), (&'static str, String)> {
    texture_2d::check_image(v, v.choice("map") == "image", "map", "\"image\"")?;
    super::distance::check_radii(v, "original surface")
}

/// At or below r_o the density is 0 on every route.
fn leap_level(v: &Values) -> Option<f64> {
    Some(v.float("r_o"))
}

/// Eq 5.20's normalised height in the region (0 at r_i, 1 at r_o), Eq 5.21's density around
/// T = h, and the projection; the twin of glsl/effects/displacement.glsl.
struct Displacement {
    map: &'static str,
    image: Option<Arc<TextureData>>,
    cylinder: bool,
    axis: &'static str,
    centre: DVec3,
    ri: f64,
    ro: f64,
    height: f64,
    sharpness: f64,
    tiles: [f64; 2],
    bump: f64,
}

/// Smooth bumps: sin^2 in u times sin^2 in v, one a tile, 0 between the tiles, 1 at their
/// centres.
pub fn bumps(u: f64, v: f64) -> f64 {
    ((PI * u).sin() * (PI * v).sin()).powi(2)
}

impl Displacement {
    fn uv(&self, p: DVec3) -> [f64; 2] {
        intermediate_uv(p - self.centre, self.axis, self.cylinder)
    }

    /// T(uv): `height` times the 2D map (Eq 5.21's T).
    fn height_at(&self, [u, v]: [f64; 2]) -> f64 {
        let [tu, tv] = self.tiles;
        let m = match (self.map, &self.image) {
            ("image", Some(img)) => img.sample([u * tu, v * tv, 0.0])[0],
            ("checker", _) => smooth_checker(u, v, tu),
            _ => bumps(u * tu, v * tv),
        };
        self.height * m
    }
}

impl Twin for Displacement {
    fn density(&self, s: f64, p: DVec3, _time: f64, field: &dyn Fn(DVec3) -> f64) -> f64 {
        // The GPU compares float32 radii.
        let (ri, ro) = (self.ri as f32 as f64, self.ro as f32 as f64);
        if s >= ri {
            return 1.0;
        }
        if s <= ro {
            return 0.0;
        }
        let h = (ri - s) / (ri - ro);
        let uv = self.uv(distance::project(p, s, self.ri, field));
        match (self.map, &self.image) {
            ("meso", Some(meso)) => meso.sample([uv[0] * self.tiles[0], uv[1] * self.tiles[1], h])[0],
            _ => 0.5 + 0.5 * (self.sharpness * (self.height_at(uv) - h)).clamp(-1.0, 1.0),
        }
    }

    /// Lighting: 2D maps perturb N in its frame by the height's slopes at the lit point's
    /// projection p' onto r_i (where the map is read); the mesostructure is lit by the
    /// outward normal of its own density (glsl/effects/displacement.glsl).
    fn normal_in_field(&self, n: DVec3, x: &SampleCtx, field: &dyn Fn(DVec3) -> f64) -> DVec3 {
        if self.map == "meso" {
            return distance::density_normal(x.p, &|q| self.density(field(q), q, 0.0, field)).unwrap_or(n);
        }
        let (t, b, nn) = tangent_frame(n);
        let q = distance::project(x.p, field(x.p), self.ri, field);
        let e = NORMAL_STEP;
        let d = |dir: DVec3| (self.height_at(self.uv(q + dir * e)) - self.height_at(self.uv(q - dir * e))) / (2.0 * e);
        let m = nn - self.bump * (d(t) * t + d(b) * b);
        if m.length() > 1e-12 {
            m.normalize()
        } else {
            n
        }
    }
}

fn twin(v: &Values, textures: &[Arc<TextureData>]) -> Box<dyn Twin> {
    Box::new(Displacement {
        map: v.choice("map"),
        image: textures.first().cloned(),
        cylinder: v.choice("mapping") == "cylinder",
        axis: v.choice("axis"),
        centre: DVec3::from(v.vec3("centre")),
        ri: v.float("r_i"),
        ro: v.float("r_o"),
        height: v.float("height"),
        sharpness: v.float("sharpness"),
        tiles: [v.float("tiles_u"), v.float("tiles_v")],
        bump: v.float("bump"),
    })
}

pub const DEF: EffectDef = EffectDef {
    kind: "displacement",
    summary: "displacement mapping of a distance field: 2D height maps (Eq 5.21) or a mesostructure (Eq 5.22) in \
              the region between r_i and r_o (thesis Sect. 5.4)",
    glsl: "effects/displacement.glsl",
    prefix: "displacement",
    stages: &[Stage::Density, Stage::Normal],
    params: PARAMS,
    techniques: &[Technique::Ios, Technique::Oop, Technique::Iom],
    classifications: super::ALL_CLASSIFICATIONS,
    textures,
    build_texture,
    check,
    uniforms: super::same_uniforms,
    leap_level,
    gradient: super::no_gradient,
    transfer: super::no_transfer,
    prepared: &[],
    rates: &[],
    converged: &[],
    twin,
};

#[cfg(test)]
mod tests {
    use super::*;

    fn twin_of(map: &'static str, height: f64) -> Displacement {
        Displacement {
            map,
            image: None,
            cylinder: false,
            axis: "y",
            centre: DVec3::ZERO,
            ri: 0.75,
            ro: 0.5,
            height,
            sharpness: 4.0,
            tiles: [8.0, 4.0],
            bump: 0.05,
        }
    }

    #[test]
    fn the_region_segments_three_ways_and_crosses_one_half_where_t_equals_h() {
        // A distance field high inside: 1 - |p|, so r_i = 0.75 is the sphere of radius 0.25.
        let field = |q: DVec3| 1.0 - q.length();
        let d = twin_of("bumps", 1.0);
        assert_eq!(d.density(0.8, DVec3::new(0.2, 0.0, 0.0), 0.0, &field), 1.0);
        assert_eq!(d.density(0.5, DVec3::new(0.5, 0.0, 0.0), 0.0, &field), 0.0);
        // A point in the region at a bump's centre (T = 1 > h): inside the displaced surface.
        let uv_centre = [0.5 / 8.0 + 0.5, 0.5 / 4.0];
        assert!((bumps(uv_centre[0] * 8.0, uv_centre[1] * 4.0) - 1.0).abs() < 1e-12);
        // Between the bumps (T = 0): outside for any h > 0, exactly 0.5 at h = 0.
        let p = DVec3::new(0.0, 0.0, 0.3);
        let s = field(p);
        let uv = d.uv(p);
        let t = d.height_at(uv);
        let want = 0.5 + 0.5 * (4.0 * (t - (0.75 - s) / 0.25)).clamp(-1.0, 1.0);
        assert!((d.density(s, p, 0.0, &field) - want).abs() < 1e-9);
        // Zero width: the binary segmentation, no division.
        let z = Displacement { ro: 0.75, ..twin_of("bumps", 1.0) };
        assert_eq!(z.density(0.75, p, 0.0, &field), 1.0);
        assert_eq!(z.density(0.7499, p, 0.0, &field), 0.0);
    }

    #[test]
    fn the_normal_tilts_away_from_rising_height_at_the_projection_and_meso_follows_its_density() {
        let d = twin_of("bumps", 1.0);
        let field = |q: DVec3| 1.0 - q.length();
        let x = SampleCtx {
            p: DVec3::new(0.05, 0.1, 0.2),
            tc: DVec3::ZERO,
            s: 0.5,
            g: DVec3::ZERO,
            v: DVec3::Z,
            l: DVec3::Z,
            eye: DVec3::ZERO,
            forward: DVec3::Z,
            time: 0.0,
        };
        let n = x.p.normalize();
        let m = d.normal_in_field(n, &x, &field);
        assert!((m.length() - 1.0).abs() < 1e-12 && m != n);
        // The height at p' (on the sphere r_i) rises along m - n's opposite.
        let q = distance::project(x.p, field(x.p), 0.75, &field);
        assert!((q.length() - 0.25).abs() < 1e-6);
        let e = 1e-3;
        let step = (m - n).normalize() * e;
        assert!(d.height_at(d.uv(q + step)) < d.height_at(d.uv(q - step)));
        // Meso: the outward normal of the density, whatever the stored normal says (here
        // the meso tile is absent, so the density is the twin's 2D fallback: still a field
        // whose gradient the normal follows).
        let meso = twin_of("meso", 1.0);
        let m = meso.normal_in_field(DVec3::X, &x, &field);
        let dens = |q: DVec3| meso.density(field(q), q, 0.0, &field);
        assert!(dens(x.p + m * 1e-3) <= dens(x.p - m * 1e-3), "{m}");
    }

    #[test]
    fn the_meso_tile_is_high_inside_its_spheres() {
        let t = meso_texels();
        let [nx, ny, _] = MESO_DIMS.map(|n| n as usize);
        // SphereMeso's pitch is 16 voxels at depth 16: a sphere centre at (8, 8, 8).
        let at = |x: usize, y: usize, z: usize| t[x + nx * (y + ny * z)];
        assert_eq!(at(7, 7, 7), 1.0);
        assert_eq!(at(0, 0, 0), 0.0);
        assert!(t.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}
