//! The wall distance of the wall functions, as OpenFOAM v1912's `nearWallDist`
//! (`src/finiteVolume/fvMesh/wallDist/nearWallDist/nearWallDist.C` with
//! `cellDistFuncs::getPointNeighbours` / `smallestDist`): for each face of a `wall` patch, the
//! smallest distance from its owner cell's centre to the faces of the same patch that share a
//! point with it, each face taken as the fan of triangles (p_i, p_i+1, face centre) that
//! `face::nearestPoint` uses. On a curved wall this is not the normal distance to the face
//! centre: a chord face of a pipe lies inside the circle, and the difference is a sizeable
//! fraction of a thin first cell.

use std::collections::HashMap;

use crate::math::Vec3;
use crate::mesh::Mesh;

/// `face::centre` of OpenFOAM: the triangle-area-weighted centre of the fan about the point
/// average (triangles: the point average itself).
fn face_centre(pts: &[Vec3]) -> Vec3 {
    let n = pts.len();
    let avg = pts.iter().fold(Vec3::zeros(), |a, p| a + p) / n as f64;
    if n == 3 {
        return avg;
    }
    let (mut sa, mut sac) = (0.0, Vec3::zeros());
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        let ta = (a - avg).cross(&(b - avg)).norm();
        sa += ta;
        sac += (a + b + avg) * ta;
    }
    if sa > 1e-300 {
        sac / (3.0 * sa)
    } else {
        avg
    }
}

/// The point of triangle (a, b, c) nearest to p (Ericson's region test, as OpenFOAM's
/// `triangle::nearestPointClassify`).
fn nearest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Distance from `p` to the polygon `pts` as OpenFOAM's triangle fan about `face::centre`.
fn face_distance(p: Vec3, pts: &[Vec3]) -> f64 {
    let ctr = face_centre(pts);
    let n = pts.len();
    (0..n)
        .map(|i| (p - nearest_on_triangle(p, pts[i], pts[(i + 1) % n], ctr)).norm())
        .fold(f64::INFINITY, f64::min)
}

/// `y` of every face of the patches whose mesh type is `wall` (mesh face id → distance, m).
pub fn near_wall_dist(mesh: &Mesh) -> HashMap<usize, f64> {
    let mut out = HashMap::new();
    let points = mesh.points();
    let faces = mesh.faces();
    for patch in mesh.patches() {
        if patch.kind != "wall" {
            continue;
        }
        // Point → faces of this patch.
        let mut point_faces: HashMap<u32, Vec<usize>> = HashMap::new();
        for f in patch.faces() {
            for &v in faces.face(f) {
                point_faces.entry(v).or_default().push(f);
            }
        }
        for f in patch.faces() {
            let c = mesh.cell_centres()[mesh.owner()[f] as usize];
            let mut nbs: Vec<usize> = faces.face(f).iter().flat_map(|v| point_faces[v].iter().copied()).collect();
            nbs.sort_unstable();
            nbs.dedup();
            let y = nbs
                .iter()
                .map(|&g| {
                    let pts: Vec<Vec3> = faces.face(g).iter().map(|&v| points[v as usize]).collect();
                    face_distance(c, &pts)
                })
                .fold(f64::INFINITY, f64::min);
            out.insert(f, y);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closest point against a dense sampling of the triangle (barycentric grid).
    #[test]
    fn nearest_point_matches_sampling() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.2, 0.9, 0.1));
        for p in [
            Vec3::new(0.3, 0.3, 0.5),
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(2.0, 0.1, -0.3),
            Vec3::new(0.5, -0.7, 0.2),
            Vec3::new(0.1, 2.0, 0.0),
            Vec3::new(0.9, 0.9, 0.0),
        ] {
            let q = nearest_on_triangle(p, a, b, c);
            let n = 400;
            let mut best = f64::INFINITY;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    best = best.min((p - (a + (b - a) * u + (c - a) * v)).norm());
                }
            }
            // The sampling's spacing is 1/400 of the edges: it can only be slightly worse.
            assert!((p - q).norm() <= best + 1e-12 && best - (p - q).norm() < 5e-3, "{p:?}");
        }
    }

    /// A planar square: the distance of a point above its interior is the height.
    #[test]
    fn planar_face_distance_is_the_normal_distance() {
        let pts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        assert!((face_distance(Vec3::new(0.3, 0.6, 0.25), &pts) - 0.25).abs() < 1e-15);
        assert!((face_centre(&pts) - Vec3::new(0.5, 0.5, 0.0)).norm() < 1e-15);
    }
}
