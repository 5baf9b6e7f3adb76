// Shadow map: depth of the shadow casters from the light, one layer per face.

struct FaceUniform {
    light_clip_from_world: mat4x4<f32>,
};
@group(0) @binding(0) var<uniform> face: FaceUniform;
@group(1) @binding(0) var<uniform> object: ObjectUniform;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return face.light_clip_from_world * (object.world_from_object * vec4<f32>(position, 1.0));
}
