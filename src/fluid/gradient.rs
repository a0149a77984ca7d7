//! Gradient schemes (`gradSchemes`) and the explicit correction of `linearUpwindV`, as
//! OpenFOAM v1912's `gaussGrad`, `cellLimitedGrad<Type, minmod>`
//! (`src/finiteVolume/finiteVolume/gradSchemes/limitedGradSchemes/cellLimitedGrad/cellLimitedGrad.C`)
//! and `linearUpwindV::correction`
//! (`src/finiteVolume/interpolation/surfaceInterpolation/schemes/linearUpwind/linearUpwindV.C`).

use super::bc::BoundaryField;
use super::fv::{grad_scalar, grad_vector, FvGeometry};
use super::ldu::LduTopology;
use crate::math::{Mat3, Vec3};
use crate::mesh::Mesh;

/// OpenFOAM's `SMALL` (1e-15), below which a cell-to-face extrapolation is not limited.
const SMALL: f64 = 1e-15;
/// OpenFOAM's `VSMALL`.
const VSMALL: f64 = 1e-300;

/// A gradient scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GradScheme {
    /// `Gauss linear`.
    GaussLinear,
    /// `cellLimited Gauss linear k`: the Gauss gradient scaled (per component of the field) so
    /// that the extrapolation to every face centre stays within the cell's neighbour range
    /// (minmod limiter); `k` in (0, 1], 1 = strict bounds, below 1 the bounds are widened by
    /// `(1/k − 1)(max − min)`.
    CellLimited {
        /// The limiter coefficient.
        k: f64,
    },
}

impl GradScheme {
    /// Parses the words of a `gradSchemes` entry; None for an unsupported one.
    pub fn parse(words: &[&str], k: Option<f64>) -> Option<Self> {
        match words {
            ["Gauss", "linear"] => Some(Self::GaussLinear),
            ["cellLimited", "Gauss", "linear"] => k.filter(|k| (0.0..=1.0).contains(k)).map(|k| Self::CellLimited { k }),
            _ => None,
        }
    }
}

/// `min(limiter, minmod(r))` for one component, as `cellLimitedGrad::limitFaceCmpt`.
#[inline]
fn limit_cmpt(limiter: &mut f64, max_d: f64, min_d: f64, extrapolate: f64) {
    let r = if extrapolate > SMALL {
        max_d / extrapolate
    } else if extrapolate < -SMALL {
        min_d / extrapolate
    } else {
        return;
    };
    *limiter = limiter.min(r.min(1.0));
}

/// The per-cell limiter of `values` (components `ncmpt`, read by `get`) for the Gauss
/// gradient's face extrapolations `extrap(cell, face) -> components`.
fn limiter<const N: usize>(
    mesh: &Mesh,
    k: f64,
    get: impl Fn(usize) -> [f64; N],
    bvalue: impl Fn(usize) -> Option<[f64; N]>,
    extrap: impl Fn(usize, usize) -> [f64; N],
) -> Vec<[f64; N]> {
    let n = mesh.n_cells();
    let ni = mesh.n_internal_faces();
    let (own, nei) = (mesh.owner(), mesh.neighbour());
    let mut maxv: Vec<[f64; N]> = (0..n).map(&get).collect();
    let mut minv = maxv.clone();
    let upd = |mx: &mut [f64; N], mn: &mut [f64; N], v: [f64; N]| {
        for d in 0..N {
            mx[d] = mx[d].max(v[d]);
            mn[d] = mn[d].min(v[d]);
        }
    };
    for f in 0..ni {
        let (o, nb) = (own[f] as usize, nei[f] as usize);
        let (vo, vn) = (get(o), get(nb));
        upd(&mut maxv[o], &mut minv[o], vn);
        upd(&mut maxv[nb], &mut minv[nb], vo);
    }
    for f in ni..mesh.n_faces() {
        if let Some(v) = bvalue(f) {
            let o = own[f] as usize;
            upd(&mut maxv[o], &mut minv[o], v);
        }
    }
    for c in 0..n {
        let v = get(c);
        for d in 0..N {
            maxv[c][d] -= v[d];
            minv[c][d] -= v[d];
            if k < 1.0 {
                let w = (1.0 / k - 1.0) * (maxv[c][d] - minv[c][d]);
                maxv[c][d] += w;
                minv[c][d] -= w;
            }
        }
    }
    let mut lim = vec![[1.0; N]; n];
    let mut face = |c: usize, f: usize| {
        let e = extrap(c, f);
        for d in 0..N {
            limit_cmpt(&mut lim[c][d], maxv[c][d], minv[c][d], e[d]);
        }
    };
    for f in 0..ni {
        face(own[f] as usize, f);
        face(nei[f] as usize, f);
    }
    for f in ni..mesh.n_faces() {
        if bvalue(f).is_some() {
            face(own[f] as usize, f);
        }
    }
    lim
}

