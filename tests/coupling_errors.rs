//! Every error path of the C ABI, called from Rust exactly as C calls it: NULL pointers, wrong
//! lengths, non-finite inputs, cases without a mesh or demProperties, a panicking engine. The
//! mesh comes from blockMesh (the cavity tutorial: 20 x 20 x 1 = 400 cells, checked against
//! checkMesh's own count).

mod common;

use std::ffi::{CStr, CString};
use std::path::Path;
use std::ptr;

use erodem::ffi::api::*;
use erodem::ffi::sys::*;
use erodem::coupled::{CoupledEngine, CouplingFields, EngineError, FluidState};
use erodem::ffi::into_handle;

/// The message `erodem_last_error` returns for `engine` (NULL: this thread's).
fn last_error(engine: *const erodem_engine) -> String {
    let len = unsafe { erodem_last_error(engine, ptr::null_mut(), 0) };
    let mut buf = vec![0u8; len + 1];
    let written = unsafe { erodem_last_error(engine, buf.as_mut_ptr().cast(), buf.len()) };
    assert_eq!(written, len);
    CStr::from_bytes_until_nul(&buf).expect("NUL-terminated").to_str().expect("UTF-8").to_string()
}

fn name(r: erodem_result) -> String {
    unsafe { CStr::from_ptr(erodem_result_name(r)) }.to_str().unwrap().to_string()
}

/// A meshed cavity case with `engine particleFree;`; returns the case and checkMesh's cell count.
fn cavity(foam: &common::OpenFoam) -> (tempfile::TempDir, usize) {
    let case = foam.tutorial("incompressible/icoFoam/cavity/cavity");
    foam.run(case.path(), "blockMesh", &[]);
    let cells = foam.check_mesh(case.path()).cells;
    write_dem_properties(case.path(), "engine particleFree;");
    (case, cells)
}

fn write_dem_properties(case: &Path, body: &str) {
    let text = format!("FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}\n{body}\n");
    std::fs::write(case.join("constant/demProperties"), text).unwrap();
}

fn new_engine(case: &Path) -> (erodem_result, *mut erodem_engine) {
    let dir = CString::new(case.as_os_str().as_encoded_bytes()).unwrap();
    let mut engine = ptr::null_mut();
    let r = unsafe { erodem_engine_new(dir.as_ptr(), &mut engine) };
    (r, engine)
}

/// Fluid fields of n cells (uniform, finite) and output arrays filled with a sentinel.
struct Buffers {
    n: usize,
    u: Vec<f64>,
    p: Vec<f64>,
    grad_p: Vec<f64>,
    curl_u: Vec<f64>,
    dudt: Vec<f64>,
    alpha: Vec<f64>,
    alpha_out: Vec<f64>,
    ksl: Vec<f64>,
    sexp: Vec<f64>,
}

const SENTINEL: f64 = -7.25;

impl Buffers {
    fn new(n: usize) -> Self {
        Self {
            n,
            u: vec![0.5; 3 * n],
            p: vec![1.0; n],
            grad_p: vec![0.0; 3 * n],
            curl_u: vec![0.0; 3 * n],
            dudt: vec![0.0; 3 * n],
            alpha: vec![1.0; n],
            alpha_out: vec![SENTINEL; n],
            ksl: vec![SENTINEL; n],
            sexp: vec![SENTINEL; 3 * n],
        }
    }

    fn fluid_in(&self) -> erodem_fluid_in {
        erodem_fluid_in {
            n_cells: self.n,
            U: self.u.as_ptr(),
            U_len: self.u.len(),
            p: self.p.as_ptr(),
            p_len: self.p.len(),
            gradP: self.grad_p.as_ptr(),
            gradP_len: self.grad_p.len(),
            curlU: self.curl_u.as_ptr(),
            curlU_len: self.curl_u.len(),
            DUDt: self.dudt.as_ptr(),
            DUDt_len: self.dudt.len(),
            alpha: self.alpha.as_ptr(),
            alpha_len: self.alpha.len(),
            rho: 998.2,
            nu: 1e-6,
        }
    }

