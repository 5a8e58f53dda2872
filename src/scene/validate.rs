//! Scene validation: every value a user can get wrong, each error naming the key as the
//! user writes it and the fix.

use super::*;

impl Scene {
    /// Check every value a user can get wrong; each error names the key and the fix.
    pub fn validate(&self) -> Result<(), Invalid> {
        let v = &self.viewport;
        if v.width == 0 || v.width > 8192 {
            return Err(invalid("viewport.width", format!("{} is outside 1..=8192", v.width)));
        }
        if v.height == 0 || v.height > 8192 {
            return Err(invalid("viewport.height", format!("{} is outside 1..=8192", v.height)));
        }
        if self.samples == 0 || self.samples > 65536 {
            return Err(invalid("samples", format!("{} is outside 1..=65536", self.samples)));
        }
        if !(0.0..=64.0).contains(&self.tf_opacity) {
            return Err(invalid("tf_opacity", format!("{} is outside [0, 64]", self.tf_opacity)));
        }
        if !(0.0..=1.0).contains(&self.iso) {
            return Err(invalid("iso", format!("{} is outside [0, 1]: iso-values are normalised scalars", self.iso)));
        }
        for (key, c) in
            [("iso_color", self.iso_color), ("background", self.background), ("light.color", self.light.color)]
        {
            if c.iter().any(|x| !(0.0..=1.0).contains(x)) {
                return Err(invalid(key, format!("{c:?}: colour components must be in [0, 1]")));
            }
        }
        if self.accel.ert.is_nan() || self.accel.ert <= 0.0 {
            return Err(invalid("accel.ert", format!("{} must be > 0 (1 or more disables ERT)", self.accel.ert)));
        }
        let c = &self.camera;
        if !(c.zoom > 0.0 && c.zoom.is_finite()) {
            return Err(invalid("camera.zoom", format!("{} must be positive", c.zoom)));
        }
        if !(c.fov_y > 0.0 && c.fov_y < 179.0) {
            return Err(invalid("camera.fov", format!("{} must be in (0, 179) degrees", c.fov_y)));
        }
        if !(c.distance > 0.0 && c.distance.is_finite()) {
            return Err(invalid("camera.distance", format!("{} must be positive", c.distance)));
        }
        if !(c.yaw.is_finite() && c.pitch.is_finite()) {
            return Err(invalid("camera", "yaw and pitch must be finite".into()));
        }
        if c.pan.iter().any(|p| !(p.is_finite() && p.abs() <= 100.0)) {
            return Err(invalid("camera.pan", format!("{:?}: must be finite, within 100", c.pan)));
        }
        let l = &self.light;
        for (key, x) in [("light.ambient", l.ambient), ("light.diffuse", l.diffuse), ("light.specular", l.specular)] {
            if !(0.0..=4.0).contains(&x) {
                return Err(invalid(key, format!("{x} is outside [0, 4]")));
            }
        }
        if !(l.shininess >= 1.0 && l.shininess <= 1024.0) {
            return Err(invalid("light.shininess", format!("{} is outside [1, 1024]", l.shininess)));
        }
        if l.direction.iter().all(|x| *x == 0.0) || l.direction.iter().any(|x| !x.is_finite()) {
            return Err(invalid("light.direction", format!("{:?} must be a finite non-zero vector", l.direction)));
        }
        if !(self.time.is_finite() && self.time.abs() <= 1e6) {
            return Err(invalid("time", format!("{} must be finite, within 1e6 seconds", self.time)));
        }
        self.validate_dataset()?;
        self.validate_technique()?;
        effects::validate(self)
    }

