//! The 3D renderer: the humanoid's collision shapes (one mesh each, placed per frame by forward
//! kinematics) and its mannequin (skinned in the vertex shader, [`skinned`]) over a sky and a
//! ground plane with a grid, in wgpu. The same renderer draws into eframe's
//! render pass (a paint callback per view) and into an offscreen texture (headless screenshots).

mod camera;
pub mod film;
pub mod framing;
pub mod offscreen;
mod pipeline;
pub mod scene;
mod skinned;

pub use camera::Camera;
use pipeline::{Drawing, PipelineParts, body_pipeline, uniform_layout};
pub use skinned::SkinDraw;
use skinned::{SkinnedMesh, SkinnedView};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use sim::Humanoid;
use sim::fk::forward_kinematics;
use sim::mesh::TriMesh;
use sim::motion::Pose;
use wgpu::util::DeviceExt;

/// Segments around a drawn sphere or capsule, and rings from its equator to a pole: 12 and 4 draw
/// a capsule with 216 triangles (the asset's 20 and 8: 680). A CPU renderer pays per triangle, and
/// at the viewer's sizes the coarser outline is hard to tell apart.
const SEGMENTS: u32 = 12;
const RINGS: u32 = 4;

/// Depth format of every pipeline (eframe's `depth_buffer = 32`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Vertex {
    pos: [f32; 3],
    normal: [f32; 3],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    color: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    view_proj: [[f32; 4]; 4],
    world_from_clip: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
}

/// What to draw in one view: shape instances (mesh index, `world_from_shape`, colour), and
/// overlay instances drawn last over everything (the force arrows, which run through the body).
#[derive(Debug, Clone, Default)]
pub struct DrawList {
    items: Vec<(usize, Mat4, [f32; 4])>,
    overlay: Vec<(usize, Mat4, [f32; 4])>,
    skins: Vec<SkinDraw>,
}

/// The colour of a joint's shapes: left blue, right red, centre warm grey (as in the asset).
pub fn body_colour(name: &str) -> [f32; 3] {
    if name.starts_with("left_") {
        [0.30, 0.45, 0.80]
    } else if name.starts_with("right_") {
        [0.80, 0.35, 0.30]
    } else {
        [0.75, 0.72, 0.66]
    }
}

impl DrawList {
    /// Every shape of the humanoid in `pose`; `alpha` < 1 draws a ghost.
    pub fn character(&mut self, h: &Humanoid, pose: &Pose, alpha: f32, tint: Option<[f32; 3]>) {
        let world_from_body = forward_kinematics(h, pose);
        let mut mesh = 0;
        for (j, joint) in h.joints().iter().enumerate() {
            let c = tint.unwrap_or_else(|| body_colour(&joint.name));
            for s in &joint.body.shapes {
                let w = world_from_body[j] * s.body_from_shape;
                self.items.push((
                    mesh,
                    Mat4::from_rotation_translation(w.rotation, w.translation),
                    [c[0], c[1], c[2], alpha],
                ));
                mesh += 1;
            }
        }
    }

    /// The mannequin in `pose` (alpha < 1: translucent, drawn after the opaque shapes).
    pub fn mannequin(&mut self, h: &Humanoid, pose: &Pose, rgba: [f32; 4]) {
        let world_from_body = forward_kinematics(h, pose)
            .iter()
            .map(|w| Mat4::from_rotation_translation(w.rotation, w.translation))
            .collect();
        self.skins.push((world_from_body, rgba));
    }

    /// A thin vertical bar from `from` down to `to` (the gap under a floating body).
    pub fn bar(&mut self, mesh: usize, from: Vec3, to: Vec3, rgb: [f32; 3]) {
        let len = (from - to).length().max(1e-4);
        let mid = (from + to) / 2.0;
        self.items.push((
            mesh,
            Mat4::from_scale_rotation_translation(
                Vec3::new(0.012, len / 2.0, 0.012),
                glam::Quat::IDENTITY,
                mid,
            ),
            [rgb[0], rgb[1], rgb[2], 1.0],
        ));
    }

