//! Volume hypertexture on distance fields (thesis Sect. 4.3, after Perlin and Hoffert and
//! Satherley and Jones): a `density` stage that replaces the field's scalar, before the TF,
//! the slab lookup or anything else sees it, by the modulated object density
//! H = DMF(gain(bias(D(s))), p), Eq 2.27:
//!   D(s)  Eq 4.6 on the stored scalar (high inside): 1 at or above `r_i` (the inner surface),
//!         0 at or below `r_o` (the soft region's outer boundary), linear between;
//!   bias, gain  Eq 2.28, 2.29 (0.5: the identity), shaping D through the soft region;
//!   DMF   electric storm (4.7), melt (4.8, with its axis and direction), fur (4.9), curly
//!         fur (4.10), Perlin's fire (4.11), fireball (4.12), fire (4.13), or none.
//! The TF colours H in [0, 1], post-classified (the thesis's "Iso" columns) or pre-integrated
//! (its "Int"), on OOP, IOM and IOS. Noise is Perlin's improved noise evaluated in the
//! shader (Sect. 4.1.2, one 1D permutation texture); its domain moves with scene time
//! (Eq 4.15's translation). Every DMF but melt and Perlin's fire is 0 outside r_o, so
//! distance leaping toward r_o stays exact (Sect. 4.3.6); those two look the volume up
//! again at a displaced position and refuse it. With `surface` (the mixed mode, Sect. 4.3.5)
//! samples at or inside r_i are marked solid (SOLID + the stored scalar) and the shared
//! library draws them as a lit, opaque iso-surface: per sample when post-classified (Figs
//! 4.16, 4.20), placed in its slab by Eq 3.7 when pre-integrated (Figs 4.18, 4.22).
//! GLSL: glsl/effects/hypertexture.glsl.

use super::{EffectDef, ParamDef, ParamKind, SampleCtx, Stage, TextureData, TextureDecl, Twin, Values};
use crate::noise;
use crate::scene::Classification;
use glam::DVec3;
use std::sync::Arc;

/// Central-difference step of the field gradient fur projects along (src/reference/distance.rs).
pub use super::distance::GRADIENT_STEP;
/// Eq 4.10's sigma: the offset between the three lattices of curly fur's noise vector.
const CURL_SIGMA: DVec3 = DVec3::new(31.0, 67.0, 113.0);
/// The period of the lattice noise (256 cells): the domain offset is reduced by it.
const PERIOD: f64 = 256.0;

pub const DMFS: &[&str] =
    &["none", "fireball", "fire", "lumpy-fire", "electric-storm", "melt", "perlin-fire", "fur", "curly-fur", "file"];