    fn validate_dataset(&self) -> Result<(), Invalid> {
        let d = &self.dataset;
        if d.spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(invalid("dataset.spacing", format!("{:?}: spacings must be finite and positive", d.spacing)));
        }
        if let Some(w) = d.window {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                return Err(invalid("dataset.window", format!("{w:?}: needs lo < hi")));
            }
        }
        if let Some(dist) = &d.distance {
            if !(0.0..=1.0).contains(&dist.threshold) {
                return Err(invalid(
                    "dataset.distance.threshold",
                    format!("{} is outside [0, 1] (a windowed scalar)", dist.threshold),
                ));
            }
            if !(dist.range > 0.0 && dist.range <= 4096.0) {
                return Err(invalid("dataset.distance.range", format!("{} must be in (0, 4096] voxels", dist.range)));
            }
        }
        match d.kind {
            DatasetKind::File => {
                if d.path.is_none() {
                    return Err(invalid("dataset.path", "a file dataset needs `path = \"volume.nii.gz\"`".into()));
                }
                if d.dims.is_some() || d.voxel_type.is_some() || d.size.is_some() {
                    return Err(invalid(
                        "dataset",
                        "a file dataset takes dims and type from its header; remove them".into(),
                    ));
                }
                return Ok(());
            }
            DatasetKind::Raw => {
                if d.path.is_none() {
                    return Err(invalid("dataset.path", "a raw dataset needs `path = \"file.raw\"`".into()));
                }
                if d.dims.is_none() {
                    return Err(invalid("dataset.dims", "a raw dataset needs `dims = [x, y, z]`".into()));
                }
                if d.voxel_type.is_none() {
                    return Err(invalid(
                        "dataset.type",
                        "a raw dataset needs `type = \"u8\" | \"u16\" | \"i16\" | \"f32\"`".into(),
                    ));
                }
                if d.size.is_some() {
                    return Err(invalid(
                        "dataset.size",
                        "`size` is for synthetic datasets; a raw one uses `dims`".into(),
                    ));
                }
            }
            kind => {
                if let Some(n) = d.size {
                    if !(2..=1024).contains(&n) {
                        return Err(invalid("dataset.size", format!("{n} is outside 2..=1024")));
                    }
                }
                if d.path.is_some() {
                    return Err(invalid("dataset.path", format!("`path` is for kind = \"raw\", not {kind:?}")));
                }
                if d.voxel_type.is_some() && kind != DatasetKind::Steps {
                    return Err(invalid("dataset.type", format!("`type` is for raw and steps datasets, not {kind:?}")));
                }
                if d.dims.is_some() && !matches!(kind, DatasetKind::SphereMeso | DatasetKind::Steps) {
                    return Err(invalid(
                        "dataset.dims",
                        "`dims` is for raw, steps and sphere-meso datasets; use `size`".into(),
                    ));
                }
                if (d.levels.is_some() || d.offset.is_some() || d.scale.is_some()) && kind != DatasetKind::Steps {
                    return Err(invalid("dataset", "`levels`, `offset` and `scale` are for kind = \"steps\"".into()));
                }
                if let Some(l) = d.levels {
                    if !(1..=1024).contains(&l) {
                        return Err(invalid("dataset.levels", format!("{l} is outside 1..=1024")));
                    }
                }
                for (k, v) in [("dataset.offset", d.offset), ("dataset.scale", d.scale)] {
                    if v.is_some_and(|v| !v.is_finite()) {
                        return Err(invalid(k, "must be finite".into()));
                    }
                }
            }
        }
        let dims = d.dims();
        if dims.contains(&0) || dims.iter().any(|&n| n > 4096) {
            return Err(invalid("dataset.dims", format!("{dims:?}: each axis must be in 1..=4096")));
        }
        Ok(())
    }

    fn validate_technique(&self) -> Result<(), Invalid> {
        match self.technique {
            Technique::Ios | Technique::Oop => {}
            Technique::Iom => {
                if !(1..=256).contains(&self.iom.steps) {
                    return Err(invalid("iom.steps", format!("{} is outside 1..=256", self.iom.steps)));
                }
                if !(1..=1024).contains(&self.iom.query_every) {
                    return Err(invalid("iom.query_every", format!("{} is outside 1..=1024", self.iom.query_every)));
                }
                if self.precision == BlendPrecision::Rgba8 {
                    return Err(invalid(
                        "precision",
                        "rgba8: IOM ping-pongs between float targets; use rgba16f (the thesis's) or rgba32f".into(),
                    ));
                }
            }
        }
        if self.accel.leaping == Leaping::Distance
            && (self.technique != Technique::Ios || self.classification != Classification::Iso)
        {
            return Err(invalid(
                "accel.leaping",
                format!(
                    "distance leaping is for iso-surfaces ray cast by IOS, not {:?} with {:?}",
                    self.technique, self.classification
                )
                .to_lowercase(),
            ));
        }
        if self.iom.order == IomOrder::BackToFront
            && !matches!(self.classification, Classification::Iso | Classification::MultiIso)
        {
            return Err(invalid(
                "iom.order",
                format!(
                    "back-to-front order within a pass is the thesis's iso-surface variant (Figs 3.37, 3.38), not for {:?}",
                    self.classification
                )
                .to_lowercase(),
            ));
        }
        if self.accel.skipping == Skipping::Tf {
            if self.technique != Technique::Ios {
                return Err(invalid(
                    "accel.skipping",
                    format!("TF skipping is built for IOS ray casting, not {:?}", self.technique).to_lowercase(),
                ));
            }
            if self.classification == Classification::MultiIso && self.multi_iso == MultiIsoLookup::Table {
                return Err(invalid(
                    "accel.skipping",
                    "the nearest-filtered iso tables report crossings a block's range excludes; \
                     use multi_iso = \"exact\" with TF skipping"
                        .into(),
                ));
            }
            if !(2..=64).contains(&self.accel.skip_block) {
                return Err(invalid("accel.skip_block", format!("{} is outside 2..=64", self.accel.skip_block)));
            }
        }
        if self.count_samples && self.technique != Technique::Ios {
            return Err(invalid(
                "count_samples",
                format!("samples per ray are counted by IOS, not {:?}", self.technique).to_lowercase(),
            ));
        }
        if !(2..=2048).contains(&self.preint_size) {
            return Err(invalid("preint_size", format!("{} is outside 2..=2048", self.preint_size)));
        }
        if self.classification == Classification::MultiIso && (self.isos.is_empty() || self.isos.len() > 8) {
            return Err(invalid(
                "isos",
                format!("multi-iso needs 1 to 8 `[[isos]]` entries, found {}", self.isos.len()),
            ));
        }
        for (k, s) in self.isos.iter().enumerate() {
            if !(0.0..=1.0).contains(&s.value) {
                return Err(invalid(&format!("isos[{k}].value"), format!("{} is outside [0, 1]", s.value)));
            }
            if !(0.0..=1.0).contains(&s.opacity) {
                return Err(invalid(&format!("isos[{k}].opacity"), format!("{} is outside [0, 1]", s.opacity)));
            }
            for c in [Some(s.front), s.back].into_iter().flatten() {
                if c.iter().any(|x| !(0.0..=1.0).contains(x)) {
                    return Err(invalid(&format!("isos[{k}]"), format!("{c:?}: colour components must be in [0, 1]")));
                }
            }
        }
        if self.technique == Technique::Ios && self.precision != BlendPrecision::Rgba32f {
            return Err(invalid(
                "precision",
                format!(
                    "{:?}: IOS blends in float32 inside the shader and has no blend-target choice; use \"rgba32f\" (the choice is OOP's)",
                    self.precision
                )
                .to_lowercase(),
            ));
        }
        Ok(())
    }
}
