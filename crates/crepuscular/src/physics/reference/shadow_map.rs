//! Shadow-map visibility: `V(p)` from the GPU renderer's own shadow map, read back, by the
//! hard depth comparison of its lookup (the module docs of [`super`], "Shadow-map
//! visibility").

use glam::{DVec3, DVec4};

/// A shadow map as the GPU renderer drew it, read back: `V(p)` by the hard depth comparison
/// of its lookup (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowMapVisibility {
    /// Texels per side.
    pub size: u32,
    /// Clip from world of each face (one for a spot light; six for a point light, in the order
    /// +X −X +Y −Y +Z −Z), the `f32` matrices the renderer drew and looked up with.
    pub clip_from_world: Vec<glam::Mat4>,
    /// Stored depth of each face, row-major from the top-left (texel row 0 is `uv.y = 0`).
    pub depth: Vec<Vec<f32>>,
    /// Texel offset of the comparison: the texel compared is `floor(uv·size + offset)` per
    /// axis, clamped to the map. `[0, 0]` is the hard lookup; the box filter
    /// ([`crate::options::ShadowFilter::Box`]) is by definition the mean of the four hard
    /// lookups at offsets `(±½, ±½)` ([`Self::box_offsets`]), so its reference is the mean of
    /// the four references.
    pub offset: [f64; 2],
}

impl ShadowMapVisibility {
    /// `V(p)` for a light at `light`.
    pub fn visible(&self, light: DVec3, p: DVec3) -> bool {
        let face = if self.clip_from_world.len() == 1 { 0 } else { cube_face(p - light) };
        let c = self.clip_from_world[face].as_dmat4() * DVec4::from((p, 1.0));
        if c.w <= 0.0 {
            return false;
        }
        let ndc = c.truncate() / c.w;
        let (u, v) = (ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            return true;
        }
        let n = self.size as f64;
        let texel = |x: f64, o: f64| ((x * n + o).floor().max(0.0) as usize).min(self.size as usize - 1);
        let (i, j) = (texel(u, self.offset[0]), texel(v, self.offset[1]));
        ndc.z.min(1.0) <= self.depth[face][j * self.size as usize + i] as f64
    }

    /// The four hard lookups whose mean is the box filter: this map at texel offsets `(±½, ±½)`.
    pub fn box_offsets(&self) -> [ShadowMapVisibility; 4] {
        [[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5], [0.5, 0.5]].map(|offset| Self { offset, ..self.clone() })
    }
}

/// The cube face (+X −X +Y −Y +Z −Z) whose 90° frustum holds direction `v`: its major axis,
/// ties to x before y before z (as `common.wgsl`'s `cube_face`).
fn cube_face(v: DVec3) -> usize {
    let a = v.abs();
    if a.x >= a.y && a.x >= a.z {
        return if v.x > 0.0 { 0 } else { 1 };
    }
    if a.y >= a.z {
        return if v.y > 0.0 { 2 } else { 3 };
    }
    if v.z > 0.0 {
        4
    } else {
        5
    }
}
