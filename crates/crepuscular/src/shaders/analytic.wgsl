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
// inequalities |p_j| ≤ ±p_i) and each part walked in that face, all parts in one loop. Past the
// light's far plane the lookup compares at depth 1 (common.wgsl's visibility_in: behind every
// caster, lit where the texel holds none), so the walk clamps the ray's depth to 1 and goes on:
// a sky ray is walked to infinity, where its footprint ends in the texel of its vanishing point.
// Directional light: one orthographic face (C.w = 1, so the algebra above holds unchanged) over
// the ray's stretch in the fog box; each lit run is integrated by the sunlight closed form
// (common.wgsl's sunlight_segment: the light's path in the box is piecewise linear in x).
// The box filter (SHADOW_FILTER 2: the even 2×2 PCF, the mean of the hard comparisons of texels
// floor(x ± ½), floor(y ± ½)) is four such walks, on the texel grid shifted by (±½, ±½), averaged.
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
    // the list is nearly full, with the walk paused (table lookups inside the walk's loop, even
    // on a branch no lane takes, make it about 15 times slower on lavapipe, which executes
    // both sides of branches).
    pending: array<vec2<f32>, PENDING>,
    count: u32,
};

// Bound on walk steps per walk (a guard: a ray crosses at most 2·1024 texels of each of up to four
// 1024² faces, plus the hierarchy's descents).
const MAX_STEPS: u32 = 16384u;
// Closed runs kept before they are integrated.
const PENDING: u32 = 8u;

fn face_ray(face: u32, eye: vec3<f32>, dir: vec3<f32>) -> FaceRay {
    let m = frame.light_clip_from_world[face];
    return FaceRay(face, m * vec4<f32>(eye, 1.0), m * vec4<f32>(dir, 0.0));
}

// The ray's crossings of texel lines: `t`, where the ray crosses the column line X = k.x and the
// row line Y = k.y (texel units, x right, y down, shifted by the walk's texel offset o: X = x + o.x
// for the point at x = u·N, so line k is at x = k − o), and `beyond`, whether at t0 it is at or
// past them (X ≥ k.x, Y ≥ k.y). A crossing is the root of the linear C.x − a·C.w
// (a = 2(k.x − o.x)/N − 1; in y, C.y − a·C.w with a = 1 − 2(k.y − o.y)/N, rows run against NDC
// y). A root with C.w ≤ 0 is the line's projection through the light's plane, no crossing of
// the face: then none (1e30). On the C.w > 0 side a coordinate is monotone in t, so there is at
// most one crossing; along a direction the walk does not move in (s = 0) there is none.
struct Crossings {
    t: vec2<f32>,
    beyond: vec2<bool>,
};

fn crossings(r: FaceRay, k: vec2<f32>, s: vec2<i32>, n: f32, t0: f32, o: vec2<f32>) -> Crossings {
    let x = k - o;
    let a = vec2<f32>(2.0 * x.x / n - 1.0, 1.0 - 2.0 * x.y / n);
    let num = r.c0.xy - a * r.c0.w;
    let den = r.cd.xy - a * r.cd.w;
    let t = -num / den;
    let ok = (den != vec2<f32>(0.0)) & (vec2<f32>(r.c0.w) + t * r.cd.w > vec2<f32>(0.0)) & (s != vec2<i32>(0));
    let side = num + t0 * den;
    return Crossings(select(vec2<f32>(1.0e30), t, ok), vec2<bool>(side.x >= 0.0, side.y <= 0.0));
}

// Texel coordinates (x right, y down, in texels) of the ray at t.
fn texel_at(r: FaceRay, t: f32, n: f32) -> vec2<f32> {
    let c = r.c0 + t * r.cd;
    let ndc = c.xy / c.w;
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * n;
}

