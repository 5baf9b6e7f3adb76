// Temporal mask → compact tile list (docs/ALGORITHM.md, "Temporal reuse"). One workgroup per 8×8 tile of scattering
// pixels; each pixel that needs recomputing sets its bit in the tile's 64-bit pixel mask, and a
// tile with any bit set is listed (the scattering pass then recomputes exactly those pixels):
// ALL: every pixel (full recompute, and the reference path of `--check`);
// EXACT: a pixel whose ray inputs changed since the last frame: its ds, d_front, d_back (bit-wise),
// or a shadow-map texel that one of its lookups reads (tested through the changed-texel pyramid
// along the ray's light-space footprint, PCF footprint included), at one of three precisions,
// each a superset of the pixels that change (so each reuses bit-exactly), dearer to test as it
// gets tighter: COARSE (the whole ray's footprint), RUNS (the footprints of the planning lookups
// and of 8 runs of marched samples), FINE (the flagged runs looked up sample by sample);
// THESIS: a pixel the thesis's raster covered.
// EXACT with ANALYTIC (adaptive over analytic): a pixel whose ds changed, or whose walk may read
// a hierarchy cell or texel whose comparison with the ray's depth changed: the changed-texel
// pyramid for the cells at and below the level tested, the hierarchy's changes (with every
// ancestor's) for those above it, along each face's walked part of the ray; COARSE in 8
// pieces, RUNS each flagged piece in 8 more, FINE each flagged one of those in 8 more.
// Listing appends (tile, mask bits) to `tiles` and counts the tile into an indirect dispatch.

struct DispatchArgs {
    x: atomic<u32>,
    y: u32,
    z: u32,
};

@group(1) @binding(0) var<storage, read_write> tiles: array<u32>;
@group(1) @binding(1) var<storage, read_write> dispatch: DispatchArgs;
#ifdef EXACT
@group(1) @binding(2) var surface: texture_2d<f32>;
@group(1) @binding(3) var surface_prev: texture_2d<f32>;
@group(1) @binding(4) var d_front_tex: texture_2d<f32>;
@group(1) @binding(5) var d_front_prev: texture_2d<f32>;
@group(1) @binding(6) var d_back_tex: texture_2d<f32>;
@group(1) @binding(7) var d_back_prev: texture_2d<f32>;
@group(1) @binding(8) var changed: texture_2d_array<u32>;
@group(1) @binding(11) var shadow_prev: texture_depth_2d_array;

// The interval of depths (nearest, farthest) over which a comparison against a texel of face
// `face` in [lo, hi] (level-0 texel coordinates) changed its result (empty, (+∞, 0), if none),
// read at the coarsest level where the range spans at most 2×2 texels.
fn range_changed_depths(face: u32, lo_in: vec2<i32>, hi_in: vec2<i32>) -> vec2<f32> {
    let n = i32(frame.shadow.y);
    let lo = clamp(lo_in, vec2<i32>(0), vec2<i32>(n - 1));
    let hi = clamp(hi_in, vec2<i32>(0), vec2<i32>(n - 1));
    return cells_depths(changed, face, lo, hi, covering_level(lo, hi));
}

// The coarsest level of the changed-texel pyramid where the texel range [lo, hi] spans at most
// 2×2 cells: extent < 2^level guarantees at most 2 cells per axis.
fn covering_level(lo: vec2<i32>, hi: vec2<i32>) -> i32 {
    let top = i32(textureNumLevels(changed)) - 1;
    let extent = u32(max(hi.x - lo.x, hi.y - lo.y));
    return min(select(i32(firstLeadingBit(extent)) + 1, 0, extent <= 1u), top);
}

// The hull of the depth intervals of `pyramid`'s cells of 2^level texels covering the texel
// range [lo, hi]. The changed-texel pyramid's mip 0 is texels, the hierarchy's (and its
// changes') 2×2 blocks: one mip fewer, so level l is mip l − (the difference in mip counts).
fn cells_depths(pyramid: texture_2d_array<u32>, face: u32, lo: vec2<i32>, hi: vec2<i32>, level: i32) -> vec2<f32> {
    let mip = level - i32(textureNumLevels(changed)) + i32(textureNumLevels(pyramid));
    let a = lo >> vec2<u32>(u32(level));
    let b = hi >> vec2<u32>(u32(level));
    var depths = vec2<u32>(0x7f800000u, 0u);
    for (var y = a.y; y <= b.y; y = y + 1) {
        for (var x = a.x; x <= b.x; x = x + 1) {
            let t = textureLoad(pyramid, vec2<i32>(x, y), i32(face), mip).xy;
            depths = vec2<u32>(min(depths.x, t.x), max(depths.y, t.y));
        }
    }
    return bitcast<vec2<f32>>(depths);
}

