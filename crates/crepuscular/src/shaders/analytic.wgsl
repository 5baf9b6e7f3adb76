// The analytic method: in-scattering integrated exactly over the shadow map's hard visibility,
// with no march step. A shadow-map face's projection is a projective map, so along a view ray
// p(t) = eye + t·dir its clip coordinates are linear, C(t) = C0 + t·Cd: the ray's footprint in
// the map is a straight line, crossed texel by texel (a 2D DDA, Amanatides & Woo 1987), and the
// crossing of texel boundary u = k (texel units) is the root of the linear C.x − a·C.w (a the
// boundary's NDC x), likewise in y. Inside a texel of stored depth D the ray is lit where
// z(t) = C.z/C.w ≤ D (the hard comparison of common.wgsl's lookup), i.e. where the linear
// C.z − D·C.w ≤ 0: one root, solved exactly. The visibility along the ray is thus a step
// function with exactly located steps; each lit run is integrated by the analytic airlight
// (airlight.wgsl, Sun et al. 2005: the F table, Gauss–Legendre quadrature where it is
// ill-conditioned and for Henyey–Greenstein, as hybrid does for its lit segments).
//
// Runs of texels that are all lit or all shadowed are skipped with the min/max depth hierarchy
// (depth_bounds.wgsl; Chen et al. 2011's 1D min/max tree made 2D): z(t) is monotone, so over a
// cell's part of the ray it lies between its end values; at or in front of the cell's nearest
// depth everywhere it is lit, behind its farthest everywhere it is shadowed, and the walk
// steps over the cell; otherwise it descends to the cell's child under the ray. After each step
// that leaves the parent cell it climbs one level (hierarchical traversal as in Hi-Z tracing).
//
// The ray's interval is its stretch in the medium (eye_extent: from where it enters the fog box,
// if any, to the surface, the box's far side, or infinity for a sky ray of an unbounded medium).
// Spot light: one face, over the part of that interval inside the cone (cone_interval, as
// hybrid). Point light: six faces; the ray is clipped to each face's pyramid (four linear
// inequalities |p_j| ≤ ±p_i) and each part walked in that face. Past the light's far plane the
// lookup compares at depth 1 (common.wgsl's visibility_in: behind every caster, lit where the
// texel holds none), so the walk clamps the ray's depth to 1 and goes on: a sky ray is walked to
// infinity, where its footprint ends in the texel of its vanishing point.
// Directional light: one orthographic face (C.w = 1, so the algebra above holds unchanged) over
// the ray's stretch in the fog box; each lit run is integrated by the sunlight closed form
// (common.wgsl's sunlight_segment: the light's path in the box is piecewise linear in x).
// Entry points: one invocation per scattering pixel, or (TILED) one workgroup per listed 8×8 tile.

@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var f_table: texture_2d<f32>;
@group(1) @binding(2) var depth_bounds: texture_2d_array<u32>;
@group(1) @binding(3) var lsctr_out: texture_storage_2d<rgba32float, write>;

// A view ray in one face's clip space: C(t) = c0 + t·cd.
struct FaceRay {
    face: u32,
    c0: vec4<f32>,
    cd: vec4<f32>,
};

// The lit runs of a ray as they are found, in ray order, and what those closed add up to: with
// `closed_form`, the sum of their F differences per channel (the airlight's antiderivative, so
// a run costs one table lookup per end and channel), otherwise the sum of their airlight
// integrals (airlight(), which takes the quadrature where the closed form is ill-conditioned).
struct Runs {
    open: bool,
    start: f32,
    sum: vec3<f32>,
    closed_form: bool,
    // Closed runs not yet integrated: (start, end) pairs, integrated after the walk, or when
    // PENDING are waiting, with the walk paused (table lookups inside the walk's loop, even
    // on a branch no lane takes, make it about 15 times slower on lavapipe, which executes
    // both sides of branches).
    pending: array<vec2<f32>, PENDING>,
    count: u32,
};

// Bound on walk steps per face (a guard: a ray crosses at most 2·1024 texels of a 1024² face,
// plus the hierarchy's descents).
const MAX_STEPS: u32 = 16384u;
// Closed runs kept before they are integrated.
const PENDING: u32 = 8u;

fn face_ray(face: u32, eye: vec3<f32>, dir: vec3<f32>) -> FaceRay {
    let m = frame.light_clip_from_world[face];
    return FaceRay(face, m * vec4<f32>(eye, 1.0), m * vec4<f32>(dir, 0.0));
}

