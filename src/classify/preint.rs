//! Pre-integrated classification (thesis Sect. 3.3.3, Eqs 3.5, 3.6, 3.8).
//!
//! The model shared with post-classification: the TF's opacity alpha(s) (linear between the
//! 256 entries) is the opacity of one reference step Delta-s, so the extinction per
//! reference step is tau(s) = -ln(1 - alpha(s)). A slab of length r reference steps whose
//! scalar runs linearly from s_f to s_b has (Eq 3.5)
//!   alpha = 1 - exp(-r * int_0^1 tau(s(w)) dw)
//!   C     = r * int_0^1 c(s(w)) tau(s(w)) exp(-r * int_0^w tau(s(w')) dw') dw
//! with associated colour C. At s_f = s_b this is point classification with opacity
//! correction (Eq 2.20): alpha = 1 - (1 - alpha(s))^r, C = c(s) alpha. All integrals are in
//! f64; the near-equal case never divides by s_b - s_f.
//!
//! Three table builders:
//! - `Builder::Brute`: numerical integration of Eq 3.5 for every entry (the reference);
//! - `Builder::Engel`: the closed form with integral functions T and K (Eq 3.6);
//! - `Builder::Lum`: sub-range integration (Eq 3.8): unit sub-ranges integrated once,
//!   opacity-corrected for the span, and composited (O(n^3): an entry of span m composites m);
//! - `Builder::Incremental`: Lum's table in O(n^2) work, each entry from its neighbour toward
//!   the diagonal (span m - 1) rescaled to its share (m - 1) / m of the slab and one more
//!   sub-range, corrected to d / m (Eq 3.8), composited behind it.

use super::opacity::correct_opacity;
use super::tf::{TransferFunction, TF_SIZE};

/// For the integral functions of Eq 3.6 only: opacities are capped at 1 - 1e-15 so that
/// T stays finite (differences of infinities would be NaN). The brute-force and sub-range
/// builders take alpha = 1 as infinite extinction, exactly.
const ALPHA_CAP: f64 = 1.0 - 1e-15;

/// Extinction per reference step for opacity `a`: infinite at a >= 1.
pub fn tau(a: f64) -> f64 {
    if a <= 0.0 {
        0.0
    } else if a >= 1.0 {
        f64::INFINITY
    } else {
        -(-a).ln_1p()
    }
}

/// Scalar position of TF entry k.
fn entry_scalar(k: usize) -> f64 {
    k as f64 / (TF_SIZE - 1) as f64
}

/// The scalars at which the TF has a kink strictly between a and b (either order).
fn breakpoints(a: f64, b: f64) -> impl Iterator<Item = f64> {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let k0 = (lo * (TF_SIZE - 1) as f64).floor() as usize + 1;
    let k1 = (hi * (TF_SIZE - 1) as f64).ceil() as usize;
    (k0..k1.min(TF_SIZE)).map(entry_scalar).filter(move |s| *s > lo && *s < hi)
}

/// Exact slab integral (Eq 3.5) by numerical integration: the slab is split at the TF's
/// breakpoints and each smooth piece is integrated with `substeps` midpoint steps, the
/// transmittance of each step computed exactly for its extinction.
/// Returns associated [r, g, b, alpha].
pub fn slab_exact(tf: &TransferFunction, sf: f64, sb: f64, r: f64, substeps: usize) -> [f64; 4] {
    if r <= 0.0 {
        return [0.0; 4];
    }
    if sf == sb {
        let c = tf.lookup(sf);
        let a = correct_opacity(c[3], r);
        return [c[0] * a, c[1] * a, c[2] * a, a];
    }
    // Knots in w (0..1) along the slab.
    let mut knots = vec![0.0];
    let mut bps: Vec<f64> = breakpoints(sf, sb).map(|s| (s - sf) / (sb - sf)).collect();
    bps.sort_by(f64::total_cmp);
    knots.extend(bps);
    knots.push(1.0);
    let mut transmittance = 1.0f64;
    let mut color = [0.0f64; 3];
    for piece in knots.windows(2) {
        let (w0, w1) = (piece[0], piece[1]);
        let dw = (w1 - w0) / substeps as f64;
        for k in 0..substeps {
            let w = w0 + (k as f64 + 0.5) * dw;
            let c = tf.lookup(sf + (sb - sf) * w);
            let a = -(-(r * tau(c[3]) * dw)).exp_m1();
            for ch in 0..3 {
                color[ch] += transmittance * c[ch] * a;
            }
            transmittance *= 1.0 - a;
        }
    }
    [color[0], color[1], color[2], 1.0 - transmittance]
}

