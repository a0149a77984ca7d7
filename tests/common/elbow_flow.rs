//! A solved elbow flow for the coupled-engine tests: the coarse elbow after simpleFoam
//! iterations from rest, its cell fields flat as over the C ABI, and demProperties helpers.

use std::path::Path;

use erodem::coupling::sampling::{FluidFields, FluidFieldsInput};
use erodem::coupled::{CoupledDem, FluidState};
use erodem::math::Vec3;
use erodem::mesh::Mesh;

/// Cylinders of 1 mm, L/d 2 (143 spheres), rho 3000; bodies leave through `outlet`.
pub const SHAPE: &str = "particles { shape cylinder; diameter 1e-3; aspectRatio 2; density 3000; }\noutlets (outlet);\n";

/// The cell fields of a solved elbow, flat as over the C ABI.
pub struct Flow {
    pub u: Vec<f64>,
    pub p: Vec<f64>,
    pub grad_p: Vec<f64>,
    pub curl_u: Vec<f64>,
    pub dudt: Vec<f64>,
    pub alpha: Vec<f64>,
    pub n: usize,
}

impl Flow {
    pub fn state(&self, time: f64, dt: f64) -> FluidState<'_> {
        FluidState {
            time,
            dt,
            n_cells: self.n,
            u: &self.u,
            p: &self.p,
            grad_p: &self.grad_p,
            curl_u: &self.curl_u,
            dudt: &self.dudt,
            alpha: &self.alpha,
            rho: 998.2,
            nu: 1.003e-3 / 998.2,
        }
    }

    pub fn cell_velocities(&self) -> Vec<Vec3> {
        self.u.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect()
    }
}

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

/// The coarse elbow with `iterations` simpleFoam iterations from rest at 4 m/s, and its fields
/// (grad p and curl U from OpenFOAM's postProcess; DU/Dt = (U.grad)U of the steady field from
/// the least-squares gradients of `coupling::sampling`).
pub fn solved_elbow(foam: &super::OpenFoam, iterations: u32) -> (tempfile::TempDir, Flow) {
    let case = foam.elbow("coarse");
    let dir = case.path();
    super::copy_tree(&dir.join("0.orig"), &dir.join("0"));
    let control = dir.join("system/controlDict");
    let mut text = std::fs::read_to_string(&control).unwrap();
    text.push_str(&format!("\nendTime {iterations};\nwriteInterval {iterations};\n"));
    std::fs::write(&control, text).unwrap();
    foam.run(dir, "simpleFoam", &[]);
    foam.run(dir, "postProcess", &["-funcs", "(grad(p) vorticity)", "-latestTime"]);
    let t = dir.join(iterations.to_string());
    let mesh = Mesh::read(dir).unwrap();
    let n = mesh.n_cells();
    let vector = |name: &str| flat(&erodem::foam::read_vol_vector_field(&t.join(name)).unwrap().internal.values(n).unwrap());
    let u = vector("U");
    let p = erodem::foam::read_vol_scalar_field(&t.join("p")).unwrap().internal.values(n).unwrap();
    let grad_p = vector("grad(p)");
    let curl_u = vector("vorticity");
    let zeros = vec![0.0; 3 * n];
    let ones = vec![1.0; n];
    let mut fields = FluidFields::new(&mesh).unwrap();
    fields.update(&FluidFieldsInput { u: &u, p: &p, grad_p: &grad_p, curl_u: &curl_u, du_dt: &zeros, alpha: &ones }).unwrap();
    let dudt: Vec<f64> = (0..n)
        .flat_map(|c| {
            let uc = Vec3::new(u[3 * c], u[3 * c + 1], u[3 * c + 2]);
            (0..3).map(move |k| (c, k, uc))
        })
        .map(|(c, k, uc)| uc.dot(&fields.u.gradient(c, k)))
        .collect();
    (case, Flow { u, p, grad_p, curl_u, dudt, alpha: ones, n })
}

/// Writes `constant/demProperties` with `engine dem;` and `body`.
pub fn write_dem_properties(case: &Path, body: &str) {
    let text = format!("FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}\nengine dem;\n{body}");
    std::fs::write(case.join("constant/demProperties"), text).unwrap();
}

/// The engine of `case` (panics with its message).
pub fn engine(case: &Path, n: usize) -> CoupledDem {
    CoupledDem::new(case, n).unwrap_or_else(|e| panic!("{e}"))
}

/// Clumps in the bend at bend angles 30°..60°, 13 mm off the centreline towards the outer wall
/// (2.9 mm from it), flying outwards at 5 m/s and along the bend at 3 m/s.
pub fn bend_particles() -> String {
    let r_bend = 4.0 * 0.034;
    let mut s = String::from("initialParticles\n(\n");
    for (k, deg) in (30..=60).step_by(5).enumerate() {
        let th = (deg as f64).to_radians();
        let (out, along) = ([th.sin(), 0.0, -th.cos()], [th.cos(), 0.0, th.sin()]);
        let centre = [r_bend * th.sin(), 0.0, r_bend - r_bend * th.cos()];
        let y = if k % 2 == 0 { 0.003 } else { -0.003 };
        let p: Vec<f64> = (0..3).map(|i| centre[i] + 0.013 * out[i]).collect();
        let v: Vec<f64> = (0..3).map(|i| 5.0 * out[i] + 3.0 * along[i]).collect();
        s.push_str(&format!("    {{ position ({} {y} {}); velocity ({} 0 {}); axis (0 1 0); }}\n", p[0], p[2], v[0], v[2]));
    }
    s.push_str(");\n");
    s
}

/// Sum and finiteness of the `bend` values of an erosion field file.
pub fn bend_values(path: &Path) -> Vec<f64> {
    let f = erodem::foam::read_field::<f64>(path).unwrap();
    let bend = f.patch("bend").expect("bend patch entry");
    match bend.value.as_ref().expect("bend value") {
        erodem::foam::FieldData::Nonuniform(v) => v.clone(),
        erodem::foam::FieldData::Uniform(v) => vec![*v],
    }
}

/// The coarse elbow prepared for a short coupled run with the clumps of [`bend_particles`]:
/// 30 simpleFoam iterations from rest as the initial field, the pimple switch files to 0.001 s
/// written every 0.0005 s, and demProperties with 20 sub-steps, forces at every sub-step and
/// the divided void fraction (shared by the demPimpleFoam and the Rust-fluid runs).
pub fn bend_case(foam: &super::OpenFoam) -> tempfile::TempDir {
    let case = foam.elbow("coarse");
    let dir = case.path();
    super::copy_tree(&dir.join("0.orig"), &dir.join("0"));
    super::write_switch(dir, "simple 30");
    foam.run(dir, "simpleFoam", &[]);
    for f in ["U", "p", "k", "epsilon", "nut"] {
        std::fs::copy(dir.join("30").join(f), dir.join("0").join(f)).unwrap();
    }
    std::fs::remove_dir_all(dir.join("30")).unwrap();
    super::write_switch(dir, "pimple 0.001");
    let control = dir.join("system/controlDict");
    let text = std::fs::read_to_string(&control).unwrap().replace("writeInterval   0.001;", "writeInterval   0.0005;");
    std::fs::write(&control, text).unwrap();
    write_dem_properties(dir, &format!("coupling {{ subSteps 20; forceUpdate subStep; voidFraction divided; }}\n{SHAPE}{}", bend_particles()));
    case
}
