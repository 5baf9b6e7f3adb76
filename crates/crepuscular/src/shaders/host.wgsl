// The host's frame: `ds` reconstructed from the host's depth buffer (fs_depth), and the
// composite L = colour·e^{−σt·ds} + Lsctr into the host's HDR target as two blended draws
// (fs_transmittance multiplies, fs_inscatter adds).

struct HostDepth {
    // Host view from host clip (the inverse of its clip_from_view).
    view_from_clip: mat4x4<f32>,
    // Our clip from view (the camera's reversed-Z projection), for our depth buffer.
    our_clip_from_view: mat4x4<f32>,
    // x: the host's depth of no surface (1 standard, 0 reversed Z).
    background: vec4<f32>,
};

#ifdef DEPTH
@group(1) @binding(0) var host_depth: texture_depth_2d;
@group(1) @binding(1) var<uniform> host: HostDepth;
#else
@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var lsctr: texture_2d<f32>;
#endif

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return fullscreen_position(i);
}

#ifdef DEPTH
struct DepthOut {
    @location(0) surface: vec4<f32>,
    @builtin(frag_depth) depth: f32,
};

@fragment
fn fs_depth(@builtin(position) p: vec4<f32>) -> DepthOut {
    let d = textureLoad(host_depth, vec2<i32>(p.xy), 0);
    var out: DepthOut;
    // No surface: ds = NO_SURFACE_DS (as the surface pass), our depth at infinity.
    out.surface = vec4<f32>(0.0, 0.0, 0.0, NO_SURFACE_DS);
    out.depth = 0.0;
    if d != host.background.x {
        let ndc = vec4<f32>(p.x * frame.size.z * 2.0 - 1.0, 1.0 - p.y * frame.size.w * 2.0, d, 1.0);
        let v = host.view_from_clip * ndc;
        let view = v.xyz / v.w;
        let c = host.our_clip_from_view * vec4<f32>(view, 1.0);
        out.surface = vec4<f32>(0.0, 0.0, 0.0, length(view));
        out.depth = clamp(c.z / c.w, 0.0, 1.0);
    }
    return out;
}

#else
@fragment
fn fs_transmittance(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let ds = textureLoad(surface, vec2<i32>(p.xy), 0).w;
    return vec4<f32>(eye_transmittance(frame.eye.xyz, camera_ray(p.xy), ds), 1.0);
}

@fragment
fn fs_inscatter(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(textureLoad(lsctr, vec2<i32>(p.xy), 0).rgb, 0.0);
}
#endif
