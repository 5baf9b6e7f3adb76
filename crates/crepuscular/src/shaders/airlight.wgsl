// Analytic airlight (Sun, Ramamoorthi, Narasimhan, Nayar 2005) for a lit segment [x0, x1] of a
// camera ray, per colour channel:
//   K(x0, x1) = ∫ e^{−σt(d(x)+x)} / d(x)² dx = 2·e^{−σt·c}/h · [F(A1, ξ(x1)) − F(A1, ξ(x0))],
// c = Dsv·cosγ (the ray parameter closest to the light), h = Dsv·sinγ (the light's distance from
// the ray's line), A1 = σt·h, ξ(x) = π/4 + ½·atan((x − c)/h), F(u, w) = ∫₀^w e^{−u·tan ξ} dξ.
// F comes from a table of G = F/w (physics/airlight/: FTable, 256², u mapped by a square root),
// read with a full-precision manual bilinear filter (hardware filtering may use 8-bit weights).
//
// The closed form cancels catastrophically when the F difference is small against F itself (the
// light behind the eye, a segment far past the light) and its prefactor e^{−σt·c} overflows; so
// where the table's error bound exceeds 1 % of the segment's own value, the same integral is
// taken by 16-point Gauss–Legendre quadrature in θ = 2ξ − π/2, where it reads
// K = (1/h)·∫ e^{−σt(d+x)} dθ: bounded, smooth, no cancellation (docs/ALGORITHM.md, "Analytic airlight"). Henyey–Greenstein
// segments have no closed form and always take the quadrature. A ray passing within
// LIGHT_RADIUS of the light (h < R; a light at the eye: every ray, with h = 0) has its chord of
// the light's ball cut out and each side integrated in ln |x − c| (airlight_near), where the
// θ form's 1/h is 0/0 (docs/ALGORITHM.md, "A light at the eye").

const F_TABLE_U_MAX: f32 = 10.0;
// Relative accuracy of the table (measured max 1.4e-4 at 256²; 1e-3 is the promised bound).
const F_TABLE_EPS: f32 = 1e-3;

struct AirlightRay {
    eye: vec3<f32>,
    dir: vec3<f32>,
    // Ray parameter of the point closest to the light.
    c: f32,
    // Distance of the light from the ray's line.
    h: f32,
    // The part of the ray inside the spot cone (everything for a point light).
    cone: vec2<f32>,
    // Where the ray enters the medium (0 when it fills all space): the eye's path inside it
    // to x is x − entry (the light's is all of d: analytic_allowed in ray_plan.wgsl).
    entry: f32,
};

fn airlight_ray(eye: vec3<f32>, dir: vec3<f32>, entry: f32) -> AirlightRay {
    let to_light = frame.light_position.xyz - eye;
    let c = dot(to_light, dir);
    let h = length(to_light - c * dir);
    return AirlightRay(eye, dir, c, h, cone_interval(eye, dir), entry);
}

// G = F/w from the table, bilinear at full precision.
fn table_g(u: f32, w: f32) -> f32 {
    let dims = vec2<f32>(textureDimensions(f_table));
    let s = vec2<f32>(sqrt(clamp(u / F_TABLE_U_MAX, 0.0, 1.0)), clamp(w / (0.5 * PI), 0.0, 1.0)) * (dims - 1.0);
    let i0 = vec2<i32>(floor(s));
    let i1 = min(i0 + 1, vec2<i32>(dims) - 1);
    let f = s - vec2<f32>(i0);
    let g00 = textureLoad(f_table, vec2<i32>(i0.x, i0.y), 0).x;
    let g10 = textureLoad(f_table, vec2<i32>(i1.x, i0.y), 0).x;
    let g01 = textureLoad(f_table, vec2<i32>(i0.x, i1.y), 0).x;
    let g11 = textureLoad(f_table, vec2<i32>(i1.x, i1.y), 0).x;
    return mix(mix(g00, g10, f.x), mix(g01, g11, f.x), f.y);
}

fn table_f(u: f32, w: f32) -> f32 {
    return w * table_g(u, w);
}

// θ(x) = atan((x − c)/h) ∈ (−π/2, π/2).
fn theta(ray: AirlightRay, x: f32) -> f32 {
    return atan2(x - ray.c, ray.h);
}

// 16-point Gauss–Legendre on [−1, 1] (nodes ±t_i, weights w_i).
const GL_T = array<f32, 8>(0.0950125098, 0.2816035508, 0.4580167777, 0.6178762444, 0.7554044084, 0.8656312024, 0.9445750231, 0.9894009350);
const GL_W = array<f32, 8>(0.1894506105, 0.1826034150, 0.1691565194, 0.1495959888, 0.1246289713, 0.0951585117, 0.0622535239, 0.0271524594);

// ∫ ρ·e^{−σt(d+x)}/d² dx over [x0, x1] by quadrature in θ (dx/d² = dθ/h).
fn airlight_quadrature(ray: AirlightRay, x0: f32, x1: f32) -> vec3<f32> {
    let t0 = theta(ray, x0);
    let t1 = theta(ray, x1);
    let mid = 0.5 * (t0 + t1);
    let half = 0.5 * (t1 - t0);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 8u; i = i + 1u) {
        for (var s = 0u; s < 2u; s = s + 1u) {
            let t = mid + select(-1.0, 1.0, s == 0u) * half * GL_T[i];
            let x = ray.c + ray.h * tan(t);
            let p = ray.eye + ray.dir * x;
            let to_p = p - frame.light_position.xyz;
            let d = length(to_p);
            sum = sum + GL_W[i] * phase(to_p / d, ray.dir) * exp(-frame.sigma_t.rgb * (d + x - ray.entry));
        }
    }
    return sum * half / ray.h;
}