/// ∇U per cell with `scheme` (`(∇U)_ij = ∂_i U_j`).
pub fn grad_u(
    mesh: &Mesh,
    geo: &FvGeometry,
    topo: &LduTopology,
    u: &[Vec3],
    bc: &BoundaryField<Vec3>,
    scheme: GradScheme,
) -> Vec<Mat3> {
    let mut g = grad_vector(mesh, geo, topo, u, bc);
    if let GradScheme::CellLimited { k } = scheme {
        if k < SMALL {
            return g;
        }
        let (cf, cc) = (mesh.face_centres(), mesh.cell_centres());
        let lim = limiter::<3>(
            mesh,
            k,
            |c| [u[c].x, u[c].y, u[c].z],
            |f| (bc.kind(f) != super::bc::FaceKind::Empty).then(|| {
                let v = bc.value(f);
                [v.x, v.y, v.z]
            }),
            |c, f| {
                let e = g[c].transpose() * (cf[f] - cc[c]);
                [e.x, e.y, e.z]
            },
        );
        for (gc, l) in g.iter_mut().zip(&lim) {
            // Column j (component U_j) scaled by limiter_j, as limitGradient's cmptMultiply.
            for j in 0..3 {
                for i in 0..3 {
                    gc[(i, j)] *= l[j];
                }
            }
        }
    }
    g
}

/// ∇φ per cell of a scalar with `scheme`.
pub fn grad_s(
    mesh: &Mesh,
    geo: &FvGeometry,
    topo: &LduTopology,
    s: &[f64],
    bc: &BoundaryField<f64>,
    scheme: GradScheme,
) -> Vec<Vec3> {
    let mut g = grad_scalar(mesh, geo, topo, s, bc);
    if let GradScheme::CellLimited { k } = scheme {
        if k < SMALL {
            return g;
        }
        let (cf, cc) = (mesh.face_centres(), mesh.cell_centres());
        let lim = limiter::<1>(
            mesh,
            k,
            |c| [s[c]],
            |f| (bc.kind(f) != super::bc::FaceKind::Empty).then(|| [bc.value(f)]),
            |c, f| [g[c].dot(&(cf[f] - cc[c]))],
        );
        for (gc, l) in g.iter_mut().zip(&lim) {
            *gc *= l[0];
        }
    }
    g
}

/// `linearUpwindV`'s explicit face correction (face value minus the upwind cell's value) on
/// every internal face, for the flux `phi` and the cell gradient `grad`: the upwind cell's
/// extrapolation `(C_f − C_up)·∇U`, cut back along itself so that it does not overshoot the
/// linear interpolation towards the downwind cell.
pub fn linear_upwind_v_correction(mesh: &Mesh, geo: &FvGeometry, u: &[Vec3], grad: &[Mat3], phi: &[f64]) -> Vec<Vec3> {
    let (own, nei) = (mesh.owner(), mesh.neighbour());
    let (cf, cc) = (mesh.face_centres(), mesh.cell_centres());
    (0..geo.n_internal)
        .map(|f| {
            let (o, n) = (own[f] as usize, nei[f] as usize);
            let w = geo.weights[f];
            let (max_corr, mut corr) = if phi[f] > 0.0 {
                ((u[n] - u[o]) * (1.0 - w), grad[o].transpose() * (cf[f] - cc[o]))
            } else {
                ((u[o] - u[n]) * w, grad[n].transpose() * (cf[f] - cc[n]))
            };
            let s2 = corr.norm_squared();
            let m = corr.dot(&max_corr);
            if s2 > 0.0 {
                if m < 0.0 {
                    corr = Vec3::zeros();
                } else if s2 > m {
                    corr *= m / (s2 + VSMALL);
                }
            }
            corr
        })
        .collect()
}
