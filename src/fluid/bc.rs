//! Boundary conditions of the fluid fields, read from a case's `0/` files: `fixedValue`
//! (uniform or nonuniform), `noSlip`, `zeroGradient`, `inletOutlet`, `calculated`, `empty`
//! patches, and the turbulence conditions of OpenFOAM v1912 (`kqRWallFunction`,
//! `epsilonWallFunction`, `nutkWallFunction`, `turbulentIntensityKineticEnergyInlet`,
//! `turbulentMixingLengthDissipationRateInlet`) whose values the turbulence model sets.

use super::fv::num_zero::Zero;
use super::FluidError;
use crate::foam::{Field, FieldData, FieldValue};
use crate::mesh::Mesh;

/// What a boundary face imposes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceKind {
    /// Internal face (never stored; returned for face ids below the boundary).
    Internal,
    /// The face value is given (`fixedValue`, `noSlip`).
    Fixed,
    /// The face value is the owner cell's (`zeroGradient`).
    ZeroGradient,
    /// A face of an `empty` patch: not part of the discretisation (2D cases).
    Empty,
}

/// The rule a patch follows, as the OpenFOAM patch type read from the field file.
#[derive(Debug, Clone, PartialEq)]
pub enum BcRule<T> {
    /// `fixedValue`, `noSlip`: the value is given.
    Fixed,
    /// `zeroGradient`, `kqRWallFunction` (OpenFOAM v1912's kqRWallFunction is a zeroGradient
    /// condition): the owner cell's value.
    ZeroGradient,
    /// An `empty` patch (2D cases).
    Empty,
    /// `inletOutlet`: zero gradient where the flux leaves (φ ≥ 0), the given `inletValue`
    /// (one per face) where it enters (OpenFOAM's valueFraction `1 − pos0(φ)`).
    InletOutlet {
        /// `inletValue` on each face of the patch.
        inlet: Vec<T>,
    },
    /// `turbulentIntensityKineticEnergyInlet` (k): inflow value `1.5 (I |U_b|)²`, else zero
    /// gradient.
    IntensityInlet {
        /// Turbulence intensity I (–).
        intensity: f64,
    },
    /// `turbulentMixingLengthDissipationRateInlet` (ε): inflow value `C_μ^0.75 k_b^1.5 / L`,
    /// else zero gradient.
    MixingLengthInlet {
        /// Mixing length L (m).
        length: f64,
    },
    /// `epsilonWallFunction`: a fixed value set by the turbulence model each step.
    EpsilonWall,
    /// `nutkWallFunction`: a fixed value set by the turbulence model from k.
    NutkWall {
        /// Cμ (–), κ (–), E (–) of the log law.
        cmu: f64,
        /// von Kármán constant κ.
        kappa: f64,
        /// Log-law constant E.
        e: f64,
    },
    /// `calculated`: the value the model computes on the face.
    Calculated,
}

/// One patch's condition.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchBc<T> {
    /// Patch name.
    pub name: String,
    /// Its condition (the kind of its first face; faces of `inletOutlet`-like patches switch).
    pub kind: FaceKind,
    /// The rule of the patch.
    pub rule: BcRule<T>,
    /// First boundary face of the patch (mesh face id) and its number of faces.
    pub start: usize,
    /// Number of faces.
    pub n_faces: usize,
    /// The patch entry as read, written back unchanged in the time folders.
    pub entry: Option<crate::foam::PatchField<T>>,
}

/// A boundary field: the condition and the current value of every boundary face
/// (`values[f − n_internal]`).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryField<T> {
    /// Number of internal faces (boundary face `f` is `values[f − n_internal]`).
    pub n_internal: usize,
    /// Condition of each boundary face.
    pub kinds: Vec<FaceKind>,
    /// Whether each boundary face's patch type fixes the value for good (OpenFOAM's
    /// `fixesValue()`, `!assignable()`): `fixedValue`, `noSlip` and the wall functions, not
    /// `inletOutlet`-like mixed conditions even where they are fixed by inflow.
    pub fixes: Vec<bool>,
    /// Value of each boundary face (for `Fixed` the imposed value; else the owner's value).
    pub values: Vec<T>,
    /// Owner cell of each boundary face.
    pub owners: Vec<u32>,
    /// Per patch, in mesh order.
    pub patches: Vec<PatchBc<T>>,
}

/// Every patch type [`BoundaryField::from_field`] knows.
pub const KNOWN_TYPES: &[&str] = &[
    "fixedValue",
    "zeroGradient",
    "noSlip",
    "inletOutlet",
    "calculated",
    "kqRWallFunction",
    "epsilonWallFunction",
    "nutkWallFunction",
    "turbulentIntensityKineticEnergyInlet",
    "turbulentMixingLengthDissipationRateInlet",
];

