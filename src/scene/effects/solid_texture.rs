//! Solid texturing of volumetric objects (thesis Sect. 4.2): the sample's object-space
//! position looks up a procedural 3D texture whose value, through a two-colour spline,
//! becomes the colour before lighting (an `albedo` stage, Figs 4.5-4.8). Patterns: marble
//! (Eq 4.4), wood (Eq 4.5), bozo and turbulence (Eq 4.2). Noise from a pre-computed block
//! (Sect. 4.1.1: one channel of noise, four octaves in RGBA so turbulence costs one fetch,
//! or a pre-computed turbulence block; trilinear, mirrored repeat) or evaluated locally in
//! the shader (Sect. 4.1.2), in 3D or 4D with time as the fourth axis.
//! GLSL: glsl/effects/solid_texture.glsl.

use super::{texture, EffectDef, ParamDef, ParamKind, SampleCtx, Stage, TextureData, TextureDecl, Twin, Values};
use crate::noise::{self, BlockKind};
use glam::DVec3;
use std::sync::Arc;

const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "pattern",
        kind: ParamKind::Enum { default: "marble", options: &["marble", "wood", "bozo", "turbulence"] },
        doc: "marble (Eq 4.4), wood (Eq 4.5), bozo (thresholded noise) or turbulence (Eq 4.2)",
    },
    ParamDef {
        name: "noise",
        kind: ParamKind::Enum { default: "precomputed", options: &["precomputed", "local"] },
        doc: "a pre-computed noise block (Sect. 4.1.1) or noise evaluated in the shader (4.1.2)",
    },
    ParamDef {
        name: "block",
        kind: ParamKind::Enum { default: "octaves4", options: &["octaves4", "noise", "turbulence"] },
        doc: "pre-computed: four octaves in RGBA (turbulence in 1 lookup), one channel of noise (turbulence \
              in `octaves` lookups), or a pre-computed turbulence block of `octaves` octaves",
    },
    ParamDef {
        name: "octaves",
        kind: ParamKind::Int { default: 4, min: 1, max: 8 },
        doc: "octaves of turbulence (Eq 4.2)",
    },
    ParamDef {
        name: "block_size",
        kind: ParamKind::Int { default: 64, min: 8, max: 256 },
        doc: "edge of the pre-computed noise block in texels (thesis: 64)",
    },
    ParamDef {
        name: "domain",
        kind: ParamKind::Enum { default: "3d", options: &["3d", "4d"] },
        doc: "3d noise, or 4d with time * speed as the fourth axis (local noise)",
    },
    ParamDef {
        name: "scale",
        kind: ParamKind::Float { default: 4.0, min: 1e-3, max: 1e3 },
        doc: "noise lattice cells per world unit: q = p * scale",
    },
    ParamDef {
        name: "offset",
        kind: ParamKind::Vec3 { default: [0.0; 3], min: -1e7, max: 1e7 },
        doc: "translation of the noise domain, lattice units (the pattern's own s, t, r are not moved)",
    },
    ParamDef {
        name: "cells",
        kind: ParamKind::Float { default: 4.0, min: 0.25, max: 64.0 },
        doc: "lattice cells the pre-computed block covers per axis (mirrored beyond)",
    },
    ParamDef {
        name: "speed",
        kind: ParamKind::Float { default: 0.5, min: -100.0, max: 100.0 },
        doc: "4d domain: lattice units of the fourth axis per second of scene time",
    },
    ParamDef {
        name: "color_a",
        kind: ParamKind::Color { default: [0.93, 0.91, 0.86] },
        doc: "the colour at pattern value 0",
    },
    ParamDef { name: "color_b", kind: ParamKind::Color { default: [0.25, 0.22, 0.3] }, doc: "at pattern value 1" },
    ParamDef {
        name: "strength",
        kind: ParamKind::Float { default: 1.0, min: 0.0, max: 1.0 },
        doc: "how far the texture colour replaces the classified colour",
    },
];