// A point in light space: its continuous texel coordinate in the face (the PCF footprint is
// floor(t) and floor(t) + 1) and its depth (what light_visibility compares).
struct LightPoint {
    texel: vec2<f32>,
    depth: f32,
};

// The light-space point of clip-space position c.
fn light_point(c: vec4<f32>) -> LightPoint {
    let w = max(c.w, 1e-20);
    let uv = (c.xy / w) * vec2<f32>(0.5, -0.5) + vec2<f32>(0.5);
    // Depth clamped at 1 as visibility_in clamps it (points past the far plane).
    return LightPoint(uv * frame.shadow.y - vec2<f32>(0.5), min(c.z / w, 1.0));
}

// Whether a lookup on the segment [a, b] (one face) may compare differently: it reads a changed
// texel at a depth inside that texel's interval of changed results. Perspective maps the segment
// to a 2D segment inside one face, so the bounding box of the projected ends covers every lookup
// on it (one texel of margin covers rounding in the projection), and depth is monotonic along
// it, so its ends bound its depths (1e-6 of margin covers rounding between this and the lookup).
fn box_changed(a: LightPoint, b: LightPoint, face: u32) -> bool {
    let lo = vec2<i32>(floor(min(a.texel, b.texel))) - vec2<i32>(1);
    let hi = vec2<i32>(floor(max(a.texel, b.texel))) + vec2<i32>(2);
    let changed = range_changed_depths(face, lo, hi);
    return max(a.depth, b.depth) + 1e-6 >= changed.x && min(a.depth, b.depth) - 1e-6 <= changed.y;
}

// The ray's segment [x0, x1] inside one face: the whole box first (one coarse test clears most
// rays), then, where it is flagged, 8 pieces to keep the boxes tight. The map from world to clip
// space is linear, so the pieces' ends are interpolated in clip space: two matrix products per
// segment. With `record`, every piece is tested and the flagged ones are marked in
// `flagged_bins` (the first flagged piece decides otherwise).
fn face_segment_changed(x0: f32, x1: f32, face: u32, record: bool) -> bool {
    let m = frame.light_clip_from_world[face];
    let ca = m * vec4<f32>(ray_eye + ray_dir * x0, 1.0);
    let cb = m * vec4<f32>(ray_eye + ray_dir * x1, 1.0);
    var start = light_point(ca);
    if !box_changed(start, light_point(cb), face) {
        return false;
    }
    let pieces = 8u;
    var any = false;
    for (var k = 1u; k <= pieces; k = k + 1u) {
        let end = light_point(mix(ca, cb, f32(k) / f32(pieces)));
        if box_changed(start, end, face) {
            if !record {
                return true;
            }
            any = true;
            flagged_bins = flagged_bins | bins_of(mix(x0, x1, f32(k - 1u) / f32(pieces)), mix(x0, x1, f32(k) / f32(pieces)));
        }
        start = end;
    }
    return any;
}

// The parameter interval of a + t·(b − a), t ∈ [0, 1], inside cube face `face`'s frustum
// (|v_j| ≤ ±v_axis for the other two axes, v relative to the light), widened by 1e-4 so that
// ties at face edges belong to both faces.
fn face_interval(a: vec3<f32>, b: vec3<f32>, face: u32) -> vec2<f32> {
    let va = a - frame.light_position.xyz;
    let dv = b - a;
    let axis = face / 2u;
    let sign = select(1.0, -1.0, (face & 1u) == 1u);
    var lo = 0.0;
    var hi = 1.0;
    for (var j = 0u; j < 3u; j = j + 1u) {
        if j == axis {
            continue;
        }
        for (var side = 0u; side < 2u; side = side + 1u) {
            let sj = select(1.0, -1.0, side == 1u);
            // c0 + c1·t ≥ 0 with c = sign·v_axis − sj·v_j.
            let c0 = sign * va[axis] - sj * va[j];
            let c1 = sign * dv[axis] - sj * dv[j];
            if abs(c1) < 1e-12 {
                if c0 < -1e-6 {
                    return vec2<f32>(1.0, 0.0);
                }
            } else if c1 > 0.0 {
                lo = max(lo, -c0 / c1 - 1e-4);
            } else {
                hi = min(hi, -c0 / c1 + 1e-4);
            }
        }
    }
    return vec2<f32>(max(lo, 0.0), min(hi, 1.0));
}

