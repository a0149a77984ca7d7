//! polyMesh reading checked against what OpenFOAM itself says: the counts in the `owner` file's
//! header note (written by OpenFOAM) and checkMesh's "Mesh stats" and patch table.

mod common;

use std::path::{Path, PathBuf};

use erodem::foam::{read_poly_mesh, PolyMeshData};

fn corpus(name: &str) -> PathBuf {
    common::repo_root().join("tests/corpus").join(name)
}

/// `nPoints:882  nCells:400  nFaces:1640  nInternalFaces:760` from the owner file's header.
fn owner_note(case: &Path) -> [usize; 4] {
    let dir = case.join("constant/polyMesh");
    let bytes = match std::fs::read(dir.join("owner")) {
        Ok(b) => b,
        Err(_) => erodem::foam::read_bytes(&dir.join("owner")).expect("owner").0,
    };
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(2000)]).into_owned();
    let get = |k: &str| -> usize {
        let i = text.find(k).unwrap_or_else(|| panic!("{k} in owner note")) + k.len();
        text[i..].chars().take_while(char::is_ascii_digit).collect::<String>().parse().unwrap()
    };
    [get("nPoints:"), get("nCells:"), get("nFaces:"), get("nInternalFaces:")]
}

/// checkMesh's counts (points, faces, internal faces, cells) and (name, faces) per patch.
fn checkmesh_counts(log: &str) -> ([usize; 4], Vec<(String, usize)>) {
    let c = common::CheckMesh::parse(log);
    ([c.points, c.faces, c.internal_faces, c.cells], c.patches)
}

fn counts(m: &PolyMeshData) -> [usize; 4] {
    [m.points.len(), m.faces.len(), m.n_internal_faces(), m.n_cells()]
}

#[test]
fn cavity_ascii_counts_match_owner_note() {
    let case = corpus("cavity-ascii");
    let m = read_poly_mesh(&case).unwrap_or_else(|e| panic!("{e}"));
    let [np, nc, nf, ni] = owner_note(&case);
    assert_eq!(counts(&m), [np, nf, ni, nc]);
    assert_eq!(
        m.patches.iter().map(|p| (p.name.as_str(), p.kind.as_str(), p.start, p.n_faces)).collect::<Vec<_>>(),
        vec![("movingWall", "wall", 760, 20), ("fixedWalls", "wall", 780, 60), ("frontAndBack", "empty", 840, 800)]
    );
    assert_eq!(m.patches[0].in_groups, vec!["wall".to_string()]);
    // Every cavity cell is a hexahedron: 6 faces of 4 points each.
    assert!(m.faces.iter().all(|f| f.len() == 4));
    // Points span the cavity's box 0.1 m x 0.1 m x 0.01 m (blockMeshDict: convertToMeters 0.1).
    let max = m.points.iter().fold(erodem::math::Vec3::zeros(), |a, p| a.sup(p));
    assert!((max - erodem::math::Vec3::new(0.1, 0.1, 0.01)).norm() < 1e-12, "{max:?}");
}

