//! The header is the contract: what a C and a C++ compiler see in `coupling-lib/include/erodem.h`
//! must be what Rust (bindgen's types) and the built library implement. bindgen's own
//! compile-time asserts check the generated layouts against libclang; this test checks them
//! against gcc and g++, the compilers wmake uses, and calls the cdylib from a C program.

mod common;

use std::mem::{align_of, offset_of, size_of};
use std::path::Path;
use std::process::Command;

use erodem::ffi::sys::*;

const HEADER_DIR: &str = "coupling-lib/include";

/// C program printing `name value` lines: the version macro, sizes, alignments and offsets.
const PROBE: &str = r#"
#include "erodem.h"
#include <stdio.h>
#include <stddef.h>
#define S(T) printf("size " #T " %zu\nalign " #T " %zu\n", sizeof(T), (size_t)_Alignof(T));
#define O(T, f) printf("offset " #T "." #f " %zu\n", offsetof(T, f));
int main(void) {
    printf("header_version %d\n", ERODEM_ABI_VERSION);
    S(erodem_result) S(erodem_fluid_in) S(erodem_coupling_out) S(erodem_info) S(erodem_parallel)
    O(erodem_fluid_in, n_cells) O(erodem_fluid_in, U) O(erodem_fluid_in, U_len)
    O(erodem_fluid_in, p) O(erodem_fluid_in, gradP) O(erodem_fluid_in, curlU)
    O(erodem_fluid_in, DUDt) O(erodem_fluid_in, alpha) O(erodem_fluid_in, alpha_len)
    O(erodem_fluid_in, rho) O(erodem_fluid_in, nu)
    O(erodem_coupling_out, alpha) O(erodem_coupling_out, Ksl) O(erodem_coupling_out, Sexp)
    O(erodem_coupling_out, Sexp_len)
    O(erodem_info, n_cells) O(erodem_info, n_particles) O(erodem_info, n_steps)
    O(erodem_info, time) O(erodem_info, dem_seconds) O(erodem_info, exchange_seconds)
    O(erodem_info, alpha_pressure) O(erodem_info, comm_seconds) O(erodem_info, rank)
    O(erodem_info, n_ranks)
    O(erodem_parallel, rank) O(erodem_parallel, n_ranks) O(erodem_parallel, exchange)
    O(erodem_parallel, ctx)
#ifdef LINKED
    printf("library_version %u\n", erodem_abi_version());
    printf("name_7 %s\n", erodem_result_name(ERODEM_ERR_PANIC));
#endif
    return 0;
}
"#;

/// Compiles PROBE with gcc (optionally linked to liberodem.so in `lib_dir`), runs it, returns
/// its `name value` lines.
fn probe(dir: &Path, lib_dir: Option<&Path>) -> Vec<(String, String)> {
    let src = dir.join("probe.c");
    std::fs::write(&src, PROBE).unwrap();
    let exe = dir.join("probe");
    let mut cc = Command::new("gcc");
    cc.args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .arg(format!("-I{}", common::repo_root().join(HEADER_DIR).display()))
        .arg(&src)
        .arg("-o")
        .arg(&exe);
    if let Some(lib) = lib_dir {
        cc.arg("-DLINKED").arg(format!("-L{}", lib.display())).arg("-lerodem").arg(format!("-Wl,-rpath,{}", lib.display()));
    }
    let out = cc.output().expect("gcc (scripts/install installs g++)");
    assert!(out.status.success(), "gcc failed on erodem.h:\n{}", String::from_utf8_lossy(&out.stderr));
    let run = Command::new(&exe).output().unwrap();
    assert!(run.status.success(), "probe failed: {}", String::from_utf8_lossy(&run.stderr));
    String::from_utf8(run.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let (k, v) = l.rsplit_once(' ').unwrap();
            (k.to_string(), v.to_string())
        })
        .collect()
}

fn value(lines: &[(String, String)], key: &str) -> usize {
    lines.iter().find(|(k, _)| k == key).unwrap_or_else(|| panic!("probe printed no `{key}`")).1.parse().unwrap()
}

