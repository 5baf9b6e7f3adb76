// The compute entry points of the scattering passes (scatter.wgsl, analytic.wgsl; appended to
// each, passes/scatter.rs and passes/analytic.rs): every scattering pixel, or the listed tiles'
// masked pixels (TILED), stored from the program's scatter_value. The fragment variant of
// scatter.wgsl (FRAGMENT) has its own entry points.
#ifndef FRAGMENT
fn scatter_at(id: vec2<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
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
@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    scatter_at(id.xy);
}
#endif
#endif
