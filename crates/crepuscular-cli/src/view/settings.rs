//! The settings panel's values: render options and the scene values the panel overrides
//! (medium, light, exposure, march step), and how they turn into what the renderer takes.
//!
//! No paper: command-line plumbing.

use crepuscular::renderer::{Base, MaskedPass, Method, RenderOptions};
use crepuscular::scene::{LightKind, Phase, Scene};
use crepuscular::{MaskKind, Precision, Reuse, ScatterScale, ShadowFilter};
use glam::Vec3;

/// Render options chosen in the panel (a change rebuilds the renderer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub method: Method,
    /// The adaptive method's base.
    pub base: Base,
    pub mask: MaskKind,
    /// `None`: never a periodic full recompute.
    pub reuse: Option<u32>,
    pub scatter_scale: u32,
    pub precision: Option<Precision>,
    pub masked_pass: MaskedPass,
    pub fallback: f64,
    /// The peers' knobs (command line only; the panel leaves them as given).
    pub raymarch_steps: u32,
    pub froxel: crepuscular::FroxelOptions,
    /// The in-scattering's shadow-map filter; `None`: the method's own.
    pub shadow_filter: Option<ShadowFilter>,
    /// GPU memory budget (bytes; command line only).
    pub memory_budget: u64,
    /// Surface samples per pixel side (`Renderer::with_antialias`; 1: off).
    pub antialias: u32,
}

impl Options {
    /// The panel's values for `options` at `antialias` samples per pixel side (the quality
    /// settings are scene values here).
    pub fn of(options: &RenderOptions, antialias: u32) -> Self {
        Self {
            method: options.method,
            base: options.base,
            mask: options.mask,
            reuse: options.reuse.frames(),
            scatter_scale: options.scatter_scale.divisor(),
            precision: options.precision,
            masked_pass: options.masked_pass,
            fallback: options.fallback_coverage,
            raymarch_steps: options.raymarch_steps,
            froxel: options.froxel,
            shadow_filter: options.shadow_filter,
            memory_budget: options.memory_budget,
            antialias,
        }
    }

    pub fn render_options(&self, size: [u32; 2]) -> RenderOptions {
        RenderOptions {
            size,
            method: self.method,
            base: self.base,
            // `check` rejects any other scale and a reuse of 0 before options are built.
            scatter_scale: ScatterScale::from_divisor(self.scatter_scale).unwrap_or_default(),
            mask: self.mask,
            reuse: self.reuse.map_or(Reuse::Never, |n| Reuse::every(n).unwrap_or(Reuse::ALWAYS)),
            fallback_coverage: self.fallback,
            precision: self.precision,
            masked_pass: self.masked_pass,
            // The panel's march step is a scene value (SceneValues), applied to the scene.
            march_step: None,
            max_samples: None,
            raymarch_steps: self.raymarch_steps,
            froxel: self.froxel,
            shadow_filter: self.shadow_filter,
            memory_budget: self.memory_budget,
            cull_lights: true,
        }
    }

    /// What is wrong with these options, before the renderer is asked (it checks too).
    pub fn check(&self) -> Result<(), String> {
        if ![1, 2, 4].contains(&self.scatter_scale) {
            return Err(format!("scatter scale must be 1, 2 or 4, not {}", self.scatter_scale));
        }
        if self.reuse == Some(0) {
            return Err("the reused frame number must be at least 1".into());
        }
        if !(1..=crepuscular::renderer::MAX_ANTIALIAS).contains(&self.antialias) {
            return Err(format!(
                "anti-aliasing must be 1 to {} samples per pixel side, not {}",
                crepuscular::renderer::MAX_ANTIALIAS,
                self.antialias
            ));
        }
        if !(0.0..=2.0).contains(&self.fallback) {
            return Err(format!("the fallback coverage must be in [0, 2], not {}", self.fallback));
        }
        Ok(())
    }
}

