//! Objects that come and go every frame, through the handle API ([`crepuscular::Volumetrics`]),
//! with no pass rebuilt: over a run where small objects of three meshes spawn in the spot
//! light's beam every frame and the oldest despawn (and, in one frame, nothing happens), the
//! exact mask's frames are bit-exact against the full recompute of the same frame (`Lsctr` and
//! the composite), every frame after the first is masked (a spawn or despawn keeps the
//! history), and each frame recomputes only a small part of the screen: at least the pixels
//! whose full recompute really changed (else it could not be exact) and not many more. Run on
//! the embed example's host (`examples/embed/host.rs`) with its knot held still, so that the
//! spawns and despawns are the only change.

mod common;

#[path = "common/hosted.rs"]
mod hosted;

use hosted::frame;
use hosted::host;

use crepuscular::compare::compare_bits;
use crepuscular::renderer::Method;
use crepuscular::scene::shapes::Shape;
use crepuscular::scene::{Object, Transform};
use crepuscular::{Base, MaskKind, Precision, Reuse, Settings};
use glam::Vec3;
use host::Host;

const SIZE: [u32; 2] = [128, 72];
const HDR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The `n`-th spawned object: one of three meshes, 0.15–0.3 m, at a pseudo-random place in the
/// beam (between the light at x = −5.5 and the pillars).
fn spawned(n: u32) -> Object {
    let mut h = n.wrapping_mul(2_654_435_761).wrapping_add(0x9e37_79b9);
    let mut next = || {
        h ^= h << 13;
        h ^= h >> 17;
        h ^= h << 5;
        (h % 1000) as f32 / 1000.0
    };
    let (x, y, z, r) = (-2.5 + 3.5 * next(), 0.6 + 2.0 * next(), -0.8 + 1.6 * next(), 0.15 + 0.15 * next());
    let shape = match n % 3 {
        0 => Shape::Sphere { radius: r, segments: 16, rings: 8 },
        1 => Shape::Box { size: Vec3::splat(1.5 * r) },
        _ => Shape::Torus { major_radius: r, minor_radius: 0.35 * r, segments: 16, sides: 8 },
    };
    Object {
        name: format!("spawned {n}"),
        mesh: std::sync::Arc::new(shape.mesh()),
        albedo: Vec3::splat(0.8),
        transform: Transform { translate: Vec3::new(x, y, z), ..Transform::default() },
        motion: None,
        casts_shadows: true,
    }
}

#[test]
fn exact_mask_is_bit_exact_across_spawns_and_despawns_and_recomputes_only_what_they_touch() {
    // Over hybrid: spawned casters' silhouettes and shadow volumes enter the mask's inputs.
    // Tight as well as exact: measured 8.48 % recomputed for 8.37 % changed (1.01x) at fine
    // precision; the goal for a tight mask is 1.2x, and 1.1x leaves room for another
    // adapter's rounding moving a few edge pixels.
    spawns_and_despawns(Base::Hybrid, 0.35, 1.1);
}

#[test]
fn over_analytic_too() {
    // Over analytic (the default base), exact still, but loose: its mask flags every ray whose
    // walk crosses a changed shadow-map texel, and a spawned caster's texels are crossed by the
    // rays of much of the screen. Measured at fine precision: 6.9–79.3 % per frame, mean 27.1 %
    // for 8.3 % changed (3.26x). The bounds (85 % a frame: short of a full recompute; 3.5x on
    // the mean) hold the mask to what it does now; making it tight is issue 25's.
    spawns_and_despawns(Base::Analytic, 0.85, 3.5);
}

/// Adaptive over `base` with the exact mask, reuse `inf` and the fallback off, at a fixed
/// precision (not the schedule's timing-driven choice, which makes the coverage differ from run
/// to run): the tightest; and its full-recompute twin.
fn exact_and_full(scene: &crepuscular::scene::Scene, base: Base) -> (Settings, Settings) {
    let exact = Settings {
        base,
        mask: MaskKind::Exact,
        reuse: Reuse::Never,
        fallback_coverage: 2.0,
        precision: Some(Precision::Fine),
        ..host::settings(scene, Method::Adaptive)
    };
    (exact, Settings { reuse: Reuse::ALWAYS, ..exact })
}

