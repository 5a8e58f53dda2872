//! Query pools: timestamps, precise occlusion and pipeline statistics, per pass.
//!
//! Timestamps are masked by the queue's `timestampValidBits` and scaled by the device's
//! `timestampPeriod`. On lavapipe they are CPU clock readings taken after a flush: the study
//! pairs them with the clock-independent counts gathered here.

use super::{Context, VkError};
use ash::vk;

/// Statistics gathered per pass (the order of the values in a result).
pub const PIPELINE_STATISTICS: vk::QueryPipelineStatisticFlags = vk::QueryPipelineStatisticFlags::from_raw(
    vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES.as_raw(),
);

/// Results of one pass.
#[derive(Clone, Debug, Default)]
pub struct PassResult {
    pub name: String,
    pub gpu_ms: f64,
    /// Fragment shader invocations (pipeline statistics), when the device has them.
    pub fragment_invocations: Option<u64>,
    pub clipping_primitives: Option<u64>,
    /// Samples that passed the per-fragment tests (precise occlusion query).
    pub occlusion_samples: Option<u64>,
}

/// Milliseconds between two raw timestamps of `ctx`'s graphics queue: masked by its
/// `timestampValidBits` (a narrow counter wraps modulo 2^bits) and scaled by the device's
/// `timestampPeriod`.
pub fn timestamp_ms(ctx: &Context, t0: u64, t1: u64) -> f64 {
    ticks_to_ms(ctx.info.timestamp_valid_bits, ctx.info.timestamp_period, t0, t1)
}

/// Milliseconds from raw timestamp `t0` to `t1` of a counter with `valid_bits` valid bits
/// (bits above them are ignored) that ticks every `period_ns` nanoseconds. The counter wraps
/// modulo 2^valid_bits, so `t1` below `t0` is a wrap: the interval is taken modulo 2^bits
/// (one wrap at most between two timestamps of one pass).
pub fn ticks_to_ms(valid_bits: u32, period_ns: f32, t0: u64, t1: u64) -> f64 {
    let mask = if valid_bits >= 64 { u64::MAX } else { (1u64 << valid_bits) - 1 };
    ((t1 & mask).wrapping_sub(t0 & mask) & mask) as f64 * period_ns as f64 * 1e-6
}

/// Up to `capacity` passes: two timestamps, one statistics and one occlusion query each.
pub struct PassQueries {
    timestamps: vk::QueryPool,
    statistics: Option<vk::QueryPool>,
    occlusion: vk::QueryPool,
    capacity: u32,
    names: Vec<String>,
    precise: bool,
}

