//! The engine of one rank of a parallel run (`coupled::parallel`, docs/parallel.md), driven
//! through the C ABI (`erodem_engine_new_parallel`, `erodem_engine_step`, `erodem_engine_write`)
//! by N threads of this process whose exchange callback is an in-process all-to-all: the same
//! calls demPimpleFoam makes on N MPI ranks, with the same buffers, minus MPI.
//!
//! The reference is the serial engine (`erodem_engine_new` on the undecomposed case) fed with
//! the same fluid: a non-uniform stream, so that a cell mapped to the wrong place would change
//! the particles' forces. The particles are replicated, so every rank must return exactly the
//! serial engine's alpha_f, K_sl and S_exp in its own cells (bit for bit: the same engine on
//! the same numbers), and the ranks' particle states must agree. The decomposition is
//! decomposePar's own (method simple, 2 and 3 slabs of the corpus cavity), so OpenFOAM is
//! needed.

mod common;

use common::hub::Hub;

use std::ffi::{c_void, CString};
use std::path::Path;

use erodem::ffi::api::{
    erodem_engine_free, erodem_engine_info, erodem_engine_new, erodem_engine_new_parallel, erodem_engine_step, erodem_engine_write,
    erodem_last_error,
};
use erodem::ffi::sys::*;

const STEPS: usize = 6;
const DT: f64 = 1e-4;

/// The cavity (20 × 20 × 1 cells of 5 mm, 0.1 × 0.1 × 0.01 m) with eight 1 mm spheres, several
/// on the slab boundaries x = 0.05 (N = 2) and x = 0.0333, 0.0667 (N = 3), two of them
/// colliding head-on across x = 0.05, and a fluid that sweeps them across.
fn case(n: usize) -> tempfile::TempDir {
    case_with(n, "")
}

/// [`case`] with `extra` added to demProperties.
fn case_with(n: usize, extra: &str) -> tempfile::TempDir {
    let dir = common::corpus_cavity();
    std::fs::write(
        dir.path().join("constant/demProperties"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
engine dem;
gravity (0 -9.81 0);
particles {{ shape sphere; diameter 1e-3; density 3000; }}
fluid {{ type openfoam; forces {{ drag SchillerNaumann; virtualMass yes; lift RubinowKeller; pressureGradient yes; buoyancy explicit; }} }}
coupling {{ subSteps 20; voidFraction divided; }}
{extra}
initialParticles
(
    {{ position (0.05 0.05 0.005); velocity (0.2 0 0); }}
    {{ position (0.0511 0.05 0.005); velocity (-0.2 0 0); }}
    {{ position (0.0333 0.02 0.005); }}
    {{ position (0.0667 0.08 0.005); velocity (0 0.1 0); }}
    {{ position (0.0501 0.0249 0.0052); }}
    {{ position (0.02 0.07 0.005); }}
    {{ position (0.08 0.03 0.005); }}
    {{ position (0.0668 0.0451 0.0049); velocity (0.3 0 0); }}
);
"
        ),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("system/decomposeParDict"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object decomposeParDict; }}
numberOfSubdomains {n};
method simple;
simpleCoeffs {{ n ({n} 1 1); delta 0.001; }}
"
        ),
    )
    .unwrap();
    dir
}

/// The fluid of step `k` in the undecomposed numbering: a shear stream varying per cell and in
/// time (cell centres from the mesh).
struct Fluid {
    u: Vec<f64>,
    p: Vec<f64>,
    grad_p: Vec<f64>,
    curl_u: Vec<f64>,
    dudt: Vec<f64>,
    alpha: Vec<f64>,
}

fn fluid(centres: &[[f64; 3]], k: usize) -> Fluid {
    let t = k as f64 * DT;
    let mut f = Fluid { u: vec![], p: vec![], grad_p: vec![], curl_u: vec![], dudt: vec![], alpha: vec![] };
    for (c, x) in centres.iter().enumerate() {
        let (a, b) = (x[0] / 0.1, x[1] / 0.1);
        f.u.extend([0.3 * (b - 0.5) + 0.05 * (c % 7) as f64 * 1e-2, -0.2 * (a - 0.5) + 10.0 * t, 0.0]);
        f.p.push(0.01 * a * b);
        f.grad_p.extend([0.1 * b, 0.1 * a, 0.0]);
        f.curl_u.extend([0.0, 0.0, -2.0 - 3.0]);
        f.dudt.extend([0.0, 10.0, 0.0]);
        f.alpha.push(1.0 - 1e-3 * ((c % 5) as f64));
    }
    f
}

/// What a rank's callback gets as `ctx`.
struct Rank<'a> {
    hub: &'a Hub,
    rank: usize,
    received: Vec<Vec<u8>>,
}

