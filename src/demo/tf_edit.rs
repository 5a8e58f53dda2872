//! The TF editor's model (thesis Sect. 2.3: a 1D TF from control points, linear between
//! them, as `classify::tf` builds it): control points added, moved and deleted, written as a
//! `.tf` file that `voltex render` loads, and the volume's histogram drawn under the curve.
//! Plain logic; the panel (`panel.rs`) draws it and turns the mouse into these calls.

use crate::classify::tf::{self, TfError, TransferFunction};

/// Control points `(scalar, [r, g, b, a])`, sorted by scalar, at least one.
#[derive(Clone, Debug, PartialEq)]
pub struct TfPoints {
    pub name: String,
    pub points: Vec<(f64, [f64; 4])>,
}

impl TfPoints {
    /// The points of a preset or a `.tf` file (the scene's `tf`).
    pub fn load(spec: &str) -> Result<Self, TfError> {
        Self::new(spec, tf::load_points(spec)?)
    }

    pub fn new(name: &str, mut points: Vec<(f64, [f64; 4])>) -> Result<Self, TfError> {
        if points.is_empty() {
            return Err(TfError(format!("{name}: a transfer function needs at least one control point")));
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Self { name: name.into(), points })
    }

    /// The 256-entry TF the renderers sample.
    pub fn to_tf(&self) -> TransferFunction {
        // Never empty, values clamped on every edit: from_points cannot fail here.
        TransferFunction::from_points(&self.name, &self.points)
            .unwrap_or_else(|_| TransferFunction { name: self.name.clone(), entries: vec![[0.0; 4]; tf::TF_SIZE] })
    }

    /// The `.tf` file text (what `save` writes; `TfPoints::load` reads it back).
    pub fn to_text(&self) -> String {
        tf::points_text(&self.name, &self.points)
    }

    /// The colour of the current curve at scalar `s` (linear between the points).
    pub fn colour_at(&self, s: f64) -> [f64; 4] {
        let p = &self.points;
        match p.iter().position(|q| q.0 >= s) {
            None => p.last().map_or([0.0; 4], |q| q.1),
            Some(0) => p[0].1,
            Some(k) => {
                let (a, b) = (p[k - 1], p[k]);
                let t = if b.0 > a.0 { (s - a.0) / (b.0 - a.0) } else { 1.0 };
                [0, 1, 2, 3].map(|c| a.1[c] + t * (b.1[c] - a.1[c]))
            }
        }
    }

    /// A new point at scalar `s` with opacity `alpha`, coloured as the curve is there; its
    /// index.
    pub fn add(&mut self, s: f64, alpha: f64) -> usize {
        let c = self.colour_at(s);
        let p = (s.clamp(0.0, 1.0), [c[0], c[1], c[2], alpha.clamp(0.0, 1.0)]);
        let i = self.points.partition_point(|q| q.0 <= p.0);
        self.points.insert(i, p);
        i
    }

    /// Move point `i` to `(s, alpha)`, between its neighbours (points never pass each
    /// other, so a drag keeps hold of the same point); its index, or None for no such point.
    pub fn move_point(&mut self, i: usize, s: f64, alpha: f64) -> Option<usize> {
        let lo = if i == 0 { 0.0 } else { self.points.get(i - 1)?.0 };
        let hi = self.points.get(i + 1).map(|p| p.0).unwrap_or(1.0);
        let p = self.points.get_mut(i)?;
        p.0 = if s.is_finite() { s.clamp(lo, hi) } else { p.0 };
        p.1[3] = if alpha.is_finite() { alpha.clamp(0.0, 1.0) } else { p.1[3] };
        Some(i)
    }

    /// Set point `i`'s colour (RGB in [0, 1]).
    pub fn recolour(&mut self, i: usize, rgb: [f64; 3]) -> bool {
        match self.points.get_mut(i) {
            Some(p) => {
                for (c, v) in p.1.iter_mut().zip(rgb) {
                    *c = if v.is_finite() { v.clamp(0.0, 1.0) } else { *c };
                }
                true
            }
            None => false,
        }
    }

    /// Delete point `i`, keeping at least one point; whether it was deleted.
    pub fn remove(&mut self, i: usize) -> bool {
        if self.points.len() <= 1 || i >= self.points.len() {
            return false;
        }
        self.points.remove(i);
        true
    }