const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "dmf",
        kind: ParamKind::Enum { default: "fireball", options: DMFS },
        doc: "the density modulation function: fireball (Eq 4.12), fire (4.13), lumpy-fire (4.14), electric-storm \
              (4.7), melt (4.8), \
              perlin-fire (4.11), fur (4.9), curly-fur (4.10), none (D alone), or file (yours: `path`)",
    },
    ParamDef {
        name: "path",
        kind: ParamKind::Path { extensions: &["glsl"] },
        doc: "dmf = \"file\": a GLSL file defining `float dmf(float d, vec3 p, float s, vec3 n, float t)` (d: D \
              after bias and gain, p: position, s: stored scalar, n: the field's unit gradient, t: scene time; \
              noise3/4, turbulence3/4, bias, gain in scope), compiled into the variant",
    },
    ParamDef {
        name: "r_i",
        kind: ParamKind::Float { default: 0.59, min: 0.0, max: 1.0 },
        doc: "the field's value at the inner surface (D = 1 at or above it; the field is high inside)",
    },
    ParamDef {
        name: "r_o",
        kind: ParamKind::Float { default: 0.53, min: 0.0, max: 1.0 },
        doc: "the field's value at the soft region's outer boundary (D = 0 at or below it), at most r_i",
    },
    ParamDef {
        name: "bias",
        kind: ParamKind::Float { default: 0.5, min: 0.01, max: 0.99 },
        doc: "bias b of D through the soft region, Eq 2.28 (0.5: none)",
    },
    ParamDef {
        name: "gain",
        kind: ParamKind::Float { default: 0.5, min: 0.01, max: 0.99 },
        doc: "gain g of the biased D, Eq 2.29 (0.5: none)",
    },
    ParamDef {
        name: "frequency",
        kind: ParamKind::Float { default: 8.0, min: 1e-3, max: 1e3 },
        doc: "noise lattice cells per world unit",
    },
    ParamDef {
        name: "octaves",
        kind: ParamKind::Int { default: 4, min: 1, max: 8 },
        doc: "octaves of turbulence (Eq 4.2)",
    },
    ParamDef {
        name: "offset",
        kind: ParamKind::Vec3 { default: [0.0; 3], min: -1e7, max: 1e7 },
        doc: "translation of the noise domain, lattice units",
    },
    ParamDef {
        name: "velocity",
        kind: ParamKind::Vec3 { default: [0.0; 3], min: -1e3, max: 1e3 },
        doc: "motion of the noise domain, lattice units per second of scene time (Eq 4.15's translation)",
    },
    ParamDef {
        name: "rotation_axis",
        kind: ParamKind::Vec3 { default: [0.0, 0.0, 1.0], min: -1.0, max: 1.0 },
        doc: "the axis (through the origin) the noise domain turns about (Eq 4.15's rotation)",
    },
    ParamDef {
        name: "rotation",
        kind: ParamKind::Float { default: 0.0, min: -1e6, max: 1e6 },
        doc: "the noise domain's turn about rotation_axis, degrees (key it, or use spin)",
    },
    ParamDef {
        name: "spin",
        kind: ParamKind::Float { default: 0.0, min: -1e4, max: 1e4 },
        doc: "the noise domain's turn per second of scene time, degrees (Eq 4.15 over time)",
    },
    ParamDef {
        name: "domain",
        kind: ParamKind::Enum { default: "3d", options: &["3d", "4d"] },
        doc: "3d noise, or 4d with phase + speed * time as the fourth axis (Sect. 4.4.2: the domain changes \
              as it moves, not only its place)",
    },
    ParamDef {
        name: "noise",
        kind: ParamKind::Enum { default: "local", options: &["local", "stacked"] },
        doc: "noise evaluated in the shader (Sect. 4.1.2), or, with domain = \"4d\", pre-computed 4D noise as 3D \
              blocks stacked in one texture (Eq 4.16: one block a lattice unit of the fourth axis, the frame \
              floor(phase + speed * time), mirrored in time and space)",
    },
    ParamDef {
        name: "block_size",
        kind: ParamKind::Int { default: 32, min: 8, max: 128 },
        doc: "stacked: texels a side of each 3D block",
    },
    ParamDef {
        name: "blocks",
        kind: ParamKind::Int { default: 8, min: 2, max: 64 },
        doc: "stacked: 3D blocks in the stack (frames of the fourth axis before it mirrors)",
    },
    ParamDef {
        name: "cells",
        kind: ParamKind::Float { default: 4.0, min: 0.25, max: 64.0 },
        doc: "stacked: lattice cells a block covers per axis (mirrored beyond)",
    },
    ParamDef {
        name: "phase",
        kind: ParamKind::Float { default: 0.0, min: -1e7, max: 1e7 },
        doc: "4d: the fourth noise coordinate at time 0, lattice units",
    },
    ParamDef {
        name: "speed",
        kind: ParamKind::Float { default: 0.5, min: -1e3, max: 1e3 },
        doc: "4d: lattice units of the fourth axis per second of scene time",
    },
    ParamDef {
        name: "melt_axis",
        kind: ParamKind::Enum { default: "y", options: &["x", "y", "z"] },
        doc: "melt: the component of p that noise scales (Eq 4.8's p_x)",
    },
    ParamDef {
        name: "melt_direction",
        kind: ParamKind::Enum { default: "up", options: &["up", "down"] },
        doc: "melt: 1 + noise(p) (up) or 1 - noise(p) (down)",
    },
    ParamDef {
        name: "surface",
        kind: ParamKind::Bool { default: false },
        doc: "the mixed mode (Sect. 4.3.5): the inner surface r_i is a lit, opaque iso-surface inside the soft \
              region (pre-integrated: placed in its slab by Eq 3.7, so the two do not overlap)",
    },
    ParamDef {
        name: "surface_color",
        kind: ParamKind::Color { default: [0.9, 0.85, 0.75] },
        doc: "the colour of that surface, lit by Blinn-Phong with the field's gradient",
    },
    ParamDef {
        name: "lump",
        kind: ParamKind::Float { default: 0.1, min: 0.0, max: 1.0 },
        doc: "lumpy-fire: the control constant k of Eq 4.14, alpha = lut_a(fire) - k - fire (the TF's opacity \
              lowered where the fire is dense: lumps)",
    },
    ParamDef {
        name: "shaping",
        kind: ParamKind::Enum { default: "function", options: &["function", "table"] },
        doc: "bias and gain evaluated as functions (Eq 2.28, 2.29) or looked up in the thesis's tables (Fig 4.13: \
              2D textures over the input and the parameter, bilinear)",
    },
    ParamDef {
        name: "soft_normal",
        kind: ParamKind::Enum { default: "field", options: &["field", "density"] },
        doc: "with lighting = true, the normal the soft region is lit with: the distance field's stored gradient \
              (cheap), or central differences of the modulated density (Sect. 4.3.2: the correct gradient, six \
              more DMF evaluations a lit sample)",
    },
    ParamDef {
        name: "curl",
        kind: ParamKind::Float { default: 0.05, min: 0.0, max: 10.0 },
        doc: "curly fur: how far the noise vector offsets p before the projection, world units (Eq 4.10)",
    },
];

