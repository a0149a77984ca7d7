//! The bend's geometry: centre of curvature, axis, and the two angles erosion is binned by.
//!
//! Detected from the case (the free-edge loops of the `bend` wall patch are the pipe's cross
//! sections at the bend's ends) or given explicitly, never hard-coded. For the shipped elbow the
//! centre is (0, 0, R) and the bend angle is theta = atan2(x, R - z) (OPENFOAM.md).

use std::collections::HashMap;

use crate::foam::PolyMeshData;
use crate::math::Vec3;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BendError {
    #[error("no patch named `{name}` in the mesh (patches: {available})")]
    MissingPatch { name: String, available: String },
    #[error("patch `{0}` has no faces, so no bend can be detected from it")]
    EmptyPatch(String),
    #[error("patch `{name}` has {loops} open edge loops; a bend section of pipe has exactly 2 (its two end cross-sections)")]
    LoopCount { name: String, loops: usize },
    #[error("patch `{name}` looks straight (end sections parallel within {angle_deg:.3}°): it is not a bend; give the bend geometry explicitly")]
    Straight { name: String, angle_deg: f64 },
    #[error("patch `{name}` is not a circular bend: the radius from its inlet end is {r0:.6} m but {r1:.6} m from its outlet end")]
    NotCircular { name: String, r0: f64, r1: f64 },
    #[error("bend geometry: {0}")]
    Invalid(String),
}

/// A circular pipe bend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendGeometry {
    /// Centre of curvature (m).
    pub centre: Vec3,
    /// Unit normal of the bend plane, oriented so the bend angle grows along the flow.
    pub axis: Vec3,
    /// Unit vector from the centre to the pipe axis at the bend inlet (theta = 0).
    pub start: Vec3,
    /// Bend radius R, centre of curvature to the pipe axis (m).
    pub radius: f64,
    /// Total bend angle (rad), pi/2 for a 90° elbow.
    pub angle: f64,
    /// Pipe inner radius D/2 (m).
    pub pipe_radius: f64,
}

/// The bend's wedge ([`BendGeometry::wedge`]): a point is in it when it is on the flow side of
/// the inlet plane and behind the outlet plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendWedge {
    centre: Vec3,
    /// Unit normal of the inlet plane, along the flow there.
    side: Vec3,
    /// Unit normal of the outlet plane, along the flow there.
    tangent_out: Vec3,
}

impl BendWedge {
    /// Whether `p` [m] lies between the inlet and outlet planes (two dot products).
    #[inline]
    pub fn contains(&self, p: &Vec3) -> bool {
        let q = p - self.centre;
        q.dot(&self.side) >= 0.0 && q.dot(&self.tangent_out) <= 0.0
    }
}

/// The angular extent of a face, for binning faces that straddle bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceExtent {
    /// Bend angle range (rad).
    pub theta: (f64, f64),
    /// Circumferential angle range (rad), `phi.0` in [0, 2 pi), `phi.1 >= phi.0` (may exceed
    /// 2 pi for a face across the 0 line).
    pub phi: (f64, f64),
}

impl BendGeometry {
    /// Checks the explicit geometry (as given in demProperties) and normalises its vectors.
    pub fn new(centre: Vec3, axis: Vec3, start: Vec3, radius: f64, angle: f64, pipe_radius: f64) -> Result<Self, BendError> {
        let finite = centre.iter().chain(axis.iter()).chain(start.iter()).all(|v| v.is_finite());
        if !finite || !(radius > 0.0) || !(angle > 0.0) || !(pipe_radius > 0.0) {
            return Err(BendError::Invalid(format!(
                "centre, axis and start must be finite, radius ({radius}), angle ({angle}) and pipe radius ({pipe_radius}) positive"
            )));
        }
        let axis = axis.try_normalize(1e-12).ok_or_else(|| BendError::Invalid("axis is a zero vector".into()))?;
        let start = start - axis * start.dot(&axis);
        let start = start
            .try_normalize(1e-12)
            .ok_or_else(|| BendError::Invalid("start direction is parallel to the axis".into()))?;
        Ok(Self { centre, axis, start, radius, angle, pipe_radius })
    }

