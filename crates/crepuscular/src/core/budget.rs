//! The GPU memory a core will allocate, computed before any GPU object is made (issue 24, item
//! 13): every texture and buffer [`Core::build`](super::Core) makes for a scene's light, the
//! options and the image size, listed with its dimensions, and checked against the device's
//! limits (each texture's side, layers and bytes) and against the memory budget
//! ([`RenderOptions::memory_budget`], default [`crate::options::DEFAULT_MEMORY_BUDGET`]). A refusal is
//! [`Error::OverBudget`], naming what was asked, the estimate and its largest parts, the limit
//! or budget, and what to change (the largest `shadow_map_size` that fits, a smaller image, or
//! a larger budget).
//!
//! The estimate is an upper bound of what the core allocates: each texture at its full mip
//! chain and texel size (no compression, no driver padding beyond a 4-byte texel for the 1-byte
//! formats), each growing array at twice what it holds (they double), every edge of a mesh
//! counted as a silhouette candidate of every caster object, and the uniforms and small
//! buffers as a flat [`SMALL`]. The unit test `the_estimate_bounds_what_the_core_allocates`
//! compares it with wgpu's own memory counters for every method, light kind and option that
//! adds a pass.
//!
//! No paper: plumbing.

use std::collections::HashSet;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::options::{MaskKind, MaskedPass, Method, RenderOptions};
use crate::physics::airlight::FTable;
use crate::scene::rules::SHADOW_MAP_SIZES;
use crate::scene::{LightKind, Mesh, Scene};

/// What the uniforms, query sets and the other small buffers come to at most (bytes): frame
/// and face uniforms, the timestamp ring, the indirect arguments, and wgpu's own buffers for
/// validating indirect draws (wgpu-core's `indirect_validation`: pairs of 1 MB buffers made at
/// the first indirect draw, 1.8 MB measured on lavapipe).
pub const SMALL: u64 = 4 << 20;

/// One texture (or `copies` alike) that a core makes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannedTexture {
    /// What it is, in words.
    pub what: &'static str,
    /// Width and height of mip 0.
    pub size: [u32; 2],
    /// Array layers.
    pub layers: u32,
    /// Mip levels.
    pub mips: u32,
    /// Bytes per texel (at least 4: see the module documentation).
    pub texel_bytes: u64,
    /// How many alike (2 for a pair kept for the temporal history).
    pub copies: u64,
}

impl PlannedTexture {
    /// Bytes of one copy, every mip level.
    pub fn bytes(&self) -> u64 {
        let [w, h] = self.size.map(u64::from);
        (0..self.mips).map(|l| (w >> l).max(1) * (h >> l).max(1)).sum::<u64>() * self.layers as u64 * self.texel_bytes
    }
}

/// The GPU memory a core (and, for [`crate::Renderer`], its harness) will allocate: see the
/// [module documentation](self).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// The textures.
    pub textures: Vec<PlannedTexture>,
    /// The buffers that grow with the image, the objects or the options: what each is, and its
    /// bytes (all copies).
    pub buffers: Vec<(&'static str, u64)>,
}

impl MemoryEstimate {
    /// The bytes of everything, with [`SMALL`] for the small buffers.
    pub fn total(&self) -> u64 {
        self.textures.iter().map(|t| t.bytes() * t.copies).sum::<u64>()
            + self.buffers.iter().map(|(_, b)| b).sum::<u64>()
            + SMALL
    }

    /// The largest parts, largest first, for a message: `"changed-texel pyramid 4.3 GB, …"`.
    fn largest_parts(&self, n: usize) -> String {
        let mut parts: Vec<(String, u64)> = self
            .textures
            .iter()
            .map(|t| {
                let name = if t.copies > 1 { format!("{} (x{})", t.what, t.copies) } else { t.what.to_string() };
                (name, t.bytes() * t.copies)
            })
            .chain(self.buffers.iter().map(|(w, b)| (w.to_string(), *b)))
            .collect();
        parts.sort_by_key(|p| std::cmp::Reverse(p.1));
        parts.iter().take(n).map(|(w, b)| format!("{w} {}", bytes(*b))).collect::<Vec<_>>().join(", ")
    }
}

