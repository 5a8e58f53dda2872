//! The windowed demo's event loop (winit 0.30 `ApplicationHandler`): one window, one
//! Vulkan context with a swapchain, and the same `Renderer` that `voltex render` uses,
//! drawing into its offscreen target, which `Presenter` blits into the swapchain image.
//!
//! A frame, one in flight: wait for the previous blit (queued after the previous frame, so
//! that frame is finished too), collect the previous frame (its timestamp queries are read
//! now, one frame late, when the device is done with them: no stall on the query), submit
//! this frame without waiting (IOS and OOP; IOM renders synchronously), blit, present. The
//! CPU handles input and the title while the device renders. Camera and light changes
//! update uniforms only; anything else builds a new renderer (the old one stays until the
//! new one works). A scene with effects plays its time on the demo's clock (`clock.rs`,
//! thesis Sect. 4.4): each frame sets the scene time, which reaches the renderer as uniforms
//! only (the effects' keys interpolated at it), never as a rebuild.

use super::clock::Clock;
use super::controls::{self, Command, Outcome};
use super::stats::Rolling;
use crate::render::Renderer;
use crate::scene::{file, PrepareError, Prepared, Scene};
use crate::vk::context::MessageCounter;
use crate::vk::{
    Context, ContextOptions, DeviceChoice, Presented, Presenter, ShaderCompiler, Sources, Validation, VkError,
};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::Key;
use winit::window::{Window, WindowId};

