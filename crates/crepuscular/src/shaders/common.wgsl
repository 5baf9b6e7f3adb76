// Shared by every pass: the frame uniform, light visibility through the shadow map, the medium
// (fog box, sky rays, path lengths and transmittance: every method's light and medium logic),
// sunlight in closed form, phase functions, the fixed per-pixel jitter. Prepended to each
// pass's shader (passes/mod.rs).

const PI: f32 = 3.14159265358979;

// Radius (m) of a point or spot light: a ball inside which the medium scatters none of its
// light. Along a ray through a point light Eq. 1's ∫ e^{−σt(d+x)}/d² dx diverges (a light at the
// eye: every ray); every method and the CPU reference (physics/reference/, LIGHT_RADIUS)
// integrate only outside the ball. It is light::NEAR, the near plane of the light's shadow
// map, which holds no visibility closer to the light (docs/ALGORITHM.md, "A light at the eye";
// tests/light_at_eye.rs checks that the three agree).
const LIGHT_RADIUS: f32 = 0.02;

struct FrameUniform {
    // Camera: reversed Z, infinite far plane (depth 1 at the near plane, 0 at infinity).
    clip_from_world: mat4x4<f32>,
    // Columns: right·tan·aspect, up·tan, forward (world); a pixel's ray is their combination.
    ray_basis: mat4x4<f32>,
    // xyz: eye position (world).
    eye: vec4<f32>,
    // xyz: light position; w: 0 = point, 1 = spot, 2 = directional.
    light_position: vec4<f32>,
    // rgb: radiant intensity I0 (W/sr); directional: irradiance E (W/m²).
    light_intensity: vec4<f32>,
    // xyz: spot axis (unit), or the directional light's direction of travel; w: cos(cutoff).
    spot_axis: vec4<f32>,
    sigma_s: vec4<f32>,
    sigma_t: vec4<f32>,
    // x: Henyey–Greenstein g; y: 1 for Henyey–Greenstein, 0 for isotropic.
    phase: vec4<f32>,
    // width, height, 1/width, 1/height of the full-resolution image.
    size: vec4<f32>,
    // x: march step (m); y: max samples per ray; z: exposure; w: shadow-volume extrusion (m).
    march: vec4<f32>,
    // x: scattering resolution divisor (1, 2 or 4).
    scatter: vec4<u32>,
    // x: shadow-map faces (1 spot or directional, 6 point); y: texels per side; z: texel angle
    // (tan units per texel at unit distance; directional: texel size in m); w: surface normal
    // offset in texels.
    shadow: vec4<f32>,
    light_clip_from_world: array<mat4x4<f32>, 6>,
    // xyz: fog box lowest corner; w: 1 bounded, 0 the medium fills all space.
    medium_min: vec4<f32>,
    // xyz: fog box highest corner.
    medium_max: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: FrameUniform;
@group(0) @binding(1) var shadow_map: texture_depth_2d_array;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

// Cube face whose 90° frustum contains direction v (major axis), in the order +X −X +Y −Y +Z −Z.
fn cube_face(v: vec3<f32>) -> u32 {
    let a = abs(v);
    if a.x >= a.y && a.x >= a.z {
        return select(1u, 0u, v.x > 0.0);
    }
    if a.y >= a.z {
        return select(3u, 2u, v.y > 0.0);
    }
    return select(5u, 4u, v.z > 0.0);
}

// The part of [a, b] where the ray p = w + t·dir (relative to the light) is in cube face
// `face`'s pyramid: s·p_i ≥ |p_j| for both other axes j (i the face's axis, s its sign). The
// analytic walk and its exact mask both clip with it, so they clip alike.
fn cube_face_span(face: u32, w: vec3<f32>, dir: vec3<f32>, a: f32, b: f32) -> vec2<f32> {
    let i = face / 2u;
    let s = select(1.0, -1.0, (face & 1u) == 1u);
    var lo = a;
    var hi = b;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let j = (i + 1u + (k >> 1u)) % 3u;
        let sj = select(1.0, -1.0, (k & 1u) == 1u);
        // s·p_i − sj·p_j ≥ 0: alpha + t·beta ≥ 0.
        let alpha = s * w[i] - sj * w[j];
        let beta = s * dir[i] - sj * dir[j];
        if beta == 0.0 {
            if alpha < 0.0 {
                return vec2<f32>(1.0, 0.0);
            }
        } else if beta > 0.0 {
            lo = max(lo, -alpha / beta);
        } else {
            hi = min(hi, -alpha / beta);
        }
    }
    return vec2<f32>(lo, hi);
}

