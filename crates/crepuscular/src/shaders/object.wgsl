// One object slot of the object store (passes/geometry.rs, `ObjectUniform`): its placement, its
// albedo, and where its mesh lies in the shadow casters' shared arrays.
struct ObjectUniform {
    world_from_object: mat4x4<f32>,
    albedo: vec4<f32>,
    // (first vertex in the caster positions, first edge in the caster edges, edge count, slot);
    // zero for an object that casts no shadow.
    mesh: vec4<u32>,
};

// An object slot in a storage array: the uniform buffer's 256-byte stride (`UNIFORM_STRIDE`).
struct ObjectSlot {
    @size(256) object: ObjectUniform,
};
