// Anti-aliased edges (the harness's, passes/antialias.rs): the in-scattering over a pixel's
// area where its k×k supersampled surface distances spread, as a correction to the pixel
// centre's Lsctr. Along the centre ray, Lsctr up to a distance e is C(e) = ∫_entry^e J(x) dx
// (J: the light's in-scattered radiance per metre, attenuated to the eye); the area's mean over
// the samples is mean_s C(e_s), so the correction is
//     ΔL = mean_s C(e_s) − C(e_c) = ∫_lo^hi J(x) · (#{s: e_s > x}/n − [e_c > x]) dx
// over [lo, hi], the span of the samples' and the centre's ends: one march over the span, not
// one per sample. The samples' directions differ from the centre's by less than a pixel: the
// in-scattering is a continuous function of the direction (its discontinuities are the
// surface distance's), so the centre ray stands for all of them.
// Away from depth edges the in-scattering still varies with the direction across a pixel (a
// shaft's side, the glow around a lamp): where the pixel and its four neighbours lie on one
// surface, the area's mean is that of the quadratic through the five centres,
//     mean = f_c + (f_left + f_right + f_up + f_down − 4 f_c) / 24,
// the box filter's second-order term (exact for a quadratic, O(h⁴) for a smooth f).
// Near a point or spot light's glow (the in-scattering ∝ 1/h for a ray passing at h from it) no
// quadratic follows the in-scattering across a pixel. There the light's unshadowed airlight A
// (airlight.wgsl, closed form) is taken along each sample's own ray, and the curvature term is
// left to what remains: the correction is mean_s A(ray_s) − A(ray_c) − (the curvature term of
// A over the same five centres), so the curvature term of the frame's Lsctr, less this light's
// A's, stays with the part of the in-scattering that does follow a quadratic.
// classify: once a frame, every pixel's span ([lo, hi] where the ends spread by more than
// EDGE_SPREAD, else empty) and ΔL set to that curvature term (zero at depth edges). edges: per
// volumetric light (its frame in group 0), adds its ΔL over the spans. glows: per light, its
// glow correction around its projection.

@group(1) @binding(0) var samples: texture_2d<f32>;
@group(1) @binding(1) var surface: texture_2d<f32>;
@group(1) @binding(2) var<storage, read_write> spans: array<vec2<f32>>;
@group(1) @binding(3) var<storage, read_write> delta: array<vec4<f32>>;
@group(1) @binding(4) var lsctr: texture_2d<f32>;
@group(1) @binding(5) var f_table: texture_2d<f32>;

// Relative spread of a pixel's ends below which it is no edge: over a pixel's footprint a
// smooth surface's distance is linear in the sample's offset to first order, so its samples'
// mean end is the centre's and mean_s C(e_s) − C(e_c) is second order in the spread.
const EDGE_SPREAD: f32 = 0.02;
// The most cells an edge pixel's span is marched in.
const SPAN_SAMPLES: f32 = 256.0;
// The largest supersampling factor k (samples per pixel side; passes/antialias.rs MAX_FACTOR).
const MAX_SAMPLES: u32 = 64u;

// Samples per pixel side.
fn factor() -> u32 {
    return textureDimensions(samples).x / textureDimensions(surface).x;
}

// Where a surface at ds ends the in-scattering along the ray (eye_extent's march end; an
// unbounded sky ray's at SKY_OPTICAL_DEPTH, past which less than 1e-4 of it remains), never
// before the ray enters the medium.
fn ray_end(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> f32 {
    let e = eye_extent(eye, dir, ds);
    return max(e.y, e.x);
}

// The light's in-scattered radiance per metre at ray parameter x, attenuated to the eye
// (the ray entered the medium at `entry`): the integrand of march_cells (ray_plan.wgsl).
fn inscattering(eye: vec3<f32>, dir: vec3<f32>, x: f32, entry: f32) -> vec3<f32> {
    let p = eye + dir * x;
    let v = light_visibility(p);
    if v <= 0.0 {
        return vec3<f32>(0.0);
    }
    let light = frame.sigma_s.rgb * frame.light_intensity.rgb;
    if light_is_directional() {
        let rho = phase(frame.spot_axis.xyz, dir);
        return rho * v * exp(-frame.sigma_t.rgb * (light_path(p, 0.0) + (x - entry))) * light;
    }
    let to_p = p - frame.light_position.xyz;
    let d2 = dot(to_p, to_p);
    let d = sqrt(d2);
    // Nothing is scattered inside the light's ball (LIGHT_RADIUS, common.wgsl).
    if d < LIGHT_RADIUS {
        return vec3<f32>(0.0);
    }
    return v * phase(to_p / d, dir) / d2 * exp(-frame.sigma_t.rgb * scatter_path(p, d, x, entry)) * light;
}

fn pixel_index(id: vec2<u32>) -> u32 {
    return id.y * textureDimensions(surface).x + id.x;
}

// The four neighbours of a pixel, left, right, up, down.
const NEIGHBOURS = array<vec2<i32>, 4>(vec2<i32>(-1, 0), vec2<i32>(1, 0), vec2<i32>(0, -1), vec2<i32>(0, 1));

// Whether pixel p (its ray's end `end`) and its four neighbours lie on one surface (or all see
// the sky): every neighbour exists and ends within EDGE_SPREAD of it. Only there does the
// curvature term apply.
fn smooth_around(p: vec2<u32>, end: f32) -> bool {
    let size = textureDimensions(surface);
    if p.x == 0u || p.y == 0u || p.x + 1u >= size.x || p.y + 1u >= size.y {
        return false;
    }
    let eye = frame.eye.xyz;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let q = vec2<i32>(p) + NEIGHBOURS[k];
        let dir = camera_ray(vec2<f32>(q) + vec2<f32>(0.5));
        let e = ray_end(eye, dir, textureLoad(surface, q, 0).w);
        if abs(e - end) > EDGE_SPREAD * max(e, end) {
            return false;
        }
    }
    return true;
}