impl<T: FieldValue + Copy + Zero + Send + Sync> BoundaryField<T> {
    /// The conditions `field` (read from `file`) gives on `mesh`'s patches, each of a type in
    /// `allowed` (a subset of [`KNOWN_TYPES`]). `noSlip` needs `no_slip_value` (zero velocity);
    /// a patch missing from the file, or of a type not allowed, is an error naming it and the
    /// allowed types.
    pub fn from_field(
        mesh: &Mesh,
        field: &Field<T>,
        file: &str,
        no_slip_value: Option<T>,
        allowed: &[&str],
    ) -> Result<Self, FluidError> {
        let ni = mesh.n_internal_faces();
        let nb = mesh.n_faces() - ni;
        let mut kinds = vec![FaceKind::Empty; nb];
        let mut fixes = vec![false; nb];
        let mut values = vec![T::zero(); nb];
        let mut patches = Vec::new();
        let err = |message: String| FluidError::Case {
            file: file.to_string(),
            message,
        };
        for patch in mesh.patches() {
            let entry = field.patch(&patch.name);
            let range = patch.faces();
            let nf = patch.n_faces;
            let (kind, rule, fixed) = if patch.kind == "empty" {
                (FaceKind::Empty, BcRule::Empty, false)
            } else {
                let e = entry.ok_or_else(|| {
                    err(format!(
                        "no boundaryField entry for patch `{}`; add one (one of: {})",
                        patch.name,
                        allowed.join(", ")
                    ))
                })?;
                if !allowed.contains(&e.kind.as_str()) {
                    return Err(err(format!(
                        "patch `{}`: boundary condition `{}` is not supported by the Rust fluid solver for this field (supported: {}{})",
                        patch.name,
                        e.kind,
                        allowed.join(", "),
                        if allowed.contains(&"empty") { "" } else { ", empty" }
                    )));
                }
                // The `value` entry, when there is one (initial face values of every type).
                let read_values = |key: &str| -> Result<Option<Vec<T>>, FluidError> {
                    let data = if key == "value" {
                        e.value.clone()
                    } else {
                        match e.dict.get(key) {
                            Some(en) => Some(FieldData::from_entry(en)?),
                            None => None,
                        }
                    };
                    match data {
                        None => Ok(None),
                        Some(d) => d
                            .values(nf)
                            .map(Some)
                            .map_err(|m| err(format!("patch `{}` {key}: {m} (the patch has {nf} faces)", patch.name))),
                    }
                };
                let scalar_key = |key: &str| -> Result<f64, FluidError> {
                    e.dict
                        .opt_scalar(key)?
                        .ok_or_else(|| err(format!("patch `{}` ({}): needs `{key}`", patch.name, e.kind)))
                };
                let init = read_values("value")?;
                if let Some(v) = &init {
                    for (k, f) in range.clone().enumerate() {
                        values[f - ni] = v[k];
                    }
                }
                match e.kind.as_str() {
                    "fixedValue" => {
                        if init.is_none() {
                            return Err(err(format!("patch `{}`: fixedValue needs a `value`", patch.name)));
                        }
                        (FaceKind::Fixed, BcRule::Fixed, true)
                    }
                    "noSlip" => {
                        let v = no_slip_value
                            .ok_or_else(|| err(format!("patch `{}`: noSlip is a velocity condition", patch.name)))?;
                        for f in range.clone() {
                            values[f - ni] = v;
                        }
                        (FaceKind::Fixed, BcRule::Fixed, true)
                    }
                    "zeroGradient" | "kqRWallFunction" => (FaceKind::ZeroGradient, BcRule::ZeroGradient, false),
                    "inletOutlet" => {
                        let inlet = read_values("inletValue")?
                            .ok_or_else(|| err(format!("patch `{}`: inletOutlet needs an `inletValue`", patch.name)))?;
                        (FaceKind::ZeroGradient, BcRule::InletOutlet { inlet }, false)
                    }
                    "turbulentIntensityKineticEnergyInlet" => (
                        FaceKind::ZeroGradient,
                        BcRule::IntensityInlet {
                            intensity: scalar_key("intensity")?,
                        },
                        false,
                    ),
                    "turbulentMixingLengthDissipationRateInlet" => (
                        FaceKind::ZeroGradient,
                        BcRule::MixingLengthInlet {
                            length: scalar_key("mixingLength")?,
                        },
                        false,
                    ),
                    "epsilonWallFunction" => (FaceKind::Fixed, BcRule::EpsilonWall, true),
                    "nutkWallFunction" => (
                        FaceKind::Fixed,
                        BcRule::NutkWall {
                            cmu: e.dict.opt_scalar("Cmu")?.unwrap_or(0.09),
                            kappa: e.dict.opt_scalar("kappa")?.unwrap_or(0.41),
                            e: e.dict.opt_scalar("E")?.unwrap_or(9.8),
                        },
                        true,
                    ),
                    "calculated" => (FaceKind::Fixed, BcRule::Calculated, false),
                    "empty" => {
                        return Err(err(format!(
                            "patch `{}` is `empty` in the field but `{}` in constant/polyMesh/boundary",
                            patch.name, patch.kind
                        )))
                    }
                    other => {
                        return Err(err(format!(
                            "patch `{}`: boundary condition `{other}` is not supported by the Rust fluid solver (supported: {})",
                            patch.name,
                            allowed.join(", ")
                        )))
                    }
                }
            };
            for f in range {
                kinds[f - ni] = kind;
                fixes[f - ni] = fixed;
            }
            patches.push(PatchBc {
                name: patch.name.clone(),
                kind,
                rule,
                start: patch.start,
                n_faces: nf,
                entry: entry.cloned(),
            });
        }
        let owners = mesh.owner()[ni..].to_vec();
        Ok(Self {
            n_internal: ni,
            kinds,
            fixes,
            values,
            owners,
            patches,
        })
    }

