//! The demo's scripted actions (`--keys` VERB=ARGS at a frame, `controls::VERBS`): the same
//! calls the panel and the mouse make, so that a test can drive every path headless.

use super::{Action, App};
use crate::demo::{choices, controls};
use std::time::Instant;
use winit::event_loop::ActiveEventLoop;

impl App {
    /// A scripted action of `--keys` (`controls::VERBS`): the same calls the panel and the
    /// mouse make.
    pub(super) fn scripted(&mut self, event_loop: &ActiveEventLoop, token: &str) {
        let (verb, args) = token.split_once('=').unwrap_or((token, ""));
        let a: Vec<&str> = args.split('/').collect();
        let num = |i: usize| a.get(i).and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite());
        let idx = |i: usize| a.get(i).and_then(|v| v.parse::<usize>().ok());
        let bad = || println!("--keys: `{token}` does not apply here");
        match verb {
            "set" => match (a.first(), a.get(1)) {
                (Some(k), Some(v)) => match choices::set_by_name(&self.scene, k, v) {
                    Some(s) => {
                        let switching = choices::find(k).is_some_and(|c| c.switching);
                        self.action(event_loop, Action::Scene(Box::new(s), format!("{k} {v}"), switching));
                    }
                    None => bad(),
                },
                _ => bad(),
            },
            "param" => {
                let (Some(i), Some(name)) = (idx(0), a.get(1)) else { return bad() };
                let Some(spec) = self.scene.effects.get(i) else { return bad() };
                let value = match a.len() {
                    3 => num(2).map(toml::Value::Float),
                    5 => match (num(2), num(3), num(4)) {
                        (Some(r), Some(g), Some(b)) => Some(toml::Value::Array(vec![r.into(), g.into(), b.into()])),
                        _ => None,
                    },
                    _ => None,
                };
                let Some(value) = value else { return bad() };
                let mut s = self.scene.clone();
                let what = format!("{}.{name} {args}", spec.kind);
                s.effects[i].params.insert(name.to_string(), value);
                self.action(event_loop, Action::Scene(Box::new(s), what, false));
            }
            "tf-add" | "tf-move" | "tf-del" => {
                let mut t = self.tf.clone();
                let ok = match verb {
                    "tf-add" => num(0).zip(num(1)).map(|(s, al)| t.add(s, al)).is_some(),
                    "tf-move" => match (idx(0), num(1), num(2)) {
                        (Some(i), Some(s), Some(al)) => t.move_point(i, s, al).is_some(),
                        _ => false,
                    },
                    _ => idx(0).is_some_and(|i| t.remove(i)),
                };
                if ok {
                    println!("[frame {}] {token}", self.report.frames);
                    self.action(event_loop, Action::Tf(t, false));
                } else {
                    bad()
                }
            }
            "preset" => self.action(event_loop, Action::Preset(args.to_string())),
            "drag" => match (num(0), num(1)) {
                (Some(dx), Some(dy)) => {
                    controls::orbit(&mut self.scene, dx, dy);
                    self.scripted_hold = true;
                }
                _ => bad(),
            },
            "release" => {
                self.scripted_hold = false;
                self.released = Some(Instant::now());
            }
            "ui-mouse" => {
                let (Some(x), Some(y), Some(what)) = (num(0), num(1), a.get(2)) else { return bad() };
                let pos = egui::pos2(x as f32, y as f32);
                let button = |pressed| egui::Event::PointerButton {
                    pos,
                    button: egui::PointerButton::Primary,
                    pressed,
                    modifiers: egui::Modifiers::default(),
                };
                let events = match *what {
                    "move" => vec![egui::Event::PointerMoved(pos)],
                    "press" => vec![egui::Event::PointerMoved(pos), button(true)],
                    "release" => vec![egui::Event::PointerMoved(pos), button(false)],
                    _ => return bad(),
                };
                match self.ui.input.as_mut() {
                    Some(state) if self.ui.open => state.egui_input_mut().events.extend(events),
                    _ => println!("--keys: `{token}`: the panel is not shown"),
                }
            }
            "save-scene" => self.action(event_loop, Action::SaveScene),
            "save-tf" => self.action(event_loop, Action::SaveTf),
            _ => bad(),
        }
    }
}