// The lit sub-interval of [t0, t1] of a texel of depth d: where C.z − d·C.w ≤ 0 (d < 1 here:
// a texel at depth 1 is lit all along).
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
    // A ray through the light's ball (h < LIGHT_RADIUS) takes airlight(), which cuts the ball out.
    if frame.phase.y > 0.5 || ray.h < LIGHT_RADIUS || b <= a || light_is_directional() {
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
// includes the phase function). Two loops, each over the runs of one kind of ray, not one
// loop with a branch: lavapipe runs both sides of a branch and a loop until its slowest lane
// ends, so with one loop a ray summing F differences paid for airlight()'s quadrature on every
// run; now the other loop has no iterations for it (one, all lanes masked, where no ray of the
// group needs it).
fn flush(runs: ptr<function, Runs>, ray: AirlightRay) {
    let closed = select(0u, (*runs).count, (*runs).closed_form);
    for (var i = 0u; i < closed; i = i + 1u) {
        let run = (*runs).pending[i];
        (*runs).sum = (*runs).sum + antiderivative(ray, run.y) - antiderivative(ray, run.x);
    }
    let general = (*runs).count - closed;
    for (var i = 0u; i < general; i = i + 1u) {
        let run = (*runs).pending[i];
        if light_is_directional() {
            (*runs).sum = (*runs).sum + sunlight_segment(ray.eye, ray.dir, run.x, run.y, ray.entry);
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

// (nearest, farthest) stored depth of cell `cell` of level `level` of face `face`: a texel of
// the shadow map at level 0, a block of the hierarchy above.
fn cell_bounds(face: u32, cell: vec2<i32>, level: u32) -> vec2<f32> {
    if level == 0u {
        let d = textureLoad(shadow_map, cell, face, 0);
        return vec2<f32>(d, d);
    }
    return bitcast<vec2<f32>>(textureLoad(depth_bounds, cell, face, level - 1u).xy);
}

// The parts of a ray the walk visits: per part, the face and the ray in its clip space,
// [a, b] (inside the face's square; past the far plane too), and the cell it starts in: the
// smallest hierarchy cell holding the texels of both ends, so that the walk does not descend
// from the top through cells that all hold the whole footprint. A spot light's ray has one part;
// a point light's one per face its footprint enters (up to four of six).
struct Segments {
    ray: array<FaceRay, 6>,
    span: array<vec2<f32>, 6>,
    level: array<u32, 6>,
    cell: array<vec2<i32>, 6>,
    count: u32,
};

// Where the walk of a ray's segments stands (it pauses when the pending list is nearly full).
struct Walker {
    seg: u32,
    t: f32,
    level: u32,
    cell: vec2<i32>,
    done: bool,
};

// Adds [a, b] of face ray r as a segment to walk with texel offset o (past the far plane too: the
// comparisons clamp the depth at 1). [a, b] lies inside the map's square (the spot cone is inscribed in it, a
// point face's interval is clipped to its pyramid, the orthographic square covers the fog box),
// so a walk leaves the map only by rounding at b.
fn add_face(segs: ptr<function, Segments>, r: FaceRay, a: f32, b: f32, o: vec2<f32>) {
    let walked = vec2<f32>(a, b);
    if walked.y > walked.x {
        let k = (*segs).count;
        (*segs).ray[k] = r;
        (*segs).span[k] = walked;
        // The texels of the two ends (just inside, as the walk's first and last cells), and the
        // level at which they first share a cell: the bit length of their difference.
        let n = frame.shadow.y;
        let last = vec2<f32>(n - 1.0);
        // Just past a: relative to the interval, or to a itself for a sky ray's (b at FAR),
        // which starts at the top.
        let sky = b >= 0.1 * FAR;
        let probe = select(mix(a, b, 1e-6), a + 1e-6 * max(a, 1.0), sky);
        let first = vec2<u32>(clamp(floor(texel_at(r, probe, n) + o), vec2<f32>(0.0), last));
        let end = vec2<u32>(clamp(floor(texel_at(r, mix(b, a, 1e-6), n) + o), vec2<f32>(0.0), last));
        let differ = first ^ end;
        let top = textureNumLevels(depth_bounds);
        let level = select(min(32u - countLeadingZeros(max(differ.x, differ.y)), top), top, sky);
        (*segs).level[k] = level;
        (*segs).cell[k] = vec2<i32>(first >> vec2<u32>(level));
        (*segs).count = k + 1u;
    }
}

// The walk's per-segment constants of a face ray: the directions of travel in texel x and y
// (dX/dt has the sign of cd.x·c0.w − c0.x·cd.w over the whole ray, C.w > 0; texel y runs
// against NDC y), and whether z rises along the ray (cd.z·c0.w − c0.z·cd.w > 0).
struct Travel {
    s: vec2<i32>,
    exit_side: vec2<i32>,
    rising: bool,
};

fn travel(r: FaceRay) -> Travel {
    let gx = r.cd.x * r.c0.w - r.c0.x * r.cd.w;
    let gy = r.cd.y * r.c0.w - r.c0.y * r.cd.w;
    let s = vec2<i32>(select(select(0, -1, gx < 0.0), 1, gx > 0.0), select(select(0, 1, gy < 0.0), -1, gy > 0.0));
    // The side of a cell the ray leaves it through, per axis.
    let exit_side = select(vec2<i32>(0), vec2<i32>(1), s > vec2<i32>(0));
    return Travel(s, exit_side, r.cd.z * r.c0.w - r.c0.z * r.cd.w > 0.0);
}

// Walks the ray's segments through their faces' texels from where `w` stands, appending lit
// and shadowed pieces in ray order within each segment (each segment's runs closed at its
// end), until the last segment ends or the pending list is nearly full (then `w` keeps where
// it stopped). Each segment starts in its first cell (Segments).
//
// One loop for all of a ray's segments: lavapipe runs a loop until its slowest lane ends, so
// a loop per face would cost the sum over faces of each face's slowest lane. And it runs every
// statement of the body for every lane, so the body is kept to one pair of crossings (shared
// by the descent and the step: the middle lines of the cell descended into, or the exit lines
// of the cell stepped into), one transition root, and depth comparisons made on the linear
// C.z − D·C.w, with no division.
fn walk(runs: ptr<function, Runs>, segs: ptr<function, Segments>, w: ptr<function, Walker>, o: vec2<f32>) {
    let n = frame.shadow.y;
    let texels = i32(n);
    let top = textureNumLevels(depth_bounds);
    var seg = (*w).seg;
    var level = (*w).level;
    var cell = (*w).cell;
    var t = (*w).t;
    var r = (*segs).ray[seg];
    var b = (*segs).span[seg].y;
    var go = travel(r);
    (*w).done = true;
    // Where the ray crosses the current cell's exit lines.
    var exits = crossings(r, vec2<f32>((cell + go.exit_side) << vec2<u32>(level)), go.s, n, t, o).t;
    for (var step = 0u; step < MAX_STEPS; step = step + 1u) {
        // A step closes at most two runs (one inside, one at its segment's end): pause while
        // two cannot be kept.
        if (*runs).count + 2u > PENDING {
            (*w).done = false;
            break;
        }
        let t_exit = max(min(min(exits.x, exits.y), b), t);
        let bounds = cell_bounds(r.face, cell, level);
        // C.z − D·C.w at the part's two ends, against the cell's nearest and farthest depth:
        // z(t) is monotone, so lit (shadowed) at both ends is lit (shadowed) all through. The
        // lookup compares min(z, 1) (past the far plane at 1): against D < 1 that is z's own
        // comparison; a depth of 1 (no caster) is lit all along and shadows nothing.
        let ends = vec2<f32>(t, t_exit);
        let cz = vec2<f32>(r.c0.z) + ends * r.cd.z;
        let cw = vec2<f32>(r.c0.w) + ends * r.cd.w;
        let lit = bounds.x >= 1.0 || all(cz - bounds.x * cw <= vec2<f32>(0.0));
        let dark = bounds.y < 1.0 && all(cz - bounds.y * cw > vec2<f32>(0.0));
        let descend = !lit && !dark && level > 0u;
        // The lines whose crossings the next step needs.
        var lines: vec2<i32>;
        if descend {
            // Into the child the ray is in at t: its middle lines decide which.
            level = level - 1u;
            lines = (cell * 2 + 1) << vec2<u32>(level);
        } else {
            // The cell's part of the ray: visibility v0 on [t, ts], v1 on [ts, t_exit] (a
            // uniform cell has ts = t_exit; a level-0 texel splits at its transition).
            var ts = t_exit;
            var v0 = lit;
            var v1 = lit;
            if !lit && !dark {
                // Lit where C.z − D·C.w ≤ 0: before the root where z rises along the ray, after
                // it where z falls. (Until this was corrected the two were swapped: a texel's
                // lit piece counted as its shadowed one. Unseen with 1024² maps, whose pieces are
                // short: 0.52 % off the reference with a 17² map, 0.07 % with 64², now 0.002 %.)
                ts = texel_split(r, bounds.x, t, t_exit);
                v0 = go.rising;
                v1 = !go.rising;
            }
            pieces(runs, t, ts, t_exit, v0, v1);
            t = t_exit;
            let old = cell;
            if exits.x <= exits.y {
                cell.x = cell.x + go.s.x;
            } else {
                cell.y = cell.y + go.s.y;
            }
            let cells = (texels + (1 << level) - 1) >> level;
            if t >= b || any(cell < vec2<i32>(0)) || any(cell >= vec2<i32>(cells)) {
                // The segment ends (a walk leaving the map early keeps its last visibility to
                // b): on to the next one, in its first cell.
                close_run(runs, b);
                seg = seg + 1u;
                if seg >= (*segs).count {
                    break;
                }
                r = (*segs).ray[seg];
                t = (*segs).span[seg].x;
                b = (*segs).span[seg].y;
                go = travel(r);
                level = (*segs).level[seg];
                cell = (*segs).cell[seg];
            } else if level < top && any((cell >> vec2<u32>(1u)) != (old >> vec2<u32>(1u))) {
                // Climb when the step left the parent cell.
                level = level + 1u;
                cell = cell >> vec2<u32>(1u);
            }
            lines = (cell + go.exit_side) << vec2<u32>(level);
        }
        let c = crossings(r, vec2<f32>(lines), go.s, n, t, o);
        if descend {
            // On the middle line's high side once the ray has crossed it by t (by the same
            // roots as the exits, not by the projected position, whose rounding may disagree
            // with them and pick a child the ray has already left); where it crosses none on
            // the light's side, by the side it is on.
            let high = select(c.beyond, (vec2<f32>(t) >= c.t) == (go.s > vec2<i32>(0)), c.t < vec2<f32>(1.0e30));
            cell = cell * 2 + select(vec2<i32>(0), vec2<i32>(1), high);
            // The child's exits: the parent's on the parent's exit side, the middle otherwise.
            exits = select(c.t, exits, high == (go.s > vec2<i32>(0)));
        } else {
            exits = c.t;
        }
    }
    (*w).seg = seg;
    (*w).level = level;
    (*w).cell = cell;
    (*w).t = t;
}

// Walks the ray's [a, b] through the shadow map's texels at texel offset o (spot and directional
// lights: one face; a point light: each face over its pyramid's part), adding its lit runs to
// `runs` (integrated when the list fills; the caller flushes the rest).
fn walk_ray(runs: ptr<function, Runs>, ray: AirlightRay, eye: vec3<f32>, dir: vec3<f32>, a: f32, b: f32, o: vec2<f32>) {
    var segs: Segments;
    if frame.shadow.x < 1.5 {
        add_face(&segs, face_ray(0u, eye, dir), a, b, o);
    } else {
        let w = eye - frame.light_position.xyz;
        for (var face = 0u; face < 6u; face = face + 1u) {
            let span = cube_face_span(face, w, dir, a, b);
            if span.y > span.x {
                add_face(&segs, face_ray(face, eye, dir), span.x, span.y, o);
            }
        }
    }
    var w = Walker(0u, segs.span[0].x, segs.level[0], segs.cell[0], segs.count == 0u);
    while !w.done {
        walk(runs, &segs, &w, o);
        if !w.done {
            flush(runs, ray);
        }
    }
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
    // The hard comparison: one walk. The box filter (SHADOW_FILTER 2, common.wgsl) is the mean of
    // the hard comparisons at texel offsets (±½, ±½): four walks, their runs summed, weighted ¼.
    // (Two calls, not one loop over a count: the pipeline constant removes the box branch from
    // the hard pipeline, which a loop of one iteration made 15 % slower on lavapipe.)
    var walks = 1.0;
    if SHADOW_FILTER == 2u {
        for (var k = 0u; k < 4u; k = k + 1u) {
            walk_ray(&runs, ray, eye, dir, a, b, vec2<f32>(f32(k & 1u), f32(k >> 1u)) - vec2<f32>(0.5));
        }
        walks = 4.0;
    } else {
        walk_ray(&runs, ray, eye, dir, a, b, vec2<f32>(0.0));
    }
    flush(&runs, ray);
    var k = runs.sum / walks;
    if runs.closed_form {
        k = 2.0 * exp(-frame.sigma_t.rgb * (ray.c - ray.entry)) / ray.h * k / (4.0 * PI);
    }
    return vec4<f32>(k * frame.sigma_s.rgb * frame.light_intensity.rgb, ds);
}
