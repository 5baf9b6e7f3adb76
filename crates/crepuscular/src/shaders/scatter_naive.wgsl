// Naive single scattering (thesis Eq. 1): march every pixel's ray over [0, ds] with a fixed
// per-pixel jitter, one shadow-map lookup per sample. TILED: only the listed 8×8 tiles.

@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var lsctr_out: texture_storage_2d<rgba32float, write>;

fn scatter_at(id: vec2<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let full = scatter_pixel(id);
    let ds = textureLoad(surface, vec2<i32>(full), 0).w;
    let dir = camera_ray(vec2<f32>(full) + vec2<f32>(0.5));
    let eye = frame.eye.xyz;
    let plan = plan_naive(ds);
    let n = plan.n;
    let dx = plan.dx;
    let jitter = pixel_jitter(full);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < n; i = i + 1u) {
        let x = (f32(i) + jitter) * dx;
        let p = eye + dir * x;
        let to_p = p - frame.light_position.xyz;
        let d2 = dot(to_p, to_p);
        let d = sqrt(d2);
        let v = light_visibility(p);
        if v > 0.0 {
            sum = sum + v * phase(to_p / d, dir) / d2 * exp(-frame.sigma_t.rgb * (d + x));
        }
    }
    let lsctr = sum * frame.sigma_s.rgb * frame.light_intensity.rgb * dx;
    textureStore(lsctr_out, vec2<i32>(id), vec4<f32>(lsctr, ds));
}