// The pixel's ray (eye + x·dir) and, for a point light, the interval of x inside each cube
// face's frustum over the whole stretch the mask tests (set once per pixel by set_ray: each
// segment of the ray is then clipped to the faces by two comparisons, not six plane tests).
var<private> ray_eye: vec3<f32>;
var<private> ray_dir: vec3<f32>;
var<private> ray_faces: array<vec2<f32>, 6>;
// The stretch cut into 32 bins, and the bins where the whole stretch's test flagged a piece:
// a later segment test (the runs) is needed only where it meets a flagged bin.
var<private> ray_stretch: vec2<f32>;
var<private> flagged_bins: u32;

// The bins that [x0, x1] meets (bin() is monotonic in x, so two overlapping segments share one).
fn bins_of(x0: f32, x1: f32) -> u32 {
    let scale = 32.0 / max(ray_stretch.y - ray_stretch.x, 1e-20);
    let b0 = u32(clamp(floor((x0 - ray_stretch.x) * scale), 0.0, 31.0));
    let b1 = u32(clamp(floor((x1 - ray_stretch.x) * scale), 0.0, 31.0));
    let upto = select((2u << b1) - 1u, 0xffffffffu, b1 == 31u);
    return upto & ~((1u << b0) - 1u);
}

fn set_ray(eye: vec3<f32>, dir: vec3<f32>, x0: f32, x1: f32) {
    ray_eye = eye;
    ray_dir = dir;
    ray_stretch = vec2<f32>(x0, x1);
    flagged_bins = 0u;
    if frame.shadow.x > 1.5 {
        for (var face = 0u; face < 6u; face = face + 1u) {
            let t = face_interval(eye + dir * x0, eye + dir * x1, face);
            ray_faces[face] = vec2<f32>(mix(x0, x1, t.x), mix(x0, x1, t.y));
        }
    }
}

// Whether a texel read by a lookup anywhere on the ray's segment [x0, x1] (inside the stretch
// given to set_ray) may compare differently. Perspective maps the segment to a 2D segment inside
// each face it crosses, so the bounding box of the projected ends covers every lookup there; a
// point light's segment is clipped to each cube face it passes through (the faces' intervals
// are widened, so ties at face edges belong to both).
fn segment_changed(x0: f32, x1: f32, record: bool) -> bool {
    if frame.shadow.x < 1.5 {
        return face_segment_changed(x0, x1, 0u, record);
    }
    var any = false;
    for (var face = 0u; face < 6u; face = face + 1u) {
        let lo = max(x0, ray_faces[face].x);
        let hi = min(x1, ray_faces[face].y);
        if hi >= lo && face_segment_changed(lo, hi, face, record) {
            if !record {
                return true;
            }
            any = true;
        }
    }
    return any;
}

// Whether the lookup at p gives another value through last frame's map (bit-wise).
fn lookup_changed(p: vec3<f32>) -> bool {
    return bitcast<u32>(light_visibility(p)) != bitcast<u32>(visibility_in(shadow_prev, p));
}

// Whether one of the plan's deciding lookups (whose values the plan kept) gives another value
// through last frame's map; the eye-side one only with `start` (it depends on the eye and the
// direction alone, so both plans of a pixel make the same one).
fn plan_lookups_changed(plan: RayPlan, eye: vec3<f32>, dir: vec3<f32>, start: bool) -> bool {
    let p = eye + dir * plan.start_lookup;
    let q = eye + dir * plan.back_lookup;
    return (start && plan.start_lookup >= 0.0
        && bitcast<u32>(plan.start_visibility) != bitcast<u32>(visibility_in(shadow_prev, p)))
        || (plan.back_lookup >= 0.0 && bitcast<u32>(plan.back_visibility) != bitcast<u32>(visibility_in(shadow_prev, q)));
}

