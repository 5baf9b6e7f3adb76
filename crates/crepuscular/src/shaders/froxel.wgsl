// The froxel method (Wronski, "Volumetric Fog", SIGGRAPH 2014; Hillaire, "Physically Based and
// Unified Volumetric Rendering in Frostbite", SIGGRAPH 2015): a grid over the view frustum,
// `grid.w` pixels per froxel in x and y, `grid.z` slices in view depth z spaced by
// w(z) = ln(1 + z/c) / ln(1 + far/c) (even below c, exponential beyond), three passes:
// INJECT: per froxel, the in-scattered radiance per metre at its centre, or with HISTORY at one
//   point a frame (the same Halton offset in every froxel, as Unreal's and Godot's), blended
//   with last frame's grid, and the mean of several points where there is no history yet (light
//   visibility through the shadow map, phase, light fall-off and attenuation: the very
//   functions the other methods use);
// INTEGRATE: per column, front to back, Hillaire's energy-conserving step
//   ∫ e^{-σt t} S dt = S (1 − e^{-σt ℓ}) / σt over each slice of ray length ℓ, times the
//   transmittance so far; the grid then holds Lsctr from the eye to each slice's far boundary;
// LOOKUP: per scattering pixel, trilinear interpolation of that grid at the pixel's view depth
//   (the value at z = 0 being 0), into the Lsctr target the composite reads.
// Storage: flat arrays, froxel (i, j, k) at (k·gy + j)·gx + i; the 3D passes are dispatched as
// 2D grids of gx × (gy·gz) invocations.

struct FroxelParams {
    // gx, gy, gz, pixels per froxel side.
    grid: vec4<u32>,
    // x: far (m, view depth of the last boundary); y: c (m); z: 1 / ln(1 + far/c);
    // w: history weight (0: no history).
    depth: vec4<f32>,
    // x: the number of points injected per froxel (1, or HISTORY_MISS_SAMPLES on a history miss).
    samples: vec4<u32>,
    // The points' offsets inside a froxel, in [0, 1)³ of its x, y and slice, the same for every
    // froxel: the cell centre without history, one Halton (2, 3, 5) point a frame with it.
    offsets: array<vec4<f32>, 4>,
};

@group(1) @binding(0) var<uniform> froxels: FroxelParams;

fn froxel_index(i: u32, j: u32, k: u32) -> u32 {
    return (k * froxels.grid.y + j) * froxels.grid.x + i;
}

// View depth at slice coordinate w ∈ [0, 1].
fn depth_at(w: f32) -> f32 {
    return froxels.depth.y * (exp(w / froxels.depth.z) - 1.0);
}

// Slice coordinate ∈ [0, 1] of view depth z.
fn slice_of(z: f32) -> f32 {
    return clamp(log(1.0 + max(z, 0.0) / froxels.depth.y) * froxels.depth.z, 0.0, 1.0);
}

// The camera's unit forward axis (view depth z = distance along a ray · dot(ray, forward)).
fn forward() -> vec3<f32> {
    return frame.ray_basis[2].xyz;
}

#ifdef INJECT
@group(1) @binding(1) var<storage, read_write> injected: array<vec4<f32>>;
#ifdef HISTORY
@group(1) @binding(2) var<storage, read> last_injected: array<vec4<f32>>;
#endif

// In-scattered radiance per metre of ray at the point of froxel (i, j, k) at offset r, before
// the eye-side attenuation (the integration's): thesis Eq. 1's integrand times e^{σt·x}.
fn inscattered(i: u32, j: u32, k: u32, r: vec3<f32>) -> vec3<f32> {
    let g = froxels.grid;
    let pixel = (vec2<f32>(f32(i), f32(j)) + r.xy) * f32(g.w);
    let dir = camera_ray(pixel);
    let z = depth_at((f32(k) + r.z) / f32(g.z));
    let x = z / dot(dir, forward());
    let p = frame.eye.xyz + dir * x;
    let to_p = p - frame.light_position.xyz;
    let d2 = dot(to_p, to_p);
    let d = sqrt(d2);
    let v = light_visibility(p);
    // Nothing is scattered inside the light's ball (LIGHT_RADIUS, common.wgsl).
    if v <= 0.0 || d < LIGHT_RADIUS {
        return vec3<f32>(0.0);
    }
    return v * phase(to_p / d, dir) / d2 * exp(-frame.sigma_t.rgb * d) * frame.sigma_s.rgb * frame.light_intensity.rgb;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = froxels.grid;
    if id.x >= g.x || id.y >= g.y * g.z {
        return;
    }
    let i = id.x;
    let j = id.y % g.y;
    let k = id.y / g.y;
    var s = vec3<f32>(0.0);
    for (var n = 0u; n < froxels.samples.x; n = n + 1u) {
        s = s + inscattered(i, j, k, froxels.offsets[n].xyz);
    }
    s = s / f32(froxels.samples.x);
    let index = froxel_index(i, j, k);
#ifdef HISTORY
    s = mix(s, last_injected[index].rgb, froxels.depth.w);
#endif
    injected[index] = vec4<f32>(s, 0.0);
}
#endif