    fn out(&mut self) -> erodem_coupling_out {
        erodem_coupling_out {
            alpha: self.alpha_out.as_mut_ptr(),
            alpha_len: self.alpha_out.len(),
            Ksl: self.ksl.as_mut_ptr(),
            Ksl_len: self.ksl.len(),
            Sexp: self.sexp.as_mut_ptr(),
            Sexp_len: self.sexp.len(),
        }
    }

    fn outputs_untouched(&self) -> bool {
        self.alpha_out.iter().chain(&self.ksl).chain(&self.sexp).all(|&v| v == SENTINEL)
    }
}

fn step(engine: *mut erodem_engine, fluid: &erodem_fluid_in, out: &mut erodem_coupling_out) -> erodem_result {
    unsafe { erodem_engine_step(engine, 0.0, 1e-4, fluid, out) }
}

#[test]
fn new_rejects_null_arguments_and_bad_cases() {
    let mut engine = ptr::null_mut();
    let r = unsafe { erodem_engine_new(ptr::null(), &mut engine) };
    assert_eq!(r, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(ptr::null()), "case_dir is NULL");
    assert!(engine.is_null(), "out is set only on success");

    let dir = CString::new("/tmp").unwrap();
    let r = unsafe { erodem_engine_new(dir.as_ptr(), ptr::null_mut()) };
    assert_eq!(r, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(ptr::null()), "out is NULL");

    // A folder that is not a meshed case.
    let empty = tempfile::tempdir().unwrap();
    let (r, engine) = new_engine(empty.path());
    assert_eq!(r, erodem_result::ERODEM_ERR_CASE);
    assert!(engine.is_null());
    let msg = last_error(ptr::null());
    assert!(msg.contains("no polyMesh") && msg.contains(&empty.path().display().to_string()), "{msg}");
    assert!(msg.contains("blockMesh"), "the message says what to do: {msg}");
}

#[test]
fn new_needs_dem_properties_with_a_known_engine() {
    let Some(foam) = common::openfoam("new_needs_dem_properties_with_a_known_engine") else { return };
    let (case, _) = cavity(&foam);
    std::fs::remove_file(case.path().join("constant/demProperties")).unwrap();
    let (r, _) = new_engine(case.path());
    assert_eq!(r, erodem_result::ERODEM_ERR_CASE);
    let msg = last_error(ptr::null());
    assert!(msg.contains("demProperties: not found") && msg.contains("engine particleFree;"), "{msg}");

    write_dem_properties(case.path(), "// no engine entry\nsub { engine particleFree; }");
    let (r, _) = new_engine(case.path());
    assert_eq!(r, erodem_result::ERODEM_ERR_CASE);
    assert!(last_error(ptr::null()).contains("no `engine` entry; add one of: particleFree"));

    write_dem_properties(case.path(), "engine lattice;");
    let (r, _) = new_engine(case.path());
    assert_eq!(r, erodem_result::ERODEM_ERR_CASE);
    let msg = last_error(ptr::null());
    assert!(msg.contains("unknown engine `lattice`; valid engines: particleFree"), "{msg}");
}

