//! The mannequin on the GPU: its mesh once, and per view a block of joint matrices and one
//! instance (matrix base, colour) per drawn body; the vertex shader (`vs_skinned` in
//! `shader.wgsl`) poses it by linear blend skinning, `v' = sum_i w_i J[base + j_i] v`, with
//! `J = world_from_body(pose) * body_from_world(bind)` ([`sim::mannequin`]). One draw per body.

use bytemuck::{Pod, Zeroable};
use glam::Mat4;
use sim::mannequin::Mannequin;
use wgpu::util::DeviceExt;

use super::pipeline::{Drawing, PipelineParts, body_pipeline, uniform_layout};

/// Joint matrices per view (the uniform array's length in `shader.wgsl`): 16 KiB, within every
/// backend's uniform binding, enough for 17 bodies of 15 joints.
pub const MAX_MATRICES: usize = 256;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct SkinVertex {
    pos: [f32; 3],
    normal: [f32; 3],
    joints: [u16; 4],
    weights: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct SkinInstance {
    base: u32,
    _pad: [u32; 3],
    color: [f32; 4],
}

/// One body to draw skinned: its `world_from_body` per joint and its colour (alpha < 1:
/// blended).
pub type SkinDraw = (Vec<Mat4>, [f32; 4]);

/// The mannequin's buffers and pipelines.
pub(super) struct SkinnedMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
    inverse_binds: Vec<Mat4>,
    layout: wgpu::BindGroupLayout,
    opaque: wgpu::RenderPipeline,
    blended: wgpu::RenderPipeline,
}

/// One view's joint matrices and instances.
pub(super) struct SkinnedView {
    matrices: wgpu::Buffer,
    instances: wgpu::Buffer,
    capacity: usize,
    bind_group: wgpu::BindGroup,
    /// Instances to draw, the opaque ones first.
    draws: u32,
    opaque: u32,
}

impl SkinnedMesh {
    /// Uploads `m` and builds its two pipelines (opaque, blended) from the renderer's `shader`,
    /// its view uniforms' `uniforms` layout and its formats (`shapes`).
    pub(super) fn new(
        device: &wgpu::Device,
        m: &Mannequin,
        shader: &wgpu::ShaderModule,
        uniforms: &wgpu::BindGroupLayout,
        shapes: &PipelineParts<'_>,
    ) -> Self {
        let verts: Vec<SkinVertex> = (0..m.mesh.positions.len())
            .map(|i| SkinVertex {
                pos: m.mesh.positions[i],
                normal: m.mesh.normals[i],
                joints: m.joints[i],
                weights: m.weights[i],
            })
            .collect();
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mannequin vertices"),
            contents: bytemuck::cast_slice(&verts),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mannequin indices"),
            contents: bytemuck::cast_slice(&m.mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let layout = uniform_layout(device, "mannequin joints", wgpu::ShaderStages::VERTEX);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mannequin pipeline layout"),
            bind_group_layouts: &[Some(uniforms), Some(&layout)],
            immediate_size: 0,
        });
        let parts = PipelineParts {
            shader,
            layout: &pipeline_layout,
            ..*shapes
        };
        let make = |blend: bool| pipeline(device, &parts, blend);
        Self {
            vertices,
            indices,
            count: m.mesh.indices.len() as u32,
            inverse_binds: m.inverse_binds(),
            opaque: make(false),
            blended: make(true),
            layout,
        }
    }

    /// A view's buffers.
    pub(super) fn view(&self, device: &wgpu::Device) -> SkinnedView {
        let matrices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mannequin joint matrices"),
            size: (MAX_MATRICES * std::mem::size_of::<[[f32; 4]; 4]>()) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mannequin view"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: matrices.as_entire_binding(),
            }],
        });
        SkinnedView {
            matrices,
            instances: skin_instances(device, 4),
            capacity: 4,
            bind_group,
            draws: 0,
            opaque: 0,
        }
    }

    /// Uploads the bodies of one view: opaque first, as many as [`MAX_MATRICES`] hold.
    pub(super) fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        v: &mut SkinnedView,
        skins: &[SkinDraw],
    ) {
        let joints = self.inverse_binds.len().max(1);
        let mut order: Vec<&SkinDraw> = skins.iter().filter(|s| s.1[3] >= 0.99).collect();
        v.opaque = order.len().min(MAX_MATRICES / joints) as u32;
        order.extend(skins.iter().filter(|s| s.1[3] < 0.99));
        order.truncate(MAX_MATRICES / joints);
        let mut matrices: Vec<[[f32; 4]; 4]> = Vec::with_capacity(order.len() * joints);
        let mut instances = Vec::with_capacity(order.len());
        for (k, (world_from_body, color)) in order.iter().enumerate() {
            for (j, inv) in self.inverse_binds.iter().enumerate() {
                let w = world_from_body.get(j).copied().unwrap_or(Mat4::IDENTITY);
                matrices.push((w * *inv).to_cols_array_2d());
            }
            instances.push(SkinInstance {
                base: (k * joints) as u32,
                _pad: [0; 3],
                color: *color,
            });
        }
        queue.write_buffer(&v.matrices, 0, bytemuck::cast_slice(&matrices));
        if instances.len() > v.capacity {
            v.capacity = instances.len().next_power_of_two();
            v.instances = skin_instances(device, v.capacity);
        }
        queue.write_buffer(&v.instances, 0, bytemuck::cast_slice(&instances));
        v.draws = instances.len() as u32;
    }

    /// Draws the view's opaque bodies (`blended` false) or its translucent ones.
    pub(super) fn paint(&self, pass: &mut wgpu::RenderPass<'_>, v: &SkinnedView, blended: bool) {
        let range = if blended {
            v.opaque..v.draws
        } else {
            0..v.opaque
        };
        if range.is_empty() {
            return;
        }
        pass.set_pipeline(if blended { &self.blended } else { &self.opaque });
        pass.set_bind_group(1, &v.bind_group, &[]);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, v.instances.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for k in range {
            pass.draw_indexed(0..self.count, 0, k..k + 1);
        }
    }
}

fn skin_instances(device: &wgpu::Device, n: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("mannequin instances"),
        size: (n * std::mem::size_of::<SkinInstance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn pipeline(device: &wgpu::Device, parts: &PipelineParts<'_>, blend: bool) -> wgpu::RenderPipeline {
    let vertex_attrs = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x3, 2 => Uint16x4, 3 => Float32x4
    ];
    let instance_attrs = wgpu::vertex_attr_array![4 => Uint32, 5 => Float32x4];
    let instance_attrs = [
        instance_attrs[0],
        wgpu::VertexAttribute {
            offset: 16,
            ..instance_attrs[1]
        },
    ];
    let buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<SkinVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &vertex_attrs,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<SkinInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &instance_attrs,
        }),
    ];
    // Translucent over the shapes (both): it does not hide what is behind it from itself.
    let d = Drawing {
        blend,
        depth_write: !blend,
        on_top: false,
    };
    body_pipeline(device, parts, "vs_skinned", &buffers, d)
}
