//! Run-time GLSL compilation with shaderc (glslang), `#include` resolution across glsl/,
//! per-variant `#define`s and an in-memory SPIR-V cache keyed by the variant.

use super::VkError;
use ash::vk;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

include!(concat!(env!("OUT_DIR"), "/glsl_sources.rs"));

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    Vertex,
    Fragment,
    Compute,
}

impl Stage {
    fn kind(self) -> shaderc::ShaderKind {
        match self {
            Stage::Vertex => shaderc::ShaderKind::Vertex,
            Stage::Fragment => shaderc::ShaderKind::Fragment,
            Stage::Compute => shaderc::ShaderKind::Compute,
        }
    }
    pub fn flag(self) -> vk::ShaderStageFlags {
        match self {
            Stage::Vertex => vk::ShaderStageFlags::VERTEX,
            Stage::Fragment => vk::ShaderStageFlags::FRAGMENT,
            Stage::Compute => vk::ShaderStageFlags::COMPUTE,
        }
    }
}

/// One shader variant: the file, the stage and the preprocessor defines it is compiled with.
/// Two scenes that need the same features share one variant (and one cache entry).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Variant {
    pub file: String,
    pub stage: Stage,
    pub defines: BTreeMap<String, String>,
}

impl Variant {
    pub fn new(file: &str, stage: Stage) -> Self {
        Self { file: file.into(), stage, defines: BTreeMap::new() }
    }
    pub fn define(mut self, name: &str, value: impl ToString) -> Self {
        self.defines.insert(name.into(), value.to_string());
        self
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "glsl/{}", self.file)?;
        for (k, v) in &self.defines {
            write!(f, " -D{k}={v}")?;
        }
        Ok(())
    }
}

/// Where GLSL sources come from: the copy embedded at build time, or a directory
/// (VOLTEX_GLSL_DIR) for editing shaders without rebuilding.
#[derive(Clone, Debug)]
pub enum Sources {
    Embedded,
    Dir(PathBuf),
}

impl Sources {
    /// VOLTEX_GLSL_DIR set and not empty: that directory (an empty value, as `VAR= cmd`
    /// writes it, means unset).
    pub fn from_env() -> Self {
        match std::env::var_os("VOLTEX_GLSL_DIR") {
            Some(d) if !d.is_empty() => Sources::Dir(PathBuf::from(d)),
            _ => Sources::Embedded,
        }
    }

    /// Where a missing source was looked for, for the error.
    fn describe(&self, rel: &str) -> String {
        match self {
            Sources::Embedded => format!("shader source glsl/{rel} is not embedded in this build"),
            Sources::Dir(d) => format!(
                "shader source {} not found (VOLTEX_GLSL_DIR={}: point it at a copy of the glsl/ folder, or unset it for the embedded shaders)",
                d.join(rel).display(),
                d.display()
            ),
        }
    }

    pub fn read(&self, rel: &str) -> Option<String> {
        match self {
            Sources::Embedded => GLSL_SOURCES.iter().find(|(p, _)| *p == rel).map(|(_, s)| s.to_string()),
            Sources::Dir(d) => std::fs::read_to_string(d.join(rel)).ok(),
        }
    }
}

/// Why a generator could not produce an include: the producing layer's own typed error (the
/// scene's `EffectError` for `generated/effects.glsl`), boxed, since this layer sits below
/// the layers that generate and cannot name their errors. Its text reaches glslang's include
/// error (`generating NAME: ...`), and a caller may downcast it.
pub type GeneratorError = Box<dyn std::error::Error + Send + Sync>;

/// Produces the text of virtual includes under `generated/` for a variant, e.g. the effect
/// dispatcher built from the variant's `EFFECTS` define. `None`: not a generated file.
pub type Generator = dyn Fn(&str, &Variant) -> Option<Result<String, GeneratorError>> + Send + Sync;