    /// Evaluates the mixed (`inletOutlet`-like) patches for the flux `phi` (every face, out of
    /// the domain positive): a face with `phi < 0` takes its inflow value from `inflow(patch,
    /// face index in patch, mesh face)` (None keeps the rule's own, as for `inletOutlet`), the
    /// others the owner's value from `cells`.
    pub fn update_mixed(&mut self, phi: &[f64], cells: &[T], inflow: impl Fn(&BcRule<T>, usize, usize) -> Option<T>) {
        let ni = self.n_internal;
        for p in &self.patches {
            let mixed = matches!(
                p.rule,
                BcRule::InletOutlet { .. } | BcRule::IntensityInlet { .. } | BcRule::MixingLengthInlet { .. }
            );
            if !mixed {
                continue;
            }
            for k in 0..p.n_faces {
                let f = p.start + k;
                if phi[f] >= 0.0 {
                    self.kinds[f - ni] = FaceKind::ZeroGradient;
                    self.values[f - ni] = cells[self.owners[f - ni] as usize];
                } else {
                    let v = match (&p.rule, inflow(&p.rule, k, f)) {
                        (_, Some(v)) => v,
                        (BcRule::InletOutlet { inlet }, None) => inlet[k],
                        _ => self.values[f - ni],
                    };
                    self.kinds[f - ni] = FaceKind::Fixed;
                    self.values[f - ni] = v;
                }
            }
        }
    }
}

impl<T: Copy> BoundaryField<T> {
    /// The condition of face `f` (internal faces: [`FaceKind::Internal`]).
    #[inline]
    pub fn kind(&self, f: usize) -> FaceKind {
        if f < self.n_internal {
            FaceKind::Internal
        } else {
            self.kinds[f - self.n_internal]
        }
    }

    /// Value on boundary face `f`.
    #[inline]
    pub fn value(&self, f: usize) -> T {
        self.values[f - self.n_internal]
    }

    /// Re-evaluates the non-fixed faces from the cell values (`correctBoundaryConditions`).
    pub fn correct(&mut self, cells: &[T]) {
        for (k, v) in self.values.iter_mut().enumerate() {
            if self.kinds[k] != FaceKind::Fixed {
                *v = cells[self.owners[k] as usize];
            }
        }
    }

    /// Whether any face has a fixed value (a pressure without one needs a reference level).
    pub fn any_fixed(&self) -> bool {
        self.kinds.contains(&FaceKind::Fixed)
    }

    /// A zero-gradient field on the same faces (empty faces stay empty), valued from `cells`.
    pub fn zero_gradient_like<U: Copy>(&self, cells: &[U]) -> BoundaryField<U> {
        let kinds: Vec<FaceKind> = self
            .kinds
            .iter()
            .map(|&k| {
                if k == FaceKind::Empty {
                    k
                } else {
                    FaceKind::ZeroGradient
                }
            })
            .collect();
        let values = self.owners.iter().map(|&o| cells[o as usize]).collect();
        BoundaryField {
            n_internal: self.n_internal,
            kinds,
            fixes: vec![false; self.fixes.len()],
            values,
            owners: self.owners.clone(),
            patches: Vec::new(),
        }
    }
}
