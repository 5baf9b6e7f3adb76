// The changed-texel pyramid of the exact temporal mask: level 0 holds, for each shadow-map texel
// whose depth differs (bit-wise) from last frame's, the nearer and the farther of its two depths
// (for unchanged texels (+∞, 0): an empty interval), each further level the minimum of the
// nearer and the maximum of the farther depths of 2×2 texels of the one below. A depth
// comparison at depth z gives the same result from a changed texel if z ≤ both depths or z >
// both, so a ray's light-space footprint only matters where its depths meet the interval: this
// is what lets the exact mask leave out rays that pass in front of a moving occluder, and rays
// that stay in its shadow at both poses. Depths are non-negative, so their bit patterns order
// like the floats and u32 min/max are float min/max.

@group(0) @binding(0) var current: texture_depth_2d_array;
@group(0) @binding(1) var previous: texture_depth_2d_array;
@group(0) @binding(2) var level0: texture_storage_2d_array<rg32uint, write>;

@compute @workgroup_size(8, 8, 1)
fn diff(@builtin(global_invocation_id) id: vec3<u32>) {
    // The pyramid's level 0 is the shadow map's size rounded up to a power of two; texels past
    // the shadow map's edge hold the empty interval.
    let m = textureDimensions(level0);
    if id.x >= m.x || id.y >= m.y {
        return;
    }
    let n = textureDimensions(current);
    if id.x >= n.x || id.y >= n.y {
        textureStore(level0, vec2<i32>(id.xy), i32(id.z), vec4<u32>(0x7f800000u, 0u, 0u, 0u));
        return;
    }
    let a = textureLoad(current, vec2<i32>(id.xy), i32(id.z), 0);
    let b = textureLoad(previous, vec2<i32>(id.xy), i32(id.z), 0);
    let changed = bitcast<u32>(a) != bitcast<u32>(b);
    let nearer = select(0x7f800000u, bitcast<u32>(min(a, b)), changed);
    let farther = select(0u, bitcast<u32>(max(a, b)), changed);
    textureStore(level0, vec2<i32>(id.xy), i32(id.z), vec4<u32>(nearer, farther, 0u, 0u));
}

@group(0) @binding(3) var finer: texture_2d_array<u32>;
@group(0) @binding(4) var coarser: texture_storage_2d_array<rg32uint, write>;

@compute @workgroup_size(8, 8, 1)
fn reduce(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = textureDimensions(coarser);
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    // Sizes are powers of two: the finer level is exactly twice this one.
    let base = vec2<i32>(id.xy) * 2;
    var v = vec2<u32>(0x7f800000u, 0u);
    for (var k = 0; k < 4; k = k + 1) {
        let q = base + vec2<i32>(k & 1, k >> 1u);
        let t = textureLoad(finer, q, i32(id.z), 0).xy;
        v = vec2<u32>(min(v.x, t.x), max(v.y, t.y));
    }
    textureStore(coarser, vec2<i32>(id.xy), i32(id.z), vec4<u32>(v, 0u, 0u));
}
