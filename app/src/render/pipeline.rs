//! The render pipelines of the bodies (shapes and mannequin alike): one vertex entry point with
//! a vertex and an instance buffer, back faces culled (the meshes face outward,
//! counter-clockwise), lit by `fs_main`, in one of three ways ([`Drawing`]); and the layout of
//! their uniform buffers ([`uniform_layout`]).

/// What a pipeline's draws do with depth and colour.
#[derive(Debug, Clone, Copy)]
pub(super) struct Drawing {
    /// Alpha-blended (ghosts, the translucent mannequin).
    pub blend: bool,
    /// Writes depth.
    pub depth_write: bool,
    /// Drawn over everything (no depth test: the force arrows).
    pub on_top: bool,
}

/// What every body pipeline shares.
pub(super) struct PipelineParts<'a> {
    pub shader: &'a wgpu::ShaderModule,
    pub layout: &'a wgpu::PipelineLayout,
    pub color_format: wgpu::TextureFormat,
    pub depth_format: wgpu::TextureFormat,
}

/// A body pipeline of `entry` over `buffers` (vertex, instance), drawn as `d` says.
pub(super) fn body_pipeline(
    device: &wgpu::Device,
    parts: &PipelineParts<'_>,
    entry: &str,
    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
    d: Drawing,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(entry),
        layout: Some(parts.layout),
        vertex: wgpu::VertexState {
            module: parts.shader,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            buffers,
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: parts.depth_format,
            depth_write_enabled: Some(d.depth_write),
            depth_compare: Some(if d.on_top {
                wgpu::CompareFunction::Always
            } else {
                wgpu::CompareFunction::Less
            }),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: parts.shader,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: parts.color_format,
                blend: d.blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A bind group layout of one uniform buffer at binding 0, seen by `visibility`.
pub(super) fn uniform_layout(
    device: &wgpu::Device,
    label: &str,
    visibility: wgpu::ShaderStages,
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    })
}