    /// An arrow from `from` along `vector` (its length in metres): a thin shaft and a thicker
    /// head over the last fifth (at most 6 cm), both boxes turned from +y onto the direction,
    /// drawn over the body (an overlay: a foot's force runs up through its leg). Nothing for a
    /// vector shorter than 1 mm.
    pub fn arrow(&mut self, mesh: usize, from: Vec3, vector: Vec3, rgb: [f32; 3]) {
        let len = vector.length();
        if !(len.is_finite() && len > 1e-3) {
            return;
        }
        let dir = vector / len;
        let rot = glam::Quat::from_rotation_arc(Vec3::Y, dir);
        let head = (len * 0.2).min(0.06);
        let shaft = len - head;
        let colour = [rgb[0], rgb[1], rgb[2], 1.0];
        self.overlay.push((
            mesh,
            Mat4::from_scale_rotation_translation(
                Vec3::new(0.008, shaft / 2.0, 0.008),
                rot,
                from + dir * (shaft / 2.0),
            ),
            colour,
        ));
        self.overlay.push((
            mesh,
            Mat4::from_scale_rotation_translation(
                Vec3::new(0.022, head / 2.0, 0.022),
                rot,
                from + dir * (shaft + head / 2.0),
            ),
            colour,
        ));
    }

    /// Shapes in the list (tests count what a scene drew).
    #[cfg(test)]
    pub fn shapes(&self) -> usize {
        self.items.len() + self.overlay.len()
    }

    /// Mannequins in the list (tests).
    #[cfg(test)]
    pub fn mannequins(&self) -> usize {
        self.skins.len()
    }

    /// A small flat marker on the ground at `at` (a contact or a sliding foot).
    pub fn marker(&mut self, mesh: usize, at: Vec3, size: f32, rgb: [f32; 3]) {
        self.items.push((
            mesh,
            Mat4::from_scale_rotation_translation(
                Vec3::new(size, 0.004, size),
                glam::Quat::IDENTITY,
                Vec3::new(at.x, 0.002, at.z),
            ),
            [rgb[0], rgb[1], rgb[2], 1.0],
        ));
    }
}

/// One view's GPU state.
struct ViewGpu {
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    instances: wgpu::Buffer,
    capacity: usize,
    /// (mesh, instance index) of what to draw: opaque shapes first, then ghosts.
    draws: Vec<(usize, u32)>,
    /// How many of `draws` are opaque (drawn without blending).
    opaque_draws: usize,
    /// Where the overlays start in `draws` (after the ghosts).
    overlay_draws: usize,
    /// The mannequins' matrices and instances (none without a mannequin).
    skin: Option<SkinnedView>,
}

/// Mesh indices the scene needs. The renderer uploads one mesh per shape of the humanoid, in
/// joint order, then the unit box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Meshes {
    /// The unit box.
    pub unit_box: usize,
}

impl Meshes {
    /// The layout for `h`'s shapes.
    pub fn of(h: &Humanoid) -> Self {
        let shapes: usize = h.joints().iter().map(|j| j.body.shapes.len()).sum();
        Self { unit_box: shapes }
    }
}

/// Mesh ranges in the shared vertex and index buffers.
#[derive(Debug, Clone, Copy)]
struct MeshRange {
    first_index: u32,
    count: u32,
    base_vertex: i32,
}

/// The renderer: pipeline, meshes, per-view buffers.
pub struct Renderer {
    /// Opaque shapes: depth written, no blending.
    pipeline: wgpu::RenderPipeline,
    /// Ghosts: alpha-blended.
    ghost_pipeline: wgpu::RenderPipeline,
    /// Overlays (force arrows): drawn last, over everything (no depth test).
    overlay_pipeline: wgpu::RenderPipeline,
    /// The sky and the ground: one full-viewport triangle, no depth test.
    sky_pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    meshes: Vec<MeshRange>,
    views: Vec<ViewGpu>,
    /// The mannequin, when the humanoid has one ([`sim::mannequin::Mannequin::build`]).
    skinned: Option<SkinnedMesh>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("meshes", &self.meshes.len())
            .field("views", &self.views.len())
            .finish()
    }
}

