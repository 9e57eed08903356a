//! wgpu pipelines that draw [`crate::scene::SceneData`]: lit triangles and lines, depth-tested,
//! multisampled where the adapter allows, into a viewport of the frame's render pass (the 3D
//! view). Knows nothing of the simulation or of egui.

use glam::{Mat4, Vec3};

use crate::scene::{SceneData, Vertex};

/// WGSL shared by both pipelines.
pub const COMMON_WGSL: &str = include_str!("../../shaders/common.wgsl");
/// The lit-triangle pipeline.
pub const MESH_WGSL: &str = include_str!("../../shaders/mesh.wgsl");
/// The line pipeline.
pub const LINE_WGSL: &str = include_str!("../../shaders/line.wgsl");

/// The full source of a pipeline's shader (common declarations first).
pub fn shader_source(pipeline: &str) -> String {
    format!("{COMMON_WGSL}\n{pipeline}")
}

/// Colour format of the 3D view and of screenshots (egui-wgpu prefers a non-sRGB target).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format of the frame pass (the panels' pipeline is built for it too).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Uniforms of both pipelines. Mirrors `Uniforms` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Uniforms {
    /// Projection × view.
    pub view_proj: [[f32; 4]; 4],
    /// Direction towards the light (w unused).
    pub light_dir: [f32; 4],
    /// Camera position (w unused).
    pub eye: [f32; 4],
}

/// Why no GPU device could be had.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter at all.
    #[error(
        "no graphics adapter found ({0}). A software adapter works: on Debian, \
         `sudo apt-get install mesa-vulkan-drivers libvulkan1` (Vulkan lavapipe), or \
         `libegl1 libegl-mesa0 libgl1-mesa-dri` (GL llvmpipe)"
    )]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the graphics adapter refused a device: {0}")]
    Device(String),
    /// Reading pixels back failed.
    #[error("reading the image back from the GPU failed: {0}")]
    Readback(String),
}

/// Instance, adapter, device and queue.
#[derive(Debug)]
pub struct Gpu {
    /// Instance.
    pub instance: wgpu::Instance,
    /// Adapter.
    pub adapter: wgpu::Adapter,
    /// Device.
    pub device: wgpu::Device,
    /// Queue.
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A device without a window (offscreen rendering, tests, screenshots).
    pub fn headless() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        Self::with_instance(instance, None)
    }

    /// A device for `instance`, compatible with `surface` when given.
    pub fn with_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, RenderError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hcr-explorer"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// True for a software rasteriser (lavapipe, llvmpipe): every pixel costs CPU time.
    pub fn is_software(&self) -> bool {
        self.adapter.get_info().device_type == wgpu::DeviceType::Cpu
    }

    /// The adapter's name and type, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Cpu)".
    pub fn adapter_name(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
    }
}

/// The cameras' vertical field of view, rad.
pub const FOV_Y: f32 = 0.75;

/// An orbit camera around a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Point looked at, m.
    pub target: Vec3,
    /// Azimuth about +y, rad.
    pub yaw: f32,
    /// Elevation, rad.
    pub pitch: f32,
    /// Distance to the target, m.
    pub distance: f32,
}

impl OrbitCamera {
    /// The mesh view: looking at `target` from `distance`, a little from the right and above.
    pub fn mesh(target: Vec3, distance: f32) -> Self {
        Self {
            target,
            yaw: crate::scene::MESH_YAW,
            pitch: crate::scene::MESH_PITCH,
            distance,
        }
    }

    /// Camera position, m.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(sy * cp, sp, cy * cp)
    }

    /// Projection × view for an aspect ratio.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y);
        let proj = glam::camera::rh::proj::directx::perspective(
            FOV_Y,
            aspect.max(0.01),
            self.distance * 0.02,
            self.distance * 10.0,
        );
        proj * view
    }

    /// Turns the camera by a drag of (dx, dy) pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-1.5, 1.5);
    }

    /// Zooms by a scroll of `delta` (positive: closer).
    pub fn zoom(&mut self, delta: f32) {
        self.distance = (self.distance * (-delta * 0.002).exp()).clamp(0.005, 10.0);
    }
}

