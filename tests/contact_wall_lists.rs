//! The per-body wall candidate lists keep the triangles within `rb + skin/2` of the centre
//! (`neighbour::wall_list_cut`), half the skin of the pair lists, because walls do not move.
//! Reference: the touches found against **every** triangle of the mesh (no list at all). For
//! bodies whose centre has moved up to skin/2 since the build (the most the rebuild rule
//! allows, in random directions and straight at the wall), the touches found through the list
//! must equal the reference exactly (same triangles, features, points, normals and overlaps,
//! bit for bit: `sphere_wall_touches` treats each triangle on its own and orders the result by
//! overlap and triangle index, so a list that holds every reachable triangle changes nothing).
//! Walls: the triangulated 4 × 4 × 4 box of the dem_engine bench, and a 90° bend of a pipe made
//! of curved quads (two triangles each), like the elbow's.

mod common;

use common::XorShift;
use erodem::contact::neighbour::{build_wall_lists, wall_list_cut, WallGrid};
use erodem::contact::wall_contact::{sphere_wall_touches, WallTouch};
use erodem::contact::triangle::closest_point_on_triangle;
use erodem::contact::WallMesh;
use erodem::math::{vec3, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::{Mesh, WallSelection, WallTriangle};

const SKIN: f64 = 1e-4;

fn box_walls() -> Vec<WallTriangle> {
    let mesh = Mesh::new(box_mesh(Vec3::zeros(), vec3(24e-3, 24e-3, 24e-3), [4, 4, 4], "wall")).unwrap();
    mesh.wall_surface(&WallSelection::AllWalls).unwrap().triangles
}

/// Point of the bend (bend radius `rb`, pipe radius `a`) at bend angle `phi` and angle `theta`
/// around the pipe, and the centreline point there.
fn bend_point(rb: f64, a: f64, phi: f64, theta: f64) -> (Vec3, Vec3) {
    let r = rb + a * theta.cos();
    (vec3(r * phi.cos(), r * phi.sin(), a * theta.sin()), vec3(rb * phi.cos(), rb * phi.sin(), 0.0))
}

/// A 90° bend, D = 34 mm, R = 4D, 16 quads around and 12 along, normals into the fluid.
fn bend_walls() -> Vec<WallTriangle> {
    let (rb, a, n_t, n_p) = (0.136, 0.017, 16, 12);
    let p = |i: usize, j: usize| bend_point(rb, a, std::f64::consts::FRAC_PI_2 * i as f64 / n_p as f64, std::f64::consts::TAU * (j % n_t) as f64 / n_t as f64);
    let mut out = Vec::new();
    for i in 0..n_p {
        for j in 0..n_t {
            let (q, c) = (
                [p(i, j).0, p(i + 1, j).0, p(i + 1, j + 1).0, p(i, j + 1).0],
                (p(i, j).1 + p(i + 1, j).1) * 0.5,
            );
            for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                let mut n = (tri[1] - tri[0]).cross(&(tri[2] - tri[0])).normalize();
                if n.dot(&(c - tri[0])) < 0.0 {
                    n = -n;
                }
                out.push(WallTriangle { vertices: tri, normal: n, face: (i * n_t + j) as u32, patch: 0 });
            }
        }
    }
    out
}

/// One body: centre at the build, bounding radius, sub-sphere offsets and radii.
struct Body {
    centre: Vec3,
    rb: f64,
    subs: Vec<(Vec3, f64)>,
}

/// Bodies near random wall points: centre inside the wall by up to `rb + skin` along the
/// triangle normal, single spheres (r = rb) and 5-sphere clumps (one sub-sphere on the
/// bounding sphere, pointing at the wall).
fn bodies_near(walls: &[WallTriangle], rng: &mut XorShift, n: usize) -> Vec<Body> {
    (0..n)
        .map(|k| {
            let t = &walls[(rng.unit() * walls.len() as f64) as usize % walls.len()];
            let (u, v) = (rng.unit(), rng.unit());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            let on = t.vertices[0] + (t.vertices[1] - t.vertices[0]) * u + (t.vertices[2] - t.vertices[0]) * v;
            let rb = if k % 2 == 0 { 5e-4 } else { 1.5e-3 };
            let gap = rb + SKIN * (1.2 * rng.unit() - 0.1);
            let centre = on + t.normal * gap;
            let subs = if k % 2 == 0 {
                vec![(Vec3::zeros(), rb)]
            } else {
                let rs = 4e-4;
                let mut s = vec![(-t.normal * (rb - rs), rs)];
                for _ in 0..4 {
                    let d = vec3(rng.signed(), rng.signed(), rng.signed()).normalize() * (rb - rs) * rng.unit();
                    s.push((d, rs));
                }
                s
            };
            Body { centre, rb, subs }
        })
        .collect()
}

