//! voltex: a Vulkan-native, low-level volume renderer implementing C. M. Miller,
//! "Hardware Accelerated Volume Texturing" (Swansea, 2006). See ../shared/REFERENCE.md for
//! the map of the thesis.
//!
//! Layers, each importing only those below it:
//! - ground floor: `fsio` (bounded input files, safe output files), `vk` (explicit Vulkan),
//!   `volume`, `classify`, `frame`, `noise`;
//! - `scene`: the single description of a frame;
//! - `render` (GPU command-buffer builders) and `reference` (the f64 CPU yardstick);
//! - `study` (time and error sweeps) and `demo` (the windowed explorer), under the binaries.

pub mod classify;
pub mod demo;
pub mod frame;
pub mod fsio;
pub mod noise;
pub mod reference;
pub mod render;
pub mod scene;
pub mod study;
pub mod vk;
pub mod volume;
