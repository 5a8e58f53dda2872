//! The f64 CPU reference renderer: the accuracy yardstick for every GPU technique.
//!
//! Same camera, same sample positions (entry + i * step from an integer count), the same
//! reconstruction (nearest, trilinear or Mitchell-Netravali tricubic, Sect. 2.2) with
//! clamp-to-edge and the same gradient (stored and filtered alike, or on the fly), the same classification (linear TF lookup,
//! opacity correction Eq 2.20, associated colour Eq 2.17), front-to-back compositing
//! (Eq 2.19), early ray termination and Blinn-Phong lighting (Eq 3.9), in double precision,
//! one thread per core.

/// The twins' geometry (distance-field projection, tangent frames) lives with the effects,
/// below this layer; re-exported for the reference's users.
pub use crate::scene::effects::{distance, tangent};

use crate::classify::iso::{self, IsoSurface};
use crate::classify::{correct_opacity, preint, TransferFunction};
use crate::scene::camera::SlicePlanes;
use crate::scene::camera::{intersect_box, Frame};
use crate::scene::effects::{self, SampleCtx};
use crate::scene::Reconstruction;
use crate::scene::{Classification, Light, Prepared, Scene, Technique};
use crate::volume::filter::{self, Kernel};
use crate::volume::{trilinear, trilinear_lerp, Field};
use glam::DVec3;

/// Premultiplied RGBA, row-major from the top-left pixel, and the number of volume samples
/// each ray took (with early termination where the technique has it): the clock-free work
/// counter of the study, in the sampling model the GPU technique shares.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<[f64; 4]>,
    pub samples: Vec<u32>,
    /// Each ray's look-ups of the skip map and the leap distance, as the GPU's counter counts
    /// them (glsl/lib/count.glsl SAMPLE_LOOKUPS): 0 without skipping or leaping.
    pub lookups: Vec<u32>,
}

/// What a ray needs, resolved once per frame.
struct Setup<'a> {
    scene: &'a Scene,
    field: &'a Field,
    normals: Option<&'a [[f32; 3]]>,
    tf: &'a TransferFunction,
    frame: Frame,
    bmin: DVec3,
    bmax: DVec3,
    step: f64,
    ratio: f64,
    light_dir: DVec3,
    /// The twins of the scene's effects, in scene order.
    effects: Vec<effects::Instance>,
    time: f64,
    isos: Vec<IsoSurface>,
    planes: SlicePlanes,
    /// Leaping: the distance field, the margin, one voxel, and Eq 3.4's threshold rule.
    leap: Option<(&'a [f32], f64, f64, bool)>,
    /// An effect's solid interior (`Twin::solid`): its surface's stored scalar and colour.
    solid: Option<(f64, [f64; 3])>,
    /// The reconstruction filter of every volume read.
    kernel: Kernel,
    /// The gradient is computed from the reconstruction where a sample is lit.
    on_the_fly: bool,
    /// `gradient_storage = "separate"`: the stored gradient is read at the lit point itself
    /// (twin of GRADIENT_SEPARATE), not blended from the slab's ends.
    separate: bool,
    /// TF skipping's empty boxes, modelled only where a caller gives them
    /// (`render_skipping`): the samples the ray caster then takes, for its counts.
    skip: Option<SkipBoxes<'a>>,
}

/// TF skipping's empty boxes as the IOS ray caster reads them (glsl/lib/skip.glsl): each
/// block's Chebyshev distance, in blocks, to the nearest occupied one (the low bits,
/// `volume::blocks::DISTANCE_BITS`), an occupied block's entry holding above them which of
/// its half-edge sub-blocks may contribute, on a grid of `grid` blocks of `edge` voxels a
/// side, x fastest. For MIP and MinIP the entries are each block's
/// maximum + margin (minimum - margin) as float bits (`skip_extremum`).
#[derive(Clone, Copy, Debug)]
pub struct SkipBoxes<'a> {
    pub dist: &'a [u32],
    pub grid: [u32; 3],
    pub edge: f64,
}

/// The reconstruction kernel a scene names (twin of the RECONSTRUCTION define).
pub fn kernel(scene: &Scene) -> Kernel {
    match scene.reconstruction {
        Reconstruction::Nearest => Kernel::Nearest,
        Reconstruction::Trilinear => Kernel::Trilinear,
        Reconstruction::Tricubic => Kernel::Cubic { b: scene.cubic_b, c: scene.cubic_c },
    }
}