// The box filter's curvature term of Lsctr at pixel p (see smooth_around).
fn curvature(p: vec2<u32>, end: f32) -> vec3<f32> {
    if !smooth_around(p, end) {
        return vec3<f32>(0.0);
    }
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < 4u; k = k + 1u) {
        sum = sum + textureLoad(lsctr, vec2<i32>(p) + NEIGHBOURS[k], 0).rgb;
    }
    return (sum - 4.0 * textureLoad(lsctr, vec2<i32>(p), 0).rgb) / 24.0;
}

// The light's unshadowed in-scattering along the ray from `eye` in `dir` up to a surface at ds
// (airlight.wgsl's closed form, clipped to the spot cone and the fog box), as hybrid's lit
// segments take it.
fn unshadowed(eye: vec3<f32>, dir: vec3<f32>, ds: f32) -> vec3<f32> {
    let extent = eye_extent(eye, dir, ds);
    let ray = airlight_ray(eye, dir, extent.x);
    let lo = max(extent.x, ray.cone.x);
    let hi = min(extent.z, ray.cone.y);
    if hi <= lo {
        return vec3<f32>(0.0);
    }
    return airlight(ray, lo, hi) * frame.sigma_s.rgb * frame.light_intensity.rgb;
}

// Side of the square of pixels, centred on a light's projection, that the glow pass covers: the
// glow's radius twice over (a pixel's angle shrinks towards the image's sides).
const GLOW_SQUARE: i32 = 32;
// Pixels (of the pixel's footprint at the ray's closest approach) within which of a point or
// spot light its glow gets the samples' own rays. Farther, the curvature term follows 1/h: the
// box mean of the quadratic through the five centres misses the fourth-order term, about
// 1/(80·r⁴) of the glow at r pixels from the light, plus the second differences' own error of
// the same order (measured: a radius of 3 leaves hall-night's lamps 0.1 % of the image's
// error more than 8 does).
const GLOW_RADIUS: f32 = 8.0;

// The glow correction of pixel p for this frame's light (zero away from it, for a directional
// light, or where the light's path leaves the fog box: analytic_allowed).
fn glow(p: vec2<u32>, k: u32) -> vec3<f32> {
    if light_is_directional() || !analytic_allowed() {
        return vec3<f32>(0.0);
    }
    let eye = frame.eye.xyz;
    let dir = camera_ray(vec2<f32>(p) + vec2<f32>(0.5));
    let to_light = frame.light_position.xyz - eye;
    let c = dot(to_light, dir);
    let h = length(to_light - c * dir);
    // A pixel's angular size, and its footprint where the ray passes the light.
    let footprint = max(c, 0.0) * 2.0 * length(frame.ray_basis[1].xyz) * frame.size.w;
    if c <= 0.0 || h > GLOW_RADIUS * footprint {
        return vec3<f32>(0.0);
    }
    let ds = textureLoad(surface, vec2<i32>(p), 0).w;
    let centre = unshadowed(eye, dir, ds);
    var mean = vec3<f32>(0.0);
    for (var sy = 0u; sy < k; sy = sy + 1u) {
        for (var sx = 0u; sx < k; sx = sx + 1u) {
            let offset = (vec2<f32>(f32(sx), f32(sy)) + vec2<f32>(0.5)) / f32(k);
            mean = mean + unshadowed(eye, camera_ray(vec2<f32>(p) + offset), ds);
        }
    }
    var correction = mean / f32(k * k) - centre;
    if smooth_around(p, ray_end(eye, dir, ds)) {
        var sum = vec3<f32>(0.0);
        for (var n = 0u; n < 4u; n = n + 1u) {
            let q = vec2<i32>(p) + NEIGHBOURS[n];
            sum = sum + unshadowed(eye, camera_ray(vec2<f32>(q) + vec2<f32>(0.5)), textureLoad(surface, q, 0).w);
        }
        correction = correction - (sum - 4.0 * centre) / 24.0;
    }
    return correction;
}

