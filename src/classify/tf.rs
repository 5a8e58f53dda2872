//! 1D transfer functions: 256 RGBA entries built from control points (thesis Sect. 2.3).
//!
//! The model every renderer shares: the entries are non-associated RGBA at scalars i / 255;
//! between entries the TF is linear (what a LINEAR sampler over 256 texels gives when
//! addressed at (s * 255 + 0.5) / 256). Opacity correction (Eq 2.20) and association
//! (Eq 2.17) are applied per sample after the lookup, not baked into the table.

use std::fmt;
use std::path::Path;

pub const TF_SIZE: usize = 256;

#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    pub name: String,
    pub entries: Vec<[f32; 4]>,
}

/// A TF file error: file, line, what to fix.
#[derive(Debug)]
pub struct TfError(pub String);

impl fmt::Display for TfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for TfError {}

/// Built-in presets, also shipped as files in assets/tf/.
pub const PRESETS: &[(&str, &str)] = &[
    ("bucky", include_str!("../../assets/tf/bucky.tf")),
    ("hydrogen", include_str!("../../assets/tf/hydrogen.tf")),
    ("ramp", include_str!("../../assets/tf/ramp.tf")),
    ("spiky", include_str!("../../assets/tf/spiky.tf")),
    ("ct-skin", include_str!("../../assets/tf/ct-skin.tf")),
    ("ct-bone", include_str!("../../assets/tf/ct-bone.tf")),
    ("ct-skin-bone", include_str!("../../assets/tf/ct-skin-bone.tf")),
    ("mri", include_str!("../../assets/tf/mri.tf")),
    ("fire", include_str!("../../assets/tf/fire.tf")),
    ("grey", include_str!("../../assets/tf/grey.tf")),
];

impl TransferFunction {
    /// Piecewise-linear interpolation of control points (scalar in [0, 1], RGBA in [0, 1]).
    pub fn from_points(name: &str, points: &[(f64, [f64; 4])]) -> Result<Self, TfError> {
        if points.is_empty() {
            return Err(TfError(format!("{name}: a transfer function needs at least one control point")));
        }
        let mut pts = points.to_vec();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let entries = (0..TF_SIZE)
            .map(|i| {
                let s = i as f64 / (TF_SIZE - 1) as f64;
                let c = match pts.iter().position(|p| p.0 >= s) {
                    None => pts[pts.len() - 1].1,
                    Some(0) => pts[0].1,
                    Some(k) => {
                        let (a, b) = (pts[k - 1], pts[k]);
                        let t = if b.0 > a.0 { (s - a.0) / (b.0 - a.0) } else { 1.0 };
                        [0, 1, 2, 3].map(|c| a.1[c] + t * (b.1[c] - a.1[c]))
                    }
                };
                c.map(|v| v.clamp(0.0, 1.0) as f32)
            })
            .collect();
        Ok(Self { name: name.into(), entries })
    }

    /// Parse the text format of assets/tf/*.tf: one control point a line,
    /// `scalar r g b a`, all in [0, 1]; `#` starts a comment.
    pub fn parse(name: &str, text: &str) -> Result<Self, TfError> {
        Self::from_points(name, &parse_points(name, text)?)
    }

    /// A preset name or a path to a .tf file.
    pub fn load(spec: &str) -> Result<Self, TfError> {
        if let Some((n, text)) = PRESETS.iter().find(|(n, _)| *n == spec) {
            return Self::parse(n, text);
        }
        let path = Path::new(spec);
        let text = crate::fsio::read_text(path, "transfer function").map_err(|e| {
            let names: Vec<_> = PRESETS.iter().map(|p| p.0).collect();
            TfError(format!("{e}; not a preset either ({})", names.join(", ")))
        })?;
        Self::parse(spec, &text)
    }

    /// Multiply every entry's opacity by `k`, clamped to [0, 1] (the scene's `tf_opacity`).
    pub fn scale_opacity(&mut self, k: f64) {
        if k != 1.0 {
            self.entries.iter_mut().for_each(|e| e[3] = (e[3] as f64 * k).clamp(0.0, 1.0) as f32);
        }
    }