fn light_is_spot() -> bool {
    return frame.light_position.w > 0.5 && frame.light_position.w < 1.5;
}

// Parallel light (the sun): no position, no falloff, an orthographic shadow map.
fn light_is_directional() -> bool {
    return frame.light_position.w > 1.5;
}

// 1 inside the spot cone (always for point and directional lights), 0 outside.
fn in_cone(p: vec3<f32>) -> f32 {
    if !light_is_spot() {
        return 1.0;
    }
    let l = normalize(p - frame.light_position.xyz);
    return select(0.0, 1.0, dot(l, frame.spot_axis.xyz) >= frame.spot_axis.w);
}

// The in-scattering's shadow-map filter (core.rs's ShadowFilter, set per pipeline): 0 the
// comparison sampler's bilinear 2×2 PCF, 1 the hard comparison of the texel holding the point,
// 2 the even 2×2 PCF (the mean of the four comparisons the bilinear filter weighs).
override SHADOW_FILTER: u32 = 0u;

// Visibility of the light from p through the shadow map (SHADOW_FILTER's lookup), times the
// spot cone.
fn light_visibility(p: vec3<f32>) -> f32 {
    return visibility_in(shadow_map, p);
}

// The same through another map with the same layout (the exact temporal mask compares against
// last frame's map with the very same arithmetic).
fn visibility_in(map: texture_depth_2d_array, p: vec3<f32>) -> f32 {
    let cone = in_cone(p);
    if cone == 0.0 {
        return 0.0;
    }
    var face = 0u;
    if frame.shadow.x > 1.5 {
        face = cube_face(p - frame.light_position.xyz);
    }
    let c = frame.light_clip_from_world[face] * vec4<f32>(p, 1.0);
    if c.w <= 0.0 {
        return 0.0;
    }
    let ndc = c.xyz / c.w;
    let uv = ndc.xy * vec2<f32>(0.5, -0.5) + vec2<f32>(0.5, 0.5);
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) {
        return cone;
    }
    // Beyond the far plane (open scenes: a ray past every object) a point is behind every
    // caster: compared at depth 1 it is lit exactly where the texel holds no caster.
    let z = min(ndc.z, 1.0);
    if SHADOW_FILTER == 0u {
        return textureSampleCompareLevel(map, shadow_sampler, uv, face, z);
    }
    // The sampler's conventions by hand: texel k covers [k, k + 1) in x = uv·n, indices clamped
    // to the map, lit where z ≤ the stored depth (CompareFunction::LessEqual).
    let n = frame.shadow.y;
    let x = uv * n;
    if SHADOW_FILTER == 1u {
        let texel = vec2<i32>(clamp(floor(x), vec2<f32>(0.0), vec2<f32>(n - 1.0)));
        return select(0.0, 1.0, z <= textureLoad(map, texel, face, 0));
    }
    var v = 0.0;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let offset = vec2<f32>(f32(k & 1u), f32(k >> 1u)) - vec2<f32>(0.5);
        let texel = vec2<i32>(clamp(floor(x + offset), vec2<f32>(0.0), vec2<f32>(n - 1.0)));
        v = v + select(0.0, 0.25, z <= textureLoad(map, texel, face, 0));
    }
    return v;
}

// ds of a pixel whose ray hits no geometry: the surface pass's clear value (and
// passes/shadow_volumes.rs's NONE_FRONT). Such a ray goes on through the medium to the fog box's
// far side, or to infinity.
const NO_SURFACE_DS: f32 = 3.0e38;
fn is_sky(ds: f32) -> bool {
    return ds >= 1.0e38;
}

// A ray parameter standing for infinity.
const FAR: f32 = 1.0e30;
// Optical depth after which an unbounded sky ray's march stops: the rest is attenuated by
// e^{−9.21} = 1e-4 or more (the analytic parts go on to infinity).
const SKY_OPTICAL_DEPTH: f32 = 9.21;

fn medium_bounded() -> bool {
    return frame.medium_min.w > 0.5;
}

