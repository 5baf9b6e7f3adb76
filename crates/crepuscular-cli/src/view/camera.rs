//! Camera controls: orbit around the target (drag), pan (right or middle drag), zoom (wheel),
//! fly (WASD, Q/E down/up; in fly mode a drag turns the view), reset to the scene's camera.
//!
//! The controller edits a copy of the scene's camera and nothing else: untouched, it is the
//! scene's camera bit for bit (the scripted test compares against `crepuscular render`).
//!
//! No paper: the usual orbit/pan/zoom/fly controls of 3D viewers.

use crepuscular::scene::Camera;
use glam::Vec3;

/// Radians per pixel of drag.
const TURN_PER_PIXEL: f32 = 0.005;
/// Steepest pitch (radians from the horizon): +Y is up, the view must never be vertical.
const MAX_PITCH: f32 = 1.55;
/// Nearest and farthest the eye may be from the target when zooming (m).
const MIN_DISTANCE: f32 = 0.05;
const MAX_DISTANCE: f32 = 1e4;
/// How far from the origin eye and target may go (m): well inside the coordinates a scene may
/// use (`crepuscular::scene::MAX_COORDINATE`).
const MAX_REACH: f32 = crepuscular::scene::MAX_COORDINATE / 2.0;

pub struct CameraControl {
    scene_camera: Camera,
    pub camera: Camera,
    /// Left drag turns the view around the eye instead of orbiting the target.
    pub fly: bool,
}

/// `(yaw, pitch)` of direction `d` (+Y up; yaw 0 along -Z).
fn angles(d: Vec3) -> (f32, f32) {
    let d = d.normalize();
    (d.x.atan2(-d.z), d.y.clamp(-1.0, 1.0).asin())
}

fn direction(yaw: f32, pitch: f32) -> Vec3 {
    Vec3::new(yaw.sin() * pitch.cos(), pitch.sin(), -yaw.cos() * pitch.cos())
}

impl CameraControl {
    pub fn new(scene_camera: &Camera) -> Self {
        Self { scene_camera: scene_camera.clone(), camera: scene_camera.clone(), fly: false }
    }

    /// A (re)loaded scene: its camera becomes the reset point; the current view is kept when
    /// it was moved, unless `reset`.
    pub fn set_scene_camera(&mut self, scene_camera: &Camera, reset: bool) {
        let moved = self.camera != self.scene_camera;
        self.scene_camera = scene_camera.clone();
        if reset || !moved {
            self.camera = scene_camera.clone();
        } else {
            self.camera.fov_y_deg = scene_camera.fov_y_deg;
            self.camera.size = scene_camera.size;
        }
    }

    pub fn reset(&mut self) {
        self.camera = self.scene_camera.clone();
    }

    pub fn is_moved(&self) -> bool {
        self.camera != self.scene_camera
    }

    fn distance(&self) -> f32 {
        (self.camera.position - self.camera.target).length().max(1e-3)
    }

