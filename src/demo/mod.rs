//! The windowed demo (`voltex-demo`): explore a volume live with the thesis's interactive
//! controls (Sect. 3.4, Fig 3.18), switch techniques, and watch their GPU time.
//!
//! `controls`, `clock` (the scene time a scene with effects plays), `stats`, `cost` (the
//! panel's plots), `choices` (the scene choices as data), `tf_edit` (the TF editor's model)
//! and `budget` (the interactive frame-rate levels) are plain logic, tested without a
//! window; `panel` lays out the egui panel (no Vulkan); `overlay` is the panel's Vulkan
//! glue, the one file here that names ash; `app` is the winit event loop over the same
//! renderers as `voltex render`.

pub mod app;
pub mod budget;
pub mod choices;
pub mod clock;
pub mod controls;
pub mod cost;
pub mod overlay;
pub mod panel;
pub mod stats;
pub mod tf_edit;

pub use app::{run, DemoError, Options, Report};
