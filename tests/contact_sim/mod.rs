//! A minimal sphere simulator for the contact tests: single spheres with isotropic inertia,
//! symplectic Euler (v += F/m dt, x += v dt; omega likewise), contacts from erodem's
//! `ContactSystem`. The real clump integrator lives in `erodem::particles`.
#![allow(dead_code)]

use erodem::contact::{BodyView, ContactParams, ContactSystem, InteractionParams, Material, MaterialTable, StepStats, WallContactEvent};
use erodem::math::{vec3, Vec3};
use erodem::mesh::WallTriangle;

/// Particle material of the case (PHYSICS.md): G = 1e8 Pa, nu = 0.25, rho = 3000 kg/m³.
pub const PARTICLE: Material = Material { shear_modulus: 1e8, poissons_ratio: 0.25, density: 3000.0 };
/// Wall material of the case: G = 2.5e10 Pa, nu = 0.32, rho = 7800 kg/m³.
pub const WALL: Material = Material { shear_modulus: 2.5e10, poissons_ratio: 0.32, density: 7800.0 };

/// A triangle with its normal from the winding.
pub fn tri(a: Vec3, b: Vec3, c: Vec3, face: u32) -> WallTriangle {
    let n = (b - a).cross(&(c - a)).normalize();
    WallTriangle { vertices: [a, b, c], normal: n, face, patch: 0 }
}

/// A square `[x0,x1] × [y0,y1]` at height z, normal +z, as two triangles of one face.
pub fn floor(x0: f64, x1: f64, y0: f64, y1: f64, z: f64, face: u32) -> Vec<WallTriangle> {
    let p = [vec3(x0, y0, z), vec3(x1, y0, z), vec3(x1, y1, z), vec3(x0, y1, z)];
    vec![tri(p[0], p[1], p[2], face), tri(p[0], p[2], p[3], face)]
}

/// Material table: class 0 particle, class 1 wall, with the given interactions.
pub fn table(pp: InteractionParams, pw: InteractionParams) -> MaterialTable {
    let mut t = MaterialTable::new(vec![PARTICLE, WALL]).expect("valid materials");
    t.set_interaction(0, 0, pp).expect("valid pp");
    t.set_interaction(0, 1, pw).expect("valid pw");
    t.set_interaction(1, 1, pw).expect("valid ww");
    t
}

/// Interaction parameters shorthand.
pub fn ip(e: f64, mu: f64, mu_r: f64) -> InteractionParams {
    InteractionParams { restitution: e, friction: mu, rolling_friction: mu_r }
}

/// Single spheres under gravity with walls.
pub struct Spheres {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub w: Vec<Vec3>,
    pub r: Vec<f64>,
    pub m: Vec<f64>,
    pub inertia: Vec<f64>,
    pub gravity: Vec3,
    pub sys: ContactSystem,
    pub f: Vec<Vec3>,
    pub t: Vec<Vec3>,
    start: Vec<u32>,
    material: Vec<u16>,
}

impl Spheres {
    /// Spheres of the particle material with radius `r` each; walls of class 1.
    pub fn new(x: Vec<Vec3>, r: Vec<f64>, walls: Vec<WallTriangle>, table: &MaterialTable) -> Self {
        Self::with_params(x, r, walls, table, ContactParams::default())
    }

    /// Same with explicit contact parameters.
    pub fn with_params(x: Vec<Vec3>, r: Vec<f64>, walls: Vec<WallTriangle>, table: &MaterialTable, params: ContactParams) -> Self {
        let n = x.len();
        let m: Vec<f64> = r.iter().map(|r| PARTICLE.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).collect();
        let inertia = m.iter().zip(&r).map(|(m, r)| 0.4 * m * r * r).collect();
        let sys = ContactSystem::new(walls, &[1], table, params).expect("valid system");
        Spheres {
            x,
            v: vec![Vec3::zeros(); n],
            w: vec![Vec3::zeros(); n],
            r,
            m,
            inertia,
            gravity: Vec3::zeros(),
            sys,
            f: vec![Vec3::zeros(); n],
            t: vec![Vec3::zeros(); n],
            start: (0..=n as u32).collect(),
            material: vec![0; n],
        }
    }