#[test]
fn particle_free_step_returns_no_particles_and_counts_the_mesh() {
    let Some(foam) = common::openfoam("particle_free_step_returns_no_particles_and_counts_the_mesh") else { return };
    let (case, cells) = cavity(&foam);
    assert_eq!(cells, 400, "the cavity tutorial is 20 x 20 x 1");
    let (r, engine) = new_engine(case.path());
    assert_eq!(r, erodem_result::ERODEM_OK, "{}", last_error(ptr::null()));

    let mut info = erodem_info::default();
    assert_eq!(unsafe { erodem_engine_info(engine, &mut info) }, erodem_result::ERODEM_OK);
    assert_eq!(info.n_cells, cells, "cell count from the owner header equals checkMesh's");
    assert_eq!((info.n_particles, info.n_steps), (0, 0));
    assert_eq!(info.alpha_pressure, 0, "no particles: the pressure term is -grad p");

    let mut b = Buffers::new(cells);
    let fluid = b.fluid_in();
    let mut out = b.out();
    let r = unsafe { erodem_engine_step(engine, 0.25, 1e-3, &fluid, &mut out) };
    assert_eq!(r, erodem_result::ERODEM_OK, "{}", last_error(engine));
    assert!(b.alpha_out.iter().all(|&a| a == 1.0), "no particles: alpha_f = 1 exactly");
    assert!(b.ksl.iter().chain(&b.sexp).all(|&v| v == 0.0), "no particles: no momentum exchange");

    assert_eq!(unsafe { erodem_engine_info(engine, &mut info) }, erodem_result::ERODEM_OK);
    assert_eq!(info.n_steps, 1);
    assert_eq!(info.time, 0.25 + 1e-3, "particles advanced to time + dt");
    assert!(info.exchange_seconds >= 0.0 && info.dem_seconds >= 0.0);

    let t = CString::new("0.251").unwrap();
    assert_eq!(unsafe { erodem_engine_write(engine, t.as_ptr()) }, erodem_result::ERODEM_OK);
    assert_eq!(unsafe { erodem_engine_write(engine, ptr::null()) }, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(engine), "time_name is NULL");

    // Restart: NULL and non-UTF-8 names are refused; the particle-free engine has nothing to
    // restore and accepts any time.
    assert_eq!(unsafe { erodem_engine_restart(engine, t.as_ptr()) }, erodem_result::ERODEM_OK);
    assert_eq!(unsafe { erodem_engine_restart(engine, ptr::null()) }, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(engine), "time_name is NULL");
    let bad = CString::new(vec![0xffu8, 0x30]).unwrap();
    assert_eq!(unsafe { erodem_engine_restart(engine, bad.as_ptr()) }, erodem_result::ERODEM_ERR_INVALID_ARGUMENT);
    assert_eq!(last_error(engine), "time_name is not UTF-8");
    assert_eq!(unsafe { erodem_engine_restart(ptr::null_mut(), t.as_ptr()) }, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    unsafe { erodem_engine_free(engine) };
}

#[test]
fn step_checks_pointers_lengths_values_and_leaves_outputs_alone() {
    let Some(foam) = common::openfoam("step_checks_pointers_lengths_values_and_leaves_outputs_alone") else { return };
    let (case, n) = cavity(&foam);
    let (r, engine) = new_engine(case.path());
    assert_eq!(r, erodem_result::ERODEM_OK, "{}", last_error(ptr::null()));
    let mut b = Buffers::new(n);

    // NULL engine, in, out: the thread-local message names the argument.
    let fluid = b.fluid_in();
    let mut out = b.out();
    assert_eq!(step(ptr::null_mut(), &fluid, &mut out), erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(ptr::null()), "engine is NULL");
    let r = unsafe { erodem_engine_step(engine, 0.0, 1e-4, ptr::null(), &mut out) };
    assert_eq!(r, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(engine), "in is NULL");
    let r = unsafe { erodem_engine_step(engine, 0.0, 1e-4, &fluid, ptr::null_mut()) };
    assert_eq!(r, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(engine), "out is NULL");

    // A NULL array and a NULL output array.
    let mut bad = b.fluid_in();
    bad.curlU = ptr::null();
    assert_eq!(step(engine, &bad, &mut out), erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(engine), "curlU is NULL");
    let mut bad_out = b.out();
    bad_out.Ksl = ptr::null_mut();
    assert_eq!(step(engine, &fluid, &mut bad_out), erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(engine), "out.Ksl is NULL");

    // Wrong lengths: the message names the field, the expected and the actual length.
    let mut bad = b.fluid_in();
    bad.U_len = n;
    assert_eq!(step(engine, &bad, &mut out), erodem_result::ERODEM_ERR_LENGTH);
    assert_eq!(last_error(engine), format!("field U: expected 3*{n} values, got {n}"));
    let mut bad = b.fluid_in();
    bad.p_len = n - 1;
    assert_eq!(step(engine, &bad, &mut out), erodem_result::ERODEM_ERR_LENGTH);
    assert_eq!(last_error(engine), format!("field p: expected {n} values, got {}", n - 1));
    let mut bad_out = b.out();
    bad_out.Sexp_len = n;
    assert_eq!(step(engine, &fluid, &mut bad_out), erodem_result::ERODEM_ERR_LENGTH);
    assert_eq!(last_error(engine), format!("field out.Sexp: expected 3*{n} values, got {n}"));
    let mut bad = b.fluid_in();
    bad.n_cells = n + 1;
    assert_eq!(step(engine, &bad, &mut out), erodem_result::ERODEM_ERR_LENGTH);
    assert!(last_error(engine).contains(&format!("built for {n} cells") ), "{}", last_error(engine));

    // Out-of-range scalars.
    let r = unsafe { erodem_engine_step(engine, 0.0, 0.0, &fluid, &mut out) };
    assert_eq!(r, erodem_result::ERODEM_ERR_INVALID_ARGUMENT);
    assert_eq!(last_error(engine), "dt = 0: must be finite and > 0");
    let mut bad = b.fluid_in();
    bad.rho = -1.0;
    assert_eq!(step(engine, &bad, &mut out), erodem_result::ERODEM_ERR_INVALID_ARGUMENT);
    assert_eq!(last_error(engine), "rho = -1: must be finite and > 0");
    assert!(b.outputs_untouched(), "no output written by a failed call");

    // NaN in U (cell 17, y) and infinity in alpha (cell 399).
    b.u[3 * 17 + 1] = f64::NAN;
    let fluid = b.fluid_in();
    let mut out = b.out();
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_ERR_NON_FINITE);
    assert_eq!(last_error(engine), "field U: non-finite value NaN in cell 17 (component y)");
    b.u[3 * 17 + 1] = 0.5;
    b.alpha[399] = f64::INFINITY;
    let fluid = b.fluid_in();
    let mut out = b.out();
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_ERR_NON_FINITE);
    assert_eq!(last_error(engine), "field alpha: non-finite value inf in cell 399");
    assert!(b.outputs_untouched(), "no output written by a failed call");

    // Truncated messages are NUL-terminated; the full length is returned.
    let mut small = [0x55u8; 8];
    let full = unsafe { erodem_last_error(engine, small.as_mut_ptr().cast(), small.len()) };
    assert_eq!(full, "field alpha: non-finite value inf in cell 399".len());
    assert_eq!(&small, b"field a\0");

    // A good call still works after all that, and keeps the last error.
    b.alpha[399] = 1.0;
    let fluid = b.fluid_in();
    let mut out = b.out();
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_OK);
    assert!(last_error(engine).starts_with("field alpha"));
    unsafe { erodem_engine_free(engine) };
    unsafe { erodem_engine_free(ptr::null_mut()) };
}

