//! Saving from the demo (the panel's Save buttons and the `--keys` verbs `save-scene` and
//! `save-tf`; `p` prints the saved form): the scene as `voltex render` reads it to reproduce
//! what is presented, and an edited TF beside it.

use super::{App, DemoError, Result};
use crate::scene::{file, Scene};
use std::path::{Path, PathBuf};

impl App {
    /// Where the scene is saved: `--save-scene`, or voltex-demo-scene.toml.
    fn scene_path(&self) -> PathBuf {
        self.opts.save_scene.clone().unwrap_or_else(|| PathBuf::from("voltex-demo-scene.toml"))
    }

    /// Write the edited TF beside the scene file: `NAME.tf` for `NAME.toml`.
    pub(super) fn save_tf(&mut self) -> Result<PathBuf> {
        let path = self.scene_path().with_extension("tf");
        std::fs::write(&path, self.tf.to_text()).map_err(|source| DemoError::Save { path: path.clone(), source })?;
        Ok(path)
    }

    /// The scene as `voltex render` must read it to reproduce what is presented: the edited
    /// TF written beside the scene file (when `write_tf`) and named by its full path, and the
    /// dataset and TF files as full paths (the saved file may sit in another folder).
    pub(super) fn saved_form(&mut self, write_tf: bool) -> Result<Scene> {
        let mut s = self.scene.clone();
        let full = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        if self.tf_edited && write_tf {
            let tf = self.save_tf()?;
            s.tf = full(&tf).to_string_lossy().into_owned();
        } else if !crate::classify::tf::PRESETS.iter().any(|(n, _)| *n == s.tf) {
            s.tf = full(Path::new(&s.tf)).to_string_lossy().into_owned();
        }
        if let Some(p) = &s.dataset.path {
            s.dataset.path = Some(full(p));
        }
        Ok(s)
    }

    pub(super) fn save(&mut self) -> Result<PathBuf> {
        let scene = self.saved_form(true)?;
        let path = self.scene_path();
        let text = format!(
            "# saved by voltex-demo: `voltex render {}` reproduces it\n{}",
            path.display(),
            file::to_toml(&scene)
        );
        std::fs::write(&path, text).map_err(|source| DemoError::Save { path: path.clone(), source })?;
        self.report.saved_scenes.push(path.clone());
        Ok(path)
    }
}