    /// Detects the bend from a wall patch that covers exactly the bend (e.g. `bend`): its two
    /// open edge loops are the end cross-sections. The loop nearer to the face centres of
    /// `upstream_patch` (e.g. `inlet`) is the bend inlet.
    pub fn from_patch(mesh: &PolyMeshData, bend_patch: &str, upstream_patch: &str) -> Result<Self, BendError> {
        let missing = |name: &str| BendError::MissingPatch {
            name: name.to_string(),
            available: mesh.patches.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "),
        };
        let bend = mesh.patch(bend_patch).ok_or_else(|| missing(bend_patch))?;
        let upstream = mesh.patch(upstream_patch).ok_or_else(|| missing(upstream_patch))?;
        if bend.n_faces == 0 {
            return Err(BendError::EmptyPatch(bend_patch.to_string()));
        }
        let loops = open_edge_loops(mesh, bend.faces());
        if loops.len() != 2 {
            return Err(BendError::LoopCount { name: bend_patch.to_string(), loops: loops.len() });
        }
        let point = |i: u32| mesh.points[i as usize];
        let centroid = |ids: &[u32]| ids.iter().map(|&i| point(i)).sum::<Vec3>() / ids.len() as f64;
        let upstream_centre = {
            let ids: Vec<u32> = upstream.faces().flat_map(|f| mesh.faces.face(f).iter().copied()).collect();
            if ids.is_empty() {
                return Err(BendError::EmptyPatch(upstream_patch.to_string()));
            }
            centroid(&ids)
        };
        let (mut a, mut b) = (centroid(&loops[0]), centroid(&loops[1]));
        let (mut la, mut lb) = (&loops[0], &loops[1]);
        if (b - upstream_centre).norm() < (a - upstream_centre).norm() {
            std::mem::swap(&mut a, &mut b);
            std::mem::swap(&mut la, &mut lb);
        }
        let all: Vec<u32> = bend.faces().flat_map(|f| mesh.faces.face(f).iter().copied()).collect();
        let middle = centroid(&all);
        // Section normals along the flow: into the bend at its inlet, out of it at its outlet.
        let mut t0 = plane_normal(la.iter().map(|&i| point(i)), a);
        if t0.dot(&(middle - a)) < 0.0 {
            t0 = -t0;
        }
        let mut t1 = plane_normal(lb.iter().map(|&i| point(i)), b);
        if t1.dot(&(b - middle)) < 0.0 {
            t1 = -t1;
        }
        let cross = t0.cross(&t1);
        let sin = cross.norm();
        if sin < 1e-6 {
            return Err(BendError::Straight { name: bend_patch.to_string(), angle_deg: sin.asin().to_degrees() });
        }
        let axis = cross / sin;
        let r0 = t0.cross(&axis);
        let r1 = t1.cross(&axis);
        // centre = a - R0 r0 = b - R1 r1: least squares for (R0, R1) in the bend plane.
        let d = a - b;
        let (m00, m01, m11) = (r0.dot(&r0), -r0.dot(&r1), r1.dot(&r1));
        let (v0, v1) = (r0.dot(&d), -r1.dot(&d));
        let det = m00 * m11 - m01 * m01;
        let rad0 = (v0 * m11 - m01 * v1) / det;
        let rad1 = (m00 * v1 - m01 * v0) / det;
        if !(rad0 > 0.0 && rad1 > 0.0) || ((rad0 - rad1) / rad0).abs() > 1e-3 {
            return Err(BendError::NotCircular { name: bend_patch.to_string(), r0: rad0, r1: rad1 });
        }
        let radius = 0.5 * (rad0 + rad1);
        let centre = 0.5 * ((a - rad0 * r0) + (b - rad1 * r1));
        let angle = sin.atan2(t0.dot(&t1));
        let pipe_radius = la.iter().map(|&i| (point(i) - a).norm()).sum::<f64>() / la.len() as f64;
        Self::new(centre, axis, r0, radius, angle, pipe_radius)
    }

