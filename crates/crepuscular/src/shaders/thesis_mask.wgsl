// The thesis mask's moving objects themselves, as coverage (passes/thesis_mask.rs; their shadow
// volumes are drawn with shadow_volumes.wgsl's fs_mask).

@group(1) @binding(0) var<uniform> object: ObjectUniform;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return frame.clip_from_world * (object.world_from_object * vec4<f32>(position, 1.0));
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 0.0, 0.0);
}
