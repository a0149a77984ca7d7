//! Contact benchmarks (figures printed, not asserted):
//! 1. the Hertz-Mindlin kernel alone, contacts per second;
//! 2. neighbour-list build for 32,000 spheres (d 1 mm) on a 1.2 mm lattice with ±50 µm jitter
//!    (issue 3 §8 deck) in a 48 × 48 × 30 mm box;
//! 3. one contact pass (`ContactSystem::compute`) on a touching lattice (spacing 0.998 mm, about
//!    6 contacts per sphere) with the box walls, at 1 and 2 threads.
//!
//! Run: `cargo bench --bench contacts`.

use std::time::Instant;

use erodem::contact::neighbour::build_pair_list;
use erodem::contact::{hertz_mindlin, BodyView, ContactParams, ContactSystem, InteractionParams, KernelInput, Material, MaterialTable, PairCoefficients};
use erodem::math::{vec3, Vec3};
use erodem::mesh::WallTriangle;

const P: Material = Material { shear_modulus: 1e8, poissons_ratio: 0.25, density: 3000.0 };
const W: Material = Material { shear_modulus: 2.5e10, poissons_ratio: 0.32, density: 7800.0 };

/// CPU time of the whole process [s]: on this shared 2-core machine wall time measures the
/// neighbours' load too; CPU time is what the code costs.
fn cpu_time() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn box_walls(lx: f64, ly: f64, lz: f64) -> Vec<WallTriangle> {
    let c = |x: f64, y: f64, z: f64| vec3(x * lx, y * ly, z * lz);
    let quads = [
        [c(0., 0., 0.), c(0., 1., 0.), c(1., 1., 0.), c(1., 0., 0.)],
        [c(0., 0., 0.), c(0., 0., 1.), c(0., 1., 1.), c(0., 1., 0.)],
        [c(1., 0., 0.), c(1., 1., 0.), c(1., 1., 1.), c(1., 0., 1.)],
        [c(0., 0., 0.), c(1., 0., 0.), c(1., 0., 1.), c(0., 0., 1.)],
        [c(0., 1., 0.), c(0., 1., 1.), c(1., 1., 1.), c(1., 1., 0.)],
    ];
    let mut out = Vec::new();
    for (f, q) in quads.iter().enumerate() {
        // Winding chosen so the normal points into the box.
        for t in [[q[0], q[2], q[1]], [q[0], q[3], q[2]]] {
            let n = (t[1] - t[0]).cross(&(t[2] - t[0])).normalize();
            out.push(WallTriangle { vertices: t, normal: n, face: f as u32, patch: 0 });
        }
    }
    out
}

fn lattice(nx: usize, ny: usize, nz: usize, a: f64, jitter: f64, origin: Vec3) -> Vec<Vec3> {
    let mut r = Lcg(42);
    let mut x = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let jx = (2.0 * r.next() - 1.0) * jitter;
                let jy = (2.0 * r.next() - 1.0) * jitter;
                x.push(origin + vec3(i as f64 * a + jx, j as f64 * a + jy, k as f64 * a));
            }
        }
    }
    x
}

fn kernel_bench() {
    let pp = InteractionParams { restitution: 0.5, friction: 0.6, rolling_friction: 0.05 };
    let c = PairCoefficients::new(&P, &P, &pp);
    let mut r = Lcg(1);
    let inputs: Vec<KernelInput> = (0..4096)
        .map(|_| KernelInput {
            normal: vec3(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5).normalize(),
            overlap: 1e-7 + 1e-6 * r.next(),
            r_star: 2.5e-4,
            m_star: 7.85e-7,
            relative_velocity: vec3(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5) * 0.1,
            relative_omega: vec3(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5) * 10.0,
            rolling_omega_eps: 1e-2,
            dt: 1e-6,
        })
        .collect();
    let mut disp = vec![Vec3::zeros(); inputs.len()];
    let n = 20_000_000usize;
    let t0 = Instant::now();
    let c0 = cpu_time();
    let mut acc = Vec3::zeros();
    for k in 0..n {
        let i = k & 4095;
        let out = hertz_mindlin(&c, &inputs[i], &mut disp[i]);
        acc += out.force;
    }
    let s = t0.elapsed().as_secs_f64();
    let cs = cpu_time() - c0;
    println!("kernel: {:.3e} contacts per CPU-second ({:.3e} per wall-second; {n} calls; checksum {:.3e})", n as f64 / cs, n as f64 / s, acc.norm());
}