const PERM: &str = "hypertexture_perm";

/// The bias and gain tables (Fig 4.13): texel (i, j) holds bias_b(x) (gain_g(x)) at
/// x = i / (N - 1), b = j / (M - 1); sampled at texel centres, bilinear.
const BIAS_LUT: &str = "hypertexture_bias_lut";
const GAIN_LUT: &str = "hypertexture_gain_lut";
const LUT_SIZE: [u32; 3] = [256, 64, 1];

/// Eq 4.16's stack of 3D blocks of 4D noise.
const STACK: &str = "hypertexture_stack";

/// The permutation texture of the noise (a user DMF's included: its prelude declares it),
/// the stack of 4D noise blocks where `noise = "stacked"`, and the bias and gain tables
/// where `shaping = "table"`.
fn textures(v: &Values) -> Vec<TextureDecl> {
    let mut out = vec![super::noise_perm_decl(PERM)];
    if v.choice("noise") == "stacked" {
        let n = v.int("block_size") as u32;
        out.push(TextureDecl {
            name: STACK.into(),
            dim: super::texture::Dim::D3,
            extent: [n, n, n * v.int("blocks") as u32],
            channels: 1,
            filter: super::texture::Filter::Linear,
            wrap: super::texture::Wrap::MirroredRepeat,
        });
    }
    if v.choice("shaping") == "table" {
        for name in [BIAS_LUT, GAIN_LUT] {
            out.push(TextureDecl {
                name: name.into(),
                dim: super::texture::Dim::D2,
                extent: LUT_SIZE,
                channels: 1,
                filter: super::texture::Filter::Linear,
                wrap: super::texture::Wrap::ClampToEdge,
            });
        }
    }
    out
}

fn build_texture(d: &TextureDecl, v: &Values) -> TextureData {
    if d.name == PERM {
        return super::noise_perm_data(d);
    }
    if d.name == STACK {
        let n = d.extent[0] as usize;
        let texels = noise::stacked4(n, d.extent[2] as usize / n, v.float("cells"));
        return TextureData { decl: d.clone(), texels };
    }
    let f = if d.name == BIAS_LUT { bias } else { gain };
    let [n, m, _] = d.extent.map(|e| e as usize);
    let texels = (0..m)
        .flat_map(|j| (0..n).map(move |i| f(j as f64 / (m - 1) as f64, i as f64 / (n - 1) as f64) as f32))
        .collect();
    TextureData { decl: d.clone(), texels }
}

/// A table at (parameter b, input x), as the GPU samples it (texel centres, bilinear).
fn table(t: &TextureData, b: f64, x: f64) -> f64 {
    let [n, m, _] = t.decl.extent.map(|e| e as f64);
    t.sample([(x.clamp(0.0, 1.0) * (n - 1.0) + 0.5) / n, (b * (m - 1.0) + 0.5) / m, 0.0])[0]
}

