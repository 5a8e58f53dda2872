//! The explicit Vulkan layer: context, memory, shaders, queries, the swapchain. `unsafe` and `ash` live
//! here and in the command-buffer builders of `render/`, nowhere else.

pub mod context;
pub mod guard;
pub mod memory;
pub mod query;
pub mod shader;
pub mod swapchain;

pub use ash::vk as raw;
pub use context::{list_devices, Context, ContextOptions, DeviceChoice, DeviceInfo, Pending, Validation};
pub use guard::{Destroy, Guard};
pub use memory::{Buffer, Image};
pub use query::{ticks_to_ms, timestamp_ms, PassQueries, PassResult};
pub use shader::{GeneratorError, ShaderCompiler, Sources, Stage, Variant};
pub use swapchain::{Presented, Presenter};

/// Errors of the Vulkan layer, each saying what failed and what to do.
#[derive(Debug)]
pub enum VkError {
    /// No loader, no device, missing features: the message says what to install.
    Setup(String),
    Memory(String),
    /// A GLSL compile error with file and line, or a missing source.
    Shader(String),
    Api(ash::vk::Result),
}

impl std::fmt::Display for VkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            VkError::Setup(s) => write!(f, "Vulkan set-up: {s}"),
            VkError::Memory(s) => write!(f, "GPU memory: {s}"),
            VkError::Shader(s) => write!(f, "shader: {s}"),
            VkError::Api(r) => write!(f, "Vulkan call failed: {r}"),
        }
    }
}

impl std::error::Error for VkError {}

impl From<ash::vk::Result> for VkError {
    fn from(r: ash::vk::Result) -> Self {
        VkError::Api(r)
    }
}
