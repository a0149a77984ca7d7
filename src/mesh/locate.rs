//! Point location: which cell holds a point.
//!
//! A cell is the union of its pyramid tetrahedra (cell centre, face centre, two consecutive face
//! points), the same decomposition OpenFOAM uses for its geometry and its particle tracking. Two
//! cells sharing a face share its fan triangles exactly, so the tetrahedra of all cells partition
//! the domain. Membership is decided by exact predicates on those tetrahedra, with ties broken by
//! nudging the point towards +x, then +y, then +z ([`super::predicates`]): a point inside the
//! domain is in exactly one cell, whichever query path finds it. A point on the outer boundary
//! whose nudge leaves the domain belongs to the lowest-numbered cell that touches it.
//!
//! Speed comes from a floating-point filter that settles most queries without exact arithmetic:
//! a point farther than a face's warp bound inside every face plane of a star-shaped cell is in
//! that cell; a point clearly outside a face's plane is not in that face's pyramids.

use super::predicates::{in_tet_closed, in_tet_perturbed};
use super::Mesh;
use crate::math::Vec3;

/// Steps a walk may take before it gives up and asks the grid (a hint is meant to be near).
const MAX_WALK_STEPS: usize = 256;

/// What [`Mesh::inside_clearance`] keeps back from the exact radius (m).
const CLEARANCE_MARGIN: f64 = 1e-12;

/// What the floating-point filter says about a point and a cell.
enum Filter {
    /// Certainly inside.
    Inside,
    /// Clearly outside the plane of this face (the one it is farthest beyond).
    Beyond(usize),
    /// Too close to a face to tell without exact arithmetic.
    Near,
}

impl Mesh {
    /// The cell holding `p` (m), or `None` when `p` is outside the mesh. Uses the grid index; see
    /// the module doc for the tie rule. Thread-safe, allocation-free.
    pub fn locate(&self, p: &Vec3) -> Option<usize> {
        let candidates = self.index.candidates(p);
        let boxed = || candidates.iter().map(|&c| c as usize).filter(|&c| self.index.boxes[c].contains(p));
        if let Some(c) = boxed().find(|&c| matches!(self.filter(c, p), Filter::Inside)) {
            return Some(c);
        }
        if let Some(c) = boxed().find(|&c| self.contains(c, p)) {
            return Some(c);
        }
        // Only a point on the outer boundary, nudged out of the domain, gets here.
        boxed().find(|&c| self.contains_closed(c, p))
    }

    /// The cell holding `p` (m), walking from `hint` (typically the cell that held the same
    /// particle a moment ago); falls back to [`Mesh::locate`] when the walk meets the boundary or
    /// takes too long. Gives the same answer as `locate` for every point.
    pub fn locate_from(&self, p: &Vec3, hint: usize) -> Option<usize> {
        if hint >= self.n_cells {
            return self.locate(p);
        }
        let mut cur = hint;
        for _ in 0..MAX_WALK_STEPS {
            match self.filter(cur, p) {
                Filter::Inside => return Some(cur),
                Filter::Beyond(f) => match self.across(f, cur) {
                    Some(next) => cur = next,
                    None => break,
                },
                Filter::Near => {
                    if self.contains(cur, p) {
                        return Some(cur);
                    }
                    let near = self.cell_faces(cur).iter().filter_map(|&f| {
                        let f = f as usize;
                        let (d, tol) = self.outward_distance(cur, f, p);
                        if d.abs() <= tol {
                            self.across(f, cur)
                        } else {
                            None
                        }
                    });
                    for c in near {
                        if self.contains(c, p) {
                            return Some(c);
                        }
                    }
                    break;
                }
            }
        }
        self.locate(p)
    }

    /// Whether cell `c` holds `p` under the tie rule of the module doc (exact).
    pub fn contains(&self, c: usize, p: &Vec3) -> bool {
        let star = self.index.star[c];
        self.cell_faces(c).iter().any(|&f| {
            let f = f as usize;
            if star {
                // Every pyramid of a star-shaped cell lies inside its face's triangle planes.
                let (d, tol) = self.outward_distance(c, f, p);
                if d > tol {
                    return false;
                }
            }
            self.face_tets(c, f).any(|t| in_tet_perturbed(t, p))
        })
    }