fn table() -> MaterialTable {
    let mut t = MaterialTable::new(vec![P, W]).expect("materials");
    t.set_interaction(0, 0, InteractionParams { restitution: 0.5, friction: 0.6, rolling_friction: 0.05 }).expect("pp");
    t.set_interaction(0, 1, InteractionParams { restitution: 0.5, friction: 0.4, rolling_friction: 0.05 }).expect("pw");
    t.set_interaction(1, 1, InteractionParams { restitution: 0.5, friction: 0.4, rolling_friction: 0.05 }).expect("ww");
    t
}

fn neighbour_bench() {
    let x = lattice(40, 40, 20, 1.2e-3, 50e-6, vec3(0.6e-3, 0.6e-3, 0.6e-3));
    let r = vec![5e-4; x.len()];
    let skin = ContactParams::default().skin;
    let reps = 20;
    let t0 = Instant::now();
    let c0 = cpu_time();
    let mut npairs = 0;
    for _ in 0..reps {
        npairs = build_pair_list(&x, &r, skin).pairs.len();
    }
    let s = t0.elapsed().as_secs_f64() / reps as f64;
    let cs = (cpu_time() - c0) / reps as f64;
    println!("neighbour build (pairs), 32,000 spheres on 1.2 mm lattice, skin {skin} m: {:.3} ms CPU ({:.3} ms wall), {npairs} candidate pairs", cs * 1e3, s * 1e3);
    // Whole rebuild through the system (pairs + wall lists of the 48 × 48 × 30 mm box).
    let t = table();
    let mut sys = ContactSystem::new(box_walls(48e-3, 48e-3, 30e-3), &[1], &t, ContactParams::default()).expect("system");
    let v = vec![Vec3::zeros(); x.len()];
    let m = vec![1.57e-6; x.len()];
    let mat = vec![0u16; x.len()];
    let start: Vec<u32> = (0..=x.len() as u32).collect();
    let view = BodyView { position: &x, velocity: &v, angular_velocity: &v, mass: &m, material: &mat, bounding_radius: &r, sphere_start: &start, sphere_position: &x, sphere_radius: &r, capsule_axis: &[], capsule_radius: &[], inverse_inertia: &[], rotation: &[], orientation: &[] };
    let t0 = Instant::now();
    let c0 = cpu_time();
    for _ in 0..reps {
        sys.rebuild(&view);
    }
    println!(
        "full rebuild (pairs + wall lists): {:.3} ms CPU ({:.3} ms wall)",
        (cpu_time() - c0) / reps as f64 * 1e3,
        t0.elapsed().as_secs_f64() / reps as f64 * 1e3
    );
}

