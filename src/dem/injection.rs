//! Particle injection at an inlet patch at a given mass flow rate (issue 4 §5).
//!
//! Each step, `rate × dt / m_body` bodies are due (the fraction carried to the next step).
//! A body's centre is drawn uniformly over the patch area, set back into the fluid by its
//! bounding radius (plus a gap) along the patch's inward normal, and kept only if its bounding
//! sphere clears the patch's rim (the pipe wall) and every other body near the inlet; a body
//! that finds no free place after `attempts` tries waits for the next step (counted as
//! deferred). Orientation is uniformly random; the velocity is the caller's (the local fluid
//! velocity or a given vector). All randomness comes from one seeded ChaCha8 stream, so a
//! run is reproducible.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::foam::PolyMeshData;
use crate::math::{Quat, Vec3};

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum InjectionError {
    #[error("injection patch `{name}` not found (patches: {available})")]
    MissingPatch { name: String, available: String },
    #[error("injection patch `{0}` has no area")]
    EmptyPatch(String),
    #[error("injection patch `{name}` is too small for bodies of bounding radius {radius} m: no point is that far from its rim")]
    TooSmall { name: String, radius: f64 },
    #[error("injection: {0}")]
    Invalid(String),
}

/// Injection inputs (demProperties `injection { ... }`).
#[derive(Debug, Clone, PartialEq)]
pub struct InjectorSettings {
    /// Inlet patch name.
    pub patch: String,
    /// Particle mass flow rate (kg/s).
    pub mass_flow_rate: f64,
    /// Mass of one body (kg).
    pub body_mass: f64,
    /// Bounding radius of one body (m).
    pub bounding_radius: f64,
    /// Gap kept between bodies, and from the inlet plane, at insertion (m).
    pub gap: f64,
    /// Tries per body before it waits for the next step.
    pub attempts: u32,
    /// Random seed.
    pub seed: u64,
}

/// A body to create.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewBody {
    pub position: Vec3,
    pub orientation: Quat,
}

/// One triangle of the inlet patch with its cumulative area.
#[derive(Debug, Clone, Copy)]
struct Tri {
    a: Vec3,
    b: Vec3,
    c: Vec3,
    cumulative: f64,
}

/// The injector's evolving state, for restarts ([`Injector::export_state`]): the position in
/// its random stream, the carried fraction of a body and the counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InjectorState {
    /// ChaCha8 seed, stream and word position.
    pub seed: [u8; 32],
    pub stream: u64,
    pub word_pos: u128,
    /// Bodies due but not yet placed (fraction of a body).
    pub carry: f64,
    pub injected: u64,
    pub deferred: u64,
}

/// Places bodies on an inlet patch.
#[derive(Debug, Clone)]
pub struct Injector {
    settings: InjectorSettings,
    tris: Vec<Tri>,
    /// Rim of the patch (edges used by one face of the patch).
    rim: Vec<(Vec3, Vec3)>,
    /// Unit normal pointing into the domain.
    inward: Vec3,
    rng: ChaCha8Rng,
    carry: f64,
    /// Bodies injected so far.
    pub injected: u64,
    /// Body placements that found no free place and waited (counted per attempt round).
    pub deferred: u64,
}