    /// Whether every point of the ball of centre `p` and radius `r` (m) is one that
    /// [`Mesh::locate_from`] with hint `c` answers with `c` at once (star-shaped cell, the ball
    /// inside every face plane by more than the plane's warp band). Conservative: `false` when
    /// unsure. Lets a caller skip locating many points of a small sphere one by one.
    pub fn contains_ball(&self, c: usize, p: &Vec3, r: f64) -> bool {
        if c >= self.n_cells || !self.index.star[c] {
            return false;
        }
        self.cell_faces(c).iter().all(|&f| {
            let f = f as usize;
            let pl = &self.index.planes[f];
            let (d, _) = self.outward_distance(c, f, p);
            // For q within r of p: d(q) <= d + r and the band warp |q - centre| <= warp (|p - centre| + r).
            d + r + pl.warp * ((p - pl.centre).norm() + r) < 0.0
        })
    }

    /// A radius r (m) such that every point within r of `p` is one that [`Mesh::locate_from`]
    /// with hint `c` answers with `c` at once (the floating-point filter says inside), or 0 when
    /// there is none (`c` not star-shaped, `p` near or beyond a face of `c`). A caller that
    /// found `p` in `c` may then skip locating a later point q with |q - p| < r: its cell is `c`
    /// whichever way it is searched (the tie rule makes the cell a function of the point).
    ///
    /// Why: the filter answers inside when every face has d(q) < -(w |q - m_f| + tiny), d the
    /// outward distance beyond the face plane, w its warp, m_f its centre. For |q - p| <= r,
    /// d(q) <= d(p) + r and |q - m_f| <= |p - m_f| + r, so it holds when
    /// d(p) + r + w (|p - m_f| + r) < 0, i.e. r < -(d(p) + w |p - m_f|) / (1 + w) for every
    /// face (the condition of [`Mesh::contains_ball`]). The minimum over the faces is returned
    /// less 1e-12 m, far above the round-off of these sums (about 1e-16 of the cell's size) and
    /// of the caller's distance test, and below any motion that matters.
    pub fn inside_clearance(&self, c: usize, p: &Vec3) -> f64 {
        if c >= self.n_cells || !self.index.star[c] {
            return 0.0;
        }
        let mut r = f64::INFINITY;
        for &f in self.cell_faces(c) {
            let f = f as usize;
            let pl = &self.index.planes[f];
            let (d, _) = self.outward_distance(c, f, p);
            r = r.min(-(d + pl.warp * (p - pl.centre).norm()) / (1.0 + pl.warp));
        }
        (r - CLEARANCE_MARGIN).max(0.0)
    }

    /// Whether `p` lies in the closed cell `c`, faces included, without tie rule (exact).
    pub fn contains_closed(&self, c: usize, p: &Vec3) -> bool {
        self.cell_faces(c).iter().any(|&f| self.face_tets(c, f as usize).any(|t| in_tet_closed(t, p)))
    }

    /// The pyramid tetrahedra of face `f` in cell `c`: (cell centre, face centre, a, b) for each
    /// edge (a, b) of the face.
    #[inline]
    fn face_tets(&self, c: usize, f: usize) -> impl Iterator<Item = [&Vec3; 4]> + '_ {
        let cc = &self.cell_centres[c];
        let fc = &self.face_centres[f];
        let pts = self.faces.face(f);
        let n = pts.len();
        (0..n).map(move |i| [cc, fc, &self.points[pts[i] as usize], &self.points[pts[(i + 1) % n] as usize]])
    }

    /// Signed distance (m) of `p` beyond face `f`'s plane, outward from cell `c`, and the band
    /// (m) within which the fan triangles' planes may disagree with it.
    #[inline]
    fn outward_distance(&self, c: usize, f: usize, p: &Vec3) -> (f64, f64) {
        let pl = &self.index.planes[f];
        let r = p - pl.centre;
        let d = pl.normal.dot(&r);
        let d = if self.owner[f] as usize == c { d } else { -d };
        (d, pl.warp * r.norm() + f64::MIN_POSITIVE)
    }

    fn filter(&self, c: usize, p: &Vec3) -> Filter {
        let mut near = !self.index.star[c];
        let mut beyond: Option<(f64, usize)> = None;
        for &f in self.cell_faces(c) {
            let f = f as usize;
            let (d, tol) = self.outward_distance(c, f, p);
            if d > tol {
                if beyond.is_none_or(|(e, _)| d - tol > e) {
                    beyond = Some((d - tol, f));
                }
            } else if d >= -tol {
                near = true;
            }
        }
        match beyond {
            Some((_, f)) => Filter::Beyond(f),
            None if near => Filter::Near,
            None => Filter::Inside,
        }
    }
}