/// `bytes` for a message: `671.1 MB (640 MiB)` style, decimal with the binary in brackets
/// when it is a round number of MiB.
pub fn bytes(b: u64) -> String {
    let decimal = if b >= 1_000_000_000 {
        format!("{:.2} GB", b as f64 / 1e9)
    } else if b >= 1_000_000 {
        format!("{:.1} MB", b as f64 / 1e6)
    } else {
        format!("{:.1} kB", b as f64 / 1e3)
    };
    if b >= 1 << 20 && b.is_multiple_of(1 << 20) {
        format!("{decimal} ({} MiB)", b >> 20)
    } else {
        decimal
    }
}

/// Mip levels of a full chain down to 1×1 from a power-of-two `size`.
fn levels(size: u32) -> u32 {
    size.ilog2() + 1
}

/// The objects' GPU buffers (bytes, an upper bound): per distinct mesh its vertices and
/// indices (12 bytes each per vertex and triangle) and, for a caster mesh, its positions and
/// edges in the caster arrays (12 and 16 bytes, at most 3 edges per triangle; the arrays double,
/// so twice that); per caster object its edges in the silhouette lists (8 bytes per entry,
/// doubling, two lists under the thesis mask); the object uniforms (two buffers of 256 bytes
/// per slot, doubling from 16 slots); the caster arrays' and lists' first allocations.
pub(crate) fn geometry_bytes<'a>(objects: impl IntoIterator<Item = (&'a Arc<Mesh>, bool)>) -> u64 {
    let mut seen = HashSet::new();
    let (mut meshes, mut casters, mut entries, mut count) = (0u64, 0u64, 0u64, 0u64);
    for (mesh, casts) in objects {
        let (v, t) = (mesh.positions.len() as u64, mesh.triangles.len() as u64);
        let first = seen.insert(Arc::as_ptr(mesh));
        if first {
            meshes += 12 * v + 12 * t;
        }
        if casts {
            // A mesh placed once in the caster arrays however many objects use it (the bound
            // counts it again only if it is also a non-caster's: harmless).
            if first {
                casters += 2 * (12 * v + 16 * 3 * t);
            }
            entries += 3 * t;
        }
        count += 1;
    }
    let slots = (2 * count).max(16);
    // The silhouette lists: the casters' list and, under the thesis mask, the previous poses'.
    let lists = 2 * 2 * 8 * entries.max(1024);
    meshes + casters + lists + 2 * 256 * slots + 4096 * (12 + 16)
}