    /// The region between the bend's inlet and outlet planes, 0 <= theta <= angle (the wedge
    /// about the bend axis through the centre of curvature; a bend angle of at most pi), with
    /// its plane normals computed once: the run statistics test every body each DEM step.
    pub fn wedge(&self) -> BendWedge {
        let side = self.axis.cross(&self.start);
        let (c, s) = (self.angle.cos(), self.angle.sin());
        BendWedge { centre: self.centre, side, tangent_out: side * c - self.start * s }
    }

    /// Bend angle of a point (rad): 0 at the bend inlet, `self.angle` at its outlet; negative
    /// upstream of the bend plane's start line.
    #[inline]
    pub fn bend_angle(&self, p: &Vec3) -> f64 {
        let q = p - self.centre;
        let q = q - self.axis * q.dot(&self.axis);
        let side = self.axis.cross(&self.start);
        q.dot(&side).atan2(q.dot(&self.start))
    }

    /// Circumferential angle of a point about the pipe axis (rad, in [0, 2 pi)): 0 on the inner
    /// wall (the side facing the centre of curvature), pi on the outer wall, pi/2 on the side
    /// the bend axis points to.
    #[inline]
    pub fn circumferential_angle(&self, p: &Vec3) -> f64 {
        let theta = self.bend_angle(p);
        let radial = self.start * theta.cos() + self.axis.cross(&self.start) * theta.sin();
        let d = p - (self.centre + radial * self.radius);
        let phi = d.dot(&self.axis).atan2(-d.dot(&radial));
        if phi < 0.0 { phi + std::f64::consts::TAU } else { phi }
    }

    /// Angular extent of a face given its points (and centre, which fixes the side of a face
    /// across the phi = 0 line).
    pub fn face_extent(&self, points: &[Vec3], centre: &Vec3) -> FaceExtent {
        use std::f64::consts::{PI, TAU};
        let mut theta = (f64::INFINITY, f64::NEG_INFINITY);
        let phi_c = self.circumferential_angle(centre);
        let mut phi = (f64::INFINITY, f64::NEG_INFINITY);
        for p in points {
            let t = self.bend_angle(p);
            theta = (theta.0.min(t), theta.1.max(t));
            // Unwrap each corner to within pi of the centre's angle.
            let mut f = self.circumferential_angle(p);
            if f - phi_c > PI {
                f -= TAU;
            } else if phi_c - f > PI {
                f += TAU;
            }
            phi = (phi.0.min(f), phi.1.max(f));
        }
        if phi.0 < 0.0 {
            phi = (phi.0 + TAU, phi.1 + TAU);
        }
        FaceExtent { theta, phi }
    }
}

/// Loops (as point-label sets) of the edges used by exactly one face of the given face range.
fn open_edge_loops(mesh: &PolyMeshData, faces: std::ops::Range<usize>) -> Vec<Vec<u32>> {
    let mut edge_uses: HashMap<(u32, u32), u32> = HashMap::new();
    for f in faces {
        let face = mesh.faces.face(f);
        for (k, &p) in face.iter().enumerate() {
            let q = face[(k + 1) % face.len()];
            *edge_uses.entry((p.min(q), p.max(q))).or_insert(0) += 1;
        }
    }
    // Union-find over the points of the open edges.
    let mut parent: HashMap<u32, u32> = HashMap::new();
    fn find(parent: &mut HashMap<u32, u32>, x: u32) -> u32 {
        let mut r = x;
        while parent[&r] != r {
            r = parent[&r];
        }
        let mut y = x;
        while parent[&y] != r {
            let next = parent[&y];
            parent.insert(y, r);
            y = next;
        }
        r
    }
    let mut open: Vec<(u32, u32)> = edge_uses.into_iter().filter(|&(_, n)| n == 1).map(|(e, _)| e).collect();
    open.sort_unstable();
    for &(p, q) in &open {
        parent.entry(p).or_insert(p);
        parent.entry(q).or_insert(q);
        let (rp, rq) = (find(&mut parent, p), find(&mut parent, q));
        if rp != rq {
            parent.insert(rp.max(rq), rp.min(rq));
        }
    }
    let mut groups: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut points: Vec<u32> = parent.keys().copied().collect();
    points.sort_unstable();
    for p in points {
        let r = find(&mut parent, p);
        groups.entry(r).or_default().push(p);
    }
    let mut loops: Vec<Vec<u32>> = groups.into_values().collect();
    loops.sort_by_key(|l| l[0]);
    loops
}

