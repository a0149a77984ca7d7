//! `coupling::smoothing`: the conservative diffusion of the solid volume behind
//! `coupling { voidFractionSmoothing L; }`, against closed forms on box meshes.
//!
//! References: explicit Euler diffusion on a uniform lattice moves a fraction r = τ/h² of a
//! cell's content to each face neighbour per pseudo-step, so (as long as nothing reaches a
//! boundary: the support grows by one cell per step) the solid volume, its centre and its
//! variance per axis are exactly Σ s, x_0 and Σ_k 2 r h² = 2 n τ = L² (the module's choice of
//! n τ = L²/2). For many steps the kernel tends to the Gaussian of standard deviation L
//! (central limit theorem).

use erodem::coupling::smoothing::VoidFractionSmoother;
use erodem::math::Vec3;
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;

fn mesh(n: [usize; 3], h: f64) -> Mesh {
    let max = Vec3::new(n[0] as f64 * h, n[1] as f64 * h, n[2] as f64 * h);
    Mesh::new(box_mesh(Vec3::zeros(), max, n, "wall")).expect("box mesh")
}

/// Solid volume, centre and variance per axis of a cell distribution.
fn moments(mesh: &Mesh, s: &[f64]) -> (f64, Vec3, Vec3) {
    let total: f64 = s.iter().sum();
    let c = mesh.cell_centres();
    let mean = s.iter().zip(c).fold(Vec3::zeros(), |a, (w, x)| a + x * *w) / total;
    let var = s.iter().zip(c).fold(Vec3::zeros(), |a, (w, x)| {
        let d = x - mean;
        a + d.component_mul(&d) * *w
    }) / total;
    (total, mean, var)
}

#[test]
fn point_source_in_3d_keeps_its_volume_and_spreads_to_variance_l_squared() {
    let h = 1e-3;
    // L = 1.5 h: tau_max = h²/12, n = ceil(L²/(2 tau_max)) = 14 steps: the support stays
    // 14 cells around the source, inside the 31-cell box.
    let (n, l) = (31usize, 1.5e-3);
    let m = mesh([n, n, n], h);
    let centre = 15 + n * (15 + n * 15);
    let mut s = vec![0.0; m.n_cells()];
    s[centre] = 1.57e-9; // one Ar 2 clump of 1 mm (m³)
    let (v0, x0, _) = moments(&m, &s);
    let mut smoother = VoidFractionSmoother::new(&m, l);
    assert_eq!(smoother.sweeps(), 14);
    smoother.smooth_solid_volume(&mut s);
    let (v1, x1, var) = moments(&m, &s);
    println!("3-D: volume {v0:e} -> {v1:e} (rel {:.1e}), centre shift {:.1e} m, variance / L² {:?}", (v1 - v0).abs() / v0, (x1 - x0).norm(), var / (l * l));
    // Round-off: 14 sweeps of ~90k face updates, each exact in pairs; 1e-13 relative.
    assert!((v1 - v0).abs() <= 1e-13 * v0, "volume {v0} -> {v1}");
    assert!((x1 - x0).norm() <= 1e-12 * h, "centre moved by {}", (x1 - x0).norm());
    for k in 0..3 {
        assert!((var[k] / (l * l) - 1.0).abs() < 1e-10, "variance along axis {k}: {} against L² = {}", var[k], l * l);
    }
    // The maximum principle: nothing negative, nothing above the source's fraction.
    assert!(s.iter().all(|&x| x >= 0.0 && x <= 1.57e-9));
}

#[test]
fn point_source_in_1d_tends_to_the_gaussian_of_standard_deviation_l() {
    // A row of cells (one cell thick): tau_max = h²/4; L = 8 h needs n = 128 steps (129 when
    // the ratio rounds up by an ulp); the box has 301 cells, so the support stays inside.
    let (h, l) = (1e-3, 8e-3);
    let n = 301usize;
    let m = mesh([n, 1, 1], h);
    let mut s = vec![0.0; n];
    s[150] = 1.0;
    let mut smoother = VoidFractionSmoother::new(&m, l);
    assert!((128..=129).contains(&smoother.sweeps()), "{} sweeps", smoother.sweeps());
    smoother.smooth_solid_volume(&mut s);
    let (v, x, var) = moments(&m, &s);
    assert!((v - 1.0).abs() < 1e-13);
    assert!((x[0] - 150.5 * h).abs() < 1e-12 * h);
    assert!((var[0] / (l * l) - 1.0).abs() < 1e-10, "variance {} against L² {}", var[0], l * l);
    // Shape: the kernel is a binomial-like distribution (r = 1/4 per side per step); its
    // departure from the Gaussian is O(1/n) of the peak (Edgeworth correction with the
    // kurtosis of one step), measured 0.1 %: 1 % allowed.
    let peak = h / ((2.0 * std::f64::consts::PI).sqrt() * l);
    let mut worst: f64 = 0.0;
    for (i, &si) in s.iter().enumerate() {
        let d = (i as f64 - 150.0) * h;
        let g = peak * (-d * d / (2.0 * l * l)).exp();
        worst = worst.max((si - g).abs() / peak);
    }
    println!("1-D: largest departure from the Gaussian {:.2e} of its peak", worst);
    assert!(worst < 0.01, "largest departure {worst}");
}

#[test]
fn a_source_at_a_wall_of_a_warped_mesh_stays_in_the_mesh() {
    // Non-uniform cells (the points moved) and a source in a corner cell: no flux crosses a
    // boundary face, so the whole volume stays, and the fractions stay within [0, max].
    let h = 1e-3;
    let mut data = box_mesh(Vec3::zeros(), Vec3::new(12.0 * h, 10.0 * h, 8.0 * h), [12, 10, 8], "wall");
    for p in data.points.iter_mut() {
        let (x, y, z) = (p[0], p[1], p[2]);
        p[0] = x + 0.2 * h * (y / h).sin() * (z / (8.0 * h));
        p[1] = y * (1.0 + 0.3 * x / (12.0 * h));
    }
    let m = Mesh::new(data).expect("warped mesh");
    let mut s = vec![0.0; m.n_cells()];
    s[0] = 0.4 * m.cell_volumes()[0];
    s[37] = 0.2 * m.cell_volumes()[37];
    let v0: f64 = s.iter().sum();
    let max_eps = s.iter().zip(m.cell_volumes()).map(|(s, v)| s / v).fold(0.0, f64::max);
    let mut smoother = VoidFractionSmoother::new(&m, 3e-3);
    smoother.smooth_solid_volume(&mut s);
    let v1: f64 = s.iter().sum();
    println!("warped: {} sweeps, volume rel. change {:.1e}", smoother.sweeps(), (v1 - v0).abs() / v0);
    assert!((v1 - v0).abs() <= 1e-13 * v0);
    for (c, (s, v)) in s.iter().zip(m.cell_volumes()).enumerate() {
        let eps = s / v;
        assert!(eps >= -1e-18 && eps <= max_eps * (1.0 + 1e-12), "cell {c}: fraction {eps} outside [0, {max_eps}]");
    }
    // Spread: the source cell keeps far less than it had.
    assert!(s[0] < 0.2 * 0.4 * m.cell_volumes()[0]);
}

#[test]
fn no_solid_stays_exactly_no_solid() {
    let m = mesh([5, 4, 3], 1e-3);
    let mut s = vec![0.0; m.n_cells()];
    VoidFractionSmoother::new(&m, 2e-3).smooth_solid_volume(&mut s);
    assert!(s.iter().all(|&x| x == 0.0));
}
