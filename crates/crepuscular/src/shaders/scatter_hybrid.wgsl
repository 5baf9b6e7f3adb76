// Hybrid single scattering (Wyman & Ramsey 2008): per pixel the ray is split at the shadow
// polygons' front-most and back-most distances (ray_plan.wgsl). Outside [d_front, d_back] no
// shadow boundary is crossed, so visibility is constant there and the in-scattering is analytic
// (airlight.wgsl, Sun et al. 2005), clipped to the spot cone; inside, the ray is marched on
// exactly the sample grid of the naive method (cells of ds/n, the same fixed jitter).
// TILED: one workgroup per listed 8×8 tile (temporal reuse), the other pixels keep last
// frame's value.

@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var d_front_tex: texture_2d<f32>;
@group(1) @binding(2) var d_back_tex: texture_2d<f32>;
@group(1) @binding(3) var f_table: texture_2d<f32>;
#ifndef FRAGMENT
@group(1) @binding(4) var lsctr_out: texture_storage_2d<rgba32float, write>;
#endif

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

// (Lsctr, ds of its ray) of scattering pixel `id`.
fn scatter_value(id: vec2<u32>) -> vec4<f32> {
    let full = scatter_pixel(id);
    let pixel = vec2<i32>(full);
    let ds = textureLoad(surface, pixel, 0).w;
    let dir = camera_ray(vec2<f32>(full) + vec2<f32>(0.5));
    let eye = frame.eye.xyz;
    let jitter = pixel_jitter(full);
    let ray = airlight_ray(eye, dir, ds);
    let plan = plan_hybrid(eye, dir, ds, textureLoad(d_front_tex, pixel, 0).x, textureLoad(d_back_tex, pixel, 0).x);
    var lsctr = vec3<f32>(0.0);
    if plan.all_analytic {
        lsctr = lit_segment(ray, 0.0, ds);
    } else {
        lsctr = lit_segment(ray, 0.0, f32(plan.k0) * plan.dx) + march_cells(eye, dir, plan.k0, plan.k1, plan.dx, jitter);
        if plan.tail_lit {
            lsctr = lsctr + lit_segment(ray, f32(plan.k1) * plan.dx, ds);
        }
    }
    return vec4<f32>(lsctr, ds);
}

#ifndef FRAGMENT
fn scatter_at(id: vec2<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    textureStore(lsctr_out, vec2<i32>(id), scatter_value(id));
}
#endif

#ifdef FRAGMENT
// The thesis's form: a full-screen pass whose fragments the stencil test keeps only where the
// mask is set (passes/stencil_mask.rs wrote the stencil); the others keep last frame's value.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return scatter_value(vec2<u32>(position.xy));
}
#endif
