//! Reading `constant/polyMesh`: points, faces (faceList or faceCompactList), owner, neighbour
//! and boundary, ascii or binary, plain or gzip-compressed.

use std::path::{Path, PathBuf};

use super::dictionary::Token;
use super::error::{to_foam, FoamError, PResult};
use super::header::{FoamHeader, Format};
use super::lexer::skip_ws;
use super::list;
use super::parser::{parse_body_tokens, parse_header};
use super::polymesh::{BoundaryPatch, FaceList, PolyMeshData};
use super::source::read_bytes;
use crate::math::Vec3;

/// The polyMesh folder of a case: `case/constant/polyMesh`, or `case` itself when it already
/// holds the mesh files.
pub fn poly_mesh_dir(case_dir: &Path) -> PathBuf {
    let d = case_dir.join("constant").join("polyMesh");
    let here = |n: &str| case_dir.join(n).exists() || case_dir.join(format!("{n}.gz")).exists();
    if !d.exists() && here("points") && here("faces") {
        case_dir.to_path_buf()
    } else {
        d
    }
}

/// Reads the mesh of the case in `case_dir` (see [`poly_mesh_dir`]) and checks that its files
/// agree with each other (sizes, label ranges, patch ranges).
pub fn read_poly_mesh(case_dir: &Path) -> Result<PolyMeshData, FoamError> {
    let dir = poly_mesh_dir(case_dir);
    // The files are independent: read them on two threads (faces is the largest).
    let ((points, faces), ((owner, neighbour), patches)) = rayon::join(
        || rayon::join(|| read_list_file::<Vec3>(&dir.join("points")), || read_faces(&dir.join("faces"))),
        || {
            rayon::join(
                || rayon::join(|| read_list_file::<u32>(&dir.join("owner")), || read_list_file::<u32>(&dir.join("neighbour"))),
                || read_boundary(&dir.join("boundary")),
            )
        },
    );
    let (points, (faces, faces_path)) = (points?, faces?);
    let (owner, neighbour, patches) = (owner?, neighbour?, patches?);
    let mesh = PolyMeshData { points: points.0, faces, owner: owner.0, neighbour: neighbour.0, patches: patches.0 };
    check(&mesh, &dir, &faces_path, &owner.1, &neighbour.1, &patches.1)?;
    Ok(mesh)
}

/// Reads a file that is a header and one counted list of labels (ascii or binary, optionally
/// `.gz`), e.g. decomposePar's `cellProcAddressing`.
pub fn read_labels(path: &Path) -> Result<Vec<u32>, FoamError> {
    read_list_file::<u32>(path).map(|(v, _)| v)
}

/// Reads a file that is a header and one counted list of `T` (points, owner, neighbour).
fn read_list_file<T: list::Item>(path: &Path) -> Result<(Vec<T>, PathBuf), FoamError> {
    let (bytes, actual) = read_bytes(path)?;
    let (header, start) = parse_header(&bytes, &actual)?;
    let body = &bytes[start..];
    let binary = header.format == Format::Binary;
    let r = list::counted::<T>(body, binary).and_then(|(r, v)| end_of_file(r).map(|(r, ())| (r, v)));
    let (_, v) = r.map_err(|e| to_foam(e, &actual, &bytes))?;
    Ok((v, actual))
}

/// After the list: only whitespace and comments.
fn end_of_file(s: &[u8]) -> PResult<'_, ()> {
    let (r, ()) = skip_ws(s)?;
    if r.is_empty() {
        Ok((r, ()))
    } else {
        super::error::cut_fail(r, "the end of the file after the list")
    }
}

/// `faces`: `faceList` (ascii `k(p...)` items) or `faceCompactList` (offsets list, then labels list).
fn read_faces(path: &Path) -> Result<(FaceList, PathBuf), FoamError> {
    let (bytes, actual) = read_bytes(path)?;
    let (header, start) = parse_header(&bytes, &actual)?;
    let body = &bytes[start..];
    let binary = header.format == Format::Binary;
    let faces = match header.class.as_str() {
        "faceCompactList" => {
            let r = list::counted::<u32>(body, binary).and_then(|(r, offsets)| {
                let (r, labels) = list::counted::<u32>(r, binary)?;
                let (r, ()) = end_of_file(r)?;
                Ok((r, (offsets, labels)))
            });
            let (_, (offsets, labels)) = r.map_err(|e| to_foam(e, &actual, &bytes))?;
            let offsets: Vec<usize> = offsets.into_iter().map(|o| o as usize).collect();
            FaceList { offsets: if offsets.is_empty() { vec![0] } else { offsets }, labels }
        }
        "faceList" if !binary => {
            let r = list::ascii_faces(body).and_then(|(r, f)| end_of_file(r).map(|(r, ())| (r, f)));
            r.map_err(|e| to_foam(e, &actual, &bytes))?.1
        }
        other => {
            return Err(FoamError::invalid(
                &actual,
                format!(
                    "faces of class `{other}` in {} format are not supported; expected faceCompactList, or faceList in ascii",
                    fmt_name(&header)
                ),
            ));
        }
    };
    Ok((faces, actual))
}

