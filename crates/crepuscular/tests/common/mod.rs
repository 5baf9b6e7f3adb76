//! Shared by the integration tests: a validating context (never skipped: no adapter is a
//! failure with the install hint), FLIP image comparison against reviewed references and the
//! walls of the test rooms built in code. (The scene-file tests share `data/scene-head.toml`.)

#![allow(dead_code)]

use std::path::PathBuf;

use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::Object;
use glam::Vec3;

/// A test room's walls: a box of `size` standing on y = 0, albedo 0.6, casting no shadows
/// (the light is inside it).
pub fn walls(size: Vec3) -> Object {
    Object::new("room", Shape::Box { size })
        .with_albedo(Vec3::splat(0.6))
        .at(Vec3::new(0.0, size.y / 2.0, 0.0))
        .without_shadows()
}

/// A GPU context with validation on. Panics (fails the test) when no adapter exists: GPU tests
/// must never pass vacuously. CI installs lavapipe (`mesa-vulkan-drivers`).
pub fn gpu() -> GpuContext {
    match GpuContext::new(ContextOptions { validation: true }) {
        Ok(ctx) => ctx,
        Err(e) => panic!("GPU tests need an adapter and do not skip: {e}"),
    }
}

/// Directory of reviewed reference images.
pub fn reference_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference"))
}

/// FLIP `(mean, p99)` of `actual` against the existing reference `name.png`.
pub fn flip_stats(name: &str, width: u32, height: u32, actual: &[[u8; 4]]) -> (f32, f32) {
    let path = reference_dir().join(format!("{name}.png"));
    let (_, _, reference) = crepuscular::image::read_png(&path).expect("reading reference");
    let (mean, p99, _) = flip(width, height, &reference, actual);
    (mean, p99)
}

fn flip(width: u32, height: u32, reference: &[[u8; 4]], actual: &[[u8; 4]]) -> (f32, f32, nv_flip::FlipImageFloat) {
    let rgb = |px: &[[u8; 4]]| -> Vec<u8> { px.iter().flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let ref_img = nv_flip::FlipImageRgb8::with_data(width, height, &rgb(reference));
    let act_img = nv_flip::FlipImageRgb8::with_data(width, height, &rgb(actual));
    let error = nv_flip::flip(ref_img, act_img, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&error);
    (pool.mean(), pool.get_percentile(0.99, false), error)
}

/// Compares `actual` with the reference `name.png` by FLIP (mean and 99th percentile).
/// A missing reference is an error; on any failure `name-actual.png` and `name-difference.png` are
/// written beside the reference for review.
pub fn compare_with_reference(
    name: &str,
    width: u32,
    height: u32,
    actual: &[[u8; 4]],
    mean_max: f32,
    p99_max: f32,
) -> Result<(), String> {
    let dir = reference_dir();
    let reference_path = dir.join(format!("{name}.png"));
    let actual_path = dir.join(format!("{name}-actual.png"));
    let write_actual =
        || crepuscular::image::write_png(&actual_path, width, height, actual).expect("writing -actual image");
    if !reference_path.exists() {
        write_actual();
        return Err(format!(
            "missing reference image {} — review {} and, if it is right, copy it there",
            reference_path.display(),
            actual_path.display()
        ));
    }
    let (rw, rh, reference) = crepuscular::image::read_png(&reference_path).expect("reading reference");
    if (rw, rh) != (width, height) {
        write_actual();
        return Err(format!("{name}: reference is {rw}x{rh}, the image {width}x{height}"));
    }
    let (mean, p99, error) = flip(width, height, &reference, actual);
    if mean > mean_max || p99 > p99_max {
        write_actual();
        let diff = error.apply_color_lut(&nv_flip::magma_lut());
        let diff_rgba: Vec<[u8; 4]> = diff.to_vec().chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect();
        crepuscular::image::write_png(&dir.join(format!("{name}-difference.png")), width, height, &diff_rgba).unwrap();
        return Err(format!(
            "{name}: FLIP mean {mean:.4} (max {mean_max}), p99 {p99:.4} (max {p99_max}); see {}",
            actual_path.display()
        ));
    }
    eprintln!("{name}: FLIP mean {mean:.4}, p99 {p99:.4}");
    Ok(())
}