    /// A left drag by `(dx, dy)` pixels: orbit, or turn the view in fly mode.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        if self.fly {
            self.look(dx, dy)
        } else {
            self.orbit(dx, dy)
        }
    }

    /// Turns the eye around the target (drag right: the scene turns right).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let (yaw, pitch) = angles(self.camera.position - self.camera.target);
        let yaw = yaw - dx * TURN_PER_PIXEL;
        let pitch = (pitch + dy * TURN_PER_PIXEL).clamp(-MAX_PITCH, MAX_PITCH);
        self.camera.position = self.camera.target + direction(yaw, pitch) * self.distance();
    }

    /// Turns the view around the eye (fly mode).
    pub fn look(&mut self, dx: f32, dy: f32) {
        let (yaw, pitch) = angles(self.camera.target - self.camera.position);
        let yaw = yaw + dx * TURN_PER_PIXEL;
        let pitch = (pitch - dy * TURN_PER_PIXEL).clamp(-MAX_PITCH, MAX_PITCH);
        self.camera.target = self.camera.position + direction(yaw, pitch) * self.distance();
    }

    /// Moves eye and target together by `(dx, dy)` pixels of a view `height` pixels high: the
    /// point under the cursor at the target's depth follows the cursor.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let [right, up, _] = self.basis();
        let per_pixel = 2.0 * self.distance() * (0.5 * self.camera.fov_y_deg.to_radians()).tan() / height.max(1.0);
        let shift = (-dx * right + dy * up) * per_pixel;
        self.camera.position += shift;
        self.camera.target += shift;
        self.bound();
    }

    /// Wheel `steps` (positive: closer); never through the target, never out of reach.
    pub fn zoom(&mut self, steps: f32) {
        let d = (self.distance() * 0.9f32.powf(steps.clamp(-100.0, 100.0))).clamp(MIN_DISTANCE, MAX_DISTANCE);
        let back = (self.camera.position - self.camera.target).normalize();
        self.camera.position = self.camera.target + back * d;
        self.bound();
    }

    /// Keeps eye and target inside [`MAX_REACH`] (moving both, so the view stays).
    fn bound(&mut self) {
        for p in [self.camera.position, self.camera.target] {
            let over = p.abs().max_element() - MAX_REACH;
            if over > 0.0 || !p.is_finite() {
                self.camera = self.scene_camera.clone();
                return;
            }
        }
    }

    /// Flies by `(right, up, forward)` metres: eye and target together.
    pub fn fly_by(&mut self, m: Vec3) {
        let [right, _, forward] = self.basis();
        let shift = right * m.x + Vec3::Y * m.y + forward * m.z;
        self.camera.position += shift;
        self.camera.target += shift;
        self.bound();
    }

    /// A flying speed (m/s) fitting the scene: its camera's distance to its target per second.
    pub fn fly_speed(&self) -> f32 {
        (self.scene_camera.position - self.scene_camera.target).length().max(0.5)
    }

    /// Unit `(right, up, forward)` of the current camera.
    fn basis(&self) -> [Vec3; 3] {
        let forward = (self.camera.target - self.camera.position).normalize();
        let right = forward.cross(Vec3::Y).normalize();
        [right, right.cross(forward), forward]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn control() -> CameraControl {
        CameraControl::new(&Camera {
            position: Vec3::new(0.0, 1.0, 5.0),
            target: Vec3::new(0.0, 1.0, 0.0),
            fov_y_deg: 50.0,
            size: [64, 36],
        })
    }

    #[test]
    fn orbit_keeps_the_distance_and_target() {
        let mut c = control();
        c.orbit(100.0, -40.0);
        assert!(c.is_moved());
        assert_eq!(c.camera.target, Vec3::new(0.0, 1.0, 0.0));
        assert!(((c.camera.position - c.camera.target).length() - 5.0).abs() < 1e-4);
        // Never over the pole.
        c.orbit(0.0, 1e6);
        assert!((c.camera.position - c.camera.target).normalize().y < 1.0);
        c.reset();
        assert!(!c.is_moved());
    }

    #[test]
    fn zoom_pan_and_fly_move_as_expected() {
        let mut c = control();
        c.zoom(1.0);
        assert!(((c.camera.position - c.camera.target).length() - 4.5).abs() < 1e-4);
        c.zoom(-1000.0);
        assert!((c.camera.position - c.camera.target).length() <= MAX_DISTANCE * 1.001);
        c.zoom(1e6);
        assert!((c.camera.position - c.camera.target).length() >= MIN_DISTANCE * 0.999);
        // Flying out of reach puts the scene's camera back rather than leave the valid range.
        c.fly_by(Vec3::new(0.0, 0.0, 1e9));
        assert!(!c.is_moved());
        let mut c = control();
        c.pan(10.0, 0.0, 100.0);
        // Dragging right moves the scene right: the camera moves left (-X here).
        assert!(c.camera.position.x < 0.0 && c.camera.target.x < 0.0);
        let mut c = control();
        c.fly_by(Vec3::new(0.0, 0.0, 1.0));
        assert!((c.camera.position - Vec3::new(0.0, 1.0, 4.0)).length() < 1e-5);
        c.fly = true;
        c.drag(50.0, 0.0);
        assert!((c.camera.position - Vec3::new(0.0, 1.0, 4.0)).length() < 1e-5, "fly mode turns around the eye");
    }

    #[test]
    fn a_reloaded_scene_keeps_a_moved_view() {
        let mut c = control();
        let mut other = c.camera.clone();
        other.position.z = 9.0;
        c.set_scene_camera(&other, false);
        assert_eq!(c.camera, other, "an unmoved camera follows the file");
        c.orbit(10.0, 0.0);
        let moved = c.camera.clone();
        c.set_scene_camera(&control().camera, false);
        assert_eq!(c.camera, moved);
        c.reset();
        assert_eq!(c.camera, control().camera);
    }
}
