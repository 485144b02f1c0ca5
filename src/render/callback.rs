//! The 3D views inside egui: a paint callback that renders through [`Renderer`] in
//! `prepare` and copies the result into egui's pass in `paint`.

use eframe::egui_wgpu::{self, CallbackTrait};

use super::gpu::{DrawList, FrameParams, LineVertex, Palette, PointVertex, Renderer, Versioned};

/// One 3D view's draw request for this frame. Cloning it clones `Arc`s only.
pub struct ViewCallback {
    /// Which offscreen target (one per panel).
    pub target_id: u64,
    /// The view's size in physical pixels.
    pub size_px: [u32; 2],
    /// Camera and style.
    pub frame: FrameParams,
    /// (layer key, points).
    pub points: Option<(u64, Versioned<Vec<PointVertex>>)>,
    /// (layer key, lines).
    pub lines: Vec<(u64, Versioned<Vec<LineVertex>>)>,
    /// The colour of every cluster and role, uploaded when its version changes.
    pub palette: Versioned<Palette>,
}

impl CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &egui_wgpu::ScreenDescriptor,
        egui_encoder: &mut wgpu::CommandEncoder,
        callback_resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = callback_resources.get_mut::<Renderer>() {
            let draw = DrawList {
                points: self.points.as_ref().map(|(k, p)| (*k, p)),
                lines: self.lines.iter().map(|(k, l)| (*k, l)).collect(),
                palette: &self.palette,
            };
            renderer.prepare(
                device,
                queue,
                egui_encoder,
                (self.target_id, self.size_px),
                &self.frame,
                &draw,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: eframe::egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        callback_resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = callback_resources.get::<Renderer>() {
            renderer.paint(self.target_id, render_pass);
        }
    }
}

/// Installs the renderer in egui-wgpu's callback resources (once, at start-up).
pub fn install(render_state: &egui_wgpu::RenderState) {
    let renderer = Renderer::new(&render_state.device, render_state.target_format);
    render_state
        .renderer
        .write()
        .callback_resources
        .insert(renderer);
}