/// What stops the demo. The window-system variants keep their cause as `source()`: print
/// the error with its chain of causes, as voltex-demo does ("creating the window: CAUSE");
/// the Vulkan and scene errors are their own messages.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error("no display to open a window on: set DISPLAY (an X server; Xvfb works: `Xvfb -displayfd 1 &`)")]
    NoDisplay(#[source] winit::error::EventLoopError),
    #[error("the window system's event loop failed")]
    EventLoop(#[source] winit::error::EventLoopError),
    #[error("creating the window")]
    Window(#[source] winit::error::OsError),
    #[error("display handle")]
    DisplayHandle(#[source] raw_window_handle::HandleError),
    #[error("window handle")]
    WindowHandle(#[source] raw_window_handle::HandleError),
    /// Vulkan set-up, memory, a shader that does not compile, a failed call.
    #[error(transparent)]
    Vk(#[from] VkError),
    /// The scene cannot be prepared (validation, loading, the memory budget, the TF).
    #[error(transparent)]
    Scene(#[from] PrepareError),
    #[error("writing the screenshot {}", path.display())]
    Screenshot {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    /// A frame or a rebuild before the window and the GPU exist (a bug: winit resumes first).
    #[error("no GPU yet")]
    NoGpu,
}

type Result<T, E = DemoError> = std::result::Result<T, E>;

pub struct Options {
    pub scene: Scene,
    pub validation: Validation,
    pub device: DeviceChoice,
    /// Present this many frames, then exit.
    pub frames: Option<u64>,
    /// Write the last presented frame here (read back from the swapchain image) at exit.
    pub screenshot: Option<PathBuf>,
    /// Keys to press at given frames (`--keys`), through the same handler as the keyboard.
    pub keys: Vec<(u64, String)>,
    /// How often to print the live numbers to the terminal.
    pub print_every: Duration,
}

/// What a run did, for the binary's exit status and the smoke test.
#[derive(Debug, Default)]
pub struct Report {
    pub frames: u64,
    pub rebuilds: u32,
    pub validation_errors: u32,
    pub validation_warnings: u32,
    /// Frames whose offscreen target held a NaN or an infinity.
    pub non_finite_frames: u64,
    pub screenshots: Vec<PathBuf>,
}

struct Gpu {
    ctx: Context,
    shaders: ShaderCompiler,
    prep: Prepared,
    renderer: Option<Renderer>,
    presenter: Option<Presenter>,
}

impl Gpu {
    fn shutdown(mut self) -> Arc<MessageCounter> {
        if let Some(r) = self.renderer.take() {
            r.destroy(&self.ctx);
        }
        if let Some(p) = self.presenter.take() {
            p.destroy(&self.ctx);
        }
        let counter = self.ctx.message_counter();
        drop(self.shaders);
        drop(self.ctx);
        counter
    }
}

struct App {
    opts: Options,
    scene: Scene,
    initial: Scene,
    window: Option<Window>,
    gpu: Option<Gpu>,
    stats: Rolling,
    report: Report,
    last_print: Instant,
    drag: Option<MouseButton>,
    cursor: PhysicalPosition<f64>,
    /// A screenshot asked for by a key, taken at the next presented frame.
    pending_shot: Option<PathBuf>,
    /// A submitted frame not yet collected.
    in_flight: bool,
    /// The scene time a scene with effects plays, and when the last frame began.
    clock: Clock,
    last_frame: Option<Instant>,
    error: Option<DemoError>,
    counter: Option<Arc<MessageCounter>>,
}

/// Run the demo until the window closes, `q`, or `--frames`.
pub fn run(opts: Options) -> Result<Report> {
    let event_loop = EventLoop::new().map_err(DemoError::NoDisplay)?;
    let scene = opts.scene.clone();
    let mut app = App {
        clock: Clock::new(scene.time),
        last_frame: None,
        initial: scene.clone(),
        scene,
        opts,
        window: None,
        gpu: None,
        stats: Rolling::new(30),
        report: Report::default(),
        last_print: Instant::now(),
        drag: None,
        cursor: PhysicalPosition::new(0.0, 0.0),
        pending_shot: None,
        in_flight: false,
        error: None,
        counter: None,
    };
    let result = event_loop.run_app(&mut app);
    // The swapchain and surface go before the window they belong to.
    if let Some(gpu) = app.gpu.take() {
        app.counter = Some(gpu.shutdown());
    }
    drop(app.window.take());
    result.map_err(DemoError::EventLoop)?;
    if let Some(c) = &app.counter {
        app.report.validation_errors = c.errors();
        app.report.validation_warnings = c.warnings();
    }
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.report),
    }
}

fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Character(c) => Some(c.to_string()),
        Key::Named(n) => Some(format!("{n:?}")),
        _ => None,
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: DemoError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = (self.scene.width(), self.scene.height());
        let attrs = Window::default_attributes()
            .with_title("voltex-demo")
            .with_inner_size(PhysicalSize::new(w, h))
            .with_min_inner_size(PhysicalSize::new(16, 16));
        let window = event_loop.create_window(attrs).map_err(DemoError::Window)?;
        let display = event_loop.display_handle().map_err(DemoError::DisplayHandle)?.as_raw();
        let ctx = Context::new(&ContextOptions {
            validation: self.opts.validation,
            device: self.opts.device.clone(),
            presentation: Some(display),
        })?;
        println!("device: {}", ctx.info);
        let shaders = crate::render::shader_compiler(Sources::from_env())?;
        let prep = Prepared::new(&self.scene)?;
        let mut gpu = Gpu { ctx, shaders, prep, renderer: None, presenter: None };
        gpu.renderer = Some(Renderer::new(&gpu.ctx, &gpu.shaders, &self.scene, &gpu.prep)?);
        let size = window.inner_size();
        let handle = window.window_handle().map_err(DemoError::WindowHandle)?.as_raw();
        gpu.presenter = Some(Presenter::new(&gpu.ctx, display, handle, [size.width, size.height])?);
        self.gpu = Some(gpu);
        window.request_redraw();
        self.window = Some(window);
        println!("{}", controls::CONTROLS);
        Ok(())
    }

    /// A new renderer for `scene`; the old one is kept when this fails.
    fn rebuild(&mut self, scene: &Scene) -> Result<()> {
        let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
        let prep = if scene.dataset == self.scene.dataset { gpu.prep.rederive(scene)? } else { Prepared::new(scene)? };
        let renderer = Renderer::new(&gpu.ctx, &gpu.shaders, scene, &prep)?;
        if let Some(old) = gpu.renderer.replace(renderer) {
            // Waits for its pending frame, whose numbers are dropped with the old settings.
            old.destroy(&gpu.ctx);
        }
        self.in_flight = false;
        gpu.prep = prep;
        self.report.rebuilds += 1;
        Ok(())
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, name: &str) {
        match controls::key(&self.scene, &self.initial, name) {
            Outcome::Ignored => {}
            Outcome::Refused(m) => println!("{m}"),
            Outcome::Scene(new, what) => {
                if controls::needs_rebuild(&self.scene, &new) {
                    match self.rebuild(&new) {
                        Ok(()) => {
                            self.scene = *new;
                            self.stats.clear();
                            println!("{what}");
                        }
                        // A rebuild fails with a scene or Vulkan error: its message is whole.
                        Err(e) => println!("{what}: failed, the previous settings stay: {e}"),
                    }
                } else {
                    self.scene = *new;
                    println!("{what}");
                }
            }
            Outcome::Command(c @ (Command::PlayPause | Command::Step)) => {
                let what = if c == Command::Step { self.clock.step() } else { self.clock.toggle() };
                self.scene.time = self.clock.time;
                let still = if crate::scene::effects::animated(&self.scene) { "" } else { " (no effect reads it)" };
                println!("{what}{still}");
            }
            Outcome::Command(Command::Screenshot) => {
                let n = self.report.screenshots.len() + usize::from(self.pending_shot.is_some());
                self.pending_shot = Some(PathBuf::from(format!("voltex-demo-{n}.png")));
            }
            Outcome::Command(Command::PrintScene) => {
                println!(
                    "# the current scene: save it and run `voltex render FILE`\n{}\n# end of scene",
                    file::to_toml(&self.scene)
                )
            }
            Outcome::Command(Command::Help) => println!("{}", controls::CONTROLS),
            Outcome::Command(Command::Quit) => event_loop.exit(),
        }
    }

    fn settings(&self) -> String {
        let s = &self.scene;
        let effects: Vec<&str> = s.effects.iter().map(|e| e.kind.as_str()).collect();
        let time = if crate::scene::effects::animated(s) {
            format!(", t {:.3} s{}", s.time, if self.clock.playing { "" } else { " (paused)" })
        } else {
            String::new()
        };
        format!(
            "{:?} {:?}, {} samples, TF {} x{}, iso {}, ERT {}, leaping {:?}{}{time}",
            s.technique,
            s.classification,
            s.samples,
            s.tf,
            s.tf_opacity,
            s.iso,
            if s.accel.ert < 1.0 { format!("{}", s.accel.ert) } else { "off".into() },
            s.accel.leaping,
            if effects.is_empty() { String::new() } else { format!(", effects {}", effects.join("+")) }
        )
    }

    fn draw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        // The clock first, then the keys of this frame: a scripted pause at frame n stops the
        // time that frame n renders.
        let now = Instant::now();
        let elapsed = self.last_frame.map(|l| (now - l).as_secs_f64()).unwrap_or(0.0);
        self.last_frame = Some(now);
        if crate::scene::effects::animated(&self.scene) {
            self.clock.advance(elapsed);
            self.scene.time = self.clock.time;
        }
        let due: Vec<String> =
            self.opts.keys.iter().filter(|(f, _)| *f == self.report.frames).map(|(_, k)| k.clone()).collect();
        for k in due {
            println!("[frame {}] key {k}", self.report.frames);
            self.key(event_loop, &k);
        }
        let last = self.opts.frames.is_some_and(|n| self.report.frames + 1 >= n);
        let shot = match (&self.pending_shot, last, &self.opts.screenshot) {
            (Some(p), _, _) => Some(p.clone()),
            (None, true, Some(p)) => Some(p.clone()),
            _ => None,
        };
        let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
        let (renderer, presenter) = match (gpu.renderer.as_mut(), gpu.presenter.as_mut()) {
            (Some(r), Some(p)) => (r, p),
            _ => return Ok(()),
        };
        presenter.wait(&gpu.ctx)?;
        if self.in_flight {
            let frame = renderer.collect(&gpu.ctx)?;
            self.in_flight = false;
            if frame.image.data.iter().flatten().any(|v| !v.is_finite()) {
                self.report.non_finite_frames += 1;
            }
            self.stats.push(&frame.passes);
        }
        renderer.submit(&gpu.ctx, &self.scene)?;
        self.in_flight = true;
        let (target, layout) = renderer.output();
        let bg = self.scene.background.map(|c| c as f32);
        match presenter.present(&gpu.ctx, target, layout, bg, shot.is_some(), None)? {
            Presented::Skipped => return Ok(()),
            Presented::Shown { capture } => {
                if let (Some(path), Some((w, h, rgba))) = (shot, capture) {
                    let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
                    if let Err(source) = image::save_buffer(&path, &rgb, w, h, image::ExtendedColorType::Rgb8) {
                        return Err(DemoError::Screenshot { path, source });
                    }
                    println!("screenshot: {} ({w}x{h}, read back from the swapchain image)", path.display());
                    self.report.screenshots.push(path);
                    self.pending_shot = None;
                }
            }
        }
        self.report.frames += 1;
        if let Some(w) = &self.window {
            w.set_title(&format!("voltex-demo | {} | {}", self.settings(), self.stats.summary()));
        }
        if self.last_print.elapsed() >= self.opts.print_every || last {
            self.last_print = Instant::now();
            println!("[frame {}] {} | {}", self.report.frames, self.settings(), self.stats.summary());
        }
        if last {
            event_loop.exit();
        }
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() && self.error.is_none() {
            if let Err(e) = self.start(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(p) = self.gpu.as_mut().and_then(|g| g.presenter.as_mut()) {
                    p.resize([size.width, size.height]);
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if let Some(name) = key_name(&event.logical_key) {
                    self.key(event_loop, &name);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some(button);
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (dx, dy) = (position.x - self.cursor.x, position.y - self.cursor.y);
                self.cursor = position;
                let height = self.window.as_ref().map(|w| w.inner_size().height).unwrap_or(1);
                match self.drag {
                    Some(MouseButton::Left) => controls::orbit(&mut self.scene, dx, dy),
                    Some(MouseButton::Right) => controls::pan(&mut self.scene, dx, dy, height),
                    _ => {}
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                controls::zoom(&mut self.scene, notches);
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.draw(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // Render continuously: the live numbers are a rolling median over frames.
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }
}