fn compute_bench(threads: usize, walls: bool) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    pool.install(|| {
        let a = 0.998e-3;
        let x = lattice(40, 40, 20, a, 0.0, vec3(0.4995e-3, 0.4995e-3, 0.4995e-3));
        let n = x.len();
        let r = vec![5e-4; n];
        let mut rng = Lcg(3);
        let v: Vec<Vec3> = (0..n).map(|_| vec3(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * 0.01).collect();
        let w: Vec<Vec3> = (0..n).map(|_| vec3(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * 10.0).collect();
        let m = vec![1.57e-6; n];
        let mat = vec![0u16; n];
        let start: Vec<u32> = (0..=n as u32).collect();
        let t = table();
        let w_tris = if walls { box_walls(40.0 * a, 40.0 * a, 30e-3) } else { Vec::new() };
        let mut sys = ContactSystem::new(w_tris, &[1], &t, ContactParams::default()).expect("system");
        let view = BodyView { position: &x, velocity: &v, angular_velocity: &w, mass: &m, material: &mat, bounding_radius: &r, sphere_start: &start, sphere_position: &x, sphere_radius: &r, capsule_axis: &[], capsule_radius: &[], inverse_inertia: &[], rotation: &[], orientation: &[] };
        let mut f = vec![Vec3::zeros(); n];
        let mut tq = vec![Vec3::zeros(); n];
        let st = sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
        // Warm-up: first-touch page faults of the buffers are not the steady state.
        for _ in 0..10 {
            sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
        }
        let steps = 100;
        let t0 = Instant::now();
        let c0 = cpu_time();
        let mut split = [0.0f64; 3];
        for _ in 0..steps {
            let st = sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
            split[0] += st.neighbour_seconds;
            split[1] += st.particle_seconds;
            split[2] += st.wall_seconds;
        }
        let s = t0.elapsed().as_secs_f64() / steps as f64;
        println!(
            "  wall-clock split per step: neighbour check {:.3} ms, particle contacts {:.3} ms, walls + bookkeeping {:.3} ms",
            split[0] / steps as f64 * 1e3,
            split[1] / steps as f64 * 1e3,
            split[2] / steps as f64 * 1e3
        );
        let cs = (cpu_time() - c0) / steps as f64;
        let contacts = st.particle_contacts + st.wall_contacts;
        println!(
            "contact pass, {threads} thread(s), walls {walls}: {n} spheres, {} pair + {} wall contacts ({:.2} per sphere); {:.3} ms wall/step, {:.3} ms CPU/step; {:.3e} contacts per CPU-s, {:.3e} sphere-steps per CPU-s (per core), {:.3e} sphere-steps per wall-s",
            st.particle_contacts,
            st.wall_contacts,
            2.0 * st.particle_contacts as f64 / n as f64 + st.wall_contacts as f64 / n as f64,
            s * 1e3,
            cs * 1e3,
            contacts as f64 / cs,
            n as f64 / cs,
            n as f64 / s
        );
    });
}

/// 143 sub-spheres inside a cylinder d = 1 mm, L = 2 mm (a stand-in for the clump template of
/// the `particles` module): 11 layers of 13 spheres of radius 0.15 mm.
fn clump_template() -> (Vec<Vec3>, Vec<f64>, f64) {
    let mut p = Vec::new();
    for layer in 0..11 {
        let z = -0.85e-3 + layer as f64 * 0.17e-3;
        p.push(vec3(0.0, 0.0, z));
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::PI / 3.0;
            p.push(vec3(0.18e-3 * a.cos(), 0.18e-3 * a.sin(), z));
        }
        for k in 0..6 {
            let a = (k as f64 + 0.5) * std::f64::consts::PI / 3.0;
            p.push(vec3(0.33e-3 * a.cos(), 0.33e-3 * a.sin(), z));
        }
    }
    let r = vec![0.15e-3; p.len()];
    let rb = p.iter().map(|q| q.norm()).fold(0.0, f64::max) + 0.15e-3;
    (p, r, rb)
}