// Root of the linear n(t) = (c0[i] − a·c0.w) + t·(cd[i] − a·cd.w): where NDC coordinate i is a.
// A root with C.w ≤ 0 is the line's projection through the light's plane, no crossing of the
// face: then none (1e30). On the C.w > 0 side the coordinate is monotone in t, so there is at
// most one crossing.
fn ndc_crossing(r: FaceRay, i: u32, a: f32) -> f32 {
    let den = r.cd[i] - a * r.cd.w;
    if den == 0.0 {
        return 1.0e30;
    }
    let t = -(r.c0[i] - a * r.c0.w) / den;
    return select(1.0e30, t, r.c0.w + t * r.cd.w > 0.0);
}

// Texel coordinates (x right, y down, in texels) of the ray at t.
fn texel_at(r: FaceRay, t: f32, n: f32) -> vec2<f32> {
    let c = r.c0 + t * r.cd;
    let ndc = c.xy / c.w;
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * n;
}

// The depth the lookup compares at t: past the far plane (z > 1) it compares at 1.
fn depth_at(r: FaceRay, t: f32) -> f32 {
    let c = r.c0 + t * r.cd;
    return min(c.z / c.w, 1.0);
}

// The lit sub-interval of [t0, t1] of a texel of depth d: where C.z − d·C.w ≤ 0 (d < 1 here:
// a texel at depth 1 is lit all along, so the clamp of depth_at changes no root).
fn texel_split(r: FaceRay, d: f32, t0: f32, t1: f32) -> f32 {
    let den = r.cd.z - d * r.cd.w;
    if den == 0.0 {
        return t0;
    }
    return clamp(-(r.c0.z - d * r.c0.w) / den, t0, t1);
}

// F(σt·h, ξ(x)) per channel: the antiderivative of the isotropic airlight integrand in x up
// to the ray's factor 2·e^{−σt·c}/h (airlight.wgsl); one channel's lookup when σt is grey,
// three otherwise.
fn antiderivative(ray: AirlightRay, x: f32) -> vec3<f32> {
    let xi = 0.25 * PI + 0.5 * theta(ray, x);
    let st = frame.sigma_t.rgb;
    let f = table_f(st.x * ray.h, xi);
    if all(st == vec3<f32>(st.x)) {
        return vec3<f32>(f);
    }
    return vec3<f32>(f, table_f(st.y * ray.h, xi), table_f(st.z * ray.h, xi));
}

// Whether the closed form is well conditioned over all of [a, b] (airlight()'s test: the
// table's error bound against the F difference, no overflow, isotropic): then every lit run
// inside it is summed by its F difference.
fn closed_form_over(ray: AirlightRay, a: f32, b: f32) -> bool {
    if frame.phase.y > 0.5 || ray.h < 1e-6 || b <= a || light_is_directional() {
        return false;
    }
    let f0 = antiderivative(ray, a);
    let f1 = antiderivative(ray, b);
    let u = frame.sigma_t.rgb * ray.h;
    let exponent = -frame.sigma_t.rgb * (ray.c - ray.entry);
    let diff = f1 - f0;
    return all(u <= vec3<f32>(F_TABLE_U_MAX)) && all(exponent <= vec3<f32>(30.0)) && all(diff > vec3<f32>(0.0))
        && all(F_TABLE_EPS * f1 <= 0.01 * diff);
}

// Integrates the pending runs (a directional light's by the sunlight closed form, which
// includes the phase function).
fn flush(runs: ptr<function, Runs>, ray: AirlightRay) {
    for (var i = 0u; i < (*runs).count; i = i + 1u) {
        let run = (*runs).pending[i];
        if light_is_directional() {
            (*runs).sum = (*runs).sum + sunlight_segment(ray.eye, ray.dir, run.x, run.y, ray.entry);
        } else if (*runs).closed_form {
            (*runs).sum = (*runs).sum + antiderivative(ray, run.y) - antiderivative(ray, run.x);
        } else {
            (*runs).sum = (*runs).sum + airlight(ray, run.x, run.y);
        }
    }
    (*runs).count = 0u;
}

fn close_run(runs: ptr<function, Runs>, end: f32) {
    if (*runs).open {
        if end > (*runs).start {
            (*runs).pending[(*runs).count] = vec2<f32>((*runs).start, end);
            (*runs).count = (*runs).count + 1u;
        }
        (*runs).open = false;
    }
}

// Appends [t0, t1] at visibility v0, then [t1, t2] at v1 (in ray order): at most one run
// closes, so one write of the pending list.
fn pieces(runs: ptr<function, Runs>, t0: f32, t1: f32, t2: f32, v0: bool, v1: bool) {
    var open = (*runs).open;
    var start = (*runs).start;
    var closed = vec2<f32>(0.0, -1.0);
    if t0 < t1 {
        if v0 && !open {
            open = true;
            start = t0;
        } else if !v0 && open {
            closed = vec2<f32>(start, t0);
            open = false;
        }
    }
    if t1 < t2 {
        if v1 && !open {
            open = true;
            start = t1;
        } else if !v1 && open {
            closed = vec2<f32>(start, t1);
            open = false;
        }
    }
    (*runs).open = open;
    (*runs).start = start;
    if closed.y > closed.x {
        (*runs).pending[(*runs).count] = closed;
        (*runs).count = (*runs).count + 1u;
    }
}

