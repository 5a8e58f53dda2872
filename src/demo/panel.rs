//! The demo's panel (egui widgets, no Vulkan): the TF editor over the volume's histogram
//! (thesis Sect. 2.3's 1D TF from control points), the scene choices of `choices::CHOICES`,
//! every registered effect with widgets generated from its typed parameters
//! (`effects::REGISTRY`'s `ParamDef`s: a new effect needs no code here), and the cost plots of
//! `cost::History`. It changes nothing itself: it returns `Action`s, which the event loop
//! applies through the same path as the keys.

use super::choices::{self, Widget, CHOICES};
use super::cost::History;
use super::tf_edit::TfPoints;
use crate::classify::tf::PRESETS;
use crate::scene::effects::{self, ParamDef, ParamKind, Value};
use crate::scene::{EffectSpec, Scene};
use egui::{pos2, vec2, Color32, Pos2, Rect, Sense, Shape, Stroke, Ui};
use std::collections::HashMap;

/// What the user asked for in the panel this frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// A changed scene (a choice or an effect parameter), what changed, and whether it
    /// switches technique or classification (`controls::finish`).
    Scene(Box<Scene>, String, bool),
    /// The TF's points changed; `held` while a point is still being dragged.
    Tf(TfPoints, bool),
    /// A TF preset into the editor.
    Preset(String),
    SaveScene,
    SaveTf,
}

/// What the panel shows.
pub struct View<'a> {
    pub scene: &'a Scene,
    pub tf: &'a TfPoints,
    /// Whether the points differ from the scene's TF file or preset.
    pub tf_edited: bool,
    /// Log-scaled histogram of the volume's normalised scalars.
    pub histogram: &'a [f32],
    pub history: &'a History,
    /// The last thing that happened ("technique Oop", "saved ...").
    pub status: &'a str,
    /// The quality level presented now.
    pub quality: &'a str,
}

/// The panel's own state between frames: the TF point held by the mouse, the selected
/// point, and slider values while a slider is dragged (applied when it is let go).
#[derive(Default)]
pub struct Panel {
    held: Option<usize>,
    selected: Option<usize>,
    pending: HashMap<String, f64>,
    /// Where the TF editor's canvas was last laid out (egui points): what a scripted session
    /// aims its mouse events at.
    pub tf_canvas: Option<Rect>,
}

/// The TF editor's canvas, points.
const TF_CANVAS: [f32; 2] = [208.0, 110.0];

/// A TF point is picked within this many pixels.
const PICK_PX: f32 = 8.0;

fn rgb32(c: [f64; 3]) -> Color32 {
    let b = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color32::from_rgb(b(c[0]), b(c[1]), b(c[2]))
}

impl Panel {
    /// Lay the panel out for one frame; what the user asked for.
    pub fn ui(&mut self, ctx: &egui::Context, v: &View) -> Vec<Action> {
        let mut out = Vec::new();
        egui::Window::new("voltex")
            .default_pos([8.0, 8.0])
            .default_width(240.0)
            .default_height(ctx.content_rect().height() - 16.0)
            .vscroll(true)
            .show(ctx, |ui| {
                egui::CollapsingHeader::new("transfer function")
                    .default_open(true)
                    .show(ui, |ui| self.tf_editor(ui, v, &mut out));
                for group in ["rendering", "accelerations", "light"] {
                    egui::CollapsingHeader::new(group)
                        .default_open(false)
                        .show(ui, |ui| self.scene_choices(ui, v.scene, group, &mut out));
                }
                egui::CollapsingHeader::new("effects").show(ui, |ui| self.effects(ui, v.scene, &mut out));
                // Below the TF editor, so that a line that wraps never moves the canvas under
                // the mouse.
                ui.label(v.status);
                ui.label(v.quality);
                egui::CollapsingHeader::new("cost").default_open(true).show(ui, |ui| cost(ui, v.history));
                ui.horizontal(|ui| {
                    if ui.button("save scene").clicked() {
                        out.push(Action::SaveScene);
                    }
                    if ui.button("save TF").clicked() {
                        out.push(Action::SaveTf);
                    }
                });
            });
        out
    }