pub struct ShaderCompiler {
    compiler: shaderc::Compiler,
    sources: Sources,
    generator: Option<Arc<Generator>>,
    cache: Mutex<HashMap<Variant, Arc<Vec<u32>>>>,
    compiled: Mutex<Vec<Variant>>,
}

/// Resolve an include relative to the including file, then from the glsl/ root.
fn resolve(sources: &Sources, requested: &str, including: &str) -> Option<(String, String)> {
    let dir = including.rsplit_once('/').map(|(d, _)| d).unwrap_or("");
    let mut candidates = Vec::new();
    if !dir.is_empty() {
        candidates.push(format!("{dir}/{requested}"));
    }
    candidates.push(requested.to_string());
    candidates.into_iter().find_map(|c| sources.read(&c).map(|s| (c, s)))
}

impl ShaderCompiler {
    pub fn new(sources: Sources) -> Result<Self, VkError> {
        let compiler =
            shaderc::Compiler::new().map_err(|e| VkError::Shader(format!("shaderc could not be initialised: {e}")))?;
        Ok(Self { compiler, sources, generator: None, cache: Mutex::default(), compiled: Mutex::default() })
    }

    /// Install the generator of `generated/...` includes.
    pub fn with_generator(mut self, g: Arc<Generator>) -> Self {
        self.generator = Some(g);
        self
    }

    /// Compile (or fetch from the cache) the SPIR-V words of a variant.
    pub fn spirv(&self, variant: &Variant) -> Result<Arc<Vec<u32>>, VkError> {
        if let Some(words) = self.cache.lock().unwrap().get(variant) {
            return Ok(words.clone());
        }
        let source =
            self.sources.read(&variant.file).ok_or_else(|| VkError::Shader(self.sources.describe(&variant.file)))?;
        let mut opts = shaderc::CompileOptions::new().map_err(|e| VkError::Shader(format!("shaderc options: {e}")))?;
        opts.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
        opts.set_optimization_level(shaderc::OptimizationLevel::Performance);
        opts.set_generate_debug_info();
        for (k, v) in &variant.defines {
            opts.add_macro_definition(k, Some(v));
        }
        let sources = self.sources.clone();
        let generator = self.generator.clone();
        let this_variant = variant.clone();
        opts.set_include_callback(move |requested, _ty, including, _depth| {
            if requested.starts_with("generated/") {
                let g = generator.as_ref().and_then(|g| g(requested, &this_variant));
                return match g {
                    Some(Ok(content)) => Ok(shaderc::ResolvedInclude { resolved_name: requested.into(), content }),
                    Some(Err(e)) => Err(format!("generating {requested}: {e}")),
                    None => Err(format!("no generator for #include \"{requested}\" (from {including})")),
                };
            }
            resolve(&sources, requested, including)
                .map(|(name, content)| shaderc::ResolvedInclude { resolved_name: name, content })
                .ok_or_else(|| format!("#include \"{requested}\" not found under glsl/ (from {including})"))
        });
        let artifact = self
            .compiler
            .compile_into_spirv(&source, variant.stage.kind(), &variant.file, "main", Some(&opts))
            .map_err(|e| {
                // glslang's messages already read "file:line: error: ..."; say which variant.
                VkError::Shader(format!("compiling {variant} failed:\n{e}"))
            })?;
        let words = Arc::new(artifact.as_binary().to_vec());
        self.cache.lock().unwrap().insert(variant.clone(), words.clone());
        self.compiled.lock().unwrap().push(variant.clone());
        Ok(words)
    }

    /// Every variant compiled so far, in order (what `voltex check` and tests inspect).
    pub fn compiled_variants(&self) -> Vec<Variant> {
        self.compiled.lock().unwrap().clone()
    }

    pub fn module(&self, device: &ash::Device, variant: &Variant) -> Result<vk::ShaderModule, VkError> {
        let words = self.spirv(variant)?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by shaderc.
        Ok(unsafe { device.create_shader_module(&info, None) }?)
    }
}