/// The harness's (the [`crate::Renderer`]'s) own allocations at `size` with `antialias` samples
/// per pixel side: its tone map's HDR and LDR targets, the read-back of the HDR one (a staging
/// buffer and the copy in memory) and, antialiased, the samples' targets and the edges' buffers.
pub(crate) fn harness(size: [u32; 2], antialias: u32) -> (Vec<PlannedTexture>, Vec<(&'static str, u64)>) {
    let target = |what, texel_bytes| PlannedTexture { what, size, layers: 1, mips: 1, texel_bytes, copies: 1 };
    let padded = (size[0] as u64 * 16).div_ceil(256) * 256 * size[1] as u64;
    let mut textures = vec![target("tone map HDR", 16), target("tone map LDR", 4)];
    let mut buffers = vec![("HDR read-back", 2 * padded)];
    if antialias > 1 {
        let samples = [size[0] * antialias, size[1] * antialias];
        let sampled =
            |what, texel_bytes| PlannedTexture { what, size: samples, layers: 1, mips: 1, texel_bytes, copies: 1 };
        textures.extend([sampled("antialias samples (Ls, ds)", 16), sampled("antialias samples depth", 4)]);
        buffers.push(("antialias spans and corrections", size[0] as u64 * size[1] as u64 * (8 + 16)));
    }
    (textures, buffers)
}

/// The estimate for a light of `kind` with a `map`² shadow map and `options` (its image size
/// among them), with the objects' buffers given as `geometry` bytes ([`geometry_bytes`]).
#[cfg(test)]
pub(crate) fn estimate_at(kind: LightKind, map: u32, options: &RenderOptions, geometry: u64) -> MemoryEstimate {
    estimate(&[(kind, map, true)], options, geometry)
}

/// The estimate for `lights` (each its kind, shadow-map side and whether it is volumetric),
/// `options` and the objects' `geometry` bytes: each light's parts, and the shared ones once.
pub(crate) fn estimate(lights: &[(LightKind, u32, bool)], options: &RenderOptions, geometry: u64) -> MemoryEstimate {
    let adaptive = options.method == Method::Adaptive;
    let history = if adaptive { 2 } else { 1 };
    let method = options.scattering_method();
    let size = options.size;
    let s = options.scatter_scale.divisor();
    let scatter = [size[0].div_ceil(s), size[1].div_ceil(s)];
    let image = |what, texel_bytes, copies| PlannedTexture { what, size, layers: 1, mips: 1, texel_bytes, copies };
    let grid = |what, copies| PlannedTexture { what, size: scatter, layers: 1, mips: 1, texel_bytes: 16, copies };
    let mut textures = Vec::new();
    let mut buffers = vec![("objects", geometry)];
    for (kind, map, volumetric) in lights {
        let (map, volumetric) = (*map, *volumetric);
        let faces = match kind {
            LightKind::Point => 6,
            LightKind::Spot { .. } | LightKind::Directional { .. } => 1,
        };
        // Level 0 of the changed-texel pyramid: the map rounded up to a power of two; of the
        // min/max hierarchy: half that (passes/changed_texels.rs, passes/depth_bounds.rs).
        let p = map.next_power_of_two();
        let q = (p / 2).max(1);
        textures.push(PlannedTexture {
            what: "shadow map",
            size: [map, map],
            layers: faces,
            mips: 1,
            texel_bytes: 4,
            copies: history,
        });
        if !volumetric {
            continue;
        }
        // A pyramid over the faces, `side` at its base.
        let pyramid = |what, side, copies| PlannedTexture {
            what,
            size: [side, side],
            layers: faces,
            mips: levels(side),
            texel_bytes: 8,
            copies,
        };
        if method == Method::Analytic {
            textures.push(pyramid("min/max depth hierarchy", q, history));
        }
        if adaptive {
            textures.push(pyramid("changed-texel pyramid", p, 1));
            if method == Method::Analytic {
                textures.push(pyramid("hierarchy changes", q, 1));
            }
        }
        if method == Method::Hybrid {
            textures.push(image("shadow-volume distances", 4, 2 * history));
        }
        textures.push(grid("Lsctr", 1));
        if adaptive && method == Method::Hybrid && options.mask == MaskKind::Thesis {
            textures.push(image("thesis mask", 4, 1));
        }
        if adaptive && options.masked_pass == MaskedPass::Stencil {
            textures.push(PlannedTexture {
                what: "stencil",
                size: scatter,
                layers: 1,
                mips: 1,
                texel_bytes: 4,
                copies: 1,
            });
        }
        if adaptive {
            let tiles = (scatter[0].div_ceil(crate::options::TILE) * scatter[1].div_ceil(crate::options::TILE)) as u64;
            // The tile list and its pixel masks, and the ring of three read-backs of the list.
            buffers.push(("tile lists", 20 * tiles + 3 * (12 + 12 * tiles)));
        }
        if options.method == Method::Froxel {
            let grid = options.froxel.grid(size).iter().map(|&n| n as u64).product::<u64>() * 16;
            let copies = if options.froxel.history > 0.0 { 3 } else { 2 };
            buffers.push(("froxel grids", copies * grid));
        }
    }
    textures.push(image("surface (Ls, ds)", 16, history));
    textures.push(image("surface depth", 4, 1));
    // The lights' sum, and its two scratch targets from three volumetric lights on.
    let summed = if lights.iter().filter(|l| l.2).count() > 2 { 3 } else { 1 };
    textures.push(grid("Lsctr sum", summed));
    if s > 1 {
        textures.push(image("upsampled Lsctr", 16, 1));
    }
    if matches!(method, Method::Hybrid | Method::Analytic) {
        let table = [FTable::DEFAULT_NU, FTable::DEFAULT_NW];
        textures.push(PlannedTexture {
            what: "airlight table",
            size: table,
            layers: 1,
            mips: 1,
            texel_bytes: 4,
            copies: 1,
        });
    }
    MemoryEstimate { textures, buffers }
}

/// The largest single allocation (bytes) trusted on a device of `limits`: its `max_buffer_size`
/// (on Vulkan wgpu takes it from `maxMemoryAllocationSize`, capped at 2 GiB − 1 on Mesa), and
/// at least 1 GiB, the least `maxMemoryAllocationSize` Vulkan allows (a host that asked for
/// wgpu's default limits has a `max_buffer_size` of 256 MiB, which textures are not held to).
pub fn largest_allocation(limits: &wgpu::Limits) -> u64 {
    limits.max_buffer_size.max(1 << 30)
}

/// What the device cannot make of `e`: a texture side over `max_texture_dimension_2d`, layers
/// over `max_texture_array_layers`, or one texture over the [`largest_allocation`] (the buffers
/// are checked where they are made: `check_size`, `FroxelOptions::check_fits`, the object
/// store's arrays; wgpu does
/// not check that: the allocation fails and the texture is reported invalid only where it is
/// used, e.g. "Texture with 'temporal::changed texels' label is invalid" for a point light's
/// changed-texel pyramid of 6 × 8192² × 8 bytes × 4/3 = 4.3 GB on lavapipe's 2 GiB).
fn over_limits(e: &MemoryEstimate, limits: &wgpu::Limits) -> Option<String> {
    for t in &e.textures {
        let side = t.size[0].max(t.size[1]);
        if side > limits.max_texture_dimension_2d {
            return Some(format!(
                "the {} would be {}x{} texels, over this device's max_texture_dimension_2d {}",
                t.what, t.size[0], t.size[1], limits.max_texture_dimension_2d
            ));
        }
        if t.layers > limits.max_texture_array_layers {
            return Some(format!(
                "the {} would have {} layers, over this device's max_texture_array_layers {}",
                t.what, t.layers, limits.max_texture_array_layers
            ));
        }
        if t.bytes() > largest_allocation(limits) {
            return Some(format!(
                "the {} would be one texture of {} ({} layer(s) of {}x{}, {} mip level(s)), over the largest \
                 single allocation this device makes ({}: its max_buffer_size, at least 1 GiB)",
                t.what,
                bytes(t.bytes()),
                t.layers,
                t.size[0],
                t.size[1],
                t.mips,
                bytes(largest_allocation(limits))
            ));
        }
    }
    None
}

/// Checks `scene`'s lights with `options` (its image size among them) against `limits` and
/// `options.memory_budget`, before anything is made; `geometry` is the objects' buffers
/// ([`geometry_bytes`]) and `harness` adds the [`crate::Renderer`]'s own targets. Past it, the
/// error names the largest shadow-map size that fits every light (each light's map at most it).
pub(crate) fn check(
    limits: &wgpu::Limits,
    scene: &Scene,
    options: &RenderOptions,
    geometry: u64,
    harness_at: Option<([u32; 2], u32)>,
) -> Result<()> {
    let lights: Vec<&crate::scene::Light> = scene.lights.iter().map(|l| &l.light).collect();
    let map = lights.iter().map(|l| l.shadow_map_size).max().unwrap_or(*SHADOW_MAP_SIZES.start());
    let of = |cap: u32| {
        let at: Vec<_> = lights.iter().map(|l| (l.kind.clone(), l.shadow_map_size.min(cap), l.volumetric)).collect();
        let mut e = estimate(&at, options, geometry);
        if let Some((size, antialias)) = harness_at {
            let (t, b) = harness(size, antialias);
            e.textures.extend(t);
            e.buffers.extend(b);
        }
        e
    };
    let fits = |e: &MemoryEstimate| over_limits(e, limits).is_none() && e.total() <= options.memory_budget;
    let e = of(map);
    let limit = over_limits(&e, limits);
    let problem = match &limit {
        Some(why) => why.clone(),
        None if e.total() > options.memory_budget => format!(
            "the passes would allocate about {} of GPU memory (an upper-bound estimate; largest parts: {}), over \
             the memory budget of {} (memory_budget)",
            bytes(e.total()),
            e.largest_parts(4),
            bytes(options.memory_budget)
        ),
        None => return Ok(()),
    };
    // The largest shadow-map size that fits both (every part grows with it), for the message.
    let (lo, hi) = (*SHADOW_MAP_SIZES.start(), map.min(*SHADOW_MAP_SIZES.end()));
    let largest = fits(&of(lo)).then(|| {
        let (mut lo, mut hi) = (lo, hi);
        while lo < hi {
            let mid = lo + (hi - lo).div_ceil(2);
            if fits(&of(mid)) {
                lo = mid
            } else {
                hi = mid - 1
            }
        }
        lo
    });
    let kind = match lights.as_slice() {
        [one] => match one.kind {
            LightKind::Point => "point light (6 faces)".to_string(),
            LightKind::Spot { .. } => "spot light".to_string(),
            LightKind::Directional { .. } => "directional light".to_string(),
        },
        many => format!("scene of {} lights, the largest", many.len()),
    };
    let method = match options.method {
        Method::Adaptive => format!("adaptive over {}", options.base.name()),
        m => m.name().to_string(),
    };
    const RAISE: &str = "RenderOptions::memory_budget, Settings::memory_budget, --memory-budget";
    let change = match (largest, limit.is_some()) {
        (Some(n), true) => format!("take a light.shadow_map_size of at most {n}"),
        (Some(n), false) => {
            format!("take a light.shadow_map_size of at most {n}, a smaller image, or a larger memory budget ({RAISE})")
        }
        (None, _) => format!(
            "no shadow-map size fits at this image size: take a smaller image or scatter grid, or a larger memory \
             budget ({RAISE})"
        ),
    };
    Err(Error::OverBudget(format!(
        "a {kind} with a {map}x{map} shadow map under {method} at {}x{}: {problem}; {change}",
        options.size[0], options.size[1]
    )))
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::core::Core;
    use crate::gpu::context::ContextOptions;
    use crate::gpu::GpuContext;
    use crate::options::{Base, MaskKind, MaskedPass, ScatterScale};
    use crate::renderer::Renderer;
    use crate::scene::shapes::Shape;
    use crate::scene::{Camera, Light, Medium, Object};

    const SIZE: [u32; 2] = [96, 54];

    fn scene(light: Light) -> Scene {
        let camera = Camera::look_at(Vec3::new(0.0, 1.5, 4.0), Vec3::new(0.0, 0.5, 0.0), 55.0, SIZE);
        let medium = Medium::isotropic(Vec3::splat(0.01), Vec3::splat(0.2));
        let medium = match light.kind {
            LightKind::Directional { .. } => medium.in_box(Vec3::splat(-4.0), Vec3::splat(4.0)),
            _ => medium,
        };
        Scene::new("budget", camera, light, medium)
            .with_object(Object::new("floor", Shape::Box { size: Vec3::new(6.0, 0.1, 6.0) }).without_shadows())
            .with_object(Object::new("ball", Shape::Sphere { radius: 0.5, segments: 24, rings: 12 }).at(Vec3::Y))
    }

    fn lights() -> Vec<Light> {
        let at = Vec3::new(0.3, 2.5, 0.2);
        vec![
            Light::point(at, Vec3::splat(20.0)).with_shadow_map_size(100),
            Light::spot(at, Vec3::ZERO, 40.0, Vec3::splat(20.0)).with_shadow_map_size(300),
            Light::directional(Vec3::new(0.2, -1.0, 0.1), Vec3::splat(2.0)).with_shadow_map_size(128),
            // Large enough that the estimate's fixed parts (`SMALL`) do not dominate.
            Light::point(at, Vec3::splat(20.0)).with_shadow_map_size(1000),
        ]
    }

    fn options() -> Vec<RenderOptions> {
        let o = |method| RenderOptions::new(SIZE, method);
        // Over hybrid: the thesis mask and the stencil form below need its shadow volumes.
        let adaptive = RenderOptions { base: Base::Hybrid, ..o(Method::Adaptive) };
        vec![
            o(Method::Naive),
            o(Method::Hybrid),
            o(Method::Analytic),
            o(Method::Raymarch),
            o(Method::Froxel),
            adaptive,
            RenderOptions { mask: MaskKind::Thesis, masked_pass: MaskedPass::Stencil, ..adaptive },
            RenderOptions { base: Base::Analytic, ..adaptive },
            RenderOptions { scatter_scale: ScatterScale::from_divisor(2).unwrap(), ..adaptive },
            RenderOptions {
                froxel: crate::options::FroxelOptions { history: 0.5, ..Default::default() },
                ..o(Method::Froxel)
            },
        ]
    }

    fn allocated(ctx: &GpuContext) -> u64 {
        ctx.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        let c = ctx.device.get_internal_counters();
        (c.hal.buffer_memory.read() + c.hal.texture_memory.read()) as u64
    }

    #[test]
    fn the_estimate_bounds_what_the_core_allocates() {
        // wgpu's own memory counters (feature `counters`: what wgpu-hal allocated, at the
        // driver's sizes) before and after a renderer made and run for three frames, against
        // the estimate with the harness: never over it, and, once the shadow map dominates, not
        // far above it (the bound is useful). Every light kind, method and option that adds a
        // pass.
        let ctx = GpuContext::new(ContextOptions { validation: true })
            .expect("GPU tests need an adapter and do not skip (CI installs lavapipe)");
        for light in lights() {
            let scene = scene(light);
            // The harness's antialiased targets too (`Renderer::with_antialias`).
            let antialiased =
                [(RenderOptions::new(SIZE, Method::Analytic), 4), (RenderOptions::new(SIZE, Method::Naive), 2)];
            for (options, antialias) in options().into_iter().map(|o| (o, 1)).chain(antialiased) {
                if Core::supports(&scene, options.scattering_method()).is_err() {
                    continue;
                }
                let what = format!(
                    "{:?} {:?} base {:?} {:?} antialias {antialias}",
                    scene.lights[0].light.kind, options.method, options.base, options.mask
                );
                let before = allocated(&ctx);
                let mut r = Renderer::new(&ctx, &scene, options)
                    .and_then(|r| r.with_antialias(&ctx.device, &ctx.queue, &scene, antialias))
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                for k in 0..3 {
                    r.render(&ctx, &scene, k).unwrap();
                }
                r.read_radiance(&ctx).unwrap();
                let used = allocated(&ctx) - before;
                let mut e = estimate_at(
                    scene.lights[0].light.kind.clone(),
                    scene.lights[0].light.shadow_map_size,
                    &options,
                    Core::scene_geometry(&scene),
                );
                let (t, b) = harness(options.size, antialias);
                e.textures.extend(t);
                e.buffers.extend(b);
                let ratio = used as f64 / e.total() as f64;
                eprintln!("{what}: allocated {used}, estimate {} ({ratio:.2})", e.total());
                assert!(used <= e.total(), "{what}: allocated {used} bytes, over the estimate {}", e.total());
                if scene.lights[0].light.shadow_map_size >= 1000 {
                    assert!(ratio > 0.6, "{what}: allocated {used} bytes, under 60 % of the estimate {}", e.total());
                }
            }
        }
    }

    #[test]
    fn the_estimate_grows_with_the_map_and_its_parts_are_sized_as_built() {
        let options = RenderOptions { base: Base::Analytic, ..RenderOptions::new(SIZE, Method::Adaptive) };
        let e = estimate_at(LightKind::Point, 5000, &options, 0);
        let part = |what| e.textures.iter().find(|t| t.what == what).unwrap();
        // The pyramids of 8192 (the map rounded up to a power of two) and 4096, full chains.
        assert_eq!(part("changed-texel pyramid").size, [8192, 8192]);
        assert_eq!(part("changed-texel pyramid").mips, 14);
        assert_eq!(part("min/max depth hierarchy").size, [4096, 4096]);
        assert_eq!(part("shadow map").copies, 2);
        assert_eq!(part("shadow map").bytes(), 6 * 5000 * 5000 * 4);
        let mut last = 0;
        for map in (16..=8192).step_by(61) {
            let total = estimate_at(LightKind::Point, map, &options, 0).total();
            assert!(total >= last, "{map}");
            last = total;
        }
    }

    #[test]
    fn over_the_budget_or_the_largest_allocation_is_refused_with_what_fits() {
        // lavapipe's limits as the renderer asks for them: 2 GiB − 1 largest buffer.
        let limits =
            wgpu::Limits { max_buffer_size: (1 << 31) - 1, max_texture_dimension_2d: 16384, ..Default::default() };
        let point = |size| scene(Light::point(Vec3::new(0.0, 2.5, 0.0), Vec3::ONE).with_shadow_map_size(size));
        let adaptive_analytic =
            RenderOptions { base: Base::Analytic, ..RenderOptions::new([480, 270], Method::Adaptive) };
        let geometry = Core::scene_geometry(&point(16));
        // The case: the changed-texel pyramid of a point light over 4096 is one 4.3 GB
        // texture, over the largest allocation (the raw "'temporal::changed texels' is invalid").
        let e = check(&limits, &point(8192), &adaptive_analytic, geometry, None).unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, Error::OverBudget(_)), "{m}");
        for needle in ["point light", "8192x8192", "changed-texel pyramid", "largest single allocation", "at most 19"] {
            assert!(m.contains(needle), "«{m}» does not say «{needle}»");
        }
        // Raising the budget does not lift a device limit.
        let huge = RenderOptions { memory_budget: 1 << 40, ..adaptive_analytic };
        assert!(check(&limits, &point(8192), &huge, geometry, None)
            .unwrap_err()
            .to_string()
            .contains("largest single"));
        // Within the limits, over the budget: the estimate, the budget and what fits.
        for (method, largest) in [(Method::Naive, "at most 5"), (Method::Analytic, "at most 4")] {
            let options = RenderOptions::new([480, 270], method);
            let m = check(&limits, &point(8192), &options, geometry, Some(([480, 270], 1))).unwrap_err().to_string();
            for needle in ["GPU memory", "shadow map", "671.1 MB (640 MiB)", "memory_budget", largest] {
                assert!(m.contains(needle), "{method:?}: «{m}» does not say «{needle}»");
            }
        }
        // The size it names fits, one more does not.
        let m =
            check(&limits, &point(8192), &adaptive_analytic, geometry, Some(([480, 270], 1))).unwrap_err().to_string();
        let n: u32 =
            m.split("at most ").nth(1).unwrap().split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap();
        assert!(check(&limits, &point(n), &adaptive_analytic, geometry, Some(([480, 270], 1))).is_ok());
        assert!(check(&limits, &point(n + 1), &adaptive_analytic, geometry, Some(([480, 270], 1))).is_err());
        // A larger budget takes it.
        let big = RenderOptions { memory_budget: 16 << 30, ..RenderOptions::new([480, 270], Method::Analytic) };
        assert!(check(&limits, &point(8192), &big, geometry, None).is_ok());
        // A texture wider than the device's limit.
        let small = wgpu::Limits { max_texture_dimension_2d: 4096, ..limits.clone() };
        let m = check(&small, &point(8192), &big, geometry, None).unwrap_err().to_string();
        assert!(m.contains("max_texture_dimension_2d 4096") && m.contains("at most 4096"), "{m}");
    }
}