// Appends [t0, t1] at visibility `lit` (in ray order).
fn piece(runs: ptr<function, Runs>, t0: f32, t1: f32, lit: bool) {
    if t1 <= t0 {
        return;
    }
    if lit {
        if !(*runs).open {
            (*runs).open = true;
            (*runs).start = t0;
        }
    } else {
        close_run(runs, t0);
    }
}

// (nearest, farthest) stored depth of cell `cell` of level `level` of face `face`: a texel of
// the shadow map at level 0, a block of the hierarchy above.
fn cell_bounds(face: u32, cell: vec2<i32>, level: u32) -> vec2<f32> {
    if level == 0u {
        let d = textureLoad(shadow_map, cell, face, 0);
        return vec2<f32>(d, d);
    }
    return bitcast<vec2<f32>>(textureLoad(depth_bounds, cell, face, level - 1u).xy);
}

// Where a walk of one face's interval [t, b] stands (it pauses when PENDING runs wait).
struct Walker {
    t: f32,
    b: f32,
    level: u32,
    cell: vec2<i32>,
    done: bool,
};

fn walker(r: FaceRay, a: f32, b: f32) -> Walker {
    let level = textureNumLevels(depth_bounds);
    let n = frame.shadow.y;
    // Just past a: relative to the interval, or to a itself for a sky ray's (b at FAR).
    let probe = select(mix(a, b, 1e-6), a + 1e-6 * max(a, 1.0), b >= 0.1 * FAR);
    let start = clamp(vec2<i32>(floor(texel_at(r, probe, n))), vec2<i32>(0), vec2<i32>(i32(n) - 1));
    return Walker(a, b, level, start >> vec2<u32>(level), b <= a);
}

// Walks the ray through its face's texels from where `w` stands (every t in [w.t, w.b] inside
// the face's frustum and in front of its far plane), appending lit and shadowed pieces in ray
// order, until the end or until PENDING runs wait (then `w` keeps where it stopped).
fn walk(runs: ptr<function, Runs>, ray: AirlightRay, r: FaceRay, w: ptr<function, Walker>) {
    let n = frame.shadow.y;
    let texels = i32(n);
    let top = textureNumLevels(depth_bounds);
    // Directions of travel in texel x and y: dX/dt has the sign of cd.x·c0.w − c0.x·cd.w over
    // the whole ray (C.w > 0); texel y runs against NDC y.
    let gx = r.cd.x * r.c0.w - r.c0.x * r.cd.w;
    let gy = r.cd.y * r.c0.w - r.c0.y * r.cd.w;
    let sx = select(select(0, -1, gx < 0.0), 1, gx > 0.0);
    let sy = select(select(0, 1, gy < 0.0), -1, gy > 0.0);
    var level = (*w).level;
    var cell = (*w).cell;
    var t = (*w).t;
    let b = (*w).b;
    (*w).done = true;
    // The ray's depth at t, carried from step to step (one division per step).
    var z0 = depth_at(r, t);
    for (var step = 0u; step < MAX_STEPS; step = step + 1u) {
        // A step closes at most one run: pause while none can be kept.
        if (*runs).count == PENDING {
            (*w).done = false;
            break;
        }
        let side = f32(1 << level);
        // The boundaries of the cell the ray leaves through, in texels, and their crossings.
        var tx = 1.0e30;
        if sx != 0 {
            let k = f32(cell.x + select(0, 1, sx > 0)) * side;
            tx = ndc_crossing(r, 0u, 2.0 * k / n - 1.0);
        }
        var ty = 1.0e30;
        if sy != 0 {
            let k = f32(cell.y + select(0, 1, sy > 0)) * side;
            ty = ndc_crossing(r, 1u, 1.0 - 2.0 * k / n);
        }
        let t_exit = max(min(min(tx, ty), b), t);
        let bounds = cell_bounds(r.face, cell, level);
        let z1 = depth_at(r, t_exit);
        let lit = max(z0, z1) <= bounds.x;
        let dark = min(z0, z1) > bounds.y;
        if !lit && !dark && level > 0u {
            // Descend to the child the ray is in at t: past the cell's middle boundary in x
            // (y) when it has crossed it by t, decided by the same crossing roots as the
            // exits (not by the projected position, whose rounding may disagree with them and
            // pick a child the ray has already left).
            level = level - 1u;
            let mid = vec2<f32>(cell * 2 + 1) * f32(1 << level);
            let p = texel_at(r, t, n);
            var far = vec2<bool>(p.x >= mid.x, p.y >= mid.y);
            let mx = ndc_crossing(r, 0u, 2.0 * mid.x / n - 1.0);
            let my = ndc_crossing(r, 1u, 1.0 - 2.0 * mid.y / n);
            if sx != 0 && mx < 1.0e30 {
                far.x = (t >= mx) == (sx > 0);
            }
            if sy != 0 && my < 1.0e30 {
                far.y = (t >= my) == (sy > 0);
            }
            cell = cell * 2 + vec2<i32>(select(0, 1, far.x), select(0, 1, far.y));
            continue;
        }
        // The cell's part of the ray: visibility v0 on [t, ts], v1 on [ts, t_exit] (a uniform
        // cell has ts = t_exit; a level-0 texel splits at its transition). One update per step
        // (each piece() is costly on lavapipe, which runs every branch).
        let rising = z1 > z0;
        var ts = t_exit;
        var v0 = lit;
        var v1 = lit;
        if !lit && !dark {
            ts = texel_split(r, bounds.x, t, t_exit);
            v0 = !rising;
            v1 = rising;
        }
        pieces(runs, t, ts, t_exit, v0, v1);
        t = t_exit;
        z0 = z1;
        if t >= b {
            break;
        }
        let old = cell;
        if tx <= ty {
            cell.x = cell.x + sx;
        } else {
            cell.y = cell.y + sy;
        }
        let cells = (texels + (1 << level) - 1) >> level;
        if any(cell < vec2<i32>(0)) || any(cell >= vec2<i32>(cells)) {
            break;
        }
        // Climb when the step left the parent cell.
        if level < top && any((cell >> vec2<u32>(1u)) != (old >> vec2<u32>(1u))) {
            level = level + 1u;
            cell = cell >> vec2<u32>(1u);
        }
    }
    (*w).level = level;
    (*w).cell = cell;
    (*w).t = t;
}