fn block_kind(v: &Values) -> BlockKind {
    match v.choice("block") {
        "octaves4" => BlockKind::Octaves4,
        "noise" => BlockKind::Noise,
        _ => BlockKind::Turbulence(v.int("octaves") as u32),
    }
}

/// The local-noise permutation table (thesis Sect. 4.1.2: a 1D texture of 256 entries).
const PERM: &str = "solid_texture_perm";

/// The uniform parameters `build_texture` reads (`super::texture_params`): keys may not
/// change them, the block being built once with the renderer.
pub const TEXTURE_PARAMS: &[&str] = &["cells"];

fn textures(v: &Values) -> Vec<TextureDecl> {
    if v.choice("noise") != "precomputed" {
        return vec![super::noise_perm_decl(PERM)];
    }
    let n = v.int("block_size") as u32;
    vec![TextureDecl {
        name: "solid_texture_block".into(),
        dim: texture::Dim::D3,
        extent: [n; 3],
        channels: if block_kind(v) == BlockKind::Octaves4 { 4 } else { 1 },
        filter: texture::Filter::Linear,
        wrap: texture::Wrap::MirroredRepeat,
    }]
}

fn build_texture(d: &TextureDecl, v: &Values) -> TextureData {
    if d.name == PERM {
        return super::noise_perm_data(d);
    }
    let b = noise::NoiseBlock::build(block_kind(v), d.extent[0] as usize, v.float("cells"));
    TextureData { decl: d.clone(), texels: b.texels }
}

fn check(v: &Values) -> Result<(), (&'static str, String)> {
    let pre = v.choice("noise") == "precomputed";
    if pre && v.choice("block") == "turbulence" && matches!(v.choice("pattern"), "wood" | "bozo") {
        return Err((
            "block",
            format!(
                "a turbulence block holds no plain noise, which {} needs: use block = \"noise\" or \"octaves4\"",
                v.choice("pattern")
            ),
        ));
    }
    if pre && v.choice("block") == "octaves4" && v.int("octaves") > 4 {
        return Err((
            "octaves",
            format!(
                "block = \"octaves4\" holds 4 octaves, not {}: use block = \"noise\" or \"turbulence\"",
                v.int("octaves")
            ),
        ));
    }
    if pre && v.choice("domain") == "4d" {
        return Err(("domain", "4d noise is evaluated locally: set noise = \"local\"".into()));
    }
    Ok(())
}

/// The offset the GPU gets: reduced, in f64, by the period of the noise it evaluates (256
/// lattice units for local noise, the mirrored block's 2 * cells for a pre-computed one),
/// so float32 coordinates stay small and exact to their rounding even for offsets of 1e6.
fn gpu_uniforms(v: &Values, _time: f64) -> Values {
    let period = if v.choice("noise") == "local" { 256.0 } else { 2.0 * v.float("cells") };
    let mut out = v.clone();
    for (name, value) in &mut out.0 {
        if *name == "offset" {
            let o = v.vec3("offset").map(|x| x.rem_euclid(period));
            *value = super::Value::Vec3(o);
        }
    }
    out
}

struct SolidTexture {
    pattern: &'static str,
    local: bool,
    four_d: bool,
    block_kind: BlockKind,
    octaves: u32,
    scale: f64,
    offset: DVec3,
    cells: f64,
    speed: f64,
    a: DVec3,
    b: DVec3,
    strength: f64,
    block: Option<Arc<TextureData>>,
}

impl SolidTexture {
    fn fetch(&self, q: DVec3) -> [f64; 4] {
        let t = self.block.as_ref().expect("a pre-computed block");
        let c = q / self.cells;
        t.sample([c.x, c.y, c.z])
    }

    /// Noise at q in the noise domain translated by `offset`.
    fn noise(&self, q: DVec3, w: f64) -> f64 {
        let q = q + self.offset;
        match (self.local, self.four_d) {
            (true, true) => noise::perlin4([q.x, q.y, q.z, w]),
            (true, false) => noise::perlin3([q.x, q.y, q.z]),
            _ => self.fetch(q)[0],
        }
    }