impl PassQueries {
    pub fn new(ctx: &Context, capacity: u32) -> Result<Self, VkError> {
        let ts = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2 * capacity);
        let oc = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::OCCLUSION).query_count(capacity);
        let st = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::PIPELINE_STATISTICS)
            .query_count(capacity)
            .pipeline_statistics(PIPELINE_STATISTICS);
        let bits = ctx.info.timestamp_valid_bits;
        if bits == 0 {
            return Err(VkError::Setup(format!("{} has no timestamp support on its graphics queue", ctx.info.name)));
        }
        // SAFETY: valid device and create infos; each pool is guarded until Self owns it.
        unsafe {
            let timestamps = ctx.guard(ctx.device.create_query_pool(&ts, None)?);
            let statistics = ctx.guard(if ctx.has_pipeline_statistics {
                Some(ctx.device.create_query_pool(&st, None)?)
            } else {
                None
            });
            let occlusion = ctx.device.create_query_pool(&oc, None)?;
            Ok(Self {
                timestamps: timestamps.into_inner(),
                statistics: statistics.into_inner(),
                occlusion,
                capacity,
                names: Vec::new(),
                precise: ctx.has_precise_occlusion,
            })
        }
    }

    /// Reset every query; record once per frame, outside any rendering.
    pub fn reset(&mut self, ctx: &Context, cmd: vk::CommandBuffer) {
        self.names.clear();
        // SAFETY: recording outside a render pass instance.
        unsafe {
            ctx.device.cmd_reset_query_pool(cmd, self.timestamps, 0, 2 * self.capacity);
            ctx.device.cmd_reset_query_pool(cmd, self.occlusion, 0, self.capacity);
            if let Some(p) = self.statistics {
                ctx.device.cmd_reset_query_pool(cmd, p, 0, self.capacity);
            }
        }
    }

    /// Begin a named pass: start timestamp, then the statistics and occlusion queries.
    /// Record outside the pass's rendering instance; returns the pass index.
    pub fn begin(&mut self, ctx: &Context, cmd: vk::CommandBuffer, name: &str) -> u32 {
        let i = self.names.len() as u32;
        assert!(i < self.capacity, "more passes than the query pools were sized for");
        self.names.push(name.to_string());
        let flags = if self.precise { vk::QueryControlFlags::PRECISE } else { vk::QueryControlFlags::empty() };
        // SAFETY: query indices are within the pools, which were reset this frame.
        unsafe {
            ctx.device.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, self.timestamps, 2 * i);
            if let Some(p) = self.statistics {
                ctx.device.cmd_begin_query(cmd, p, i, vk::QueryControlFlags::empty());
            }
            ctx.device.cmd_begin_query(cmd, self.occlusion, i, flags);
        }
        i
    }

    pub fn end(&self, ctx: &Context, cmd: vk::CommandBuffer, i: u32) {
        // SAFETY: matches a `begin` with the same index in this command buffer.
        unsafe {
            ctx.device.cmd_end_query(cmd, self.occlusion, i);
            if let Some(p) = self.statistics {
                ctx.device.cmd_end_query(cmd, p, i);
            }
            ctx.device.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, self.timestamps, 2 * i + 1);
        }
    }

    /// Record a copy of pass `i`'s occlusion count (32 bits, waiting for it on the device)
    /// into `dst` at `offset`: a conditional-rendering predicate.
    pub fn copy_occlusion(&self, ctx: &Context, cmd: vk::CommandBuffer, i: u32, dst: vk::Buffer, offset: u64) {
        // SAFETY: recording outside rendering; the query was ended earlier in this buffer.
        unsafe {
            ctx.device.cmd_copy_query_pool_results(
                cmd,
                self.occlusion,
                i,
                1,
                dst,
                offset,
                4,
                vk::QueryResultFlags::WAIT,
            )
        };
    }

    /// Read the results of the passes recorded this frame (after the frame's fence).
    pub fn results(&self, ctx: &Context) -> Result<Vec<PassResult>, VkError> {
        let n = self.names.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let mut ts = vec![0u64; 2 * n];
        let mut oc = vec![0u64; n];
        let mut st = vec![0u64; 2 * n];
        let wait = vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT;
        // SAFETY: the frame's fence has signalled; the slices match the query counts.
        unsafe {
            ctx.device.get_query_pool_results(self.timestamps, 0, &mut ts, wait)?;
            ctx.device.get_query_pool_results(self.occlusion, 0, &mut oc, wait)?;
            if let Some(p) = self.statistics {
                // Two statistics per query: results come as consecutive u64 pairs.
                let pairs: &mut [[u64; 2]] = std::slice::from_raw_parts_mut(st.as_mut_ptr() as *mut [u64; 2], n);
                ctx.device.get_query_pool_results(p, 0, pairs, wait)?;
            }
        }
        Ok((0..n)
            .map(|i| {
                // Statistics are written in increasing bit order: CLIPPING_PRIMITIVES (0x40)
                // before FRAGMENT_SHADER_INVOCATIONS (0x80).
                let (clip, frag) = (st[2 * i], st[2 * i + 1]);
                PassResult {
                    name: self.names[i].clone(),
                    gpu_ms: timestamp_ms(ctx, ts[2 * i], ts[2 * i + 1]),
                    fragment_invocations: self.statistics.map(|_| frag),
                    clipping_primitives: self.statistics.map(|_| clip),
                    occlusion_samples: Some(oc[i]),
                }
            })
            .collect())
    }

    pub fn destroy(self, ctx: &Context) {
        // SAFETY: no command buffer using the pools is pending.
        unsafe {
            ctx.device.destroy_query_pool(self.timestamps, None);
            ctx.device.destroy_query_pool(self.occlusion, None);
            if let Some(p) = self.statistics {
                ctx.device.destroy_query_pool(p, None);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ticks_to_ms;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn full_width_counter_with_unit_period() {
        assert_eq!(ticks_to_ms(64, 1.0, 1_000_000, 3_000_000), 2.0);
        assert_eq!(ticks_to_ms(64, 1.0, 5, 5), 0.0);
        // A 64-bit counter wraps too: 6 ticks from MAX - 5 to 0.
        assert!(close(ticks_to_ms(64, 1.0, u64::MAX - 5, 0), 6e-6));
    }

    #[test]
    fn narrow_counter_wraps_modulo_its_valid_bits() {
        // 36 valid bits, 52.08 ns a tick (the period as the f32 the device reports).
        let p = 52.08f32;
        let top = (1u64 << 36) - 1;
        // 100 ticks before the wrap to 50 ticks after it: 151 ticks.
        assert!(close(ticks_to_ms(36, p, top - 100, 50), 151.0 * p as f64 * 1e-6));
        // No wrap: the plain difference.
        assert!(close(ticks_to_ms(36, p, 1000, 4000), 3000.0 * p as f64 * 1e-6));
        // Bits above the valid ones are ignored, on either timestamp.
        let junk = 0xABCu64 << 40;
        assert!(close(ticks_to_ms(36, p, junk | (top - 100), 50), 151.0 * p as f64 * 1e-6));
        assert!(close(ticks_to_ms(36, p, top - 100, junk | 50), 151.0 * p as f64 * 1e-6));
        // 32 bits with a period of 83.333 ns (a 12 MHz clock): from 0xFFFF_FFF0 to 0x10 is 32
        // ticks, not 2^32 - 2^5 backwards or a huge u64 difference.
        let p = 83.333f32;
        assert!(close(ticks_to_ms(32, p, 0xFFFF_FFF0, 0x10), 32.0 * p as f64 * 1e-6));
        // The longest interval a 32-bit counter can express: 2^32 - 1 ticks.
        assert!(close(ticks_to_ms(32, 1.0, 1, 0), (u32::MAX as f64) * 1e-6));
    }

    #[test]
    fn period_scales_ticks_to_nanoseconds() {
        assert!(close(ticks_to_ms(48, 40.0, 0, 25_000), 1.0));
        assert!(close(ticks_to_ms(48, 0.5, 0, 2_000_000), 1.0));
    }
}
