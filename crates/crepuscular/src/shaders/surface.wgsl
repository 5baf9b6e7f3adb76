// Surface pass: for each pixel the distance ds to the visible surface and its direct light
// Ls = albedo/π · I0/r² · cosθ · V · e^{−σt ℓ} (Lambertian, two-sided; ℓ the light's path inside
// the medium: r unless a fog box bounds it).

@group(1) @binding(0) var<uniform> object: ObjectUniform;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> VertexOut {
    let world = object.world_from_object * vec4<f32>(position, 1.0);
    var out: VertexOut;
    out.clip = frame.clip_from_world * world;
    out.world = world.xyz;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Geometric (flat) normal from the screen-space derivatives of the world position, turned
    // towards the eye: meshes may be open, so surfaces are two-sided.
    var n = normalize(cross(dpdx(in.world), dpdy(in.world)));
    let to_eye = frame.eye.xyz - in.world;
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    if light_is_directional() {
        // Parallel light of irradiance E: no falloff; the normal offset is a few texels of the
        // orthographic map (frame.shadow.z: its texel size in metres).
        let l = -frame.spot_axis.xyz;
        let cos_sun = max(dot(n, l), 0.0);
        var sun = vec3<f32>(0.0);
        if cos_sun > 0.0 {
            let v = light_visibility(in.world + n * (frame.shadow.z * frame.shadow.w));
            sun = object.albedo.rgb / PI * frame.light_intensity.rgb * cos_sun * v * exp(-frame.sigma_t.rgb * light_path(in.world, 0.0));
        }
        return vec4<f32>(sun, length(to_eye));
    }
    let to_light = frame.light_position.xyz - in.world;
    let r = length(to_light);
    let l = to_light / r;
    let cos_theta = max(dot(n, l), 0.0);
    var ls = vec3<f32>(0.0);
    if cos_theta > 0.0 {
        // Normal offset against shadow acne: a few texels' footprint at this distance.
        let offset = n * (frame.shadow.z * r * frame.shadow.w);
        let v = light_visibility(in.world + offset);
        ls = object.albedo.rgb / PI * frame.light_intensity.rgb / (r * r) * cos_theta * v * exp(-frame.sigma_t.rgb * light_path(in.world, r));
    }
    return vec4<f32>(ls, length(to_eye));
}
