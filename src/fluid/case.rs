//! [`FluidCase`]: a case on disk, its fields read from the start time folder, the run loop and
//! the time folders written for OpenFOAM (`U`, `p`, `phi`).

use std::path::{Path, PathBuf};

use super::bc::{BoundaryField, FaceKind};
use super::piso::{FluidSolver, StepReport};
use super::settings::FluidSettings;
use super::turbulence::RealizableKE;
use super::FluidError;
use crate::foam::{read_vol_scalar_field, read_vol_vector_field, Field, FieldData, ScalarField, VectorField};
use crate::math::Vec3;
use crate::mesh::Mesh;

/// A case run by the Rust fluid solver.
pub struct FluidCase {
    /// The case folder.
    pub dir: PathBuf,
    /// The solver, holding the state.
    pub solver: FluidSolver,
    u_file: VectorField,
    p_file: ScalarField,
    /// k, epsilon, nut files of a turbulent case.
    turb_files: Option<[ScalarField; 3]>,
}

/// Patch types accepted per field.
const U_TYPES: &[&str] = &["fixedValue", "zeroGradient", "noSlip", "inletOutlet"];
const P_TYPES: &[&str] = &["fixedValue", "zeroGradient"];
const K_TYPES: &[&str] = &[
    "fixedValue",
    "zeroGradient",
    "inletOutlet",
    "kqRWallFunction",
    "turbulentIntensityKineticEnergyInlet",
];
const EPS_TYPES: &[&str] = &[
    "fixedValue",
    "zeroGradient",
    "inletOutlet",
    "epsilonWallFunction",
    "turbulentMixingLengthDissipationRateInlet",
];
const NUT_TYPES: &[&str] = &["calculated", "nutkWallFunction", "fixedValue", "zeroGradient"];

/// A copy of `file` whose boundary lists every patch of the mesh by name (patterns resolved)
/// with the current face values `values` (boundary faces, `[f − n_internal]`).
fn with_values<T: crate::foam::FieldValue + Copy>(
    file: &Field<T>,
    mesh: &Mesh,
    internal: Vec<T>,
    values: &[T],
    time: &str,
) -> Field<T> {
    let mut out = file.clone();
    out.internal = FieldData::Nonuniform(internal);
    out.header.location = Some(time.to_string());
    let ni = mesh.n_internal_faces();
    out.boundary = Vec::new();
    for patch in mesh.patches() {
        match file.patch(&patch.name) {
            Some(e) if patch.kind != "empty" && e.kind != "empty" => {
                let mut pf = e.clone();
                pf.name = patch.name.clone();
                pf.is_pattern = false;
                let has_value = !matches!(e.kind.as_str(), "zeroGradient" | "noSlip" | "kqRWallFunction_novalue");
                pf.value = has_value.then(|| FieldData::Nonuniform(values[patch.start - ni..patch.start - ni + patch.n_faces].to_vec()));
                out.boundary.push(pf);
            }
            _ => {
                out.add_patch(&patch.name, "empty", None);
            }
        }
    }
    out
}

/// OpenFOAM's name for time `t` with `precision` significant digits (`0.5`, `1e-05`).
pub fn time_name(t: f64, precision: usize) -> String {
    let rounded: f64 = format!("{:.*e}", precision.saturating_sub(1), t).parse().unwrap_or(t);
    if rounded != 0.0 && (rounded.abs() < 1e-4 || rounded.abs() >= 10f64.powi(precision as i32)) {
        let s = format!("{rounded:e}");
        // OpenFOAM writes two-digit exponents: 1e-05.
        match s.split_once('e') {
            Some((m, e)) => {
                let (sign, digits) = if let Some(d) = e.strip_prefix('-') {
                    ("-", d)
                } else {
                    ("+", e)
                };
                format!("{m}e{sign}{digits:0>2}")
            }
            None => s,
        }
    } else {
        format!("{rounded}")
    }
}

