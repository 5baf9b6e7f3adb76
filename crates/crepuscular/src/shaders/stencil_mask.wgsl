// Writes the stencil of the masked fragment pass from the per-tile flags the mask set: a
// full-screen triangle whose fragments survive (and set stencil = 1, the pipeline's Replace)
// only in flagged tiles.

@group(1) @binding(0) var<storage, read> tile_flags: array<u32>;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) {
    let s = frame.scatter.x;
    let size = (vec2<u32>(frame.size.xy) + vec2<u32>(s - 1u)) / s;
    let grid = (size + vec2<u32>(7u)) / 8u;
    let tile = vec2<u32>(position.xy) / 8u;
    if tile_flags[tile.y * grid.x + tile.x] == 0u {
        discard;
    }
}
