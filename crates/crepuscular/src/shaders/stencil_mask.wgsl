// Writes the stencil of the masked fragment pass from the per-tile pixel masks the mask set
// (two words per tile, bit i: pixel (i % 8, i / 8)): a full-screen triangle whose fragments
// survive (and set stencil = 1, the pipeline's Replace) only on set pixels.

@group(1) @binding(0) var<storage, read> tile_flags: array<u32>;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return fullscreen_position(i);
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) {
    let grid = (scatter_size() + vec2<u32>(7u)) / 8u;
    let pixel = vec2<u32>(position.xy);
    let tile = pixel / 8u;
    let bit = (pixel.y % 8u) * 8u + pixel.x % 8u;
    if ((tile_flags[2u * (tile.y * grid.x + tile.x) + (bit >> 5u)] >> (bit & 31u)) & 1u) == 0u {
        discard;
    }
}
