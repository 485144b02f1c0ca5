//! The wgpu point and line renderer shared by the app's 3D panels and headless output.
//!
//! Points are screen-space splats (an instanced quad per point, round, depth tested);
//! lines are 1-pixel line lists. Each view renders into its own offscreen colour and
//! depth target ([`Renderer::prepare`]), which the app then copies into egui's render
//! pass ([`Renderer::paint`]) and headless output reads back. Vertex data is uploaded
//! only when its [`Versioned::generation`] changes, never per frame; per frame only the
//! 96-byte camera block of the uniform buffer is written.

use std::collections::HashMap;
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::Mat4;
use wgpu::util::DeviceExt;

/// Colours of views available to the shader (more views repeat the last).
pub const VIEW_COLORS: usize = 32;
/// Colours of plane slots available to the shader (more slots repeat the last). With the
/// view colours and the camera block the uniform buffer stays within 16 KiB, the uniform
/// binding limit of downlevel adapters (1024 slots made 16 992 bytes and failed there).
pub const SLOT_COLORS: usize = 960;
/// The offscreen depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// One point: world position (scene units), photo colour (sRGB), view index and plane
/// slot (index into the palette's slot colours), and confidence (DUSt3R's 1 + exp).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct PointVertex {
    /// World position.
    pub position: [f32; 3],
    /// sRGB colour, alpha ignored.
    pub color: [u8; 4],
    /// View index and plane slot.
    pub view_slot: [u16; 2],
    /// The pointmap's confidence at the point (1 and above; DUSt3R's scale).
    pub confidence: f32,
}

/// One end of a line: world position and sRGB colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    /// World position.
    pub position: [f32; 3],
    /// sRGB colour, alpha ignored.
    pub color: [u8; 4],
}

/// How points are coloured.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
pub enum ColorMode {
    /// The photo's colour.
    #[default]
    Photo = 0,
    /// One colour per view.
    View = 1,
    /// The colour of the plane (wall cluster, floor, ceiling) the pixel belongs to.
    Plane = 2,
    /// A colour ramp over confidence.
    Confidence = 3,
}

/// Colours (linear 0..1 components of sRGB values) the shader looks up.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Palette {
    /// Per view.
    pub view_colors: Vec<[f32; 4]>,
    /// Per plane slot.
    pub slot_colors: Vec<[f32; 4]>,
}

/// Shared data with a generation number: a change of generation means "upload again".
#[derive(Clone, Debug)]
pub struct Versioned<T> {
    /// Bumped whenever `data` changes.
    pub generation: u64,
    /// The data.
    pub data: Arc<T>,
}

impl<T> Versioned<T> {
    /// Wraps `data` with `generation`.
    pub fn new(generation: u64, data: T) -> Self {
        Versioned {
            generation,
            data: Arc::new(data),
        }
    }
}

/// Per-frame settings of one view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameParams {
    /// Clip from world (wgpu depth 0..1).
    pub clip_from_world: Mat4,
    /// Splat diameter, physical pixels.
    pub point_size_px: f32,
    /// Points below this confidence are not drawn.
    pub min_confidence: f32,
    /// Top of the confidence colour ramp.
    pub max_confidence: f32,
    /// Point colouring.
    pub color_mode: ColorMode,
    /// Background (sRGB 0..1).
    pub background: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct CameraBlock {
    clip_from_world: [[f32; 4]; 4],
    viewport_px: [f32; 2],
    point_size_px: f32,
    min_confidence: f32,
    color_mode: u32,
    max_confidence: f32,
    pad: [u32; 2],
}

const CAMERA_BYTES: u64 = std::mem::size_of::<CameraBlock>() as u64;
const PALETTE_BYTES: u64 = ((VIEW_COLORS + SLOT_COLORS) * 16) as u64;

struct GpuBuffer {
    buffer: Option<wgpu::Buffer>,
    count: u32,
    generation: u64,
}

struct Target {
    size_px: [u32; 2],
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    uniforms: wgpu::Buffer,
    uniform_group: wgpu::BindGroup,
    blit_group: wgpu::BindGroup,
    palette_generation: Option<u64>,
}