// Ray parameters [t0, t1] where origin + t·dir lies in the medium: the fog box's slab interval,
// or (−FAR, FAR) when the medium fills all space. Empty (t0 > t1) where the line misses the box.
fn medium_span(origin: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    if !medium_bounded() {
        return vec2<f32>(-FAR, FAR);
    }
    var t0 = -FAR;
    var t1 = FAR;
    for (var k = 0; k < 3; k = k + 1) {
        if abs(dir[k]) < 1e-20 {
            if origin[k] < frame.medium_min[k] || origin[k] > frame.medium_max[k] {
                return vec2<f32>(FAR, -FAR);
            }
        } else {
            let a = (frame.medium_min[k] - origin[k]) / dir[k];
            let b = (frame.medium_max[k] - origin[k]) / dir[k];
            t0 = max(t0, min(a, b));
            t1 = min(t1, max(a, b));
        }
    }
    return vec2<f32>(t0, t1);
}

// The stretch of the eye ray (eye + x·dir, surface at ds) that in-scattering is integrated
// over: x: where it enters the medium; y: where marching ends (the surface, the box's far side,
// or, for an unbounded sky ray, SKY_OPTICAL_DEPTH); z: where analytic integration ends (the
// same, but FAR for an unbounded sky ray). Empty (y < x) where the ray misses the box.
fn eye_extent(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> vec3<f32> {
    let span = medium_span(eye, dir);
    let entry = max(span.x, 0.0);
    if !is_sky(ds) {
        let end = min(ds, span.y);
        return vec3<f32>(entry, end, end);
    }
    if medium_bounded() {
        return vec3<f32>(entry, span.y, span.y);
    }
    // The least positive extinction decides; channels with σt = 0 have σs = 0 (nothing to add).
    let st = frame.sigma_t.rgb;
    let least = min(min(select(FAR, st.r, st.r > 0.0), select(FAR, st.g, st.g > 0.0)), select(FAR, st.b, st.b > 0.0));
    if least >= FAR {
        return vec3<f32>(0.0, -1.0, -1.0);
    }
    return vec3<f32>(0.0, SKY_OPTICAL_DEPTH / least, FAR);
}

// Length of the light's path to p inside the medium, for a point or spot light at distance d
// from p (d > 0): all of d when the medium fills all space. A directional light's (d unused):
// from where the line from p towards the sun leaves the fog box.
fn light_path(p: vec3<f32>, d: f32) -> f32 {
    if light_is_directional() {
        let span = medium_span(p, -frame.spot_axis.xyz);
        return max(span.y - max(span.x, 0.0), 0.0);
    }
    if !medium_bounded() {
        return d;
    }
    let l = frame.light_position.xyz;
    let span = medium_span(l, (p - l) / d);
    return max(min(d, span.y) - max(span.x, 0.0), 0.0);
}

// Length over which light scattered at p towards the eye is attenuated: its path from the
// light (distance d) and its path to the eye (x along a ray that entered the medium at `entry`;
// p must lie on the ray's stretch inside the medium).
fn scatter_path(p: vec3<f32>, d: f32, x: f32, entry: f32) -> f32 {
    if !medium_bounded() {
        return d + x;
    }
    return light_path(p, d) + (x - entry);
}

// Transmittance e^{−σt·ℓ} of the eye ray's part inside the medium up to the surface at ds (the
// composite's attenuation of the surface's light; 0 for an unbounded sky ray).
fn eye_transmittance(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> vec3<f32> {
    if !medium_bounded() {
        if is_sky(ds) {
            return select(vec3<f32>(0.0), vec3<f32>(1.0), frame.sigma_t.rgb <= vec3<f32>(0.0));
        }
        return exp(-frame.sigma_t.rgb * ds);
    }
    let span = medium_span(eye, dir);
    return exp(-frame.sigma_t.rgb * max(min(ds, span.y) - max(span.x, 0.0), 0.0));
}

// ∫_{x0}^{x1} e^{−σt(A + B·x)} dx per channel, started from the end with the larger integrand
// (|σt·B·(x1 − x0)| small: the series of (1 − e^{−z})/z).
fn exp_segment(a: f32, b: f32, x0: f32, x1: f32) -> vec3<f32> {
    let st = frame.sigma_t.rgb;
    let len = x1 - x0;
    let z = st * (b * len);
    let start = select(exp(-st * (a + b * x1)), exp(-st * (a + b * x0)), z >= vec3<f32>(0.0));
    let az = abs(z);
    let phi = select((vec3<f32>(1.0) - exp(-az)) / max(az, vec3<f32>(1e-30)), 1.0 - az * 0.5 + az * az / 6.0, az < vec3<f32>(1e-3));
    return start * len * phi;
}

// In-scattering of a directional light over [x0, x1] of the eye ray eye + x·dir at visibility
// 1, per unit σs·E: ∫ ρ·e^{−σt(ℓ(x) + x − entry)} dx, [x0, x1] inside the fog box, which the ray
// entered at `entry`. ℓ(x), the light's path in the box to p(x), is the distance from p(x)
// towards the sun to the first face plane it leaves through: the least of three linear functions
// of x (one per axis), so piecewise linear with at most three breaks, and on each piece the
// integral is exp_segment's closed form (docs/ALGORITHM.md). ρ is constant along the ray.
fn sunlight_segment(eye: vec3<f32>, dir: vec3<f32>, x0: f32, x1: f32, entry: f32) -> vec3<f32> {
    let l = -frame.spot_axis.xyz;
    var alpha = array<f32, 3>(FAR, FAR, FAR);
    var beta = array<f32, 3>(0.0, 0.0, 0.0);
    for (var k = 0; k < 3; k = k + 1) {
        if abs(l[k]) > 1e-20 {
            let face = select(frame.medium_min[k], frame.medium_max[k], l[k] > 0.0);
            alpha[k] = (face - eye[k]) / l[k];
            beta[k] = -dir[k] / l[k];
        }
    }
    // Breaks inside (x0, x1), sorted.
    var cuts = array<f32, 5>(x0, x1, x1, x1, x1);
    var count = 1u;
    for (var i = 0; i < 2; i = i + 1) {
        for (var j = i + 1; j < 3; j = j + 1) {
            if beta[i] != beta[j] {
                let x = (alpha[j] - alpha[i]) / (beta[i] - beta[j]);
                if x > x0 && x < x1 {
                    var at = count;
                    while at > 1u && cuts[at - 1u] > x {
                        cuts[at] = cuts[at - 1u];
                        at = at - 1u;
                    }
                    cuts[at] = x;
                    count = count + 1u;
                }
            }
        }
    }
    cuts[count] = x1;
    var sum = vec3<f32>(0.0);
    for (var piece = 0u; piece < count; piece = piece + 1u) {
        let a = cuts[piece];
        let b = cuts[piece + 1u];
        let mid = 0.5 * (a + b);
        var k = 0;
        for (var m = 1; m < 3; m = m + 1) {
            if alpha[m] + beta[m] * mid < alpha[k] + beta[k] * mid {
                k = m;
            }
        }
        sum = sum + exp_segment(alpha[k] - entry, beta[k] + 1.0, a, b);
    }
    return phase(frame.spot_axis.xyz, dir) * sum;
}

// Unit direction from p towards the light (unnormalised for point and spot lights: light − p).
fn towards_light(p: vec3<f32>) -> vec3<f32> {
    if light_is_directional() {
        return -frame.spot_axis.xyz;
    }
    return frame.light_position.xyz - p;
}

// Unit direction the light travels in at p (shadow-volume extrusion).
fn light_travel(p: vec3<f32>) -> vec3<f32> {
    if light_is_directional() {
        return frame.spot_axis.xyz;
    }
    return normalize(p - frame.light_position.xyz);
}

// Phase function ρ for light travelling along `light_dir` scattered towards the eye, i.e. into
// direction `-view_dir`.
fn phase(light_dir: vec3<f32>, view_dir: vec3<f32>) -> f32 {
    if frame.phase.y < 0.5 {
        return 1.0 / (4.0 * PI);
    }
    let g = frame.phase.x;
    let cos_theta = dot(light_dir, -view_dir);
    let denom = 1.0 + g * g - 2.0 * g * cos_theta;
    return (1.0 - g * g) / (4.0 * PI * denom * sqrt(denom));
}

// Fixed per-pixel jitter in [0, 1): the same every frame, so recomputing an unchanged pixel
// gives identical bits (temporal reuse depends on it).
fn pixel_jitter(p: vec2<u32>) -> f32 {
    var h = p.x * 1973u + p.y * 9277u + 26699u;
    h = (h ^ (h >> 16u)) * 0x7feb352du;
    h = (h ^ (h >> 15u)) * 0x846ca68bu;
    h = h ^ (h >> 16u);
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

// Size of the scattering grid: the image size divided by the scatter scale, rounded up.
fn scatter_size() -> vec2<u32> {
    let s = frame.scatter.x;
    return (vec2<u32>(frame.size.xy) + vec2<u32>(s - 1u)) / s;
}

// The full-resolution pixel whose ray a scattering invocation at `id` traces: the centre pixel
// of its block at reduced scattering resolution, the pixel itself at full resolution.
fn scatter_pixel(id: vec2<u32>) -> vec2<u32> {
    let s = frame.scatter.x;
    let full = vec2<u32>(frame.size.xy);
    return min(id * s + vec2<u32>(s / 2u), full - vec2<u32>(1u));
}

// World-space direction of the camera ray through the centre of pixel `p` (full resolution).
fn camera_ray(pixel: vec2<f32>) -> vec3<f32> {
    let ndc = vec2<f32>(pixel.x * frame.size.z * 2.0 - 1.0, 1.0 - pixel.y * frame.size.w * 2.0);
    let b = frame.ray_basis;
    return normalize(ndc.x * b[0].xyz + ndc.y * b[1].xyz + b[2].xyz);
}

// Interval of ray parameters inside the spot cone: f(t) = dot(p(t) − L, A) − cos(cutoff)·|p(t) − L|
// is concave, so {f ≥ 0} is one interval, bounded by roots of the quadratic
// (dot(w + t·v, A))² = cos²·|w + t·v|² that lie on the forward nappe.
fn cone_interval(eye: vec3<f32>, dir: vec3<f32>) -> vec2<f32> {
    let big = 1.0e30;
    if !light_is_spot() {
        return vec2<f32>(-big, big);
    }
    let axis = frame.spot_axis.xyz;
    let cs = frame.spot_axis.w;
    let w = eye - frame.light_position.xyz;
    if dot(w, w) < 1e-30 {
        // The eye at the apex (a flashlight carried by the camera): the ray is a ray of the cone
        // or none (the quadratic below is identically zero at t = 0 and gave [0, 0]).
        let va = dot(dir, axis);
        if va >= cs {
            return vec2<f32>(0.0, big);
        }
        if -va >= cs {
            return vec2<f32>(-big, 0.0);
        }
        return vec2<f32>(big, -big);
    }
    let va = dot(dir, axis);
    let wa = dot(w, axis);
    let a = va * va - cs * cs;
    let b = 2.0 * (va * wa - cs * cs * dot(dir, w));
    let c = wa * wa - cs * cs * dot(w, w);
    let f0 = wa - cs * length(w);
    var roots = array<f32, 2>(big, big);
    var count = 0u;
    if abs(a) < 1e-7 {
        if abs(b) > 1e-12 {
            roots[0] = -c / b;
            count = 1u;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // Numerically stable pair of roots.
            let q = -0.5 * (b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
            let r0 = q / a;
            let r1 = select(c / q, r0, q == 0.0);
            roots[0] = min(r0, r1);
            roots[1] = max(r0, r1);
            count = 2u;
        }
    }
    // Keep roots on the forward nappe.
    var valid = array<f32, 2>(0.0, 0.0);
    var n = 0u;
    for (var i = 0u; i < count; i = i + 1u) {
        if wa + roots[i] * va >= 0.0 {
            valid[n] = roots[i];
            n = n + 1u;
        }
    }
    if n == 2u {
        return vec2<f32>(valid[0], valid[1]);
    }
    if n == 1u {
        // A half-line: inside beyond the root if the ray moves into the cone there.
        let p = w + valid[0] * dir;
        let slope = va - cs * dot(p, dir) / max(length(p), 1e-20);
        if slope > 0.0 {
            return vec2<f32>(valid[0], big);
        }
        return vec2<f32>(-big, valid[0]);
    }
    if f0 >= 0.0 {
        return vec2<f32>(-big, big);
    }
    return vec2<f32>(big, -big);
}


// Clip-space corner `i` (0, 1, 2) of the full-screen triangle of the full-screen fragment passes.
fn fullscreen_position(i: u32) -> vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}
