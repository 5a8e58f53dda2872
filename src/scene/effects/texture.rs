//! Effect-owned textures: what an effect declares (dimension, extent, channels, filter,
//! wrap), the texels its CPU builder makes, an in-process cache for builders that are slow,
//! and the f64 twin of the GPU's filtered fetch so the reference samples the very same
//! texels. The builders (src/render/) turn a declaration into an image and a sampler; the
//! bindings follow from the order of the declarations.

use std::sync::{Arc, Mutex, OnceLock};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dim {
    D1,
    D2,
    D3,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Filter {
    Nearest,
    Linear,
}

/// Addressing outside [0, 1], as Vulkan's sampler address modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wrap {
    ClampToEdge,
    Repeat,
    /// Thesis Sect. 4.1.1: a noise block repeated without a border seam in its values (their
    /// derivative across an edge mirrors: see [`mirrored_sign`]).
    MirroredRepeat,
}

/// The sign a derivative takes in the tile of MIRRORED_REPEAT that holds the normalised
/// coordinate `s` (thesis Sect. 4.1.1): +1 in even tiles (..., [-2, -1), [0, 1), [2, 3), ...)
/// and -1 in the odd ones, where the block is read reflected, f(2k - s). A block that stores
/// a gradient must flip that component there; the fetch alone returns the unreflected one.
pub fn mirrored_sign(s: f64) -> f64 {
    if s.floor().rem_euclid(2.0) == 1.0 {
        -1.0
    } else {
        1.0
    }
}

/// A texture an effect owns, as its shader names it.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct TextureDecl {
    /// The GLSL sampler name (unique in a scene: the effect's prefix comes first).
    pub name: String,
    pub dim: Dim,
    pub extent: [u32; 3],
    /// 1 (R32_SFLOAT) or 4 (R32G32B32A32_SFLOAT).
    pub channels: u32,
    pub filter: Filter,
    pub wrap: Wrap,
}

impl TextureDecl {
    pub fn texel_count(&self) -> usize {
        self.extent.iter().map(|&e| e as usize).product()
    }

    pub fn bytes(&self) -> u64 {
        self.texel_count() as u64 * self.channels as u64 * 4
    }

    pub fn glsl_sampler(&self) -> &'static str {
        match self.dim {
            Dim::D1 => "sampler1D",
            Dim::D2 => "sampler2D",
            Dim::D3 => "sampler3D",
        }
    }
}

/// A declaration and its texels: x fastest, then y, then z; channels interleaved.
#[derive(Debug)]
pub struct TextureData {
    pub decl: TextureDecl,
    pub texels: Vec<f32>,
}