// Whether a marched sample's lookup may give another value than last frame. The samples are
// taken in 8 runs; a run whose light-space footprint misses the changed texels' depths (one
// pyramid test, refined in pieces) is skipped; a flagged run decides (RUNS) or is looked up in
// both maps, sample by sample (FINE). On dragon RUNS covers about 1.7× the pixels that change,
// FINE 1.04× (docs/BENCHMARKS.md).
fn samples_changed(plan: RayPlan, eye: vec3<f32>, dir: vec3<f32>, jitter: f32) -> bool {
    let count = plan.k1 - plan.k0;
    let runs = min(8u, count);
    for (var r = 0u; r < runs; r = r + 1u) {
        let i0 = plan.k0 + count * r / runs;
        let i1 = plan.k0 + count * (r + 1u) / runs;
        let x0 = sample_x(plan, i0, jitter);
        let x1 = sample_x(plan, i1 - 1u, jitter);
        if (bins_of(x0, x1) & flagged_bins) == 0u || !segment_changed(x0, x1, false) {
            continue;
        }
#ifdef FINE
        for (var i = i0; i < i1; i = i + 1u) {
            if lookup_changed(eye + dir * sample_x(plan, i, jitter)) {
                return true;
            }
        }
#else
        return true;
#endif
    }
    return false;
}

#ifdef ANALYTIC
// Per cell of the analytic walk's min/max hierarchy (mip l − 1 holds cells of 2^l texels): the
// depths whose comparison with its bounds or any ancestor's changed (passes/hierarchy_changes.rs).
@group(1) @binding(12) var hierarchy_changes: texture_2d_array<u32>;

// Whether the walk over the segment [a, b] (one face) may decide differently at a cell or texel
// it reads. The texels and cells it may read there are those under the segment's footprint
// (one texel of margin covers rounding, and the box filter's walks at texel offsets ±½, which
// read texels floor(x ± ½), within one of floor(x)), and their ancestors. At and below the level where the
// bounding box spans 2×2 cells the changed-texel pyramid bounds their changed comparisons (a
// block's min or max moves only between depths of its changed texels), above it the
// hierarchy's changes of those 2×2 cells' ancestors; the segment's depths lie between its
// ends' (1e-6 of margin for rounding, as box_changed).
fn walk_box_changed(a: LightPoint, b: LightPoint, face: u32) -> bool {
    let n = i32(frame.shadow.y);
    let lo = clamp(vec2<i32>(floor(min(a.texel, b.texel))) - vec2<i32>(1), vec2<i32>(0), vec2<i32>(n - 1));
    let hi = clamp(vec2<i32>(floor(max(a.texel, b.texel))) + vec2<i32>(2), vec2<i32>(0), vec2<i32>(n - 1));
    let level = covering_level(lo, hi);
    let near = min(a.depth, b.depth) - 1e-6;
    let far = max(a.depth, b.depth) + 1e-6;
    let below = cells_depths(changed, face, lo, hi, level);
    let above = cells_depths(hierarchy_changes, face, lo, hi, max(level, 1));
    return (far >= below.x && near <= below.y) || (far >= above.x && near <= above.y);
}

// The flagged ones of `count` (≤ 32) equal pieces of the segment between clip-space points ca
// and cb of face `face`, as bits.
fn walk_pieces_changed(ca: vec4<f32>, cb: vec4<f32>, face: u32, count: u32) -> u32 {
    var flags = 0u;
    var start = light_point(ca);
    for (var k = 1u; k <= count; k = k + 1u) {
        let end = light_point(mix(ca, cb, f32(k) / f32(count)));
        if walk_box_changed(start, end, face) {
            flags = flags | (1u << (k - 1u));
        }
        start = end;
    }
    return flags;
}