    /// Linear lookup at scalar `s` in [0, 1] (clamped), in f64.
    pub fn lookup(&self, s: f64) -> [f64; 4] {
        let u = s.clamp(0.0, 1.0) * (TF_SIZE - 1) as f64;
        let i = (u.floor() as usize).min(TF_SIZE - 2);
        let f = u - i as f64;
        let (a, b) = (self.entries[i], self.entries[i + 1]);
        [0, 1, 2, 3].map(|c| a[c] as f64 * (1.0 - f) + b[c] as f64 * f)
    }

    /// RGBA32F texels for the GPU.
    pub fn texels(&self) -> Vec<u8> {
        self.entries.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
    }
}

/// The control points of a `.tf` text (`scalar r g b a` a line, `#` comments), in file
/// order, each value checked to lie in [0, 1]: what `TransferFunction::parse` interpolates,
/// and what the demo's TF editor edits.
pub fn parse_points(name: &str, text: &str) -> Result<Vec<(f64, [f64; 4])>, TfError> {
    let mut points = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        let vals: Result<Vec<f64>, _> = line.split_whitespace().map(str::parse::<f64>).collect();
        let vals = vals.map_err(|e| TfError(format!("{name}:{}: {e}; expected `scalar r g b a`", ln + 1)))?;
        if vals.len() != 5 {
            return Err(TfError(format!("{name}:{}: {} numbers; expected 5: `scalar r g b a`", ln + 1, vals.len())));
        }
        if let Some(v) = vals.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(TfError(format!("{name}:{}: {v} is outside [0, 1]", ln + 1)));
        }
        points.push((vals[0], [vals[1], vals[2], vals[3], vals[4]]));
    }
    Ok(points)
}

/// The control points of a preset name or a `.tf` file (as `TransferFunction::load` finds it).
pub fn load_points(spec: &str) -> Result<Vec<(f64, [f64; 4])>, TfError> {
    if let Some((n, text)) = PRESETS.iter().find(|(n, _)| *n == spec) {
        return parse_points(n, text);
    }
    let text = crate::fsio::read_text(Path::new(spec), "transfer function").map_err(|e| TfError(e.to_string()))?;
    parse_points(spec, &text)
}

/// The `.tf` text of control points, which `parse_points` reads back (shortest round-trip
/// decimal form of each value).
pub fn points_text(name: &str, points: &[(f64, [f64; 4])]) -> String {
    let mut out = format!("# {name}: scalar r g b a (voltex .tf)\n");
    for (s, c) in points {
        out.push_str(&format!("{s} {} {} {} {}\n", c[0], c[1], c[2], c[3]));
    }
    out
}

/// Associated (opacity-weighted) colour, thesis Eq 2.17: c' = c * alpha.
pub fn associate(c: [f64; 4]) -> [f64; 4] {
    [c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opacity_scale_multiplies_alpha_and_clamps() {
        let base = TransferFunction::load("hydrogen").unwrap();
        let mut t = base.clone();
        t.scale_opacity(2.0);
        for (a, b) in base.entries.iter().zip(&t.entries) {
            assert_eq!(&a[..3], &b[..3]);
            assert_eq!(b[3], (a[3] * 2.0).min(1.0));
        }
        t.scale_opacity(0.0);
        assert!(t.entries.iter().all(|e| e[3] == 0.0));
    }

    #[test]
    fn presets_parse_and_interpolate() {
        for (n, _) in PRESETS {
            let tf = TransferFunction::load(n).unwrap();
            assert_eq!(tf.entries.len(), TF_SIZE);
        }
        let tf = TransferFunction::from_points("t", &[(0.0, [0.0; 4]), (1.0, [1.0; 4])]).unwrap();
        assert!((tf.lookup(0.5)[3] - 0.5).abs() < 1e-6);
        assert!((tf.lookup(1.0)[3] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn parse_errors_name_the_line() {
        let e = TransferFunction::parse("x.tf", "0 0 0 0 0\n0.5 1 1\n").unwrap_err();
        assert!(e.0.contains("x.tf:2"), "{e}");
        let e = TransferFunction::parse("x.tf", "0 0 0 0 2\n").unwrap_err();
        assert!(e.0.contains("outside"), "{e}");
    }
}