    /// The opacity curve over the histogram, the colour strip, the preset list. Left click
    /// or drag on empty space adds a point; drag a point to move it; right click deletes it.
    fn tf_editor(&mut self, ui: &mut Ui, v: &View, out: &mut Vec<Action>) {
        egui::ComboBox::from_id_salt("tf preset")
            .selected_text(format!("preset: {}{}", v.tf.name, if v.tf_edited { " (edited)" } else { "" }))
            .show_ui(ui, |ui| {
                for (name, _) in PRESETS {
                    if ui.selectable_label(v.tf.name == *name, *name).clicked() {
                        out.push(Action::Preset(name.to_string()));
                    }
                }
            });
        // A fixed size: the canvas must not rescale under a dragged point when the window
        // grows with its content.
        let width = TF_CANVAS[0];
        let (resp, painter) = ui.allocate_painter(vec2(width, TF_CANVAS[1]), Sense::click_and_drag());
        let rect = resp.rect;
        self.tf_canvas = Some(rect);
        painter.rect_filled(rect, 0.0, Color32::from_gray(24));
        let n = v.histogram.len().max(1) as f32;
        for (i, h) in v.histogram.iter().enumerate() {
            let x0 = rect.left() + rect.width() * i as f32 / n;
            let x1 = rect.left() + rect.width() * (i + 1) as f32 / n;
            let top = rect.bottom() - h.clamp(0.0, 1.0) * rect.height();
            painter.rect_filled(
                Rect::from_min_max(pos2(x0, top), pos2(x1, rect.bottom())),
                0.0,
                Color32::from_gray(70),
            );
        }
        let to_screen =
            |s: f64, a: f64| pos2(rect.left() + s as f32 * rect.width(), rect.bottom() - a as f32 * rect.height());
        let from_screen =
            |p: Pos2| (((p.x - rect.left()) / rect.width()) as f64, ((rect.bottom() - p.y) / rect.height()) as f64);
        let mut tf = v.tf.clone();
        if tf.points.is_empty() {
            // TfPoints::new refuses this; a hand-made one gets a point to edit from.
            tf.points.push((0.0, [0.0; 4]));
        }
        let pick = |tf: &TfPoints, p: Pos2| {
            tf.points
                .iter()
                .enumerate()
                .map(|(i, q)| (i, to_screen(q.0, q.1[3]).distance(p)))
                .filter(|(_, d)| *d <= PICK_PX)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)
        };
        let mut changed = false;
        if let Some(p) = resp.interact_pointer_pos() {
            let (s, a) = from_screen(p);
            if resp.drag_started() {
                self.held = pick(&tf, p).or_else(|| {
                    changed = true;
                    Some(tf.add(s, a))
                });
                self.selected = self.held;
            } else if resp.dragged() {
                if let Some(i) = self.held {
                    changed |= tf.move_point(i, s, a).is_some();
                }
            } else if resp.secondary_clicked() {
                if let Some(i) = pick(&tf, p) {
                    changed |= tf.remove(i);
                    self.selected = None;
                }
            } else if resp.clicked() {
                self.selected = pick(&tf, p).or_else(|| {
                    changed = true;
                    Some(tf.add(s, a))
                });
            }
        }
        let released = resp.drag_stopped() && self.held.is_some();
        if resp.drag_stopped() {
            self.held = None;
        }
        // The curve: linear between the points, flat beyond the first and the last.
        let mut line = vec![to_screen(0.0, tf.points[0].1[3])];
        line.extend(tf.points.iter().map(|p| to_screen(p.0, p.1[3])));
        line.push(to_screen(1.0, tf.points[tf.points.len() - 1].1[3]));
        painter.add(Shape::line(line, Stroke::new(1.5, Color32::WHITE)));
        for (i, p) in tf.points.iter().enumerate() {
            let at = to_screen(p.0, p.1[3]);
            painter.circle_filled(at, 4.0, rgb32([p.1[0], p.1[1], p.1[2]]));
            let ring = if Some(i) == self.selected { Color32::YELLOW } else { Color32::WHITE };
            painter.circle_stroke(at, 4.5, Stroke::new(1.0, ring));
        }
        // The colour strip: the TF's colour, weighted by its opacity over black.
        let (strip, painter) = ui.allocate_painter(vec2(width, 12.0), Sense::hover());
        let table = tf.to_tf();
        let cols = 128;
        for i in 0..cols {
            let c = table.lookup((i as f64 + 0.5) / cols as f64);
            let x0 = strip.rect.left() + strip.rect.width() * i as f32 / cols as f32;
            let x1 = strip.rect.left() + strip.rect.width() * (i + 1) as f32 / cols as f32;
            let a = c[3].sqrt();
            painter.rect_filled(
                Rect::from_min_max(pos2(x0, strip.rect.top()), pos2(x1, strip.rect.bottom())),
                0.0,
                rgb32([c[0] * a, c[1] * a, c[2] * a]),
            );
        }
        if let Some(i) = self.selected.filter(|&i| i < tf.points.len()) {
            let p = tf.points[i];
            ui.label(format!("point {i}: s {:.3}, alpha {:.3}", p.0, p.1[3]));
            ui.horizontal(|ui| {
                let mut rgb = [p.1[0] as f32, p.1[1] as f32, p.1[2] as f32];
                if ui.color_edit_button_rgb(&mut rgb).changed() {
                    changed |= tf.recolour(i, rgb.map(f64::from));
                }
                if ui.small_button("delete").clicked() && tf.remove(i) {
                    self.selected = None;
                    changed = true;
                }
            });
        }
        ui.label("click/drag: add or move a point; right click: delete");
        if changed || released {
            out.push(Action::Tf(tf, self.held.is_some()));
        }
    }

    /// A slider that reports its value once let go (a rebuild per frame of a drag would
    /// stall); a click on the rail reports at once.
    #[allow(clippy::too_many_arguments)]
    fn slider(
        &mut self,
        ui: &mut Ui,
        id: String,
        cur: f64,
        min: f64,
        max: f64,
        log: bool,
        int: bool,
        label: &str,
    ) -> Option<f64> {
        let mut v = *self.pending.get(&id).unwrap_or(&cur);
        let mut s = egui::Slider::new(&mut v, min..=max).logarithmic(log).text(label);
        if int {
            s = s.integer();
        }
        let r = ui.add(s);
        if r.dragged() {
            self.pending.insert(id, v);
            return None;
        }
        self.pending.remove(&id);
        ((r.changed() || r.drag_stopped()) && v != cur).then_some(v)
    }

    fn scene_choices(&mut self, ui: &mut Ui, scene: &Scene, group: &str, out: &mut Vec<Action>) {
        for c in CHOICES.iter().filter(|c| c.group == group) {
            let cur = (c.get)(scene);
            let new = match c.widget {
                Widget::Options(options) => {
                    let mut i = cur as usize;
                    egui::ComboBox::from_label(c.key).show_index(ui, &mut i, options.len(), |k| options[k]);
                    (i as f64 != cur).then_some(i as f64)
                }
                Widget::Switch => {
                    let mut b = cur >= 0.5;
                    ui.checkbox(&mut b, c.key);
                    (b != (cur >= 0.5)).then_some(b as u8 as f64)
                }
                Widget::Int { min, max, log } => self.slider(ui, c.key.into(), cur, min, max, log, true, c.key),
                Widget::Float { min, max, log } => self.slider(ui, c.key.into(), cur, min, max, log, false, c.key),
            };
            if let Some(v) = new {
                let mut s = scene.clone();
                (c.set)(&mut s, v);
                out.push(Action::Scene(Box::new(s), format!("{} {}", c.key, choices::describe(c, v)), c.switching));
            }
        }
    }

    /// The effect (none, or one of the registry's) and a widget for each of its parameters,
    /// by the parameter's type.
    fn effects(&mut self, ui: &mut Ui, scene: &Scene, out: &mut Vec<Action>) {
        let kinds: Vec<&str> = std::iter::once("none").chain(effects::REGISTRY.iter().map(|d| d.kind)).collect();
        let cur = scene
            .effects
            .first()
            .and_then(|e| effects::REGISTRY.iter().position(|d| d.kind == e.kind))
            .map_or(0, |i| i + 1);
        let mut i = cur;
        egui::ComboBox::from_label("effect").show_index(ui, &mut i, kinds.len(), |k| kinds[k]);
        if i != cur {
            let mut s = scene.clone();
            s.effects = if i == 0 { Vec::new() } else { vec![EffectSpec::new(kinds[i])] };
            out.push(Action::Scene(Box::new(s), format!("effect {}", kinds[i]), false));
        }
        for (ei, spec) in scene.effects.iter().enumerate() {
            let Some(def) = effects::find(&spec.kind) else { continue };
            ui.label(egui::RichText::new(format!("{}: {}", def.kind, def.summary)).small());
            let values = match effects::resolve(def, spec) {
                Ok(v) => v,
                Err(e) => {
                    ui.label(format!("invalid: {e}"));
                    continue;
                }
            };
            for p in def.params {
                let Some((_, value)) = values.0.iter().find(|(n, _)| *n == p.name) else { continue };
                let id = format!("effects[{ei}].{}", p.name);
                if let Some(new) = self.param(ui, id, p, value) {
                    let Some(t) = new.to_toml() else { continue };
                    let mut s = scene.clone();
                    s.effects[ei].params.insert(p.name.to_string(), t);
                    out.push(Action::Scene(Box::new(s), format!("{}.{} {new:?}", def.kind, p.name), false));
                }
            }
        }
    }

    /// One effect parameter's widget, from its type; the new value if it changed.
    fn param(&mut self, ui: &mut Ui, id: String, p: &ParamDef, value: &Value) -> Option<Value> {
        let label = p.name;
        match (p.kind, value) {
            (ParamKind::Float { min, max, .. }, Value::Float(f)) => {
                let log = min > 0.0 && max / min >= 100.0;
                self.slider(ui, id, *f, min, max, log, false, label).map(Value::Float)
            }
            (ParamKind::Int { min, max, .. }, Value::Int(i)) => {
                self.slider(ui, id, *i as f64, min as f64, max as f64, false, true, label).map(|v| Value::Int(v as i64))
            }
            (ParamKind::Bool { .. }, Value::Bool(b)) => {
                let mut n = *b;
                ui.checkbox(&mut n, label);
                (n != *b).then_some(Value::Bool(n))
            }
            (ParamKind::Color { .. }, Value::Vec3(c)) => {
                let mut rgb = c.map(|v| v as f32);
                let changed = ui.horizontal(|ui| {
                    let r = ui.color_edit_button_rgb(&mut rgb).changed();
                    ui.label(label);
                    r
                });
                changed.inner.then(|| Value::Vec3(rgb.map(f64::from)))
            }
            (ParamKind::Vec3 { min, max, .. }, Value::Vec3(c)) => {
                let mut n = *c;
                ui.horizontal(|ui| {
                    for x in &mut n {
                        ui.add(egui::DragValue::new(x).range(min..=max).speed((max - min).abs().min(1e3) * 0.002));
                    }
                    ui.label(label);
                });
                (n != *c).then_some(Value::Vec3(n))
            }
            (ParamKind::Enum { options, .. }, Value::Enum(e)) => {
                let cur = options.iter().position(|o| o == e).unwrap_or(0);
                let mut i = cur;
                egui::ComboBox::from_label(label).show_index(ui, &mut i, options.len(), |k| options[k]);
                (i != cur).then(|| Value::Enum(options[i]))
            }
            (ParamKind::Path { .. }, Value::Path(path)) => {
                let shown = path.as_ref().map_or("(none)".into(), |p| p.display().to_string());
                ui.label(format!("{label}: {shown}"));
                None
            }
            _ => None,
        }
    }
}

