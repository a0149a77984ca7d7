//! Point location on meshes built in code: every point in exactly one cell (brute force over all
//! cells with the exact test), the tie rule on faces, edges and vertices, outside points, and the
//! walk agreeing with the grid. The elbow's curved faces are covered in `mesh_openfoam.rs`.

mod common;

use erodem::foam::polymesh::PolyMeshData;
use erodem::math::{vec3, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;


const N: [usize; 3] = [4, 3, 5];

fn unit_grid() -> Mesh {
    Mesh::new(box_mesh(Vec3::zeros(), vec3(4.0, 3.0, 5.0), N, "wall")).unwrap()
}

fn jittered(amp: f64, seed: u64) -> Mesh {
    let mut data: PolyMeshData = box_mesh(Vec3::zeros(), vec3(4.0, 3.0, 5.0), N, "wall");
    let mut rng = common::XorShift(seed);
    for p in &mut data.points {
        for k in 0..3 {
            let d = amp * rng.signed();
            if p[k] != 0.0 && p[k] != N[k] as f64 {
                p[k] += d;
            }
        }
    }
    Mesh::new(data).unwrap()
}

fn owners(mesh: &Mesh, p: &Vec3) -> Vec<usize> {
    (0..mesh.n_cells()).filter(|&c| mesh.contains(c, p)).collect()
}

/// Every point of the half-integer lattice of the unit grid: cell centres, face centres, edge
/// midpoints, vertices.
fn lattice() -> impl Iterator<Item = Vec3> {
    let (nx, ny, nz) = (2 * N[0], 2 * N[1], 2 * N[2]);
    (0..=nz).flat_map(move |k| {
        (0..=ny).flat_map(move |j| (0..=nx).map(move |i| vec3(i as f64 / 2.0, j as f64 / 2.0, k as f64 / 2.0)))
    })
}

#[test]
fn lattice_points_on_faces_edges_and_vertices_follow_the_tie_rule() {
    let mesh = unit_grid();
    for p in lattice() {
        let interior = (0..3).all(|k| p[k] < N[k] as f64);
        let found = owners(&mesh, &p);
        if interior {
            // Nudged towards +x, +y, +z: the cell whose lower corner is floor(p).
            let (i, j, k) = (p.x.floor() as usize, p.y.floor() as usize, p.z.floor() as usize);
            let expect = i + N[0] * (j + N[1] * k);
            assert_eq!(found, vec![expect], "point {p:?}");
            assert_eq!(mesh.locate(&p), Some(expect), "locate {p:?}");
            for hint in [0, expect, mesh.n_cells() - 1, 17] {
                assert_eq!(mesh.locate_from(&p, hint), Some(expect), "walk from {hint} to {p:?}");
            }
        } else {
            // On a max face the nudge leaves the domain: no cell claims it under the tie rule,
            // and locate gives the lowest-numbered cell whose closure holds it.
            assert!(found.is_empty(), "point {p:?} claimed by {found:?}");
            let closed: Vec<usize> = (0..mesh.n_cells()).filter(|&c| mesh.contains_closed(c, &p)).collect();
            assert_eq!(mesh.locate(&p), closed.first().copied(), "point {p:?}");
            assert!(mesh.locate(&p).is_some());
        }
    }
}

#[test]
fn points_outside_the_box_are_none() {
    let mesh = unit_grid();
    for p in [
        vec3(-1e-12, 1.0, 1.0),
        vec3(4.0 + 1e-12, 1.0, 1.0),
        vec3(2.0, 3.5, 1.0),
        vec3(1.0, 1.0, -7.0),
        vec3(50., 50., 50.),
    ] {
        assert_eq!(mesh.locate(&p), None, "{p:?}");
        assert_eq!(mesh.locate_from(&p, 5), None, "{p:?}");
    }
}

#[test]
fn warped_mesh_random_and_special_points_are_in_exactly_one_cell() {
    // Interior points moved by up to 0.3 cell: faces are warped, the fan triangles of a face are
    // not coplanar, cells are not convex. Points tested: random ones, every mesh point, every
    // face centre, every cell centre (all exactly on decomposition planes).
    let mesh = jittered(0.3, 11);
    let mut rng = common::XorShift(3);
    let mut points: Vec<Vec3> =
        (0..3000).map(|_| vec3(2.0 + 2.0 * rng.signed(), 1.5 + 1.5 * rng.signed(), 2.5 + 2.5 * rng.signed())).collect();
    points.extend(mesh.face_centres().iter().copied());
    points.extend(mesh.cell_centres().iter().copied());
    // Boundary face centres are rounded off the box planes; keep clear of the outer boundary,
    // where the tie rule may nudge a point out of the domain (tested on the unit grid).
    let interior_point = |p: &Vec3| (0..3).all(|k| p[k] > 1e-9 && p[k] < N[k] as f64 - 1e-9);
    points.extend(mesh.points().iter().copied().filter(interior_point));
    for p in points.iter().filter(|p| interior_point(p)) {
        let found = owners(&mesh, p);
        assert_eq!(found.len(), 1, "point {p:?} in cells {found:?}");
        assert_eq!(mesh.locate(p), Some(found[0]), "locate {p:?}");
        assert_eq!(mesh.locate_from(p, 0), Some(found[0]), "walk {p:?}");
    }
}

#[test]
fn points_exactly_on_warped_fan_triangles_are_claimed_once() {
    // Points on a fan triangle of a warped internal face, as exactly as floating point allows:
    // a vertex of the face, its centre, and points rounded onto the triangle plane. Whatever the
    // rounding, exactly one cell must claim each.
    let mesh = jittered(0.3, 5);
    let mut rng = common::XorShift(9);
    for f in 0..mesh.n_internal_faces() {
        let pts = mesh.faces().face(f);
        let fc = mesh.face_centres()[f];
        for i in 0..pts.len() {
            let a = mesh.points()[pts[i] as usize];
            let b = mesh.points()[pts[(i + 1) % pts.len()] as usize];
            let (u, v) = (0.5 + 0.5 * rng.signed(), 0.5 + 0.5 * rng.signed());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            for p in [fc + u * (a - fc) + v * (b - fc), 0.5 * (a + fc), 0.5 * (a + b)] {
                if (0..3).any(|k| p[k] < 1e-9 || p[k] > N[k] as f64 - 1e-9) {
                    continue; // on the outer boundary: the tie rule may nudge it out
                }
                let found = owners(&mesh, &p);
                assert_eq!(found.len(), 1, "face {f}: point {p:?} in cells {found:?}");
                assert_eq!(mesh.locate(&p), Some(found[0]));
            }
        }
    }
}

#[test]
fn walk_along_particle_paths_agrees_with_the_grid() {
    let mesh = jittered(0.25, 21);
    let mut rng = common::XorShift(77);
    for _ in 0..50 {
        let mut p = vec3(2.0 + 1.5 * rng.signed(), 1.5 + 1.0 * rng.signed(), 2.5 + 2.0 * rng.signed());
        let dir = vec3(rng.signed(), rng.signed(), rng.signed()).normalize();
        let mut cell = mesh.locate(&p);
        for _ in 0..200 {
            p += 0.02 * dir;
            let cold = mesh.locate(&p);
            let warm = match cell {
                Some(c) => mesh.locate_from(&p, c),
                None => mesh.locate(&p),
            };
            assert_eq!(warm, cold, "at {p:?}");
            cell = warm;
        }
    }
}

#[test]
fn queries_run_from_many_threads_and_bad_hints_fall_back() {
    use rayon::prelude::*;
    let mesh = jittered(0.2, 8);
    let mut rng = common::XorShift(1234);
    let points: Vec<Vec3> =
        (0..2000).map(|_| vec3(2.0 + 2.1 * rng.signed(), 1.5 + 1.6 * rng.signed(), 2.5 + 2.6 * rng.signed())).collect();
    let serial: Vec<Option<usize>> = points.iter().map(|p| mesh.locate(p)).collect();
    let parallel: Vec<Option<usize>> = points.par_iter().map(|p| mesh.locate_from(p, usize::MAX)).collect();
    assert_eq!(serial, parallel);
    assert!(serial.iter().any(|c| c.is_none()) && serial.iter().any(|c| c.is_some()), "both inside and outside points");
}

/// `Mesh::inside_clearance` (the search the fluid hook skips while a body stays near where it
/// was located, src/dem/foam_fluid.rs): every point within the clearance of a located point is
/// in the same cell by the exact test, and both query paths answer that cell. On a mesh of
/// warped faces (jitter 0.2 of a cell), so the warp bands count; the points probed are on the
/// ball's edge (0.999-1 of the radius, where the bound is tight) and inside it.
#[test]
fn points_within_the_inside_clearance_stay_in_the_cell() {
    let mesh = jittered(0.2, 5);
    let mut rng = common::XorShift(4242);
    let (mut positive, mut beyond_one_and_a_half) = (0, 0);
    let mut radii = Vec::new();
    for _ in 0..400 {
        let p = vec3(2.0 + 1.9 * rng.signed(), 1.5 + 1.4 * rng.signed(), 2.5 + 2.4 * rng.signed());
        let Some(c) = mesh.locate(&p) else { continue };
        let r = mesh.inside_clearance(c, &p);
        assert!(r >= 0.0 && r.is_finite(), "{p:?}: {r}");
        radii.push(r);
        if r == 0.0 {
            continue;
        }
        positive += 1;
        for k in 0..24 {
            let dir = vec3(rng.signed(), rng.signed(), rng.signed()).normalize();
            let s = if k < 16 { 0.999 + 0.001 * rng.unit() } else { rng.unit() };
            let q = p + s * r * dir;
            assert_eq!(owners(&mesh, &q), vec![c], "{q:?} at {s} of the clearance {r} of {p:?} (cell {c})");
            assert_eq!(mesh.locate_from(&q, c), Some(c));
            assert_eq!(mesh.locate(&q), Some(c));
        }
        // The bound is not loose: half again as far, some directions leave the cell.
        for _ in 0..24 {
            let dir = vec3(rng.signed(), rng.signed(), rng.signed()).normalize();
            if mesh.locate(&(p + 1.5 * r * dir)) != Some(c) {
                beyond_one_and_a_half += 1;
                break;
            }
        }
    }
    radii.sort_by(f64::total_cmp);
    let median = radii[radii.len() / 2];
    eprintln!("{positive} of {} located points with a clearance, median {median:.4} m; {beyond_one_and_a_half} left the cell at 1.5 clearances", radii.len());
    // Cells are about 1 m wide: a random point's distance to its nearest face is about 1/12 of
    // that on average; the median clearance must be of that order, not a vanishing margin.
    assert!(positive > 300 && median > 0.03, "{positive} positive clearances, median {median} m");
    assert!(beyond_one_and_a_half > positive / 4, "{beyond_one_and_a_half} of {positive} left the cell at 1.5 clearances");
    // Not star-shaped or outside the mesh: no clearance.
    assert_eq!(mesh.inside_clearance(mesh.n_cells(), &vec3(1.0, 1.0, 1.0)), 0.0);
}