/// GPU pipelines, uploaded buffers and the offscreen targets of each view.
pub struct Renderer {
    color_format: wgpu::TextureFormat,
    point_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    uniform_layout: wgpu::BindGroupLayout,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    buffers: HashMap<u64, GpuBuffer>,
    targets: HashMap<u64, Target>,
    uploads: u64,
}

/// What one view draws: an optional point layer and any number of line layers, each
/// identified by a layer key so its GPU buffer is kept between frames.
pub struct DrawList<'a> {
    /// (layer key, points).
    pub points: Option<(u64, &'a Versioned<Vec<PointVertex>>)>,
    /// (layer key, line vertices in pairs).
    pub lines: Vec<(u64, &'a Versioned<Vec<LineVertex>>)>,
    /// The palette.
    pub palette: &'a Versioned<Palette>,
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: (&str, &str),
    buffers: &[Option<wgpu::VertexBufferLayout>],
    topology: wgpu::PrimitiveTopology,
    (format, depth): (wgpu::TextureFormat, bool),
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(entry.0),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(entry.0),
            compilation_options: Default::default(),
            buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology,
            ..Default::default()
        },
        depth_stencil: depth.then_some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry.1),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

impl Renderer {
    /// Builds the pipelines for views shown on targets of `color_format` (egui's).
    pub fn new(device: &wgpu::Device, color_format: wgpu::TextureFormat) -> Self {
        let scene = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("roomlayout scene"),
            source: wgpu::ShaderSource::Wgsl(
                include_str!("../../assets/shaders/scene.wgsl").into(),
            ),
        });
        let blit = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("roomlayout blit"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../assets/shaders/blit.wgsl").into()),
        });
        let uniform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("roomlayout uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("roomlayout blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let scene_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("roomlayout scene"),
            bind_group_layouts: &[Some(&uniform_layout)],
            immediate_size: 0,
        });
        let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("roomlayout blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let point_attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Unorm8x4, 2 => Uint16x2, 3 => Float32
        ];
        let point_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<PointVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &point_attributes,
        })];
        let line_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Unorm8x4];
        let line_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &line_attributes,
        })];
        let offscreen = wgpu::TextureFormat::Rgba8Unorm;
        Renderer {
            color_format,
            point_pipeline: pipeline(
                device,
                &scene_layout,
                &scene,
                ("vs_point", "fs_point"),
                &point_buffers,
                wgpu::PrimitiveTopology::TriangleStrip,
                (offscreen, true),
            ),
            line_pipeline: pipeline(
                device,
                &scene_layout,
                &scene,
                ("vs_line", "fs_line"),
                &line_buffers,
                wgpu::PrimitiveTopology::LineList,
                (offscreen, true),
            ),
            blit_pipeline: pipeline(
                device,
                &blit_pipeline_layout,
                &blit,
                ("vs_blit", "fs_blit"),
                &[],
                wgpu::PrimitiveTopology::TriangleList,
                (color_format, false),
            ),
            uniform_layout,
            blit_layout,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("roomlayout blit"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }),
            buffers: HashMap::new(),
            targets: HashMap::new(),
            uploads: 0,
        }
    }

    /// The format of the targets [`paint`](Self::paint) draws into.
    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }

    /// How many vertex-buffer uploads have happened (for tests and benchmarks).
    pub fn upload_count(&self) -> u64 {
        self.uploads
    }

    fn upload<T: Pod>(&mut self, device: &wgpu::Device, key: u64, data: &Versioned<Vec<T>>) {
        if self
            .buffers
            .get(&key)
            .is_some_and(|b| b.generation == data.generation)
        {
            return;
        }
        let buffer = (!data.data.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("roomlayout vertices"),
                contents: bytemuck::cast_slice(data.data.as_slice()),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        self.uploads += 1;
        self.buffers.insert(
            key,
            GpuBuffer {
                buffer,
                count: data.data.len() as u32,
                generation: data.generation,
            },
        );
    }

    fn ensure_target(&mut self, device: &wgpu::Device, id: u64, size_px: [u32; 2]) {
        if self.targets.get(&id).is_some_and(|t| t.size_px == size_px) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size_px[0],
            height: size_px[1],
            depth_or_array_layers: 1,
        };
        let texture = |format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some("roomlayout view target"),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = texture(
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = texture(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let color_view = color.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());
        // Keep the uniform buffer (and its palette) when only the size changes.
        let (uniforms, uniform_group, palette_generation) = match self.targets.remove(&id) {
            Some(old) => (old.uniforms, old.uniform_group, old.palette_generation),
            None => {
                let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("roomlayout uniforms"),
                    size: CAMERA_BYTES + PALETTE_BYTES,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("roomlayout uniforms"),
                    layout: &self.uniform_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniforms.as_entire_binding(),
                    }],
                });
                (uniforms, group, None)
            }
        };
        let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("roomlayout blit"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&color_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        self.targets.insert(
            id,
            Target {
                size_px,
                color,
                color_view,
                depth_view,
                uniforms,
                uniform_group,
                blit_group,
                palette_generation,
            },
        );
    }

    /// Uploads what changed and renders view `target_id` (`size_px` physical pixels) into
    /// its offscreen target, recording into `encoder`.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        (target_id, size_px): (u64, [u32; 2]),
        frame: &FrameParams,
        draw: &DrawList,
    ) {
        let size_px = [size_px[0].max(1), size_px[1].max(1)];
        if let Some((key, points)) = draw.points {
            self.upload(device, key, points);
        }
        for (key, lines) in &draw.lines {
            self.upload(device, *key, lines);
        }
        self.ensure_target(device, target_id, size_px);
        let Some(target) = self.targets.get_mut(&target_id) else {
            return;
        };
        let camera = CameraBlock {
            clip_from_world: frame.clip_from_world.to_cols_array_2d(),
            viewport_px: [size_px[0] as f32, size_px[1] as f32],
            point_size_px: frame.point_size_px,
            min_confidence: frame.min_confidence,
            color_mode: frame.color_mode as u32,
            max_confidence: frame.max_confidence,
            pad: [0; 2],
        };
        queue.write_buffer(&target.uniforms, 0, bytemuck::bytes_of(&camera));
        if target.palette_generation != Some(draw.palette.generation) {
            let mut colors = vec![[0.5f32, 0.5, 0.5, 1.0]; VIEW_COLORS + SLOT_COLORS];
            for (slot, c) in draw
                .palette
                .data
                .view_colors
                .iter()
                .take(VIEW_COLORS)
                .enumerate()
            {
                colors[slot] = *c;
            }
            for (slot, c) in draw
                .palette
                .data
                .slot_colors
                .iter()
                .take(SLOT_COLORS)
                .enumerate()
            {
                colors[VIEW_COLORS + slot] = *c;
            }
            queue.write_buffer(
                &target.uniforms,
                CAMERA_BYTES,
                bytemuck::cast_slice(&colors),
            );
            target.palette_generation = Some(draw.palette.generation);
        }
        let [r, g, b, a] = frame.background.map(f64::from);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("roomlayout view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &target.uniform_group, &[]);
        if let Some((key, _)) = draw.points
            && let Some(GpuBuffer {
                buffer: Some(buffer),
                count,
                ..
            }) = self.buffers.get(&key)
        {
            pass.set_pipeline(&self.point_pipeline);
            pass.set_vertex_buffer(0, buffer.slice(..));
            pass.draw(0..4, 0..*count);
        }
        pass.set_pipeline(&self.line_pipeline);
        for (key, _) in &draw.lines {
            if let Some(GpuBuffer {
                buffer: Some(buffer),
                count,
                ..
            }) = self.buffers.get(key)
            {
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..*count, 0..1);
            }
        }
    }

    /// Copies view `target_id` into `pass` (whose viewport is the view's rectangle).
    pub fn paint(&self, target_id: u64, pass: &mut wgpu::RenderPass<'static>) {
        if let Some(target) = self.targets.get(&target_id) {
            pass.set_pipeline(&self.blit_pipeline);
            pass.set_bind_group(0, &target.blit_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// The offscreen colour texture (RGBA8) of view `target_id`, for read-back.
    pub fn target_texture(&self, target_id: u64) -> Option<&wgpu::Texture> {
        self.targets.get(&target_id).map(|t| &t.color)
    }
}