/// The rolling plot of GPU time (the frame and each pass kind), fragment invocations and
/// samples per ray, and the before/after medians of the latest changes.
fn cost(ui: &mut Ui, h: &History) {
    let Some(last) = h.samples.back() else {
        ui.label("no frames measured yet");
        return;
    };
    let gpu = h.series(|s| Some(s.gpu_ms));
    let median = super::cost::median(&gpu.iter().rev().take(10).flatten().copied().collect::<Vec<_>>());
    ui.label(format!("GPU {:.1} ms (median of the last 10: {:.1} ms)", last.gpu_ms, median.unwrap_or(f64::NAN)));
    let kinds: Vec<String> = last.kinds.keys().cloned().collect();
    let palette = [Color32::LIGHT_BLUE, Color32::LIGHT_GREEN, Color32::GOLD, Color32::LIGHT_RED, Color32::KHAKI];
    let mut lines = vec![(gpu, Color32::WHITE)];
    if kinds.len() > 1 {
        for (k, c) in kinds.iter().zip(palette.iter().cycle()) {
            lines.push((h.series(|s| s.kinds.get(k).copied()), *c));
        }
        ui.label(format!("per pass kind: {}", kinds.join(", ")));
    }
    plot(ui, &lines, "ms");
    if last.fragments.is_some() {
        let f = h.series(|s| s.fragments.map(|f| f as f64));
        ui.label(format!("fragment invocations {}", last.fragments.unwrap_or(0)));
        plot(ui, &[(f, Color32::LIGHT_GREEN)], "");
    }
    if let Some(spr) = last.samples_per_ray {
        let group = match (last.group_samples_per_ray, last.simd_use) {
            (Some(g), Some(u)) => format!(", their SIMD groups ran {g:.1} ({:.0}% used)", 100.0 * u),
            _ => String::new(),
        };
        ui.label(format!("samples per ray {spr:.1} (rays that hit the volume){group}"));
        let lines =
            [(h.series(|s| s.samples_per_ray), Color32::GOLD), (h.series(|s| s.group_samples_per_ray), Color32::KHAKI)];
        plot(ui, &lines, "");
    }
    if let Some(l) = last.lookups_per_ray {
        let group = last.group_lookups_per_ray.map(|g| format!(", their SIMD groups made {g:.1}")).unwrap_or_default();
        ui.label(format!("look-ups per ray of the skip map and the leap distance {l:.1}{group}"));
        let lines = [
            (h.series(|s| s.lookups_per_ray), Color32::LIGHT_BLUE),
            (h.series(|s| s.group_lookups_per_ray), Color32::LIGHT_GRAY),
        ];
        plot(ui, &lines, "");
    }
    for c in h.changes.iter().rev() {
        let f = |v: Option<f64>| v.map_or("measuring".into(), |v| format!("{v:.1} ms"));
        ui.label(format!("{}: {} -> {}", c.what, f(c.before_ms), f(c.after_ms)));
    }
}

