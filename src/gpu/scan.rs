//! The exclusive prefix sum (shaders/prefix_sum.wgsl): reduce-then-scan over levels of
//! 256, all levels in one buffer, correct for any length. The input is level 0 of that
//! buffer (`data`), scanned in place: the grid counts straight into it. A gate word, read
//! by every workgroup, skips the scan where it is 0 (the steps that do not sort keep the
//! last scan in place, so copying it out again gives the same cell starts).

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

/// The word that gates the scan: the scan runs where `buffer[index]` is not 0.
pub struct Gate<'a> {
    pub buffer: &'a wgpu::Buffer,
    pub index: u32,
}

const B: usize = 256;
const STRIDE: u64 = 256;

impl Scan {
    /// A scan of `n` u32 values (n may be 0), always run (`gate` None) or gated.
    pub fn new(ctx: &GpuContext, n: usize, gate: Option<Gate>) -> Scan {
        let device = &ctx.device;
        // ungated: a gate word of its own that is always 1
        let always;
        let (gate_buf, gate_index) = match gate {
            Some(g) => (g.buffer, g.index),
            None => {
                always = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("scan gate"),
                    contents: bytemuck::bytes_of(&1u32),
                    usage: wgpu::BufferUsages::STORAGE,
                });
                (&always, 0)
            }
        };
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
                gate: gate_index,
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
        let bgl = layout(device);
        let bind = bind_group(device, &bgl, &data, &ubuf, gate_buf);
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

    /// The buffer whose first n words are the input, scanned in place (at least n words).
    pub fn data(&self) -> &wgpu::Buffer {
        &self.data
    }

    /// Records: copy `input` (n u32) in where given (else the input is already in
    /// `data`), scan where the gate allows, copy the n exclusive sums to `output`.
    pub fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        input: Option<&wgpu::Buffer>,
        output: &wgpu::Buffer,
    ) {
        if self.n == 0 {
            return;
        }
        let bytes = (self.n * 4) as u64;
        if let Some(input) = input {
            enc.copy_buffer_to_buffer(input, 0, &self.data, 0, bytes);
        }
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

/// The scan's bindings: the levels, a level's uniform (at a dynamic offset) and the gate.
fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    })
}

/// The scan's bind group over the levels `data`, their uniforms `ubuf` and the gate word's
/// buffer.
fn bind_group(
    device: &wgpu::Device,
    bgl: &wgpu::BindGroupLayout,
    data: &wgpu::Buffer,
    ubuf: &wgpu::Buffer,
    gate_buf: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("scan"),
        layout: bgl,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: data.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: ubuf,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: gate_buf.as_entire_binding(),
            },
        ],
    })
}
