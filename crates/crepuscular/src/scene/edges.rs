//! Edge adjacency of a welded triangle mesh, for the shadow volumes' silhouettes (Wyman &
//! Ramsey 2008, after Crow 1977): every undirected edge with the third vertices of the faces
//! on either side, or marked [`ALWAYS`] (extruded whatever the light) where it cannot be
//! classified — a boundary edge, an edge of three or more faces, or two faces wound the same
//! way — which keeps the volumes conservative on open and non-manifold meshes.

use std::collections::HashMap;

use super::Mesh;

/// Marks an edge that is extruded whatever the light position.
pub const ALWAYS: u32 = u32::MAX;

/// One edge for the GPU: `(v0, v1, a, b)`; `a`, `b` the third vertices of the faces that hold
/// the directed edges `v0→v1` and `v1→v0`; `b == ALWAYS` for edges that are always extruded.
pub type EdgeRecord = [u32; 4];

/// What [`build_edges`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeCounts {
    /// Edges with exactly two consistently wound faces (classified per frame).
    pub manifold: usize,
    /// Edges of one face.
    pub boundary: usize,
    /// Edges of three or more faces, or of two faces with the same direction.
    pub non_manifold: usize,
}

/// Builds the edge list of a welded mesh.
pub fn build_edges(mesh: &Mesh) -> (Vec<EdgeRecord>, EdgeCounts) {
    // Undirected edge → (directed uses as (from, to, third vertex)), in first-seen order.
    let mut index: HashMap<(u32, u32), usize> = HashMap::with_capacity(mesh.triangles.len() * 3 / 2);
    let mut uses: Vec<Vec<(u32, u32, u32)>> = Vec::with_capacity(mesh.triangles.len() * 3 / 2);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let key = (a.min(b), a.max(b));
            let i = *index.entry(key).or_insert_with(|| {
                uses.push(Vec::with_capacity(2));
                uses.len() - 1
            });
            uses[i].push((a, b, c));
        }
    }
    let mut counts = EdgeCounts::default();
    let edges = uses
        .iter()
        .map(|u| match u.as_slice() {
            [(a0, b0, c0), (a1, b1, c1)] if a0 == b1 && b0 == a1 => {
                counts.manifold += 1;
                [*a0, *b0, *c0, *c1]
            }
            [(a0, b0, c0)] => {
                counts.boundary += 1;
                [*a0, *b0, *c0, ALWAYS]
            }
            more => {
                counts.non_manifold += 1;
                let (a0, b0, c0) = more[0];
                [a0, b0, c0, ALWAYS]
            }
        })
        .collect();
    (edges, counts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes::Shape;

    #[test]
    fn closed_meshes_have_only_manifold_edges() {
        // A closed 2-manifold has E = 3F/2 edges, each with two opposite directed uses.
        let m = Shape::Torus { major_radius: 1.0, minor_radius: 0.3, segments: 24, sides: 12 }.mesh();
        let (edges, c) = build_edges(&m);
        assert_eq!(c, EdgeCounts { manifold: m.triangles.len() * 3 / 2, boundary: 0, non_manifold: 0 });
        assert_eq!(edges.len(), c.manifold);
        assert!(edges.iter().all(|e| e[3] != ALWAYS));
    }

    #[test]
    fn open_and_non_manifold_edges_are_always_extruded() {
        // Two triangles sharing an edge: 1 manifold edge and 4 boundary edges.
        let mut m = Mesh {
            positions: vec![glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y, glam::Vec3::new(1.0, 1.0, 0.0)],
            triangles: vec![[0, 1, 2], [2, 1, 3]],
        };
        let (_, c) = build_edges(&m);
        assert_eq!(c, EdgeCounts { manifold: 1, boundary: 4, non_manifold: 0 });
        // A third face on the shared edge makes it non-manifold; a flipped face makes its
        // shared edge inconsistently wound (both uses in the same direction).
        m.positions.push(glam::Vec3::Z);
        m.triangles.push([1, 2, 4]);
        let (edges, c) = build_edges(&m);
        assert_eq!(c.non_manifold, 1);
        assert_eq!(edges.iter().filter(|e| e[3] == ALWAYS).count(), c.boundary + c.non_manifold);
    }

    #[test]
    fn the_stanford_dragon_has_its_documented_defects() {
        let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/meshes/dragon_vrip_res3.ply.gz"));
        let m = crate::scene::loaders::load_mesh(path).unwrap();
        let (_, c) = build_edges(&m);
        // assets/CREDITS.md (this crate): 2,094 edges on three or more faces. Inconsistent pairs add to ours.
        assert!(c.non_manifold >= 2094, "{c:?}");
        assert_eq!(c.manifold + c.boundary + c.non_manifold, build_edges(&m).0.len());
    }
}