/// Lumpy fire's post-DMF computation (Eq 4.14) as a change of the TF: the colour of the fire
/// density f is lut(f), its opacity lut_a(f) - k - f; post-classification and the
/// pre-integration table then both see it.
fn transfer(v: &Values, tf: &mut crate::classify::TransferFunction) {
    if v.choice("dmf") != "lumpy-fire" {
        return;
    }
    let k = v.float("lump");
    let n = tf.entries.len();
    for (i, e) in tf.entries.iter_mut().enumerate() {
        let f = i as f64 / (n - 1).max(1) as f64;
        e[3] = (e[3] as f64 - k - f).clamp(0.0, 1.0) as f32;
    }
}

fn check(v: &Values) -> Result<(), (&'static str, String)> {
    match (v.choice("dmf"), v.path("path")) {
        ("file", None) => {
            return Err(("path", "dmf = \"file\" needs `path`, a GLSL file defining `float dmf(...)`".into()));
        }
        ("file", Some(p)) => {
            let text = super::user_glsl::read(p).map_err(|e| ("path", e.to_string()))?;
            if !text.contains("dmf") {
                let e = super::EffectError::UserGlsl { path: p.into(), line: None, why: super::SourceWhy::NoDmf };
                return Err(("path", e.to_string()));
            }
        }
        (other, Some(_)) => {
            return Err((
                "path",
                format!("`path` is for dmf = \"file\", not dmf = \"{other}\": drop it or set dmf = \"file\""),
            ));
        }
        _ => {}
    }
    if v.choice("noise") == "stacked" && v.choice("domain") != "4d" {
        return Err((
            "noise",
            "stacked blocks hold 4D noise (Eq 4.16): set domain = \"4d\" or noise = \"local\"".into(),
        ));
    }
    super::distance::check_radii(v, "inner surface")
}

/// The domain offset at scene time t, reduced in f64 by the noise's period so that float32
/// holds it exactly to its rounding however far the domain has moved.
fn gpu_uniforms(v: &Values, time: f64) -> Values {
    use super::Value;
    let o = DVec3::from(v.vec3("offset")) + DVec3::from(v.vec3("velocity")) * time;
    // The turn and the fourth coordinate at this time, reduced in f64 (by a full turn, by
    // the noise's period) for the same reason.
    let angle = (v.float("rotation") + v.float("spin") * time).rem_euclid(360.0);
    // The stack mirrors its frames with period 2 blocks, local noise repeats every 256.
    let w_period = if v.choice("noise") == "stacked" { 2.0 * v.int("blocks") as f64 } else { PERIOD };
    let w = (v.float("phase") + v.float("speed") * time).rem_euclid(w_period);
    let mut out = v.clone();
    for (name, value) in &mut out.0 {
        match *name {
            "offset" => *value = Value::Vec3(o.to_array().map(|x| x.rem_euclid(PERIOD))),
            "velocity" => *value = Value::Vec3([0.0; 3]),
            "rotation" => *value = Value::Float(angle),
            "phase" => *value = Value::Float(w),
            "spin" | "speed" => *value = Value::Float(0.0),
            _ => {}
        }
    }
    out
}

/// Eq 4.16: noise at domain point q (lattice units) and fourth coordinate w from the stack:
/// the block is the frame floor(w), mirrored over the stack's length; within it, x and y
/// mirror through the sampler, z mirrors here and stays a half texel inside the block so
/// that filtering never blends two frames (GLSL ht_stack).
fn stack_sample(t: &TextureData, cells: f64, q: [f64; 3], w: f64) -> f64 {
    let [n, _, depth] = t.decl.extent.map(|e| e as f64);
    let blocks = depth / n;
    let k = w.floor().rem_euclid(2.0 * blocks);
    let k = if k >= blocks { 2.0 * blocks - 1.0 - k } else { k };
    let z = 1.0 - ((q[2] / cells).rem_euclid(2.0) - 1.0).abs();
    let z = z.clamp(0.5 / n, 1.0 - 0.5 / n);
    t.sample([q[0] / cells, q[1] / cells, (k + z) / blocks])[0]
}