/// Dilute clumps: 13,000 clumps of 143 spheres at random positions and orientations in a square
/// duct 34 × 34 × 500 mm (8 wall triangles), moving at 2 m/s: contact-pass cost per clump-step.
fn clump_bench() {
    let (tpl, tr, rb) = clump_template();
    let mut rng = Lcg(9);
    let n = 13_000;
    let (lx, ly, lz) = (0.5, 0.034, 0.034);
    let mut centres = Vec::with_capacity(n);
    let mut spheres = Vec::with_capacity(n * tpl.len());
    let mut start = vec![0u32];
    // Free flight without overlaps: a random subset of the slots of a 2.6 mm grid (jittered),
    // the outer slots 0.9 rb from the walls so that some clumps touch them.
    let h = 2.6e-3;
    let (nx, ny, nz) = ((lx / h) as usize, ((ly - 1.8 * rb) / h) as usize + 1, ((lz - 1.8 * rb) / h) as usize + 1);
    let p_take = n as f64 / (nx * ny * nz) as f64;
    'fill: for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                if centres.len() == n {
                    break 'fill;
                }
                if rng.next() > p_take * 1.02 {
                    continue;
                }
                let c = vec3(rb + i as f64 * h, 0.9 * rb + j as f64 * (ly - 1.8 * rb) / (ny - 1) as f64, 0.9 * rb + k as f64 * (lz - 1.8 * rb) / (nz - 1) as f64);
                let axis = vec3(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
                let q = erodem::math::Quat::from_scaled_axis(axis * 6.0);
                for p in &tpl {
                    spheres.push(c + q * p);
                }
                centres.push(c);
                start.push(spheres.len() as u32);
            }
        }
    }
    let n = centres.len();
    let radii: Vec<f64> = (0..n).flat_map(|_| tr.iter().copied()).collect();
    let v: Vec<Vec3> = (0..n).map(|_| vec3(2.0, 0.0, 0.0)).collect();
    let w: Vec<Vec3> = (0..n).map(|_| vec3(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * 100.0).collect();
    let m = vec![4.7e-6; n];
    let mat = vec![0u16; n];
    let brad = vec![rb; n];
    // The duct's four side walls, normals inward.
    let mut walls = box_walls(lx, ly, lz);
    walls.retain(|t| t.normal.x.abs() < 0.5);
    let mut top = box_walls(lx, ly, lz);
    top.retain(|t| t.normal.z > 0.5);
    for t in top {
        let mut t2 = t;
        for v in t2.vertices.iter_mut() {
            v.z = lz;
        }
        t2.vertices.swap(1, 2);
        t2.normal = -t.normal;
        walls.push(t2);
    }
    let t = table();
    let mut sys = ContactSystem::new(walls, &[1], &t, ContactParams::default()).expect("system");
    let view = BodyView { position: &centres, velocity: &v, angular_velocity: &w, mass: &m, material: &mat, bounding_radius: &brad, sphere_start: &start, sphere_position: &spheres, sphere_radius: &radii, capsule_axis: &[], capsule_radius: &[], inverse_inertia: &[], rotation: &[], orientation: &[] };
    let mut f = vec![Vec3::zeros(); n];
    let mut tq = vec![Vec3::zeros(); n];
    let c0 = cpu_time();
    sys.rebuild(&view);
    let rebuild = cpu_time() - c0;
    let st = sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
    for _ in 0..5 {
        sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
    }
    let steps = 50;
    let c0 = cpu_time();
    for _ in 0..steps {
        sys.compute(&view, 1e-6, &mut f, &mut tq).expect("compute");
    }
    let cs = (cpu_time() - c0) / steps as f64;
    println!(
        "dilute clumps: {n} clumps × {} spheres, {} candidate pairs, {} sub-sphere pair + {} wall contacts; rebuild {:.2} ms CPU; contact pass {:.3} ms CPU/step = {:.3e} clump-steps per CPU-s",
        tpl.len(),
        sys.candidate_pairs(),
        st.particle_contacts,
        st.wall_contacts,
        rebuild * 1e3,
        cs * 1e3,
        n as f64 / cs
    );
}

/// Sanity check of the thread pool: a trivially parallel loop, CPU time against wall time.
fn pool_check(threads: usize) {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    pool.install(|| {
        let t0 = Instant::now();
        let c0 = cpu_time();
        let s: f64 = (0..200_000_000u64).into_par_iter().map(|k| ((k % 1000) as f64).sqrt()).sum();
        println!(
            "pool check, {threads} thread(s): {:.3} s wall, {:.3} s CPU (checksum {s:.3e})",
            t0.elapsed().as_secs_f64(),
            cpu_time() - c0
        );
    });
}

fn main() {
    pool_check(1);
    pool_check(2);
    kernel_bench();
    neighbour_bench();
    compute_bench(1, true);
    compute_bench(1, false);
    compute_bench(2, true);
    clump_bench();
}
