//! Instance, validation, physical-device choice and the logical device.
//!
//! Vulkan 1.3 with `dynamicRendering` and `synchronization2` is required; precise occlusion
//! queries and pipeline-statistics queries are enabled when the device has them (lavapipe
//! does). Validation messages are counted so that tests can fail on any error.

use super::VkError;
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};

/// Whether to load the Khronos validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// Never load it.
    Off,
    /// Load it when it is installed (the CLI default).
    IfInstalled,
    /// Fail when it is not installed (the tests).
    Required,
}

/// How to pick the physical device.
#[derive(Clone, Debug, Default)]
pub enum DeviceChoice {
    /// Discrete GPU first, then integrated, virtual, CPU (lavapipe).
    #[default]
    Auto,
    /// Index into the list `voltex devices` prints.
    Index(usize),
    /// Case-insensitive substring of the device name.
    Name(String),
}

impl DeviceChoice {
    /// A number pins by index, anything else by name.
    pub fn parse(s: &str) -> Self {
        match s.parse::<usize>() {
            Ok(i) => DeviceChoice::Index(i),
            Err(_) => DeviceChoice::Name(s.to_string()),
        }
    }
}

#[derive(Clone, Debug)]
pub struct ContextOptions {
    pub validation: Validation,
    pub device: DeviceChoice,
    /// Present to windows of this display (the demo): enables the surface instance
    /// extensions it needs and `VK_KHR_swapchain`. None for offscreen work.
    pub presentation: Option<raw_window_handle::RawDisplayHandle>,
}

impl Default for ContextOptions {
    fn default() -> Self {
        Self { validation: Validation::IfInstalled, device: DeviceChoice::Auto, presentation: None }
    }
}

/// Counts of validation-layer messages since the context was created.
#[derive(Default, Debug)]
pub struct MessageCounter {
    pub errors: AtomicU32,
    pub warnings: AtomicU32,
    /// The first messages of error or warning severity, kept for test failure reports.
    pub log: Mutex<Vec<String>>,
}

