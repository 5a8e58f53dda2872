//! One frame of the demo (the module comment of `app` describes it): the clock and the
//! scripted keys of the frame, the panel's layout, the choice of quality level, the previous
//! frame collected and this one submitted, the blit, the panel drawn, present and screenshot.

use super::*;
use crate::vk::Presented;

impl App {
    pub(super) fn draw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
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
            if controls::KEYS.contains(&k.as_str()) {
                self.key(event_loop, &k);
            } else {
                self.scripted(event_loop, &k);
            }
        }
        let last = self.opts.frames.is_some_and(|n| self.report.frames + 1 >= n);
        let shot = match (&self.pending_shot, last, &self.opts.screenshot) {
            (Some(p), _, _) => Some(p.clone()),
            (None, true, Some(p)) => Some(p.clone()),
            _ => None,
        };
        // The panel before the frame: what it asks for applies to this frame's scene.
        let canvas_before = self.ui.panel.tf_canvas;
        let mut panel = self.run_panel();
        if let Some(r) = self.ui.panel.tf_canvas.filter(|r| Some(*r) != canvas_before) {
            // Where a script aims `ui-mouse` at the TF editor (egui sizes a window over its
            // first frames: the last line holds).
            println!(
                "[frame {}] panel: TF editor canvas at {:.0},{:.0} to {:.0},{:.0} (points)",
                self.report.frames, r.min.x, r.min.y, r.max.x, r.max.y
            );
        }
        if let Some((out, actions)) = panel.as_mut() {
            if let (Some(state), Some(w)) = (self.ui.input.as_mut(), self.window.as_ref()) {
                state.handle_platform_output(w, std::mem::take(&mut out.platform_output));
            }
            for a in std::mem::take(actions) {
                self.action(event_loop, a);
            }
        }
        // Interactive frames are never at full quality (level 0), even when it fits.
        let level = if self.interacting() { self.budget.level().max(1) } else { 0 };
        if level != self.presented_level {
            let s = self.reduced_scene(level);
            if level == 0 {
                println!(
                    "[frame {}] quality: full ({}x{}, {} samples)",
                    self.report.frames,
                    s.width(),
                    s.height(),
                    s.samples
                );
            } else {
                println!(
                    "[frame {}] quality: interactive level {level} ({}x{}, {} samples, budget {} ms)",
                    self.report.frames,
                    s.width(),
                    s.height(),
                    s.samples,
                    self.budget.target_ms
                );
            }
        }
        let reduced = (level > 0).then(|| self.reduced_scene(level));
        let frame_scene = reduced.clone().unwrap_or_else(|| self.scene.clone());
        {
            let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
            if let Some(p) = gpu.presenter.as_ref() {
                p.wait(&gpu.ctx)?;
            }
        }
        self.settle()?;
        let gpu = self.gpu.as_mut().ok_or(DemoError::NoGpu)?;
        if level > 0 && !gpu.reduced.iter().any(|r| r.level == level) {
            // The full-quality renderer's volume textures serve the level too: one copy of
            // the volume on the device, however many levels are built.
            let renderer = match gpu.renderer.as_ref() {
                Some(base) => Renderer::new_sharing(&gpu.ctx, &gpu.shaders, &frame_scene, &gpu.prep, base)?,
                None => Renderer::new(&gpu.ctx, &gpu.shaders, &frame_scene, &gpu.prep)?,
            };
            gpu.reduced.push(Reduced { level, renderer, warm: false });
        }
        let renderer = match level {
            0 => gpu.renderer.as_mut(),
            l => gpu.reduced.iter_mut().find(|r| r.level == l).map(|r| &mut r.renderer),
        };
        let (Some(renderer), Some(presenter)) = (renderer, gpu.presenter.as_mut()) else {
            if let Some((mut out, _)) = panel {
                out.textures_delta.clear();
            }
            return Ok(());
        };
        renderer.submit(&gpu.ctx, &frame_scene)?;
        self.in_flight = true;
        self.flight_level = level;
        let (target, layout) = renderer.output();
        let bg = self.scene.background.map(|c| c as f32);
        let presented = match (panel, gpu.overlay.as_mut()) {
            (Some((mut out, _)), Some(overlay)) => {
                let ppp = out.pixels_per_point;
                let prims = self.ui.egui.tessellate(std::mem::take(&mut out.shapes), ppp);
                overlay.upload(&gpu.ctx, &mut out.textures_delta)?;
                let mut record = |cmd, extent| overlay.record(cmd, extent, ppp, &prims);
                presenter.present(&gpu.ctx, target, layout, bg, shot.is_some(), Some(&mut record))?
            }
            (panel, _) => {
                if let Some((mut out, _)) = panel {
                    out.textures_delta.clear();
                }
                presenter.present(&gpu.ctx, target, layout, bg, shot.is_some(), None)?
            }
        };
        match presented {
            Presented::Skipped => return Ok(()),
            Presented::Shown { capture } => {
                if let (Some(path), Some((w, h, rgba))) = (shot, capture) {
                    let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
                    if let Err(source) = image::save_buffer(&path, &rgb, w, h, image::ExtendedColorType::Rgb8) {
                        return Err(DemoError::Screenshot { path, source });
                    }
                    println!(
                        "screenshot: {} ({w}x{h}, read back from the swapchain image, {})",
                        path.display(),
                        if level == 0 { "full quality".to_string() } else { format!("interactive level {level}") }
                    );
                    self.report.screenshots.push(path);
                    self.pending_shot = None;
                }
            }
        }
        if level > 0 {
            self.report.interactive_frames += 1;
            if let Some(t) = self.last_interactive {
                self.report.interactive_intervals.push(t.elapsed().as_secs_f64() * 1e3);
            }
            self.last_interactive = Some(Instant::now());
        } else {
            self.last_interactive = None;
            if self.presented_level > 0 {
                if let Some(t) = self.released.take() {
                    println!(
                        "[frame {}] full quality submitted and presented {:.0} ms after the input stopped",
                        self.report.frames,
                        t.elapsed().as_secs_f64() * 1e3
                    );
                }
            }
        }
        self.presented_level = level;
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
