//! Finding an adapter and opening a device with the limits the step needs.

use crate::error::{Error, Result};

#[derive(Clone)]
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// The step's pipelines built on this device, shared by its simulations.
    pub(super) pipelines: super::pipelines::Cache,
}

impl GpuContext {
    /// Opens the first adapter wgpu offers on its primary backends (Vulkan, Metal, DX12),
    /// or on those WGPU_BACKEND names. The GL backend is left out unless named: on Mesa's
    /// llvmpipe through GL, 6 of the 20 two-hundred-step comparisons with the CPU path
    /// failed (positions off by up to 0.23 m), where Vulkan's lavapipe passes them all.
    pub fn new() -> Result<GpuContext> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::PRIMARY;
        let instance = wgpu::Instance::new(desc.with_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| {
            Error::Gpu(format!(
                "no GPU adapter found on Vulkan, Metal or DX12 ({e}); WGPU_BACKEND=gl would \
                 take the GL backend, whose answers differ from the CPU path's"
            ))
        })?;
        let info = adapter.get_info();
        let have = adapter.limits();
        // the storage buffers the busiest entry point binds (the default request is 8),
        // and the adapter's largest buffers
        let storage = super::pipelines::storage_buffers_needed();
        let need = wgpu::Limits {
            max_storage_buffers_per_shader_stage: storage,
            max_storage_buffer_binding_size: have.max_storage_buffer_binding_size,
            max_buffer_size: have.max_buffer_size,
            max_compute_workgroups_per_dimension: have.max_compute_workgroups_per_dimension,
            ..wgpu::Limits::downlevel_defaults()
        };
        if have.max_storage_buffers_per_shader_stage < storage {
            return Err(Error::Gpu(format!(
                "adapter {} offers {} storage buffers per stage; the step needs {storage}",
                info.name, have.max_storage_buffers_per_shader_stage
            )));
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("eisph"),
            required_features: wgpu::Features::empty(),
            required_limits: need,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open a device on {}: {e}", info.name)))?;
        Ok(GpuContext {
            device,
            queue,
            info,
            pipelines: Default::default(),
        })
    }

    /// Whether the adapter is a software rasteriser running on the CPU (lavapipe,
    /// SwiftShader, WARP), where the CPU path is the faster choice.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, Cpu"
    pub fn describe(&self) -> String {
        format!(
            "{}, {:?}, {:?}",
            self.info.name, self.info.backend, self.info.device_type
        )
    }
}

/// The adapter for a GPU test, or None with a "skipped" line when there is none. With
/// EISPH_REQUIRE_GPU=1 (CI) a missing adapter fails the test instead.
pub fn for_test(test: &str) -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(c) => {
            eprintln!("{test}: on {}", c.describe());
            Some(c)
        }
        Err(e) => {
            if std::env::var("EISPH_REQUIRE_GPU")
                .map(|v| v == "1")
                .unwrap_or(false)
            {
                panic!("{test}: EISPH_REQUIRE_GPU=1 but {e}");
            }
            eprintln!("{test}: skipped: {e}");
            None
        }
    }
}