unsafe extern "C" fn exchange(ctx: *mut c_void, send: *const *const u8, send_len: *const usize, recv: *mut *const u8, recv_len: *mut usize) -> i32 {
    // SAFETY: ctx is the Rank of this thread; the arrays hold n entries (erodem.h).
    let me = unsafe { &mut *ctx.cast::<Rank>() };
    let n = me.hub.n;
    let outgoing: Vec<Vec<u8>> = (0..n)
        .map(|k| {
            let (ptr, len) = unsafe { (*send.add(k), *send_len.add(k)) };
            if len == 0 {
                Vec::new()
            } else {
                unsafe { std::slice::from_raw_parts(ptr, len) }.to_vec()
            }
        })
        .collect();
    me.received = me.hub.swap(me.rank, outgoing);
    for (r, b) in me.received.iter().enumerate() {
        unsafe {
            *recv.add(r) = b.as_ptr();
            *recv_len.add(r) = b.len();
        }
    }
    0
}

fn last_error(engine: *const erodem_engine) -> String {
    let mut buf = vec![0u8; 4096];
    let n = unsafe { erodem_last_error(engine, buf.as_mut_ptr().cast(), buf.len()) };
    String::from_utf8_lossy(&buf[..n.min(buf.len() - 1)]).into_owned()
}

/// Fields an engine returned for its cells.
#[derive(Clone, PartialEq, Debug)]
struct Out {
    alpha: Vec<f64>,
    ksl: Vec<f64>,
    sexp: Vec<f64>,
}

/// One step through the C ABI with the fluid restricted to `cells` (undecomposed ids).
fn step(engine: *mut erodem_engine, k: usize, f: &Fluid, cells: &[usize]) -> Out {
    let pick = |v: &[f64], per: usize| -> Vec<f64> { cells.iter().flat_map(|&c| v[per * c..per * c + per].to_vec()).collect() };
    let (u, p, gp, cu, dd, al) = (pick(&f.u, 3), pick(&f.p, 1), pick(&f.grad_p, 3), pick(&f.curl_u, 3), pick(&f.dudt, 3), pick(&f.alpha, 1));
    let n = cells.len();
    let input = erodem_fluid_in {
        n_cells: n,
        U: u.as_ptr(),
        U_len: u.len(),
        p: p.as_ptr(),
        p_len: n,
        gradP: gp.as_ptr(),
        gradP_len: gp.len(),
        curlU: cu.as_ptr(),
        curlU_len: cu.len(),
        DUDt: dd.as_ptr(),
        DUDt_len: dd.len(),
        alpha: al.as_ptr(),
        alpha_len: n,
        rho: 998.2,
        nu: 1e-6,
    };
    let mut out = Out { alpha: vec![0.0; n], ksl: vec![0.0; n], sexp: vec![0.0; 3 * n] };
    let mut c_out = erodem_coupling_out {
        alpha: out.alpha.as_mut_ptr(),
        alpha_len: n,
        Ksl: out.ksl.as_mut_ptr(),
        Ksl_len: n,
        Sexp: out.sexp.as_mut_ptr(),
        Sexp_len: 3 * n,
    };
    let r = unsafe { erodem_engine_step(engine, k as f64 * DT, DT, &input, &mut c_out) };
    assert_eq!(r, erodem_result::ERODEM_OK, "step {k}: {}", last_error(engine));
    out
}

fn info(engine: *const erodem_engine) -> erodem_info {
    let mut i = erodem_info::default();
    assert_eq!(unsafe { erodem_engine_info(engine, &mut i) }, erodem_result::ERODEM_OK);
    i
}

fn cell_proc_addressing(case: &Path, rank: usize) -> Vec<usize> {
    erodem::foam::read_labels(&case.join(format!("processor{rank}/constant/polyMesh/cellProcAddressing")))
        .unwrap()
        .into_iter()
        .map(|c| c as usize)
        .collect()
}