#[test]
fn cavity_binary_equals_ascii() {
    let a = read_poly_mesh(&corpus("cavity-ascii")).unwrap_or_else(|e| panic!("{e}"));
    let b = read_poly_mesh(&corpus("cavity-binary")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(counts(&a), counts(&b));
    assert_eq!(a.faces, b.faces);
    assert_eq!(a.owner, b.owner);
    assert_eq!(a.neighbour, b.neighbour);
    assert_eq!(a.patches, b.patches);
    // ascii points are written with 6 significant digits (writePrecision 6): compare to that.
    for (p, q) in a.points.iter().zip(&b.points) {
        assert!((p - q).norm() <= 1e-6 * q.norm().max(1e-3), "{p:?} vs {q:?}");
    }
}

#[test]
fn cavity_counts_match_checkmesh() {
    let Some(of) = common::openfoam("cavity_counts_match_checkmesh") else { return };
    let case = of.tutorial("incompressible/icoFoam/cavity/cavity");
    of.run(case.path(), "blockMesh", &[]);
    let log = of.run(case.path(), "checkMesh", &[]);
    let (c, patches) = checkmesh_counts(&log);
    let m = read_poly_mesh(case.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(counts(&m), c);
    assert_eq!(m.patches.iter().map(|p| (p.name.clone(), p.n_faces)).collect::<Vec<_>>(), patches);
}

#[test]
fn cavity_gzip_equals_ascii() {
    let a = read_poly_mesh(&corpus("cavity-ascii")).unwrap();
    let g = read_poly_mesh(&corpus("cavity-gzip")).unwrap_or_else(|e| panic!("{e}"));
    assert!(corpus("cavity-gzip/constant/polyMesh/points.gz").exists());
    assert_eq!(a, g);
}

/// blockMesh output of pitzDaily, then the same mesh converted to binary by foamFormatConvert:
/// both parse, agree with each other and with checkMesh's counts and patch sizes.
#[test]
fn pitz_daily_ascii_binary_and_checkmesh_agree() {
    let Some(of) = common::openfoam("pitz_daily_ascii_binary_and_checkmesh_agree") else { return };
    let case = of.tutorial("incompressible/simpleFoam/pitzDaily");
    of.run(case.path(), "blockMesh", &[]);
    let (c, patches) = checkmesh_counts(&of.run(case.path(), "checkMesh", &[]));
    let ascii = read_poly_mesh(case.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(counts(&ascii), c);
    assert_eq!(ascii.patches.iter().map(|p| (p.name.clone(), p.n_faces)).collect::<Vec<_>>(), patches);

    let control = case.path().join("system/controlDict");
    let text = std::fs::read_to_string(&control).unwrap();
    let text = text.replace("writeFormat     ascii;", "writeFormat     binary;");
    assert!(text.contains("writeFormat     binary;"), "controlDict layout changed");
    std::fs::write(&control, text).unwrap();
    of.run(case.path(), "foamFormatConvert", &["-constant"]);
    let head = std::fs::read(case.path().join("constant/polyMesh/points")).unwrap();
    assert!(String::from_utf8_lossy(&head[..800]).contains("format      binary;"), "the conversion did not write binary");
    let binary = read_poly_mesh(case.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(counts(&binary), c);
    assert_eq!(
        (&ascii.faces, &ascii.owner, &ascii.neighbour, &ascii.patches),
        (&binary.faces, &binary.owner, &binary.neighbour, &binary.patches)
    );
    // ascii points carry 6 significant digits; binary ones are exact.
    for (p, q) in ascii.points.iter().zip(&binary.points) {
        assert!((p - q).norm() <= 1e-6 * q.norm().max(1e-3), "{p:?} vs {q:?}");
    }
}

/// `faceCompactList` in ascii (what OpenFOAM writes for some meshes): offsets then labels.
#[test]
fn ascii_face_compact_list_equals_face_list() {
    let a = read_poly_mesh(&corpus("cavity-ascii")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("constant/polyMesh");
    common::copy_tree(&corpus("cavity-ascii/constant/polyMesh"), &mesh);
    let list = |v: Vec<String>| format!("{}\n(\n{}\n)\n", v.len(), v.join("\n"));
    let text = format!(
        "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class faceCompactList;\n    object faces;\n}}\n\n{}\n{}",
        list(a.faces.offsets.iter().map(|o| o.to_string()).collect()),
        list(a.faces.labels.iter().map(|o| o.to_string()).collect())
    );
    std::fs::write(mesh.join("faces"), text).unwrap();
    let c = read_poly_mesh(dir.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a, c);
}

#[test]
fn inconsistent_mesh_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("constant/polyMesh");
    common::copy_tree(&corpus("cavity-ascii/constant/polyMesh"), &mesh);
    let faces = std::fs::read_to_string(mesh.join("faces")).unwrap().replacen("4(1 22 463 442)", "4(1 22 463 9999)", 1);
    std::fs::write(mesh.join("faces"), faces).unwrap();
    let e = read_poly_mesh(dir.path()).unwrap_err().to_string();
    assert!(e.contains("polyMesh/faces") && e.contains("9999") && e.contains("882 points"), "{e}");
    let e = read_poly_mesh(&dir.path().join("nowhere")).unwrap_err().to_string();
    assert!(e.contains("nowhere/constant/polyMesh/points"), "{e}");
}

/// The project's elbow (`foam-case/elbow`), coarse mesh through its `Allrun --mesh-only`: the
/// parsed counts and patches agree with checkMesh's.
#[test]
fn elbow_coarse_matches_checkmesh() {
    let Some(of) = common::openfoam("elbow_coarse_matches_checkmesh") else { return };
    let case = of.repo_case("foam-case/elbow");
    let status = std::process::Command::new("bash")
        .arg(case.path().join("Allrun"))
        .args(["--mesh", "coarse", "--mesh-only"])
        .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
        .output()
        .expect("bash");
    assert!(status.status.success(), "Allrun --mesh-only failed: {}", String::from_utf8_lossy(&status.stderr));
    let (c, patches) = checkmesh_counts(&std::fs::read_to_string(case.path().join("log.checkMesh")).unwrap());
    let ascii = read_poly_mesh(case.path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(counts(&ascii), c);
    assert_eq!(ascii.patches.iter().map(|p| (p.name.clone(), p.n_faces)).collect::<Vec<_>>(), patches);
    for name in ["inletPipe", "bend", "outletPipe"] {
        assert_eq!(ascii.patch(name).map(|p| p.kind.as_str()), Some("wall"), "{name}");
    }
}
