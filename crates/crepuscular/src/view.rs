//! The view the passes render from: `clip_from_world` of our depth buffer (reversed Z, infinite
//! far plane, near plane [`NEAR`]), the eye, and the ray basis every per-pixel ray is built
//! from (`common.wgsl`'s `camera_ray`). Either the scene's look-at [`Camera`] (the harness, with
//! exactly the arithmetic it always had, so its images keep their bits) or a host's
//! `view_from_world` and `clip_from_view` (any up vector, standard or reversed Z, finite or
//! infinite far plane, off-centre frusta): the rays are derived from the host's projection, and
//! our projection shares its `x`, `y` and `w` rows so that our pixels are the host's.
//!
//! No paper: projective geometry (the ray through a pixel from the projection's rows).

use glam::{Mat4, Vec3, Vec4};

use crate::error::{Error, Result};
use crate::light::NEAR;
use crate::scene::Camera;

/// Where the frame is seen from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct View {
    /// Our clip space from world (reversed Z, infinite far plane, near plane [`NEAR`]).
    pub clip_from_world: Mat4,
    /// Our clip space from view: what our depth buffer holds.
    pub clip_from_view: Mat4,
    /// World-space `(x', y', forward)`: the ray through NDC `(x, y)` points along
    /// `x·x' + y·y' + forward`.
    pub ray_basis: [Vec3; 3],
    /// Eye position (world).
    pub eye: Vec3,
}

impl View {
    /// The scene camera's at image size `size` (the harness's arithmetic, unchanged).
    pub fn of_camera(camera: &Camera, size: [u32; 2]) -> Self {
        let camera = Camera { size, ..camera.clone() };
        let clip_from_view = camera.clip_from_view(NEAR);
        Self {
            clip_from_world: clip_from_view * camera.view_from_world(),
            clip_from_view,
            ray_basis: camera.ray_basis(),
            eye: camera.position,
        }
    }

