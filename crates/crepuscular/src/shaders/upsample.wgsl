// Depth-aware upsampling of reduced-resolution scattering (as Wyman & Ramsey 2008 and engines
// do): each full-resolution pixel blends the four nearest low-resolution samples with bilinear
// weights times a depth-similarity weight, so shafts do not bleed across silhouettes; where no
// neighbour has a similar depth it takes the neighbour nearest in depth.

@group(1) @binding(0) var surface: texture_2d<f32>;
@group(1) @binding(1) var low: texture_2d<f32>;
@group(1) @binding(2) var lsctr_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(lsctr_out);
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let ds = textureLoad(surface, vec2<i32>(id.xy), 0).w;
    let low_size = vec2<i32>(textureDimensions(low));
    let s = f32(frame.scatter.x);
    // Low-resolution sample i sits at the centre of full-resolution pixel i·s + s/2.
    let pos = (vec2<f32>(id.xy) - vec2<f32>(floor(s / 2.0))) / s;
    let base = vec2<i32>(floor(pos));
    let f = pos - vec2<f32>(base);
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    var nearest = vec3<f32>(0.0);
    var nearest_gap = 3.0e38;
    for (var k = 0; k < 4; k = k + 1) {
        let o = vec2<i32>(k & 1, k >> 1u);
        let q = clamp(base + o, vec2<i32>(0), low_size - 1);
        let sample = textureLoad(low, q, 0);
        let bilinear = select(1.0 - f.x, f.x, o.x == 1) * select(1.0 - f.y, f.y, o.y == 1);
        let gap = abs(sample.w - ds);
        // Similar depth: within 2 % of the distance.
        let w = bilinear * exp(-gap / (0.02 * ds + 1e-4));
        sum = sum + w * sample.rgb;
        weight = weight + w;
        if gap < nearest_gap {
            nearest_gap = gap;
            nearest = sample.rgb;
        }
    }
    var out = nearest;
    if weight > 1e-3 {
        out = sum / weight;
    }
    textureStore(lsctr_out, vec2<i32>(id.xy), vec4<f32>(out, ds));
}
