//! Offscreen rendering with no window: a wgpu device of its own (any adapter, software
//! ones included), the same [`Renderer`] as the app, and read-back into an RGBA image.

use std::sync::mpsc;
use std::time::Duration;

use image::RgbaImage;

use eframe::{egui, egui_wgpu};

use super::gpu::{DrawList, FrameParams, Renderer};
use crate::{Error, Result};

const TARGET: u64 = u64::MAX;
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// A device, its queue and a renderer, for pictures without a window.
pub struct Headless {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The renderer (public for benchmarks that time `prepare` alone).
    pub renderer: Renderer,
    ui_renderer: Option<egui_wgpu::Renderer>,
    adapter_name: String,
}

impl Headless {
    /// Opens the first adapter wgpu offers (`WGPU_BACKEND` and `WGPU_ADAPTER_NAME` are
    /// honoured), software ones included.
    pub fn new() -> Result<Self> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| {
            Error::Invalid(format!(
                "headless rendering: no GPU adapter ({e}); install a Vulkan driver (Debian: \
                 mesa-vulkan-drivers libvulkan1 for the software one) or set WGPU_BACKEND=gl"
            ))
        })?;
        let adapter_name = format!(
            "{} ({:?})",
            adapter.get_info().name,
            adapter.get_info().backend
        );
        let limits = wgpu::Limits {
            max_buffer_size: adapter.limits().max_buffer_size,
            ..wgpu::Limits::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("roomlayout headless"),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| Error::Invalid(format!("headless rendering: {adapter_name}: {e}")))?;
        let renderer = Renderer::new(&device, FORMAT);
        Ok(Headless {
            device,
            queue,
            renderer,
            ui_renderer: None,
            adapter_name,
        })
    }

    /// The adapter in use, for reports.
    pub fn adapter_name(&self) -> &str {
        &self.adapter_name
    }

    /// Records and submits one frame without waiting for it (CPU side of a frame).
    pub fn submit(&mut self, size_px: [u32; 2], frame: &FrameParams, draw: &DrawList) {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("roomlayout headless"),
            });
        self.renderer.prepare(
            &self.device,
            &self.queue,
            &mut encoder,
            (TARGET, size_px),
            frame,
            draw,
        );
        self.queue.submit([encoder.finish()]);
    }

    /// Waits until the GPU has finished all submitted work.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(Duration::from_secs(60)),
            })
            .map(|_| ())
            .map_err(|e| Error::Invalid(format!("headless rendering: waiting for the GPU: {e}")))
    }

    /// Renders one frame of `size_px` and reads it back.
    pub fn render(
        &mut self,
        size_px: [u32; 2],
        frame: &FrameParams,
        draw: &DrawList,
    ) -> Result<RgbaImage> {
        self.submit(size_px, frame, draw);
        let texture = self
            .renderer
            .target_texture(TARGET)
            .ok_or_else(|| Error::Invalid("headless rendering: no target".into()))?
            .clone();
        self.read_back(&texture)
    }

    /// Runs `build` as the whole UI of `ctx` on a screen of `size_pt` points at
    /// `pixels_per_point`, for `passes` frames (layout and plot bounds settle over the first
    /// ones), and paints the last frame offscreen with egui-wgpu, the app's 3D callbacks
    /// included. The same code that draws a panel in the window draws it here.
    pub fn render_ui(
        &mut self,
        ctx: &egui::Context,
        size_pt: [f32; 2],
        pixels_per_point: f32,
        passes: usize,
        mut build: impl FnMut(&mut egui::Ui),
    ) -> Result<RgbaImage> {
        let ui_renderer = self.ui_renderer.get_or_insert_with(|| {
            let mut r = egui_wgpu::Renderer::new(
                &self.device,
                FORMAT,
                egui_wgpu::RendererOptions::PREDICTABLE,
            );
            r.callback_resources
                .insert(Renderer::new(&self.device, FORMAT));
            r
        });
        let screen_rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::Vec2::from(size_pt));
        let mut output = None;
        for _ in 0..passes.max(1) {
            let mut input = egui::RawInput {
                screen_rect: Some(screen_rect),
                ..Default::default()
            };
            input
                .viewports
                .entry(egui::ViewportId::ROOT)
                .or_default()
                .native_pixels_per_point = Some(pixels_per_point);
            let mut full = ctx.run_ui(input, &mut build);
            for (id, deltas) in full.textures_delta.set.drain() {
                for delta in &deltas {
                    ui_renderer.update_texture(&self.device, &self.queue, id, delta);
                }
            }
            for id in full.textures_delta.free.drain() {
                ui_renderer.free_texture(&id);
            }
            output = Some(full);
        }
        let output = output.ok_or_else(|| Error::Invalid("headless rendering: no frame".into()))?;
        let ppp = ctx.pixels_per_point();
        let size_px = [
            (size_pt[0] * ppp).round() as u32,
            (size_pt[1] * ppp).round() as u32,
        ];
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size_px,
            pixels_per_point: ppp,
        };
        let primitives = ctx.tessellate(output.shapes, ppp);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("roomlayout headless ui"),
            });
        let callback_buffers = ui_renderer.update_buffers(
            &self.device,
            &self.queue,
            &mut encoder,
            &primitives,
            &screen,
        );
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("roomlayout headless ui"),
            size: wgpu::Extent3d {
                width: size_px[0].max(1),
                height: size_px[1].max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("roomlayout headless ui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                        depth_slice: None,
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            ui_renderer.render(&mut pass, &primitives, &screen);
        }
        self.queue
            .submit(callback_buffers.into_iter().chain([encoder.finish()]));
        self.read_back(&texture)
    }

    /// Copies `texture` (RGBA8) into an image, waiting for the GPU.
    fn read_back(&self, texture: &wgpu::Texture) -> Result<RgbaImage> {
        let (width, height) = (texture.width(), texture.height());
        let unpadded = width as usize * 4;
        let padded = unpadded.div_ceil(256) * 256;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("roomlayout read-back"),
            size: (padded * height as usize) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("roomlayout read-back"),
            });
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded as u32),
                    rows_per_image: None,
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        let (sender, receiver) = mpsc::channel();
        buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| drop(sender.send(r)));
        self.wait()?;
        receiver
            .recv()
            .map_err(|e| Error::Invalid(format!("headless rendering: read-back: {e}")))?
            .map_err(|e| Error::Invalid(format!("headless rendering: read-back: {e}")))?;
        let data = buffer
            .slice(..)
            .get_mapped_range()
            .map_err(|e| Error::Invalid(format!("headless rendering: read-back: {e}")))?;
        let pixels: Vec<u8> = data
            .chunks_exact(padded)
            .flat_map(|row| &row[..unpadded])
            .copied()
            .collect();
        RgbaImage::from_raw(width, height, pixels)
            .ok_or_else(|| Error::Invalid("headless rendering: read-back size mismatch".into()))
    }
}