// ∫ ρ·e^{−σt(d+x)}/d² dx over the points of one side of the light (side −1: x = c − s, before
// the point closest to it; +1: x = c + s) at s = |x − c| ∈ [s0, s1], by quadrature in ln s, where
// dx/d² = s/(s² + h²)·d(ln s): smooth and bounded for any h ≤ s (h = 0 included, the ray through
// the light), where θ's range shrinks to nothing near ±π/2 and its 1/h is 0/0. A side after the
// light that runs to infinity (a sky ray) is cut where its exponent has grown by 40 more than
// at s0 (the least positive σt: e^{−40} of its start, as the exponent grows by 2σt per metre).
fn airlight_log(ray: AirlightRay, side: f32, s0: f32, s1: f32) -> vec3<f32> {
    let st = frame.sigma_t.rgb;
    let least = min(min(select(FAR, st.r, st.r > 0.0), select(FAR, st.g, st.g > 0.0)), select(FAR, st.b, st.b > 0.0));
    let top = select(s1, min(s1, s0 + 20.0 / least), side > 0.0 && least < FAR);
    let u0 = log(s0);
    let u1 = log(top);
    let mid = 0.5 * (u0 + u1);
    let half = 0.5 * (u1 - u0);
    let h2 = ray.h * ray.h;
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 8u; i = i + 1u) {
        for (var k = 0u; k < 2u; k = k + 1u) {
            let s = exp(mid + select(-1.0, 1.0, k == 0u) * half * GL_T[i]);
            let x = ray.c + side * s;
            let to_p = ray.eye + ray.dir * x - frame.light_position.xyz;
            let d = length(to_p);
            sum = sum + GL_W[i] * s / (s * s + h2) * phase(to_p / d, ray.dir) * exp(-st * (d + x - ray.entry));
        }
    }
    return sum * half;
}

// airlight() for a ray passing within LIGHT_RADIUS of the light (h < R; a light at the eye: every
// ray): the ray's chord of the light's ball, |x − c| < q = √(R² − h²), scatters nothing and is
// cut out, leaving on each side of the light s = |x − c| ∈ [q, …]. Where s ≥ h each side is
// integrated in ln s (airlight_log), where s < h (only when h > q, i.e. h > R/√2) in θ, which is
// well conditioned there (|θ| < π/4, h ≥ 1.4 cm). (The closed form is never used here: as h → 0
// its ξ(x) tends to 0 or π/2, where f32 rounding of ξ is of the order of the F difference.)
fn airlight_near(ray: AirlightRay, x0: f32, x1: f32) -> vec3<f32> {
    let q = sqrt(max(LIGHT_RADIUS * LIGHT_RADIUS - ray.h * ray.h, 0.0));
    // The pieces, (form, side, from, to): form 0 in θ over x ∈ [from, to], 1 in ln s over
    // s ∈ [from, to]. Listed first and integrated in one loop after: lavapipe runs every
    // statement of a branch for every lane, but a loop only until its longest lane ends, so a
    // ray far from the light (no pieces) pays nothing for the quadratures.
    var pieces: array<vec4<f32>, 4>;
    var count = 0u;
    for (var k = 0u; k < 2u; k = k + 1u) {
        let side = select(-1.0, 1.0, k == 1u);
        // This side's part of [x0, x1] in s, outside the chord.
        let lo = select(max(ray.c - x1, q), max(x0 - ray.c, q), k == 1u);
        let hi = select(ray.c - x0, x1 - ray.c, k == 1u);
        let split = clamp(ray.h, lo, hi);
        if hi > lo && split > lo {
            let a = ray.c + side * select(split, lo, k == 1u);
            let b = ray.c + side * select(lo, split, k == 1u);
            pieces[count] = vec4<f32>(0.0, side, a, b);
            count = count + 1u;
        }
        if hi > lo && hi > split {
            pieces[count] = vec4<f32>(1.0, side, split, hi);
            count = count + 1u;
        }
    }
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < count; i = i + 1u) {
        let p = pieces[i];
        if p.x < 0.5 {
            sum = sum + airlight_quadrature(ray, p.z, p.w);
        } else {
            sum = sum + airlight_log(ray, p.y, p.z, p.w);
        }
    }
    return sum;
}

// ∫_{x0}^{x1} ρ·e^{−σt(d+x)}/d² dx outside the light's ball, isotropic by the closed form where it
// is well conditioned.
fn airlight(ray: AirlightRay, x0: f32, x1: f32) -> vec3<f32> {
    if ray.h < LIGHT_RADIUS {
        return airlight_near(ray, x0, x1);
    }
    if frame.phase.y > 0.5 {
        return airlight_quadrature(ray, x0, x1);
    }
    let xi0 = 0.25 * PI + 0.5 * theta(ray, x0);
    let xi1 = 0.25 * PI + 0.5 * theta(ray, x1);
    var out = vec3<f32>(0.0);
    var fallback = false;
    for (var k = 0; k < 3; k = k + 1) {
        let st = frame.sigma_t[k];
        let u = st * ray.h;
        let exponent = -st * (ray.c - ray.entry);
        let f1 = table_f(u, xi1);
        let f0 = table_f(u, xi0);
        let diff = f1 - f0;
        // Table error bound: F_TABLE_EPS·F1 against the difference, and no overflow.
        if u > F_TABLE_U_MAX || exponent > 30.0 || diff <= 0.0 || F_TABLE_EPS * f1 > 0.01 * diff {
            fallback = true;
        } else {
            out[k] = 2.0 * exp(exponent) / ray.h * diff / (4.0 * PI);
        }
    }
    if fallback {
        return airlight_quadrature(ray, x0, x1);
    }
    return out;
}
