// Entry points of the scattering passes (shared by scatter_naive.wgsl and
// scatter_hybrid.wgsl, each of which defines `scatter_at`): one invocation per pixel, or
// (TILED) one workgroup per listed 8×8 tile, recomputing the pixels whose bit its mask set.
#ifndef FRAGMENT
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
