use std::sync::Arc;

use ash::vk;

use crate::context::Context;
use crate::conv::{self, PipelineStatistics};
use crate::error::{Error, Result, VkResultExt};

/// A pool of GPU timestamps. Reset it in the command buffer before writing.
pub struct TimestampQueries {
    ctx: Arc<Context>,
    pool: vk::QueryPool,
    count: u32,
}

impl TimestampQueries {
    /// `None` when the graphics queue cannot write timestamps.
    pub fn new(ctx: &Arc<Context>, name: &str, count: u32) -> Result<Option<Self>> {
        if ctx.caps().timestamp_valid_bits == 0 || count == 0 {
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: valid create info on a live device.
        let pool = unsafe { ctx.device().create_query_pool(&info, None) }.call("vkCreateQueryPool")?;
        ctx.set_name(pool, name);
        Ok(Some(TimestampQueries {
            ctx: ctx.clone(),
            pool,
            count,
        }))
    }

    pub fn reset(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording outside a render pass; the range is inside the pool.
        unsafe { self.ctx.device().cmd_reset_query_pool(cmd, self.pool, 0, self.count) };
    }

    pub fn write(&self, cmd: vk::CommandBuffer, stage: vk::PipelineStageFlags2, index: u32) {
        debug_assert!(index < self.count);
        // SAFETY: cmd is recording; the query was reset earlier in this command buffer.
        unsafe { self.ctx.device().cmd_write_timestamp2(cmd, stage, self.pool, index) };
    }

    /// All timestamps in nanoseconds, waiting for them to be available.
    pub fn read_ns(&self) -> Result<Vec<f64>> {
        let mut raw = vec![0u64; self.count as usize];
        // SAFETY: the pool holds `count` 64-bit results; WAIT blocks until they are written.
        unsafe {
            self.ctx.device().get_query_pool_results(
                self.pool,
                0,
                &mut raw,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .call("vkGetQueryPoolResults(timestamps)")?;
        let caps = self.ctx.caps();
        Ok(raw
            .iter()
            .map(|&t| {
                conv::map_ticks_to_ns(
                    conv::map_timestamp_bits(t, caps.timestamp_valid_bits),
                    caps.timestamp_period_ns,
                )
            })
            .collect())
    }
}

impl Drop for TimestampQueries {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no pending work uses this pool.
        unsafe { self.ctx.device().destroy_query_pool(self.pool, None) };
    }
}

/// Counters requested: all eleven but the two geometry-shader ones.
const STAT_COUNT: usize = 9;

/// One pipeline-statistics query over every counter the device's enabled features allow.
pub struct PipelineStatisticsQuery {
    ctx: Arc<Context>,
    pool: vk::QueryPool,
    flags: vk::QueryPipelineStatisticFlags,
    count: u32,
}

impl PipelineStatisticsQuery {
    /// `count` independent queries. `None` when the device lacks `pipelineStatisticsQuery`.
    pub fn new(ctx: &Arc<Context>, name: &str, count: u32) -> Result<Option<Self>> {
        if !ctx.caps().enabled.pipeline_statistics_query || count == 0 {
            return Ok(None);
        }
        // Geometry counters need the geometryShader feature, which Tessera does not enable.
        let flags = conv::PIPELINE_STATISTIC_BITS
            .iter()
            .map(|b| b.0)
            .filter(|b| {
                !b.intersects(
                    vk::QueryPipelineStatisticFlags::GEOMETRY_SHADER_INVOCATIONS
                        | vk::QueryPipelineStatisticFlags::GEOMETRY_SHADER_PRIMITIVES,
                )
            })
            .fold(vk::QueryPipelineStatisticFlags::empty(), |a, b| a | b);
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::PIPELINE_STATISTICS)
            .query_count(count)
            .pipeline_statistics(flags);
        // SAFETY: valid create info; the feature is enabled on this device.
        let pool = unsafe { ctx.device().create_query_pool(&info, None) }.call("vkCreateQueryPool")?;
        ctx.set_name(pool, name);
        Ok(Some(PipelineStatisticsQuery {
            ctx: ctx.clone(),
            pool,
            flags,
            count,
        }))
    }

    pub fn reset(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording outside a render pass.
        unsafe { self.ctx.device().cmd_reset_query_pool(cmd, self.pool, 0, self.count) };
    }

    pub fn begin(&self, cmd: vk::CommandBuffer, index: u32) {
        // SAFETY: cmd is recording and the query was reset.
        unsafe {
            self.ctx
                .device()
                .cmd_begin_query(cmd, self.pool, index, vk::QueryControlFlags::empty())
        };
    }

    pub fn end(&self, cmd: vk::CommandBuffer, index: u32) {
        // SAFETY: a matching begin was recorded in this command buffer.
        unsafe { self.ctx.device().cmd_end_query(cmd, self.pool, index) };
    }

    /// The counters of query `index`, waiting for them.
    pub fn read(&self, index: u32) -> Result<PipelineStatistics> {
        debug_assert_eq!(self.flags.as_raw().count_ones() as usize, STAT_COUNT);
        let mut raw = [[0u64; STAT_COUNT]; 1];
        // SAFETY: one element of STAT_COUNT u64s is exactly one query's results with these flags.
        unsafe {
            self.ctx.device().get_query_pool_results(
                self.pool,
                index,
                &mut raw,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .call("vkGetQueryPoolResults(pipeline statistics)")?;
        conv::map_pipeline_statistics(self.flags, &raw[0]).ok_or_else(|| Error::Invalid {
            what: "pipeline statistics".into(),
            why: "short result".into(),
        })
    }
}

impl Drop for PipelineStatisticsQuery {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no pending work uses this pool.
        unsafe { self.ctx.device().destroy_query_pool(self.pool, None) };
    }
}
