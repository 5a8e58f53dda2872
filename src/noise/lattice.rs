//! The integer lattice shared by every noise primitive: Ken Perlin's permutation table, the
//! split of a coordinate into a wrapped cell index and a fractional part, the quintic fade
//! curve, and the reduction of offsets modulo the period (thesis Sect. 4.1.2: "a permutation
//! table that defines a list of random integers ... 256 entries ... in the 0, ..., 255 range").

/// The lattice period of every noise function in this module, in lattice units per axis.
pub const PERIOD: f64 = 256.0;

/// Ken Perlin's standard permutation of 0..=255 ("Improving Noise", SIGGRAPH 2002). The GLSL
/// twin (glsl/lib/noise.glsl, `NOISE_PERM`) holds the same 256 numbers; tests/noise_glsl.rs
/// checks that the two tables agree.
#[rustfmt::skip]
pub const PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225,
    140, 36, 103, 30, 69, 142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148,
    247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219, 203, 117, 35, 11, 32,
    57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122,
    60, 211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54,
    65, 25, 63, 161, 1, 216, 80, 73, 209, 76, 132, 187, 208, 89, 18, 169,
    200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173, 186, 3, 64,
    52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212,
    207, 206, 59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213,
    119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9,
    129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104,
    218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162, 241,
    81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157,
    184, 84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93,
    222, 114, 67, 29, 24, 72, 243, 141, 128, 195, 78, 66, 215, 61, 156, 180,
];

/// The permutation doubled, as in Perlin's reference, so that `P[P[x] + y]` with x, y in
/// 0..=255 needs no second wrap (the index is at most 510).
pub(crate) const P: [u8; 512] = {
    let mut p = [0u8; 512];
    let mut i = 0;
    while i < 512 {
        p[i] = PERMUTATION[i & 255];
        i += 1;
    }
    p
};

/// Split one coordinate into its cell index modulo 256 and its fractional part in [0, 1]
/// (1 only by rounding, for tiny negatives: -1e-20 is cell 255 at 1.0, which is the same
/// point as cell 0 at 0.0, and the noise is continuous there).
///
/// Both are exact for every finite f64: `x - floor(x)` is exact, and `floor(x) mod 256`
/// is computed in f64 (`rem_euclid` of an integer-valued double by a power of two is exact),
/// so no integer conversion ever overflows. Beyond 2^52 every double is an integer: the
/// fractional part is 0 and the coordinate lies on the lattice in that axis.
#[inline]
pub(crate) fn split(x: f64) -> (usize, f64) {
    let fl = x.floor();
    (fl.rem_euclid(PERIOD) as usize & 255, x - fl)
}

/// Perlin's improved fade curve 6t^5 - 15t^4 + 10t^3: zero first and second derivatives at
/// the lattice, so the noise is C2 across cell faces.
#[inline]
pub(crate) fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline]
pub(crate) fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// An offset reduced modulo the period 256, into [0, 256).
///
/// Every noise function here has period 256 in every axis, so
/// `noise(p + o) == noise(p + reduce_offset(o))` (up to the rounding of the addition). The
/// reduction is done in f64, where it is exact, and the result is a number below 256, which
/// float32 holds to within its rounding (about 1.5e-5). This is how coordinates near 1e6 stay
/// exact on the GPU: float32 holds integers only up to 2^24 and has 1/16 resolution near 1e6,
/// so a shader handed `p + 1e6` would see positions quantised to 1/16 of a cell; handed
/// `p + reduce_offset(1e6)` it sees the same lattice cells (the hash wraps at 256) at full
/// resolution, and the lattice hash does not come apart.
///
/// A non-finite offset reduces to 0.
pub fn reduce_offset(o: f64) -> f64 {
    if !o.is_finite() {
        return 0.0;
    }
    let r = o.rem_euclid(PERIOD);
    // rem_euclid of a tiny negative number can round up to exactly 256.
    if r >= PERIOD {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_is_a_permutation_of_0_to_255() {
        let mut seen = [false; 256];
        for &v in &PERMUTATION {
            assert!(!seen[v as usize], "{v} appears twice");
            seen[v as usize] = true;
        }
        assert_eq!(P[256..], PERMUTATION[..]);
    }

    #[test]
    fn split_is_exact_and_wraps_for_any_finite_input() {
        assert_eq!(split(3.25), (3, 0.25));
        assert_eq!(split(-0.25), (255, 0.75));
        assert_eq!(split(-1e-20), (255, 1.0));
        assert_eq!(split(256.5), (0, 0.5));
        assert_eq!(split(-256.0), (0, 0.0));
        // 1e6 = 3906 * 256 + 64.
        assert_eq!(split(1e6 + 0.5), (64, 0.5));
        assert_eq!(split(-1e6 - 0.5), (256 - 65, 0.5));
        assert_eq!(split(1e30).1, 0.0);
        assert_eq!(split(-1e30).1, 0.0);
        assert!(split(f64::MAX).0 < 256);
    }

    #[test]
    fn reduce_offset_lands_in_the_period() {
        let r = reduce_offset(1e6 + 0.3);
        assert!((r - 64.3).abs() < 1e-9, "{r}");
        assert!((reduce_offset(-0.5) - 255.5).abs() < 1e-12);
        for o in [-1e-300, -1e-20, 0.0, 255.999, 256.0, 1e30, -1e30, f64::MAX, f64::MIN] {
            let r = reduce_offset(o);
            assert!((0.0..PERIOD).contains(&r), "{o} -> {r}");
        }
        assert_eq!(reduce_offset(f64::NAN), 0.0);
        assert_eq!(reduce_offset(f64::INFINITY), 0.0);
    }

    #[test]
    fn fade_has_flat_ends() {
        assert_eq!(fade(0.0), 0.0);
        assert_eq!(fade(1.0), 1.0);
        assert_eq!(fade(0.5), 0.5);
        let e = 1e-4;
        assert!(fade(e) < 20.0 * e * e * e);
        assert!(1.0 - fade(1.0 - e) < 20.0 * e * e * e);
    }
}
