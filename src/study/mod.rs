//! Measurement on top of the renderers: the hard-case corpus runner (`hard`), and the study
//! sweeps that come with the study tool.

pub mod hard;