    /// A host's view: `view_from_world` (a rigid transform, right-handed view space looking
    /// down −Z) and its perspective `clip_from_view` (wgpu clip space; its last row must be
    /// `(0, 0, −1, 0)`, as every perspective projection of a right-handed view has).
    pub fn from_host(view_from_world: Mat4, clip_from_view: Mat4) -> Result<Self> {
        let finite = |m: &Mat4| m.to_cols_array().iter().all(|v| v.is_finite());
        if !finite(&view_from_world) || !finite(&clip_from_view) || view_from_world.determinant().abs() < 1e-12 {
            return Err(Error::InvalidOption("the host's view matrices must be finite and invertible".into()));
        }
        if clip_from_view.row(3) != Vec4::new(0.0, 0.0, -1.0, 0.0) {
            return Err(Error::InvalidOption(
                "the host's clip_from_view must be a right-handed perspective projection (last row 0, 0, -1, 0)".into(),
            ));
        }
        // Ours: the host's x, y and w rows, and a reversed-Z infinite depth `NEAR / −z`.
        let ours = Mat4::from_cols(
            clip_from_view.col(0).with_z(0.0),
            clip_from_view.col(1).with_z(0.0),
            clip_from_view.col(2).with_z(0.0),
            clip_from_view.col(3).with_z(NEAR),
        );
        // A view-space ray through NDC (x, y) at unit distance along −Z: x_clip = P00·vx +
        // P02·vz (+ P03), w = −vz = 1, so vx = (x − P02·(−1) − P03) / P00, and likewise y.
        let p = clip_from_view;
        let (p00, p01, p02, p03) = (p.x_axis.x, p.y_axis.x, p.z_axis.x, p.w_axis.x);
        let (p10, p11, p12, p13) = (p.x_axis.y, p.y_axis.y, p.z_axis.y, p.w_axis.y);
        // Solve [p00 p01; p10 p11]·(vx, vy) = (x + p02 − p03, y + p12 − p13) for the three
        // basis vectors (x, y) = (1, 0), (0, 1) and the centre (0, 0).
        let det = p00 * p11 - p01 * p10;
        if det.abs() < 1e-12 {
            return Err(Error::InvalidOption("the host's clip_from_view is degenerate".into()));
        }
        let solve = |a: f32, b: f32| Vec3::new((a * p11 - b * p01) / det, (p00 * b - p10 * a) / det, 0.0);
        let centre = solve(p02 - p03, p12 - p13) + Vec3::NEG_Z;
        let dx = solve(1.0, 0.0);
        let dy = solve(0.0, 1.0);
        let world_from_view = view_from_world.inverse();
        Ok(Self {
            clip_from_world: ours * view_from_world,
            clip_from_view: ours,
            ray_basis: [
                world_from_view.transform_vector3(dx),
                world_from_view.transform_vector3(dy),
                world_from_view.transform_vector3(centre),
            ],
            eye: world_from_view.transform_point3(Vec3::ZERO),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(1.0, 2.0, 5.0),
            target: Vec3::new(-0.5, 1.0, 0.0),
            fov_y_deg: 50.0,
            size: [160, 90],
        }
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() <= tol * b.length().max(1.0)
    }

    /// The camera's matrices given as a host's give the camera's view: the same rays (within
    /// f32 rounding of `1/tan`: 1e-6 relative), eye and clip space, for every depth convention.
    #[test]
    fn host_matrices_of_the_camera_give_the_cameras_view() {
        let c = camera();
        let want = View::of_camera(&c, c.size);
        let aspect = 160.0 / 90.0;
        let fov = c.fov_y_deg.to_radians();
        for proj in [
            c.clip_from_view(NEAR),
            Mat4::perspective_rh(fov, aspect, 0.1, 100.0),
            Mat4::perspective_infinite_rh(fov, aspect, 0.3),
            Mat4::perspective_rh(fov, aspect, 100.0, 0.1),
        ] {
            let got = View::from_host(c.view_from_world(), proj).unwrap();
            for k in 0..3 {
                assert!(
                    close(got.ray_basis[k], want.ray_basis[k], 1e-6),
                    "{k}: {:?} {:?}",
                    got.ray_basis,
                    want.ray_basis
                );
            }
            assert!(close(got.eye, want.eye, 1e-6));
            let (a, b) = (got.clip_from_world.to_cols_array(), want.clip_from_world.to_cols_array());
            assert!(a.iter().zip(&b).all(|(a, b)| (a - b).abs() <= 1e-5 * b.abs().max(1.0)), "{a:?} {b:?}");
        }
    }

    /// Any up vector and an off-centre frustum: every pixel's ray from the basis goes through
    /// the world point the host's projection puts at that pixel.
    #[test]
    fn rays_pass_through_what_the_host_projects_at_each_pixel() {
        let view_from_world =
            Mat4::look_at_rh(Vec3::new(3.0, -1.0, 2.0), Vec3::ZERO, Vec3::new(0.3, 0.2, 1.0).normalize());
        let proj = Mat4::frustum_rh(-0.3, 0.5, -0.2, 0.25, 0.5, 40.0);
        let v = View::from_host(view_from_world, proj).unwrap();
        let clip_from_world = proj * view_from_world;
        for p in [Vec3::new(0.2, 0.1, -0.3), Vec3::new(-0.4, 0.3, 0.5), Vec3::new(1.0, -0.5, 0.2)] {
            let c = clip_from_world * p.extend(1.0);
            let (x, y) = (c.x / c.w, c.y / c.w);
            let dir = (x * v.ray_basis[0] + y * v.ray_basis[1] + v.ray_basis[2]).normalize();
            let to_p = (p - v.eye).normalize();
            assert!(dir.dot(to_p) > 1.0 - 1e-6, "{dir} vs {to_p}");
            // Our depth: reversed, NEAR / distance along the view axis, same pixel.
            let ours = v.clip_from_world * p.extend(1.0);
            assert!((ours.x / ours.w - x).abs() < 1e-5 && (ours.y / ours.w - y).abs() < 1e-5);
            let z = -(view_from_world.transform_point3(p)).z;
            assert!((ours.z / ours.w - NEAR / z).abs() < 1e-6);
        }
    }

    #[test]
    fn orthographic_projections_are_refused() {
        let ortho = Mat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0);
        assert!(View::from_host(Mat4::IDENTITY, ortho).is_err());
    }
}