impl Injector {
    pub fn new(mesh: &PolyMeshData, settings: InjectorSettings) -> Result<Self, InjectionError> {
        let s = &settings;
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(s.body_mass) || !ok(s.bounding_radius) || !(s.mass_flow_rate.is_finite() && s.mass_flow_rate >= 0.0) || !(s.gap >= 0.0) || s.attempts == 0 {
            return Err(InjectionError::Invalid(format!(
                "massFlowRate ({}) must be >= 0, body mass ({}) and bounding radius ({}) > 0, gap ({}) >= 0, attempts ({}) >= 1",
                s.mass_flow_rate, s.body_mass, s.bounding_radius, s.gap, s.attempts
            )));
        }
        let patch = mesh.patch(&s.patch).ok_or_else(|| InjectionError::MissingPatch {
            name: s.patch.clone(),
            available: mesh.patches.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "),
        })?;
        let mut tris = Vec::new();
        let mut area_vector = Vec3::zeros();
        let mut total = 0.0;
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for f in patch.faces() {
            let face = mesh.faces.face(f);
            let pts: Vec<Vec3> = face.iter().map(|&i| mesh.points[i as usize]).collect();
            let centre = pts.iter().sum::<Vec3>() / pts.len() as f64;
            for k in 0..pts.len() {
                let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                let n = (a - centre).cross(&(b - centre));
                total += 0.5 * n.norm();
                area_vector += 0.5 * n;
                tris.push(Tri { a: centre, b: a, c: b, cumulative: total });
                let (p, q) = (face[k], face[(k + 1) % face.len()]);
                *edges.entry((p.min(q), p.max(q))).or_insert(0) += 1;
            }
        }
        if !(total > 0.0) {
            return Err(InjectionError::EmptyPatch(s.patch.clone()));
        }
        let mut rim: Vec<(Vec3, Vec3)> = edges
            .into_iter()
            .filter(|&(_, n)| n == 1)
            .map(|((p, q), _)| (mesh.points[p as usize], mesh.points[q as usize]))
            .collect();
        rim.sort_by(|x, y| x.0.as_slice().partial_cmp(y.0.as_slice()).unwrap_or(std::cmp::Ordering::Equal));
        // A boundary face's area vector points out of the domain.
        let inward = -area_vector.normalize();
        let rng = ChaCha8Rng::seed_from_u64(s.seed);
        let injector = Self { settings, tris, rim, inward, rng, carry: 0.0, injected: 0, deferred: 0 };
        // The patch must hold at least one clear position (e.g. its centroid for a pipe).
        let centroid = injector.tris.iter().map(|t| (t.a + t.b + t.c) / 3.0).sum::<Vec3>() / injector.tris.len() as f64;
        if injector.rim_distance(&centroid) < injector.settings.bounding_radius {
            return Err(InjectionError::TooSmall { name: injector.settings.patch.clone(), radius: injector.settings.bounding_radius });
        }
        Ok(injector)
    }

    /// The state that evolves from step to step (the settings and the patch are the case's).
    pub fn export_state(&self) -> InjectorState {
        InjectorState {
            seed: self.rng.get_seed(),
            stream: self.rng.get_stream(),
            word_pos: self.rng.get_word_pos(),
            carry: self.carry,
            injected: self.injected,
            deferred: self.deferred,
        }
    }

    /// Continues from `s` (written by [`Injector::export_state`]): the same bodies follow.
    pub fn import_state(&mut self, s: &InjectorState) {
        let mut rng = ChaCha8Rng::from_seed(s.seed);
        rng.set_stream(s.stream);
        rng.set_word_pos(s.word_pos);
        self.rng = rng;
        self.carry = s.carry;
        self.injected = s.injected;
        self.deferred = s.deferred;
    }

    /// Unit normal of the patch pointing into the domain.
    pub fn inward_normal(&self) -> Vec3 {
        self.inward
    }