/// Blinn-Phong as in thesis Eq 3.9, I = Ia + Id Il (N.L) + Il (N.H)^m, with the material
/// colour scaling the ambient and diffuse terms; clamped to [0, 1]. Twin of
/// glsl/lib/lighting.glsl.
pub fn blinn_phong(c: [f64; 3], n: DVec3, l: DVec3, v: DVec3, light: &Light) -> [f64; 3] {
    let h = (l + v).normalize_or_zero();
    let nl = n.dot(l).max(0.0);
    let nh = n.dot(h).max(0.0);
    let spec = light.specular * nh.powf(light.shininess);
    [0, 1, 2]
        .map(|i| (c[i] * (light.ambient + light.diffuse * light.color[i] * nl) + light.color[i] * spec).clamp(0.0, 1.0))
}

/// Eq 3.9 on an associated colour (a pre-integrated slab): specular weighted by the
/// opacity, the result clamped to [0, alpha]. Twin of `blinn_phong_associated` in GLSL.
pub fn blinn_phong_associated(c: [f64; 4], n: DVec3, l: DVec3, v: DVec3, light: &Light) -> [f64; 3] {
    let h = (l + v).normalize_or_zero();
    let nl = n.dot(l).max(0.0);
    let nh = n.dot(h).max(0.0);
    let spec = light.specular * nh.powf(light.shininess);
    [0, 1, 2].map(|i| {
        (c[i] * (light.ambient + light.diffuse * light.color[i] * nl) + c[3] * light.color[i] * spec).clamp(0.0, c[3])
    })
}

/// A sample as fetched: its ray position, where the volume was read (after the position
/// stages) and the scalar (after the density stages).
struct Fetched {
    p: DVec3,
    at: [f64; 3],
    s: f64,
}

