//! Triangle meshes: positions and indexed triangles, welded by position.
//!
//! Every loader (OBJ, PLY, STL, glTF) and every built-in shape produces a [`Mesh`]. Meshes are
//! welded by exact position on load: files split vertices at seams (normals, UVs, STL has no
//! sharing at all), and the shadow-volume edge adjacency of later passes needs shared vertices.

use glam::Vec3;

/// An indexed triangle mesh in object space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, unique after welding.
    pub positions: Vec<Vec3>,
    /// Triangles as counter-clockwise (seen from outside) vertex index triples.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Axis-aligned bounds `(min, max)`; `(0, 0)` for an empty mesh.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        if self.positions.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        self.positions
            .iter()
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
    }

    /// Merges vertices with bit-identical positions and drops triangles that become degenerate
    /// (two equal indices). Keeps the first occurrence's order, so welding is deterministic.
    pub fn weld(&mut self) {
        use std::collections::HashMap;
        let mut map: HashMap<[u32; 3], u32> = HashMap::with_capacity(self.positions.len());
        let mut positions = Vec::with_capacity(self.positions.len());
        let remap: Vec<u32> = self
            .positions
            .iter()
            .map(|p| {
                // -0.0 and 0.0 are the same point.
                let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
                *map.entry(key).or_insert_with(|| {
                    positions.push(*p + Vec3::ZERO);
                    (positions.len() - 1) as u32
                })
            })
            .collect();
        self.positions = positions;
        self.triangles = self
            .triangles
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
    }

    /// The triangles as position triples (for comparing meshes from different formats).
    pub fn triangle_positions(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.triangles.iter().map(|t| t.map(|i| self.positions[i as usize]))
    }
}
