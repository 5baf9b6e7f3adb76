// Shadow volumes (Wyman & Ramsey 2008): every edge of every shadow caster is tested in a compute
// pass (CLASSIFY) and extruded in the vertex shader, away from the light, when it is a silhouette edge
// (its two faces disagree on facing the light) or when it cannot be classified — a boundary
// edge, an edge of three or more faces, or inconsistent winding — which keeps the volume
// conservative on open and non-manifold meshes. Rasterised against the scene's depth buffer
// (depth test, no write), the fragments' eye distances are blended with MIN into d_front and
// MAX into d_back.

// Every caster's object-space positions, three floats per vertex, and every caster's edges, each
// caster's at the offsets its `ObjectUniform.mesh` gives (passes/geometry.rs, the caster arrays).
@group(2) @binding(0) var<storage, read> positions: array<f32>;
// Per edge: (v0, v1, a, b), vertex indices within the caster's mesh: a, b the third vertices of
// the faces holding v0→v1 and v1→v0; b = 0xffffffff marks an edge that is always extruded.
@group(2) @binding(1) var<storage, read> edges: array<vec4<u32>>;

const ALWAYS: u32 = 0xffffffffu;

// Vertex `i` of the mesh of the object `o`, in world space.
fn world_position(o: ObjectUniform, i: u32) -> vec3<f32> {
    let v = 3u * (o.mesh.x + i);
    return (o.world_from_object * vec4<f32>(positions[v], positions[v + 1u], positions[v + 2u], 1.0)).xyz;
}

#ifdef CLASSIFY
// Compute pass, one dispatch per caster (its uniform at a dynamic offset): one invocation per
// edge appends the silhouettes to the list shared by every caster, as (slot, edge), and counts
// their vertices into the list's one indirect draw, so the vertex stage only sees silhouette
// quads and every caster's quads are one draw.
struct DrawArgs {
    vertex_count: atomic<u32>,
    instance_count: u32,
    first_vertex: u32,
    first_instance: u32,
};
@group(1) @binding(0) var<uniform> object: ObjectUniform;
@group(2) @binding(2) var<storage, read_write> silhouettes: array<vec2<u32>>;
// Cleared to zeros before the pass.
@group(2) @binding(3) var<storage, read_write> draw: DrawArgs;

@compute @workgroup_size(64)
fn classify(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    // Rows of at most 65,535 workgroups (the per-dimension limit): edge = x + y · row width.
    let index = id.x + id.y * groups.x * 64u;
    if index >= object.mesh.z {
        return;
    }
    let edge = object.mesh.y + index;
    let e = edges[edge];
    var silhouette = e.w == ALWAYS;
    if !silhouette {
        let p0 = world_position(object, e.x);
        let p1 = world_position(object, e.y);
        let faces_a = dot(cross(p1 - p0, world_position(object, e.z) - p0), towards_light(p0)) > 0.0;
        let faces_b = dot(cross(p0 - p1, world_position(object, e.w) - p1), towards_light(p1)) > 0.0;
        silhouette = faces_a != faces_b;
    }
    if silhouette {
        // Every writer stores the same 1: the draw has one instance once it has a quad.
        draw.instance_count = 1u;
        let slot = atomicAdd(&draw.vertex_count, 6u) / 6u;
        silhouettes[slot] = vec2<u32>(object.mesh.w, edge);
    }
}
#else
// Every object slot (the object uniforms bound whole, as storage).
@group(1) @binding(0) var<storage, read> objects: array<ObjectSlot>;
@group(2) @binding(2) var<storage, read> silhouettes: array<vec2<u32>>;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32) -> VertexOut {
    let s = silhouettes[vertex / 6u];
    let o = objects[s.x].object;
    let e = edges[s.y];
    // Quad corners 0: p0, 1: p1, 2: p1 extruded, 3: p0 extruded; triangles (0 1 2) (0 2 3).
    let extrude = frame.march.w;
    var p: vec3<f32>;
    switch vertex % 6u {
        case 1u: { p = world_position(o, e.y); }
        case 2u, 4u: { let p1 = world_position(o, e.y); p = p1 + light_travel(p1) * extrude; }
        case 5u: { let p0 = world_position(o, e.x); p = p0 + light_travel(p0) * extrude; }
        default: { p = world_position(o, e.x); }
    }
    var out: VertexOut;
    out.clip = frame.clip_from_world * vec4<f32>(p, 1.0);
    out.world = p;
    return out;
}

struct Distances {
    @location(0) front: vec4<f32>,
    @location(1) back: vec4<f32>,
};

@fragment
fn fs_main(in: VertexOut) -> Distances {
    let d = length(in.world - frame.eye.xyz);
    return Distances(vec4<f32>(d, 0.0, 0.0, 0.0), vec4<f32>(d, 0.0, 0.0, 0.0));
}

// The thesis mask (passes/thesis_mask.rs) draws the same quads, depth test off, as coverage.
@fragment
fn fs_mask() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0, 0.0, 0.0, 0.0);
}
#endif