/// The back's share of a slab's opacity (Lum et al.'s weighted lighting of pre-integrated
/// slabs, thesis Sect. 3.3.3): with the slab's absorption dA(w) = tau(s(w)) T(w) r dw along
/// w in [0, 1] (front to back, Eq 3.5), omega = int w dA / int dA, the opacity's first
/// moment; lighting the front with its gradient weighted 1 - omega and the back with its own
/// weighted omega splits the slab's light where it absorbs. Lum weights the diffuse term by
/// the colour's moment (int w c dA) and the specular by the opacity's: the two agree where
/// the TF's chromaticity is constant across the slab, and this one table serves both here
/// (GPU and twin alike). Split at the TF's breakpoints into `substeps` steps a piece, each of
/// constant extinction k, whose moment is exact: T0 (w0 a + (1 - e^-kd (1 + kd)) / k) over a
/// step [w0, w0 + d] entered with transmittance T0 and of opacity a. 0.5 where the slab
/// absorbs nothing.
pub fn slab_back_share(tf: &TransferFunction, sf: f64, sb: f64, r: f64, substeps: usize) -> f64 {
    let mut knots = vec![0.0];
    if sf != sb {
        let mut bps: Vec<f64> = breakpoints(sf, sb).map(|s| (s - sf) / (sb - sf)).collect();
        bps.sort_by(f64::total_cmp);
        knots.extend(bps);
    }
    knots.push(1.0);
    let (mut transmittance, mut absorbed, mut moment) = (1.0f64, 0.0f64, 0.0f64);
    for piece in knots.windows(2) {
        let (w0, w1) = (piece[0], piece[1]);
        let dw = (w1 - w0) / substeps as f64;
        for k in 0..substeps {
            let ws = w0 + k as f64 * dw;
            let kappa = r * tau(tf.lookup(sf + (sb - sf) * (ws + 0.5 * dw))[3]);
            let x = kappa * dw;
            let a = -(-x).exp_m1();
            // The step's own moment about its start, int_0^d u k e^-ku du.
            let inner = if !x.is_finite() {
                0.0
            } else if x < 1e-6 {
                kappa * dw * dw * (0.5 - x / 3.0)
            } else {
                (a - x * (-x).exp()) / kappa
            };
            absorbed += transmittance * a;
            moment += transmittance * (ws * a + inner);
            transmittance *= 1.0 - a;
        }
    }
    if absorbed > 0.0 {
        (moment / absorbed).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// Steps a TF piece of `slab_back_share`, for the GPU's table and the reference alike.
pub const BACK_SHARE_SUBSTEPS: usize = 8;

/// The n x n table of `slab_back_share` the GPU reads (R32F, row j = back scalar), with a
/// progress bar from 512 (2048 x 2048 takes tens of seconds on 2 cores).
pub fn back_share_table(tf: &TransferFunction, ratio: f64, n: usize) -> Vec<f32> {
    let n = n.max(2);
    let g = |k| grid(n, k);
    let bar = (n >= 512).then(|| {
        let bar = indicatif::ProgressBar::new(n as u64);
        bar.set_message(format!("pre-integration weights ({n} x {n})"));
        bar
    });
    let rows = parallel_rows(n, bar.as_ref(), |i, j| {
        [slab_back_share(tf, g(i), g(j), ratio, BACK_SHARE_SUBSTEPS), 0.0, 0.0, 0.0]
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    rows.into_iter().map(|e| e[0] as f32).collect()
}

/// Integral functions of Eq 3.6 at the table's grid points: T(s) = int_0^s tau and
/// K(s) = int_0^s c tau (per channel), in f64. T is closed form on each linear piece;
/// K uses 8-point Gauss-Legendre on each piece.
pub struct IntegralFunctions {
    pub t: Vec<f64>,
    pub k: Vec<[f64; 3]>,
}

/// Closed form of int -ln(1 - x) dx over x in [a, b] for a linear opacity piece,
/// divided by (b - a) when b != a, i.e. the mean extinction over the piece.
fn mean_tau_linear(a: f64, b: f64) -> f64 {
    let a = a.clamp(0.0, ALPHA_CAP);
    let b = b.clamp(0.0, ALPHA_CAP);
    // F(x) = (1 - x) ln(1 - x) - (1 - x) is an antiderivative of -ln(1 - x).
    let f = |x: f64| {
        let u = 1.0 - x;
        u * u.ln() - u
    };
    if (b - a).abs() < 1e-9 {
        tau((0.5 * (a + b)).min(ALPHA_CAP))
    } else {
        (f(b) - f(a)) / (b - a)
    }
}

const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// Scalar of entry k of an n-entry table axis.
fn grid(n: usize, k: usize) -> f64 {
    k as f64 / (n - 1) as f64
}

impl IntegralFunctions {
    /// T and K at an arbitrary scalar: the TF-grid value below it plus the integral over the
    /// rest of its linear piece (closed form for T, Gauss-Legendre for K).
    pub fn at(&self, tf: &TransferFunction, s: f64) -> (f64, [f64; 3]) {
        let m = (TF_SIZE - 1) as f64;
        let x = s.clamp(0.0, 1.0) * m;
        let p = (x.floor() as usize).min(TF_SIZE - 2);
        let u = x - p as f64;
        if u <= 0.0 {
            return (self.t[p], self.k[p]);
        }
        let h = u / m;
        let (e0, e1) = (tf.entries[p], tf.entries[p + 1]);
        let lerp = |ch: usize, v: f64| e0[ch] as f64 * (1.0 - v) + e1[ch] as f64 * v;
        let t = self.t[p] + h * mean_tau_linear(lerp(3, 0.0), lerp(3, u));
        let mut acc = [0.0; 3];
        for (xg, w) in GL8 {
            let v = 0.5 * (xg + 1.0) * u;
            let tt = tau(lerp(3, v).min(ALPHA_CAP));
            for (ch, a) in acc.iter_mut().enumerate() {
                *a += 0.5 * w * lerp(ch, v) * tt;
            }
        }
        (t, [0, 1, 2].map(|ch| self.k[p][ch] + h * acc[ch]))
    }

    pub fn new(tf: &TransferFunction) -> Self {
        let n = TF_SIZE;
        let mut t = vec![0.0; n];
        let mut k = vec![[0.0; 3]; n];
        let h = 1.0 / (n - 1) as f64;
        for i in 1..n {
            let (e0, e1) = (tf.entries[i - 1], tf.entries[i]);
            t[i] = t[i - 1] + h * mean_tau_linear(e0[3] as f64, e1[3] as f64);
            let mut acc = [0.0; 3];
            for (x, w) in GL8 {
                let u = 0.5 * (x + 1.0);
                let c = [0, 1, 2, 3].map(|ch| e0[ch] as f64 * (1.0 - u) + e1[ch] as f64 * u);
                let tt = tau(c[3].min(ALPHA_CAP));
                for ch in 0..3 {
                    acc[ch] += 0.5 * w * c[ch] * tt;
                }
            }
            k[i] = [0, 1, 2].map(|ch| k[i - 1][ch] + h * acc[ch]);
        }
        Self { t, k }
    }
}

/// Engel's closed form (Eq 3.6) for grid entries i (front) and j (back). Departure from
/// the letter: the colour is C = alpha * (K_b - K_f) / (T_b - T_f) (the extinction-weighted
/// mean chromaticity times the slab opacity) instead of d / (s_b - s_f) * (K_b - K_f), so
/// that C <= alpha and the limit s_f = s_b is point classification. That limit is taken
/// exactly for i == j rather than dividing by s_b - s_f.
pub fn engel_entry(tf: &TransferFunction, f: &IntegralFunctions, sf: f64, sb: f64, r: f64) -> [f64; 4] {
    if sf == sb {
        return slab_exact(tf, sf, sf, r, 1);
    }
    let ((tf_, kf), (tb, kb)) = (f.at(tf, sf), f.at(tf, sb));
    let ds = sb - sf;
    let dt = tb - tf_;
    let a = -(-(r * dt / ds)).exp_m1();
    if dt.abs() < 1e-300 {
        return [0.0; 4];
    }
    let c = [0, 1, 2].map(|ch| a * (kb[ch] - kf[ch]) / dt);
    [c[0], c[1], c[2], a]
}

/// A pre-integrated 2D table: `entries[j * n + i]` for front scalar i / (n - 1) and back
/// scalar j / (n - 1), associated RGBA for step ratio `ratio` (dt / ds).
#[derive(Clone, Debug)]
pub struct PreTable {
    pub n: usize,
    pub ratio: f64,
    pub entries: Vec<[f64; 4]>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Builder {
    Brute,
    Engel,
    Lum,
    Incremental,
}

impl PreTable {
    /// Build an n x n table (n >= 2; 256 matches the TF's resolution).
    pub fn build(tf: &TransferFunction, ratio: f64, builder: Builder, n: usize) -> Self {
        let n = n.max(2);
        let g = |k| grid(n, k);
        let bar = progress_bar(builder, n);
        let entries = match builder {
            // 16 midpoint steps per smooth TF piece (each piece is 1/255 of the range wide).
            Builder::Brute => parallel_rows(n, bar.as_ref(), |i, j| slab_exact(tf, g(i), g(j), ratio, 16)),
            Builder::Engel => {
                let f = IntegralFunctions::new(tf);
                parallel_rows(n, bar.as_ref(), |i, j| engel_entry(tf, &f, g(i), g(j), ratio))
            }
            Builder::Lum => lum(tf, ratio, n, bar.as_ref()),
            Builder::Incremental => incremental(tf, ratio, n),
        };
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Self { n, ratio, entries }
    }

    /// Seconds a brute-force table of n x n entries is expected to take, from the rate
    /// measured on the development machine (2 shared cores, lavapipe's host, dev profile):
    /// n = 256 in 3.2 s and n = 512 in 12.2 s, about 22,000 entries a second, quadratic in
    /// n; scaled by the cores available here.
    pub fn brute_seconds(n: usize) -> f64 {
        let cores = std::thread::available_parallelism().map(|t| t.get()).unwrap_or(1) as f64;
        (n * n) as f64 / (BRUTE_ENTRIES_PER_S_PER_CORE * cores)
    }

    pub fn get(&self, i: usize, j: usize) -> [f64; 4] {
        self.entries[j * self.n + i]
    }

    /// Bilinear lookup at arbitrary scalars, as a LINEAR sampler addressed at texel
    /// centres does.
    pub fn lookup(&self, sf: f64, sb: f64) -> [f64; 4] {
        let m = (self.n - 1) as f64;
        let (u, v) = (sf.clamp(0.0, 1.0) * m, sb.clamp(0.0, 1.0) * m);
        let (i, j) = ((u.floor() as usize).min(self.n - 2), (v.floor() as usize).min(self.n - 2));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let (a, b, c, d) = (self.get(i, j), self.get(i + 1, j), self.get(i, j + 1), self.get(i + 1, j + 1));
        [0, 1, 2, 3].map(|k| (a[k] * (1.0 - fu) + b[k] * fu) * (1.0 - fv) + (c[k] * (1.0 - fu) + d[k] * fu) * fv)
    }

    /// RGBA32F texels, row j = back scalar.
    pub fn texels(&self) -> Vec<u8> {
        self.entries.iter().flat_map(|e| e.iter().flat_map(|v| (*v as f32).to_le_bytes())).collect()
    }
}

/// The largest error, any channel, of an n x n table's bilinear lookup for this TF and step
/// ratio: the table against one of 2n - 1 entries a side, whose odd entries are the n grid's
/// midpoints (where bilinear interpolation is furthest from its knots), both by the
/// incremental build. What a sharp TF costs at a table size (`voltex check`).
pub fn bilinear_error(tf: &TransferFunction, ratio: f64, n: usize) -> f64 {
    let n = n.max(2);
    let coarse = PreTable::build(tf, ratio, Builder::Incremental, n);
    let fine = PreTable::build(tf, ratio, Builder::Incremental, 2 * n - 1);
    let m = fine.n;
    let mut worst = 0.0f64;
    for j in 0..m {
        for i in 0..m {
            if i % 2 == 0 && j % 2 == 0 {
                continue; // a knot of both tables
            }
            let e = coarse.lookup(grid(m, i), grid(m, j));
            let f = fine.get(i, j);
            worst = worst.max((0..4).map(|k| (e[k] - f[k]).abs()).fold(0.0, f64::max));
        }
    }
    worst
}

/// The brute-force build rate per core (see `PreTable::brute_seconds`).
pub const BRUTE_ENTRIES_PER_S_PER_CORE: f64 = 11_000.0;
/// The largest brute-force table: 1024 x 1024 takes about 48 s on 2 cores, 2048 x 2048 over
/// three minutes. Brute force is the reference; `engel` and `lum` build large tables fast.
pub const MAX_BRUTE_SIZE: u32 = 1024;

/// A progress bar on stderr for a table that takes seconds (brute force from 256, Engel's
/// and Lum's from 1024: 2048 x 2048 took 1.7 s and 38 s here); hidden when stderr is not a terminal (indicatif's default).
fn progress_bar(builder: Builder, n: usize) -> Option<indicatif::ProgressBar> {
    let slow = match builder {
        Builder::Brute => n >= 256,
        Builder::Engel | Builder::Lum => n >= 1024,
        Builder::Incremental => false,
    };
    slow.then(|| {
        let bar = indicatif::ProgressBar::new(n as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg} {bar:30} {pos}/{len} rows, ETA {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(format!("pre-integration table ({builder:?}, {n} x {n})").to_lowercase());
        bar
    })
}

fn parallel_rows(
    n: usize,
    bar: Option<&indicatif::ProgressBar>,
    f: impl Fn(usize, usize) -> [f64; 4] + Sync,
) -> Vec<[f64; 4]> {
    let mut out = vec![[0.0; 4]; n * n];
    let threads = std::thread::available_parallelism().map(|t| t.get()).unwrap_or(1);
    let rows_per = n.div_ceil(threads);
    std::thread::scope(|s| {
        for (c, chunk) in out.chunks_mut(rows_per * n).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (k, e) in chunk.iter_mut().enumerate() {
                    let j = c * rows_per + k / n;
                    *e = f(k % n, j);
                    if k % n == n - 1 {
                        if let Some(b) = bar {
                            b.inc(1);
                        }
                    }
                }
            });
        }
    });
    out
}

/// Lum et al.'s sub-range build (Eq 3.8): the unit sub-ranges [k, k+1] (both directions)
/// are integrated once for a slab of one reference step; an entry of span m = |j - i| is the
/// front-to-back composite of its m unit sub-ranges, each opacity-corrected to length
/// ratio / m with alpha = 1 - (1 - alpha_s)^(ratio / m) and its colour scaled alike.
fn lum(tf: &TransferFunction, ratio: f64, n: usize, bar: Option<&indicatif::ProgressBar>) -> Vec<[f64; 4]> {
    let g = |k| grid(n, k);
    let (up, down) = unit_subranges(tf, n);
    parallel_rows(n, bar, |i, j| {
        if i == j {
            return slab_exact(tf, g(i), g(i), ratio, 1);
        }
        let m = i.abs_diff(j) as f64;
        let mut acc = [0.0f64; 4];
        let steps: Box<dyn Iterator<Item = [f64; 4]>> =
            if j > i { Box::new((i..j).map(|k| up[k])) } else { Box::new((j..i).rev().map(|k| down[k])) };
        for u in steps {
            let a = correct_opacity(u[3], ratio / m);
            let scale = if u[3] > 0.0 { a / u[3] } else { 0.0 };
            let w = 1.0 - acc[3];
            for ch in 0..3 {
                acc[ch] += w * u[ch] * scale;
            }
            acc[3] += w * a;
        }
        acc
    })
}

/// The unit sub-ranges [k, k + 1] of an n-entry grid integrated once for a slab of one
/// reference step, rising (front k, back k + 1) and falling.
fn unit_subranges(tf: &TransferFunction, n: usize) -> (Vec<[f64; 4]>, Vec<[f64; 4]>) {
    let g = |k| grid(n, k);
    let up = (0..n - 1).map(|k| slab_exact(tf, g(k), g(k + 1), 1.0, 16)).collect();
    let down = (0..n - 1).map(|k| slab_exact(tf, g(k + 1), g(k), 1.0, 16)).collect();
    (up, down)
}

/// Associated colour and opacity of a slab taken as `share` of its length: the opacity exact
/// for the sub-range model (1 - (1 - a)^share, Eq 3.8's correction), the colour scaled with
/// it (the chromaticity kept, as `lum` keeps each sub-range's).
fn rescaled(c: [f64; 4], share: f64) -> [f64; 4] {
    let a = correct_opacity(c[3], share);
    let k = if c[3] > 0.0 { a / c[3] } else { 0.0 };
    [c[0] * k, c[1] * k, c[2] * k, a]
}

/// Lum's table in O(n^2) (`Builder::Incremental`): walking away from the diagonal along each
/// front scalar i, the entry of span m is its neighbour of span m - 1 rescaled to (m - 1) / m
/// of the slab, with the next unit sub-range, corrected to ratio / m (Eq 3.8), composited
/// behind it. Its opacity equals `lum`'s (both are 1 - exp of the same extinction sum); its
/// colour differs where rescaling a composite is not compositing rescaled parts (self-
/// attenuation inside the slab), measured in the tests against brute force.
fn incremental(tf: &TransferFunction, ratio: f64, n: usize) -> Vec<[f64; 4]> {
    let (up, down) = unit_subranges(tf, n);
    let g = |k| grid(n, k);
    let threads = std::thread::available_parallelism().map(|t| t.get()).unwrap_or(1);
    // One column (front scalar i, every back scalar j) a task; entries[j * n + i].
    let columns: Vec<Vec<[f64; 4]>> = std::thread::scope(|s| {
        let tasks: Vec<_> = (0..threads)
            .map(|t| {
                let (up, down) = (&up, &down);
                s.spawn(move || {
                    (t..n)
                        .step_by(threads)
                        .map(|i| {
                            let mut col = vec![[0.0; 4]; n];
                            col[i] = slab_exact(tf, g(i), g(i), ratio, 1);
                            for (dir, sub) in [(1i64, up), (-1i64, down)] {
                                let mut acc = [0.0f64; 4];
                                let mut j = i as i64 + dir;
                                let mut m = 1.0f64;
                                while (0..n as i64).contains(&j) {
                                    let k = if dir > 0 { j as usize - 1 } else { j as usize };
                                    let prev = rescaled(acc, (m - 1.0) / m);
                                    let next = rescaled(sub[k], ratio / m);
                                    let w = 1.0 - prev[3];
                                    acc = [0, 1, 2, 3].map(|c| prev[c] + w * next[c]);
                                    col[j as usize] = acc;
                                    j += dir;
                                    m += 1.0;
                                }
                            }
                            (i, col)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut cols = vec![Vec::new(); n];
        for t in tasks {
            for (i, col) in t.join().expect("a table thread panicked") {
                cols[i] = col;
            }
        }
        cols
    });
    let mut out = vec![[0.0; 4]; n * n];
    for (i, col) in columns.iter().enumerate() {
        for (j, e) in col.iter().enumerate() {
            out[j * n + i] = *e;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spiky() -> TransferFunction {
        TransferFunction::load("spiky").unwrap()
    }

    #[test]
    fn equal_scalars_are_point_classification() {
        let tf = TransferFunction::load("ramp").unwrap();
        for s in [0.0, 0.3, 0.5, 1.0] {
            let e = slab_exact(&tf, s, s, 0.5, 64);
            let a = correct_opacity(tf.lookup(s)[3], 0.5);
            assert!((e[3] - a).abs() < 1e-15);
        }
    }

    #[test]
    fn nearly_equal_scalars_converge_to_the_point_value_without_nan() {
        let tf = spiky();
        for s in [0.1, 0.3, 0.5, 0.7] {
            let point = slab_exact(&tf, s, s, 1.0, 1);
            for eps in [1e-3, 1e-6, 1e-9, 1e-12, 1e-15] {
                let e = slab_exact(&tf, s, s + eps, 1.0, 64);
                assert!(e.iter().all(|v| v.is_finite()));
                for k in 0..4 {
                    assert!((e[k] - point[k]).abs() < 1e3 * eps + 1e-12, "s {s} eps {eps}: {e:?} vs {point:?}");
                }
            }
        }
    }

    #[test]
    fn slab_integral_converges_with_substeps() {
        let tf = spiky();
        let fine = slab_exact(&tf, 0.1, 0.9, 2.0, 4096);
        let coarse = slab_exact(&tf, 0.1, 0.9, 2.0, 64);
        for k in 0..4 {
            assert!((fine[k] - coarse[k]).abs() < 1e-4, "{fine:?} {coarse:?}");
        }
    }

    #[test]
    fn builders_agree_with_brute_force_on_a_spiky_tf() {
        let tf = spiky();
        for ratio in [0.25, 4.0] {
            let brute = PreTable::build(&tf, ratio, Builder::Brute, TF_SIZE);
            // Bounds: Engel's opacity is exact up to the integral functions; its colour
            // neglects self-attenuation inside the slab, an error that grows with the slab's
            // opacity (measured 4.5e-4 at ratio 0.25, 6.2e-3 at 1, 5.7e-2 at 4). Lum's
            // opacity is exact (1e-14); its colour keeps each sub-range's chromaticity when
            // correcting it, which drifts as a sub-range becomes more opaque (measured 8.4e-4
            // at 0.25, 1.1e-3 at 1, 3.1e-2 at 4).
            for (b, tol_alpha, tol_color) in
                [(Builder::Engel, 1e-3, 0.08), (Builder::Lum, 1e-9, 0.05), (Builder::Incremental, 1e-9, 0.05)]
            {
                let t = PreTable::build(&tf, ratio, b, TF_SIZE);
                let (mut max_a, mut max_c): (f64, f64) = (0.0, 0.0);
                for (x, y) in t.entries.iter().zip(&brute.entries) {
                    for k in 0..4 {
                        assert!(x[k].is_finite() && (0.0..=1.0 + 1e-12).contains(&x[k]), "{b:?} {x:?}");
                    }
                    max_a = max_a.max((x[3] - y[3]).abs());
                    max_c = max_c.max((0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max));
                }
                eprintln!("{b:?} ratio {ratio}: max error vs brute force: alpha {max_a:.2e}, colour {max_c:.2e}");
                assert!(max_a < tol_alpha && max_c < tol_color, "{b:?} at ratio {ratio}: {max_a} {max_c}");
                // The diagonal (s_f = s_b exactly) is exact for every builder.
                for i in 0..TF_SIZE {
                    for k in 0..4 {
                        assert!((t.get(i, i)[k] - brute.get(i, i)[k]).abs() < 1e-12);
                    }
                }
            }
        }
    }

    /// The O(n^2) build against the O(n^3) sub-range build it accelerates: the same opacity,
    /// the colour apart by what rescaling a composite changes (measured 9.3e-5 at ratio 0.25,
    /// 1.4e-3 at 1, 1.6e-2 at 4; against brute force both stay within 3.1e-2 at 4, above).
    #[test]
    fn the_incremental_build_is_lums_table() {
        let tf = spiky();
        for ratio in [0.25, 1.0, 4.0] {
            let lum = PreTable::build(&tf, ratio, Builder::Lum, TF_SIZE);
            let inc = PreTable::build(&tf, ratio, Builder::Incremental, TF_SIZE);
            let (mut da, mut dc): (f64, f64) = (0.0, 0.0);
            for (x, y) in inc.entries.iter().zip(&lum.entries) {
                da = da.max((x[3] - y[3]).abs());
                dc = dc.max((0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max));
            }
            eprintln!("ratio {ratio}: incremental against lum: alpha {da:.2e}, colour {dc:.2e}");
            assert!(da < 1e-12 && dc < 0.03, "ratio {ratio}: {da} {dc}");
        }
    }

    /// A spiky TF's bilinear error is large at 256^2 and falls with the table size (measured
    /// 15.5/255 at 256, 13.8/255 at 512, 7.3/255 at 1024, ratio 1); a smooth TF's is small
    /// already (0.24/255 for the ramp at 256).
    #[test]
    fn a_sharp_tf_costs_bilinear_error_that_a_larger_table_reduces() {
        let spiky_256 = bilinear_error(&spiky(), 1.0, 256);
        let spiky_512 = bilinear_error(&spiky(), 1.0, 512);
        let smooth = bilinear_error(&TransferFunction::load("ramp").unwrap(), 1.0, 256);
        eprintln!(
            "spiky 256: {:.1}/255, 512: {:.1}/255; ramp 256: {:.2}/255",
            spiky_256 * 255.0,
            spiky_512 * 255.0,
            smooth * 255.0
        );
        assert!(spiky_256 > 10.0 / 255.0 && spiky_512 < spiky_256 && smooth < 1.0 / 255.0);
    }

    #[test]
    fn the_back_share_is_a_half_for_a_thin_slab_and_front_loaded_for_an_opaque_one() {
        let tf = TransferFunction::load("ramp").unwrap();
        // A thin uniform slab absorbs evenly along its length.
        assert!((slab_back_share(&tf, 0.5, 0.5, 1e-3, 64) - 0.5).abs() < 1e-3);
        // An opaque uniform slab absorbs mostly at its front: about 1 / k for extinction k,
        // whatever the step count (the steps' moments are exact).
        let k = 50.0 * tau(tf.lookup(0.9)[3]);
        for steps in [1, 4, 64] {
            let w = slab_back_share(&tf, 0.9, 0.9, 50.0, steps);
            assert!((w - 1.0 / k).abs() < 1e-9 + 1e-6 / k, "{steps} steps: {w} against {}", 1.0 / k);
        }
        // Rising opacity (transparent front): the back absorbs more; falling: the front.
        let up = slab_back_share(&tf, 0.1, 0.9, 1.0, 16);
        let down = slab_back_share(&tf, 0.9, 0.1, 1.0, 16);
        assert!(up > 0.5 && down < 0.5, "{up} {down}");
        // Nothing absorbed: the midpoint, no NaN.
        assert_eq!(slab_back_share(&tf, 0.0, 0.0, 1.0, 4), 0.5);
        let t = back_share_table(&tf, 1.0, 16);
        assert!(t.len() == 256 && t.iter().all(|w| w.is_finite() && (0.0..=1.0).contains(w)));
    }

    /// The naive closed form (Eq 3.6 to the letter, float32 integral tables, dividing by
    /// s_b - s_f) is what the tests above guard against: it breaks at s_f ~ s_b.
    /// The table size is a parameter: every builder works at any n, and Engel's integral
    /// functions evaluated between TF entries agree with brute force there too.
    #[test]
    fn other_table_sizes() {
        let tf = TransferFunction::load("hydrogen").unwrap();
        for n in [2, 33, 64] {
            let brute = PreTable::build(&tf, 1.0, Builder::Brute, n);
            for b in [Builder::Engel, Builder::Lum, Builder::Incremental] {
                let t = PreTable::build(&tf, 1.0, b, n);
                assert_eq!(t.entries.len(), n * n);
                let max = t.entries.iter().zip(&brute.entries).map(|(x, y)| (x[3] - y[3]).abs()).fold(0.0, f64::max);
                assert!(max < 0.05, "{b:?} n {n}: alpha error {max}");
            }
        }
    }

    #[test]
    fn naive_float32_closed_form_breaks_where_ours_does_not() {
        let tf = TransferFunction::load("ramp").unwrap();
        let f = IntegralFunctions::new(&tf);
        let t32: Vec<f32> = f.t.iter().map(|v| *v as f32).collect();
        // Interpolate T linearly in f32 at arbitrary scalars, as a texture would.
        let t_at = |s: f32| {
            let u = s * 255.0;
            let i = (u.floor() as usize).min(254);
            let fr = u - i as f32;
            t32[i] * (1.0 - fr) + t32[i + 1] * fr
        };
        // s_b = s_f + 1e-8 rounds to s_f in float32: the naive form divides 0 by 0.
        let (sf, sb) = (0.7f64, 0.7f64 + 1e-8);
        let naive = 1.0 - (-(t_at(sb as f32) - t_at(sf as f32)) / (sb as f32 - sf as f32)).exp();
        let ours = slab_exact(&tf, sf, sb, 1.0, 64)[3];
        let point = correct_opacity(tf.lookup(0.7)[3], 1.0);
        assert!((ours - point).abs() < 1e-6, "ours {ours} point {point}");
        assert!(naive.is_nan(), "naive float32 closed form gave {naive}");
    }
}
