//! RAII for the explicitly destroyed GPU objects: the `Destroy` trait and the `Guard`.
//!
//! Vulkan objects are destroyed with the device that made them, so they cannot simply drop
//! themselves: `Destroy::destroy(self, ctx)` destroys an object (or a composite owner of
//! several) on `ctx`. A builder that creates objects in sequence wraps each in a
//! `Guard` (`ctx.guard(obj)`), which borrows the context, so a guarded object cannot outlive
//! it, and destroys the object when dropped: every early return (`?`) releases what was made
//! so far. `Guard::into_inner` disarms it once the object has an owner.

use super::{Buffer, Context, Image, PassQueries};
use ash::vk;
use std::ops::{Deref, DerefMut};

/// An object that is destroyed explicitly on the context that created it.
pub trait Destroy {
    /// Destroy `self` (and everything it owns) on `ctx`. The caller guarantees the GPU no
    /// longer uses it.
    fn destroy(self, ctx: &Context);
}

/// Destroys its object when dropped, unless `into_inner` takes it out first.
#[must_use = "a guard dropped at once destroys its object"]
pub struct Guard<'a, T: Destroy> {
    ctx: &'a Context,
    value: Option<T>,
}

impl<'a, T: Destroy> Guard<'a, T> {
    pub fn new(ctx: &'a Context, value: T) -> Self {
        Self { ctx, value: Some(value) }
    }

    /// Disarm the guard: the object is the caller's to destroy.
    pub fn into_inner(mut self) -> T {
        self.value.take().expect("a guard holds its value until into_inner or drop")
    }
}

impl<T: Destroy> Deref for Guard<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.value.as_ref().expect("a guard holds its value until into_inner or drop")
    }
}

impl<T: Destroy> DerefMut for Guard<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        self.value.as_mut().expect("a guard holds its value until into_inner or drop")
    }
}

impl<T: Destroy> Drop for Guard<'_, T> {
    fn drop(&mut self) {
        if let Some(v) = self.value.take() {
            v.destroy(self.ctx);
        }
    }
}

impl Context {
    /// `Guard::new(self, value)`.
    pub fn guard<T: Destroy>(&self, value: T) -> Guard<'_, T> {
        Guard::new(self, value)
    }
}

macro_rules! destroy_raw {
    ($($ty:ty => $f:ident),* $(,)?) => {$(
        impl Destroy for $ty {
            fn destroy(self, ctx: &Context) {
                // SAFETY: the handle was created on `ctx.device` (a null handle is ignored);
                // the caller guarantees the GPU no longer uses it.
                unsafe { ctx.device.$f(self, None) }
            }
        }
    )*};
}

destroy_raw! {
    vk::Sampler => destroy_sampler,
    vk::DescriptorPool => destroy_descriptor_pool,
    vk::DescriptorSetLayout => destroy_descriptor_set_layout,
    vk::PipelineLayout => destroy_pipeline_layout,
    vk::Pipeline => destroy_pipeline,
    vk::ShaderModule => destroy_shader_module,
    vk::QueryPool => destroy_query_pool,
    vk::Semaphore => destroy_semaphore,
    vk::Fence => destroy_fence,
}

impl Destroy for Buffer {
    fn destroy(self, ctx: &Context) {
        Buffer::destroy(self, ctx)
    }
}

impl Destroy for Image {
    fn destroy(self, ctx: &Context) {
        Image::destroy(self, ctx)
    }
}

impl Destroy for PassQueries {
    fn destroy(self, ctx: &Context) {
        PassQueries::destroy(self, ctx)
    }
}

impl<T: Destroy> Destroy for Option<T> {
    fn destroy(self, ctx: &Context) {
        if let Some(v) = self {
            v.destroy(ctx);
        }
    }
}

/// Reverse order: the last made is destroyed first.
impl<T: Destroy> Destroy for Vec<T> {
    fn destroy(self, ctx: &Context) {
        for v in self.into_iter().rev() {
            v.destroy(ctx);
        }
    }
}

impl<T: Destroy, const N: usize> Destroy for [T; N] {
    fn destroy(self, ctx: &Context) {
        for v in self.into_iter().rev() {
            v.destroy(ctx);
        }
    }
}

impl<A: Destroy, B: Destroy> Destroy for (A, B) {
    fn destroy(self, ctx: &Context) {
        self.1.destroy(ctx);
        self.0.destroy(ctx);
    }
}

impl<A: Destroy, B: Destroy, C: Destroy> Destroy for (A, B, C) {
    fn destroy(self, ctx: &Context) {
        self.2.destroy(ctx);
        self.1.destroy(ctx);
        self.0.destroy(ctx);
    }
}