#[test]
fn gcc_sees_the_layouts_and_version_rust_implements() {
    let dir = tempfile::tempdir().unwrap();
    let c = probe(dir.path(), None);
    assert_eq!(value(&c, "header_version") as u32, erodem::ffi::ABI_VERSION);
    assert_eq!(value(&c, "header_version") as u32, erodem_abi_version_rust());

    assert_eq!(value(&c, "size erodem_result"), size_of::<erodem_result>(), "enum passed as unsigned int");
    assert_eq!(value(&c, "size erodem_fluid_in"), size_of::<erodem_fluid_in>());
    assert_eq!(value(&c, "align erodem_fluid_in"), align_of::<erodem_fluid_in>());
    assert_eq!(value(&c, "size erodem_coupling_out"), size_of::<erodem_coupling_out>());
    assert_eq!(value(&c, "align erodem_coupling_out"), align_of::<erodem_coupling_out>());
    assert_eq!(value(&c, "size erodem_info"), size_of::<erodem_info>());
    assert_eq!(value(&c, "align erodem_info"), align_of::<erodem_info>());
    assert_eq!(value(&c, "size erodem_parallel"), size_of::<erodem_parallel>());
    assert_eq!(value(&c, "align erodem_parallel"), align_of::<erodem_parallel>());

    let offsets = [
        ("offset erodem_fluid_in.n_cells", offset_of!(erodem_fluid_in, n_cells)),
        ("offset erodem_fluid_in.U", offset_of!(erodem_fluid_in, U)),
        ("offset erodem_fluid_in.U_len", offset_of!(erodem_fluid_in, U_len)),
        ("offset erodem_fluid_in.p", offset_of!(erodem_fluid_in, p)),
        ("offset erodem_fluid_in.gradP", offset_of!(erodem_fluid_in, gradP)),
        ("offset erodem_fluid_in.curlU", offset_of!(erodem_fluid_in, curlU)),
        ("offset erodem_fluid_in.DUDt", offset_of!(erodem_fluid_in, DUDt)),
        ("offset erodem_fluid_in.alpha", offset_of!(erodem_fluid_in, alpha)),
        ("offset erodem_fluid_in.alpha_len", offset_of!(erodem_fluid_in, alpha_len)),
        ("offset erodem_fluid_in.rho", offset_of!(erodem_fluid_in, rho)),
        ("offset erodem_fluid_in.nu", offset_of!(erodem_fluid_in, nu)),
        ("offset erodem_coupling_out.alpha", offset_of!(erodem_coupling_out, alpha)),
        ("offset erodem_coupling_out.Ksl", offset_of!(erodem_coupling_out, Ksl)),
        ("offset erodem_coupling_out.Sexp", offset_of!(erodem_coupling_out, Sexp)),
        ("offset erodem_coupling_out.Sexp_len", offset_of!(erodem_coupling_out, Sexp_len)),
        ("offset erodem_info.n_cells", offset_of!(erodem_info, n_cells)),
        ("offset erodem_info.n_particles", offset_of!(erodem_info, n_particles)),
        ("offset erodem_info.n_steps", offset_of!(erodem_info, n_steps)),
        ("offset erodem_info.time", offset_of!(erodem_info, time)),
        ("offset erodem_info.dem_seconds", offset_of!(erodem_info, dem_seconds)),
        ("offset erodem_info.exchange_seconds", offset_of!(erodem_info, exchange_seconds)),
        ("offset erodem_info.alpha_pressure", offset_of!(erodem_info, alpha_pressure)),
        ("offset erodem_info.comm_seconds", offset_of!(erodem_info, comm_seconds)),
        ("offset erodem_info.rank", offset_of!(erodem_info, rank)),
        ("offset erodem_info.n_ranks", offset_of!(erodem_info, n_ranks)),
        ("offset erodem_parallel.rank", offset_of!(erodem_parallel, rank)),
        ("offset erodem_parallel.n_ranks", offset_of!(erodem_parallel, n_ranks)),
        ("offset erodem_parallel.exchange", offset_of!(erodem_parallel, exchange)),
        ("offset erodem_parallel.ctx", offset_of!(erodem_parallel, ctx)),
    ];
    for (key, rust) in offsets {
        assert_eq!(value(&c, key), rust, "{key}: gcc and Rust disagree");
    }
}


fn erodem_abi_version_rust() -> u32 {
    erodem::ffi::api::erodem_abi_version()
}

#[test]
fn header_compiles_as_cxx11_with_wmake_flags() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("probe.C");
    // Inside a namespace-free C++ TU, as erodemEngine.C includes it; extern "C" linkage checked
    // by taking the functions' addresses with C signatures.
    std::fs::write(
        &src,
        "#include \"erodem.h\"\nextern \"C\" { typedef uint32_t (*version_fn)(void); }\nversion_fn f = &erodem_abi_version;\nint main() { return ERODEM_OK; }\n",
    )
    .unwrap();
    let out = Command::new("g++")
        .args(["-std=c++11", "-m64", "-Wall", "-Wextra", "-Werror", "-fsyntax-only"])
        .arg(format!("-I{}", common::repo_root().join(HEADER_DIR).display()))
        .arg(&src)
        .output()
        .expect("g++");
    assert!(out.status.success(), "g++ -std=c++11 failed on erodem.h:\n{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_c_program_linked_to_the_cdylib_sees_the_same_version() {
    // The cdylib with its SONAME, as coupling-lib links it; built with the test profile, which
    // reuses what `cargo test` compiled (a release build would compile everything again).
    let lib_dir = common::test_profile_cdylib().parent().unwrap().to_path_buf();
    let lib = lib_dir.join("liberodem.so");
    assert!(lib.is_file(), "no {}", lib.display());
    let soname = Command::new("readelf").arg("-d").arg(&lib).output().map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    if let Ok(dynamic) = soname {
        assert!(dynamic.contains("Library soname: [liberodem.so]"), "liberodem.so has no SONAME:\n{dynamic}");
    }
    let dir = tempfile::tempdir().unwrap();
    let c = probe(dir.path(), Some(&lib_dir));
    assert_eq!(value(&c, "library_version"), value(&c, "header_version"), "library and header versions");
    assert_eq!(c.iter().find(|(k, _)| k == "name_7").unwrap().1, "ERODEM_ERR_PANIC");
}
