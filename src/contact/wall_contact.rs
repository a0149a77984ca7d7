//! Sphere against triangulated walls: closest features, and the dedup rule that makes a sphere
//! feel one contact per touched surface.
//!
//! # Dedup rule
//! For one sphere, every nearby triangle gives its closest point `q` (face, edge or vertex
//! region) if it lies within the radius and the centre is on the triangle's fluid side. These
//! candidates are sorted by distance (nearest first, ties by triangle index) and kept greedily:
//! a candidate is dropped when its feature key equals that of a kept contact (the same edge or
//! vertex reached from two triangles), or when its point lies on or behind the tangent plane of
//! a kept contact, `(q - q_k)·n_k <= tol`: the point then belongs to a surface already felt
//! through that contact. This keeps one contact on a flat surface whatever its triangulation
//! (the shared edge of two triangles, a quad's diagonal), one at a convex edge (both triangles
//! reach the same edge point), and both faces in a concave corner (each face point lies in front
//! of the other's plane).

use super::triangle::{closest_point_on_triangle, TriangleRegion};
use super::wall_mesh::WallMesh;
use crate::math::Vec3;

/// One sphere-wall contact found this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallTouch {
    /// Triangle that holds the contact point.
    pub triangle: u32,
    /// History feature key (facet, or edge/vertex key from [`WallMesh`]).
    pub feature: u32,
    /// Contact point on the wall [m].
    pub point: Vec3,
    /// Unit normal from the wall to the sphere centre.
    pub normal: Vec3,
    /// Overlap R - |x - q| > 0 [m].
    pub overlap: f64,
}

/// Tangent-plane tolerance of the dedup rule, relative to the sphere radius.
const HIDE_TOL: f64 = 1e-7;

/// For a sphere at `centre` [m] of `radius` [m] that touches none of the `candidates` (by
/// [`sphere_wall_touches`]' rule): a lower bound [m] of how far it must move before it touches
/// one. That rule needs the centre's plane distance h in (0, radius) and the distance to the
/// triangle below the radius; h changes by at most the motion, and so does the distance. So a
/// centre behind the plane (h <= 0) must move at least -h, one at h >= radius at least
/// h - radius, and one within reach of the plane (but off the triangle) at least its distance to
/// the triangle less the radius.
pub fn sphere_wall_gap(mesh: &WallMesh, candidates: &[u32], centre: &Vec3, radius: f64) -> f64 {
    let mut lower = f64::INFINITY;
    for &ti in candidates {
        let t = &mesh.triangles[ti as usize];
        let h = (centre - t.vertices[0]).dot(&t.normal);
        let g = if h <= 0.0 {
            -h
        } else if h >= radius {
            h - radius
        } else {
            let (q, _) = closest_point_on_triangle(centre, &t.vertices);
            ((centre - q).norm() - radius).max(0.0)
        };
        lower = lower.min(g);
    }
    lower
}

/// Finds the deduplicated wall contacts of a sphere at `centre` with `radius` among the
/// triangles `candidates`, appending them to `out` (cleared first) in a deterministic order.
pub fn sphere_wall_touches(mesh: &WallMesh, candidates: &[u32], centre: &Vec3, radius: f64, out: &mut Vec<WallTouch>) {
    out.clear();
    let r2 = radius * radius;
    for &ti in candidates {
        let t = &mesh.triangles[ti as usize];
        // Distance to the triangle's plane: it equals (x - q)·n for any q on the triangle, so it
        // must lie in (0, R) (fluid side, within reach); exact and cheaper than the box test.
        let h = (centre - t.vertices[0]).dot(&t.normal);
        if h <= 0.0 || h >= radius {
            continue;
        }
        let (lo, hi) = &mesh.tri_box[ti as usize];
        if super::triangle::point_box_distance2(centre, lo, hi) >= r2 {
            continue;
        }
        let (q, region) = closest_point_on_triangle(centre, &t.vertices);
        let d = centre - q;
        let d2 = d.norm_squared();
        if d2 >= r2 || d2 == 0.0 {
            continue;
        }
        let dist = d2.sqrt();
        let feature = match region {
            TriangleRegion::Face => mesh.tri_facet[ti as usize],
            TriangleRegion::Edge(k) => mesh.edge_feature[mesh.tri_edges[ti as usize][k as usize] as usize],
            TriangleRegion::Vertex(k) => mesh.vertex_feature[mesh.tri_vertices[ti as usize][k as usize] as usize],
        };
        // Face-region normals are the triangle normal exactly (no round-off from d/|d|).
        let normal = if region == TriangleRegion::Face { t.normal } else { d / dist };
        out.push(WallTouch { triangle: ti, feature, point: q, normal, overlap: radius - dist });
    }
    if out.len() <= 1 {
        return;
    }
    out.sort_by(|a, b| b.overlap.total_cmp(&a.overlap).then(a.triangle.cmp(&b.triangle)));
    let tol = HIDE_TOL * radius;
    let mut kept = 0;
    for i in 0..out.len() {
        let c = out[i];
        let hidden = out[..kept]
            .iter()
            .any(|k| k.feature == c.feature || (c.point - k.point).dot(&k.normal) <= tol);
        if !hidden {
            out[kept] = c;
            kept += 1;
        }
    }
    out.truncate(kept);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;
    use crate::mesh::WallTriangle;

    fn tri(a: Vec3, b: Vec3, c: Vec3, face: u32) -> WallTriangle {
        let n = (b - a).cross(&(c - a)).normalize();
        WallTriangle { vertices: [a, b, c], normal: n, face, patch: 0 }
    }

    #[test]
    fn concave_corner_feels_both_walls() {
        // Floor z = 0 (normal +z) and wall x = 0 (normal +x), fluid in x > 0, z > 0.
        let m = WallMesh::new(vec![
            tri(vec3(0.0, -1.0, 0.0), vec3(1.0, -1.0, 0.0), vec3(1.0, 1.0, 0.0), 0),
            tri(vec3(0.0, -1.0, 0.0), vec3(1.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0), 0),
            tri(vec3(0.0, -1.0, 0.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 1.0), 1),
            tri(vec3(0.0, -1.0, 0.0), vec3(0.0, 1.0, 1.0), vec3(0.0, -1.0, 1.0), 1),
        ]);
        let mut out = Vec::new();
        sphere_wall_touches(&m, &[0, 1, 2, 3], &vec3(0.09, 0.0, 0.095), 0.1, &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        assert!(out.iter().any(|t| (t.normal - vec3(0.0, 0.0, 1.0)).norm() < 1e-12));
        assert!(out.iter().any(|t| (t.normal - vec3(1.0, 0.0, 0.0)).norm() < 1e-12));
    }
}