/// Scene values the panel overrides; set from the scene when it is (re)loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneValues {
    pub sigma_a: Vec3,
    pub sigma_s: Vec3,
    /// Henyey–Greenstein asymmetry; `None` while the scene's isotropic phase is untouched.
    pub phase_g: Option<f32>,
    /// Every light of the scene, in its order.
    pub lights: Vec<LightValues>,
    /// The light the panel edits.
    pub selected: usize,
    pub exposure: f32,
    pub march_step: f32,
}

/// One light's values the panel overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct LightValues {
    pub intensity: Vec3,
    pub position: Vec3,
    /// Cone half-angle of a spot light.
    pub cone_deg: Option<f32>,
    /// A directional light: `intensity` is its irradiance (W/m²) and `position` unused.
    pub directional: bool,
    /// Whether it scatters in the medium.
    pub volumetric: bool,
}

impl LightValues {
    /// The panel's name of light `i` (its kind).
    pub fn label(&self, i: usize) -> String {
        let kind = match (self.directional, self.cone_deg) {
            (true, _) => "sun",
            (false, Some(_)) => "spot",
            (false, None) => "point",
        };
        format!("light {i} ({kind}{})", if self.volumetric { "" } else { ", surfaces only" })
    }
}

/// Smallest march step the panel allows (m): finer steps make a frame take seconds.
pub const MIN_MARCH_STEP: f32 = 0.005;

/// Largest march step the panel allows (m).
pub const MAX_MARCH_STEP: f32 = 10.0;

/// A script's `set exposure X`: refused outside the range a scene file accepts (0 or less
/// used to be clamped to 1e-6 silently: a black view).
pub fn check_exposure(x: f32) -> Result<(), String> {
    use crepuscular::scene::{MAX_EXPOSURE, MIN_EXPOSURE};
    if !(MIN_EXPOSURE..=MAX_EXPOSURE).contains(&x) {
        return Err(format!("exposure must be in [{MIN_EXPOSURE:e}, {MAX_EXPOSURE:e}], not {x}"));
    }
    Ok(())
}

/// A script's `set march-step M`: refused outside the panel's range (used to be clamped
/// silently).
pub fn check_march_step(m: f32) -> Result<(), String> {
    if !(MIN_MARCH_STEP..=MAX_MARCH_STEP).contains(&m) {
        return Err(format!("march step must be in [{MIN_MARCH_STEP}, {MAX_MARCH_STEP}] m, not {m}"));
    }
    Ok(())
}

impl SceneValues {
    pub fn of(scene: &Scene) -> Self {
        Self {
            sigma_a: scene.medium.sigma_a,
            sigma_s: scene.medium.sigma_s,
            phase_g: match scene.medium.phase {
                Phase::Isotropic => None,
                Phase::HenyeyGreenstein(g) => Some(g),
            },
            lights: scene
                .lights
                .iter()
                .map(|l| LightValues {
                    intensity: l.light.intensity,
                    position: l.light.position,
                    cone_deg: match l.light.kind {
                        LightKind::Spot { cutoff_deg, .. } => Some(cutoff_deg),
                        LightKind::Point | LightKind::Directional { .. } => None,
                    },
                    directional: matches!(l.light.kind, LightKind::Directional { .. }),
                    volumetric: l.light.volumetric,
                })
                .collect(),
            selected: 0,
            exposure: scene.render.exposure,
            march_step: scene.render.march_step,
        }
    }