/// A test engine that panics on its third step and on write: a bug inside the engine must
/// come back as ERODEM_ERR_PANIC with its message, never unwind into C.
struct PanickingEngine {
    steps: usize,
}

impl CoupledEngine for PanickingEngine {
    fn n_cells(&self) -> usize {
        4
    }
    fn n_particles(&self) -> usize {
        0
    }
    fn time(&self) -> f64 {
        0.0
    }
    fn alpha_pressure(&self) -> bool {
        false
    }
    fn step(&mut self, _fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError> {
        self.steps += 1;
        if self.steps == 3 {
            let index = self.steps + 10;
            // A typical bug: an index out of bounds (the panic message is the standard one).
            out.alpha[index] = 0.0;
        }
        if self.steps == 2 {
            return Err(EngineError::Particle("clump 7 left the mesh through a wall".into()));
        }
        out.alpha.fill(1.0);
        out.ksl.fill(0.0);
        out.sexp.fill(0.0);
        Ok(())
    }
    fn write(&mut self, time_name: &str) -> Result<(), EngineError> {
        panic!("deliberate panic writing {time_name}");
    }
    fn restart(&mut self, time_name: &str) -> Result<(), EngineError> {
        panic!("deliberate panic restarting from {time_name}");
    }
}

#[test]
fn a_panic_in_the_engine_comes_back_as_err_panic_with_its_message() {
    let engine = into_handle(Box::new(PanickingEngine { steps: 0 }));
    let mut b = Buffers::new(4);
    let fluid = b.fluid_in();
    let mut out = b.out();
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_OK);
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_ERR_PARTICLE);
    assert_eq!(last_error(engine), "particles: clump 7 left the mesh through a wall");

    b.alpha_out.fill(SENTINEL);
    let mut out = b.out();
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_ERR_PANIC);
    let msg = last_error(engine);
    assert!(msg.starts_with("panic in the particle engine: index out of bounds: the len is 4 but the index is 13"), "{msg}");
    assert!(b.alpha_out.iter().all(|&v| v == SENTINEL), "no output written by a panicked call");
    assert_eq!(last_error(ptr::null()), msg, "the thread-local message holds it too");

    // The engine state may be half-updated: later steps refuse instead of going on.
    assert_eq!(step(engine, &fluid, &mut out), erodem_result::ERODEM_ERR_PANIC);
    assert!(last_error(engine).contains("an earlier step panicked (index out of bounds"), "{}", last_error(engine));

    let t = CString::new("0.5").unwrap();
    assert_eq!(unsafe { erodem_engine_write(engine, t.as_ptr()) }, erodem_result::ERODEM_ERR_PANIC);
    assert_eq!(last_error(engine), "panic in the particle engine: deliberate panic writing 0.5");
    assert_eq!(unsafe { erodem_engine_restart(engine, t.as_ptr()) }, erodem_result::ERODEM_ERR_PANIC);
    unsafe { erodem_engine_free(engine) };
}

