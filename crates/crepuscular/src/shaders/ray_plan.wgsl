// How a pixel's ray is integrated (shared by the scattering pass and the exact temporal mask,
// which must know exactly which shadow-map texels a pixel reads), and the march itself.
//
// Naive: march all n cells of the ray's stretch in the medium ([0, ds] unless a fog box clips it
// or the ray hits nothing: eye_extent in common.wgsl). Hybrid (Wyman & Ramsey 2008): outside [d_front, d_back]
// visibility is constant, so those parts are analytic and only the cells covering
// [d_front, d_back] are marched; two shadow-map lookups decide the constant visibilities.

struct RayPlan {
    // The ray's stretch in the medium (eye_extent): the march covers [t0, t1] in n cells of dx,
    // analytic parts may go on to `far`.
    t0: f32,
    t1: f32,
    far: f32,
    n: u32,
    dx: f32,
    // Marched cells [k0, k1).
    k0: u32,
    k1: u32,
    // No shadow polygon on the ray and the eye side lit: all of [0, ds] is analytic.
    all_analytic: bool,
    // The part after the marched cells, [k1·dx, ds], is lit (analytic) or dark.
    tail_lit: bool,
    // Ray parameters of the planning lookups (negative: not made) and the visibilities they gave.
    start_lookup: f32,
    back_lookup: f32,
    start_visibility: f32,
    back_visibility: f32,
    // The ray's part inside the spot cone.
    cone: vec2<f32>,
};

// Ray parameter of marched sample i (cell i of the plan, at the pixel's fixed jitter).
fn sample_x(plan: RayPlan, i: u32, jitter: f32) -> f32 {
    return plan.t0 + (f32(i) + jitter) * plan.dx;
}

fn plan_naive(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> RayPlan {
    let extent = eye_extent(eye, dir, ds);
    let len = extent.y - extent.x;
    var n = 0u;
    var dx = 0.0;
    if len >= 0.0 {
        n = u32(clamp(ceil(len / frame.march.x), 1.0, frame.march.y));
        dx = len / f32(n);
    }
    return RayPlan(extent.x, extent.y, extent.z, n, dx, 0u, n, false, false, -1.0, -1.0, 0.0, 0.0, vec2<f32>(-1.0e30, 1.0e30));
}

// Whether lit segments may be integrated analytically (airlight.wgsl): the light's whole path
// to every point of the ray's stretch must lie in the medium, which for a fog box means a light
// inside it (the box is convex); otherwise the hybrid method marches the whole stretch.
fn analytic_allowed() -> bool {
    if !medium_bounded() || light_is_directional() {
        return true;
    }
    let l = frame.light_position.xyz;
    return all(l >= frame.medium_min.xyz) && all(l <= frame.medium_max.xyz);
}

fn plan_hybrid(eye: vec3<f32>, dir: vec3<f32>, ds: f32, front_in: f32, back_in: f32) -> RayPlan {
    var plan = plan_naive(eye, dir, ds);
    plan.cone = cone_interval(eye, dir);
    if plan.n == 0u {
        // The ray misses the medium: nothing to integrate.
        plan.all_analytic = true;
        return plan;
    }
    if !analytic_allowed() {
        // March every cell, as the naive method does.
        return plan;
    }
    if is_sky(ds) && !light_is_directional() {
        // A ray that hits nothing runs past the light's far plane, where the shadow volumes end
        // (extruded to it: frame.march.w) but the shadow map still shadows (visibility_in
        // compares there at depth 1): [d_front, d_back] would miss the shadow's far part. March
        // the whole stretch, as the naive method does (only open scenes have such rays).
        return plan;
    }
    let end = plan.t1;
    var front = front_in;
    var back = back_in;
    var no_polygon = front > end;
    // The eye side: visibility where the ray first enters the lit cone. If it is not fully lit
    // (the eye inside a shadow volume, or a partial PCF value), march from there on.
    let start = max(plan.cone.x, plan.t0);
    if start < end {
        plan.start_lookup = start + 1e-3;
        plan.start_visibility = light_visibility(eye + dir * plan.start_lookup);
        if plan.start_visibility < 1.0 {
            front = start;
            if no_polygon {
                back = end;
            }
            no_polygon = false;
        }
    }
    if no_polygon {
        plan.all_analytic = true;
        plan.k0 = 0u;
        plan.k1 = 0u;
        return plan;
    }
    // The surface side: visibility constant from d_back on; looked up in the middle of its lit
    // part; a partial (PCF) value extends the march to the surface.
    plan.tail_lit = true;
    let lo = max(back, plan.cone.x);
    let hi = min(end, plan.cone.y);
    if hi > lo {
        plan.back_lookup = 0.5 * (lo + hi);
        let v = light_visibility(eye + dir * plan.back_lookup);
        plan.back_visibility = v;
        if v < 1.0 {
            plan.tail_lit = false;
            if v > 0.0 {
                back = end;
            }
        }
    }
    plan.k0 = min(u32(floor((max(front, plan.t0) - plan.t0) / plan.dx)), plan.n);
    plan.k1 = clamp(u32(ceil((back - plan.t0) / plan.dx)), plan.k0, plan.n);
    return plan;
}

// In-scattering of the marched cells [k0, k1) of width dx (thesis Eq. 1 by quadrature): one
// shadow-map lookup per sample at the fixed per-pixel `jitter` within its cell, so a pixel's
// samples are the same every frame and with both methods.
fn march_cells(eye: vec3<f32>, dir: vec3<f32>, plan: RayPlan, jitter: f32) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    if light_is_directional() {
        // Parallel light: no falloff, and the phase function is the same at every sample.
        let rho = phase(frame.spot_axis.xyz, dir);
        for (var i = plan.k0; i < plan.k1; i = i + 1u) {
            let x = sample_x(plan, i, jitter);
            let p = eye + dir * x;
            let v = light_visibility(p);
            if v > 0.0 {
                sum = sum + v * exp(-frame.sigma_t.rgb * (light_path(p, 0.0) + (x - plan.t0)));
            }
        }
        return rho * sum * frame.sigma_s.rgb * frame.light_intensity.rgb * plan.dx;
    }
    for (var i = plan.k0; i < plan.k1; i = i + 1u) {
        let x = sample_x(plan, i, jitter);
        let p = eye + dir * x;
        let to_p = p - frame.light_position.xyz;
        let d2 = dot(to_p, to_p);
        let d = sqrt(d2);
        let v = light_visibility(p);
        // Nothing is scattered inside the light's ball (LIGHT_RADIUS, common.wgsl).
        if v > 0.0 && d >= LIGHT_RADIUS {
            sum = sum + v * phase(to_p / d, dir) / d2 * exp(-frame.sigma_t.rgb * scatter_path(p, d, x, plan.t0));
        }
    }
    return sum * frame.sigma_s.rgb * frame.light_intensity.rgb * plan.dx;
}