// Whether the walk of the ray's part [x0, x1] in face `face` may read a changed comparison:
// the whole part, then 8 pieces (COARSE), each flagged piece in 8 (RUNS), each flagged one of
// those in 8 (FINE). A point whose comparison changed flags every piece containing it, so
// refining only ever clears pieces that cannot matter.
fn walk_segment_changed(x0: f32, x1: f32, face: u32) -> bool {
    let m = frame.light_clip_from_world[face];
    let ca = m * vec4<f32>(ray_eye + ray_dir * x0, 1.0);
    let cb = m * vec4<f32>(ray_eye + ray_dir * x1, 1.0);
    if !walk_box_changed(light_point(ca), light_point(cb), face) {
        return false;
    }
    let flags = walk_pieces_changed(ca, cb, face, 8u);
#ifdef COARSE
    return flags != 0u;
#else
    for (var k = 0u; k < 8u; k = k + 1u) {
        if (flags & (1u << k)) == 0u {
            continue;
        }
        let pa = mix(ca, cb, f32(k) / 8.0);
        let pb = mix(ca, cb, f32(k + 1u) / 8.0);
        let sub = walk_pieces_changed(pa, pb, face, 8u);
#ifdef RUNS
        if sub != 0u {
            return true;
        }
#else
        for (var j = 0u; j < 8u; j = j + 1u) {
            if (sub & (1u << j)) != 0u
                && walk_pieces_changed(mix(pa, pb, f32(j) / 8.0), mix(pa, pb, f32(j + 1u) / 8.0), face, 8u) != 0u {
                return true;
            }
        }
#endif
    }
    return false;
#endif
}

// Whether the walk of face `face` over [a, b] may read a changed comparison. The walk goes on
// past the far plane (its depth clamped to 1, as light_point clamps it), to infinity for a sky
// ray (b at FAR: the footprint ends at the vanishing point). Each end is widened by 1 mm + 1e-4
// of its own distance against rounding between this and the walk.
fn walked_face_changed(face: u32, a: f32, b: f32) -> bool {
    if b < a {
        return false;
    }
    return walk_segment_changed(a - (1e-3 + 1e-4 * abs(a)), b + (1e-3 + 1e-4 * abs(b)), face);
}