impl FluidCase {
    /// Reads the mesh, the settings and `U`, `p` of the start time of the case in `dir`.
    pub fn read(dir: &Path) -> Result<Self, FluidError> {
        let settings = FluidSettings::read(dir)?;
        let mesh = Mesh::read(dir)?;
        let tdir = dir.join(time_name(settings.start_time, settings.time_precision));
        let tdir = if tdir.is_dir() { tdir } else { dir.join("0") };
        let (u_path, p_path) = (tdir.join("U"), tdir.join("p"));
        let u_file = read_vol_vector_field(&u_path)?;
        let p_file = read_vol_scalar_field(&p_path)?;
        let n = mesh.n_cells();
        let size_err = |path: &Path, m: String| FluidError::Case {
            file: path.display().to_string(),
            message: format!("internalField: {m}"),
        };
        let u = u_file.internal.values(n).map_err(|m| size_err(&u_path, m))?;
        let p = p_file.internal.values(n).map_err(|m| size_err(&p_path, m))?;
        let u_bc = BoundaryField::from_field(&mesh, &u_file, &u_path.display().to_string(), Some(Vec3::zeros()), U_TYPES)?;
        let p_bc = BoundaryField::from_field(&mesh, &p_file, &p_path.display().to_string(), None, P_TYPES)?;
        let turb = settings.turbulence.clone();
        let mut turb_files = None;
        let mut model = None;
        if let Some(ts) = turb {
            let read = |name: &str, types: &[&str]| -> Result<(ScalarField, Vec<f64>, BoundaryField<f64>), FluidError> {
                let path = tdir.join(name);
                let file = read_vol_scalar_field(&path)?;
                let cells = file.internal.values(n).map_err(|m| size_err(&path, m))?;
                let bc = BoundaryField::from_field(&mesh, &file, &path.display().to_string(), None, types)?;
                Ok((file, cells, bc))
            };
            let (kf, k, k_bc) = read("k", K_TYPES)?;
            let (ef, eps, eps_bc) = read("epsilon", EPS_TYPES)?;
            let (nf, _, nut_bc) = read("nut", NUT_TYPES)?;
            let geo = super::fv::FvGeometry::new(&mesh, settings.sn_grad);
            model = Some(RealizableKE::new(
                &mesh,
                &geo,
                k,
                k_bc,
                eps,
                eps_bc,
                nut_bc,
                ts.coeffs,
                (ts.k_solver, ts.eps_solver),
                ts.bounded,
            ));
            turb_files = Some([kf, ef, nf]);
        }
        let mut solver = FluidSolver::new(mesh, settings, u, u_bc, p, p_bc)?;
        if let Some(m) = model {
            solver.set_turbulence(m);
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            solver,
            u_file,
            p_file,
            turb_files,
        })
    }

    /// Runs from the start time to `endTime`, writing at the write times; calls `log` after
    /// every step. Returns the number of steps.
    pub fn run(&mut self, mut log: impl FnMut(&StepReport)) -> Result<usize, FluidError> {
        let st = self.solver.settings.clone();
        let n_steps = ((st.end_time - st.start_time) / st.dt - 1e-9).ceil().max(0.0) as usize;
        let mut next_write = st.write_every_seconds.map(|s| st.start_time + s);
        for k in 1..=n_steps {
            let r = self.solver.step()?;
            log(&r);
            let write_now = match (st.write_every_steps, next_write) {
                (Some(every), _) => k % every == 0,
                (None, Some(t)) => self.solver.time >= t - 1e-9 * st.dt,
                _ => false,
            } || k == n_steps;
            if write_now {
                if let (Some(t), Some(every)) = (next_write, st.write_every_seconds) {
                    if self.solver.time >= t - 1e-9 * st.dt {
                        next_write = Some(t + every);
                    }
                }
                self.write()?;
            }
        }
        Ok(n_steps)
    }

    /// The current time folder's name.
    pub fn time_name(&self) -> String {
        time_name(self.solver.time, self.solver.settings.time_precision)
    }

    /// Writes `U`, `p` and `phi` of the current time into `<case>/<time>/`; patch entries are
    /// those of the start files, the values of fixed patches the current ones.
    pub fn write(&self) -> Result<PathBuf, FluidError> {
        let dir = self.dir.join(self.time_name());
        std::fs::create_dir_all(&dir).map_err(|e| crate::foam::FoamError::io("create", &dir, e))?;
        let s = &self.solver;
        let t = self.time_name();
        with_values(&self.u_file, &s.mesh, s.u.clone(), &s.u_bc.values, &t).write(&dir.join("U"))?;
        with_values(&self.p_file, &s.mesh, s.p.clone(), &s.p_bc.values, &t).write(&dir.join("p"))?;
        if let (Some([kf, ef, nf]), Some(m)) = (&self.turb_files, &s.turbulence) {
            with_values(kf, &s.mesh, m.k.clone(), &m.k_bc.values, &t).write(&dir.join("k"))?;
            with_values(ef, &s.mesh, m.epsilon.clone(), &m.eps_bc.values, &t).write(&dir.join("epsilon"))?;
            with_values(nf, &s.mesh, m.nut.clone(), &m.nut_bc.values, &t).write(&dir.join("nut"))?;
        }
        self.phi_field().write(&dir.join("phi"))?;
        Ok(dir)
    }

    /// φ as a `surfaceScalarField` (m³/s): internal faces, then one `calculated` list per patch
    /// (`empty` patches without values).
    pub fn phi_field(&self) -> ScalarField {
        let s = &self.solver;
        let ni = s.mesh.n_internal_faces();
        let mut f: Field<f64> = Field::new(
            "surfaceScalarField",
            "phi",
            [0.0, 3.0, -1.0, 0.0, 0.0, 0.0, 0.0],
            FieldData::Nonuniform(s.phi[..ni].to_vec()),
        );
        f.header.location = Some(self.time_name());
        for patch in s.mesh.patches() {
            let empty = patch.n_faces == 0 || s.u_bc.kind(patch.start) == FaceKind::Empty;
            if patch.kind == "empty" || empty && patch.n_faces > 0 {
                f.add_patch(&patch.name, "empty", None);
            } else {
                f.add_patch(
                    &patch.name,
                    "calculated",
                    Some(FieldData::Nonuniform(s.phi[patch.faces()].to_vec())),
                );
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::time_name;

    #[test]
    fn time_names_as_openfoam() {
        // Accumulated steps land next to the decimal value; OpenFOAM's names use 6 digits.
        let t: f64 = (0..100).map(|_| 0.005).sum();
        assert_eq!(time_name(t, 6), "0.5");
        assert_eq!(time_name(1e-5, 6), "1e-05");
        assert_eq!(time_name(30.000000000000004, 6), "30");
        assert_eq!(time_name(0.0012, 6), "0.0012");
        assert_eq!(time_name(0.0, 6), "0");
    }
}
