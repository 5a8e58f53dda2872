//! Measurement on top of the renderers: study sweeps (`sweep`) and their outputs
//! (`report`), and the hard-case corpus runner (`hard`).

pub mod hard;
pub mod report;
pub mod sweep;