/// Moves of length skin/2 (times 1 - 1e-12, inside the rebuild rule): random directions, and
/// straight along each triangle normal's opposite for the worst case.
fn moves(walls: &[WallTriangle], rng: &mut XorShift) -> Vec<Vec3> {
    let h = 0.5 * SKIN * (1.0 - 1e-12);
    let mut m: Vec<Vec3> = (0..6).map(|_| vec3(rng.signed(), rng.signed(), rng.signed()).normalize() * h).collect();
    m.push(Vec3::zeros());
    let t = &walls[(rng.unit() * walls.len() as f64) as usize % walls.len()];
    m.push(-t.normal * h);
    m
}

/// (cases with a touch, list entries, entries a `rb + skin` cut would keep); panics on the
/// first body and move whose touches differ from the reference.
fn check(walls: Vec<WallTriangle>, seed: u64, n: usize) -> (usize, usize, usize) {
    let mut rng = XorShift(seed);
    let bodies = bodies_near(&walls, &mut rng, n);
    let mesh = WallMesh::new(walls.clone());
    let rmax = bodies.iter().map(|b| b.rb).fold(0.0, f64::max);
    let grid = WallGrid::new(&mesh, (rmax + SKIN) * 1.25);
    let pos: Vec<Vec3> = bodies.iter().map(|b| b.centre).collect();
    let rad: Vec<f64> = bodies.iter().map(|b| b.rb).collect();
    let lists = build_wall_lists(&mesh, &grid, &pos, &rad, SKIN);
    let all: Vec<u32> = (0..mesh.len() as u32).collect();
    let (mut touched, mut kept, mut old_rule) = (0, 0, 0);
    let (mut got, mut want): (Vec<WallTouch>, Vec<WallTouch>) = (Vec::new(), Vec::new());
    for (i, b) in bodies.iter().enumerate() {
        let list = lists.of(i);
        kept += list.len();
        old_rule += all.iter().filter(|&&t| (closest_point_on_triangle(&b.centre, &walls[t as usize].vertices).0 - b.centre).norm() < b.rb + SKIN).count();
        assert!(list.iter().all(|&t| (closest_point_on_triangle(&b.centre, &walls[t as usize].vertices).0 - b.centre).norm() < wall_list_cut(b.rb, SKIN)));
        for mv in moves(&walls, &mut rng) {
            for &(off, r) in &b.subs {
                let x = b.centre + mv + off;
                sphere_wall_touches(&mesh, list, &x, r, &mut got);
                sphere_wall_touches(&mesh, &all, &x, r, &mut want);
                assert_eq!(got, want, "body {i} (rb {}) moved by {mv:?}, sub-sphere at {off:?}", b.rb);
                touched += usize::from(!want.is_empty());
            }
        }
    }
    (touched, kept, old_rule)
}

#[test]
fn box_wall_lists_hold_every_reachable_triangle() {
    let (touched, kept, old_rule) = check(box_walls(), 0x9E3779B97F4A7C15, 3000);
    println!("box: {touched} sphere positions touching, list entries {kept} (an rb + skin cut: {old_rule})");
    // The test must exercise touches and a list smaller than the old rule's.
    assert!(touched > 1000 && kept < old_rule, "touched {touched}, kept {kept}, old {old_rule}");
}

#[test]
fn bend_wall_lists_hold_every_reachable_triangle() {
    let (touched, kept, old_rule) = check(bend_walls(), 0xD1B54A32D192ED03, 3000);
    println!("bend: {touched} sphere positions touching, list entries {kept} (an rb + skin cut: {old_rule})");
    assert!(touched > 1000 && kept < old_rule, "touched {touched}, kept {kept}, old {old_rule}");
}
