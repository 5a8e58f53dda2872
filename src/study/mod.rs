//! Measurement on top of the renderers: study sweeps (`sweep`) and their outputs
//! (`report`), the fetch-throughput ceiling (`ceiling`), and the hard-case corpus runner
//! (`hard`).

pub mod ceiling;
pub mod hard;
pub mod report;
pub mod sweep;
