//! The window and its event loop: winit window, wgpu surface on an adapter the renderer's
//! `GpuContext` takes over, egui-winit input, egui-wgpu painting, and the viewport texture.
//! The loop waits for events (idle costs nothing) and renders the 3D view only when it changed
//! or its temporal effects are still converging ([`super::redraw`] decides). It never waits for
//! the GPU: the window paints before the viewport frame is submitted, and the loop polls until
//! submitted work finishes. On CPU adapters the window draws with a GPU device of its own, so
//! panels keep drawing while a slow viewport frame runs ([`super::viewport_mirror`]); where the
//! two share a device, paints are skipped while its work runs (input is still handled).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use renderer::{GpuContext, Renderer};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

use super::files::CloseState;
use super::redraw::{LoopState, SubmittedWork, ViewportNeeds, Wake, next_wake};
use super::viewport_mirror::{DeviceSharing, ViewportMirror};
use super::{GuiState, console};
use crate::core::{Editor, EditorCommand};

/// Opens the editor window on `project` (default: `projects/demo`), with WGSL from `shaders`
/// when given; returns when it closes.
pub fn run(project: Option<PathBuf>, shaders: Option<PathBuf>) -> Result<()> {
    console::install_logger();
    let project = project.unwrap_or_else(default_project);
    let event_loop = EventLoop::new().context("cannot open a window (is there a display?)")?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let proxy = event_loop.create_proxy();
    let mut app = App { project, shaders, proxy, shell: None, error: None };
    event_loop.run_app(&mut app)?;
    app.error.map_or(Ok(()), Err)
}

/// `projects/demo` under the current folder, else under the workspace the editor was built in.
fn default_project() -> PathBuf {
    let here = PathBuf::from("projects/demo");
    if here.exists() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("projects").join("demo")
}

struct App {
    project: PathBuf,
    shaders: Option<PathBuf>,
    /// Wakes the loop when reloaded shaders are ready (the loop otherwise sleeps).
    proxy: EventLoopProxy<()>,
    shell: Option<Shell>,
    error: Option<anyhow::Error>,
}

/// Everything that lives as long as the window.
struct Shell {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    /// The window's device and queue, egui paints with them: the renderer's own, or a second
    /// device on the same adapter (see `mirror`).
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The queue viewport frames run on (the renderer's).
    render_queue: wgpu::Queue,
    /// Set when the window has a device of its own: finished frames are copied across.
    mirror: Option<ViewportMirror>,
    uncaptured_errors: Arc<renderer::gpu_errors::UncapturedErrors>,
    editor: Editor,
    gui: GuiState,
    /// The renderer output registered with egui, and the texture it views.
    viewport_texture: Option<(egui::TextureId, wgpu::Texture)>,
    rendered_size: (u32, u32),
    next_repaint: Option<Instant>,
    title: String,
    render_errors: u32,
    /// Reloaded shaders arrived: render the viewport again.
    shaders_changed: bool,
    /// Viewport frames and window frames submitted, and how many have finished.
    viewport_work: SubmittedWork,
    window_work: SubmittedWork,
    /// Draw the window once the GPU is free: the viewport wants a frame, a finished frame is
    /// not shown yet, or a paint was skipped while the GPU was busy.
    draw_when_free: bool,
    /// When the last viewport frame was submitted (results stop being waited for after a while).
    last_submit: Instant,
    /// When the window last presented (a debug log line tells the interval; see BENCHMARKS.md).
    last_paint: Instant,
}

/// Results that have not come back this long after the last frame are given up on.
const RESULTS_GIVE_UP: Duration = Duration::from_secs(5);

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.shell.is_some() {
            return;
        }
        match Shell::new(event_loop, &self.project, self.shaders.as_deref(), &self.proxy) {
            Ok(shell) => self.shell = Some(shell),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(shell) = &mut self.shell else { return };
        let response = shell.egui_state.on_window_event(&shell.window, &event);
        let redraw_again = super::redraw::event_requests_redraw(&event, response.repaint);
        match event {
            WindowEvent::CloseRequested => {
                if shell.editor.dirty {
                    shell.gui.panels.files.close = CloseState::Asking;
                } else {
                    shell.gui.panels.files.close = CloseState::Quit;
                }
                shell.window.request_redraw();
            }
            WindowEvent::Resized(size) => {
                shell.resize(size.width, size.height);
                shell.window.request_redraw();
            }
            WindowEvent::RedrawRequested => shell.redraw(),
            _ => {}
        }
        if redraw_again {
            shell.window.request_redraw();
        }
        if shell.gui.panels.files.close == CloseState::Quit {
            super::save_layout(&shell.editor, &shell.gui);
            event_loop.exit();
        }
    }

