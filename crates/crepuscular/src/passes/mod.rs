//! The GPU passes, one module each, in frame order (see [`crate::renderer`] for the sequence):
//!
//! 1. [`shadow_map`]: depth of the shadow casters from the light (spot: one perspective map;
//!    point: six 90° faces).
//! 2. [`surface`]: per pixel the distance `ds` to the visible surface and its direct light `Ls`.
//! 3. [`shadow_volumes`] (hybrid only): front-most and back-most shadow-polygon distances.
//! 4. [`scatter`]: in-scattered radiance `Lsctr` (Eq. 1), naive (ray marching `[0, ds]`) or
//!    hybrid (analytically outside the shadow polygons, marching between them); at full or
//!    reduced resolution, then [`upsample`]d.
//! 5. [`composite`]: `Ls·e^{−σt·ds} + Lsctr`, tone mapping, sRGB encoding.
//!
//! Shared pieces: [`frame`] (the per-frame uniform and its bind group, used by every pass after
//! the shadow map) and [`geometry`] (the scene's meshes and per-object uniforms on the GPU).
//! Each pass's WGSL lives in `src/shaders/`, with `common.wgsl` prepended by [`shader_source`].

pub mod composite;
pub mod compute;
pub mod frame;
pub mod geometry;
pub mod masked_fragment;
pub mod scatter;
pub mod shadow_map;
pub mod shadow_volumes;
pub mod surface;
pub mod temporal_mask;
pub mod thesis_mask;
pub mod upsample;

/// WGSL shared by all passes after the shadow map (frame uniform, visibility, phase, jitter).
pub const COMMON_WGSL: &str = include_str!("../shaders/common.wgsl");

/// Every shader of the crate: `(name, full source)`, for the naga validation test and for
/// building pipelines.
pub fn all_shaders() -> Vec<(&'static str, String)> {
    vec![
        ("shadow_map", include_str!("../shaders/shadow_map.wgsl").to_string()),
        ("surface", shader_source(include_str!("../shaders/surface.wgsl"))),
        ("scatter naive", scatter::source(&[])),
        ("shadow_volumes", shader_source(&shader_variant(include_str!("../shaders/shadow_volumes.wgsl"), &[]))),
        (
            "shadow_volumes (CLASSIFY)",
            shader_source(&shader_variant(include_str!("../shaders/shadow_volumes.wgsl"), &["CLASSIFY"])),
        ),
        ("scatter (HYBRID)", scatter::source(&["HYBRID"])),
        ("scatter (HYBRID, TILED)", scatter::source(&["HYBRID", "TILED"])),
        ("scatter (HYBRID, FRAGMENT)", scatter::source(&["HYBRID", "FRAGMENT"])),
        ("stencil_mask", shader_source(include_str!("../shaders/stencil_mask.wgsl"))),
        ("scatter (TILED)", scatter::source(&["TILED"])),
        (
            "temporal_mask (ALL)",
            shader_source(&shader_variant(include_str!("../shaders/temporal_mask.wgsl"), &["ALL"])),
        ),
        ("temporal_mask (EXACT, COARSE)", temporal_mask::exact_source(false, temporal_mask::Precision::Coarse)),
        ("temporal_mask (EXACT, RUNS)", temporal_mask::exact_source(false, temporal_mask::Precision::Runs)),
        ("temporal_mask (EXACT, FINE)", temporal_mask::exact_source(false, temporal_mask::Precision::Fine)),
        ("temporal_mask (EXACT, HYBRID, COARSE)", temporal_mask::exact_source(true, temporal_mask::Precision::Coarse)),
        ("temporal_mask (EXACT, HYBRID, RUNS)", temporal_mask::exact_source(true, temporal_mask::Precision::Runs)),
        ("temporal_mask (EXACT, HYBRID, FINE)", temporal_mask::exact_source(true, temporal_mask::Precision::Fine)),
        ("shadow_diff", include_str!("../shaders/shadow_diff.wgsl").to_string()),
        ("thesis_mask objects", shader_source(thesis_mask::OBJECT_WGSL)),
        (
            "temporal_mask (THESIS)",
            shader_source(&shader_variant(include_str!("../shaders/temporal_mask.wgsl"), &["THESIS"])),
        ),
        ("upsample", shader_source(include_str!("../shaders/upsample.wgsl"))),
        ("composite", shader_source(include_str!("../shaders/composite.wgsl"))),
    ]
}

/// Selects a variant of `source`: lines between `#ifdef NAME` (`#ifndef NAME`) and its
/// `#else`/`#endif` are kept when `NAME` is (is not) in `defines`, the `#else` part otherwise;
/// blocks nest.
pub fn shader_variant(source: &str, defines: &[&str]) -> String {
    let mut out = String::with_capacity(source.len());
    // Per open block: (this block's condition, whether the enclosing text is kept).
    let mut stack: Vec<(bool, bool)> = Vec::new();
    let mut keep = true;
    for line in source.lines() {
        let t = line.trim();
        let condition = match (t.strip_prefix("#ifdef "), t.strip_prefix("#ifndef ")) {
            (Some(name), _) => Some(defines.contains(&name.trim())),
            (_, Some(name)) => Some(!defines.contains(&name.trim())),
            _ => None,
        };
        if let Some(on) = condition {
            stack.push((on, keep));
            keep = keep && on;
        } else if t == "#else" {
            if let Some(&(on, outer)) = stack.last() {
                keep = outer && !on;
            }
        } else if t == "#endif" {
            if let Some((_, outer)) = stack.pop() {
                keep = outer;
            }
        } else if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// WGSL of how a ray is integrated (`ray_plan.wgsl`), part of the prelude.
pub const RAY_PLAN_WGSL: &str = include_str!("../shaders/ray_plan.wgsl");

/// A pass's WGSL with the common prelude prepended.
pub fn shader_source(pass: &str) -> String {
    format!("{COMMON_WGSL}\n{RAY_PLAN_WGSL}\n{pass}")
}

/// Creates a shader module from WGSL source.
pub(crate) fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn variants_keep_the_right_branch() {
        let src = "a\n#ifdef X\nb\n#else\nc\n#endif\nd\n";
        assert_eq!(super::shader_variant(src, &["X"]), "a\nb\nd\n");
        assert_eq!(super::shader_variant(src, &[]), "a\nc\nd\n");
        let nested = "#ifdef A\na\n#ifdef B\nb\n#else\nc\n#endif\n#else\nd\n#endif\n";
        assert_eq!(super::shader_variant(nested, &["A", "B"]), "a\nb\n");
        assert_eq!(super::shader_variant(nested, &["A"]), "a\nc\n");
        assert_eq!(super::shader_variant(nested, &["B"]), "d\n");
    }

    /// Every shader parses and validates with naga, without a GPU.
    #[test]
    fn shaders_validate_with_naga() {
        for (name, src) in super::all_shaders() {
            let module =
                naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        }
    }
}