/// The frame pass's own attachments: the depth buffer, and the multisampled colour buffer
/// that resolves into the target when MSAA is on.
struct Attachments {
    size: [u32; 2],
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
}

/// A vertex buffer that grows as needed and is rewritten every frame.
#[derive(Default)]
struct VertexBuffer {
    buffer: Option<wgpu::Buffer>,
    len: u32,
}

impl VertexBuffer {
    fn upload(&mut self, gpu: &Gpu, label: &str, vertices: &[Vertex]) {
        let bytes: &[u8] = bytemuck::cast_slice(vertices);
        let fits = self
            .buffer
            .as_ref()
            .is_some_and(|b| b.size() >= bytes.len() as u64);
        if !fits && !bytes.is_empty() {
            // Room for growth, so that a scene a little larger next frame reuses it.
            self.buffer = Some(gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (bytes.len() as u64 * 5 / 4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let (Some(b), false) = (&self.buffer, bytes.is_empty()) {
            gpu.queue.write_buffer(b, 0, bytes);
        }
        self.len = vertices.len() as u32;
    }
}

/// The 3D view's pipelines. The view is drawn straight into the frame's render pass, inside a
/// viewport, before the panels: no intermediate texture, so no full-view copy to pay for on a
/// software rasteriser.
pub struct SceneRenderer {
    mesh: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    samples: u32,
    attachments: Option<Attachments>,
    triangles: VertexBuffer,
    line_list: VertexBuffer,
}

impl std::fmt::Debug for SceneRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneRenderer")
            .field("samples", &self.samples)
            .finish_non_exhaustive()
    }
}

/// Which faces the triangle pipeline draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Faces {
    /// Only faces wound counter-clockwise towards the camera (the solids' outsides): half the
    /// pixels to shade. The default.
    Front,
    /// Both sides (to check that culling hides nothing that should be seen).
    Both,
}

impl SceneRenderer {
    /// Builds the pipelines for targets of `color_format`; 4× MSAA on hardware adapters that
    /// support it, front faces only.
    pub fn new(gpu: &Gpu, color_format: wgpu::TextureFormat) -> Self {
        Self::with_faces(gpu, color_format, Faces::Front)
    }

    /// As [`Self::new`], drawing `faces`.
    pub fn with_faces(gpu: &Gpu, color_format: wgpu::TextureFormat, faces: Faces) -> Self {
        // 4× MSAA on a real GPU; a software rasteriser (lavapipe, llvmpipe) pays for every sample
        // on the CPU, so it draws without (HCR_MSAA=4 forces it).
        let forced = std::env::var("HCR_MSAA")
            .ok()
            .and_then(|v| v.parse::<u32>().ok());
        let want = forced.unwrap_or(if gpu.is_software() { 1 } else { 4 });
        Self::with_options(gpu, color_format, faces, want)
    }

