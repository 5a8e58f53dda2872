//! Progress on stderr for long CPU preparation.

/// A progress bar on stderr for distance transforms of volumes with at least 2^22 voxels
/// (seconds of work; smaller ones finish too fast to need one). Hidden when stderr is not a
/// terminal (indicatif's default).
pub(super) struct TransformProgress(Option<indicatif::ProgressBar>);

impl TransformProgress {
    pub(super) fn new(what: &str, voxels: usize) -> Self {
        Self((voxels >= 1 << 22).then(|| {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} {bar:30} {percent}% ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message(format!("{what}: exact Euclidean distance transform of {voxels} voxels"));
            bar
        }))
    }

    pub(super) fn set(&mut self, fraction: f64) {
        if let Some(b) = &self.0 {
            b.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        }
    }
}

impl Drop for TransformProgress {
    fn drop(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}
