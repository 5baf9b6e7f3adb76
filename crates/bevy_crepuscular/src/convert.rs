//! Bevy's components to crepuscular's values: meshes, lights, the fog volume as our medium, and
//! the units between them. Pure functions, no GPU and no ECS, so each rule is unit-tested.
//!
//! Units (the crate guide, "Units"): Bevy's HDR target holds luminance × exposure. We pass
//! Bevy's photometric numbers, times the camera's exposure, in our radiometric slots — a point
//! or spot light's `intensity` lumens as `Φ/(4π)` (candela, Bevy's own divisor for both) for our
//! W/sr, a directional light's `illuminance` lux for our W/m² — so our `Lsctr` comes out in the
//! target's units and adds to Bevy's shading. For a 555 nm source the radiometric values are
//! these divided by 683 lm/W; the factor is common to light and output and never appears here.

use bevy::color::Color;
use bevy::light::{DirectionalLight, FogVolume, PointLight, SpotLight};
use bevy::math::{Mat4, Vec3};
use bevy::mesh::{Indices, Mesh, PrimitiveTopology, VertexAttributeValues};
use bevy::transform::components::GlobalTransform;
use crepuscular::scene::rules::{CUTOFF_DEG, MAX_HG_G, SHADOW_MAP_SIZES};
use crepuscular::scene::{FogBox, Light, LightKind, Medium, Phase};

/// Linear RGB of a Bevy colour (any colour space), alpha dropped.
pub fn linear_rgb(color: Color) -> Vec3 {
    let c = color.to_linear();
    Vec3::new(c.red, c.green, c.blue)
}

/// What every light of one camera's frame is multiplied by: the camera's exposure and the fog
/// volume's tint (`fog_color · light_tint · light_intensity`, which colours Bevy's in-scattering
/// but not its extinction, as it colours ours).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightScale {
    /// The camera's exposure, `2^(−ev100)/1.2` (Bevy's `Exposure::exposure`).
    pub exposure: f32,
    /// The fog volume's tint, linear RGB.
    pub tint: Vec3,
}

impl LightScale {
    fn of(&self, color: Color, amount: f32) -> Vec3 {
        linear_rgb(color) * amount * self.exposure * self.tint
    }
}

/// A shadow-map size Bevy allows (any `usize`) clamped to ours (16–8192 texels).
pub fn shadow_map_size(size: usize) -> u32 {
    (size.min(u32::MAX as usize) as u32).clamp(*SHADOW_MAP_SIZES.start(), *SHADOW_MAP_SIZES.end())
}

/// A point light: `I = colour · intensity/(4π) · exposure · tint` at its position.
pub fn point_light(light: &PointLight, at: &GlobalTransform, scale: LightScale, map_size: usize) -> Light {
    Light {
        kind: LightKind::Point,
        position: at.translation(),
        intensity: scale.of(light.color, light.intensity / (4.0 * std::f32::consts::PI)),
        shadow_map_size: shadow_map_size(map_size),
        volumetric: true,
    }
}

/// A spot light, with a warning when its cone had to be clamped. Ours is a hard cone at Bevy's
/// `outer_angle` (Bevy fades from `inner_angle` to it), limited to our 1–80° (one perspective
/// shadow map); intensity as [`point_light`] (Bevy divides a spot's lumens by 4π too).
pub fn spot_light(
    light: &SpotLight,
    at: &GlobalTransform,
    scale: LightScale,
    map_size: usize,
) -> (Light, Option<String>) {
    let wanted = light.outer_angle.to_degrees();
    let cutoff_deg = wanted.clamp(*CUTOFF_DEG.start(), *CUTOFF_DEG.end());
    let warning = (cutoff_deg != wanted || !wanted.is_finite()).then(|| {
        format!(
            "its outer angle {wanted:.1}° is outside the {}–{}° a spot light's one shadow map covers: {cutoff_deg:.1}° used",
            CUTOFF_DEG.start(),
            CUTOFF_DEG.end()
        )
    });
    let position = at.translation();
    let light = Light {
        kind: LightKind::Spot { target: position + at.forward().as_vec3(), cutoff_deg: cutoff_deg.max(1.0) },
        position,
        intensity: scale.of(light.color, light.intensity / (4.0 * std::f32::consts::PI)),
        shadow_map_size: shadow_map_size(map_size),
        volumetric: true,
    };
    (light, warning)
}

/// A directional light: irradiance `E = colour · illuminance · exposure · tint` along its
/// transform's forward (−Z).
pub fn directional_light(light: &DirectionalLight, at: &GlobalTransform, scale: LightScale, map_size: usize) -> Light {
    Light {
        kind: LightKind::Directional { direction: at.forward().as_vec3() },
        position: Vec3::ZERO,
        intensity: scale.of(light.color, light.illuminance),
        shadow_map_size: shadow_map_size(map_size),
        volumetric: true,
    }
}

