//! What the handle API checks before it takes a host's value: meshes (indices, finiteness, the
//! loaders' triangle ceiling), placements (finite, affine, invertible, inside the scene files'
//! coordinate bound), the target format, and each frame's target and depth textures (format,
//! usage, samples, size). The rules are the scene files' where both take the value
//! ([`crate::scene::MAX_COORDINATE`], [`crate::scene::loaders::MAX_TRIANGLES_CEILING`]).

use glam::{Mat4, Vec3};

use crate::core::HostView;
use crate::error::{Error, Result};
use crate::scene::loaders::MAX_TRIANGLES_CEILING;
use crate::scene::{Mesh, MAX_COORDINATE};

/// A host mesh's values: indices in range, finite vertices within the scene files' bound, a
/// triangle count within the loaders' ceiling.
pub(super) fn check_mesh(mesh: &Mesh) -> Result<()> {
    if mesh.triangles.len() > MAX_TRIANGLES_CEILING {
        return Err(Error::InvalidOption(format!(
            "mesh: {} triangles, at most {MAX_TRIANGLES_CEILING} (the loaders' ceiling)",
            mesh.triangles.len()
        )));
    }
    for (i, p) in mesh.positions.iter().enumerate() {
        for (axis, v) in p.to_array().into_iter().enumerate() {
            if !(v.is_finite() && v.abs() <= MAX_COORDINATE) {
                return Err(Error::InvalidOption(format!(
                    "mesh.positions[{i}][{axis}]: must be a finite number within ±{MAX_COORDINATE:e} m \
                     (scene::MAX_COORDINATE), got {v}"
                )));
            }
        }
    }
    let n = mesh.positions.len();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for (k, &i) in tri.iter().enumerate() {
            if i as usize >= n {
                return Err(Error::InvalidOption(format!(
                    "mesh.triangles[{t}][{k}]: vertex index {i} is out of range (the mesh has {n} vertices)"
                )));
            }
        }
    }
    Ok(())
}

pub(super) fn check_matrix(m: &Mat4) -> Result<()> {
    for (column, c) in m.to_cols_array_2d().iter().enumerate() {
        for (row, v) in c.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::InvalidOption(format!(
                    "world_from_object: column {column}, row {row} must be a finite number, got {v}"
                )));
            }
        }
    }
    Ok(())
}

/// A placement of an object of mesh bounds `bounds`: finite, affine, invertible, and every
/// corner of the placed bounds within ±[`MAX_COORDINATE`](crate::scene::MAX_COORDINATE) m (as scene files bound their
/// objects): past that f32 resolves no shadow-map depth, and the light's far plane would grow
/// to hold it.
pub(super) fn check_placement(m: &Mat4, (lo, hi): (Vec3, Vec3)) -> Result<()> {
    check_matrix(m)?;
    let row3 = m.row(3);
    if row3 != glam::Vec4::W {
        return Err(Error::InvalidOption(format!(
            "world_from_object: must be affine (last row 0, 0, 0, 1), got {}, {}, {}, {}",
            row3.x, row3.y, row3.z, row3.w
        )));
    }
    let det = glam::Mat3::from_mat4(*m).determinant();
    if det.is_nan() || det.abs() < 1e-18 {
        return Err(Error::InvalidOption(format!(
            "world_from_object: must be invertible (|det| of its 3x3 part at least 1e-18, a scale of 1e-6 per \
             axis), got det {det:e}"
        )));
    }
    for corner in crate::light::box_corners(lo, hi) {
        let p = m.transform_point3(corner);
        if !(p.is_finite() && p.abs().max_element() <= MAX_COORDINATE) {
            return Err(Error::InvalidOption(format!(
                "world_from_object: puts the mesh's bounds corner {corner} at {p}, outside ±{MAX_COORDINATE:e} m \
                 (scene::MAX_COORDINATE, the scene files' bound)"
            )));
        }
    }
    Ok(())
}

/// A host target format we can blend `L` into: blendable and renderable on this device.
pub(super) fn check_target_format(device: &wgpu::Device, format: wgpu::TextureFormat) -> Result<()> {
    let features = format.guaranteed_format_features(device.features());
    let usable = features.allowed_usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
        && features.flags.contains(wgpu::TextureFormatFeatureFlags::BLENDABLE);
    if !usable {
        return Err(Error::InvalidOption(format!(
            "target format {format:?}: the composite blends into the host's target, which needs a blendable \
             colour format with RENDER_ATTACHMENT (e.g. Rgba16Float)"
        )));
    }
    Ok(())
}

/// The host's `target` and `depth` against what [`Volumetrics::record`] binds and draws into.
pub(super) fn check_host_textures(view: &HostView<'_>, format: wgpu::TextureFormat) -> Result<()> {
    let [w, h] = view.size;
    let target = view.target.texture();
    let depth = view.depth.texture();
    let sized = |what: &str, t: &wgpu::Texture| -> Result<()> {
        if (t.width(), t.height()) != (w, h) {
            return Err(Error::InvalidOption(format!(
                "HostView.{what}: its texture is {}x{}, HostView.size is {w}x{h} (they must be equal)",
                t.width(),
                t.height()
            )));
        }
        Ok(())
    };
    // The composite blends into the resolved colour (a multisampled depth is fine: sample 0 is
    // read, see passes/depth_resolve.rs).
    if target.sample_count() != 1 {
        return Err(Error::InvalidOption(format!(
            "HostView.target: its texture has {} samples; pass the resolved (single-sampled) colour target, \
             as after the host's MSAA resolve",
            target.sample_count()
        )));
    }
    if target.format() != format {
        return Err(Error::InvalidOption(format!(
            "HostView.target: its format is {:?}, Volumetrics::new was given {format:?}",
            target.format()
        )));
    }
    if !target.usage().contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
        return Err(Error::InvalidOption("HostView.target: its texture needs RENDER_ATTACHMENT usage".into()));
    }
    sized("target", target)?;
    if !depth.format().has_depth_aspect() {
        return Err(Error::InvalidOption(format!(
            "HostView.depth: its texture's format {:?} has no depth aspect (a depth buffer such as Depth32Float)",
            depth.format()
        )));
    }
    if !depth.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING) {
        return Err(Error::InvalidOption(
            "HostView.depth: its texture needs TEXTURE_BINDING usage (ds is reconstructed from it)".into(),
        ));
    }
    sized("depth", depth)
}