/// Rodrigues' rotation of v about `axis` (normalised; none where it is zero) by `degrees`
/// (GLSL ht_rotate).
fn rotate(v: DVec3, axis: DVec3, degrees: f64) -> DVec3 {
    let len = axis.length();
    if len < 1e-12 || degrees == 0.0 {
        return v;
    }
    let k = axis / len;
    let (s, c) = degrees.to_radians().sin_cos();
    v * c + k.cross(v) * s + k * k.dot(v) * (1.0 - c)
}

/// Every DMF but those that look the volume up again at a displaced position is 0 where
/// D is, at or below r_o.
fn leap_level(v: &Values) -> Option<f64> {
    (!matches!(v.choice("dmf"), "melt" | "perlin-fire")).then(|| v.float("r_o"))
}

/// Eq 2.28.
pub fn bias(b: f64, x: f64) -> f64 {
    x.clamp(0.0, 1.0).powf(b.ln() / 0.5f64.ln())
}

/// Eq 2.29.
pub fn gain(g: f64, x: f64) -> f64 {
    if x < 0.5 {
        0.5 * bias(1.0 - g, 2.0 * x)
    } else {
        1.0 - 0.5 * bias(1.0 - g, 2.0 - 2.0 * x)
    }
}

/// Eq 4.6 on a field high inside.
pub fn object_density(s: f64, ri: f64, ro: f64) -> f64 {
    if s >= ri {
        1.0
    } else if s <= ro {
        0.0
    } else {
        (s - ro) / (ri - ro)
    }
}

fn gradient(v: &Values) -> bool {
    v.boolean("surface")
}

struct Hypertexture {
    dmf: &'static str,
    /// `soft_normal = "density"`.
    density_normal: bool,
    /// `shaping = "table"`: the bias and gain tables.
    tables: Option<(Arc<TextureData>, Arc<TextureData>)>,
    /// A user DMF's file (no twin).
    user: Option<std::path::PathBuf>,
    /// The mixed mode's surface colour, where `surface` is on.
    surface: Option<[f64; 3]>,
    ri: f64,
    ro: f64,
    bias: f64,
    gain: f64,
    frequency: f64,
    octaves: u32,
    offset: DVec3,
    velocity: DVec3,
    rotation_axis: DVec3,
    rotation: f64,
    spin: f64,
    four_d: bool,
    /// `noise = "stacked"`: the stack and the cells a block covers.
    stack: Option<Arc<TextureData>>,
    cells: f64,
    phase: f64,
    speed: f64,
    melt_axis: usize,
    melt_sign: f64,
    curl: f64,
}

impl Hypertexture {
    /// The GPU's scalars are float32: its r_i and r_o are compared as float32.
    fn shaped(&self, s: f64) -> f64 {
        let d = object_density(s, self.ri as f32 as f64, self.ro as f32 as f64);
        match &self.tables {
            Some((b, g)) => table(g, self.gain, table(b, self.bias, d)),
            None => gain(self.gain, bias(self.bias, d)),
        }
    }

    /// Eq 4.15: the noise domain turned, scaled by the frequency and moved.
    fn domain(&self, p: DVec3, time: f64) -> [f64; 3] {
        let turned = rotate(p * self.frequency, self.rotation_axis, self.rotation + self.spin * time);
        (turned + self.offset + self.velocity * time).to_array()
    }

    /// Noise at a domain point: 3D, 4D with the time axis (Sect. 4.4.2), or from the stack of
    /// 4D blocks (Eq 4.16, GLSL ht_stack).
    fn noise_at(&self, q: [f64; 3], time: f64) -> f64 {
        let w = self.phase + self.speed * time;
        match (&self.stack, self.four_d) {
            (Some(t), _) => stack_sample(t, self.cells, q, w),
            (None, true) => noise::perlin4([q[0], q[1], q[2], w]),
            (None, false) => noise::perlin3(q),
        }
    }

