// The min/max depth hierarchy of the shadow map (the analytic method's skip structure; Chen et
// al. 2011 build it in 1D per epipolar line, here in 2D per shadow-map face): level 0 holds the
// nearest and the farthest depth of each 2×2 block of shadow-map texels, each further level the
// minimum and maximum of the 2×2 texels below. Depths are stored as their bit patterns (u32):
// they are non-negative, so the bits order like the floats. Level 0 is half the shadow map's
// size rounded up to a power of two, so that every level is exactly half the one below; texels
// past the shadow map's edge hold the empty interval (+∞, 0), neutral under min/max.

@group(0) @binding(0) var shadow_depth: texture_depth_2d_array;
@group(0) @binding(1) var level0: texture_storage_2d_array<rg32uint, write>;

@compute @workgroup_size(8, 8, 1)
fn first(@builtin(global_invocation_id) id: vec3<u32>) {
    let m = textureDimensions(level0);
    if id.x >= m.x || id.y >= m.y {
        return;
    }
    let n = vec2<i32>(textureDimensions(shadow_depth));
    let base = vec2<i32>(id.xy) * 2;
    var v = vec2<u32>(0x7f800000u, 0u);
    for (var k = 0; k < 4; k = k + 1) {
        let q = base + vec2<i32>(k & 1, k >> 1u);
        if q.x < n.x && q.y < n.y {
            let d = bitcast<u32>(textureLoad(shadow_depth, q, i32(id.z), 0));
            v = vec2<u32>(min(v.x, d), max(v.y, d));
        }
    }
    textureStore(level0, vec2<i32>(id.xy), i32(id.z), vec4<u32>(v, 0u, 0u));
}

@group(0) @binding(2) var finer: texture_2d_array<u32>;
@group(0) @binding(3) var coarser: texture_storage_2d_array<rg32uint, write>;

@compute @workgroup_size(8, 8, 1)
fn reduce(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = textureDimensions(coarser);
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    let base = vec2<i32>(id.xy) * 2;
    var v = vec2<u32>(0x7f800000u, 0u);
    for (var k = 0; k < 4; k = k + 1) {
        let t = textureLoad(finer, base + vec2<i32>(k & 1, k >> 1u), i32(id.z), 0).xy;
        v = vec2<u32>(min(v.x, t.x), max(v.y, t.y));
    }
    textureStore(coarser, vec2<i32>(id.xy), i32(id.z), vec4<u32>(v, 0u, 0u));
}
