// How a pixel's ray is integrated (shared by the scattering pass and the exact temporal mask,
// which must know exactly which shadow-map texels a pixel reads), and the march itself.
//
// Naive: march all n cells of ds/n. Hybrid (Wyman & Ramsey 2008): outside [d_front, d_back]
// visibility is constant, so those parts are analytic and only the cells covering
// [d_front, d_back] are marched; two shadow-map lookups decide the constant visibilities.

struct RayPlan {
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

fn plan_naive(ds: f32) -> RayPlan {
    let n = u32(clamp(ceil(ds / frame.march.x), 1.0, frame.march.y));
    return RayPlan(n, ds / f32(n), 0u, n, false, false, -1.0, -1.0, 0.0, 0.0, vec2<f32>(-1.0e30, 1.0e30));
}

fn plan_hybrid(eye: vec3<f32>, dir: vec3<f32>, ds: f32, front_in: f32, back_in: f32) -> RayPlan {
    var plan = plan_naive(ds);
    plan.cone = cone_interval(eye, dir);
    var front = front_in;
    var back = back_in;
    var no_polygon = front > ds;
    // The eye side: visibility where the ray first enters the lit cone. If it is not fully lit
    // (the eye inside a shadow volume, or a partial PCF value), march from there on.
    let start = max(plan.cone.x, 0.0);
    if start < ds {
        plan.start_lookup = start + 1e-3;
        plan.start_visibility = light_visibility(eye + dir * plan.start_lookup);
        if plan.start_visibility < 1.0 {
            front = start;
            if no_polygon {
                back = ds;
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
    let hi = min(ds, plan.cone.y);
    if hi > lo {
        plan.back_lookup = 0.5 * (lo + hi);
        let v = light_visibility(eye + dir * plan.back_lookup);
        plan.back_visibility = v;
        if v < 1.0 {
            plan.tail_lit = false;
            if v > 0.0 {
                back = ds;
            }
        }
    }
    plan.k0 = min(u32(floor(max(front, 0.0) / plan.dx)), plan.n);
    plan.k1 = clamp(u32(ceil(back / plan.dx)), plan.k0, plan.n);
    return plan;
}

// In-scattering of the marched cells [k0, k1) of width dx (thesis Eq. 1 by quadrature): one
// shadow-map lookup per sample at the fixed per-pixel `jitter` within its cell, so a pixel's
// samples are the same every frame and with both methods.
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
