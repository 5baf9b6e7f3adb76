// The compute entry points of the scattering passes (scatter.wgsl, analytic.wgsl; appended to
// each, passes/scatter.rs and passes/analytic.rs): every scattering pixel, or the listed tiles'
// masked pixels (TILED), stored from the program's scatter_value. The fragment variant of
// scatter.wgsl (FRAGMENT) has its own entry points.
#ifndef FRAGMENT
// The light's cull rectangle on the scattering grid, [lo, hi) (frame.scatter.y: lo.x | lo.y << 16,
// frame.scatter.z: hi.x | hi.y << 16; core/lights.rs): outside it every ray misses the light's lit
// region, so its Lsctr is zero by construction and is stored as such.
fn cull_lo() -> vec2<u32> {
    return vec2<u32>(frame.scatter.y & 0xffffu, frame.scatter.y >> 16u);
}

fn cull_hi() -> vec2<u32> {
    return vec2<u32>(frame.scatter.z & 0xffffu, frame.scatter.z >> 16u);
}

fn scatter_at(id: vec2<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    if any(id < cull_lo()) || any(id >= cull_hi()) {
        textureStore(lsctr_out, vec2<i32>(id), vec4<f32>(0.0));
        return;
    }
    textureStore(lsctr_out, vec2<i32>(id), scatter_value(id));
}

#ifdef TILED
// Three words per listed tile: x | y << 16, then its 64-bit pixel mask (temporal_mask.wgsl).
@group(2) @binding(0) var<storage, read> tiles: array<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(local_invocation_index) bit: u32,
) {
    let t = tiles[3u * group.x];
    if ((tiles[3u * group.x + 1u + (bit >> 5u)] >> (bit & 31u)) & 1u) == 0u {
        return;
    }
    scatter_at(vec2<u32>(t & 0xffffu, t >> 16u) * 8u + local.xy);
}
#else
// Dispatched over the cull rectangle alone (its target cleared first when it is not the whole grid).
@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    scatter_at(id.xy + cull_lo());
}
#endif
#endif