fn fmt_name(h: &FoamHeader) -> &'static str {
    match h.format {
        Format::Ascii => "ascii",
        Format::Binary => "binary",
    }
}

/// `boundary`: `N ( name { type ..; nFaces ..; startFace ..; inGroups N(..); } ... )`.
fn read_boundary(path: &Path) -> Result<(Vec<BoundaryPatch>, PathBuf), FoamError> {
    let (bytes, actual) = read_bytes(path)?;
    let (header, start) = parse_header(&bytes, &actual)?;
    let (tokens, _warnings) = parse_body_tokens(&bytes, &bytes[start..], &actual, header.format == Format::Binary)?;
    let items = match tokens.as_slice() {
        [Token::Label(_), Token::List(items)] | [Token::List(items)] => items,
        _ => return Err(FoamError::invalid(&actual, "expected the patch list `N ( name { ... } ... )` after the header")),
    };
    if let [Token::Label(n), _] = tokens.as_slice() {
        if *n as usize != items.len() / 2 {
            return Err(FoamError::invalid(
                &actual,
                format!("the list announces {n} patches but holds {} name/dictionary pairs", items.len() / 2),
            ));
        }
    }
    let mut patches = Vec::new();
    for pair in items.chunks(2) {
        let (name, d) = match pair {
            [Token::Word(n), Token::Dict(d)] => (n, d),
            _ => return Err(FoamError::invalid(&actual, "each patch must be `name { ... }`")),
        };
        let count = |key: &str| -> Result<usize, FoamError> {
            let v = d.label(key)?;
            usize::try_from(v).map_err(|_| d.entry(key).map_or_else(|e| e, |e| e.error("must not be negative")))
        };
        let in_groups = match d.get("inGroups") {
            None => Vec::new(),
            Some(e) => match e.as_tokens()? {
                [Token::Label(_), Token::List(g)] | [Token::List(g)] => g
                    .iter()
                    .map(|t| match t {
                        Token::Word(w) | Token::Str(w) => Ok(w.clone()),
                        _ => Err(e.error("expected a list of group names")),
                    })
                    .collect::<Result<_, _>>()?,
                _ => return Err(e.error("expected a list of group names `N(name ...)`")),
            },
        };
        patches.push(BoundaryPatch {
            name: name.clone(),
            kind: d.word("type")?.to_string(),
            start: count("startFace")?,
            n_faces: count("nFaces")?,
            in_groups,
        });
    }
    Ok((patches, actual))
}

/// Consistency checks so that later code can index without panicking.
fn check(m: &PolyMeshData, dir: &Path, faces: &Path, owner: &Path, neighbour: &Path, boundary: &Path) -> Result<(), FoamError> {
    let nf = m.faces.len();
    let o = &m.faces.offsets;
    if o.first() != Some(&0) || o.windows(2).any(|w| w[1] < w[0]) || o.last() != Some(&m.faces.labels.len()) {
        return Err(FoamError::invalid(faces, "face offsets must start at 0, never decrease and end at the number of labels"));
    }
    if let Some(p) = m.faces.labels.iter().find(|&&p| p as usize >= m.points.len()) {
        return Err(FoamError::invalid(faces, format!("point label {p} out of range: the mesh has {} points", m.points.len())));
    }
    if m.owner.len() != nf {
        return Err(FoamError::invalid(owner, format!("{} owners for {nf} faces", m.owner.len())));
    }
    if m.neighbour.len() > nf {
        return Err(FoamError::invalid(neighbour, format!("{} neighbours for only {nf} faces", m.neighbour.len())));
    }
    let mut next = m.neighbour.len();
    for p in &m.patches {
        if p.start != next || p.start.checked_add(p.n_faces).is_none_or(|e| e > nf) {
            return Err(FoamError::invalid(
                boundary,
                format!(
                    "patch `{}` (startFace {}, nFaces {}) does not follow on at face {next} within {nf} faces",
                    p.name, p.start, p.n_faces
                ),
            ));
        }
        next = p.start + p.n_faces;
    }
    if next != nf && !m.patches.is_empty() {
        return Err(FoamError::invalid(boundary, format!("patches end at face {next} but the mesh has {nf} faces")));
    }
    let _ = dir;
    Ok(())
}
