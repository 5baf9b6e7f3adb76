// Hybrid single scattering (Wyman & Ramsey 2008): per pixel the ray is split at the shadow
// polygons' front-most and back-most distances. Outside [d_front, d_back] no shadow boundary is
// crossed, so visibility is constant there and the in-scattering is analytic (airlight.wgsl,
// Sun et al. 2005), clipped to the spot cone; inside, the ray is marched on exactly the sample
// grid of the naive method (cells of ds/n, the same fixed jitter), so the two methods differ
// only by the analytic ends.

@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var d_front_tex: texture_2d<f32>;
@group(1) @binding(2) var d_back_tex: texture_2d<f32>;
@group(1) @binding(3) var f_table: texture_2d<f32>;
@group(1) @binding(4) var lsctr_out: texture_storage_2d<rgba32float, write>;

fn march_cells(eye: vec3<f32>, dir: vec3<f32>, k0: u32, k1: u32, dx: f32, jitter: f32) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var i = k0; i < k1; i = i + 1u) {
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
    return sum * frame.sigma_s.rgb * frame.light_intensity.rgb * dx;
}

// In-scattering over [a, b] at constant visibility 1, clipped to the spot cone.
fn lit_segment(ray: AirlightRay, a: f32, b: f32) -> vec3<f32> {
    let lo = max(a, ray.cone.x);
    let hi = min(b, ray.cone.y);
    if hi <= lo {
        return vec3<f32>(0.0);
    }
    return airlight(ray, lo, hi) * frame.sigma_s.rgb * frame.light_intensity.rgb;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let full = scatter_pixel(id.xy);
    let pixel = vec2<i32>(full);
    let ds = textureLoad(surface, pixel, 0).w;
    let dir = camera_ray(vec2<f32>(full) + vec2<f32>(0.5));
    let eye = frame.eye.xyz;
    let n = u32(clamp(ceil(ds / frame.march.x), 1.0, frame.march.y));
    let dx = ds / f32(n);
    let jitter = pixel_jitter(full);
    let ray = airlight_ray(eye, dir, ds);

    var front = textureLoad(d_front_tex, pixel, 0).x;
    var back = textureLoad(d_back_tex, pixel, 0).x;
    var no_polygon = front > ds;
    // The eye side: visibility where the ray first enters the lit cone. If it is not fully lit
    // (the eye inside a shadow volume, or a partial PCF value), march from there on.
    let start = max(ray.cone.x, 0.0);
    if start < ds && light_visibility(eye + dir * (start + 1e-3)) < 1.0 {
        front = start;
        if no_polygon {
            back = ds;
        }
        no_polygon = false;
    }
    // The surface side: visibility constant from d_back on; sampled in the middle of its lit part.
    var v_back = 1.0;
    if !no_polygon {
        let lo = max(back, ray.cone.x);
        let hi = min(ds, ray.cone.y);
        if hi > lo {
            v_back = light_visibility(eye + dir * (0.5 * (lo + hi)));
            if v_back > 0.0 && v_back < 1.0 {
                back = ds;
                v_back = 0.0;
            }
        }
    }
    var lsctr = vec3<f32>(0.0);
    if no_polygon {
        lsctr = lit_segment(ray, 0.0, ds);
    } else {
        let k0 = min(u32(floor(max(front, 0.0) / dx)), n);
        let k1 = clamp(u32(ceil(back / dx)), k0, n);
        lsctr = lit_segment(ray, 0.0, f32(k0) * dx) + march_cells(eye, dir, k0, k1, dx, jitter);
        if v_back > 0.0 {
            lsctr = lsctr + lit_segment(ray, f32(k1) * dx, ds);
        }
    }
    textureStore(lsctr_out, vec2<i32>(id.xy), vec4<f32>(lsctr, ds));
}