    fn turbulence(&self, p: DVec3, time: f64) -> f64 {
        let q = self.domain(p, time);
        let w = self.phase + self.speed * time;
        match (&self.stack, self.four_d) {
            (Some(t), _) => (0..self.octaves)
                .map(|i| {
                    let s = (1u32 << i) as f64;
                    stack_sample(t, self.cells, q.map(|x| x * s), w).abs() / s
                })
                .sum(),
            (None, true) => noise::turbulence4([q[0], q[1], q[2], w], self.octaves),
            (None, false) => noise::turbulence3(q, self.octaves),
        }
    }

    /// p moved along the field's gradient onto r_i (GLSL ht_project).
    fn project(&self, p: DVec3, s: f64, field: &dyn Fn(DVec3) -> f64) -> DVec3 {
        super::distance::project(p, s, self.ri, field)
    }

    fn filament(&self, surface: DVec3, time: f64) -> f64 {
        let n = 0.5 + 0.5 * self.noise_at(self.domain(surface, time), time);
        gain(0.9, bias(0.3, n))
    }
}

impl Hypertexture {
    /// The modulated density at p (the density stage on the stored field there).
    fn at(&self, p: DVec3, time: f64, field: &dyn Fn(DVec3) -> f64) -> f64 {
        self.density(field(p), p, time, field)
    }
}

impl Twin for Hypertexture {
    /// Lit soft regions (`soft_normal = "density"`): minus the gradient of the modulated
    /// density by central differences (GLSL hypertexture_normal); the solid keeps its normal.
    fn normal_in_field(&self, n: DVec3, x: &SampleCtx, field: &dyn Fn(DVec3) -> f64) -> DVec3 {
        if !self.density_normal || x.s >= super::SOLID {
            return n;
        }
        super::distance::density_normal(x.p, &|q| self.at(q, x.time, field)).unwrap_or(n)
    }

    fn solid(&self) -> Option<(f64, [f64; 3])> {
        self.surface.map(|c| (self.ri as f32 as f64, c))
    }

    fn missing(&self) -> Option<String> {
        self.user
            .as_ref()
            .map(|p| format!("the user DMF {} has no f64 twin: the reference is not rendered", p.display()))
    }

    fn density(&self, s: f64, p: DVec3, time: f64, field: &dyn Fn(DVec3) -> f64) -> f64 {
        if self.surface.is_some() && s >= self.ri as f32 as f64 {
            return super::SOLID + s;
        }
        let d = self.shaped(s);
        let h = match self.dmf {
            "none" => d,
            "fireball" => d * (1.0 + self.turbulence(p, time)),
            "fire" | "lumpy-fire" if d > 0.0 => self.turbulence(p, time),
            "electric-storm" if d > 0.0 => self.turbulence(p, time).sin(),
            "melt" => {
                let m = self.melt_sign * self.noise_at(self.domain(p, time), time);
                let mut q = p;
                q[self.melt_axis] *= 1.0 + m;
                self.shaped(field(q))
            }
            "perlin-fire" => self.shaped(field(p * (1.0 + self.turbulence(p, time)))),
            "fur" if d > 0.0 => self.filament(self.project(p, s, field), time) * d,
            "curly-fur" if d > 0.0 => {
                let q = DVec3::from(self.domain(p, time));
                let n = |x: DVec3| self.noise_at(x.to_array(), time);
                let nv = DVec3::new(n(q - CURL_SIGMA), n(q), n(q + CURL_SIGMA));
                let pc = p + gain(0.8, 1.0 - d) * self.curl * nv;
                self.filament(self.project(pc, field(pc), field), time) * d
            }
            _ => 0.0,
        };
        h.clamp(0.0, 1.0)
    }
}

fn twin(v: &Values, textures: &[Arc<TextureData>]) -> Box<dyn Twin> {
    let find = |name: &str| textures.iter().find(|t| t.decl.name == name).cloned();
    Box::new(Hypertexture {
        tables: find(BIAS_LUT).zip(find(GAIN_LUT)),
        dmf: v.choice("dmf"),
        density_normal: v.choice("soft_normal") == "density",
        user: (v.choice("dmf") == "file").then(|| v.path("path").cloned()).flatten(),
        surface: v.boolean("surface").then(|| v.vec3("surface_color")),
        ri: v.float("r_i"),
        ro: v.float("r_o"),
        bias: v.float("bias"),
        gain: v.float("gain"),
        frequency: v.float("frequency"),
        octaves: v.int("octaves") as u32,
        offset: DVec3::from(v.vec3("offset")),
        velocity: DVec3::from(v.vec3("velocity")),
        rotation_axis: DVec3::from(v.vec3("rotation_axis")),
        rotation: v.float("rotation"),
        spin: v.float("spin"),
        four_d: v.choice("domain") == "4d",
        stack: find(STACK),
        cells: v.float("cells"),
        phase: v.float("phase"),
        speed: v.float("speed"),
        melt_axis: ["x", "y", "z"].iter().position(|a| *a == v.choice("melt_axis")).unwrap_or(1),
        melt_sign: if v.choice("melt_direction") == "down" { -1.0 } else { 1.0 },
        curl: v.float("curl"),
    })
}