    /// As [`Self::new`], drawing `faces` with `samples` MSAA samples per pixel where the adapter
    /// supports that count for `color_format` (else 1). The panels share the pass, so the whole
    /// frame is multisampled and resolved into the target.
    pub fn with_options(
        gpu: &Gpu,
        color_format: wgpu::TextureFormat,
        faces: Faces,
        samples: u32,
    ) -> Self {
        let device = &gpu.device;
        let flags = gpu.adapter.get_texture_format_features(color_format).flags;
        let samples = if samples > 1 && flags.sample_count_supported(samples) {
            samples
        } else {
            1
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene uniforms"),
            size: std::mem::size_of::<Uniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene uniforms"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let make = |name: &str, src: &str, topology: wgpu::PrimitiveTopology, cull| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(shader_source(src).into()),
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(name),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: cull,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        // The solids are opaque: no blending, one write per pixel.
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let cull = match faces {
            Faces::Front => Some(wgpu::Face::Back),
            Faces::Both => None,
        };
        Self {
            mesh: make(
                "mesh",
                MESH_WGSL,
                wgpu::PrimitiveTopology::TriangleList,
                cull,
            ),
            lines: make("lines", LINE_WGSL, wgpu::PrimitiveTopology::LineList, None),
            uniforms,
            bind_group,
            samples,
            attachments: None,
            triangles: VertexBuffer::default(),
            line_list: VertexBuffer::default(),
        }
    }

    /// MSAA sample count in use (of the whole frame pass: the panels are drawn with it too).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    fn ensure_attachments(
        &mut self,
        device: &wgpu::Device,
        size: [u32; 2],
        format: wgpu::TextureFormat,
    ) {
        if self.attachments.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size[0].max(1),
            height: size[1].max(1),
            depth_or_array_layers: 1,
        };
        let tex = |label: &str, format| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: self.samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        self.attachments = Some(Attachments {
            size,
            msaa_view: (self.samples > 1).then(|| tex("frame msaa", format)),
            depth_view: tex("frame depth", DEPTH_FORMAT),
        });
    }

    /// Starts the frame's one render pass on `target` (`size` pixels, `format`), cleared to
    /// `clear` (the panels' colour, which is also the 3D view's background), with a depth
    /// buffer for the 3D view. Everything of the frame is drawn into it: [`Self::draw`], then
    /// the panels.
    pub fn begin_frame_pass(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        size: [u32; 2],
        clear: wgpu::Color,
    ) -> wgpu::RenderPass<'static> {
        self.ensure_attachments(device, size, format);
        let a = self.attachments.as_ref();
        let (view, resolve) = match a.and_then(|a| a.msaa_view.as_ref()) {
            Some(m) => (m, Some(target)),
            None => (target, None),
        };
        let depth = a.map(|a| wgpu::RenderPassDepthStencilAttachment {
            view: &a.depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        });
        encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: depth,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime()
    }

    /// Uploads `scene` seen by `camera` in a view of `size` pixels (before the pass).
    pub fn prepare(&mut self, gpu: &Gpu, size: [u32; 2], scene: &SceneData, camera: &OrbitCamera) {
        let eye = camera.eye();
        let u = Uniforms {
            view_proj: camera
                .view_proj(size[0] as f32 / size[1].max(1) as f32)
                .to_cols_array_2d(),
            light_dir: [0.3, 0.5, 0.8, 0.0],
            eye: [eye.x, eye.y, eye.z, 1.0],
        };
        gpu.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
        self.triangles.upload(gpu, "triangles", &scene.triangles);
        self.line_list.upload(gpu, "lines", &scene.lines);
    }

    /// Draws the prepared scene into `pass` inside the viewport `[x, y, w, h]` (pixels).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, viewport: [u32; 4]) {
        let [x, y, w, h] = viewport;
        if w == 0 || h == 0 {
            return;
        }
        pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        pass.set_scissor_rect(x, y, w, h);
        pass.set_bind_group(0, &self.bind_group, &[]);
        for (pipeline, vb) in [
            (&self.mesh, &self.triangles),
            (&self.lines, &self.line_list),
        ] {
            if let (Some(b), true) = (&vb.buffer, vb.len > 0) {
                pass.set_pipeline(pipeline);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..vb.len, 0..1);
            }
        }
    }
}

/// A texture of `format` to render a whole frame into and read back (screenshots, exports).
pub fn offscreen_target(gpu: &Gpu, size: [u32; 2], format: wgpu::TextureFormat) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("offscreen frame"),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Copies an RGBA8 or BGRA8 texture of `size` to memory as RGBA8: tightly packed rows, top row
/// first.
pub fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    size: [u32; 2],
) -> Result<Vec<u8>, RenderError> {
    let [w, h] = size;
    let unpadded = 4 * w;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([enc.finish()]);
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(format!("{e:?}")))?;
    let mut out = Vec::with_capacity((unpadded * h) as usize);
    for row in 0..h as usize {
        let start = row * padded as usize;
        out.extend_from_slice(&data[start..start + unpadded as usize]);
    }
    if matches!(
        texture.format(),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for px in out.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    drop(data);
    buffer.unmap();
    Ok(out)
}