impl Setup<'_> {
    /// The scalar at a texture coordinate through the scene's filter (twin of `reconstruct`).
    fn scalar(&self, tc: [f64; 3]) -> f64 {
        match self.kernel {
            Kernel::Trilinear => trilinear_lerp(self.field.dims, tc, |k| self.field.values[k] as f64),
            k => filter::reconstruct(k, self.field.dims, tc, |i| self.field.values[i] as f64),
        }
    }

    /// The gradient at a texture coordinate: the stored gradient normals filtered like the
    /// scalar (not normalised), or computed on the fly from the reconstruction.
    fn gradient(&self, tc: [f64; 3]) -> DVec3 {
        if self.on_the_fly {
            return self.gradient_on_the_fly(tc);
        }
        let normals = self.normals.expect("lit scene without normals");
        if self.kernel != Kernel::Trilinear {
            let ch = |a: usize| filter::reconstruct(self.kernel, self.field.dims, tc, |i| normals[i][a] as f64);
            return DVec3::new(ch(0), ch(1), ch(2));
        }
        let (idx, w) = trilinear(self.field.dims, tc);
        let mut g = DVec3::ZERO;
        for k in 0..8 {
            let n = normals[idx[k]];
            g += w[k] * DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
        }
        g
    }

    /// Twin of `gradient_on_the_fly` (glsl/lib/volume.glsl): central differences (Eq 2.9) of
    /// the reconstruction one voxel either side on each axis, in world units, normalised
    /// (Eq 2.11) or zero below 1e-4 per world unit.
    fn gradient_on_the_fly(&self, tc: [f64; 3]) -> DVec3 {
        let dims = self.field.dims;
        let ext = self.bmax - self.bmin;
        let d = |a: usize| {
            let h = 1.0 / dims[a] as f64;
            let diff = if self.kernel == Kernel::Nearest {
                // The neighbouring voxels by index, as the GLSL (tc +- h would sit on a cell
                // boundary wherever tc does: the first sample on the box face).
                let i = [0, 1, 2].map(|b| filter::nearest_index(dims[b], tc[b]));
                let at = |k: usize| {
                    let mut j = i;
                    j[a] = k;
                    self.field.values[self.field.index(j[0], j[1], j[2])] as f64
                };
                at((i[a] + 1).min(dims[a] - 1)) - at(i[a].saturating_sub(1))
            } else {
                let (mut hi, mut lo) = (tc, tc);
                hi[a] += h;
                lo[a] -= h;
                self.scalar(hi) - self.scalar(lo)
            };
            diff / (2.0 * ext[a] * h)
        };
        let g = DVec3::new(d(0), d(1), d(2));
        if g.length() < 1e-4 {
            DVec3::ZERO
        } else {
            g.normalize()
        }
    }

    /// The gradient between two fetches at weight w (at ray position p = pf + (pb - pf) w):
    /// the stored gradients mixed, as the GPU mixes texels, or, on the fly or with a separate
    /// gradient texture, the gradient at p itself (where the volume is read for p).
    fn gradient_between(&self, ff: &Fetched, fb: &Fetched, w: f64, p: DVec3) -> DVec3 {
        if self.on_the_fly || self.separate {
            let mut q = p;
            for e in &self.effects {
                q = e.twin.position(q, self.time);
            }
            // `gradient` computes on the fly or filters the stored normals at q.
            return self.gradient(self.tc(q));
        }
        self.gradient_at(ff) * (1.0 - w) + self.gradient_at(fb) * w
    }

    /// Outward surface normal from a gradient: minus it, flipped for back faces (`side`
    /// -1), or the view vector where it vanishes (flat regions must not give NaN).
    fn oriented(&self, g: DVec3, v: DVec3, side: f64) -> DVec3 {
        if g.length() < self.scene.normal_epsilon() {
            v
        } else {
            -side * g.normalize()
        }
    }

    fn tc(&self, p: DVec3) -> [f64; 3] {
        let t = (p - self.bmin) / (self.bmax - self.bmin);
        [t.x, t.y, t.z]
    }

    /// One sample at ray position p (twin of `fetch` in glsl/lib/sample.glsl): the position
    /// stages move where the volume is read, the density stages change the scalar.
    fn fetch(&self, p: DVec3) -> Fetched {
        let mut q = p;
        for e in &self.effects {
            q = e.twin.position(q, self.time);
        }
        let at = self.tc(q);
        let mut s = self.scalar(at);
        for e in &self.effects {
            s = e.twin.density(s, p, self.time, &|q| self.scalar(self.tc(q)));
        }
        Fetched { p, at, s }
    }

    /// The surface stages (twin of `surface_color`): albedo, the normal from the stored
    /// gradient g (`side` -1 on a back face) and its stage, Blinn-Phong where `lit`, shade.
    /// Colour in and out non-associated.
    #[allow(clippy::too_many_arguments)]
    fn surface(&self, c: [f64; 4], p: DVec3, s: f64, g: DVec3, v: DVec3, side: f64, lit: bool) -> [f64; 4] {
        if self.effects.is_empty() && !lit {
            return c;
        }
        let x = SampleCtx {
            p,
            tc: DVec3::from(self.tc(p)),
            s,
            g,
            v,
            l: self.light_dir,
            eye: self.frame.eye,
            forward: self.frame.forward,
            time: self.time,
        };
        let mut c = c;
        for e in &self.effects {
            c = e.twin.albedo(c, &x);
        }
        if lit {
            let mut n = self.oriented(g, v, side);
            for e in &self.effects {
                n = e.twin.normal_in_field(n, &x, &|q| self.scalar(self.tc(q)));
            }
            let rgb = blinn_phong([c[0], c[1], c[2]], n, self.light_dir, v, &self.scene.light);
            c = [rgb[0], rgb[1], rgb[2], c[3]];
        }
        for e in &self.effects {
            c = e.twin.shade(c, &x);
        }
        c
    }

    /// The stored gradient at a fetch, zero where the scene stores none.
    fn gradient_at(&self, f: &Fetched) -> DVec3 {
        if self.normals.is_some() || self.on_the_fly {
            self.gradient(f.at)
        } else {
            DVec3::ZERO
        }
    }

    /// A lit first-hit iso-surface sample (twin of `shade_iso`).
    fn shade_iso(&self, f: &Fetched, v: DVec3) -> [f64; 4] {
        let c = [self.scene.iso_color[0], self.scene.iso_color[1], self.scene.iso_color[2], 1.0];
        let c = self.surface(c, f.p, f.s, self.gradient_at(f), v, 1.0, true);
        [c[0], c[1], c[2], 1.0]
    }

    /// The samples known free from ray position p: the leaping rule of glsl/lib/leap.glsl on
    /// the same distance values, read at the nearest voxel (0 where none is, and without
    /// leaping). A leap's look-up is counted in `looks` (lib/leap.glsl leap_at).
    fn leap_samples(&self, p: DVec3, looks: &mut u32) -> usize {
        let Some((dist, margin, voxel, threshold)) = self.leap else { return 0 };
        *looks += 1;
        let free = filter::reconstruct(Kernel::Nearest, self.field.dims, self.tc(p), |k| dist[k] as f64) - margin;
        let k = crate::scene::Scene::leap_ceil(free / self.step);
        let leap = k >= 1.0 && (!threshold || free > voxel);
        if leap {
            k as usize
        } else {
            0
        }
    }

    fn is_solid(&self, f: &Fetched) -> bool {
        self.solid.is_some() && f.s >= effects::SOLID
    }

    /// The lit, opaque surface of an effect's solid interior at a fetch (twin of
    /// `solid_sample` in glsl/lib/sample.glsl), its stored gradient g.
    fn solid_sample(&self, p: DVec3, s: f64, g: DVec3, v: DVec3) -> [f64; 4] {
        let (_, col) = self.solid.expect("a solid");
        let c = self.surface([col[0], col[1], col[2], 1.0], p, s, g, v, 1.0, true);
        [c[0], c[1], c[2], 1.0]
    }

    /// A slab that reaches the solid (twin of `classify_slab` with DENSITY_SOLID): its
    /// surface placed by Eq 3.7 on the stored scalars.
    fn solid_slab(&self, ff: &Fetched, fb: &Fetched, pf: DVec3, pb: DVec3, v: DVec3) -> [f64; 4] {
        let (level, _) = self.solid.expect("a solid");
        let w = if self.is_solid(ff) {
            0.0
        } else {
            let (sf, sb) = (self.scalar(ff.at), fb.s - effects::SOLID);
            if sb > sf {
                ((level - sf) / (sb - sf)).clamp(0.0, 1.0)
            } else {
                1.0
            }
        };
        let g = self.gradient_between(ff, fb, w, pf + (pb - pf) * w);
        self.solid_sample(pf + (pb - pf) * w, ff.s + (fb.s - ff.s) * w, g, v)
    }

    /// Twin of lib/skip.glsl skip_ray and skip_block: the ray in the map's block units (sample
    /// i at b0 + i db), sample i's position u there, and its block, clamped to the grid, with
    /// its map entry: (b0, db, u, block, entry).
    fn skip_block(&self, b: SkipBoxes, i: usize, tc0: DVec3, dtc: DVec3) -> (DVec3, DVec3, DVec3, [u32; 3], u32) {
        let [nx, ny, nz] = self.field.dims;
        let scale = DVec3::new(nx as f64, ny as f64, nz as f64) / b.edge;
        let (b0, db) = (tc0 * scale, dtc * scale);
        let g = b.grid;
        let u = b0 + db * i as f64;
        let blk = [0, 1, 2].map(|a| (u[a].floor().max(0.0) as u32).min(g[a] - 1));
        (b0, db, u, blk, b.dist[(blk[0] + g[0] * (blk[1] + g[1] * blk[2])) as usize])
    }

    /// Twin of lib/skip.glsl exit_box: the first sample index after i that may lie outside the
    /// box lo .. hi (block units), where the ray leaves it through the face it runs toward,
    /// rounded to the sample grid and never past it.
    fn exit_box(i: usize, b0: DVec3, db: DVec3, lo: DVec3, hi: DVec3) -> usize {
        let mut exit = f64::INFINITY;
        for a in 0..3 {
            // Along an axis the ray runs parallel to, the shader's reciprocal step is 1e30 and
            // its side the upper face.
            let parallel = db[a].abs() < 1e-20;
            let up = parallel || db[a] >= 0.0;
            let face = if up { hi[a] } else { lo[a] };
            let inv = if parallel { 1e30 } else { 1.0 / db[a] };
            exit = exit.min((face - b0[a]) * inv);
        }
        // Capped where float32 still counts samples exactly, as the shader's int conversion needs.
        (exit - 0.01).ceil().min(16_777_216.0).max((i + 1) as f64) as usize
    }

    /// Twin of lib/skip.glsl box_exit: `exit_box` for the blocks blk - radius .. blk + radius.
    fn box_exit(i: usize, b0: DVec3, db: DVec3, blk: [u32; 3], radius: f64) -> usize {
        let blk = DVec3::new(blk[0] as f64, blk[1] as f64, blk[2] as f64);
        Self::exit_box(i, b0, db, blk - radius, blk + radius + 1.0)
    }

    /// Twin of lib/skip.glsl skip_to: the first sample index >= i that may lie outside the
    /// empty box around sample i (i itself where its sub-block may contribute, or without a
    /// skip model); tc0 and dtc are the ray's first sample and step in texture coordinates. As
    /// in the shader, the ray is taken to the map's block units (`skip_ray`) and leaves the box
    /// (or, in an occupied block, the empty sub-block) through the face it runs toward.
    fn skip_to(&self, i: usize, tc0: DVec3, dtc: DVec3, looks: &mut u32) -> usize {
        let Some(b) = self.skip else { return i };
        *looks += 1;
        let (b0, db, u, blk, e) = self.skip_block(b, i, tc0, dtc);
        let d = e & crate::volume::blocks::DISTANCE_BITS;
        if d > 0 {
            return Self::box_exit(i, b0, db, blk, (d - 1) as f64);
        }
        // The sub-block, 0 or 1 per axis: the upper half where u - blk >= 0.5.
        let s = [0, 1, 2].map(|a| if u[a] - blk[a] as f64 >= 0.5 { 1.0 } else { 0.0 });
        let bit = (s[0] + 2.0 * s[1] + 4.0 * s[2]) as u32 + crate::volume::blocks::SUB_SHIFT;
        if (e >> bit) & 1 != 0 {
            return i;
        }
        let lo = DVec3::new(blk[0] as f64, blk[1] as f64, blk[2] as f64) + DVec3::from(s) * 0.5;
        Self::exit_box(i, b0, db, lo, lo + 0.5)
    }

    /// Twin of lib/skip.glsl skip_extremum (MIP, MinIP): where the map's entry for sample i's
    /// block (its maximum + margin, or minimum - margin, as float bits) cannot beat the running
    /// extremum m, the first sample that may leave the block; else i (also without a model).
    fn skip_extremum(&self, i: usize, tc0: DVec3, dtc: DVec3, m: f64, min: bool, looks: &mut u32) -> usize {
        let Some(b) = self.skip else { return i };
        *looks += 1;
        let (b0, db, _, blk, bits) = self.skip_block(b, i, tc0, dtc);
        // The GPU compares in float32: the running extremum as it holds it.
        let (e, m) = (f32::from_bits(bits), m as f32);
        if (min && e < m) || (!min && e > m) {
            return i;
        }
        Self::box_exit(i, b0, db, blk, 0.0)
    }

    /// Twin of lib/skip.glsl skip_empty: skip_to followed from box to box, up to n; back = 1
    /// for slabs (slab i joins samples i - 1 and i, the box the one around its front).
    fn skip_empty(&self, mut i: usize, n: usize, back: usize, tc0: DVec3, dtc: DVec3, looks: &mut u32) -> usize {
        while i < n {
            let j = self.skip_to(i - back, tc0, dtc, looks);
            if j <= i {
                break;
            }
            i = j;
        }
        i
    }

    /// The next slab the ray caster evaluates from slab k on (slab k joins samples k and
    /// k + 1, the GPU's slab k + 1), counting its back sample: twin of glsl/ios.frag's
    /// skipping slab loop, which passes the slabs in empty boxes and, after a skip, fetches
    /// the front sample again in a trip of its own (counted too), and the trip after it
    /// looks the slab up once more (skip_empty from it stays). None when the ray ends.
    fn next_slab(
        &self,
        slabs: &[(DVec3, DVec3)],
        k: &mut usize,
        tc0: DVec3,
        dtc: DVec3,
        (taken, looks): (&mut u32, &mut u32),
    ) -> Option<(DVec3, DVec3)> {
        let i = self.skip_empty(*k + 1, slabs.len() + 1, 1, tc0, dtc, looks);
        if i > slabs.len() {
            return None;
        }
        if i != *k + 1 {
            *taken += 1;
            *looks += 1;
        }
        *k = i;
        *taken += 1;
        Some(slabs[i - 1])
    }

    /// A ray's colour, its samples and its look-ups (as `Image`).
    fn ray(&self, px: u32, py: u32) -> ([f64; 4], u32, u32) {
        let s = self.scene;
        let (o, d) = self.frame.ray(px, py, s.width(), s.height());
        let (t0, t1) = intersect_box(o, d, self.bmin, self.bmax);
        let (t0, t1) = (t0.max(0.0), t1.min(self.frame.ray_end()));
        if t0 >= t1 {
            return ([0.0; 4], 0, 0);
        }
        // Where each technique samples, front to back: IOS at entry + i * step along the
        // ray (from an integer count); OOP where the ray meets its view-aligned slices.
        // Slabs: IOS between consecutive samples; OOP from a slice to one step behind it
        // along the view direction (its second texture coordinate set, Fig 3.22).
        // Jittering: the same hashed fraction of a step as glsl/lib/ray.glsl's.
        let j = if s.accel.jitter { crate::scene::camera::pixel_jitter(px, py) } else { 0.0 };
        let points: Vec<DVec3> = match s.technique {
            Technique::Oop => {
                self.planes.ray_hits_shifted(&self.frame, o, d, t0, t1, j).into_iter().map(|t| o + d * t).collect()
            }
            _ => {
                // IOS and IOM start the ray j steps in (glsl/ios.frag, glsl/iom_setup.frag).
                let ts = t0 + j * self.step;
                let n = if ts <= t1 {
                    (((t1 - ts) / self.step).floor() as u64 + 1).min(s.max_samples_per_ray() as u64)
                } else {
                    0
                };
                (0..n).map(|i| o + d * (ts + i as f64 * self.step)).collect()
            }
        };
        // IOS's sample grid in texture coordinates, for the skip model.
        let ext = self.bmax - self.bmin;
        let tc0 = (o + d * (t0 + j * self.step) - self.bmin) / ext;
        let dtc = d * self.step / ext;
        let slabs: Vec<(DVec3, DVec3)> = match s.technique {
            Technique::Oop => points.iter().map(|p| (*p, *p + self.frame.forward * self.step)).collect(),
            _ => points.windows(2).map(|w| (w[0], w[1])).collect(),
        };
        let v = -d;
        let ert = s.effective_ert();
        let lit = s.lighting;
        let mut acc = [0.0f64; 4];
        let mut taken = 0u32;
        let mut looks = 0u32;
        // Front-to-back over (Eq 2.19) of an associated colour; true when ERT stops the ray.
        let mut composite = |c: [f64; 4]| {
            let w = 1.0 - acc[3];
            for k in 0..4 {
                acc[k] += w * c[k];
            }
            acc[3] > ert
        };
        // The iso-value as the GPU holds it (float32), so that an iso-value equal to a voxel
        // value is compared alike.
        let iso = s.iso as f32 as f64;
        match s.classification {
            Classification::Mip | Classification::Minip => {
                // Eq 2.21 over the technique's own sample positions (above), then the TF at
                // the extremum with its own alpha, associated (twin of glsl/lib/mip.glsl).
                // With a skip model, the blocks that cannot beat the running extremum are
                // passed as glsl/ios.frag passes them, one block a trip (skip_extremum).
                let min = s.classification == Classification::Minip;
                let mut d: Option<f64> = None;
                let mut i = 0usize;
                while i < points.len() {
                    if let Some(m) = d {
                        let j = self.skip_extremum(i, tc0, dtc, m, min, &mut looks);
                        if j != i {
                            i = j;
                            continue;
                        }
                    }
                    taken += 1;
                    let x = self.fetch(points[i]).s;
                    d = Some(d.map_or(x, |d| if min { d.min(x) } else { d.max(x) }));
                    i += 1;
                }
                if let Some(d) = d {
                    let c = self.tf.lookup(d);
                    return ([c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]], taken, looks);
                }
            }
            Classification::Post => {
                let mut i = 0usize;
                while i < points.len() {
                    i = self.skip_empty(i, points.len(), 0, tc0, dtc, &mut looks);
                    if i >= points.len() {
                        break;
                    }
                    let p = points[i];
                    i += 1;
                    taken += 1;
                    let f = self.fetch(p);
                    if self.is_solid(&f) {
                        composite(self.solid_sample(p, f.s, self.gradient_at(&f), v));
                        break;
                    }
                    let c = self.tf.lookup(f.s);
                    let a = correct_opacity(c[3], self.ratio);
                    if a <= 0.0 {
                        // Leaping toward an effect's density region (glsl/ios.frag).
                        i += self.leap_samples(p, &mut looks).max(1) - 1;
                        continue;
                    }
                    let g = if lit { self.gradient_at(&f) } else { DVec3::ZERO };
                    let c = self.surface([c[0], c[1], c[2], a], p, f.s, g, v, 1.0, lit);
                    if composite([c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]]) {
                        break;
                    }
                }
            }
            Classification::Iso => {
                let n = points.len();
                let mut i = 0usize;
                'ray: while i < n {
                    // Empty boxes and leaps crossed by look-ups alone, until neither moves
                    // (glsl/ios.frag): leaping passes the landings where the distance field
                    // proves that no hit is near without a volume fetch. Without a skip model
                    // skip_empty does nothing; without leaping leap_samples is 0. The GPU's leap
                    // chain looks up once more where a leap or a skip ends the ray (`ends`).
                    let ends = |looks: &mut u32| *looks += self.leap.is_some() as u32;
                    loop {
                        i = self.skip_empty(i, n, 0, tc0, dtc, &mut looks);
                        if i >= n {
                            ends(&mut looks);
                            break 'ray;
                        }
                        let i0 = i;
                        loop {
                            let k = self.leap_samples(points[i], &mut looks);
                            if k == 0 {
                                break;
                            }
                            i += k;
                            if i >= n {
                                ends(&mut looks);
                                break 'ray;
                            }
                        }
                        // Without skipping, one leap chain (glsl/ios.frag loops again only
                        // where a skip may follow a leap).
                        if i == i0 || self.skip.is_none() {
                            break;
                        }
                    }
                    let p = points[i];
                    taken += 1;
                    let f = self.fetch(p);
                    if f.s >= iso {
                        return (self.shade_iso(&f, v), taken, looks);
                    }
                    i += 1;
                }
            }
            Classification::Pre => {
                // The exact slab integral (Eq 3.5) of each slab, with the scalar linear along
                // it, instead of the GPU's 256^2 table; lit and textured at the slab centre
                // on its colour divided by its opacity, then associated again.
                taken = 1;
                let mut k = 0usize;
                while let Some((pf, pb)) = self.next_slab(&slabs, &mut k, tc0, dtc, (&mut taken, &mut looks)) {
                    let (ff, fb) = (self.fetch(pf), self.fetch(pb));
                    if self.is_solid(&ff) || self.is_solid(&fb) {
                        composite(self.solid_slab(&ff, &fb, pf, pb, v));
                        break;
                    }
                    let c = preint::slab_exact(self.tf, ff.s, fb.s, self.ratio, 16);
                    if c[3] > 0.0 {
                        let u = [c[0] / c[3], c[1] / c[3], c[2] / c[3], c[3]];
                        let u = if s.preint_weighted() {
                            // Lum's weighted lighting: each end lit with its own gradient,
                            // weighted by the back's share of the slab's opacity (exact here).
                            let w =
                                preint::slab_back_share(self.tf, ff.s, fb.s, self.ratio, preint::BACK_SHARE_SUBSTEPS);
                            let uf = self.surface(u, pf, ff.s, self.gradient_at(&ff), v, 1.0, true);
                            let ub = self.surface(u, pb, fb.s, self.gradient_at(&fb), v, 1.0, true);
                            [0, 1, 2, 3].map(|k| uf[k] * (1.0 - w) + ub[k] * w)
                        } else {
                            let g =
                                if lit { self.gradient_between(&ff, &fb, 0.5, 0.5 * (pf + pb)) } else { DVec3::ZERO };
                            self.surface(u, 0.5 * (pf + pb), 0.5 * (ff.s + fb.s), g, v, 1.0, lit)
                        };
                        if composite([u[0] * u[3], u[1] * u[3], u[2] * u[3], u[3]]) {
                            break;
                        }
                    }
                }
            }
            Classification::MultiIso => {
                // Exact crossings (Eq 3.7 on the exact scalars).
                taken = 1;
                let mut k = 0usize;
                while let Some((pf, pb)) = self.next_slab(&slabs, &mut k, tc0, dtc, (&mut taken, &mut looks)) {
                    let (ff, fb) = (self.fetch(pf), self.fetch(pb));
                    if let Some(x) = iso::first_crossing(&self.isos, ff.s, fb.s) {
                        let surf = &self.isos[x.index];
                        let g = self.gradient_between(&ff, &fb, x.weight, pf + (pb - pf) * x.weight);
                        let side = if x.front { 1.0 } else { -1.0 };
                        let face = if x.front { surf.front } else { surf.back_color() };
                        let sx = ff.s + (fb.s - ff.s) * x.weight;
                        let c = [face[0], face[1], face[2], surf.opacity];
                        let c = self.surface(c, pf + (pb - pf) * x.weight, sx, g, v, side, true);
                        if composite([c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]]) {
                            break;
                        }
                    }
                }
            }
        }
        (acc, taken, looks)
    }
}

