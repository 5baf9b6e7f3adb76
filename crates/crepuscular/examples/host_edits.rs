//! CPU cost of recording a frame while the host edits an object's transform every frame (issue
//! 11's far-plane bug: every edit used to walk the whole timeline and every mesh vertex to
//! recompute the light's far plane). Prints the median CPU time of `Renderer::record` (what the
//! host's thread pays per frame; the GPU's work is not in it) with and without an edit.
//!
//! `cargo run --release --example host_edits -- [SCENE] [FRAMES]` (defaults: big-scene, 60).

use std::time::Instant;

use crepuscular::gpu::context::ContextOptions;
use crepuscular::gpu::GpuContext;
use crepuscular::renderer::{Method, RenderOptions, Renderer};
use crepuscular::scene::builtin::resolve_scene;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map(String::as_str).unwrap_or("big-scene");
    let frames: u32 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(60);
    let ctx = GpuContext::new(ContextOptions::default())?;
    let mut scene = resolve_scene(name)?;
    let edited = scene.objects.iter().position(|o| o.motion.is_none()).expect("a static object");
    let options = RenderOptions::new([64, 36], Method::Hybrid);
    let mut renderer = Renderer::from_device(&ctx.device, &ctx.queue, &scene, options)?;
    let rest = scene.objects[edited].transform;
    let mut run = |scene: &mut crepuscular::scene::Scene, edit: bool| -> anyhow::Result<f64> {
        let mut ms = Vec::new();
        for k in 0..frames {
            if edit {
                // A small back-and-forth slide: inside the far plane after the first frame.
                scene.objects[edited].transform.translate = rest.translate + glam::Vec3::X * 0.01 * (k % 2) as f32;
            }
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            let start = Instant::now();
            renderer.record(&ctx.device, &ctx.queue, &mut encoder, scene, k % scene.timeline.frames)?;
            ms.push(start.elapsed().as_secs_f64() * 1e3);
            ctx.queue.submit([encoder.finish()]);
            renderer.collect_all(&ctx.device)?;
        }
        Ok(median(ms))
    };
    let still = run(&mut scene, false)?;
    let edits = run(&mut scene, true)?;
    let vertices: usize = scene.objects.iter().map(|o| o.mesh.positions.len()).sum();
    println!(
        "{name} ({} objects, {vertices} vertices, {} frames): record CPU median {still:.3} ms without edits, {edits:.3} ms with an edit every frame",
        scene.objects.len(),
        scene.timeline.frames
    );
    Ok(())
}
