//! Measurement on top of the renderers: study sweeps (`sweep`) and their outputs
//! (`report`, with `slopes`: cost against work), the fetch-throughput ceiling (`ceiling`), and the hard-case corpus runner
//! (`hard`). Their failures are one enum, `StudyError` (`error`).

pub mod ceiling;
pub mod error;
pub mod hard;
pub mod report;
pub mod slopes;
pub mod sweep;

pub use error::StudyError;