/// Samples along each ray in IOS sampling with no early termination: floor((t1 - t0) /
/// step) + 1 inside the box (0 for a miss), the work of a plain march.
pub fn full_ray_samples(scene: &Scene, prep: &Prepared) -> Vec<u32> {
    let e = prep.field.box_extent();
    let half = DVec3::new(e[0], e[1], e[2]) * 0.5;
    let frame = scene.camera.frame(scene.width(), scene.height());
    let step = scene.step();
    let mut out = Vec::with_capacity((scene.width() * scene.height()) as usize);
    for py in 0..scene.height() {
        for px in 0..scene.width() {
            let (o, d) = frame.ray(px, py, scene.width(), scene.height());
            let (t0, t1) = intersect_box(o, d, -half, half);
            let (t0, t1) = (t0.max(0.0), t1.min(frame.ray_end()));
            out.push(if t0 >= t1 {
                0
            } else {
                (((t1 - t0) / step).floor() as u64 + 1).min(scene.max_samples_per_ray() as u64) as u32
            });
        }
    }
    out
}

/// Why the reference cannot stand for the GPU on `scene` (an effect without an f64 twin:
/// user GLSL), in one line; None: it can.
pub fn missing_twin(scene: &Scene, prep: &Prepared) -> Option<String> {
    effects::instances(scene, &prep.effect_textures).iter().find_map(|e| e.twin.missing())
}

