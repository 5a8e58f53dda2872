//! Iso-surface tables for slab rendering (thesis Sect. 3.3.3, Eq 3.7, Fig 3.15).
//!
//! For a slab from front scalar s_f to back scalar s_b, the first iso-surface crossed wins:
//! going up (s_f < s_b) the smallest iso-value in (s_f, s_b], going down the largest in
//! [s_b, s_f). Its interpolation weight is Eq 3.7, w = (s_iso - s_f) / (s_b - s_f), in
//! [0, 1]; a front face (going up) takes the iso-surface's front colour, a back face its back
//! colour. Each iso-surface has its own opacity, so semi-transparent surfaces composite. The
//! weights live in their own texture (with the iso index), so the colour table keeps all four
//! channels: the thesis explains that folding the weight into alpha sacrifices opacity.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoSurface {
    /// Iso-value in the normalised [0, 1] scalar range.
    pub value: f64,
    /// Colour seen where the ray enters the surface going up in scalar.
    pub front: [f64; 3],
    /// Colour seen where the ray leaves it (going down); defaults to the front colour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub back: Option<[f64; 3]>,
    #[serde(default = "one")]
    pub opacity: f64,
}

fn one() -> f64 {
    1.0
}

impl IsoSurface {
    pub fn back_color(&self) -> [f64; 3] {
        self.back.unwrap_or(self.front)
    }
}

/// A crossing inside a slab.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Index into the sorted iso-surfaces.
    pub index: usize,
    /// Eq 3.7 weight in [0, 1].
    pub weight: f64,
    /// Front face (scalar increasing through the surface).
    pub front: bool,
}

/// The first crossing of `sorted` (ascending values) in the slab s_f -> s_b.
pub fn first_crossing(sorted: &[IsoSurface], sf: f64, sb: f64) -> Option<Crossing> {
    let (index, front) = if sf < sb {
        (sorted.iter().position(|s| s.value > sf && s.value <= sb)?, true)
    } else if sf > sb {
        (sorted.iter().rposition(|s| s.value >= sb && s.value < sf)?, false)
    } else {
        return None;
    };
    let weight = ((sorted[index].value - sf) / (sb - sf)).clamp(0.0, 1.0);
    Some(Crossing { index, weight, front })
}

/// The 2D tables over (front, back) scalars at the TF grid: weights (with the iso index) and
/// colours with opacity. `weight[j * n + i] = [w or -1, index or -1]`.
#[derive(Clone, Debug)]
pub struct IsoTables {
    pub n: usize,
    pub isos: Vec<IsoSurface>,
    pub weight: Vec<[f32; 2]>,
    pub color: Vec<[f32; 4]>,
}

impl IsoTables {
    pub fn build(isos: &[IsoSurface], n: usize) -> Self {
        let mut sorted = isos.to_vec();
        sorted.sort_by(|a, b| a.value.total_cmp(&b.value));
        let mut weight = vec![[-1.0f32; 2]; n * n];
        let mut color = vec![[0.0f32; 4]; n * n];
        // Cell centres as float32, the precision the shader's scalars have.
        let centre = |k: usize| (k as f64 / (n - 1) as f64) as f32 as f64;
        for j in 0..n {
            for i in 0..n {
                if let Some(c) = first_crossing(&sorted, centre(i), centre(j)) {
                    let s = &sorted[c.index];
                    let rgb = if c.front { s.front } else { s.back_color() };
                    weight[j * n + i] = [c.weight as f32, c.index as f32];
                    color[j * n + i] = [rgb[0] as f32, rgb[1] as f32, rgb[2] as f32, s.opacity as f32];
                }
            }
        }
        Self { n, isos: sorted, weight, color }
    }

    pub fn weight_texels(&self) -> Vec<u8> {
        self.weight.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
    }
    pub fn color_texels(&self) -> Vec<u8> {
        self.color.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iso(v: f64) -> IsoSurface {
        IsoSurface { value: v, front: [1.0, 0.0, 0.0], back: Some([0.0, 0.0, 1.0]), opacity: 0.5 }
    }

    #[test]
    fn first_crossed_surface_wins_in_both_directions() {
        let s = [iso(0.3), iso(0.5), iso(0.7)];
        let c = first_crossing(&s, 0.2, 0.8).unwrap();
        assert_eq!((c.index, c.front), (0, true));
        assert!((c.weight - 1.0 / 6.0).abs() < 1e-12);
        let c = first_crossing(&s, 0.8, 0.2).unwrap();
        assert_eq!((c.index, c.front), (2, false));
        assert!((c.weight - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(first_crossing(&s, 0.31, 0.49), None);
        assert_eq!(first_crossing(&s, 0.5, 0.5), None);
        // Touching the value from below counts (w = 1); starting on it does not.
        assert_eq!(first_crossing(&s, 0.4, 0.5).unwrap().weight, 1.0);
        assert_eq!(first_crossing(&s, 0.5, 0.6), None);
    }

    #[test]
    fn weights_stay_in_unit_range_and_colours_keep_opacity() {
        let t = IsoTables::build(&[iso(0.5), iso(0.25), iso(0.75)], 64);
        assert!((t.isos[0].value - 0.25).abs() < 1e-12, "sorted");
        for (w, c) in t.weight.iter().zip(&t.color) {
            if w[1] >= 0.0 {
                assert!((0.0..=1.0).contains(&w[0]));
                assert_eq!(c[3], 0.5);
            } else {
                assert_eq!(*c, [0.0; 4]);
            }
        }
    }
}