impl Renderer {
    /// Builds the pipelines for `color_format` (depth [`DEPTH_FORMAT`]) and uploads the meshes
    /// of every shape of `h`, then a unit box (the layout of [`Meshes::of`]), and `h`'s
    /// mannequin (built here on the coarser [`sim::mannequin::VIEW_CELL`] grid).
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat, h: &Humanoid) -> Self {
        let mut meshes = Vec::new();
        let mut verts: Vec<Vertex> = Vec::new();
        let mut idx: Vec<u32> = Vec::new();
        let mut add = |m: &TriMesh, meshes: &mut Vec<MeshRange>| {
            meshes.push(MeshRange {
                first_index: idx.len() as u32,
                count: m.indices.len() as u32,
                base_vertex: verts.len() as i32,
            });
            verts.extend(m.positions.iter().zip(&m.normals).map(|(p, n)| Vertex {
                pos: *p,
                normal: *n,
            }));
            idx.extend_from_slice(&m.indices);
        };
        for j in h.joints() {
            for s in &j.body.shapes {
                add(
                    &TriMesh::with_detail(&s.geometry, SEGMENTS, RINGS),
                    &mut meshes,
                );
            }
        }
        debug_assert_eq!(meshes.len(), Meshes::of(h).unit_box);
        add(
            &TriMesh::of(&sim::humanoid::Geometry::Cuboid {
                half_extents: Vec3::ONE,
            }),
            &mut meshes,
        );
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("physdiff vertices"),
            contents: bytemuck::cast_slice(&verts),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("physdiff indices"),
            contents: bytemuck::cast_slice(&idx),
            usage: wgpu::BufferUsages::INDEX,
        });
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("physdiff shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let layout = uniform_layout(
            device,
            "physdiff uniforms",
            wgpu::ShaderStages::VERTEX_FRAGMENT,
        );
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("physdiff pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let vertex_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attrs = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
        ];
        let parts = PipelineParts {
            shader: &shader,
            layout: &pipeline_layout,
            color_format,
            depth_format: DEPTH_FORMAT,
        };
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attrs,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attrs,
            }),
        ];
        let make = |blend: bool, overlay: bool| {
            let d = Drawing {
                blend,
                depth_write: !overlay,
                on_top: overlay,
            };
            body_pipeline(device, &parts, "vs_main", &buffers, d)
        };
        let pipeline = make(false, false);
        let ghost_pipeline = make(true, false);
        let overlay_pipeline = make(false, true);
        let sky_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("physdiff sky and ground"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_sky"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            // Drawn first and behind everything: parts of the body under the ground are drawn
            // over it (tinted red by the shader).
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_sky"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: color_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let skinned = sim::mannequin::Mannequin::build_with_cell(h, sim::mannequin::VIEW_CELL)
            .ok()
            .map(|m| SkinnedMesh::new(device, &m, &shader, &layout, &parts));
        Self {
            pipeline,
            ghost_pipeline,
            overlay_pipeline,
            sky_pipeline,
            layout,
            vertices,
            indices,
            meshes,
            views: Vec::new(),
            skinned,
        }
    }

    /// Uploads view `view`'s camera and draw list (`aspect` = width / height of its viewport).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: usize,
        camera: &Camera,
        aspect: f32,
        list: &DrawList,
    ) {
        while self.views.len() <= view {
            let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("physdiff view uniforms"),
                size: std::mem::size_of::<Uniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("physdiff view"),
                layout: &self.layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                }],
            });
            self.views.push(ViewGpu {
                uniforms,
                bind_group,
                instances: instance_buffer(device, 64),
                capacity: 64,
                draws: Vec::new(),
                opaque_draws: 0,
                overlay_draws: 0,
                skin: self.skinned.as_ref().map(|m| m.view(device)),
            });
        }
        let eye = camera.eye();
        let clip_from_world = camera.clip_from_world(aspect);
        let u = Uniforms {
            view_proj: clip_from_world.to_cols_array_2d(),
            world_from_clip: clip_from_world.inverse().to_cols_array_2d(),
            eye: [eye.x, eye.y, eye.z, 1.0],
            light: [0.4, 1.0, 0.6, 0.0],
        };
        let v = &mut self.views[view];
        queue.write_buffer(&v.uniforms, 0, bytemuck::bytes_of(&u));
        // The opaque shapes first, then ghosts (blended over them), then the overlays.
        let mut order: Vec<usize> = (0..list.items.len()).collect();
        order.sort_by_key(|&i| list.items[i].2[3] < 0.99);
        v.opaque_draws = order
            .iter()
            .filter(|&&i| list.items[i].2[3] >= 0.99)
            .count();
        v.overlay_draws = order.len();
        let all: Vec<&(usize, Mat4, [f32; 4])> = order
            .iter()
            .map(|&i| &list.items[i])
            .chain(&list.overlay)
            .collect();
        let instances: Vec<Instance> = all
            .iter()
            .map(|item| Instance {
                model: item.1.to_cols_array_2d(),
                color: item.2,
            })
            .collect();
        if instances.len() > v.capacity {
            v.capacity = instances.len().next_power_of_two();
            v.instances = instance_buffer(device, v.capacity);
        }
        queue.write_buffer(&v.instances, 0, bytemuck::cast_slice(&instances));
        // The draw index k of each instance decides its pipeline (paint); a mesh out of range is
        // skipped without shifting the others' pipelines.
        v.draws = all
            .iter()
            .enumerate()
            .map(|(k, item)| (item.0, k as u32))
            .collect();
        if let (Some(m), Some(sv)) = (&self.skinned, v.skin.as_mut()) {
            m.prepare(device, queue, sv, &list.skins);
        }
    }

    /// Draws view `view` into `pass` (its viewport already set): the sky and the ground over
    /// every pixel of the viewport, then the opaque shapes and mannequins, the translucent ones,
    /// and the overlays.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>, view: usize) {
        let Some(v) = self.views.get(view) else {
            return;
        };
        pass.set_bind_group(0, &v.bind_group, &[]);
        pass.set_pipeline(&self.sky_pipeline);
        pass.draw(0..3, 0..1);
        self.paint_shapes(pass, v, 0..v.opaque_draws, &self.pipeline);
        let skin = self.skinned.as_ref().zip(v.skin.as_ref());
        if let Some((m, sv)) = skin {
            m.paint(pass, sv, false);
        }
        self.paint_shapes(
            pass,
            v,
            v.opaque_draws..v.overlay_draws,
            &self.ghost_pipeline,
        );
        if let Some((m, sv)) = skin {
            m.paint(pass, sv, true);
        }
        self.paint_shapes(
            pass,
            v,
            v.overlay_draws..v.draws.len(),
            &self.overlay_pipeline,
        );
    }

    /// Draws `v.draws[range]` with `pipeline`; a mesh out of range is skipped.
    fn paint_shapes(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        v: &ViewGpu,
        range: std::ops::Range<usize>,
        pipeline: &wgpu::RenderPipeline,
    ) {
        let Some(draws) = v.draws.get(range).filter(|d| !d.is_empty()) else {
            return;
        };
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, v.instances.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for &(mesh, instance) in draws {
            let Some(&m) = self.meshes.get(mesh) else {
                continue;
            };
            pass.draw_indexed(
                m.first_index..m.first_index + m.count,
                m.base_vertex,
                instance..instance + 1,
            );
        }
    }
}

fn instance_buffer(device: &wgpu::Device, n: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("physdiff instances"),
        size: (n * std::mem::size_of::<Instance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