// Whether the analytic value of the pixel's ray (eye + t·dir, surface at ds) may change: its ds
// was compared before; the walk reads the shadow map over the ray's stretch in the medium inside
// the cone, [max(entry, cone in), min(end, cone out)] (analytic.wgsl's scatter_value, the same
// arithmetic; a point light's six faces each over its pyramid's part), nothing else.
fn walk_reads_changed(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> bool {
    ray_eye = eye;
    ray_dir = dir;
    let extent = eye_extent(eye, dir, ds);
    let cone = cone_interval(eye, dir);
    let a = max(extent.x, cone.x);
    let b = min(extent.z, cone.y);
    if b <= a {
        return false;
    }
    if frame.shadow.x < 1.5 {
        return walked_face_changed(0u, a, b);
    }
    let w = eye - frame.light_position.xyz;
    for (var face = 0u; face < 6u; face = face + 1u) {
        // Widened like the part walked: a tie at a face edge belongs to both.
        let span = cube_face_span(face, w, dir, a, b);
        let lo = max(a, span.x - (1e-3 + 1e-4 * abs(span.x)));
        let hi = min(b, span.y + (1e-3 + 1e-4 * abs(span.y)));
        if walked_face_changed(face, lo, hi) {
            return true;
        }
    }
    return false;
}
#endif

fn pixel_needs_update(id: vec2<u32>) -> bool {
    let full = vec2<i32>(scatter_pixel(id));
    let ds = textureLoad(surface, full, 0).w;
    if bitcast<u32>(ds) != bitcast<u32>(textureLoad(surface_prev, full, 0).w) {
        return true;
    }
    var plan: RayPlan;
    let eye = frame.eye.xyz;
    let dir = camera_ray(vec2<f32>(full) + vec2<f32>(0.5));
#ifdef ANALYTIC
    return walk_reads_changed(eye, dir, ds);
#else
    // Every lookup of the pixel lies on its marched stretch in the medium (eye_extent) inside the
    // cone: if that whole stretch misses the changed texels' depths, only the distances can
    // still matter.
    let cone = cone_interval(eye, dir);
    let extent = eye_extent(eye, dir, ds);
    let ray_lo = max(cone.x, extent.x);
    let ray_hi = min(cone.y, extent.y);
    // Every sample and planning lookup lies inside [ray_lo, ray_hi]; 0.01 of margin.
    let stretch = vec2<f32>(max(ray_lo - 0.01, 0.0), ray_hi + 0.01);
    set_ray(eye, dir, stretch.x, stretch.y);
#ifdef COARSE
    let ray_clean = ray_hi < ray_lo || !segment_changed(stretch.x, stretch.y, false);
#else
    let ray_clean = ray_hi < ray_lo || !segment_changed(stretch.x, stretch.y, true);
#endif
#ifdef HYBRID
    let front = textureLoad(d_front_tex, full, 0).x;
    let back = textureLoad(d_back_tex, full, 0).x;
    let front_prev = textureLoad(d_front_prev, full, 0).x;
    let back_prev = textureLoad(d_back_prev, full, 0).x;
    let same_distances = bitcast<u32>(front) == bitcast<u32>(front_prev) && bitcast<u32>(back) == bitcast<u32>(back_prev);
    if ray_clean && same_distances {
        return false;
    }
#ifdef COARSE
    return true;
#else
    plan = plan_hybrid(eye, dir, ds, front, back);
    if plan_lookups_changed(plan, eye, dir, true) {
        return true;
    }
    // d_front, d_back matter only through the plan they give (which cells are marched, which
    // ends are lit). Last frame's plan is re-derived from last frame's distances with this
    // frame's map, which is last frame's map wherever its lookups' texels did not change.
    if !same_distances {
        let before = plan_hybrid(eye, dir, ds, front_prev, back_prev);
        if plan_lookups_changed(before, eye, dir, false) || before.k0 != plan.k0 || before.k1 != plan.k1
            || before.all_analytic != plan.all_analytic || before.tail_lit != plan.tail_lit {
            return true;
        }
    }
#endif
#else
    if ray_clean {
        return false;
    }
#ifdef COARSE
    return true;
#else
    plan = plan_naive(eye, dir, ds);
    plan.cone = cone;
#endif
#endif
#ifndef COARSE
    if ray_clean {
        return false;
    }
    return plan.k1 > plan.k0 && samples_changed(plan, eye, dir, pixel_jitter(vec2<u32>(full)));
#endif
#endif
}
#endif

// Per-tile pixel masks, two words per tile (bit i: pixel (i % 8, i / 8) of the tile): set by
// the mask (global atomics, no workgroup barrier: lavapipe runs barriers slowly), read by the
// compaction and by the stencil form of the masked pass.
@group(1) @binding(9) var<storage, read_write> tile_flags: array<atomic<u32>>;

fn set_pixel(tile: vec2<u32>, bit: u32) {
    let grid = (scatter_size() + vec2<u32>(7u)) / 8u;
    atomicOr(&tile_flags[2u * (tile.y * grid.x + tile.x) + (bit >> 5u)], 1u << (bit & 31u));
}

#ifdef THESIS
// The thesis's mask (its §4.1–4.2, §5.1): the moving objects and their shadow volumes at the
// previous and current poses, rasterised with the depth test off (passes/thesis_mask.rs).
@group(1) @binding(10) var thesis_mask: texture_2d<f32>;

@compute @workgroup_size(8, 8, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_index) bit: u32,
) {
    if all(id.xy < scatter_size()) && textureLoad(thesis_mask, vec2<i32>(scatter_pixel(id.xy)), 0).x > 0.0 {
        set_pixel(group.xy, bit);
    }
}
#endif

#ifdef EXACT
@compute @workgroup_size(8, 8, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_index) bit: u32,
) {
    if all(id.xy < scatter_size()) && pixel_needs_update(id.xy) {
        set_pixel(group.xy, bit);
    }
}
#endif

// Compaction: one invocation per tile appends the tiles with a pixel set (ALL: every tile,
// every pixel) to the list, three words each (x | y << 16, then the two mask words), and
// counts them into the indirect dispatch.
@compute @workgroup_size(64, 1, 1)
fn compact(@builtin(global_invocation_id) id: vec3<u32>) {
    let grid = (scatter_size() + vec2<u32>(7u)) / 8u;
    if id.x >= grid.x * grid.y {
        return;
    }
#ifdef ALL
    let bits = vec2<u32>(0xffffffffu);
    atomicStore(&tile_flags[2u * id.x], bits.x);
    atomicStore(&tile_flags[2u * id.x + 1u], bits.y);
#else
    let bits = vec2<u32>(atomicLoad(&tile_flags[2u * id.x]), atomicLoad(&tile_flags[2u * id.x + 1u]));
    if all(bits == vec2<u32>(0u)) {
        return;
    }
#endif
    let slot = atomicAdd(&dispatch.x, 1u);
    tiles[3u * slot] = (id.x % grid.x) | ((id.x / grid.x) << 16u);
    tiles[3u * slot + 1u] = bits.x;
    tiles[3u * slot + 2u] = bits.y;
}
