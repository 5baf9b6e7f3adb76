// The changed decisions of the analytic method's min/max hierarchy (depth_bounds.wgsl), for the
// exact temporal mask over analytic (temporal_mask.wgsl, ANALYTIC). The walk (analytic.wgsl)
// reads a cell's (min, max) only through two comparisons of the ray's depth z over the cell's
// part: lit iff z ≤ min there, shadowed iff z > max. A comparison against min gives another
// result this frame only for z between last frame's and this frame's min, likewise for max; so
// each cell's own interval of "decision-changing" depths is the hull of [min0, min1] (if the
// min changed, bit-wise) and [max0, max1] (if the max changed), empty (+∞, 0) otherwise. Each
// cell here holds the hull of its own interval and of every ancestor's (built top-down): a ray
// crossing a cell crosses all its ancestors, which the walk may read (it starts at the top and
// climbs), so one read at the cell covers every coarser level. Bounds are stored as their bit
// patterns (non-negative floats order like their bits).

@group(0) @binding(0) var current: texture_2d_array<u32>;
@group(0) @binding(1) var previous: texture_2d_array<u32>;
@group(0) @binding(2) var changes: texture_storage_2d_array<rg32uint, write>;
@group(0) @binding(3) var parent: texture_2d_array<u32>;

// The cell's own interval of depths whose comparison with its bounds changed.
fn own(cell: vec2<i32>, layer: i32) -> vec2<u32> {
    let now = textureLoad(current, cell, layer, 0).xy;
    let before = textureLoad(previous, cell, layer, 0).xy;
    var v = vec2<u32>(0x7f800000u, 0u);
    if now.x != before.x {
        v = vec2<u32>(min(now.x, before.x), max(now.x, before.x));
    }
    if now.y != before.y {
        v = vec2<u32>(min(v.x, min(now.y, before.y)), max(v.y, max(now.y, before.y)));
    }
    return v;
}

// The coarsest level (one cell per face): its own interval.
@compute @workgroup_size(8, 8, 1)
fn top(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = textureDimensions(changes);
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    textureStore(changes, vec2<i32>(id.xy), i32(id.z), vec4<u32>(own(vec2<i32>(id.xy), i32(id.z)), 0u, 0u));
}

// Every finer level: its own interval with its parent's (which holds every ancestor's).
@compute @workgroup_size(8, 8, 1)
fn descend(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = textureDimensions(changes);
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    let v = own(vec2<i32>(id.xy), i32(id.z));
    let p = textureLoad(parent, vec2<i32>(id.xy >> vec2<u32>(1u)), i32(id.z), 0).xy;
    textureStore(changes, vec2<i32>(id.xy), i32(id.z), vec4<u32>(min(v.x, p.x), max(v.y, p.y), 0u, 0u));
}