/// Runs the `n` ranks of the decomposed case at `path` on threads through the C ABI, STEPS fluid
/// steps each (then a collective write at `write`, when given); per rank: its cells
/// (undecomposed ids), the fields it returned at each step, its last info.
fn run_ranks(n: usize, path: &Path, centres: &[[f64; 3]], write: Option<&str>) -> Vec<(Vec<usize>, Vec<Out>, erodem_info)> {
    let hub = Hub::new(n);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|rank| {
                let hub = &hub;
                s.spawn(move || {
                    let cells = cell_proc_addressing(path, rank);
                    let mut me = Rank { hub, rank, received: Vec::new() };
                    let par = erodem_parallel { rank: rank as u32, n_ranks: n as u32, exchange: Some(exchange), ctx: (&mut me as *mut Rank).cast() };
                    let dir = CString::new(path.join(format!("processor{rank}")).to_str().unwrap()).unwrap();
                    let mut e = std::ptr::null_mut();
                    let r = unsafe { erodem_engine_new_parallel(dir.as_ptr(), &par, &mut e) };
                    assert_eq!(r, erodem_result::ERODEM_OK, "rank {rank}: {}", last_error(std::ptr::null()));
                    let outs: Vec<Out> = (0..STEPS).map(|k| step(e, k, &fluid(centres, k), &cells)).collect();
                    if let Some(t) = write {
                        let t = CString::new(t).unwrap();
                        assert_eq!(unsafe { erodem_engine_write(e, t.as_ptr()) }, erodem_result::ERODEM_OK, "rank {rank}: {}", last_error(e));
                    }
                    let i = info(e);
                    unsafe { erodem_engine_free(e) };
                    (cells, outs, i)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

#[test]
fn every_rank_returns_the_serial_engines_fields_in_its_cells() {
    let Some(foam) = common::openfoam("every_rank_returns_the_serial_engines_fields_in_its_cells") else { return };
    let mesh_case = common::corpus_cavity();
    let mesh = erodem::mesh::Mesh::read(mesh_case.path()).unwrap();
    let centres: Vec<[f64; 3]> = mesh.cell_centres().iter().map(|x| [x.x, x.y, x.z]).collect();

    // The serial reference.
    let serial_case = case(1);
    let dir = CString::new(serial_case.path().to_str().unwrap()).unwrap();
    let mut serial = std::ptr::null_mut();
    assert_eq!(unsafe { erodem_engine_new(dir.as_ptr(), &mut serial) }, erodem_result::ERODEM_OK, "{}", last_error(std::ptr::null()));
    let all: Vec<usize> = (0..mesh.n_cells()).collect();
    let reference: Vec<Out> = (0..STEPS).map(|k| step(serial, k, &fluid(&centres, k), &all)).collect();
    let serial_particles = info(serial).n_particles;
    unsafe { erodem_engine_free(serial) };
    assert!(serial_particles == 8, "the 8 spheres stay in the cavity: {serial_particles}");

    for n in [2usize, 3] {
        let dcase = case(n);
        foam.run(dcase.path(), "decomposePar", &["-force"]);
        // The write is collective: the ranks compare their state checksums.
        let results = run_ranks(n, dcase.path(), &centres, Some("0.0006"));
        let mut covered = 0;
        for (rank, (cells, outs, i)) in results.iter().enumerate() {
            assert_eq!((i.rank, i.n_ranks), (rank as u32, n as u32));
            assert_eq!(i.n_particles, serial_particles, "N = {n}, rank {rank}: particles");
            assert_eq!(i.n_cells, cells.len());
            for (k, (got, want)) in outs.iter().zip(&reference).enumerate() {
                let want = Out {
                    alpha: cells.iter().map(|&c| want.alpha[c]).collect(),
                    ksl: cells.iter().map(|&c| want.ksl[c]).collect(),
                    sexp: cells.iter().flat_map(|&c| want.sexp[3 * c..3 * c + 3].to_vec()).collect(),
                };
                // Bit for bit: the same engine on the same numbers.
                assert!(got == &want, "N = {n}, rank {rank}, step {k}: the fields differ from the serial engine's");
            }
            covered += cells.len();
        }
        assert_eq!(covered, mesh.n_cells());
        // The particles do reach the fields (not a test of zeros): some cell has solid and drag.
        let last = &reference[STEPS - 1];
        assert!(last.alpha.iter().any(|&a| a < 0.999) && last.ksl.iter().any(|&k| k > 0.0));
        // Only rank 0 wrote the particle output, into the undecomposed case.
        assert!(dcase.path().join("0.0006/uniform/erodem").is_dir(), "rank 0's restart state");
        assert!(!dcase.path().join("processor1/0.0006/uniform/erodem").exists());
        eprintln!("N = {n}: {STEPS} fluid steps, every rank's fields equal the serial engine's bit for bit; {serial_particles} particles on every rank");
    }
}

#[test]
fn bad_parallel_set_ups_are_refused_with_their_reason() {
    let Some(foam) = common::openfoam("bad_parallel_set_ups_are_refused_with_their_reason") else { return };
    let dcase = case(2);
    foam.run(dcase.path(), "decomposePar", &["-force"]);
    let hub = Hub::new(1);
    let mut me = Rank { hub: &hub, rank: 0, received: Vec::new() };
    let ctx: *mut c_void = (&mut me as *mut Rank).cast();
    let new = |dir: &Path, rank: u32, n_ranks: u32, exchange: erodem_exchange_fn| -> (erodem_result, String) {
        let par = erodem_parallel { rank, n_ranks, exchange, ctx };
        let dir = CString::new(dir.to_str().unwrap()).unwrap();
        let mut e = std::ptr::null_mut();
        let r = unsafe { erodem_engine_new_parallel(dir.as_ptr(), &par, &mut e) };
        unsafe { erodem_engine_free(e) };
        (r, last_error(std::ptr::null()))
    };
    let p0 = dcase.path().join("processor0");
    let cases: [(&str, (erodem_result, String), erodem_result, &str); 5] = [
        ("no exchange", new(&p0, 0, 2, None), erodem_result::ERODEM_ERR_NULL_ARGUMENT, "parallel.exchange"),
        ("rank past the ranks", new(&p0, 2, 2, Some(exchange)), erodem_result::ERODEM_ERR_INVALID_ARGUMENT, "rank < n_ranks"),
        ("another rank's folder", new(&dcase.path().join("processor1"), 0, 2, Some(exchange)), erodem_result::ERODEM_ERR_CASE, "processor0"),
        ("fewer ranks than subdomains", new(&p0, 0, 1, Some(exchange)), erodem_result::ERODEM_ERR_CASE, "more subdomains than the 1 rank"),
        ("more ranks than subdomains", new(&p0, 0, 3, Some(exchange)), erodem_result::ERODEM_ERR_CASE, "processor2/constant/polyMesh/cellProcAddressing: not found"),
    ];
    for (what, (got, message), want, says) in cases {
        eprintln!("{what}: {message}");
        assert_eq!(got, want, "{what}: {message}");
        assert!(message.contains(says), "{what}: the message should say `{says}`: {message}");
    }
}

#[test]
fn the_decomposed_mode_through_the_c_abi_returns_the_serial_fields_in_each_ranks_cells() {
    let Some(foam) = common::openfoam("the_decomposed_mode_through_the_c_abi_returns_the_serial_fields_in_each_ranks_cells") else { return };
    let mesh_case = common::corpus_cavity();
    let mesh = erodem::mesh::Mesh::read(mesh_case.path()).unwrap();
    let centres: Vec<[f64; 3]> = mesh.cell_centres().iter().map(|x| [x.x, x.y, x.z]).collect();
    let serial_case = case(1);
    let dir = CString::new(serial_case.path().to_str().unwrap()).unwrap();
    let mut serial = std::ptr::null_mut();
    assert_eq!(unsafe { erodem_engine_new(dir.as_ptr(), &mut serial) }, erodem_result::ERODEM_OK, "{}", last_error(std::ptr::null()));
    let all: Vec<usize> = (0..mesh.n_cells()).collect();
    let reference: Vec<Out> = (0..STEPS).map(|k| step(serial, k, &fluid(&centres, k), &all)).collect();
    unsafe { erodem_engine_free(serial) };
    let n = 3;
    let dcase = case_with(n, "parallel { particles decomposed; }");
    foam.run(dcase.path(), "decomposePar", &["-force"]);
    let results = run_ranks(n, dcase.path(), &centres, None);
    // Every rank reports the bodies of all ranks (summed in the balance's all-gather): the
    // serial 8, for rank 0's progress line.
    for (rank, r) in results.iter().enumerate() {
        assert_eq!(r.2.n_particles, 8, "rank {rank}: the particles of all ranks");
    }
    for (rank, (cells, outs, _)) in results.iter().enumerate() {
        for (k, (got, want)) in outs.iter().zip(&reference).enumerate() {
            // The deposits of several bodies in a cell are summed grouped by rank: round-off,
            // 1e-12 of the field's largest magnitude.
            let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(f64::MIN_POSITIVE);
            let (s_a, s_k, s_s) = (scale(&want.alpha.iter().map(|a| 1.0 - a).collect::<Vec<_>>()), scale(&want.ksl), scale(&want.sexp));
            for (i, &c) in cells.iter().enumerate() {
                assert!((got.alpha[i] - want.alpha[c]).abs() <= 1e-12 * s_a, "rank {rank}, step {k}, cell {c}: alpha");
                assert!((got.ksl[i] - want.ksl[c]).abs() <= 1e-12 * s_k, "rank {rank}, step {k}, cell {c}: Ksl");
                for d in 0..3 {
                    assert!((got.sexp[3 * i + d] - want.sexp[3 * c + d]).abs() <= 1e-12 * s_s, "rank {rank}, step {k}, cell {c}: Sexp");
                }
            }
        }
    }
    eprintln!("decomposed, N = {n} through the C ABI: {STEPS} fluid steps, every rank's fields within 1e-12 of the serial engine's");
}
