//! The node tree of a glTF file: the scene a viewer would show (the default scene, else the
//! first, else every root node, else every mesh untransformed), each node's world matrix, and
//! the counting walk that adds up what the drawn primitives will produce from the accessors'
//! declared counts, against the limits, before anything is decoded.

use ::gltf::json;
use glam::{DMat4, DQuat, DVec3};

use super::{Loader, Totals, Visit};
use crate::error::Result;

impl<'a> Loader<'a> {
    /// Calls `visit(self, mesh, world matrix, node)` for every drawn mesh instance (`node` is
    /// `None` when the file has no nodes and meshes are drawn as they are).
    pub(super) fn walk(&mut self, visit: &mut Visit<'_, 'a>) -> Result<()> {
        let root = self.root;
        let scene = root.scene.map(|s| s.value()).or(if root.scenes.is_empty() { None } else { Some(0) });
        let roots: Vec<usize> = match scene {
            Some(s) => {
                let scene = root.scenes.get(s).ok_or_else(|| self.err("scene", format!("scene {s} does not exist")))?;
                scene.nodes.iter().map(|n| n.value()).collect()
            }
            None if root.nodes.is_empty() => {
                // No node tree at all: every mesh, as is.
                for m in 0..root.meshes.len() {
                    visit(self, m, DMat4::IDENTITY, None)?;
                }
                return Ok(());
            }
            None => {
                let mut is_child = vec![false; root.nodes.len()];
                for node in &root.nodes {
                    for child in node.children.iter().flatten() {
                        if let Some(c) = is_child.get_mut(child.value()) {
                            *c = true;
                        }
                    }
                }
                (0..root.nodes.len()).filter(|&n| !is_child[n]).collect()
            }
        };
        let mut visited = vec![false; root.nodes.len()];
        // Depth-first with an explicit stack of (node, its world matrix, next child to visit): a
        // long node chain cannot overflow the call stack, and a node with a million children
        // takes one entry, not a million.
        let mut stack: Vec<(usize, DMat4, usize)> = Vec::new();
        let mut enter = |loader: &mut Self, n: usize, parent: DMat4, referrer: Option<usize>| -> Result<DMat4> {
            let referrer = || referrer.map_or("scene nodes".to_string(), |p| format!("node {p} children"));
            let node = root.nodes.get(n).ok_or_else(|| loader.err(referrer(), format!("node {n} does not exist")))?;
            if std::mem::replace(&mut visited[n], true) {
                return Err(
                    loader.err(referrer(), format!("node {n} is reached twice (the node hierarchy must be a tree)"))
                );
            }
            let world = parent * loader.local_transform(n, node)?;
            if let Some(mesh) = node.mesh {
                let m = mesh.value();
                if m >= root.meshes.len() {
                    return Err(loader.err(format!("node {n}"), format!("mesh {m} does not exist")));
                }
                visit(loader, m, world, Some(n))?;
            }
            Ok(world)
        };
        for r in roots {
            let world = enter(self, r, DMat4::IDENTITY, None)?;
            stack.push((r, world, 0));
            while let Some((n, world, next)) = stack.last_mut() {
                let (n, world) = (*n, *world);
                let children = root.nodes.get(n).and_then(|node| node.children.as_deref()).unwrap_or_default();
                match children.get(*next) {
                    Some(child) => {
                        *next += 1;
                        let child_world = enter(self, child.value(), world, Some(n))?;
                        stack.push((child.value(), child_world, 0));
                    }
                    None => {
                        stack.pop();
                    }
                }
            }
        }
        Ok(())
    }

    fn local_transform(&self, n: usize, node: &json::scene::Node) -> Result<DMat4> {
        if let Some(m) = node.matrix {
            return Ok(DMat4::from_cols_array(&m.map(f64::from)));
        }
        let t = node.translation.map_or(DVec3::ZERO, |t| DVec3::from(t.map(f64::from)));
        let s = node.scale.map_or(DVec3::ONE, |s| DVec3::from(s.map(f64::from)));
        let r = match node.rotation {
            Some(json::scene::UnitQuaternion([x, y, z, w])) => {
                let q = DQuat::from_xyzw(x.into(), y.into(), z.into(), w.into());
                let len = q.length();
                if !(len.is_finite() && len > 0.0) {
                    return Err(self.err(format!("node {n}"), "rotation is not a valid quaternion"));
                }
                q / len
            }
            None => DQuat::IDENTITY,
        };
        Ok(DMat4::from_scale_rotation_translation(s, r, t))
    }

    /// Adds mesh `m`'s declared vertices and triangles to `totals`; fails past the limits.
    pub(super) fn count(&mut self, m: usize, node: Option<usize>, totals: &mut Totals) -> Result<()> {
        let (vertices, triangles) = match self.counts.get(m).copied().flatten() {
            Some(c) => c,
            None => {
                let c = self.declared_counts(m)?;
                self.counts[m] = Some(c);
                c
            }
        };
        totals.vertices = totals.vertices.saturating_add(vertices);
        totals.triangles = totals.triangles.saturating_add(triangles);
        let location = || Some(node.map_or(format!("mesh {m}"), |n| format!("node {n} (mesh {m})")));
        let what = |n: u64, kind: &str| {
            format!(
                "the drawn meshes have at least {n} {kind} (counted from the accessors before decoding; \
                 instances count once per node)"
            )
        };
        if totals.triangles > self.limits.max_triangles as u64 {
            return Err(self.limits.too_many_triangles(self.path, location(), &what(totals.triangles, "triangles")));
        }
        if totals.vertices > self.limits.max_vertices() as u64 {
            return Err(self.limits.too_many_vertices(self.path, location(), &what(totals.vertices, "vertices")));
        }
        Ok(())
    }

    /// The vertices and triangles mesh `m` declares, without reading any buffer. Also checks
    /// the primitive modes and that the accessors exist.
    fn declared_counts(&self, m: usize) -> Result<(u64, u64)> {
        let mesh = self.root.meshes.get(m).ok_or_else(|| self.err("meshes", format!("mesh {m} does not exist")))?;
        let (mut vertices, mut triangles) = (0u64, 0u64);
        for (k, primitive) in mesh.primitives.iter().enumerate() {
            let at = format!("mesh {m} primitive {k}");
            let (position, indices) = self.primitive_accessors(&at, primitive)?;
            let count = |a: usize| {
                self.root
                    .accessors
                    .get(a)
                    .map(|a| a.count.0)
                    .ok_or_else(|| self.err(format!("accessor {a}"), format!("accessor {a} does not exist")))
            };
            let v = count(position)?;
            vertices = vertices.saturating_add(v);
            triangles = triangles.saturating_add(match indices {
                Some(i) => count(i)? / 3,
                None => v / 3,
            });
        }
        Ok((vertices, triangles))
    }
}