/// Unit normal of the best-fit plane through points about their centroid `c` (the eigenvector
/// of the smallest eigenvalue of the scatter matrix).
fn plane_normal(points: impl Iterator<Item = Vec3>, c: Vec3) -> Vec3 {
    let mut m = crate::math::Mat3::zeros();
    for p in points {
        let d = p - c;
        m += d * d.transpose();
    }
    let eig = m.symmetric_eigen();
    let k = eig.eigenvalues.imin();
    eig.eigenvectors.column(k).into_owned()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::foam::{BoundaryPatch, FaceList};
    use crate::math::vec3;
    use std::f64::consts::{FRAC_PI_2, PI, TAU};

    /// A surface-only mesh of the shipped elbow's placement: inlet disc at x = -L, the bend's
    /// torus quads (n_theta × n_phi), centre of curvature (0, 0, R), axis -y.
    pub(crate) fn torus_bend(r_bend: f64, r_pipe: f64, n_theta: usize, n_phi: usize) -> PolyMeshData {
        let mut points = Vec::new();
        let centre = vec3(0.0, 0.0, r_bend);
        for i in 0..=n_theta {
            let t = FRAC_PI_2 * i as f64 / n_theta as f64;
            let radial = vec3(t.sin(), 0.0, -t.cos());
            for j in 0..n_phi {
                let f = TAU * j as f64 / n_phi as f64;
                // phi = 0 on the inner wall (towards the centre), pi/2 towards the axis (-y).
                let p = centre + radial * r_bend + (-radial * f.cos() + vec3(0.0, -1.0, 0.0) * f.sin()) * r_pipe;
                points.push(p);
            }
        }
        let mut faces = FaceList::new();
        let id = |i: usize, j: usize| (i * n_phi + j % n_phi) as u32;
        for i in 0..n_theta {
            for j in 0..n_phi {
                faces.push(&[id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        // An "inlet" face upstream: a single triangle 10 pipe radii before the bend.
        let base = points.len() as u32;
        points.extend([vec3(-10.0 * r_pipe, 0.0, -r_pipe), vec3(-10.0 * r_pipe, r_pipe, r_pipe), vec3(-10.0 * r_pipe, -r_pipe, r_pipe)]);
        faces.push(&[base, base + 1, base + 2]);
        let n_bend = n_theta * n_phi;
        let patches = vec![
            BoundaryPatch { name: "bend".into(), kind: "wall".into(), start: 0, n_faces: n_bend, in_groups: vec![] },
            BoundaryPatch { name: "inlet".into(), kind: "patch".into(), start: n_bend, n_faces: 1, in_groups: vec![] },
        ];
        PolyMeshData { points, owner: vec![0; faces.len()], faces, neighbour: vec![], patches }
    }

    #[test]
    fn detects_the_elbow_bend() {
        let (rb, rp) = (0.136, 0.017);
        let mesh = torus_bend(rb, rp, 30, 24);
        let g = BendGeometry::from_patch(&mesh, "bend", "inlet").unwrap();
        // Loop centroids of a regular polygon are exact; the tolerance is round-off.
        assert!((g.centre - vec3(0.0, 0.0, rb)).norm() < 1e-12, "{:?}", g.centre);
        assert!((g.axis - vec3(0.0, -1.0, 0.0)).norm() < 1e-12, "{:?}", g.axis);
        assert!((g.start - vec3(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((g.radius - rb).abs() < 1e-12);
        assert!((g.angle - FRAC_PI_2).abs() < 1e-12);
        // Mean distance of the 24-gon's corners from its centre is the circumradius.
        assert!((g.pipe_radius - rp).abs() < 1e-12);
        // OPENFOAM.md's closed form for this placement: theta = atan2(x, R - z).
        for p in [vec3(0.01, 0.003, 0.02), vec3(0.12, -0.01, 0.09), vec3(0.136, 0.0, 0.136)] {
            let expected = p.x.atan2(rb - p.z);
            assert!((g.bend_angle(&p) - expected).abs() < 1e-12);
        }
    }

    #[test]
    fn circumferential_angle_of_known_points() {
        let (rb, rp) = (0.136, 0.017);
        let g = BendGeometry::from_patch(&torus_bend(rb, rp, 8, 16), "bend", "inlet").unwrap();
        let t = 0.3f64;
        let radial = vec3(t.sin(), 0.0, -t.cos());
        let axis_point = vec3(0.0, 0.0, rb) + radial * rb;
        let at = |phi: f64| axis_point + (-radial * phi.cos() + vec3(0.0, -1.0, 0.0) * phi.sin()) * rp;
        for phi in [0.1, 1.0, PI, 4.0, 6.2] {
            assert!((g.circumferential_angle(&at(phi)) - phi).abs() < 1e-12, "{phi}");
            assert!((g.bend_angle(&at(phi)) - t).abs() < 1e-12);
        }
        // Inner wall is the side facing the centre of curvature.
        let inner = g.circumferential_angle(&(axis_point - radial * rp));
        assert!(inner.min(TAU - inner) < 1e-12, "{inner}");
    }

    #[test]
    fn extent_of_a_face_across_the_zero_line() {
        let g = BendGeometry::from_patch(&torus_bend(0.136, 0.017, 8, 16), "bend", "inlet").unwrap();
        let mesh = torus_bend(0.136, 0.017, 8, 16);
        // Face (i=2, j=15) spans phi from 15/16 of a turn to the full turn.
        let f = 2 * 16 + 15;
        let pts: Vec<Vec3> = mesh.faces.face(f).iter().map(|&i| mesh.points[i as usize]).collect();
        let c = pts.iter().sum::<Vec3>() / 4.0;
        let e = g.face_extent(&pts, &c);
        assert!((e.phi.0 - TAU * 15.0 / 16.0).abs() < 1e-9 && (e.phi.1 - TAU).abs() < 1e-9, "{:?}", e.phi);
        assert!((e.theta.0 - FRAC_PI_2 * 2.0 / 8.0).abs() < 1e-12 && (e.theta.1 - FRAC_PI_2 * 3.0 / 8.0).abs() < 1e-12);
    }

    #[test]
    fn errors_name_the_problem() {
        let mesh = torus_bend(0.136, 0.017, 4, 8);
        match BendGeometry::from_patch(&mesh, "elbow", "inlet") {
            Err(BendError::MissingPatch { name, available }) => {
                assert_eq!(name, "elbow");
                assert_eq!(available, "bend, inlet");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(BendGeometry::from_patch(&mesh, "inlet", "bend"), Err(BendError::LoopCount { loops: 1, .. })));
        assert!(BendGeometry::new(Vec3::zeros(), vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0), 0.1, 1.0, 0.01).is_err());
        assert!(BendGeometry::new(Vec3::zeros(), vec3(0.0, 1.0, 0.0), vec3(1.0, 0.0, 0.0), f64::NAN, 1.0, 0.01).is_err());
    }
}
