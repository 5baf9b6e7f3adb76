//! The value rules of the scene model, written once: a scene file ([`super::file`], which adds
//! the file and line) and the host's handle API ([`crate::Volumetrics`]) both refuse a value
//! through these, by the field's path as a scene file spells it (`light.cutoff_deg`,
//! `medium.sigma_a[1]`), with the allowed range and the value given.
//!
//! No paper: the ranges are the representable ones of [`super`] ("Representable ranges") and
//! the shadow map's (a cone of at most 80° fits one perspective map).

use glam::Vec3;

use super::{FogBox, Light, LightKind, Medium, Phase, MAX_COORDINATE, MAX_INTENSITY, MAX_SIGMA};

/// A refused value: the field's path (as a scene file spells it) and what is wrong with it
/// (the allowed range and the value given).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldError {
    /// The field's path, e.g. `light.cutoff_deg` or `medium.bounds.max[1]`.
    pub field: String,
    /// What is wrong, e.g. `must be in [1, 80] degrees (one perspective shadow map), got 89`.
    pub message: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

impl From<FieldError> for crate::Error {
    /// An [`crate::Error::InvalidOption`] naming the field.
    fn from(e: FieldError) -> Self {
        crate::Error::InvalidOption(e.to_string())
    }
}

/// A value checked by a rule, or the refusal.
pub type Checked<T> = std::result::Result<T, FieldError>;

pub(crate) fn refuse<T>(field: &str, message: impl Into<String>) -> Checked<T> {
    Err(FieldError { field: field.into(), message: message.into() })
}

pub(crate) const WHY_COORDINATE: &str = "scene::MAX_COORDINATE: f32 resolves about 0.1 m there";
pub(crate) const WHY_SIGMA: &str = "scene::MAX_SIGMA: a mean free path of 0.1 mm; more overflows σt·distance in f32";
pub(crate) const WHY_INTENSITY: &str = "scene::MAX_INTENSITY: more overflows σs·I0 in f32";
pub(crate) const WHY_IRRADIANCE: &str = "scene::MAX_INTENSITY: more overflows σs·E in f32";

/// Shadow-map sizes accepted (texels per face).
pub const SHADOW_MAP_SIZES: std::ops::RangeInclusive<u32> = 16..=8192;
/// Spot cone half-angles accepted (degrees): one perspective shadow map holds the cone.
pub const CUTOFF_DEG: std::ops::RangeInclusive<f32> = 1.0..=80.0;
/// Henyey–Greenstein asymmetries accepted: `|g| < MAX_HG_G` (the phase peak stays resolvable).
pub const MAX_HG_G: f32 = 0.99;

/// A number for a message: plain for ordinary magnitudes, scientific for extreme ones (`1e30`
/// rather than thirty-one digits).
pub(crate) fn num(v: f32) -> String {
    num64(v as f64)
}
pub(crate) fn num64(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-2..1e4).contains(&a) {
        // Shortest round-trip digits of the f32, so `1e-3` and `3e38` read as written.
        format!("{:e}", v as f32)
    } else {
        format!("{}", v as f32)
    }
}

pub(crate) fn finite(field: &str, v: f32) -> Checked<f32> {
    if v.is_finite() {
        Ok(v)
    } else {
        refuse(field, format!("must be a finite number, got {v}"))
    }
}
/// `v` in `[lo, hi]`; `unit` (with a leading space) and `why` are for the message.
pub(crate) fn range(field: &str, v: f32, lo: f32, hi: f32, unit: &str, why: &str) -> Checked<f32> {
    if finite(field, v)? >= lo && v <= hi {
        Ok(v)
    } else {
        refuse(field, format!("must be in [{}, {}]{unit} ({why}), got {}", num(lo), num(hi), num(v)))
    }
}
/// `v` in `(lo, hi]`.
pub(crate) fn range_above(field: &str, v: f32, lo: f32, hi: f32, unit: &str, why: &str) -> Checked<f32> {
    if finite(field, v)? > lo && v <= hi {
        Ok(v)
    } else {
        refuse(field, format!("must be in ({}, {}]{unit} ({why}), got {}", num(lo), num(hi), num(v)))
    }
}
/// Each component in `[lo, hi]`, named `field[i]`.
pub(crate) fn range3(field: &str, v: [f32; 3], lo: f32, hi: f32, unit: &str, why: &str) -> Checked<Vec3> {
    for (i, c) in v.iter().enumerate() {
        range(&format!("{field}[{i}]"), *c, lo, hi, unit, why)?;
    }
    Ok(Vec3::from(v))
}
/// A world-space point: every coordinate within ±[`MAX_COORDINATE`].
pub(crate) fn point(field: &str, v: [f32; 3]) -> Checked<Vec3> {
    range3(field, v, -MAX_COORDINATE, MAX_COORDINATE, " m", WHY_COORDINATE)
}
pub(crate) fn positive(field: &str, v: f32) -> Checked<f32> {
    if finite(field, v)? > 0.0 {
        Ok(v)
    } else {
        refuse(field, format!("must be > 0, got {v}"))
    }
}
pub(crate) fn range_u32(field: &str, v: u32, lo: u32, hi: u32) -> Checked<u32> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        refuse(field, format!("must be in {lo}..={hi}, got {v}"))
    }
}
/// A direction, normalised. Any finite non-zero vector will do: it is divided by its largest
/// component first, so `[1e30, 0, 0]` does not overflow the length.
pub(crate) fn axis(field: &str, v: [f32; 3]) -> Checked<Vec3> {
    for (i, c) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *c)?;
    }
    let a = Vec3::from(v);
    let m = a.abs().max_element();
    if m < 1e-6 {
        return refuse(field, format!("must be a non-zero vector (some |component| ≥ 1e-6), got {a}"));
    }
    Ok((a / m).normalize())
}