// Walks [a, b] of face r, integrating the waiting runs whenever the walk pauses.
fn walk_all(runs: ptr<function, Runs>, ray: AirlightRay, r: FaceRay, a: f32, b: f32) {
    var w = walker(r, a, b);
    while !w.done {
        walk(runs, ray, r, &w);
        if !w.done {
            flush(runs, ray);
        }
    }
}

// [a, b] in face r, walked (past the far plane too: depth_at clamps). [a, b] lies inside the
// map's square (the spot cone is inscribed in it, a point face's interval is clipped to its
// pyramid, the orthographic square covers the fog box), so a walk leaves the map only by
// rounding at b.
fn walk_face(runs: ptr<function, Runs>, ray: AirlightRay, r: FaceRay, a: f32, b: f32) {
    walk_all(runs, ray, r, a, b);
    close_run(runs, b);
}

// The part of [a, b] where the ray is in cube face `face`'s pyramid: s·p_i ≥ |p_j| for both
// other axes j, p = w + t·dir relative to the light (i the face's axis, s its sign).
fn face_interval(face: u32, w: vec3<f32>, dir: vec3<f32>, a: f32, b: f32) -> vec2<f32> {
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

// (Lsctr, ds of its ray) of scattering pixel `id`.
fn scatter_value(id: vec2<u32>) -> vec4<f32> {
    let full = scatter_pixel(id);
    let ds = textureLoad(surface, vec2<i32>(full), 0).w;
    let dir = camera_ray(vec2<f32>(full) + vec2<f32>(0.5));
    let eye = frame.eye.xyz;
    // The ray's stretch in the medium: [entry, end] (end at FAR for an unbounded sky ray). With
    // a fog box the light's whole path lies in it (Renderer::supports: a point or spot light
    // inside the box), so the lit runs' airlight is the closed form's from the box entry.
    let extent = eye_extent(eye, dir, ds);
    let ray = airlight_ray(eye, dir, extent.x);
    let a = max(extent.x, ray.cone.x);
    let b = min(extent.z, ray.cone.y);
    var runs: Runs;
    runs.closed_form = closed_form_over(ray, a, b);
    if frame.shadow.x < 1.5 {
        walk_face(&runs, ray, face_ray(0u, eye, dir), a, b);
    } else {
        let w = eye - frame.light_position.xyz;
        for (var face = 0u; face < 6u; face = face + 1u) {
            let span = face_interval(face, w, dir, a, b);
            if span.y > span.x {
                walk_face(&runs, ray, face_ray(face, eye, dir), span.x, span.y);
            }
        }
    }
    flush(&runs, ray);
    var k = runs.sum;
    if runs.closed_form {
        k = 2.0 * exp(-frame.sigma_t.rgb * (ray.c - ray.entry)) / ray.h * runs.sum / (4.0 * PI);
    }
    return vec4<f32>(k * frame.sigma_s.rgb * frame.light_intensity.rgb, ds);
}