/// The medium of a fog volume, its light tint, and warnings for what we cannot follow.
///
/// `σa = absorption · density_factor`, `σs = scattering · density_factor` (grey, per metre),
/// Henyey–Greenstein with Bevy's `scattering_asymmetry` (same sign: positive scatters forward;
/// clamped inside ±0.99), confined to the world box of the volume's unit cube
/// `GlobalTransform · [−½, ½]³` — exact when the volume is not rotated (our fog box is
/// axis-aligned: a rotated one is replaced by its bounding box, with a warning). A density
/// texture is not supported: the uniform density is used, with a warning.
pub fn fog_volume(fog: &FogVolume, at: &GlobalTransform) -> (Medium, Vec3, Vec<String>) {
    let mut warnings = Vec::new();
    let world_from_fog = at.to_matrix();
    let bounds = unit_cube_bounds(world_from_fog);
    if !axis_aligned(world_from_fog) {
        warnings.push("it is rotated; the fog box is axis-aligned, so its world bounding box is used".to_string());
    }
    if fog.density_texture.is_some() {
        warnings.push("density textures are not supported: its uniform density_factor is used".to_string());
    }
    let density = fog.density_factor.max(0.0);
    let g = fog.scattering_asymmetry;
    let limit = MAX_HG_G - 1e-3;
    let clamped = g.clamp(-limit, limit);
    if clamped != g || !g.is_finite() {
        warnings.push(format!("its scattering_asymmetry {g} is outside ±{limit}: {clamped} used"));
    }
    let medium = Medium {
        sigma_a: Vec3::splat(fog.absorption.max(0.0) * density),
        sigma_s: Vec3::splat(fog.scattering.max(0.0) * density),
        phase: if clamped == 0.0 {
            Phase::Isotropic
        } else {
            Phase::HenyeyGreenstein(if clamped.is_finite() { clamped } else { 0.0 })
        },
        bounds: Some(bounds),
    };
    let tint = linear_rgb(fog.fog_color) * linear_rgb(fog.light_tint) * fog.light_intensity;
    (medium, tint, warnings)
}

/// The world-space bounding box of the unit cube `[−½, ½]³` under `world_from_local`.
pub fn unit_cube_bounds(world_from_local: Mat4) -> FogBox {
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for i in 0..8 {
        let corner = Vec3::new(
            if i & 1 == 0 { -0.5 } else { 0.5 },
            if i & 2 == 0 { -0.5 } else { 0.5 },
            if i & 4 == 0 { -0.5 } else { 0.5 },
        );
        let p = world_from_local.transform_point3(corner);
        min = min.min(p);
        max = max.max(p);
    }
    FogBox { min, max }
}

/// Whether `m`'s linear part maps the axes onto the axes (a scale and axis permutations, no
/// other rotation), so a box stays a box.
fn axis_aligned(m: Mat4) -> bool {
    [m.x_axis, m.y_axis, m.z_axis].iter().all(|c| {
        let c = c.truncate().abs();
        let big = c.max_element();
        // Off-axis parts below a millionth of the axis part: float noise of a composed
        // transform, not a rotation anyone meant.
        (c.x + c.y + c.z - big) <= big * 1e-6
    })
}