impl Light {
    /// Checks every value against the scene file's rules: a position (point and spot lights)
    /// and a spot target within ±[`MAX_COORDINATE`] m and apart, a cone half-angle in
    /// [`CUTOFF_DEG`], a directional light's direction finite, non-zero and of unit length,
    /// each intensity (irradiance) component in `[0, MAX_INTENSITY]`, a shadow map of
    /// [`SHADOW_MAP_SIZES`] texels. The error names the field (`light.cutoff_deg`,
    /// `light.position[0]`, …) and the allowed range.
    pub fn check(&self) -> Checked<()> {
        self.check_as("light")
    }

    /// [`Self::check`] with the light named `name` in the error's field (`light[2]` gives
    /// `light[2].cutoff_deg`), as a scene file of several lights names them.
    pub fn check_as(&self, name: &str) -> Checked<()> {
        let field = |f: &str| format!("{name}.{f}");
        match &self.kind {
            LightKind::Directional { direction } => {
                axis(&field("direction"), direction.to_array())?;
                // A unit vector within f32 rounding of a normalisation (a few ulps), far
                // above it: the shaders take it as given.
                if (direction.length() - 1.0).abs() > 1e-4 {
                    return refuse(
                        &field("direction"),
                        format!("must be a unit vector (normalise it), got length {}", direction.length()),
                    );
                }
                range3(&field("irradiance"), self.intensity.to_array(), 0.0, MAX_INTENSITY, " W/m²", WHY_IRRADIANCE)?;
            }
            LightKind::Point | LightKind::Spot { .. } => {
                point(&field("position"), self.position.to_array())?;
                if let LightKind::Spot { target, cutoff_deg } = self.kind {
                    point(&field("target"), target.to_array())?;
                    let cutoff = finite(&field("cutoff_deg"), cutoff_deg)?;
                    if !CUTOFF_DEG.contains(&cutoff) {
                        return refuse(
                            &field("cutoff_deg"),
                            format!(
                                "must be in [{}, {}] degrees (one perspective shadow map), got {cutoff}",
                                CUTOFF_DEG.start(),
                                CUTOFF_DEG.end()
                            ),
                        );
                    }
                    if target.distance(self.position) < 1e-6 {
                        return refuse(&field("target"), format!("must differ from {}", field("position")));
                    }
                }
                range3(&field("intensity"), self.intensity.to_array(), 0.0, MAX_INTENSITY, " W/sr", WHY_INTENSITY)?;
            }
        }
        range_u32(&field("shadow_map_size"), self.shadow_map_size, *SHADOW_MAP_SIZES.start(), *SHADOW_MAP_SIZES.end())?;
        Ok(())
    }
}

impl Medium {
    /// Checks every value against the scene file's rules: each `σa` and `σs` component in
    /// `[0, MAX_SIGMA]` 1/m, a Henyey–Greenstein `g` with `|g| <` [`MAX_HG_G`], a fog box whose
    /// corners lie within ±[`MAX_COORDINATE`] m with `max` above `min` on every axis. The
    /// error names the field (`medium.sigma_s[2]`, `medium.bounds.max[1]`, …) and the allowed
    /// range.
    pub fn check(&self) -> Checked<()> {
        range3("medium.sigma_a", self.sigma_a.to_array(), 0.0, MAX_SIGMA, " 1/m", WHY_SIGMA)?;
        range3("medium.sigma_s", self.sigma_s.to_array(), 0.0, MAX_SIGMA, " 1/m", WHY_SIGMA)?;
        if let Phase::HenyeyGreenstein(g) = self.phase {
            let field = "medium.phase.henyey_greenstein";
            let g = finite(field, g)?;
            if g.abs() >= MAX_HG_G {
                return refuse(field, format!("g must be in (-{MAX_HG_G}, {MAX_HG_G}), got {g}"));
            }
        }
        if let Some(FogBox { min, max }) = self.bounds {
            point("medium.bounds.min", min.to_array())?;
            point("medium.bounds.max", max.to_array())?;
            for k in 0..3 {
                if min[k] >= max[k] {
                    return refuse(
                        &format!("medium.bounds.max[{k}]"),
                        format!("must be greater than medium.bounds.min[{k}] = {}, got {}", num(min[k]), num(max[k])),
                    );
                }
            }
        }
        Ok(())
    }
}