/// Lines over a shared scale from 0 to the largest value.
fn plot(ui: &mut Ui, lines: &[(Vec<Option<f64>>, Color32)], unit: &str) {
    let width = ui.available_width().max(120.0);
    let (resp, painter) = ui.allocate_painter(vec2(width, 56.0), Sense::hover());
    let rect = resp.rect;
    painter.rect_filled(rect, 0.0, Color32::from_gray(24));
    let top = lines.iter().flat_map(|l| l.0.iter().flatten()).copied().fold(0.0f64, f64::max).max(1e-9);
    for (series, colour) in lines {
        let n = series.len().max(2) - 1;
        let pts: Vec<Pos2> = series
            .iter()
            .enumerate()
            .filter_map(|(i, v)| {
                let v = (*v)?;
                Some(pos2(
                    rect.left() + rect.width() * i as f32 / n as f32,
                    rect.bottom() - (v / top) as f32 * rect.height(),
                ))
            })
            .collect();
        if pts.len() >= 2 {
            painter.add(Shape::line(pts, Stroke::new(1.0, *colour)));
        }
    }
    painter.text(
        rect.left_top() + vec2(2.0, 1.0),
        egui::Align2::LEFT_TOP,
        format!("{top:.1} {unit}"),
        egui::FontId::monospace(10.0),
        Color32::GRAY,
    );
}
