//! The exclusive prefix sum (shaders/prefix_sum.wgsl): reduce-then-scan over levels of
//! 256, all levels in one buffer, correct for any length.

use super::context::GpuContext;
use crate::params::Level;
use wgpu::util::DeviceExt;

pub struct Scan {
    up: wgpu::ComputePipeline,
    down: wgpu::ComputePipeline,
    bind: wgpu::BindGroup,
    data: wgpu::Buffer,
    /// (level uniform offset, workgroups) per level, bottom first.
    levels: Vec<(u32, u32)>,
    n: usize,
}

const B: usize = 256;
const STRIDE: u64 = 256;

impl Scan {
    /// A scan of `n` u32 values (n may be 0).
    pub fn new(ctx: &GpuContext, n: usize) -> Scan {
        let device = &ctx.device;
        // level sizes: n, ceil(n/256), ... down to one block
        let mut sizes = vec![n.max(1)];
        while *sizes.last().unwrap() > B {
            let s = sizes.last().unwrap().div_ceil(B);
            sizes.push(s);
        }
        let mut offsets = Vec::new();
        let mut at = 0usize;
        for &s in &sizes {
            offsets.push(at);
            at += s;
        }
        let top_out = at;
        at += 1;
        let mut uniforms: Vec<u8> = Vec::new();
        let mut levels = Vec::new();
        for (k, &s) in sizes.iter().enumerate() {
            let out = if k + 1 < sizes.len() {
                offsets[k + 1]
            } else {
                top_out
            };
            let l = Level {
                offset_in: offsets[k] as u32,
                n_in: s as u32,
                offset_out: out as u32,
                pad: 0,
            };
            levels.push(((k as u64 * STRIDE) as u32, s.div_ceil(B) as u32));
            let mut block = bytemuck::bytes_of(&l).to_vec();
            block.resize(STRIDE as usize, 0);
            uniforms.extend(block);
        }
        let data = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scan levels"),
            size: (at * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scan levels uniform"),
            contents: &uniforms,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scan"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: false },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(16),
                    },
                    count: None,
                },
            ],
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scan"),
            layout: &bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: data.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &ubuf,
                        offset: 0,
                        size: wgpu::BufferSize::new(16),
                    }),
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scan"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("prefix_sum"),
            source: wgpu::ShaderSource::Wgsl(super::PREFIX_SUM.into()),
        });
        let mk = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Scan {
            up: mk("scan_up"),
            down: mk("scan_down"),
            bind,
            data,
            levels,
            n,
        }
    }

    /// Records: copy `input` (n u32) in, scan, copy the n exclusive sums to `output`.
    pub fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        input: &wgpu::Buffer,
        output: &wgpu::Buffer,
    ) {
        if self.n == 0 {
            return;
        }
        let bytes = (self.n * 4) as u64;
        enc.copy_buffer_to_buffer(input, 0, &self.data, 0, bytes);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("prefix sum"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.up);
            for &(off, groups) in &self.levels {
                pass.set_bind_group(0, &self.bind, &[off]);
                pass.dispatch_workgroups(groups, 1, 1);
            }
            pass.set_pipeline(&self.down);
            for &(off, groups) in self.levels.iter().rev().skip(1) {
                pass.set_bind_group(0, &self.bind, &[off]);
                pass.dispatch_workgroups(groups, 1, 1);
            }
        }
        enc.copy_buffer_to_buffer(&self.data, 0, output, 0, bytes);
    }
}
