// Sum of two lights' in-scattering (single scattering is linear in the source term, so the
// frame's Lsctr is the sum of each light's): rgb added, alpha (the ray's ds, the same for every
// light) taken from the first.

@group(1) @binding(0) var first: texture_2d<f32>;
@group(1) @binding(1) var second: texture_2d<f32>;
@group(1) @binding(2) var total: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(total);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let p = vec2<i32>(id.xy);
    let a = textureLoad(first, p, 0);
    let b = textureLoad(second, p, 0);
    textureStore(total, p, vec4<f32>(a.rgb + b.rgb, a.a));
}