    /// The point nearest `(s, alpha)` within `radius` (in the same unit square), if any.
    pub fn nearest(&self, s: f64, alpha: f64, radius: f64) -> Option<usize> {
        self.points
            .iter()
            .enumerate()
            .map(|(i, p)| (i, (p.0 - s).hypot(p.1[3] - alpha)))
            .filter(|(_, d)| *d <= radius)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }
}

/// The volume's histogram over `bins` equal bins of [0, 1], log-scaled
/// (ln(1 + count) / ln(1 + max count)), so the few bright voxels of a CT show next to the
/// air that fills most of it. Non-finite values are left out.
pub fn log_histogram(values: &[f32], bins: usize) -> Vec<f32> {
    let bins = bins.max(1);
    let mut counts = vec![0u64; bins];
    for v in values.iter().filter(|v| v.is_finite()) {
        let b = ((v.clamp(0.0, 1.0) * bins as f32) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let max = counts.iter().copied().max().unwrap_or(0);
    if max == 0 {
        return vec![0.0; bins];
    }
    let top = (1.0 + max as f64).ln();
    counts.iter().map(|&c| ((1.0 + c as f64).ln() / top) as f32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> TfPoints {
        TfPoints::new("t", vec![(0.0, [0.0, 0.0, 0.0, 0.0]), (1.0, [1.0, 1.0, 1.0, 1.0])]).unwrap()
    }

    #[test]
    fn add_move_and_delete_keep_the_points_sorted_and_the_tf_follows() {
        let mut t = ramp();
        let i = t.add(0.5, 0.9);
        assert_eq!(i, 1);
        assert_eq!(t.points[1].1, [0.5, 0.5, 0.5, 0.9], "coloured as the curve was there");
        assert!((t.to_tf().lookup(0.5)[3] - 0.9).abs() < 0.01, "the 256 entries follow the new point");
        // A drag past a neighbour stops at it: the same point stays held.
        assert_eq!(t.move_point(1, 1.7, -3.0), Some(1));
        assert_eq!(t.points[1].0, 1.0);
        assert_eq!(t.points[1].1[3], 0.0);
        assert_eq!(t.move_point(1, f64::NAN, 0.25), Some(1));
        assert_eq!(t.points[1], (1.0, [0.5, 0.5, 0.5, 0.25]));
        assert_eq!(t.move_point(9, 0.5, 0.5), None);
        assert!(t.recolour(0, [2.0, 0.5, f64::NAN]));
        assert_eq!(t.points[0].1, [1.0, 0.5, 0.0, 0.0]);
        assert!(t.remove(1) && t.remove(1));
        assert!(!t.remove(0), "the last point stays");
        assert_eq!(t.points.len(), 1);
    }

    #[test]
    fn the_text_reads_back_as_the_same_points_and_the_same_tf() {
        let mut t = TfPoints::load("ct-skin-bone").unwrap();
        t.add(0.37, 0.123456789);
        let back = TfPoints::new("t", tf::parse_points("t", &t.to_text()).unwrap()).unwrap();
        assert_eq!(back.points, t.points);
        assert_eq!(back.to_tf().entries, t.to_tf().entries);
        assert_eq!(
            TransferFunction::load("ct-skin-bone").unwrap().entries,
            TfPoints::load("ct-skin-bone").unwrap().to_tf().entries
        );
        assert!(TfPoints::new("e", vec![]).is_err());
    }

    #[test]
    fn nearest_picks_within_the_radius_only() {
        let t = ramp();
        assert_eq!(t.nearest(0.02, 0.01, 0.05), Some(0));
        assert_eq!(t.nearest(0.97, 0.99, 0.05), Some(1));
        assert_eq!(t.nearest(0.5, 0.5, 0.05), None);
    }

    #[test]
    fn the_histogram_is_log_scaled_and_ignores_non_finite_values() {
        let mut v = vec![0.0f32; 999];
        v.push(1.0);
        v.push(f32::NAN);
        let h = log_histogram(&v, 4);
        assert_eq!(h[0], 1.0);
        assert!((h[3] - (2f32.ln() / 1000f32.ln())).abs() < 1e-6, "{h:?}");
        assert_eq!(h[1], 0.0);
        assert_eq!(log_histogram(&[], 3), vec![0.0; 3]);
    }
}