impl MessageCounter {
    pub fn errors(&self) -> u32 {
        self.errors.load(Ordering::SeqCst)
    }
    pub fn warnings(&self) -> u32 {
        self.warnings.load(Ordering::SeqCst)
    }
    pub fn messages(&self) -> Vec<String> {
        self.log.lock().map(|l| l.clone()).unwrap_or_default()
    }
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _ty: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user` is the `MessageCounter` owned by the `Context` through an `Arc`, and the
    // messenger is destroyed before that `Arc` is dropped.
    let counter = &*(user as *const MessageCounter);
    let msg = if data.is_null() || (*data).p_message.is_null() {
        String::from("<no message>")
    } else {
        CStr::from_ptr((*data).p_message).to_string_lossy().into_owned()
    };
    let label = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        counter.errors.fetch_add(1, Ordering::SeqCst);
        "error"
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        counter.warnings.fetch_add(1, Ordering::SeqCst);
        "warning"
    } else {
        return vk::FALSE;
    };
    eprintln!("[vulkan validation {label}] {msg}");
    if let Ok(mut log) = counter.log.lock() {
        if log.len() < 64 {
            log.push(format!("{label}: {msg}"));
        }
    }
    vk::FALSE
}

/// What the study and the CLI report about the device.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub device_type: String,
    pub api_version: String,
    pub driver_name: String,
    pub driver_info: String,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period: f32,
    pub timestamp_valid_bits: u32,
}

impl std::fmt::Display for DeviceInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "[{}] {} ({}, Vulkan {}, driver {} {}, timestampPeriod {} ns, {} valid bits)",
            self.index,
            self.name,
            self.device_type,
            self.api_version,
            self.driver_name,
            self.driver_info,
            self.timestamp_period,
            self.timestamp_valid_bits
        )
    }
}

/// The one Vulkan context: instance, device, graphics queue, command pool, allocator.
pub struct Context {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    messages: Arc<MessageCounter>,
    pub physical: vk::PhysicalDevice,
    pub info: DeviceInfo,
    pub limits: vk::PhysicalDeviceLimits,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub command_pool: vk::CommandPool,
    pub allocator: ManuallyDrop<Mutex<Allocator>>,
    pub validation_enabled: bool,
    pub has_pipeline_statistics: bool,
    pub has_precise_occlusion: bool,
    /// `shaderClipDistance`: OOP's hardware clip planes (thesis Sect. 3.4.1).
    pub has_clip_distance: bool,
    /// `fragmentStoresAndAtomics`: the samples-per-ray buffer the ray caster writes.
    pub has_fragment_stores: bool,
    /// Subgroup arithmetic in fragment shaders (Vulkan 1.1 subgroup properties), and the
    /// subgroup's size: the samples-per-ray counter also records, with `subgroupMax`, what
    /// each ray's SIMD group paid for (a loop runs until its longest lane ends).
    pub has_fragment_subgroup_max: bool,
    pub subgroup_size: u32,
    /// VK_EXT_conditional_rendering, when the device has it: IOM's alternative to reading
    /// the occlusion query on the host (thesis Sect. 3.4.5).
    pub conditional_rendering: Option<ash::ext::conditional_rendering::Device>,
}

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";
const INSTALL_HINT: &str = "install a Vulkan loader and driver: on Debian 12 \
    `apt-get install libvulkan1 mesa-vulkan-drivers vulkan-validationlayers` (or run `make setup`)";

fn device_type_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
        vk::PhysicalDeviceType::CPU => "CPU",
        _ => "other",
    }
}

fn version_string(v: u32) -> String {
    format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v))
}

fn load_entry() -> Result<ash::Entry, VkError> {
    // SAFETY: loading the system Vulkan loader library; ash checks the symbols it needs.
    unsafe { ash::Entry::load() }
        .map_err(|e| VkError::Setup(format!("no Vulkan loader could be loaded ({e}); {INSTALL_HINT}")))
}

fn create_instance(
    entry: &ash::Entry,
    layers: &[&CStr],
    extensions: &[*const std::ffi::c_char],
) -> Result<ash::Instance, VkError> {
    let app_name = CString::new("voltex").unwrap();
    let app = vk::ApplicationInfo::default()
        .application_name(&app_name)
        .engine_name(&app_name)
        .api_version(vk::API_VERSION_1_3);
    let layer_ptrs: Vec<_> = layers.iter().map(|l| l.as_ptr()).collect();
    let mut ext_ptrs = extensions.to_vec();
    if !layers.is_empty() {
        ext_ptrs.push(ash::ext::debug_utils::NAME.as_ptr());
    }
    let info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layer_ptrs)
        .enabled_extension_names(&ext_ptrs);
    // SAFETY: the create info and the strings it points to outlive the call.
    unsafe { entry.create_instance(&info, None) }
        .map_err(|e| VkError::Setup(format!("vkCreateInstance failed ({e}); {INSTALL_HINT}")))
}

/// Every Vulkan 1.3 device, in enumeration order, with the info the CLI lists.
pub fn list_devices() -> Result<Vec<DeviceInfo>, VkError> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, &[], &[])?;
    let out = enumerate(&instance).map(|v| v.into_iter().map(|(_, i, _)| i).collect());
    // SAFETY: no child objects were created from this instance.
    unsafe { instance.destroy_instance(None) };
    out
}

type Candidate = (vk::PhysicalDevice, DeviceInfo, vk::PhysicalDeviceType);

fn enumerate(instance: &ash::Instance) -> Result<Vec<Candidate>, VkError> {
    // SAFETY: valid instance.
    let physicals = unsafe { instance.enumerate_physical_devices() }
        .map_err(|e| VkError::Setup(format!("vkEnumeratePhysicalDevices failed ({e}); {INSTALL_HINT}")))?;
    let mut out = Vec::new();
    for (index, &pd) in physicals.iter().enumerate() {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        // SAFETY: valid physical device; the chained struct lives across the call.
        unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
        let props = props2.properties;
        // SAFETY: valid physical device.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let graphics = families.iter().find(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS));
        let name = props.device_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let info = DeviceInfo {
            index,
            name,
            device_type: device_type_name(props.device_type).into(),
            api_version: version_string(props.api_version),
            driver_name: driver.driver_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
            driver_info: driver.driver_info_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
            timestamp_period: props.limits.timestamp_period,
            timestamp_valid_bits: graphics.map(|f| f.timestamp_valid_bits).unwrap_or(0),
        };
        if props.api_version >= vk::API_VERSION_1_3 && graphics.is_some() {
            out.push((pd, info, props.device_type));
        }
    }
    Ok(out)
}

fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

fn choose(cands: Vec<Candidate>, choice: &DeviceChoice) -> Result<Candidate, VkError> {
    let listing = || cands.iter().map(|c| format!("  {}", c.1)).collect::<Vec<_>>().join("\n");
    if cands.is_empty() {
        return Err(VkError::Setup(format!("no Vulkan 1.3 device with a graphics queue was found; {INSTALL_HINT}")));
    }
    let found = match choice {
        DeviceChoice::Auto => cands.iter().min_by_key(|c| (type_rank(c.2), c.1.index)).cloned(),
        DeviceChoice::Index(i) => cands.iter().find(|c| c.1.index == *i).cloned(),
        DeviceChoice::Name(n) => {
            let n = n.to_lowercase();
            cands.iter().find(|c| c.1.name.to_lowercase().contains(&n)).cloned()
        }
    };
    found.ok_or_else(|| {
        VkError::Setup(format!("--device {choice:?} matches no Vulkan 1.3 device; available:\n{}", listing()))
    })
}

impl Context {
    pub fn new(opts: &ContextOptions) -> Result<Self, VkError> {
        let entry = load_entry()?;
        // SAFETY: plain enumeration.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }.unwrap_or_default();
        let have_validation = layers.iter().any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
        let validation_enabled = match opts.validation {
            Validation::Off => false,
            Validation::IfInstalled => have_validation,
            Validation::Required if !have_validation => {
                return Err(VkError::Setup(
                    "the Khronos validation layer is required but not installed; \
                     `apt-get install vulkan-validationlayers`"
                        .into(),
                ))
            }
            Validation::Required => true,
        };
        let enabled_layers: Vec<&CStr> = if validation_enabled { vec![VALIDATION_LAYER] } else { vec![] };
        let surface_extensions = match opts.presentation {
            Some(display) => ash_window::enumerate_required_extensions(display)
                .map_err(|e| VkError::Setup(format!("this display cannot present through Vulkan ({e})")))?,
            None => &[],
        };
        let instance = create_instance(&entry, &enabled_layers, surface_extensions)?;

        let messages = Arc::new(MessageCounter::default());
        let debug = if validation_enabled {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(debug_callback))
                .user_data(Arc::as_ptr(&messages) as *mut c_void);
            // SAFETY: the user-data pointer stays valid until the messenger is destroyed in Drop.
            let m = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .map_err(|e| VkError::Setup(format!("vkCreateDebugUtilsMessengerEXT failed: {e}")))?;
            Some((loader, m))
        } else {
            None
        };

        let (physical, info, _) = match enumerate(&instance).and_then(|c| choose(c, &opts.device)) {
            Ok(c) => c,
            Err(e) => {
                // SAFETY: tear down what was created above, in reverse order.
                unsafe {
                    if let Some((l, m)) = &debug {
                        l.destroy_debug_utils_messenger(*m, None);
                    }
                    instance.destroy_instance(None);
                }
                return Err(e);
            }
        };
        // SAFETY: valid physical device.
        let (props, features, families) = unsafe {
            (
                instance.get_physical_device_properties(physical),
                instance.get_physical_device_features(physical),
                instance.get_physical_device_queue_family_properties(physical),
            )
        };
        let queue_family = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE))
            .or_else(|| families.iter().position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS)))
            .expect("enumerate() only keeps devices with a graphics queue") as u32;

        let has_pipeline_statistics = features.pipeline_statistics_query == vk::TRUE;
        let has_precise_occlusion = features.occlusion_query_precise == vk::TRUE;
        let has_clip_distance = features.shader_clip_distance == vk::TRUE;
        let has_fragment_stores = features.fragment_stores_and_atomics == vk::TRUE;
        let core = vk::PhysicalDeviceFeatures::default()
            .pipeline_statistics_query(has_pipeline_statistics)
            .occlusion_query_precise(has_precise_occlusion)
            .shader_clip_distance(has_clip_distance)
            .fragment_stores_and_atomics(has_fragment_stores);
        // maintenance4 (required of every 1.3 device): shaderc's SPIR-V for compute shaders
        // declares its workgroup size with LocalSizeId.
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .maintenance4(true);
        let priorities = [1.0f32];
        let queue_info =
            [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        // SAFETY: valid physical device.
        let available = unsafe { instance.enumerate_device_extension_properties(physical) }.unwrap_or_default();
        let has_extension = |name: &CStr| available.iter().any(|e| e.extension_name_as_c_str().ok() == Some(name));
        let mut conditional = vk::PhysicalDeviceConditionalRenderingFeaturesEXT::default();
        let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut conditional);
        if has_extension(ash::ext::conditional_rendering::NAME) {
            // SAFETY: valid physical device; the chained struct lives across the call.
            unsafe { instance.get_physical_device_features2(physical, &mut features2) };
        }
        let has_conditional = conditional.conditional_rendering == vk::TRUE;
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
        // SAFETY: valid physical device of a 1.3 instance; the chained struct lives across the call.
        unsafe { instance.get_physical_device_properties2(physical, &mut props2) };
        let has_fragment_subgroup_max = subgroup.supported_stages.contains(vk::ShaderStageFlags::FRAGMENT)
            && subgroup.supported_operations.contains(vk::SubgroupFeatureFlags::ARITHMETIC);
        let subgroup_size = subgroup.subgroup_size;
        let mut device_extensions: Vec<*const std::ffi::c_char> =
            opts.presentation.map(|_| ash::khr::swapchain::NAME.as_ptr()).into_iter().collect();
        if has_conditional {
            device_extensions.push(ash::ext::conditional_rendering::NAME.as_ptr());
        }
        let mut enable_conditional =
            vk::PhysicalDeviceConditionalRenderingFeaturesEXT::default().conditional_rendering(has_conditional);
        let dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&core)
            .enabled_extension_names(&device_extensions)
            .push_next(&mut f13);
        let dinfo = if has_conditional { dinfo.push_next(&mut enable_conditional) } else { dinfo };
        // SAFETY: the create info and its chain live across the call.
        let device = unsafe { instance.create_device(physical, &dinfo, None) }.map_err(|e| {
            VkError::Setup(format!(
                "vkCreateDevice on {} failed ({e}): voltex needs Vulkan 1.3 with dynamicRendering and synchronization2",
                info.name
            ))
        })?;
        // SAFETY: family and index exist, as requested above.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let conditional_rendering =
            has_conditional.then(|| ash::ext::conditional_rendering::Device::new(&instance, &device));
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device.
        let command_pool = unsafe { device.create_command_pool(&pool_info, None) }?;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| VkError::Setup(format!("gpu-allocator: {e}")))?;

        Ok(Self {
            entry,
            instance,
            debug,
            messages,
            physical,
            info,
            limits: props.limits,
            device,
            queue,
            queue_family,
            command_pool,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            validation_enabled,
            has_pipeline_statistics,
            has_precise_occlusion,
            has_clip_distance,
            has_fragment_stores,
            has_fragment_subgroup_max,
            subgroup_size,
            conditional_rendering,
        })
    }

    /// The validation-message counter (all zero when validation is off).
    pub fn messages(&self) -> &MessageCounter {
        &self.messages
    }

    /// A handle on the counter that outlives the context, so that messages emitted while
    /// the device is destroyed (leaked objects) are counted too.
    pub fn message_counter(&self) -> Arc<MessageCounter> {
        self.messages.clone()
    }

    /// Format features of `format` with optimal tiling.
    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: valid physical device.
        unsafe { self.instance.get_physical_device_format_properties(self.physical, format) }.optimal_tiling_features
    }

    /// Record commands into a fresh primary command buffer, submit, and wait on a fence.
    /// Returns the CPU wall time from submit to fence signal, in milliseconds.
    pub fn submit_and_wait(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<f64, VkError> {
        self.submit(record)?.wait(self)
    }

    /// Record commands into a fresh primary command buffer and submit them with a fence,
    /// without waiting: `Pending::wait` waits and frees them.
    pub fn submit(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<Pending, VkError> {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: all handles are owned by this context; the command buffer and fence live
        // until `Pending::wait`, which waits for the fence before freeing them.
        unsafe {
            let cmd = self.device.allocate_command_buffers(&alloc)?[0];
            let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            let recorded = self.device.begin_command_buffer(cmd, &begin).map(|_| record(cmd));
            let fence = recorded
                .and_then(|_| self.device.end_command_buffer(cmd))
                .and_then(|_| self.device.create_fence(&vk::FenceCreateInfo::default(), None));
            let fence = match fence {
                Ok(f) => f,
                Err(e) => {
                    self.device.free_command_buffers(self.command_pool, &[cmd]);
                    return Err(e.into());
                }
            };
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
            let t0 = std::time::Instant::now();
            if let Err(e) = self.device.queue_submit2(self.queue, &submit, fence) {
                self.device.destroy_fence(fence, None);
                self.device.free_command_buffers(self.command_pool, &[cmd]);
                return Err(e.into());
            }
            Ok(Pending { cmd, fence, t0 })
        }
    }
}

/// A submitted command buffer and its fence.
#[must_use = "a pending submission must be waited for"]
pub struct Pending {
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    t0: std::time::Instant,
}

impl Pending {
    /// Wait for the fence, free the command buffer; the CPU time from submit to signal, ms.
    pub fn wait(self, ctx: &Context) -> Result<f64, VkError> {
        // SAFETY: the fence and command buffer belong to `ctx`; after the wait the GPU no
        // longer uses them.
        unsafe {
            let result = ctx.device.wait_for_fences(&[self.fence], true, u64::MAX);
            let ms = self.t0.elapsed().as_secs_f64() * 1e3;
            if result.is_err() {
                // Device loss: nothing will signal; make sure the GPU is done before freeing.
                let _ = ctx.device.device_wait_idle();
            }
            ctx.device.destroy_fence(self.fence, None);
            ctx.device.free_command_buffers(ctx.command_pool, &[self.cmd]);
            result?;
            Ok(ms)
        }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: reverse creation order; the caller destroyed its resources before dropping.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_command_pool(self.command_pool, None);
            self.device.destroy_device(None);
            if let Some((loader, m)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(m, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