    /// `base` with these values, clamped to the ranges a scene file accepts (so that no
    /// setting can make the renderer produce NaN).
    pub fn apply(&self, base: &Scene) -> Scene {
        use crepuscular::scene::{MAX_COORDINATE, MAX_EXPOSURE, MAX_INTENSITY, MAX_SIGMA, MIN_EXPOSURE};
        let mut s = base.clone();
        let sigma = |v: Vec3| v.clamp(Vec3::ZERO, Vec3::splat(MAX_SIGMA));
        s.medium.sigma_a = sigma(self.sigma_a);
        s.medium.sigma_s = sigma(self.sigma_s);
        if let Some(g) = self.phase_g {
            s.medium.phase = Phase::HenyeyGreenstein(g.clamp(-0.99, 0.99));
        }
        for ((light, v), old) in s.lights.iter_mut().zip(&self.lights).zip(&base.lights) {
            let light = &mut light.light;
            light.intensity = v.intensity.clamp(Vec3::ZERO, Vec3::splat(MAX_INTENSITY));
            light.position = v.position.clamp(Vec3::splat(-MAX_COORDINATE), Vec3::splat(MAX_COORDINATE));
            light.volumetric = v.volumetric;
            if let (LightKind::Spot { cutoff_deg, target }, Some(c)) = (&mut light.kind, v.cone_deg) {
                *cutoff_deg = c.clamp(1.0, 80.0);
                // A spot light on its own target has no axis: keep the old position then.
                if (*target - light.position).length() < 1e-4 {
                    light.position = old.light.position;
                }
            }
        }
        s.render.exposure = self.exposure.clamp(MIN_EXPOSURE, MAX_EXPOSURE);
        s.render.march_step = self.march_step.clamp(MIN_MARCH_STEP, MAX_MARCH_STEP);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        crepuscular::scene::builtin::resolve_scene("dragon").unwrap()
    }

    #[test]
    fn untouched_values_give_the_scene_back() {
        let s = scene();
        let applied = SceneValues::of(&s).apply(&s);
        assert_eq!(applied.medium, s.medium);
        assert_eq!(applied.lights[0].light, s.lights[0].light);
        assert_eq!(applied.render, s.render);
    }

    #[test]
    fn values_are_clamped_to_what_a_scene_file_accepts() {
        let s = scene();
        let mut v = SceneValues::of(&s);
        v.sigma_s = Vec3::new(-1.0, 1e30, 0.1);
        v.phase_g = Some(1.5);
        v.exposure = 0.0;
        v.march_step = 0.0;
        v.lights[0].cone_deg = Some(120.0);
        let a = v.apply(&s);
        assert_eq!(a.medium.sigma_s, Vec3::new(0.0, crepuscular::scene::MAX_SIGMA, 0.1));
        assert_eq!(a.medium.phase, Phase::HenyeyGreenstein(0.99));
        assert!(a.render.exposure > 0.0 && a.render.march_step >= MIN_MARCH_STEP);
        assert!(matches!(a.lights[0].light.kind, LightKind::Spot { cutoff_deg, .. } if cutoff_deg == 80.0));
    }

    #[test]
    fn out_of_range_exposure_and_march_step_are_named() {
        assert_eq!(check_exposure(0.0).unwrap_err(), "exposure must be in [1e-6, 1e6], not 0");
        assert!(check_exposure(-1.0).unwrap_err().ends_with("not -1"));
        assert!(check_exposure(1e-6).is_ok() && check_exposure(1e6).is_ok() && check_exposure(2e6).is_err());
        assert_eq!(check_march_step(0.0).unwrap_err(), "march step must be in [0.005, 10] m, not 0");
        assert!(check_march_step(0.005).is_ok() && check_march_step(10.5).is_err());
    }

    #[test]
    fn impossible_options_are_named() {
        let o = Options {
            method: Method::Adaptive,
            base: Base::Hybrid,
            mask: MaskKind::Exact,
            reuse: Some(0),
            scatter_scale: 3,
            precision: None,
            masked_pass: MaskedPass::Tiles,
            fallback: 0.85,
            raymarch_steps: 64,
            froxel: crepuscular::FroxelOptions::default(),
            shadow_filter: None,
            memory_budget: crepuscular::DEFAULT_MEMORY_BUDGET,
            antialias: 1,
        };
        assert!(o.check().unwrap_err().contains("scatter scale"));
        assert!(Options { scatter_scale: 2, ..o }.check().unwrap_err().contains("at least 1"));
        assert!(Options { scatter_scale: 2, reuse: None, ..o }.check().is_ok());
    }
}
