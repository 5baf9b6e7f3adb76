// Shadow volumes (Wyman & Ramsey 2008): every edge of every shadow caster is a degenerate quad
// extruded here in the vertex shader, away from the light, when it is a silhouette edge
// (its two faces disagree on facing the light) or when it cannot be classified — a boundary
// edge, an edge of three or more faces, or inconsistent winding — which keeps the volume
// conservative on open and non-manifold meshes. Rasterised against the scene's depth buffer
// (depth test, no write), the fragments' eye distances are blended with MIN into d_front and
// MAX into d_back.

struct ObjectUniform {
    world_from_object: mat4x4<f32>,
    albedo: vec4<f32>,
};

@group(1) @binding(0) var<uniform> object: ObjectUniform;
// Object-space positions, three floats per vertex (tightly packed, as the vertex buffer).
@group(2) @binding(0) var<storage, read> positions: array<f32>;
// Per edge: (v0, v1, a, b): a, b the third vertices of the faces holding v0→v1 and v1→v0;
// b = 0xffffffff marks an edge that is always extruded.
@group(2) @binding(1) var<storage, read> edges: array<vec4<u32>>;

const ALWAYS: u32 = 0xffffffffu;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

fn world_position(i: u32) -> vec3<f32> {
    let p = vec3<f32>(positions[3u * i], positions[3u * i + 1u], positions[3u * i + 2u]);
    return (object.world_from_object * vec4<f32>(p, 1.0)).xyz;
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32) -> VertexOut {
    let e = edges[vertex / 6u];
    let corner = vertex % 6u;
    let light = frame.light_position.xyz;
    let p0 = world_position(e.x);
    let p1 = world_position(e.y);
    var silhouette = e.w == ALWAYS;
    if !silhouette {
        let pa = world_position(e.z);
        let pb = world_position(e.w);
        let faces_a = dot(cross(p1 - p0, pa - p0), light - p0) > 0.0;
        let faces_b = dot(cross(p0 - p1, pb - p1), light - p1) > 0.0;
        silhouette = faces_a != faces_b;
    }
    var out: VertexOut;
    if !silhouette {
        // Outside the clip volume: the edge's two triangles are dropped.
        out.clip = vec4<f32>(0.0, 0.0, -2.0, 1.0);
        out.world = p0;
        return out;
    }
    // Quad corners 0: p0, 1: p1, 2: p1 extruded, 3: p0 extruded; triangles (0 1 2) (0 2 3).
    let extrude = frame.march.w;
    var p = p0;
    switch corner {
        case 1u: { p = p1; }
        case 2u, 4u: { p = p1 + normalize(p1 - light) * extrude; }
        case 5u: { p = p0 + normalize(p0 - light) * extrude; }
        default: { p = p0; }
    }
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