    fn rim_distance(&self, p: &Vec3) -> f64 {
        self.rim
            .iter()
            .map(|(a, b)| {
                let ab = b - a;
                let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                (p - (a + ab * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn sample_point(&mut self) -> Vec3 {
        let total = self.tris.last().map_or(0.0, |t| t.cumulative);
        let x = self.rng.random::<f64>() * total;
        let i = self.tris.partition_point(|t| t.cumulative < x).min(self.tris.len() - 1);
        let t = self.tris[i];
        let (mut u, mut v) = (self.rng.random::<f64>(), self.rng.random::<f64>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        t.a + (t.b - t.a) * u + (t.c - t.a) * v
    }

    /// Uniform random rotation (Shoemake 1992).
    fn random_orientation(&mut self) -> Quat {
        let (u1, u2, u3): (f64, f64, f64) = (self.rng.random(), self.rng.random(), self.rng.random());
        let tau = std::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        let q = nalgebra::Quaternion::new(b * (tau * u3).cos(), a * (tau * u2).sin(), a * (tau * u2).cos(), b * (tau * u3).sin());
        Quat::from_quaternion(q)
    }

    /// The box (lo, hi) [m] that holds every body this injector can place: the patch's
    /// bounding box grown by two bounding radii and the gap (a new centre sits one bounding
    /// radius and the gap inside the patch). A body kept out of it is never overlapped by a new
    /// one.
    pub fn keep_out_box(&self) -> (Vec3, Vec3) {
        self.patch_box(2.0 * self.settings.bounding_radius + self.settings.gap)
    }

    /// The bounding box (lo, hi) [m] of the patch's triangles grown by `grow` [m] on every side.
    fn patch_box(&self, grow: f64) -> (Vec3, Vec3) {
        let grow = Vec3::repeat(grow);
        let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
        for t in &self.tris {
            for p in [t.a, t.b, t.c] {
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
        }
        (lo - grow, hi + grow)
    }

    /// The box (lo, hi) [m] that holds the centre of every body that can defer or displace a
    /// new one ([`Injector::step`]'s `occupied` test), `drift` [m] before the step: a candidate
    /// centre lies within the patch's bounding box grown by one bounding radius and the gap,
    /// a centre that is not clear of it within 2 bounding radii and the gap of it, and that
    /// centre had moved at most `drift` since; so the patch's box grown by 3 bounding radii,
    /// twice the gap and `drift`. The decomposed mode sends the bodies of the cells meeting it
    /// to the injecting rank (`coupled::decomposed`); the multi-rate engine keeps a body whose
    /// centre's path enters it (`drift` 0) on the DEM step (`coupled::multi_rate`, rule 2).
    pub fn deferral_box(&self, drift: f64) -> (Vec3, Vec3) {
        self.patch_box(3.0 * self.settings.bounding_radius + 2.0 * self.settings.gap + drift)
    }

    /// The inlet patch's name.
    pub fn patch(&self) -> &str {
        &self.settings.patch
    }

    /// Bodies to insert over a step of `dt` (s). `occupied` are the centres of existing bodies
    /// (only those near the inlet matter; passing all is correct, just slower).
    pub fn step(&mut self, dt: f64, occupied: &[Vec3]) -> Vec<NewBody> {
        let s = self.settings.clone();
        self.carry += s.mass_flow_rate * dt / s.body_mass;
        let due = self.carry.floor() as usize;
        let clearance = 2.0 * s.bounding_radius + s.gap;
        let set_back = self.inward * (s.bounding_radius + s.gap);
        let mut out: Vec<NewBody> = Vec::with_capacity(due);
        'body: for _ in 0..due {
            for _ in 0..s.attempts {
                let on_patch = self.sample_point();
                if self.rim_distance(&on_patch) < s.bounding_radius + s.gap {
                    continue;
                }
                let p = on_patch + set_back;
                let clear = |q: &Vec3| (q - p).norm_squared() >= clearance * clearance;
                if occupied.iter().all(clear) && out.iter().all(|b| clear(&b.position)) {
                    let orientation = self.random_orientation();
                    out.push(NewBody { position: p, orientation });
                    continue 'body;
                }
            }
            self.deferred += 1;
            break;
        }
        self.carry -= out.len() as f64;
        self.injected += out.len() as u64;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foam::{BoundaryPatch, FaceList};

    /// A disc of radius `r` in the plane x = 0 made of `n` triangles about its centre, facing
    /// -x (out of a domain that lies at x > 0), as an inlet patch.
    fn disc(r: f64, n: usize) -> PolyMeshData {
        let mut points = vec![Vec3::zeros()];
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            points.push(Vec3::new(0.0, r * a.cos(), r * a.sin()));
        }
        let mut faces = FaceList::new();
        for k in 0..n {
            // Ordered so the right-hand normal points to -x.
            faces.push(&[0, 1 + ((k + 1) % n) as u32, 1 + k as u32]);
        }
        let patches = vec![BoundaryPatch { name: "inlet".into(), kind: "patch".into(), start: 0, n_faces: n, in_groups: vec![] }];
        PolyMeshData { points, owner: vec![0; n], faces, neighbour: vec![], patches }
    }

    fn settings() -> InjectorSettings {
        InjectorSettings {
            patch: "inlet".into(),
            mass_flow_rate: 0.2,
            body_mass: 3000.0 * std::f64::consts::PI / 6.0 * 1e-9,
            bounding_radius: 0.5e-3,
            gap: 1e-5,
            attempts: 50,
            seed: 7,
        }
    }

    /// The injected mass follows the mass flow rate: after T the count is floor(rate T / m)
    /// (the fraction is carried, never lost), every body clears the rim and every other body,
    /// and sits one bounding radius plus the gap inside the domain.
    #[test]
    fn rate_clearance_and_placement() {
        let mesh = disc(0.017, 64);
        let s = settings();
        let mut inj = Injector::new(&mesh, s.clone()).unwrap();
        assert!((inj.inward_normal() - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        let dt = 1e-4;
        let mut all: Vec<Vec3> = Vec::new();
        for _ in 0..200 {
            // Bodies move away from the inlet between steps (4 m/s), as in a real run.
            all.iter_mut().for_each(|p| p.x += 4.0 * dt);
            let new = inj.step(dt, &all);
            all.extend(new.iter().map(|b| b.position));
        }
        let expected = (0.2 * 200.0 * dt / s.body_mass).floor() as u64;
        assert_eq!(inj.injected, expected, "deferred {}", inj.deferred);
        // The rim of the 64-gon is within 0.12% of the circle: radial clearance checked on it.
        let rim_r = 0.017 * (std::f64::consts::PI / 64.0).cos();
        for (i, p) in all.iter().enumerate() {
            assert!((p.y * p.y + p.z * p.z).sqrt() <= rim_r - s.bounding_radius);
            for q in &all[..i] {
                assert!((p - q).norm() >= 2.0 * s.bounding_radius, "overlap");
            }
        }
        // The first step's bodies sit exactly at the set-back distance.
        let mut fresh = Injector::new(&mesh, s.clone()).unwrap();
        for b in fresh.step(1e-3, &[]) {
            assert!((b.position.x - (s.bounding_radius + s.gap)).abs() < 1e-15);
            assert!((b.orientation.norm() - 1.0).abs() < 1e-12);
        }
    }

    /// Same seed, same bodies; a different seed, different bodies.
    #[test]
    fn reproducible_from_the_seed() {
        let mesh = disc(0.017, 32);
        let run = |seed| {
            let mut inj = Injector::new(&mesh, InjectorSettings { seed, ..settings() }).unwrap();
            inj.step(1e-3, &[])
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    /// Positions are uniform over the area: the fraction inside half the radius is 1/4
    /// (binomial, n = 4000 draws: 4 sigma = 0.027).
    #[test]
    fn uniform_over_the_area() {
        let mesh = disc(1.0, 256);
        let mut inj = Injector::new(&mesh, InjectorSettings { bounding_radius: 1e-6, gap: 0.0, ..settings() }).unwrap();
        let n = 4000;
        let inside = (0..n).filter(|_| inj.sample_point().norm() < 0.5).count();
        let frac = inside as f64 / n as f64;
        assert!((frac - 0.25).abs() < 0.027, "{frac}");
    }

    /// A restored injector continues the stream: the same bodies as one that never stopped.
    #[test]
    fn exported_state_continues_the_stream() {
        let mesh = disc(0.017, 32);
        let mut a = Injector::new(&mesh, settings()).unwrap();
        a.step(3.3e-4, &[]);
        let saved = a.export_state();
        let mut b = Injector::new(&mesh, InjectorSettings { seed: 99, ..settings() }).unwrap();
        b.import_state(&saved);
        assert_eq!(a.step(7.7e-4, &[]), b.step(7.7e-4, &[]));
        assert_eq!((a.carry.to_bits(), a.injected, a.deferred), (b.carry.to_bits(), b.injected, b.deferred));
    }

    #[test]
    fn bad_input_is_named() {
        let mesh = disc(0.017, 16);
        match Injector::new(&mesh, InjectorSettings { patch: "inflow".into(), ..settings() }) {
            Err(InjectionError::MissingPatch { name, available }) => assert_eq!((name.as_str(), available.as_str()), ("inflow", "inlet")),
            other => panic!("{other:?}"),
        }
        assert!(matches!(Injector::new(&mesh, InjectorSettings { bounding_radius: 0.02, ..settings() }), Err(InjectionError::TooSmall { .. })));
        assert!(matches!(Injector::new(&mesh, InjectorSettings { mass_flow_rate: f64::NAN, ..settings() }), Err(InjectionError::Invalid(_))));
    }
}
