//! The GPU passes, one module each, in frame order (see `core.rs` for the sequence); each
//! module is named after the profiler scope it records. All but [`surface`], [`antialias`] and
//! [`composite`] are the core's; those three are the harness's ([`crate::renderer`]), which a host never builds:
//!
//! 1. [`shadow_map`]: depth of the shadow casters from the light (spot: one perspective map;
//!    point: six 90° faces).
//! 2. [`surface`] (the harness's): per pixel the distance `ds` to the visible surface and its
//!    direct light `Ls`, into the core's [`surface_targets`]; on a host's frame [`host`]
//!    reconstructs `ds` from the host's depth instead (a multisampled one made single-sampled
//!    by [`depth_resolve`] first).
//! 3. [`silhouettes`] and [`shadow_volumes`] (hybrid only): the casters' silhouette edges, then
//!    the front-most and back-most shadow-polygon distances (Wyman & Ramsey 2008).
//! 4. (adaptive only) [`changed_texels`] (and over analytic [`hierarchy_changes`]) and
//!    [`temporal_mask`] ("mask"): which pixels must be
//!    recomputed, as a tile list (the thesis's mask rasterised by [`thesis_mask`]); with
//!    `--masked-pass stencil`, [`stencil`] writes them into a stencil.
//! 5. [`scatter`]: in-scattered radiance `Lsctr` (Eq. 1), naive (ray marching `[0, ds]`),
//!    hybrid (analytically outside the shadow polygons, marching between them) or
//!    [`analytic`] (exact over the shadow map, skipping texels with the [`depth_bounds`]
//!    hierarchy built after the shadow map), over every pixel, the tile list or the stencil;
//!    at full or reduced resolution, then [`upsample`]d; or the engines' froxel grid
//!    ([`froxel`]: inject, integrate, look up) into the same target.
//! 6. [`antialias`] (the harness's, when it antialiases): the surface pass at k×k samples per
//!    pixel (after step 2), then the in-scattering over each depth edge's pixel area as a
//!    correction to the centre's `Lsctr`, per light.
//! 7. [`composite`] (the harness's): `Ls·e^{−σt·ds} + Lsctr`, tone mapping, sRGB encoding; on a
//!    host's frame [`host`] blends `colour·e^{−σt·ds} + Lsctr` into the host's target instead.
//!
//! Shared pieces: [`frame`] (the per-frame uniform and its bind group, used by every pass after
//! the shadow map, and the ping-pong pairs of the targets with history), [`geometry`] (the
//! scene's meshes and per-object uniforms on the GPU), [`compute`] (recording full-screen compute
//! passes) and [`shader`]. Each pass's WGSL lives in `src/shaders/`; each pass declares its
//! programs once as [`shader::Shader`]s (`SHADERS`), built from by its constructor and validated
//! by the tests. The builders of textures, layouts and pipelines are in [`crate::gpu`].

pub mod analytic;
pub mod antialias;
pub mod changed_texels;
pub mod composite;
pub mod compute;
pub mod depth_bounds;
pub mod depth_resolve;
pub mod frame;
pub mod froxel;
pub mod geometry;
pub mod hierarchy_changes;
pub mod host;
pub mod light_sum;
pub mod scatter;
pub mod shader;
pub mod shadow_map;
pub mod shadow_volumes;
pub mod silhouettes;
pub mod stencil;
pub mod surface;
pub mod surface_targets;
pub mod temporal_mask;
pub mod thesis_mask;
pub mod upsample;

#[cfg(test)]
mod airlight_table_test;

#[cfg(test)]
pub use shader::Shader;
#[cfg(test)]
pub use shader::COMMON_WGSL;

/// Every shader of the crate: each pass's `SHADERS`, the very declarations its pipelines are
/// built from (for the naga validation test).
#[cfg(test)]
pub fn all_shaders() -> Vec<Shader> {
    [
        shadow_map::SHADERS,
        surface::SHADERS,
        host::SHADERS,
        depth_resolve::SHADERS,
        silhouettes::SHADERS,
        shadow_volumes::SHADERS,
        scatter::SHADERS,
        light_sum::SHADERS,
        analytic::SHADERS,
        depth_bounds::SHADERS,
        froxel::SHADERS,
        stencil::SHADERS,
        temporal_mask::SHADERS,
        changed_texels::SHADERS,
        hierarchy_changes::SHADERS,
        thesis_mask::SHADERS,
        upsample::SHADERS,
        composite::SHADERS,
        antialias::SHADERS,
    ]
    .concat()
}

#[cfg(test)]
mod tests {
    /// Every shader parses and validates with naga, without a GPU.
    #[test]
    fn shaders_validate_with_naga() {
        for shader in super::all_shaders() {
            let name = format!("{} {:?}", shader.label, shader.defines);
            let src = shader.source();
            let module =
                naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        }
    }

    /// Every file in `src/shaders/` is part of a declared shader, so none escapes validation.
    #[test]
    fn every_shader_file_is_declared() {
        let shaders = super::all_shaders();
        let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/src/shaders"));
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(
                // A program may be two files concatenated (scatter_entry.wgsl follows scatter.wgsl
                // and analytic.wgsl), so a file counts when a program holds its whole text.
                shaders.iter().any(|s| s.wgsl.contains(text.as_str()) || s.prelude.contains(&text.as_str())),
                "{} is in no pass's SHADERS",
                path.display()
            );
        }
    }
}
