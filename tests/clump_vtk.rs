//! The VTK writer: files read back by an XML parser (roxmltree, and Python's xml.etree when
//! python3 is installed) give back exactly the values written.

mod common;

use base64::Engine;
use erodem::math::Vec3;
use erodem::output::pvd::PvdSeries;
use erodem::output::vtk::{write_vtp_file, Encoding, PointArray, PointValues};
use erodem::output::OutputError;

/// Decodes one DataArray element into f64 (Float64) or u64 (Int64/UInt64) values.
fn values(node: roxmltree::Node) -> Vec<f64> {
    let text = node.text().unwrap_or("").trim();
    let ty = node.attribute("type").unwrap();
    match node.attribute("format").unwrap() {
        "ascii" => text.split_whitespace().map(|t| t.parse::<f64>().unwrap()).collect(),
        "binary" => {
            let bytes = base64::engine::general_purpose::STANDARD.decode(text).unwrap();
            let len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
            assert_eq!(len, bytes.len() - 8, "byte-count header");
            bytes[8..]
                .chunks(8)
                .map(|c| {
                    let b: [u8; 8] = c.try_into().unwrap();
                    if ty == "Float64" { f64::from_le_bytes(b) } else { u64::from_le_bytes(b) as f64 }
                })
                .collect()
        }
        f => panic!("format {f}"),
    }
}

fn sample() -> (Vec<Vec3>, Vec<f64>, Vec<Vec3>, Vec<u64>) {
    let pts: Vec<Vec3> = (0..7).map(|k| Vec3::new(k as f64 * 0.1, -1.0 / (k as f64 + 3.0), 1e-7 * k as f64)).collect();
    let r: Vec<f64> = (0..7).map(|k| 1.0 / 3.0 + k as f64).collect();
    let v: Vec<Vec3> = (0..7).map(|k| Vec3::new(1.0, std::f64::consts::PI * k as f64, -2.5)).collect();
    let ids: Vec<u64> = (0..7).map(|k| 1000 + 3 * k).collect();
    (pts, r, v, ids)
}

#[test]
fn vtp_round_trips_in_both_encodings() {
    let dir = tempfile::tempdir().unwrap();
    let (pts, r, v, ids) = sample();
    for enc in [Encoding::Ascii, Encoding::Base64] {
        let path = dir.path().join(format!("p_{enc:?}.vtp"));
        let arrays = [
            PointArray { name: "radius", values: PointValues::Scalars(&r) },
            PointArray { name: "velocity", values: PointValues::Vectors(&v) },
            PointArray { name: "id", values: PointValues::Ids(&ids) },
        ];
        write_vtp_file(&path, &pts, &arrays, enc).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let root = doc.root_element();
        assert_eq!(root.attribute("type"), Some("PolyData"));
        let piece = root.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
        assert_eq!(piece.attribute("NumberOfPoints"), Some("7"));
        let array = |name: &str| values(root.descendants().find(|n| n.attribute("Name") == Some(name)).unwrap());
        // Exact: 17 significant digits in ASCII, raw bytes in binary.
        assert_eq!(array("radius"), r);
        assert_eq!(array("velocity"), v.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>());
        assert_eq!(array("id"), ids.iter().map(|&i| i as f64).collect::<Vec<_>>());
        assert_eq!(array("Points"), pts.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>());
        assert_eq!(array("offsets"), (1..=7).map(|k| k as f64).collect::<Vec<_>>());
        python_check(&path, 7);
    }
}

/// Parses the file with Python's xml.etree and counts points and arrays; without python3 the
/// check is skipped loudly, or fails under CI (`common::missing`).
fn python_check(path: &std::path::Path, n: usize) {
    let script = "import sys, xml.etree.ElementTree as E\n\
r = E.parse(sys.argv[1]).getroot()\n\
p = r.find('PolyData/Piece')\n\
print(p.get('NumberOfPoints'), len(r.findall('.//PointData/DataArray')))";
    match std::process::Command::new("python3").arg("-c").arg(script).arg(path).output() {
        Ok(out) if out.status.success() => {
            assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), format!("{n} 3"));
        }
        Ok(out) => panic!("python3 xml.etree rejected the file: {}", String::from_utf8_lossy(&out.stderr)),
        Err(e) => common::missing("python3 xml.etree check of the .vtp", &format!("python3 cannot be started ({e})"), "install python3 (scripts/install)"),
    }
}

#[test]
fn mismatched_array_length_is_an_error() {
    let (pts, _, _, _) = sample();
    let short = [1.0, 2.0];
    let arrays = [PointArray { name: "radius", values: PointValues::Scalars(&short) }];
    let dir = tempfile::tempdir().unwrap();
    let e = write_vtp_file(&dir.path().join("x.vtp"), &pts, &arrays, Encoding::Ascii).unwrap_err();
    assert!(matches!(e, OutputError::LengthMismatch { .. }));
    assert!(e.to_string().contains("'radius' has 2 values but there are 7 points"), "{e}");
}

#[test]
fn pvd_series_lists_times_and_files() {
    let mut s = PvdSeries::new();
    s.push(0.0, "particles_0.vtp");
    s.push(1.5e-3, "particles_1.vtp");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("particles.pvd");
    s.write(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
    let sets: Vec<(f64, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| (n.attribute("timestep").unwrap().parse().unwrap(), n.attribute("file").unwrap().to_string()))
        .collect();
    assert_eq!(sets, s.entries);
}

#[test]
fn clump_command_writes_its_spheres() {
    // The binary end to end: JSON on stdout, and a .vtp with one point per sphere whose radius
    // array sums to the template's.
    let dir = tempfile::tempdir().unwrap();
    let vtp = dir.path().join("c.vtp");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_erodem"))
        .args(["clump", "--aspect-ratio", "3", "--spheres", "10", "--vtk"])
        .arg(&vtp)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["spheres"], 10);
    let text = std::fs::read_to_string(&vtp).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let r = values(doc.descendants().find(|n| n.attribute("Name") == Some("radius")).unwrap());
    assert_eq!(r.len(), 10);
    let t = erodem::particles::ClumpTemplate::cylinder(1e-3, 3.0, 10).unwrap();
    assert_eq!(r, t.radii);
}