#ifdef INTEGRATE
@group(1) @binding(1) var<storage, read> injected: array<vec4<f32>>;
@group(1) @binding(2) var<storage, read_write> integrated: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = froxels.grid;
    if id.x >= g.x || id.y >= g.y {
        return;
    }
    // The column's centre ray.
    let dir = camera_ray((vec2<f32>(id.xy) + vec2<f32>(0.5)) * f32(g.w));
    let cos_view = dot(dir, forward());
    let sigma_t = frame.sigma_t.rgb;
    var sum = vec3<f32>(0.0);
    var transmittance = vec3<f32>(1.0);
    var z0 = 0.0;
    for (var k = 0u; k < g.z; k = k + 1u) {
        let z1 = depth_at(f32(k + 1u) / f32(g.z));
        let span = (z1 - z0) / cos_view;
        let through = exp(-sigma_t * span);
        // ∫_0^ℓ e^{-σt t} dt per channel (ℓ where σt vanishes).
        let weight = select((vec3<f32>(1.0) - through) / sigma_t, vec3<f32>(span), sigma_t < vec3<f32>(1e-7));
        let index = froxel_index(id.x, id.y, k);
        sum = sum + transmittance * injected[index].rgb * weight;
        transmittance = transmittance * through;
        integrated[index] = vec4<f32>(sum, 0.0);
        z0 = z1;
    }
}
#endif

#ifdef LOOKUP
@group(1) @binding(1) var<storage, read> integrated: array<vec4<f32>>;
@group(1) @binding(2) var surface: texture_2d<f32>;
@group(1) @binding(3) var lsctr_out: texture_storage_2d<rgba32float, write>;

// Lsctr of column c from the eye to slice coordinate s = w·gz (slice k's far boundary at s = k + 1,
// the eye at s = 0 with value 0), linear between boundaries.
fn column_at(c: vec2<u32>, s: f32) -> vec3<f32> {
    let t = s - 1.0;
    if t < 0.0 {
        return integrated[froxel_index(c.x, c.y, 0u)].rgb * s;
    }
    let lo = min(u32(floor(t)), froxels.grid.z - 1u);
    let hi = min(lo + 1u, froxels.grid.z - 1u);
    let f = t - floor(t);
    return mix(integrated[froxel_index(c.x, c.y, lo)].rgb, integrated[froxel_index(c.x, c.y, hi)].rgb, f);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let full = scatter_pixel(id.xy);
    let ds = textureLoad(surface, vec2<i32>(full), 0).w;
    let centre = vec2<f32>(full) + vec2<f32>(0.5);
    let dir = camera_ray(centre);
    let s = slice_of(ds * dot(dir, forward())) * f32(froxels.grid.z);
    // Bilinear over the four nearest columns (column centres at (i + 0.5)·tile), clamped at the edges.
    let g = centre / f32(froxels.grid.w) - vec2<f32>(0.5);
    let base = floor(g);
    let f = g - base;
    let last = vec2<i32>(froxels.grid.xy) - vec2<i32>(1);
    let c0 = vec2<u32>(clamp(vec2<i32>(base), vec2<i32>(0), last));
    let c1 = vec2<u32>(clamp(vec2<i32>(base) + vec2<i32>(1), vec2<i32>(0), last));
    let top = mix(column_at(c0, s), column_at(vec2<u32>(c1.x, c0.y), s), f.x);
    let bottom = mix(column_at(vec2<u32>(c0.x, c1.y), s), column_at(c1, s), f.x);
    textureStore(lsctr_out, vec2<i32>(id.xy), vec4<f32>(mix(top, bottom, f.y), ds));
}
#endif