@compute @workgroup_size(8, 8, 1)
fn classify(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(surface);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let i = pixel_index(id.xy);
    delta[i] = vec4<f32>(0.0);
    spans[i] = vec2<f32>(0.0);
    let eye = frame.eye.xyz;
    let dir = camera_ray(vec2<f32>(id.xy) + vec2<f32>(0.5));
    let centre = eye_extent(eye, dir, textureLoad(surface, vec2<i32>(id.xy), 0).w);
    if centre.y < centre.x {
        // The ray misses the medium: no in-scattering at any distance.
        return;
    }
    delta[i] = vec4<f32>(curvature(id.xy, centre.y), 0.0);
    var lo = centre.y;
    var hi = centre.y;
    let k = factor();
    for (var sy = 0u; sy < k; sy = sy + 1u) {
        for (var sx = 0u; sx < k; sx = sx + 1u) {
            let texel = vec2<i32>(id.xy * k + vec2<u32>(sx, sy));
            let e = ray_end(eye, dir, textureLoad(samples, texel, 0).w);
            lo = min(lo, e);
            hi = max(hi, e);
        }
    }
    if hi - lo > EDGE_SPREAD * hi {
        spans[i] = vec2<f32>(lo, hi);
    }
}

@compute @workgroup_size(8, 8, 1)
fn edges(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(surface);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let i = pixel_index(id.xy);
    let span = spans[i];
    if span.y <= span.x {
        return;
    }
    let k = factor();
    let eye = frame.eye.xyz;
    let dir = camera_ray(vec2<f32>(id.xy) + vec2<f32>(0.5));
    let centre = eye_extent(eye, dir, textureLoad(surface, vec2<i32>(id.xy), 0).w);
    let entry = centre.x;
    let end_c = max(centre.y, centre.x);
    // The samples' ends, sorted (insertion sort: at most MAX_SAMPLES), so that one pass over
    // the cells finds each cell's ends.
    let n_samples = k * k;
    var ends: array<f32, MAX_SAMPLES>;
    for (var s = 0u; s < n_samples; s = s + 1u) {
        let texel = vec2<i32>(id.xy * k + vec2<u32>(s % k, s / k));
        let e = ray_end(eye, dir, textureLoad(samples, texel, 0).w);
        var j = s;
        while j > 0u && ends[j - 1u] > e {
            ends[j] = ends[j - 1u];
            j = j - 1u;
        }
        ends[j] = e;
    }
    // The naive method's sampling of the span: the frame's march step, at most its sample bound
    // and SPAN_SAMPLES (a sky edge's span runs to SKY_OPTICAL_DEPTH).
    let n = u32(clamp(ceil((span.y - span.x) / frame.march.x), 1.0, min(frame.march.y, SPAN_SAMPLES)));
    let dx = (span.y - span.x) / f32(n);
    var sum = vec3<f32>(0.0);
    // ends[0..passed) end before the current cell.
    var passed = 0u;
    for (var j = 0u; j < n; j = j + 1u) {
        let x = span.x + f32(j) * dx;
        // The cell's weight: the samples' mean length of it before their ends, less the
        // centre's: the ends inside the cell count their part, those past it the whole.
        var covered = 0.0;
        while passed < n_samples && ends[passed] < x + dx {
            covered = covered + max(ends[passed] - x, 0.0);
            passed = passed + 1u;
        }
        covered = covered + f32(n_samples - passed) * dx;
        let w = covered / f32(n_samples) - clamp(end_c - x, 0.0, dx);
        if w != 0.0 {
            sum = sum + inscattering(eye, dir, x + 0.5 * dx, entry) * w;
        }
    }
    delta[i] = delta[i] + vec4<f32>(sum, 0.0);
}

// The glow pass, per point or spot light: the GLOW_SQUARE² pixels around the light's
// projection (nothing for a light behind the eye or a directional one).
@compute @workgroup_size(8, 8, 1)
fn glows(@builtin(global_invocation_id) id: vec3<u32>) {
    if light_is_directional() {
        return;
    }
    let clip = frame.clip_from_world * vec4<f32>(frame.light_position.xyz, 1.0);
    if clip.w <= 0.0 {
        return;
    }
    let ndc = clip.xy / clip.w;
    let size = textureDimensions(surface);
    let at = vec2<f32>((ndc.x + 1.0) * 0.5 * f32(size.x), (1.0 - ndc.y) * 0.5 * f32(size.y));
    // Far outside the image (the square cannot reach it; also keeps the i32 conversion in range).
    if any(abs(at - 0.5 * vec2<f32>(size)) > vec2<f32>(size) + vec2<f32>(f32(GLOW_SQUARE))) {
        return;
    }
    let p = vec2<i32>(floor(at)) + vec2<i32>(id.xy) - vec2<i32>(GLOW_SQUARE / 2);
    if any(p < vec2<i32>(0)) || any(p >= vec2<i32>(size)) {
        return;
    }
    let correction = glow(vec2<u32>(p), factor());
    if any(correction != vec3<f32>(0.0)) {
        let i = pixel_index(vec2<u32>(p));
        delta[i] = delta[i] + vec4<f32>(correction, 0.0);
    }
}
