// Composite L = Ls·e^{−σt·ds} + Lsctr (the attenuation over the ray's part in the medium), then tone map (exposure, ACES fit of Narkowicz 2015)
// and encode sRGB.
// ANTIALIAS: `surface` holds k×k samples per pixel (passes/antialias.rs): L is their mean of
// Ls·e^{−σt·ds}, each along its own ray, plus the centre's Lsctr and the area's correction ΔL
// (antialias.wgsl).

@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var lsctr: texture_2d<f32>;
@group(1) @binding(2) var hdr_out: texture_storage_2d<rgba32float, write>;
@group(1) @binding(3) var ldr_out: texture_storage_2d<rgba8unorm, write>;
#ifdef ANTIALIAS
@group(1) @binding(4) var<storage, read> delta: array<vec4<f32>>;
#endif

fn aces(x_in: vec3<f32>) -> vec3<f32> {
    // The fit is 1 (after the clamp) for every x above ~30; its products overflow f32 past
    // ~1e19 (NaN). Clamping its input at 1e4 leaves every image the same bits and an extreme,
    // in-range light (issue 9: 1e8 W/sr, σ = 1e4, exposure 1e6) white instead of NaN.
    let x = min(x_in, vec3<f32>(1.0e4));
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(hdr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let scatter = textureLoad(lsctr, vec2<i32>(id.xy), 0).rgb;
#ifdef ANTIALIAS
    let k = textureDimensions(surface).x / size.x;
    var surface_light = vec3<f32>(0.0);
    for (var sy = 0u; sy < k; sy = sy + 1u) {
        for (var sx = 0u; sx < k; sx = sx + 1u) {
            let offset = (vec2<f32>(f32(sx), f32(sy)) + vec2<f32>(0.5)) / f32(k);
            let s = textureLoad(surface, vec2<i32>(id.xy * k + vec2<u32>(sx, sy)), 0);
            let dir = camera_ray(vec2<f32>(id.xy) + offset);
            surface_light = surface_light + s.rgb * eye_transmittance(frame.eye.xyz, dir, s.w);
        }
    }
    // The area's mean in-scattering is never negative (the curvature term's estimate can be).
    let l = surface_light / f32(k * k) + max(scatter + delta[id.y * size.x + id.x].rgb, vec3<f32>(0.0));
#else
    let s = textureLoad(surface, vec2<i32>(id.xy), 0);
    let dir = camera_ray(vec2<f32>(id.xy) + vec2<f32>(0.5));
    let l = s.rgb * eye_transmittance(frame.eye.xyz, dir, s.w) + scatter;
#endif
    textureStore(hdr_out, vec2<i32>(id.xy), vec4<f32>(l, 1.0));
    textureStore(ldr_out, vec2<i32>(id.xy), vec4<f32>(srgb_encode(aces(l * frame.march.z)), 1.0));
}