/// Render `scene` on the CPU in f64.
pub fn render(scene: &Scene, prep: &Prepared) -> Image {
    render_with(scene, prep, effects::instances(scene, &prep.effect_textures))
}

/// Render `scene` with these effect twins in place of the scene's own (a test's deliberately
/// broken twin must fail the comparison the right one passes).
pub fn render_with(scene: &Scene, prep: &Prepared, instances: Vec<effects::Instance>) -> Image {
    render_setup(scene, prep, instances, None)
}

/// Render `scene` (IOS) as its ray caster samples with TF skipping on these empty boxes: the
/// same image as without them where the boxes are right, and the samples per ray that the
/// GPU's counter should show (Fig 3.11).
pub fn render_skipping(scene: &Scene, prep: &Prepared, boxes: SkipBoxes) -> Image {
    render_setup(scene, prep, effects::instances(scene, &prep.effect_textures), Some(boxes))
}

fn render_setup(scene: &Scene, prep: &Prepared, instances: Vec<effects::Instance>, skip: Option<SkipBoxes>) -> Image {
    let e = prep.field.box_extent();
    let half = DVec3::new(e[0], e[1], e[2]) * 0.5;
    let frame = scene.camera.frame(scene.width(), scene.height());
    let solid = instances.iter().find_map(|e| e.twin.solid());
    let setup = Setup {
        skip,
        solid,
        kernel: kernel(scene),
        on_the_fly: scene.gradient_on_the_fly(),
        separate: scene.gradient_separate(),
        scene,
        field: &prep.field,
        normals: prep.normals.as_deref(),
        tf: &prep.tf,
        frame,
        bmin: -half,
        bmax: half,
        step: scene.step(),
        ratio: scene.step() / prep.field.reference_step(),
        light_dir: frame.view_to_world(scene.light.direction),
        effects: instances,
        time: scene.time,
        isos: scene.sorted_isos_f32(),
        planes: SlicePlanes::new(&frame, half.length(), scene.step()),
        leap: prep.leap_distance.as_deref().map(|d| {
            let world = prep.field.physical_extent().iter().copied().fold(0.0, f64::max);
            let voxel = prep.field.spacing.iter().copied().fold(f64::INFINITY, f64::min) / world;
            (d, scene.leap_margin(&prep.field), voxel, scene.accel.leap_rule == crate::scene::LeapRule::Threshold)
        }),
    };
    let (w, h) = (scene.width() as usize, scene.height() as usize);
    let mut out = vec![([0.0; 4], 0u32, 0u32); w * h];
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(h.max(1));
    let rows_per = h.div_ceil(threads);
    std::thread::scope(|sc| {
        for (chunk_i, chunk) in out.chunks_mut(rows_per * w).enumerate() {
            let setup = &setup;
            sc.spawn(move || {
                for (k, px) in chunk.iter_mut().enumerate() {
                    let y = chunk_i * rows_per + k / w;
                    *px = setup.ray((k % w) as u32, y as u32);
                }
            });
        }
    });
    let (mut rgba, mut samples, mut lookups) =
        (Vec::with_capacity(w * h), Vec::with_capacity(w * h), Vec::with_capacity(w * h));
    for (c, t, l) in out {
        rgba.push(c);
        samples.push(t);
        lookups.push(l);
    }
    Image { width: scene.width(), height: scene.height(), rgba, samples, lookups }
}