#[test]
fn result_names_cover_every_code() {
    let codes = [
        (erodem_result::ERODEM_OK, "ERODEM_OK", 0),
        (erodem_result::ERODEM_ERR_NULL_ARGUMENT, "ERODEM_ERR_NULL_ARGUMENT", 1),
        (erodem_result::ERODEM_ERR_LENGTH, "ERODEM_ERR_LENGTH", 2),
        (erodem_result::ERODEM_ERR_CASE, "ERODEM_ERR_CASE", 3),
        (erodem_result::ERODEM_ERR_NON_FINITE, "ERODEM_ERR_NON_FINITE", 4),
        (erodem_result::ERODEM_ERR_PARTICLE, "ERODEM_ERR_PARTICLE", 5),
        (erodem_result::ERODEM_ERR_IO, "ERODEM_ERR_IO", 6),
        (erodem_result::ERODEM_ERR_PANIC, "ERODEM_ERR_PANIC", 7),
        (erodem_result::ERODEM_ERR_INVALID_ARGUMENT, "ERODEM_ERR_INVALID_ARGUMENT", 8),
    ];
    for (code, text, number) in codes {
        assert_eq!(name(code), text);
        assert_eq!(code.0, number, "result numbers are part of the ABI");
    }
    assert_eq!(name(erodem_result(99)), "ERODEM_UNKNOWN_RESULT");
    assert_eq!(erodem_abi_version(), ERODEM_ABI_VERSION);
}

#[test]
fn info_rejects_null() {
    let mut info = erodem_info::default();
    assert_eq!(unsafe { erodem_engine_info(ptr::null(), &mut info) }, erodem_result::ERODEM_ERR_NULL_ARGUMENT);
    assert_eq!(last_error(ptr::null()), "engine is NULL");
}