    /// Eq 4.2 by the configured route.
    fn turbulence(&self, q: DVec3, w: f64) -> f64 {
        let q = q + self.offset;
        let n = self.octaves;
        if self.local {
            return if self.four_d {
                noise::turbulence4([q.x, q.y, q.z, w], n)
            } else {
                noise::turbulence3([q.x, q.y, q.z], n)
            };
        }
        match self.block_kind {
            BlockKind::Octaves4 => {
                let t = self.fetch(q);
                (0..n as usize).map(|c| t[c].abs() / (1u32 << c) as f64).sum()
            }
            BlockKind::Noise => (0..n).map(|i| self.fetch(q * (1u32 << i) as f64)[0].abs() / (1u32 << i) as f64).sum(),
            BlockKind::Turbulence(_) => self.fetch(q)[0],
        }
    }

    /// The pattern value in [0, 1] at texture-domain point q.
    fn pattern(&self, q: DVec3, w: f64) -> f64 {
        match self.pattern {
            // Eq 4.4: sin(s + turbulence(s, t, r)), mapped to [0, 1].
            "marble" => 0.5 + 0.5 * (q.x + self.turbulence(q, w)).sin(),
            // Eq 4.5: s^2 + t^2 + noise(4s, 4t, r): concentric cylinders about the r axis,
            // made into rings by a triangle wave (continuous, unlike fract).
            "wood" => {
                let v = q.x * q.x + q.y * q.y + self.noise(DVec3::new(4.0 * q.x, 4.0 * q.y, q.z), w);
                1.0 - (2.0 * (v - v.floor()) - 1.0).abs()
            }
            // Bozo: noise thresholded at 0 into spots, with a narrow smooth edge.
            "bozo" => smoothstep(-0.15, 0.15, self.noise(q, w)),
            _ => self.turbulence(q, w).clamp(0.0, 1.0),
        }
    }
}

pub fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Twin for SolidTexture {
    fn albedo(&self, c: [f64; 4], x: &SampleCtx) -> [f64; 4] {
        let q = x.p * self.scale;
        let t = self.pattern(q, x.time * self.speed);
        let tex = self.a.lerp(self.b, t);
        let rgb = DVec3::new(c[0], c[1], c[2]).lerp(tex, self.strength);
        [rgb.x, rgb.y, rgb.z, c[3]]
    }
}

fn twin(v: &Values, textures: &[Arc<TextureData>]) -> Box<dyn Twin> {
    Box::new(SolidTexture {
        pattern: v.choice("pattern"),
        local: v.choice("noise") == "local",
        four_d: v.choice("domain") == "4d",
        block_kind: block_kind(v),
        octaves: v.int("octaves") as u32,
        scale: v.float("scale"),
        offset: DVec3::from(v.vec3("offset")),
        cells: v.float("cells"),
        speed: v.float("speed"),
        a: DVec3::from(v.vec3("color_a")),
        b: DVec3::from(v.vec3("color_b")),
        strength: v.float("strength"),
        block: textures.iter().find(|t| t.decl.name != PERM).cloned(),
    })
}

pub const DEF: EffectDef = EffectDef {
    kind: "solid-texture",
    summary: "procedural solid texture before lighting: marble, wood, bozo, turbulence (thesis Sect. 4.2)",
    glsl: "effects/solid_texture.glsl",
    prefix: "solid_texture",
    stages: &[Stage::Albedo],
    params: PARAMS,
    techniques: super::ALL_TECHNIQUES,
    classifications: super::ALL_CLASSIFICATIONS,
    textures,
    build_texture,
    check,
    uniforms: gpu_uniforms,
    leap_level: super::no_leap_level,
    gradient: super::no_gradient,
    transfer: super::no_transfer,
    prepared: TEXTURE_PARAMS,
    rates: &["speed"],
    converged: &[("noise", "local")],
    twin,
};
