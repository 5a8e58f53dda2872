//! STUB (replaced by the noise branch): the API the effects are written against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockKind {
    Noise,
    Octaves4,
    Turbulence(u32),
}
pub struct NoiseBlock {
    pub size: usize,
    pub channels: usize,
    pub cells: f64,
    pub texels: Vec<f32>,
}
pub fn perlin3(_p: [f64; 3]) -> f64 {
    0.0
}
pub fn perlin4(_p: [f64; 4]) -> f64 {
    0.0
}
pub fn turbulence3(_p: [f64; 3], _o: u32) -> f64 {
    0.0
}
pub fn turbulence4(_p: [f64; 4], _o: u32) -> f64 {
    0.0
}
pub fn build(kind: BlockKind, size: usize, cells: f64) -> NoiseBlock {
    let channels = if kind == BlockKind::Octaves4 { 4 } else { 1 };
    NoiseBlock { size, channels, cells, texels: vec![0.0; size * size * size * channels] }
}