/// A Bevy mesh as ours: positions (`Float32x3`) and triangles (its indices, or the vertices in
/// order when it has none). Refused with the reason: a topology other than a triangle list,
/// positions missing or not `Float32x3`, data already moved to the render world (a mesh whose
/// `asset_usage` lacks `MAIN_WORLD`).
pub fn mesh(mesh: &Mesh) -> Result<crepuscular::scene::Mesh, String> {
    if mesh.primitive_topology() != PrimitiveTopology::TriangleList {
        return Err(format!("its topology is {:?}; only triangle lists cast shadows", mesh.primitive_topology()));
    }
    let positions = match mesh.try_attribute(Mesh::ATTRIBUTE_POSITION) {
        Ok(VertexAttributeValues::Float32x3(p)) => p.iter().map(|p| Vec3::from_array(*p)).collect::<Vec<_>>(),
        Ok(other) => return Err(format!("its positions are {:?}, not Float32x3", other.enum_variant_name())),
        Err(e) => return Err(format!("its positions cannot be read ({e}): keep RenderAssetUsages::MAIN_WORLD on meshes that cast volumetric shadows")),
    };
    let indices: Vec<u32> = match mesh.try_indices_option() {
        Ok(Some(Indices::U16(i))) => i.iter().map(|&i| i as u32).collect(),
        Ok(Some(Indices::U32(i))) => i.clone(),
        Ok(None) => (0..positions.len() as u32).collect(),
        Err(e) => return Err(format!("its indices cannot be read ({e})")),
    };
    let triangles = indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    Ok(crepuscular::scene::Mesh { positions, triangles })
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::asset::RenderAssetUsages;
    use bevy::math::{primitives::Cuboid, Quat};
    use bevy::transform::components::Transform;

    const UNIT: LightScale = LightScale { exposure: 1.0, tint: Vec3::ONE };

    #[test]
    fn a_point_light_is_its_lumens_over_four_pi_times_exposure_and_tint() {
        let light = PointLight { intensity: 4000.0, color: Color::WHITE, ..Default::default() };
        let at = GlobalTransform::from(Transform::from_xyz(1.0, 2.0, 3.0));
        let scale = LightScale { exposure: 0.5, tint: Vec3::new(1.0, 0.5, 0.25) };
        let ours = point_light(&light, &at, scale, 1024);
        let i = 4000.0 / (4.0 * std::f32::consts::PI) * 0.5;
        // f32 products of the same factors in another order: a few ulps.
        assert!((ours.intensity - Vec3::new(i, i * 0.5, i * 0.25)).abs().max_element() < i * 1e-6);
        assert_eq!(ours.position, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(ours.kind, LightKind::Point);
        assert_eq!(ours.shadow_map_size, 1024);
    }

    #[test]
    fn a_spot_light_points_along_its_forward_with_its_outer_angle() {
        let light = SpotLight { outer_angle: 30f32.to_radians(), inner_angle: 0.0, ..Default::default() };
        let at = GlobalTransform::from(Transform::from_xyz(0.0, 5.0, 0.0).looking_at(Vec3::ZERO, Vec3::Z));
        let (ours, warning) = spot_light(&light, &at, UNIT, 2048);
        assert!(warning.is_none());
        let LightKind::Spot { target, cutoff_deg } = ours.kind else { panic!("not a spot") };
        assert!((cutoff_deg - 30.0).abs() < 1e-4);
        assert!((target - Vec3::new(0.0, 4.0, 0.0)).length() < 1e-5, "{target}");
        // Bevy's default outer angle is π/4: inside our range. A wide one is clamped, said so.
        let wide = SpotLight { outer_angle: 85f32.to_radians(), ..Default::default() };
        let (ours, warning) = spot_light(&wide, &at, UNIT, 2048);
        let LightKind::Spot { cutoff_deg, .. } = ours.kind else { panic!("not a spot") };
        assert_eq!(cutoff_deg, 80.0);
        assert!(warning.expect("clamped").contains("85.0°"));
    }

    #[test]
    fn a_directional_light_is_its_lux_along_forward() {
        let light = DirectionalLight { illuminance: 10_000.0, ..Default::default() };
        let at = GlobalTransform::from(Transform::default().looking_to(Vec3::new(0.0, -1.0, 0.0), Vec3::Z));
        let ours = directional_light(&light, &at, LightScale { exposure: 1e-3, tint: Vec3::ONE }, 4096);
        let LightKind::Directional { direction } = ours.kind else { panic!("not directional") };
        assert!((direction - Vec3::NEG_Y).length() < 1e-6);
        assert!((ours.intensity - Vec3::splat(10.0)).abs().max_element() < 1e-4);
    }

    #[test]
    fn a_fog_volume_is_a_box_with_its_coefficients() {
        let fog = FogVolume {
            density_factor: 0.5,
            absorption: 0.2,
            scattering: 0.6,
            scattering_asymmetry: 0.3,
            ..Default::default()
        };
        let at = GlobalTransform::from(Transform::from_xyz(1.0, 0.0, 0.0).with_scale(Vec3::new(4.0, 2.0, 6.0)));
        let (medium, tint, warnings) = fog_volume(&fog, &at);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(medium.sigma_a, Vec3::splat(0.1));
        assert_eq!(medium.sigma_s, Vec3::splat(0.3));
        assert_eq!(medium.phase, Phase::HenyeyGreenstein(0.3));
        assert_eq!(medium.bounds, Some(FogBox { min: Vec3::new(-1.0, -1.0, -3.0), max: Vec3::new(3.0, 1.0, 3.0) }));
        assert_eq!(tint, Vec3::ONE);
        // Rotated: its bounding box, said so.
        let turned = GlobalTransform::from(Transform::from_rotation(Quat::from_rotation_y(0.3)));
        let (_, _, warnings) = fog_volume(&fog, &turned);
        assert!(warnings.iter().any(|w| w.contains("rotated")), "{warnings:?}");
        // A quarter turn is still a box.
        let quarter =
            GlobalTransform::from(Transform::from_rotation(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2)));
        let (_, _, warnings) = fog_volume(&fog, &quarter);
        assert!(warnings.is_empty(), "{warnings:?}");
    }

    #[test]
    fn a_cuboid_mesh_converts_to_twelve_triangles_that_weld_to_eight_vertices() {
        let bevy_mesh = Mesh::from(Cuboid::new(1.0, 2.0, 3.0));
        let mut ours = mesh(&bevy_mesh).expect("a triangle list");
        assert_eq!(ours.triangles.len(), 12);
        ours.weld();
        assert_eq!(ours.positions.len(), 8);
        assert_eq!(ours.bounds(), (Vec3::new(-0.5, -1.0, -1.5), Vec3::new(0.5, 1.0, 1.5)));
        let lines = Mesh::new(PrimitiveTopology::LineList, RenderAssetUsages::default());
        assert!(mesh(&lines).unwrap_err().contains("LineList"));
    }
}
