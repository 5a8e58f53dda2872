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
//!
//! The panel (`g`): egui laid out by `panel.rs` over the demo's state, drawn by `overlay.rs`
//! into the swapchain image after the blit; hidden, nothing of it is recorded and the
//! presented image is the blit alone, as `voltex render` writes it. What the panel asks for
//! goes through the same path as the keys. A TF edit rebuilds the TF's tables in the
//! renderer (`Renderer::update_tf`), never its pipelines.
//!
//! While the view is dragged (or a TF point held), frames render at a cheaper level chosen by
//! `budget.rs` to fit `--interactive-ms`, with a second renderer built for that level and
//! blitted scaled; when the input stops, the full-quality renderer presents again.

mod frame;
mod save;
mod script;

use super::budget::{self, Budget, LEVELS};
use super::clock::Clock;
use super::controls::{self, Command, Outcome};
use super::cost::{Counts, History, Sample};
use super::overlay::{Overlay, OverlayError};
use super::panel::{Action, Panel, View};
use super::stats::Rolling;
use super::tf_edit::{self, TfPoints};
use crate::render::Renderer;
use crate::scene::{file, PrepareError, Prepared, Scene};
use crate::vk::context::MessageCounter;
use crate::vk::{Context, ContextOptions, DeviceChoice, Presenter, ShaderCompiler, Sources, Validation, VkError};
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
    /// The panel's Vulkan side.
    #[error(transparent)]
    Overlay(#[from] OverlayError),
    #[error("writing {}", path.display())]
    Save {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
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
    /// The frame-time budget while the view is dragged, ms (`--interactive-ms`).
    pub interactive_ms: f64,
    /// Where `save scene` (and `p`) write the scene; its TF goes beside it as `.tf`.
    pub save_scene: Option<PathBuf>,
    /// Open with the panel shown.
    pub panel: bool,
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
    /// TF changes applied to the renderer's tables in place (no new renderer).
    pub tf_updates: u32,
    /// Frames presented at a reduced (interactive) level.
    pub interactive_frames: u64,
    /// Wall time between interactive frames, ms (the rate while dragging).
    pub interactive_intervals: Vec<f64>,
    /// Where `save scene` wrote the scene.
    pub saved_scenes: Vec<PathBuf>,
}

struct Gpu {
    ctx: Context,
    shaders: ShaderCompiler,
    prep: Prepared,
    renderer: Option<Renderer>,
    /// The renderers of the interactive levels used so far, each built when first needed and
    /// kept (a switch between two levels must not rebuild), dropped when the scene changes.
    reduced: Vec<Reduced>,
    presenter: Option<Presenter>,
    overlay: Option<Overlay>,
}

/// An interactive level's renderer. Its first frame pays lavapipe's pipeline compilation and
/// is not a measure of the level's cost: `warm` once that frame has been collected.
struct Reduced {
    level: usize,
    renderer: Renderer,
    warm: bool,
}

impl Gpu {
    /// Destroy the interactive levels' renderers (the scene changed).
    fn drop_reduced(&mut self) {
        for r in self.reduced.drain(..) {
            r.renderer.destroy(&self.ctx);
        }
    }

    fn shutdown(mut self) -> Arc<MessageCounter> {
        if let Some(r) = self.renderer.take() {
            r.destroy(&self.ctx);
        }
        self.drop_reduced();
        // The presenter waits for the device; the panel's buffers go after it.
        if let Some(p) = self.presenter.take() {
            p.destroy(&self.ctx);
        }
        if let Some(o) = self.overlay.take() {
            o.destroy();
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
    ui: Ui,
    /// The TF editor's points, and whether they differ from the scene's `tf` file.
    tf: TfPoints,
    tf_edited: bool,
    history: History,
    status: String,
    budget: Budget,
    /// When the view was last dragged (a move with a button held, or a scripted drag).
    last_input: Option<Instant>,
    /// A TF point held in the panel: interactive quality as for a drag.
    tf_held: bool,
    /// A scripted drag (`--keys` drag=...) holds until a scripted `release`, whatever the
    /// frames take, so a script's switch down and back does not depend on the wall clock.
    scripted_hold: bool,
    /// When the input last stopped (a button released), for the time to full quality.
    released: Option<Instant>,
    /// The level the frame in flight was rendered at (0: full quality), if one is in flight.
    flight_level: usize,
    /// The level the last presented frame had, and when the previous interactive frame was.
    presented_level: usize,
    last_interactive: Option<Instant>,
}

/// The panel's egui side: its context, its winit input state (made with the window), the
/// layout's own state, and whether it is shown.
struct Ui {
    egui: egui::Context,
    input: Option<egui_winit::State>,
    panel: Panel,
    open: bool,
    /// The volume's log histogram, under the TF curve.
    histogram: Vec<f32>,
}

/// Input counts as stopped this long after the last drag event (then full quality).
const IDLE_MS: f64 = 250.0;

/// Run the demo until the window closes, `q`, or `--frames`.
pub fn run(opts: Options) -> Result<Report> {
    let event_loop = EventLoop::new().map_err(DemoError::NoDisplay)?;
    let scene = opts.scene.clone();
    let tf = TfPoints::load(&scene.tf).map_err(|e| DemoError::Scene(PrepareError::from(e)))?;
    let mut app = App {
        ui: Ui {
            egui: egui::Context::default(),
            input: None,
            panel: Panel::default(),
            open: opts.panel,
            histogram: Vec::new(),
        },
        tf,
        tf_edited: false,
        history: History::new(120),
        status: String::new(),
        budget: Budget::new(opts.interactive_ms),
        last_input: None,
        tf_held: false,
        scripted_hold: false,
        released: None,
        flight_level: 0,
        presented_level: 0,
        last_interactive: None,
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
        self.ui.histogram = tf_edit::log_histogram(&prep.field.values, 128);
        let mut gpu = Gpu { ctx, shaders, prep, renderer: None, reduced: Vec::new(), presenter: None, overlay: None };
        gpu.renderer = Some(Renderer::new(&gpu.ctx, &gpu.shaders, &self.scene, &gpu.prep)?);
        let size = window.inner_size();
        let handle = window.window_handle().map_err(DemoError::WindowHandle)?.as_raw();
        let presenter = Presenter::new(&gpu.ctx, display, handle, [size.width, size.height])?;
        if presenter.can_overlay() {
            gpu.overlay = Some(Overlay::new(&gpu.ctx, presenter.format)?);
        } else if self.ui.open {
            self.ui.open = false;
            println!("{}", OverlayError::NotDrawable);
        }
        gpu.presenter = Some(presenter);
        self.gpu = Some(gpu);
        self.ui.input = Some(egui_winit::State::new(
            self.ui.egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            None,
        ));
        window.request_redraw();
        self.window = Some(window);
        println!("{}", controls::CONTROLS);
        Ok(())
    }

    /// Collect the frame in flight (its numbers into the statistics), if any.
    fn settle(&mut self) -> Result<()> {
        if !self.in_flight {
            return Ok(());
        }
        let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
        let level = self.flight_level;
        let mut warmed = true;
        let renderer = match level {
            0 => gpu.renderer.as_mut(),
            l => gpu.reduced.iter_mut().find(|r| r.level == l).map(|r| {
                warmed = std::mem::replace(&mut r.warm, true);
                &mut r.renderer
            }),
        };
        self.in_flight = false;
        let Some(renderer) = renderer else { return Ok(()) };
        let frame = renderer.collect(&gpu.ctx)?;
        if frame.image.data.iter().flatten().any(|v| !v.is_finite()) {
            self.report.non_finite_frames += 1;
        }
        let ms: f64 = frame.passes.iter().map(|p| p.gpu_ms).sum();
        if level == 0 {
            self.stats.push(&frame.passes);
            self.history.push(Sample::new(&frame.passes, Counts::of(&frame)));
        } else if warmed && level == self.budget.level().max(1) {
            // An interactive frame at the level in use (not one left in flight from before a
            // switch, which would pull the level back): its time picks the next level.
            let next = self.budget.measured(level, ms);
            if next != level {
                println!("[frame {}] interactive level {level} took {ms:.1} ms: level {next} next", self.report.frames);
            }
        }
        Ok(())
    }

    /// A new renderer for `scene`; the old one is kept when this fails. Where only the light
    /// changed (a whole specular exponent is compiled into the pipelines), the prepared
    /// volume and tables are kept: nothing on the CPU depends on the light.
    fn rebuild(&mut self, scene: &Scene) -> Result<()> {
        self.settle()?;
        let light_only = Scene { light: scene.light.clone(), ..self.scene.clone() } == *scene;
        let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
        let prep = if light_only {
            None
        } else {
            let mut prep =
                if scene.dataset == self.scene.dataset { gpu.prep.rederive(scene)? } else { Prepared::new(scene)? };
            if self.tf_edited {
                prep.with_tf(scene, self.tf.to_tf())?;
            }
            Some(prep)
        };
        let renderer = Renderer::new(&gpu.ctx, &gpu.shaders, scene, prep.as_ref().unwrap_or(&gpu.prep))?;
        if let Some(old) = gpu.renderer.replace(renderer) {
            // Waits for its pending frame, whose numbers are dropped with the old settings.
            old.destroy(&gpu.ctx);
        }
        gpu.drop_reduced();
        self.budget.forget();
        if let Some(prep) = prep {
            if scene.dataset != self.scene.dataset {
                self.ui.histogram = tf_edit::log_histogram(&prep.field.values, 128);
            }
            gpu.prep = prep;
        }
        self.report.rebuilds += 1;
        Ok(())
    }

    /// The TF changed (points, preset or opacity scale) for `scene`: its tables again in the
    /// renderers (TF skipping's distance map by its compute passes), no pipeline rebuilt; a full
    /// rebuild where a renderer refuses.
    fn update_tf(&mut self, scene: &Scene) -> Result<()> {
        self.settle()?;
        // The interactive levels' renderers get the new tables too (a TF point dragged at an
        // interactive level must not build a renderer a frame).
        let levels: Vec<usize> =
            self.gpu.as_ref().map(|g| g.reduced.iter().map(|r| r.level).collect()).unwrap_or_default();
        let scenes: Vec<Scene> = levels
            .iter()
            .map(|&l| {
                let mut s = self.reduced_scene(l);
                s.tf = scene.tf.clone();
                s.tf_opacity = scene.tf_opacity;
                s
            })
            .collect();
        let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
        let mut prep_tf = self.tf.to_tf();
        prep_tf.name = scene.tf.clone();
        gpu.prep.with_tf(scene, prep_tf)?;
        let updated = match gpu.renderer.as_mut() {
            Some(r) => r.update_tf(&gpu.ctx, scene, &gpu.prep),
            None => return Err(DemoError::NoGpu),
        };
        let mut kept = Vec::new();
        for (mut r, s) in gpu.reduced.drain(..).zip(&scenes) {
            match r.renderer.update_tf(&gpu.ctx, s, &gpu.prep) {
                Ok(()) => kept.push(r),
                Err(_) => r.renderer.destroy(&gpu.ctx),
            }
        }
        gpu.reduced = kept;
        self.budget.forget();
        match updated {
            Ok(()) => {
                self.report.tf_updates += 1;
                Ok(())
            }
            Err(e) => {
                println!("TF update in place refused ({e}): a new renderer");
                self.rebuild(scene)
            }
        }
    }

    /// Apply a changed scene (from a key or the panel), validated already.
    fn apply_scene(&mut self, new: Scene, what: &str) {
        let before = (self.tf.clone(), self.tf_edited);
        let result = if controls::tf_only(&self.scene, &new) {
            if new.tf != self.scene.tf {
                match TfPoints::load(&new.tf) {
                    Ok(t) => {
                        self.tf = t;
                        self.tf_edited = false;
                    }
                    Err(e) => {
                        println!("{what}: failed, the previous settings stay: {e}");
                        return;
                    }
                }
            }
            self.update_tf(&new)
        } else if controls::needs_rebuild(&self.scene, &new) {
            self.rebuild(&new)
        } else {
            Ok(())
        };
        match result {
            Ok(()) => {
                let rebuilt = controls::needs_rebuild(&self.scene, &new);
                self.scene = new;
                if rebuilt {
                    self.stats.clear();
                }
                self.history.changed(what);
                self.status = what.to_string();
                println!("{what}");
            }
            // A rebuild fails with a scene or Vulkan error: its message is whole.
            Err(e) => {
                (self.tf, self.tf_edited) = before;
                self.status = format!("{what}: failed: {e}");
                println!("{what}: failed, the previous settings stay: {e}");
            }
        }
    }

    fn outcome(&mut self, event_loop: &ActiveEventLoop, outcome: Outcome) {
        match outcome {
            Outcome::Ignored => {}
            Outcome::Refused(m) => {
                self.status = m.clone();
                println!("{m}");
            }
            Outcome::Scene(new, what) => self.apply_scene(*new, &what),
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
            Outcome::Command(Command::PrintScene) => match self.saved_form(true) {
                Ok(scene) => println!(
                    "# the current scene: save it and run `voltex render FILE`\n{}\n# end of scene",
                    file::to_toml(&scene)
                ),
                Err(e) => println!("printing the scene failed: {e}"),
            },
            Outcome::Command(Command::TogglePanel) => {
                let can = self.gpu.as_ref().is_some_and(|g| g.overlay.is_some());
                if can {
                    self.ui.open = !self.ui.open;
                    println!("panel {}", if self.ui.open { "shown" } else { "hidden" });
                } else {
                    println!("{}", OverlayError::NotDrawable);
                }
            }
            Outcome::Command(Command::Help) => println!("{}", controls::CONTROLS),
            Outcome::Command(Command::Quit) => event_loop.exit(),
        }
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, name: &str) {
        let outcome = controls::key(&self.scene, &self.initial, name);
        self.outcome(event_loop, outcome);
    }

    /// What the panel asked for.
    fn action(&mut self, event_loop: &ActiveEventLoop, action: Action) {
        match action {
            Action::Scene(new, what, switching) => {
                let o = controls::finish(*new, what, switching);
                self.outcome(event_loop, o);
            }
            Action::Tf(points, held) => {
                let let_go = self.tf_held && !held;
                self.tf_held = held;
                if points != self.tf {
                    let before = (std::mem::replace(&mut self.tf, points), self.tf_edited);
                    self.tf_edited = true;
                    let scene = self.scene.clone();
                    match self.update_tf(&scene) {
                        Ok(()) => {}
                        Err(e) => {
                            // The points the renderer still shows.
                            (self.tf, self.tf_edited) = before;
                            self.status = format!("TF edit failed: {e}");
                            println!("TF edit failed: {e}");
                        }
                    }
                    if !held {
                        self.tf_edit_done();
                    }
                } else if let_go {
                    self.tf_edit_done();
                }
            }
            Action::Preset(name) if name == self.scene.tf => {
                // The scene's own preset again: the edits are dropped.
                match TfPoints::load(&name) {
                    Ok(t) => {
                        self.tf = t;
                        self.tf_edited = false;
                        let scene = self.scene.clone();
                        match self.update_tf(&scene) {
                            Ok(()) => {
                                self.history.changed(&format!("TF {name}"));
                                println!("TF {name}");
                            }
                            Err(e) => println!("TF {name}: failed: {e}"),
                        }
                    }
                    Err(e) => println!("TF {name}: failed: {e}"),
                }
            }
            Action::Preset(name) => {
                let mut s = self.scene.clone();
                s.tf = name.clone();
                self.outcome(event_loop, controls::finish(s, format!("TF {name}"), false));
            }
            Action::SaveScene => match self.save() {
                Ok(p) => {
                    self.status = format!("saved {}", p.display());
                    println!("saved the scene: {} (render it with `voltex render {}`)", p.display(), p.display());
                }
                Err(e) => {
                    self.status = format!("save failed: {e}");
                    println!("saving the scene failed: {e}");
                }
            },
            Action::SaveTf => match self.save_tf() {
                Ok(p) => {
                    self.status = format!("saved {}", p.display());
                    println!("saved the TF: {}", p.display());
                }
                Err(e) => println!("saving the TF failed: {e}"),
            },
        }
    }

    /// A TF edit finished (a point let go, or a one-off change): the change marker and the
    /// line the terminal and the tests read.
    fn tf_edit_done(&mut self) {
        if self.tf_edited {
            self.history.changed("TF edited");
            self.status = "TF edited".into();
            println!("TF edited: {} points", self.tf.points.len());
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
            "{:?} {:?}, {} samples, TF {}{} x{}, iso {}, ERT {}, leaping {:?}{}{time}",
            s.technique,
            s.classification,
            s.samples,
            s.tf,
            if self.tf_edited { " (edited)" } else { "" },
            s.tf_opacity,
            s.iso,
            if s.accel.ert < 1.0 { format!("{}", s.accel.ert) } else { "off".into() },
            s.accel.leaping,
            if effects.is_empty() { String::new() } else { format!(", effects {}", effects.join("+")) }
        )
    }

    /// Whether this frame is interactive (the view dragged recently, or a TF point held).
    fn interacting(&self) -> bool {
        let since = self.last_input.map(|t| t.elapsed().as_secs_f64() * 1e3);
        self.tf_held || self.scripted_hold || (self.drag.is_some() && budget::interacting(since, IDLE_MS))
    }

    /// The scene of interactive level `level`: smaller image, fewer samples (kept where a
    /// table is built for the step: pre-integration, the leap table).
    fn reduced_scene(&self, level: usize) -> Scene {
        let mut s = self.scene.clone();
        let (size, samples) = LEVELS[level].apply([s.viewport.width, s.viewport.height], s.samples);
        s.viewport.width = size[0];
        s.viewport.height = size[1];
        let fixed = s.classification == crate::scene::Classification::Pre || s.accel.leap_lut;
        if !fixed {
            s.samples = samples;
        }
        s
    }

    /// Lay the panel out for this frame: its meshes and what it asked for.
    fn run_panel(&mut self) -> Option<(egui::FullOutput, Vec<Action>)> {
        if !self.ui.open {
            return None;
        }
        let window = self.window.as_ref()?;
        let raw = self.ui.input.as_mut()?.take_egui_input(window);
        let quality = if self.presented_level == 0 {
            "full quality".to_string()
        } else {
            let s = self.reduced_scene(self.presented_level);
            format!("interactive level {} ({}x{}, {} samples)", self.presented_level, s.width(), s.height(), s.samples)
        };
        let view = View {
            scene: &self.scene,
            tf: &self.tf,
            tf_edited: self.tf_edited,
            histogram: &self.ui.histogram,
            history: &self.history,
            status: &self.status,
            quality: &quality,
        };
        let panel = &mut self.ui.panel;
        let mut actions = Vec::new();
        let out = self.ui.egui.run_ui(raw, |ui| actions = panel.ui(ui.ctx(), &view));
        Some((out, actions))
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
        // The panel sees every event first when shown; what it consumes (a click on it, a
        // drag of its widgets) does not reach the view.
        let consumed = match (self.ui.open, self.ui.input.as_mut(), self.window.as_ref()) {
            (true, Some(state), Some(w)) => state.on_window_event(w, &event).consumed,
            _ => false,
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(p) = self.gpu.as_mut().and_then(|g| g.presenter.as_mut()) {
                    p.resize([size.width, size.height]);
                }
            }
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && !(consumed && self.ui.egui.egui_wants_keyboard_input()) =>
            {
                if let Some(name) = key_name(&event.logical_key) {
                    self.key(event_loop, &name);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let pressed = state == ElementState::Pressed;
                if !pressed || !consumed {
                    self.drag = pressed.then_some(button);
                }
                if !pressed && self.drag.is_none() && self.last_input.is_some() {
                    self.released = Some(Instant::now());
                }
                if !pressed {
                    self.last_input = None;
                }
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
                if self.drag.is_some() {
                    self.last_input = Some(Instant::now());
                }
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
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