    /// The shader worker finished a reload.
    fn user_event(&mut self, _event_loop: &ActiveEventLoop, (): ()) {
        if let Some(shell) = &self.shell {
            shell.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(shell) = &mut self.shell else { return };
        let waiting = shell.last_submit.elapsed() < RESULTS_GIVE_UP;
        let results_pending = waiting && shell.editor.renderer().is_some_and(Renderer::results_pending);
        let pending = shell.paint_waits() || shell.viewport_busy() || results_pending;
        if pending && shell.mirror.is_some() {
            // The window's own device: its paints' completions (the renderer's poll runs the rest).
            let _ = shell.device.poll(wgpu::PollType::Poll);
        }
        // A non-blocking poll: completion callbacks run, stats and GPU times come in.
        if pending && shell.editor.renderer_mut().is_some_and(Renderer::poll_results) {
            // The toolbar and the profiler show them.
            shell.next_repaint = Some(Instant::now());
        }
        let now = Instant::now();
        let state = LoopState {
            now,
            egui_repaint_at: shell.next_repaint,
            viewport_wants_frame: shell.draw_when_free,
            paint_waits: shell.paint_waits(),
            viewport_busy: shell.viewport_busy(),
            frame_ready: shell.mirror.as_ref().is_some_and(ViewportMirror::frame_ready),
            results_pending,
            autosave_at: shell
                .editor
                .dirty
                .then(|| shell.gui.panels.files.last_autosave + super::files::AUTOSAVE_EVERY),
        };
        match next_wake(&state) {
            Wake::RedrawAt(at) if at <= now => {
                log::debug!("redraw now: {state:?}");
                shell.next_repaint = None;
                shell.window.request_redraw();
                event_loop.set_control_flow(ControlFlow::Wait);
            }
            Wake::RedrawAt(at) | Wake::PollAt(at) => event_loop.set_control_flow(ControlFlow::WaitUntil(at)),
            Wake::Sleep => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}

impl Shell {
    fn new(
        event_loop: &ActiveEventLoop,
        project: &Path,
        shaders: Option<&Path>,
        proxy: &EventLoopProxy<()>,
    ) -> Result<Self> {
        let attributes = Window::default_attributes()
            .with_title("Scene Editor")
            .with_inner_size(winit::dpi::LogicalSize::new(1600.0, 900.0));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let display = Box::new(event_loop.owned_display_handle());
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(display));
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: Some(&surface),
            force_fallback_adapter: false,
            apply_limit_buckets: false,
        }))
        .map_err(|e| anyhow!("no GPU adapter can draw to this window: {e}"))?;
        let sharing = DeviceSharing::choose(&adapter.get_info(), std::env::var("EDITOR_UI_DEVICE").ok().as_deref());
        let window_gpu = match sharing {
            DeviceSharing::Shared => None,
            DeviceSharing::Separate => window_device(&instance, &surface),
        };
        let gpu = GpuContext::from_adapter(instance, adapter, false)?;
        log::info!("{}", gpu.describe());
        let (device, queue) = window_gpu.clone().unwrap_or_else(|| (gpu.device.clone(), gpu.queue.clone()));
        log::info!(
            "window: {}",
            if window_gpu.is_some() {
                "a GPU device of its own (viewport frames copied across)"
            } else {
                "the renderer's GPU device"
            }
        );
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .map_err(|e| anyhow!("the window surface offers no usable format: {e:?}"))?;
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&device, &config);
        let egui_renderer = egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        let max_side = device.limits().max_texture_dimension_2d as usize;
        let ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        let (render_queue, uncaptured_errors) = (gpu.queue.clone(), gpu.uncaptured_errors.clone());
        let mut editor = Editor::new(Renderer::new(gpu)?);
        start_shader_hot_reload(&mut editor, shaders, proxy.clone());
        let mut gui = GuiState::new(super::files::user_config_dir());
        gui.panels.files.native_dialogs = super::files::native_dialog_available();
        open_or_create(&mut editor, &mut gui, project);
        Ok(Self {
            window,
            surface,
            config,
            egui_state,
            egui_renderer,
            device,
            queue,
            render_queue,
            mirror: window_gpu.is_some().then(ViewportMirror::default),
            uncaptured_errors,
            editor,
            gui,
            viewport_texture: None,
            rendered_size: (0, 0),
            next_repaint: None,
            title: String::new(),
            render_errors: 0,
            shaders_changed: false,
            viewport_work: SubmittedWork::default(),
            window_work: SubmittedWork::default(),
            draw_when_free: false,
            last_submit: Instant::now(),
            last_paint: Instant::now(),
        })
    }

    /// Whether acquiring and presenting a window frame now would wait for the GPU: window work
    /// is running, or viewport work on the same queue.
    fn paint_waits(&self) -> bool {
        self.window_work.in_flight() > 0 || (self.mirror.is_none() && self.viewport_work.in_flight() > 0)
    }

    /// Whether the last viewport frame is still running, being copied to the window's device,
    /// or copied and not shown yet (no new frame starts before it is taken).
    fn viewport_busy(&self) -> bool {
        self.viewport_work.in_flight() > 0 || self.mirror.as_ref().is_some_and(|m| m.copying() || m.frame_ready())
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.device, &self.config);
    }

    /// Renders the 3D view when the camera, the size, the world or the hidden groups changed,
    /// while its temporal effects converge after that, and every frame while the profiler panel
    /// is live; never while the previous viewport frame is still running on the GPU.
    fn render_viewport(&mut self) {
        let live = self.gui.panels.profiler.wants_live_frames();
        let viewport_busy = self.viewport_busy();
        let vp = &mut self.gui.panels.viewport;
        if vp.rect.is_none() {
            return;
        }
        let size = vp.pixel_size;
        let reloaded = std::mem::take(&mut self.shaders_changed);
        let groups_pending = self.editor.group_visibility_pending();
        let settings_pending = self.editor.render_settings_pending();
        let (camera, journal_empty) = (self.editor.camera, self.editor.world.journal().is_empty());
        let Some(renderer) = self.editor.renderer() else {
            return;
        };
        let reasons = [
            ("shaders", reloaded),
            ("grid", renderer.settings.grid != vp.show_grid),
            ("camera", vp.rendered_camera != Some(camera)),
            ("size", size != self.rendered_size),
            ("journal", !journal_empty),
            ("groups", groups_pending),
            ("render settings", settings_pending),
        ];
        let changed = reasons.iter().any(|(_, r)| *r);
        let needs = ViewportNeeds {
            changed,
            pick_pending: renderer.pick_pending(),
            accumulating: renderer.needs_more_frames(),
            live_profiler: live,
            gpu_busy: viewport_busy,
        };
        self.draw_when_free |= needs.wants_frame();
        if !needs.render_now() {
            // The comparisons above still differ next time; a reload only flags once.
            self.shaders_changed |= reloaded;
            return;
        }
        if log::log_enabled!(log::Level::Debug) {
            let what: Vec<&str> = reasons.iter().filter(|(_, r)| *r).map(|(name, _)| *name).collect();
            log::debug!("viewport frame: changed {what:?}, {needs:?}");
        }
        if let Some(renderer) = self.editor.renderer_mut() {
            renderer.settings.grid = vp.show_grid;
        }
        vp.rendered_camera = Some(self.editor.camera);
        self.rendered_size = size;
        let started = Instant::now();
        let render_device = self.editor.renderer().map(|r| r.gpu.device.clone());
        let mirror = &mut self.mirror;
        let result = self.editor.frame_then(size, |encoder, output| {
            if let (Some(mirror), Some(device)) = (mirror.as_mut(), &render_device) {
                mirror.record_copy(device, encoder, output);
            }
        });
        if let Some(mirror) = &mut self.mirror {
            mirror.start_map();
        }
        log::debug!("viewport frame recorded and submitted in {:.1} ms", started.elapsed().as_secs_f64() * 1e3);
        self.viewport_work.submitted(&self.render_queue);
        self.last_submit = Instant::now();
        // The new frame shows once it has finished.
        self.draw_when_free = true;
        if let Err(e) = result {
            self.render_errors += 1;
            if self.render_errors <= 3 {
                console::report(log::Level::Error, &format!("viewport render failed: {e:#}"));
            }
            return;
        }
        if self.mirror.is_some() {
            return;
        }
        let Some(texture) = self.editor.renderer().and_then(Renderer::output_texture) else {
            return;
        };
        self.show_viewport_texture(texture.clone());
    }

    /// Hands `texture` (on the window's device) to egui as the viewport image, once per texture.
    fn show_viewport_texture(&mut self, texture: wgpu::Texture) {
        if self.viewport_texture.as_ref().is_some_and(|(_, t)| *t == texture) {
            return;
        }
        let device = &self.device;
        // The output is Rgba8UnormSrgb; egui-wgpu expects sRGB-encoded values, so view it as
        // plain Rgba8Unorm (the texture was created with that view format).
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("viewport for egui"),
            format: Some(wgpu::TextureFormat::Rgba8Unorm),
            ..Default::default()
        });
        let id = match &self.viewport_texture {
            Some((id, _)) => {
                self.egui_renderer.update_egui_texture_from_wgpu_texture(device, &view, wgpu::FilterMode::Linear, *id);
                *id
            }
            None => self.egui_renderer.register_native_texture(device, &view, wgpu::FilterMode::Linear),
        };
        self.viewport_texture = Some((id, texture));
        self.gui.panels.viewport.texture = Some(id);
    }

    fn redraw(&mut self) {
        // Take reloaded shaders in before the panels draw their states.
        self.shaders_changed |= self.editor.renderer_mut().is_some_and(|r| r.shaders_mut().poll());
        // Runs the completion callbacks of finished work; never blocks.
        let _ = self.device.poll(wgpu::PollType::Poll);
        if self.mirror.is_some()
            && let Some(renderer) = self.editor.renderer()
        {
            let _ = renderer.gpu.device.poll(wgpu::PollType::Poll);
        }
        let raw_input = self.egui_state.take_egui_input(&self.window);
        let ctx = self.egui_state.egui_ctx().clone();
        self.gui.panels.viewport.rect = None;
        self.gui.panels.profiler.shown = false;
        let (editor, gui) = (&mut self.editor, &mut self.gui);
        let full_output = ctx.run_ui(raw_input, |ui| super::shell_ui(ui, editor, gui));
        self.egui_state.handle_platform_output(&self.window, full_output.platform_output);

        let title = self.editor.title();
        if title != self.title {
            self.window.set_title(&title);
            self.title = title;
        }
        let delay = full_output.viewport_output.get(&egui::ViewportId::ROOT).map_or(Duration::MAX, |v| v.repaint_delay);
        if delay < Duration::from_secs(3600) {
            let at = Instant::now() + delay;
            self.next_repaint = Some(self.next_repaint.map_or(at, |n| n.min(at)));
        }

        // The last finished viewport frame, taken after the panels ran (they poll the renderer's
        // device too, for picks) and right before the paint that shows it.
        if let Some(texture) = self.mirror.as_mut().and_then(|m| m.take_frame(&self.device, &self.queue)).cloned() {
            self.show_viewport_texture(texture);
        }
        let (device, queue) = (&self.device, &self.queue);
        let mut textures_delta = full_output.textures_delta;
        for (id, deltas) in textures_delta.set.drain() {
            for delta in deltas {
                self.egui_renderer.update_texture(device, queue, id, &delta);
            }
        }
        // While submitted work runs, acquiring and presenting would wait for it: the input of
        // this frame is handled, its paint is skipped, and the loop draws again once it is done.
        // The window paints before the viewport frame is submitted, so it shows the last
        // finished viewport frame and never waits behind a new one.
        self.draw_when_free = self.paint_waits();
        if !self.draw_when_free {
            let jobs = ctx.tessellate(full_output.shapes, full_output.pixels_per_point);
            self.paint(&jobs, full_output.pixels_per_point);
        }
        for id in textures_delta.free.drain() {
            self.egui_renderer.free_texture(&id);
        }
        self.render_viewport();
        // A new uncaptured wgpu error of this frame reaches the console and a toast in the next.
        if self.uncaptured_errors.has_fresh() {
            self.next_repaint = Some(Instant::now());
        }
    }

    /// Draws egui's triangles into the window and presents them.
    fn paint(&mut self, jobs: &[egui::ClippedPrimitive], pixels_per_point: f32) {
        let paint_started = Instant::now();
        let (device, queue) = (&self.device, &self.queue);
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(device, &self.config);
                self.window.request_redraw();
                return;
            }
            _ => return,
        };
        let target = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let screen =
            egui_wgpu::ScreenDescriptor { size_in_pixels: [self.config.width, self.config.height], pixels_per_point };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("egui") });
        let mut commands = self.egui_renderer.update_buffers(device, queue, &mut encoder, jobs, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.1, g: 0.1, b: 0.1, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.egui_renderer.render(&mut pass.forget_lifetime(), jobs, &screen);
        }
        commands.push(encoder.finish());
        queue.submit(commands);
        self.window_work.submitted(queue);
        let now = Instant::now();
        log::debug!(
            "window paint: {:.1} ms since the last, {:.1} ms to paint, viewport busy: {}",
            (now - self.last_paint).as_secs_f64() * 1e3,
            (now - paint_started).as_secs_f64() * 1e3,
            self.viewport_busy()
        );
        self.last_paint = now;
        self.window.pre_present_notify();
        queue.present(frame);
    }
}