/// 30 frames of spawns and despawns over `base_method`, checked bit-exact against the full
/// recompute on every frame, each frame's coverage under `per_frame`, the mean coverage within
/// `tight` times the pixels that really changed.
fn spawns_and_despawns(base_method: Base, per_frame: f64, tight: f64) {
    let ctx = common::gpu();
    let mut scene = host::scene(SIZE);
    for o in &mut scene.objects {
        o.motion = None;
    }
    let (exact, full) = exact_and_full(&scene, base_method);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, exact).unwrap();
    let mut b = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, full).unwrap();
    let fixed = scene.objects.len();
    let pixels = (SIZE[0] * SIZE[1]) as f64;
    let (mut spawns, mut alive) = (0u32, 0usize);
    let mut previous: Option<Vec<[f32; 3]>> = None;
    let mut rows = Vec::new();
    for k in 0..30u32 {
        // Frame 0: the fixed scene. Frame 15: nothing happens. Otherwise one spawn (two every
        // fifth frame), and the oldest spawned object goes once more than four are alive.
        let (mut added, mut removed) = (0, 0);
        if k > 0 && k != 15 {
            for _ in 0..(1 + u32::from(k % 5 == 0)) {
                let o = spawned(spawns);
                a.add_object(o.clone()).unwrap();
                b.add_object(o).unwrap();
                spawns += 1;
                alive += 1;
                added += 1;
            }
            while alive > 4 {
                a.remove_object(fixed).unwrap();
                b.remove_object(fixed).unwrap();
                alive -= 1;
                removed += 1;
            }
        }
        let (la, oa, ta) = frame(&ctx, &mut a, k);
        let (lb, ob, tb) = frame(&ctx, &mut b, k);
        assert!(tb.full, "frame {k}: the reference recomputes every frame");
        assert_eq!(compare_bits(&la, &lb).differing, 0, "frame {k}: Lsctr differs from the full recompute");
        assert_eq!(oa, ob, "frame {k}: the composite differs from the full recompute's");
        assert_eq!(ta.full, k == 0, "frame {k}: a spawn or despawn must keep the history");
        let stats = a.volumetrics.collect_all().unwrap();
        b.volumetrics.collect_all().unwrap();
        ctx.take_uncaptured().unwrap();
        let coverage = stats.iter().find(|s| s.ticket.frame == ta.frame).map(|s| s.coverage).unwrap();
        // The pixels whose full recompute changed since the last frame: what any exact mask
        // must cover at least.
        let changed = previous.as_ref().map(|p| compare_bits(p, &lb).differing as f64 / pixels);
        previous = Some(lb);
        if let Some(changed) = changed {
            rows.push((k, added, removed, coverage, changed));
        }
    }
    eprintln!("frame  +  -  coverage  changed");
    for (k, added, removed, coverage, changed) in &rows {
        eprintln!("{k:5} {added:2} {removed:2}  {:7.2} %  {:6.2} %", coverage * 100.0, changed * 100.0);
    }
    for &(k, added, removed, coverage, changed) in &rows {
        // Exactness needs the mask to hold every changed pixel (checked above in bits; this is
        // the same fact in counts).
        assert!(coverage >= changed, "frame {k}: coverage {coverage} below the changed fraction {changed}");
        if added + removed == 0 {
            assert_eq!(coverage, 0.0, "frame {k}: nothing changed, nothing may be recomputed");
        } else {
            // One to four objects of ≤ 0.3 m changing (their pixels and their shadows' in the
            // haze): over hybrid measured 1.9–24.5 % at 128×72 (fine precision); the whole screen
            // would be 100 %.
            assert!(
                coverage < per_frame,
                "frame {k}: {:.1} % recomputed for {added} spawns, {removed} despawns",
                coverage * 100.0
            );
        }
    }
    let mean = |f: fn(&(u32, u32, u32, f64, f64)) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
    let (covered, changed) = (mean(|r| r.3), mean(|r| r.4));
    eprintln!("mean coverage {:.2} %, mean changed {:.2} %", covered * 100.0, changed * 100.0);
    assert!(covered <= tight * changed, "{base_method:?}: the mask covers {covered} for {changed} changed");
    // Slots are reused: 6 fixed + 5 alive at the peak fit in the first 16, never doubled.
    let (capacity, growths) = a.volumetrics.object_capacity().unwrap();
    eprintln!("store: {capacity} slots, {growths} growths (slots, caster arrays, silhouette lists)");
    assert_eq!(capacity, 16, "slots reused, no reallocation");
}

#[test]
fn the_object_store_doubles_and_keeps_every_object() {
    // 40 objects added after the first frame: the store doubles 16 → 32 → 64 (two
    // reallocations, not 40 rebuilds); the frame after is masked and bit-exact against a
    // fresh full recompute, so no object's uniform was lost in the copies.
    let ctx = common::gpu();
    let mut scene = host::scene(SIZE);
    for o in &mut scene.objects {
        o.motion = None;
    }
    let (exact, full) = exact_and_full(&scene, crepuscular::DEFAULT_BASE);
    let mut a = Host::new(&ctx.device, &ctx.queue, scene.clone(), SIZE, HDR, exact).unwrap();
    frame(&ctx, &mut a, 0);
    let mut with_all = scene.clone();
    for n in 0..40 {
        let o = spawned(1000 + n);
        a.add_object(o.clone()).unwrap();
        with_all.objects.push(o);
    }
    let mut b = Host::new(&ctx.device, &ctx.queue, with_all, SIZE, HDR, full).unwrap();
    let (la, oa, ta) = frame(&ctx, &mut a, 1);
    let (lb, ob, _) = frame(&ctx, &mut b, 1);
    assert!(!ta.full, "adding objects keeps the history");
    assert_eq!(compare_bits(&la, &lb).differing, 0);
    assert_eq!(oa, ob);
    assert_eq!(a.volumetrics.object_capacity().unwrap(), (64, 2));
    a.volumetrics.collect_all().unwrap();
    b.volumetrics.collect_all().unwrap();
    ctx.take_uncaptured().unwrap();
}
