// Single scattering, Lsctr per pixel (thesis Eq. 1), one pass for both methods; the march is
// `march_cells` (ray_plan.wgsl), on the same sample grid for both (cells of the ray's stretch
// in the medium, [0, ds] unless a fog box clips it or the ray hits no geometry; the same fixed
// per-pixel jitter).
// Naive (no define): march every pixel's ray over [0, ds], one shadow-map lookup per sample.
// RAYMARCH (Bevy's volumetric fog): the same, with a fixed number of samples per ray whatever
// its length (the uniform's sample bound holds the step count for this method).
// HYBRID (Wyman & Ramsey 2008): the ray is split at the shadow polygons' front-most and
// back-most distances (plan_hybrid). Outside [d_front, d_back] no shadow boundary is crossed, so
// visibility is constant there and the in-scattering is analytic (airlight.wgsl, Sun et al.
// 2005), clipped to the spot cone; inside, the ray is marched.
// Entry points: one invocation per pixel; TILED: one workgroup per listed 8×8 tile (temporal
// reuse), recomputing the pixels whose bit its mask set, the others keep last frame's value;
// FRAGMENT (HYBRID only): the stencil-tested full-screen fragment form.

@group(1) @binding(0) var surface: texture_2d<f32>;
#ifdef HYBRID
@group(1) @binding(1) var d_front_tex: texture_2d<f32>;
@group(1) @binding(2) var d_back_tex: texture_2d<f32>;
@group(1) @binding(3) var f_table: texture_2d<f32>;
#ifndef FRAGMENT
@group(1) @binding(4) var lsctr_out: texture_storage_2d<rgba32float, write>;
#endif
#else
@group(1) @binding(1) var lsctr_out: texture_storage_2d<rgba32float, write>;
#endif

#ifdef RAYMARCH
// Every ray gets exactly frame.march.y cells, spread evenly over its stretch in the medium.
fn plan_fixed(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> RayPlan {
    var plan = plan_naive(eye, dir, ds);
    if plan.n == 0u {
        return plan;
    }
    plan.n = u32(max(frame.march.y, 1.0));
    plan.dx = (plan.t1 - plan.t0) / f32(plan.n);
    plan.k1 = plan.n;
    return plan;
}
#endif

#ifdef HYBRID
// In-scattering over [a, b] at constant visibility 1, clipped to the spot cone.
fn lit_segment(ray: AirlightRay, a: f32, b: f32) -> vec3<f32> {
    let lo = max(max(a, ray.cone.x), ray.entry);
    let hi = min(b, ray.cone.y);
    if hi <= lo {
        return vec3<f32>(0.0);
    }
    if light_is_directional() {
        return sunlight_segment(ray.eye, ray.dir, lo, hi, ray.entry) * frame.sigma_s.rgb * frame.light_intensity.rgb;
    }
    return airlight(ray, lo, hi) * frame.sigma_s.rgb * frame.light_intensity.rgb;
}
#endif

// (Lsctr, ds of its ray) of scattering pixel `id`.
fn scatter_value(id: vec2<u32>) -> vec4<f32> {
    let full = scatter_pixel(id);
    let pixel = vec2<i32>(full);
    let ds = textureLoad(surface, pixel, 0).w;
    let dir = camera_ray(vec2<f32>(full) + vec2<f32>(0.5));
    let eye = frame.eye.xyz;
    let jitter = pixel_jitter(full);
#ifdef HYBRID
    let plan = plan_hybrid(eye, dir, ds, textureLoad(d_front_tex, pixel, 0).x, textureLoad(d_back_tex, pixel, 0).x);
    let ray = airlight_ray(eye, dir, plan.t0);
    var lsctr = vec3<f32>(0.0);
    if plan.all_analytic {
        lsctr = lit_segment(ray, plan.t0, plan.far);
    } else {
        lsctr = lit_segment(ray, plan.t0, plan.t0 + f32(plan.k0) * plan.dx) + march_cells(eye, dir, plan, jitter);
        if plan.tail_lit {
            lsctr = lsctr + lit_segment(ray, plan.t0 + f32(plan.k1) * plan.dx, plan.far);
        }
    }
    return vec4<f32>(lsctr, ds);
#else
#ifdef RAYMARCH
    let plan = plan_fixed(eye, dir, ds);
#else
    let plan = plan_naive(eye, dir, ds);
#endif
    return vec4<f32>(march_cells(eye, dir, plan, jitter), ds);
#endif
}

#ifdef FRAGMENT
// The thesis's form: a full-screen pass whose fragments the stencil test keeps only where the
// mask is set (stencil_mask.wgsl wrote the stencil); the others keep last frame's value.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return fullscreen_position(i);
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return scatter_value(vec2<u32>(position.xy));
}
#endif