/// Loads WGSL from `shaders` when given and watches the shader folder (if there is one), waking
/// the event loop through `proxy` when a reload is ready.
fn start_shader_hot_reload(editor: &mut Editor, shaders: Option<&Path>, proxy: EventLoopProxy<()>) {
    if let Some(dir) = shaders
        && let Err(e) = editor.use_shader_folder(dir, false)
    {
        console::report(log::Level::Error, &format!("{e:#}; using the default shaders"));
    }
    if editor.renderer().is_none_or(|r| r.shaders().folder().is_none()) {
        log::info!("shaders: built-in copies (no shader folder to watch)");
        return;
    }
    let proxy = Mutex::new(proxy);
    let waker: renderer::shader_watch::Waker = Arc::new(move || {
        if let Ok(proxy) = proxy.lock() {
            let _ = proxy.send_event(());
        }
    });
    if let Some(Err(e)) = editor.renderer_mut().map(|r| r.shaders_mut().enable_hot_reload(Some(waker))) {
        console::report(log::Level::Warn, &e);
    }
}

/// Opens `project`; a missing or empty folder becomes a new project there.
fn open_or_create(editor: &mut Editor, gui: &mut GuiState, project: &Path) {
    let is_project = project.join(ecs_bridge::project::PROJECT_FILE).exists();
    let empty = std::fs::read_dir(project).map_or(true, |mut d| d.next().is_none());
    if !is_project && empty {
        match editor.execute(EditorCommand::NewStarterProject { path: project.to_path_buf(), overwrite: false }) {
            Ok(()) => super::after_open(editor, gui),
            Err(e) => console::report(log::Level::Error, &format!("{e:#}")),
        }
    } else {
        super::open_project(editor, gui, project);
    }
}

/// A second device for the window on an adapter like the renderer's (WebGPU asks for one
/// adapter per device); `None`, logged, when there is none (the window shares the renderer's).
fn window_device(instance: &wgpu::Instance, surface: &wgpu::Surface<'_>) -> Option<(wgpu::Device, wgpu::Queue)> {
    let made = pollster::block_on(async {
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                compatible_surface: Some(surface),
                force_fallback_adapter: false,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| e.to_string())?;
        // The adapter's own limits: the viewport texture is as large as the renderer's.
        let required_limits = adapter.limits();
        adapter
            .request_device(&wgpu::DeviceDescriptor { label: Some("window"), required_limits, ..Default::default() })
            .await
            .map_err(|e| e.to_string())
    });
    match made {
        Ok((device, queue)) => {
            device.on_uncaptured_error(Arc::new(|error: wgpu::Error| log::error!("window GPU device: {error}")));
            Some((device, queue))
        }
        Err(e) => {
            log::warn!("no second GPU device for the window ({e}); it shares the renderer's");
            None
        }
    }
}