impl TextureData {
    pub fn upload_bytes(&self) -> Vec<u8> {
        self.texels.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn texel(&self, i: [usize; 3]) -> [f64; 4] {
        let [w, h, _] = self.decl.extent.map(|e| e as usize);
        let c = self.decl.channels as usize;
        let base = ((i[2] * h + i[1]) * w + i[0]) * c;
        let mut out = [0.0; 4];
        for (k, o) in out.iter_mut().enumerate().take(c) {
            *o = self.texels[base + k] as f64;
        }
        out
    }

    /// The f64 twin of `texture(sampler, coord)` at level 0 with this texture's filter and
    /// wrap (Vulkan's rules: u = coord * size - 0.5 for LINEAR, texel indices wrapped after).
    /// Unused coordinates of lower dimensions are ignored; unused channels read 0.
    pub fn sample(&self, coord: [f64; 3]) -> [f64; 4] {
        let dims = match self.decl.dim {
            Dim::D1 => 1,
            Dim::D2 => 2,
            Dim::D3 => 3,
        };
        let size = self.decl.extent.map(|e| e as i64);
        let wrap = |i: i64, n: i64| -> usize {
            (match self.decl.wrap {
                Wrap::ClampToEdge => i.clamp(0, n - 1),
                Wrap::Repeat => i.rem_euclid(n),
                Wrap::MirroredRepeat => {
                    let t = i.rem_euclid(2 * n);
                    if t < n {
                        t
                    } else {
                        2 * n - 1 - t
                    }
                }
            }) as usize
        };
        // Per axis: the two texel indices and the weight of the second.
        let mut axes = [(0usize, 0usize, 0.0f64); 3];
        for a in 0..dims {
            let n = size[a];
            let c = coord[a];
            axes[a] = match self.decl.filter {
                Filter::Nearest => {
                    let i = wrap((c * n as f64).floor() as i64, n);
                    (i, i, 0.0)
                }
                Filter::Linear => {
                    let u = c * n as f64 - 0.5;
                    let i0 = u.floor();
                    (wrap(i0 as i64, n), wrap(i0 as i64 + 1, n), u - i0)
                }
            };
        }
        let mut out = [0.0; 4];
        for corner in 0..(1usize << dims) {
            let mut idx = [0usize; 3];
            let mut w = 1.0;
            for (a, (i0, i1, f)) in axes.iter().enumerate().take(dims) {
                let hi = corner >> a & 1 == 1;
                idx[a] = if hi { *i1 } else { *i0 };
                w *= if hi { *f } else { 1.0 - *f };
            }
            if w == 0.0 {
                continue;
            }
            let t = self.texel(idx);
            for k in 0..4 {
                out[k] += w * t[k];
            }
        }
        out
    }
}

/// The cache's budget in texel bytes. Past it, the textures no one else holds are dropped,
/// least recently used first: a slider drag in the demo builds one texture per value, and
/// they used to pile up for the life of the process.
const CACHE_BYTES: usize = 256 << 20;

/// Cached textures, least recently used first.
type Cache = Mutex<Vec<(String, Arc<TextureData>)>>;

/// Build a texture once per process for the same key (the effect's kind, the declaration
/// and the values the texels depend on): the study and the demo rebuild renderers often.
pub fn cached(key: String, build: impl FnOnce() -> TextureData) -> Arc<TextureData> {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    cached_in(CACHE.get_or_init(Cache::default), CACHE_BYTES, key, build)
}

fn cached_in(cache: &Cache, budget: usize, key: String, build: impl FnOnce() -> TextureData) -> Arc<TextureData> {
    {
        let mut c = cache.lock().unwrap();
        if let Some(i) = c.iter().position(|(k, _)| *k == key) {
            let hit = c.remove(i);
            let t = hit.1.clone();
            c.push(hit);
            return t;
        }
    }
    let t = Arc::new(build());
    let mut c = cache.lock().unwrap();
    c.push((key, t.clone()));
    let bytes = |c: &[(String, Arc<TextureData>)]| c.iter().map(|(_, t)| t.texels.len() * 4).sum::<usize>();
    while bytes(&c) > budget {
        // The oldest texture only the cache holds (a renderer's own stays until it drops it).
        match c.iter().position(|(_, t)| Arc::strong_count(t) == 1) {
            Some(i) => {
                c.remove(i);
            }
            None => break,
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(n: usize, v: f32) -> TextureData {
        let mut t = line(Wrap::ClampToEdge);
        t.texels = vec![v; n];
        t
    }

    #[test]
    fn the_cache_drops_unheld_textures_past_its_budget_least_recent_first() {
        let cache = Cache::default();
        let budget = 3 * 4 * 100; // three textures of 100 texels
        let mut builds = 0;
        let get = |key: &str, builds: &mut i32| {
            cached_in(&cache, budget, key.into(), || {
                *builds += 1;
                of(100, 1.0)
            })
        };
        let held = get("a", &mut builds);
        for k in ["b", "c", "d", "e"] {
            get(k, &mut builds);
        }
        assert_eq!(builds, 5);
        // "a" is held by its renderer: kept. "b" and "c" were the least recent unheld: gone.
        get("a", &mut builds);
        get("e", &mut builds);
        assert_eq!(builds, 5, "held and recent textures are served from the cache");
        get("b", &mut builds);
        assert_eq!(builds, 6, "an evicted texture is built again");
        assert!(cache.lock().unwrap().iter().map(|(_, t)| t.texels.len() * 4).sum::<usize>() <= budget);
        drop(held);
    }

    fn line(wrap: Wrap) -> TextureData {
        TextureData {
            decl: TextureDecl {
                name: "t".into(),
                dim: Dim::D1,
                extent: [4, 1, 1],
                channels: 1,
                filter: Filter::Linear,
                wrap,
            },
            texels: vec![0.0, 1.0, 2.0, 3.0],
        }
    }

    #[test]
    fn linear_fetch_hits_texel_centres_and_wraps_like_vulkan() {
        let t = line(Wrap::ClampToEdge);
        assert_eq!(t.sample([0.125, 0.0, 0.0])[0], 0.0);
        assert_eq!(t.sample([0.25, 0.0, 0.0])[0], 0.5);
        assert_eq!(t.sample([1.5, 0.0, 0.0])[0], 3.0);
        let r = line(Wrap::Repeat);
        // Between the last texel and the first.
        assert!((r.sample([1.0, 0.0, 0.0])[0] - 1.5).abs() < 1e-12);
        let m = line(Wrap::MirroredRepeat);
        // Mirrored: symmetric about the edge, continuous across it.
        for d in [0.01, 0.1, 0.3] {
            assert!((m.sample([1.0 + d, 0.0, 0.0])[0] - m.sample([1.0 - d, 0.0, 0.0])[0]).abs() < 1e-12);
            assert!((m.sample([-d, 0.0, 0.0])[0] - m.sample([d, 0.0, 0.0])[0]).abs() < 1e-12);
        }
        assert_eq!(m.sample([1.0, 0.0, 0.0])[0], 3.0);
    }

    #[test]
    fn the_mirrored_sign_is_the_slope_of_the_mirrored_fetch() {
        // The line holds 0, 1, 2, 3: slope +1 texel a texel where it is read forwards.
        let m = line(Wrap::MirroredRepeat);
        for s in [-2.7, -1.6, -1.3, -0.6, -0.3, 0.3, 0.6, 1.3, 1.6, 2.3, 2.6, 3.4, 5.3] {
            let h = 1e-3;
            let slope = (m.sample([s + h, 0.0, 0.0])[0] - m.sample([s - h, 0.0, 0.0])[0]) / (2.0 * h) / 4.0;
            assert!((slope - mirrored_sign(s)).abs() < 1e-9, "at {s}: slope {slope}, sign {}", mirrored_sign(s));
        }
        assert_eq!(mirrored_sign(1.0), -1.0, "a tile owns its lower edge");
        assert_eq!(mirrored_sign(-1.0), -1.0);
        assert_eq!(mirrored_sign(2.0), 1.0);
    }
}
