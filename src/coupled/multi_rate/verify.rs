//! The brute-force test of the multi-rate claim (`MultiRate::set_verify`, for tests): after
//! every DEM step, each free body's exact state at that time (one Verlet step of the elapsed
//! length from its start state, as a wake would make it) is tested sub-sphere by sub-sphere
//! against every sub-sphere of the step pipeline's bodies and every wall triangle near it; and
//! the rule's own geometry is checked on the way: the body is at its path point, and every
//! sub-sphere lies inside its grown cover ball.

use super::{rb_of, MultiRate, MARGIN};
use crate::dem::DemWorld;
use crate::math::Vec3;
use crate::particles::{integrator, BodySet};

impl MultiRate {
    /// The brute-force test (see [`Self::set_verify`]) after DEM step `k` of the window; each
    /// free body found overlapping something, off its path or outside its cover counts one in
    /// [`Self::violations`].
    pub fn check(&mut self, world: &DemWorld, k: usize) {
        let Some(free) = &self.window.free else { return };
        if !self.verify {
            return;
        }
        let h = self.window.dt * (k + 1) as f64;
        let mesh = world.contacts.wall_mesh();
        let walls = self.walls.as_ref().expect("built by begin");
        let mut state = free.bodies.clone();
        integrator::kick_drift(&mut state, 0.5 * h, h);
        let w = &world.bodies;
        for i in (0..free.len()).filter(|&i| !self.window.woken[i]) {
            let p = &self.window.paths[i];
            let x = state.position[i];
            let spheres = sub_spheres(world, &state, i);
            // The rule's geometry: the path point, and the grown cover balls.
            let off_path = (x - p.at(h)).norm() > MARGIN;
            let balls = &self.window.balls[self.window.start[i] as usize..self.window.start[i + 1] as usize];
            let chord = self.window.spins[i].chord(h);
            let group = &self.covers[state.template[i] as usize].group;
            let outside = spheres.iter().zip(group).any(|((c, r), &g)| {
                let b = &balls[g as usize];
                (c - p.at(h) - b.offset).norm() + r > b.radius + b.arm * chord + MARGIN
            });
            // Walls: the bounding sphere first, then each sub-sphere.
            let hits_wall = walls.ball_clear(mesh, &x, p.rb, u32::MAX) != Some(true) && spheres.iter().any(|(c, r)| walls.ball_clear(mesh, c, *r, u32::MAX) != Some(true));
            let hits_body = (0..w.len()).any(|j| {
                if (w.position[j] - x).norm() > rb_of(world, j) + p.rb {
                    return false;
                }
                let other = sub_spheres(world, w, j);
                spheres.iter().any(|(a, ra)| other.iter().any(|(b, rb)| (a - b).norm() <= ra + rb))
            });
            if off_path || outside || hits_wall || hits_body {
                self.violations += 1;
            }
        }
    }
}

/// The world centres and radii of body `i`'s sub-spheres in `b` (templates of `world`).
fn sub_spheres(world: &DemWorld, b: &BodySet, i: usize) -> Vec<(Vec3, f64)> {
    let clump = &world.templates[b.template[i] as usize].clump;
    let r = b.orientation[i].to_rotation_matrix();
    clump.centres.iter().zip(&clump.radii).map(|(c, &rad)| (b.position[i] + r * c, rad)).collect()
}