pub const DEF: EffectDef = EffectDef {
    kind: "hypertexture",
    summary: "hypertexture on a distance field: D(p), bias, gain and a DMF before the TF (thesis Sect. 4.3)",
    glsl: "effects/hypertexture.glsl",
    prefix: "hypertexture",
    stages: &[Stage::Density, Stage::Normal],
    params: PARAMS,
    techniques: super::ALL_TECHNIQUES,
    classifications: &[Classification::Post, Classification::Pre],
    textures,
    build_texture,
    check,
    uniforms: gpu_uniforms,
    leap_level,
    gradient,
    transfer,
    prepared: &["lump", "cells"],
    rates: &["velocity", "spin", "speed"],
    converged: &[],
    twin,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bias_and_gain_are_the_identity_at_one_half_and_keep_the_ends() {
        for x in [0.0, 0.1, 0.37, 0.5, 0.8, 1.0] {
            assert!((bias(0.5, x) - x).abs() < 1e-12 && (gain(0.5, x) - x).abs() < 1e-12);
        }
        for b in [0.1, 0.3, 0.9] {
            assert_eq!(bias(b, 0.0), 0.0);
            assert_eq!(bias(b, 1.0), 1.0);
            // Eq 2.28's defining property: bias_b(1/2) = b.
            assert!((bias(b, 0.5) - b).abs() < 1e-12);
            assert!((gain(b, 0.5) - 0.5).abs() < 1e-12 && gain(b, 0.0) == 0.0 && gain(b, 1.0) == 1.0);
        }
        // gain > 1/2 steepens the middle (Fig 2.21).
        assert!(gain(0.9, 0.4) < 0.4 && gain(0.9, 0.6) > 0.6);
    }

    #[test]
    fn the_object_density_segments_three_regions_and_survives_zero_width() {
        assert_eq!(object_density(0.7, 0.6, 0.5), 1.0);
        assert_eq!(object_density(0.4, 0.6, 0.5), 0.0);
        assert!((object_density(0.55, 0.6, 0.5) - 0.5).abs() < 1e-12);
        // r_i = r_o: the binary segmentation, no division by zero.
        assert_eq!(object_density(0.5, 0.5, 0.5), 1.0);
        assert_eq!(object_density(0.49, 0.5, 0.5), 0.0);
    }

    #[test]
    fn the_gpu_offset_is_reduced_by_the_period_and_carries_the_motion() {
        use super::super::Value;
        let mut v = Values(PARAMS.iter().map(|p| (p.name, p.default_value())).collect());
        let mut set = |name: &str, value: Value| v.0.iter_mut().find(|(n, _)| *n == name).unwrap().1 = value;
        set("offset", Value::Vec3([1e6, 0.0, -3.0]));
        set("velocity", Value::Vec3([0.0, 2.0, 0.0]));
        set("spin", Value::Float(10.0));
        set("speed", Value::Float(0.5));
        let u = gpu_uniforms(&v, 1.5e6);
        let o = u.vec3("offset");
        assert_eq!(o, [1e6f64.rem_euclid(256.0), 3e6f64.rem_euclid(256.0), 253.0]);
        assert_eq!(u.vec3("velocity"), [0.0; 3]);
        assert_eq!((u.float("rotation"), u.float("spin")), ((1.5e7f64).rem_euclid(360.0), 0.0));
        assert_eq!((u.float("phase"), u.float("speed")), ((7.5e5f64).rem_euclid(256.0), 0.0));
    }
}
