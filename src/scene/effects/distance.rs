//! Distance-field helpers shared by the f64 twins of the effects that segment a field high
//! inside (thesis Sect. 4.3 hypertexture, Sect. 5.4 displacement), the twin of
//! glsl/lib/distance.glsl: the field's central-difference gradient and the projection of a
//! point onto a level surface along it (one Newton step: Eq 4.9's filament root, Eq 5.21's
//! p' = p - N d).

use glam::DVec3;

/// Central-difference step of the field gradient, world units (GLSL DIST_GRADIENT_STEP).
pub const GRADIENT_STEP: f64 = 1.0 / 512.0;

/// The gradient of `field` at p by central differences (scalar per world unit).
pub fn gradient(p: DVec3, field: &dyn Fn(DVec3) -> f64) -> DVec3 {
    let h = GRADIENT_STEP;
    let d = |e: DVec3| field(p + e * h) - field(p - e * h);
    DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z)) / (2.0 * h)
}

/// p (stored scalar s) moved along the field's gradient onto the level surface `level`, the
/// step clamped to one world unit (GLSL dist_project); p itself where the field is flat.
pub fn project(p: DVec3, s: f64, level: f64, field: &dyn Fn(DVec3) -> f64) -> DVec3 {
    let g = gradient(p, field);
    let m = g.length();
    if m < 1e-6 {
        return p;
    }
    p + g / m * ((level - s) / m).clamp(-1.0, 1.0)
}

/// The outward normal of an effect's density high inside: minus its central differences at
/// p (step GRADIENT_STEP), normalised; None where they vanish (twin of DIST_DENSITY_NORMAL).
pub fn density_normal(p: DVec3, density: &dyn Fn(DVec3) -> f64) -> Option<DVec3> {
    let h = GRADIENT_STEP;
    let d = |e: DVec3| density(p + e * h) - density(p - e * h);
    let g = DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z));
    (g.length() > 1e-9).then(|| -g.normalize())
}

/// The check both distance-field effects make of their radii: the field is high inside, so
/// the surface's value `r_i` (named `surface` in the message) is at least `r_o`.
pub fn check_radii(v: &super::Values, surface: &str) -> Result<(), (&'static str, String)> {
    let (ri, ro) = (v.float("r_i"), v.float("r_o"));
    if ri < ro {
        return Err((
            "r_i",
            format!(
                "r_i = {ri} is below r_o = {ro}: the field is high inside, so the {surface}'s value is the larger \
                 (on a positive-outside distance field set dataset.invert = true), or swap them"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_lands_on_a_linear_field_and_a_sphere() {
        // A linear field: the Newton step is exact.
        let lin = |q: DVec3| 0.5 - 0.25 * q.x;
        let p = project(DVec3::new(0.2, 0.1, -0.3), lin(DVec3::new(0.2, 0.1, -0.3)), 0.45, &lin);
        assert!((lin(p) - 0.45).abs() < 1e-12, "{p}");
        // A distance field high inside: the projection is radial.
        let sphere = |q: DVec3| 1.0 - q.length();
        let q = DVec3::new(0.3, 0.4, 0.0);
        let p = project(q, sphere(q), 0.6, &sphere);
        assert!((p.length() - 0.4).abs() < 1e-5 && p.normalize().dot(q.normalize()) > 1.0 - 1e-9, "{p}");
        // Flat: unchanged.
        assert_eq!(project(q, 0.3, 0.6, &|_| 0.3), q);
    }
}
