//! Offscreen rendering: views drawn side by side into a texture, read back, labelled and written
//! as PNG. Used by the viewer's screenshot button and by `physdiff screenshot` (no display needed:
//! wgpu picks Mesa's CPU Vulkan, lavapipe, when there is no GPU).

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use sim::Humanoid;

use super::{Camera, DEPTH_FORMAT, DrawList, Renderer};

/// Sides a screenshot may have (pixels): one limit for the viewer's button, its saved settings and
/// `physdiff screenshot --size`.
pub const SHOT_SIDE: std::ops::RangeInclusive<u32> = 64..=8192;

/// The texture format screenshots are rendered in.
pub const SHOT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// One view of a screenshot: camera, what to draw, its label.
#[derive(Debug, Clone)]
pub struct ShotView {
    /// The camera.
    pub camera: Camera,
    /// What to draw.
    pub list: DrawList,
    /// Written in its top-left corner.
    pub label: String,
}

/// A device of its own for headless rendering (no window).
pub fn headless_device() -> Result<(wgpu::Device, wgpu::Queue)> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::default(),
        force_fallback_adapter: false,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
    .map_err(|e| anyhow!("no graphics adapter (install mesa-vulkan-drivers for a CPU one): {e}"))?;
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
            .map_err(|e| anyhow!("graphics device: {e}"))?;
    Ok((device, queue))
}

/// Renders `views` side by side into a `width` x `height` RGBA image (8 bits, sRGB).
pub fn render_views(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    h: &Humanoid,
    views: &[ShotView],
    width: u32,
    height: u32,
) -> Result<Vec<u8>> {
    Offscreen::new(device, h, width, height).render(device, queue, views)
}

/// A renderer with its colour and depth targets and read-back buffer, for many frames of one
/// size (a video).
pub struct Offscreen {
    renderer: Renderer,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    row: u32,
}

impl std::fmt::Debug for Offscreen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Offscreen")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish()
    }
}

impl Offscreen {
    /// Targets of `width` x `height` and a renderer of `h`'s shapes.
    pub fn new(device: &wgpu::Device, h: &Humanoid, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let color = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("physdiff shot"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHOT_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let depth = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("physdiff shot depth"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let row = (width * 4).div_ceil(256) * 256;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("physdiff shot read-back"),
            size: u64::from(row * height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            renderer: Renderer::new(device, SHOT_FORMAT, h),
            color_view: color.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            buffer,
            width,
            height,
            row,
        }
    }

    /// Renders `views` side by side and reads the RGBA image back.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        views: &[ShotView],
    ) -> Result<Vec<u8>> {
        let (width, height, row) = (self.width, self.height, self.row);
        let n = views.len().max(1) as u32;
        let w = width / n;
        for (i, v) in views.iter().enumerate() {
            self.renderer.prepare(
                device,
                queue,
                i,
                &v.camera,
                w as f32 / height as f32,
                &v.list,
            );
        }
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("physdiff shot pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.93,
                            g: 0.94,
                            b: 0.96,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for i in 0..views.len() {
                pass.set_viewport(
                    (i as u32 * w) as f32,
                    0.0,
                    w as f32,
                    height as f32,
                    0.0,
                    1.0,
                );
                self.renderer.paint(&mut pass, i);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let slice = self.buffer.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| anyhow!("graphics device: {e}"))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| anyhow!("reading the image back: {e}"))?;
        let mut rgba = Vec::with_capacity((width * height * 4) as usize);
        for y in 0..height {
            let start = (y * row) as usize;
            rgba.extend_from_slice(&data[start..start + (width * 4) as usize]);
        }
        drop(data);
        self.buffer.unmap();
        Ok(rgba)
    }
}

/// Draws each view's label in its corner and the `lines` below them (top-left of the image) into
/// `rgba`, in place.
pub fn draw_labels(
    rgba: Vec<u8>,
    width: u32,
    height: u32,
    labels: &[String],
    lines: &[String],
    font: &[u8],
) -> Result<tiny_skia::Pixmap> {
    let size =
        tiny_skia::IntSize::from_wh(width, height).ok_or_else(|| anyhow!("bad image size"))?;
    let mut pixmap =
        tiny_skia::Pixmap::from_vec(rgba, size).ok_or_else(|| anyhow!("bad image buffer"))?;
    let n = labels.len().max(1) as u32;
    // Text scales with the image: 18 px at 640 px high, at least 11.
    let px = (height as f32 / 36.0).clamp(11.0, 24.0);
    for (i, l) in labels.iter().enumerate() {
        crate::plot::draw_text(
            &mut pixmap,
            font,
            l,
            (i as u32 * (width / n)) as f32 + px * 0.6,
            px * 1.45,
            px,
            [30, 30, 30],
        )?;
    }
    for (k, l) in lines.iter().enumerate() {
        crate::plot::draw_text(
            &mut pixmap,
            font,
            l,
            px * 0.6,
            height as f32 - px * 0.6 - (lines.len() - 1 - k) as f32 * px * 1.3,
            px,
            [30, 30, 30],
        )?;
    }
    Ok(pixmap)
}

/// Writes `rgba` as PNG with each view's label drawn in its corner, atomically.
pub fn save_png(
    rgba: Vec<u8>,
    (width, height): (u32, u32),
    labels: &[String],
    caption: &[String],
    font: &[u8],
    path: &Path,
) -> Result<()> {
    let pixmap = draw_labels(rgba, width, height, labels, caption, font)?;
    let bytes = pixmap
        .encode_png()
        .map_err(|e| anyhow!("PNG encoding: {e}"))?;
    sim::formats::write_atomic(path, &bytes).with_context(|| format!("{}", path.display()))?;
    Ok(())
}
