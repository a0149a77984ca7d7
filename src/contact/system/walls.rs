//! The wall contacts of one body per step (`ContactSystem::body_walls`): its candidate
//! triangles, its sub-spheres' touches by the dedup rule, the history handed over, forces with
//! the damping of its group, and erosion events; with its gap bound (`pair_gaps`).

use super::*;

impl ContactSystem {
    /// The wall contacts of body `i`; `gap`: its gap bound (`pair_gaps`), tested before and
    /// renewed after its sub-spheres are (clumps only).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn body_walls(&self, b: &BodyView, i: usize, dt: f64, cursor: &mut usize, out: &mut WallChunk, gap: Option<&mut WallGap>) {
        let all_cands = self.wall_lists.of(i);
        let xi = b.position[i];
        let (vi, wi) = (b.velocity[i], b.angular_velocity[i]);
        let s = b.spheres(i);
        let rb = b.bounding_radius[i];
        // No sub-sphere can reach a wall while the body's motion since its gap bound stays
        // below it (`pair_gaps`). The bound also covers the triangles outside its list, by
        // their distance from its build position (`wall_list_cut`); without a build position
        // (NaN) no bound is kept.
        let cap = 0.5 * self.params.skin - self.built_at.get(i).map_or(f64::NAN, |p| (xi - p).norm());
        let orient = gap.filter(|_| s.len() > 1 && cap.is_finite()).map(|g| (g, &b.orientation[i]));
        if let Some((g, q)) = &orient {
            if g.holds(&xi, q, rb) {
                out.skipped += 1;
                return;
            }
        }
        out.tested += 1;
        let track = orient.is_some();
        let mut lower = cap;
        let renew = |g: Option<(&mut WallGap, &crate::math::Quat)>, lower: f64| {
            if let Some((g, q)) = g {
                g.store(&xi, q, rb, lower);
            }
        };
        let WallChunk { events, hist, sums, scratch, pending, .. } = out;
        // Multi-sphere bodies: keep only the triangles within the bounding sphere now, so the
        // sub-spheres of a clump near (but not at) a wall cost one test per triangle, not 143.
        // Initialised only on that path: a single sphere (the dense decks) does not clear it.
        let mut near: [u32; WALL_NEAR_CAP];
        let cands: &[u32] = if s.len() > 1 && all_cands.len() <= WALL_NEAR_CAP {
            near = [0u32; WALL_NEAR_CAP];
            let mut n_near = 0;
            for &t in all_cands {
                let (q, _) = closest_point_on_triangle(&xi, &self.wall.triangles[t as usize].vertices);
                let d2 = (q - xi).norm_squared();
                if d2 < rb * rb {
                    near[n_near] = t;
                    n_near += 1;
                } else if track {
                    // Every sub-sphere lies within rb of the centre.
                    lower = lower.min(d2.sqrt() - rb);
                }
            }
            &near[..n_near]
        } else {
            all_cands
        };
        if cands.is_empty() {
            renew(orient, lower);
            return;
        }
        pending.clear();
        let (mut body_force, mut body_torque) = (Vec3::zeros(), Vec3::zeros());
        for a in s.clone() {
            let local = (a - s.start) as u32;
            sphere_wall_touches(&self.wall, cands, &b.sphere_position[a], b.sphere_radius[a], scratch);
            if scratch.is_empty() {
                if track {
                    lower = lower.min(sphere_wall_gap(&self.wall, cands, &b.sphere_position[a], b.sphere_radius[a]));
                }
                continue;
            }
            // Old contacts of this sphere; each may hand its history over once.
            let lo = WallKey { body: i as u32, sphere: local, feature: 0 };
            let hi = WallKey { body: i as u32, sphere: local, feature: u32::MAX };
            let old = self.wall_history.range_from(cursor, &lo, &hi);
            let mut claimed = [false; 8];
            let (old_start, old_len) = (old.start, old.len().min(8));
            // First pass: exact feature matches claim their old contact. At most 8 touches keep
            // their history (more than 8 walls on one sphere is not a real configuration).
            let mut disp_of: [Option<Vec3>; 8] = [None; 8];
            scratch.truncate(8);
            let mut n_claimed = 0;
            for (t, touch) in scratch.iter().enumerate() {
                for (k, claim) in claimed.iter_mut().enumerate().take(old_len) {
                    let (key, mem) = self.wall_history.at(old_start + k);
                    if key.feature == touch.feature {
                        *claim = true;
                        disp_of[t] = Some(mem.displacement);
                        n_claimed += 1;
                    }
                }
            }
            // Second pass: a new feature inherits from the unclaimed old contact of closest normal
            // (features are distinct on both sides, so with every old contact claimed there is
            // nothing left to inherit and the pass is skipped).
            if n_claimed < old_len {
                for (t, touch) in scratch.iter().enumerate() {
                    if disp_of[t].is_some() {
                        continue;
                    }
                    let mut best: Option<(usize, f64)> = None;
                    for (k, &taken) in claimed.iter().enumerate().take(old_len) {
                        let (_, mem) = self.wall_history.at(old_start + k);
                        let cos = mem.normal.dot(&touch.normal);
                        if !taken && cos > self.params.handover_cos && best.is_none_or(|(_, c)| cos > c) {
                            best = Some((k, cos));
                        }
                    }
                    if let Some((k, _)) = best {
                        claimed[k] = true;
                        disp_of[t] = Some(rotate_into_tangent_plane(self.wall_history.at(old_start + k).1.displacement, &touch.normal));
                    }
                }
            }
            for (t, touch) in scratch.iter().enumerate() {
                pending.push(PendingWall { sphere: a as u32, local, touch: *touch, disp: disp_of[t], stiffness: 0.0 });
            }
        }
        renew(orient, if pending.is_empty() { lower } else { f64::NEG_INFINITY });
        if pending.is_empty() {
            return;
        }
        // Second pass, in the same (body, sphere) order: forces with the damping of the body's
        // group of wall contacts (`group_damping`). A body's wall touches can be of several
        // wall materials: each counts with its own E*.
        let coeff = |p: &PendingWall| self.coeff(b.material[i], self.wall_class[p.touch.triangle as usize]);
        // A single sphere at its centre has its arms along the normals: no rotational term.
        let centred = s.len() == 1 && b.sphere_position[s.start] == xi;
        let group = (self.params.clump_damping == ClumpDamping::Group && pending.len() > 1).then(|| {
            let mut g = StiffnessGroup::new(xi);
            for p in pending.iter_mut() {
                p.stiffness = 2.0 * coeff(p).e_star * (b.sphere_radius[p.sphere as usize] * p.touch.overlap).sqrt();
                g.add(&p.touch.point, &p.touch.normal, p.stiffness);
            }
            g
        });
        let first_hist = hist.len();
        for p in pending.iter() {
            let (touch, a) = (&p.touch, p.sphere as usize);
            let tri = &self.wall.triangles[touch.triangle as usize];
            let c = coeff(p);
            let m_star = match (&group, self.params.clump_damping) {
                (_, ClumpDamping::PerSphere) => b.mass[i],
                (None, _) if centred => b.mass[i],
                (None, _) => 1.0 / (1.0 / b.mass[i] + b.rotational_inverse_mass(i, &touch.point, &touch.normal)),
                (Some(g), _) => {
                    let (k, centre) = g.along(&touch.normal);
                    let rot = if centred { 0.0 } else { b.rotational_inverse_mass(i, &centre, &touch.normal) };
                    damping_mass(1.0 / b.mass[i] + rot, p.stiffness, k)
                }
            };
            let arm = touch.point - xi;
            let v_rel = vi + wi.cross(&arm);
            let mut disp = p.disp.unwrap_or_else(Vec3::zeros);
            let k: KernelOutput = hertz_mindlin(
                c,
                &KernelInput {
                    normal: touch.normal,
                    overlap: touch.overlap,
                    r_star: b.sphere_radius[a],
                    m_star,
                    relative_velocity: v_rel,
                    relative_omega: wi,
                    rolling_omega_eps: self.params.rolling_omega_eps,
                    dt,
                },
                &mut disp,
            );
            body_force += k.force;
            body_torque += arm.cross(&k.force) + k.rolling_torque_per_arm * arm.norm();
            hist.push((WallKey { body: i as u32, sphere: p.local, feature: touch.feature }, WallMemory { displacement: disp, normal: touch.normal }));
            events.push(WallContactEvent {
                body: i as u32,
                sphere: p.local,
                triangle: touch.triangle,
                face: tri.face,
                patch: tri.patch,
                point: touch.point,
                normal: touch.normal,
                overlap: touch.overlap,
                normal_force: k.normal_force,
                tangential_force: k.tangential_force,
                normal_velocity: k.normal_velocity,
                tangential_velocity: k.tangential_velocity,
                new_contact: p.disp.is_none(),
            });
        }
        // Keys in (sphere, feature) order, so the table stays sorted (spheres come in order,
        // the features of one sphere in the order the dedup found them).
        if pending.len() > 1 {
            hist[first_hist..].sort_unstable_by_key(|e| e.0);
        }
        sums.push((i as u32, body_force, body_torque));
    }
}