    /// Contact forces at the current state (into `self.f`, `self.t`).
    pub fn forces(&mut self, dt: f64) -> StepStats {
        for k in 0..self.x.len() {
            self.f[k] = Vec3::zeros();
            self.t[k] = Vec3::zeros();
        }
        let view = BodyView {
            position: &self.x,
            velocity: &self.v,
            angular_velocity: &self.w,
            mass: &self.m,
            material: &self.material,
            bounding_radius: &self.r,
            sphere_start: &self.start,
            sphere_position: &self.x,
            sphere_radius: &self.r,
            capsule_axis: &[],
            capsule_radius: &[],
            inverse_inertia: &[],
            rotation: &[],
            orientation: &[],
        };
        self.sys.compute(&view, dt, &mut self.f, &mut self.t).expect("consistent arrays")
    }

    /// One symplectic Euler step; returns the step's counts.
    pub fn step(&mut self, dt: f64) -> StepStats {
        let s = self.forces(dt);
        self.integrate(dt);
        s
    }

    /// The update of [`Spheres::step`] with the forces in `self.f`, `self.t`.
    pub fn integrate(&mut self, dt: f64) {
        for k in 0..self.x.len() {
            self.v[k] += (self.f[k] / self.m[k] + self.gravity) * dt;
            self.w[k] += self.t[k] / self.inertia[k] * dt;
            self.x[k] += self.v[k] * dt;
        }
    }

    /// Renumbers the bodies as `ContactSystem::remap_bodies` is told (`new_index[old]`: the new
    /// slot, `None` drops the body) and puts `added` bodies (slot, centre [m], velocity [m/s],
    /// radius [m]) into the remaining slots: the slots of the kept and added bodies must be
    /// exactly 0..(kept + added). Without renumbering (`new_index` the identity, bodies only
    /// appended) the contact system is not told: it finds the new bodies by their count.
    pub fn rearrange(&mut self, new_index: &[Option<u32>], added: &[(usize, Vec3, Vec3, f64)]) {
        let n = new_index.iter().flatten().count() + added.len();
        let mut slot: Vec<Option<usize>> = vec![None; n];
        for (old, k) in new_index.iter().enumerate() {
            if let Some(k) = k {
                slot[*k as usize] = Some(old);
            }
        }
        let add: std::collections::HashMap<usize, (Vec3, Vec3, f64)> = added.iter().map(|&(k, x, v, r)| (k, (x, v, r))).collect();
        let (mut x, mut v, mut w, mut r) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (k, s) in slot.iter().enumerate() {
            match s {
                Some(o) => {
                    x.push(self.x[*o]);
                    v.push(self.v[*o]);
                    w.push(self.w[*o]);
                    r.push(self.r[*o]);
                }
                None => {
                    let (xa, va, ra) = add[&k];
                    x.push(xa);
                    v.push(va);
                    w.push(Vec3::zeros());
                    r.push(ra);
                }
            }
        }
        self.m = r.iter().map(|r| PARTICLE.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).collect();
        self.inertia = self.m.iter().zip(&r).map(|(m, r)| 0.4 * m * r * r).collect();
        (self.x, self.v, self.w, self.r) = (x, v, w, r);
        self.f = vec![Vec3::zeros(); n];
        self.t = vec![Vec3::zeros(); n];
        self.start = (0..=n as u32).collect();
        self.material = vec![0; n];
        // Bodies only appended (the injection of the DEM engine): no renumbering to tell.
        let identity = new_index.len() == self.x.len() - added.len() && new_index.iter().enumerate().all(|(i, k)| *k == Some(i as u32));
        if !identity {
            self.sys.remap_bodies(new_index);
        }
    }

    /// Wall contacts of the last step.
    pub fn events(&self) -> &[WallContactEvent] {
        self.sys.wall_events()
    }

    /// Kinetic energy, translational + rotational [J].
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.x.len())
            .map(|k| 0.5 * self.m[k] * self.v[k].norm_squared() + 0.5 * self.inertia[k] * self.w[k].norm_squared())
            .sum()
    }
}

/// Effective E* of particle against wall [Pa].
pub fn e_star_pw() -> f64 {
    erodem::contact::material::effective_youngs_modulus(&PARTICLE, &WALL)
}
