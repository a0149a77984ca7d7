//! Clumps in a box through the real DEM engine (`erodem::dem`: NO_SQUISH integrator, the contact
//! system), for the clump contact tests: impacts measured from the state before and after,
//! rigid-body closed forms to compare with.
#![allow(dead_code)]

use erodem::dem::{build_world_from_mesh, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Mat3, Quat, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;

/// Half-width of the box [m]: its floor is z = 0, its other walls far from every test body.
pub const HALF: f64 = 0.02;

/// One body of a deck.
#[derive(Debug, Clone, Copy)]
pub struct Placed {
    pub position: Vec3,
    /// Cylinder axis (body z), world frame.
    pub axis: Vec3,
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    /// Body-to-world rotation; replaces `axis` when given.
    pub orientation: Option<Quat>,
}

impl Placed {
    pub fn at(position: Vec3, axis: Vec3) -> Self {
        Placed { position, axis, velocity: Vec3::zeros(), angular_velocity: Vec3::zeros(), orientation: None }
    }
    pub fn turned(position: Vec3, orientation: Quat) -> Self {
        Placed { orientation: Some(orientation), ..Self::at(position, Vec3::z()) }
    }
    pub fn moving(self, velocity: Vec3) -> Self {
        Placed { velocity, ..self }
    }
}

/// The contact set-up of a deck.
#[derive(Debug, Clone, Copy)]
pub struct Setup {
    pub aspect_ratio: f64,
    pub restitution: f64,
    /// Coulomb friction, particle-wall and particle-particle [-].
    pub friction: f64,
    pub rolling_friction: f64,
    /// `group` or `perSphere`.
    pub damping: &'static str,
    pub dt: f64,
    pub gravity: Vec3,
}

impl Setup {
    /// Table 1's Ar 2 clump, the case's input restitution 0.5, no friction, no gravity, group
    /// damping, dt 1e-7 s (about 300 steps per sub-sphere contact at 1 m/s).
    pub fn frictionless(aspect_ratio: f64) -> Self {
        Setup { aspect_ratio, restitution: 0.5, friction: 0.0, rolling_friction: 0.0, damping: "group", dt: 1e-7, gravity: Vec3::zeros() }
    }
}

fn v(a: Vec3) -> String {
    format!("({:e} {:e} {:e})", a.x, a.y, a.z)
}

/// A run of `bodies` in the box with `setup`.
pub fn deck(setup: &Setup, bodies: &[Placed]) -> DemRun {
    let inter = format!("{{ restitution {}; friction {}; rollingFriction {}; }}", setup.restitution, setup.friction, setup.rolling_friction);
    let items: String = bodies
        .iter()
        .map(|b| {
            let turn = match b.orientation {
                Some(q) => format!("orientation ({:e} {:e} {:e} {:e})", q.w, q.i, q.j, q.k),
                None => format!("axis {}", v(b.axis)),
            };
            format!("{{ position {}; {turn}; velocity {}; angularVelocity {}; }}", v(b.position), v(b.velocity), v(b.angular_velocity))
        })
        .collect::<Vec<_>>()
        .join(" ");
    let text = format!(
        "timeStep {}; endTime 1; gravity {};
         particles {{ shape {}; diameter 1e-3; aspectRatio {}; density 3000; }}
         interactions {{ particleParticle {inter} particleWall {inter} clumpDamping {}; }}
         neighbourSkin 2e-4;
         initialParticles ( {items} );",
        setup.dt,
        v(setup.gravity),
        if setup.aspect_ratio == 1.0 { "sphere" } else { "cylinder" },
        setup.aspect_ratio,
        setup.damping
    );
    let dict = parse_dictionary(text.as_bytes(), std::path::Path::new("demProperties")).expect("dictionary");
    let config = DemConfig::from_dictionary(&dict).expect("config");
    let mesh = Mesh::new(box_mesh(vec3(-HALF, -HALF, 0.0), vec3(HALF, HALF, 2.0 * HALF), [2, 2, 2], "wall")).expect("mesh");
    build_world_from_mesh(mesh, &config).expect("world")
}

/// Rigid-body state of one body.
#[derive(Debug, Clone, Copy)]
pub struct State {
    pub x: Vec3,
    pub v: Vec3,
    /// Angular velocity, world frame.
    pub w: Vec3,
    /// Body-to-world rotation.
    pub r: Mat3,
}

pub fn state(run: &DemRun, i: usize) -> State {
    let b = &run.world.bodies;
    State { x: b.position[i], v: b.velocity[i], w: b.angular_velocity_world(i), r: b.orientation[i].to_rotation_matrix().into_inner() }
}

/// The world-frame inverse inertia tensor of body `i` in state `s`.
pub fn inverse_inertia(run: &DemRun, i: usize, s: &State) -> Mat3 {
    let p = run.world.bodies.inertia[run.world.bodies.template[i] as usize].principal;
    s.r * Mat3::from_diagonal(&vec3(1.0 / p.x, 1.0 / p.y, 1.0 / p.z)) * s.r.transpose()
}

/// World positions [m] and radii [m] of body `i`'s sub-spheres in state `s`.
pub fn spheres(run: &DemRun, i: usize, s: &State) -> Vec<(Vec3, f64)> {
    let t = &run.world.templates[run.world.bodies.template[i] as usize].clump;
    t.centres.iter().zip(&t.radii).map(|(c, &r)| (s.x + s.r * c, r)).collect()
}

/// What one impact did: the states when the first contact began (the step before any force)
/// and when the last ended, the contact time, and the most sub-sphere contacts at once.
#[derive(Debug, Clone)]
pub struct Impact {
    pub before: Vec<State>,
    pub after: Vec<State>,
    pub ke_before: f64,
    pub ke_after: f64,
    pub contact_time: f64,
    pub max_contacts: usize,
    /// The largest kinetic energy seen while in contact [J].
    pub ke_max: f64,
    /// The states after the first step in contact, and that step's wall contact points.
    pub first: Vec<State>,
    pub first_wall_points: Vec<Vec3>,
}

/// Steps `run` until a contact (wall or particle) has begun and ended; at most `max_steps`.
pub fn impact(run: &mut DemRun, max_steps: usize) -> Impact {
    let n = run.world.bodies.len();
    let snap = |run: &DemRun| (0..n).map(|i| state(run, i)).collect::<Vec<_>>();
    let mut before = snap(run);
    let mut ke_before = run.world.kinetic_energy();
    let (mut steps_in, mut max_contacts, mut ke_max) = (0usize, 0usize, 0.0f64);
    let (mut first, mut first_wall_points) = (Vec::new(), Vec::new());
    for _ in 0..max_steps {
        let prev = (snap(run), run.world.kinetic_energy());
        let rep = run.step().expect("step");
        let c = rep.contacts.wall_contacts + rep.contacts.particle_contacts;
        if c > 0 {
            if steps_in == 0 {
                (before, ke_before) = prev;
                first = snap(run);
                first_wall_points = run.world.contacts.wall_events().iter().map(|e| e.point).collect();
            }
            steps_in += 1;
            max_contacts = max_contacts.max(c);
            ke_max = ke_max.max(run.world.kinetic_energy());
        } else if steps_in > 0 {
            return Impact { before, after: snap(run), ke_before, ke_after: run.world.kinetic_energy(), contact_time: steps_in as f64 * run.params.dt, max_contacts, ke_max, first, first_wall_points };
        }
    }
    panic!("no complete impact within {max_steps} steps ({steps_in} in contact)");
}

/// Velocity [m/s] of the material point of a body at world point `p` (state `s`).
pub fn point_velocity(s: &State, p: &Vec3) -> Vec3 {
    s.v + s.w.cross(&(p - s.x))
}

/// The point of `s1` that was at `p` in `s0` (it moves with the body).
pub fn carried(s0: &State, s1: &State, p: &Vec3) -> Vec3 {
    s1.x + s1.r * (s0.r.transpose() * (p - s0.x))
}

/// Rigid-body closed form of a frictionless impact at point `p` with unit normal `n` (pointing
/// into body a) and Newton restitution `e`: the impulse J n on a, -J n on b (None: a wall).
/// Returns (1/m_eff [1/kg], J [N s]).
pub fn frictionless_impulse(inv_m: [f64; 2], inv_i: [Mat3; 2], a: &State, b: Option<&State>, p: &Vec3, n: &Vec3, e: f64) -> (f64, f64) {
    let ra = (p - a.x).cross(n);
    let mut inv = inv_m[0] + ra.dot(&(inv_i[0] * ra));
    let mut vn = point_velocity(a, p).dot(n);
    if let Some(b) = b {
        let rb = (p - b.x).cross(n);
        inv += inv_m[1] + rb.dot(&(inv_i[1] * rb));
        vn -= point_velocity(b, p).dot(n);
    }
    (inv, -(1.0 + e) * vn / inv)
}

/// The contact points [m] and unit normals (from b's sphere to a's) of the overlapping
/// sub-sphere pairs of bodies a and b in states `sa`, `sb` (the kernel's point: the middle of
/// the overlap on the line of centres).
pub fn pair_contacts(run: &DemRun, a: usize, sa: &State, b: usize, sb: &State) -> Vec<(Vec3, Vec3)> {
    let (pa, pb) = (spheres(run, a, sa), spheres(run, b, sb));
    let mut out = Vec::new();
    for (x, r) in &pa {
        for (y, q) in &pb {
            let d = (x - y).norm();
            if d < r + q {
                let n = (x - y) / d;
                out.push((y + n * (q - 0.5 * (r + q - d)), n));
            }
        }
    }
    out
}

/// The lowest point of body `i`'s sub-spheres above z = 0 in state `s` [m].
pub fn lowest(run: &DemRun, i: usize, s: &State) -> f64 {
    spheres(run, i, s).iter().map(|(x, r)| x.z - r).fold(f64::INFINITY, f64::min)
}

/// The orientation of a cylinder clump tilted by `tilt` [rad] about world y (its axis then in
/// the x-z plane) and first turned about its own axis so that an outermost sphere of its end
/// layer at body z of sign `end` lies at azimuth 0 (body +x): that sphere is then the clump's
/// single lowest point (end -1, tilt in (0, 90°)) or its single foremost one along +x (end +1).
pub fn edge_orientation(run: &DemRun, tilt: f64, end: f64) -> Quat {
    let c = &run.world.templates[0].clump.centres;
    let zend = c.iter().map(|p| p.z * end).fold(f64::NEG_INFINITY, f64::max);
    let rim = c
        .iter()
        .filter(|p| (p.z * end - zend).abs() < 1e-12)
        .max_by(|a, b| a.xy().norm().total_cmp(&b.xy().norm()))
        .expect("end layer");
    let spin = Quat::from_axis_angle(&Vec3::z_axis(), -rim.y.atan2(rim.x));
    Quat::from_axis_angle(&Vec3::y_axis(), tilt) * spin
}
