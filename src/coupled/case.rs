//! The two facts the coupling layer needs from an OpenFOAM case before the full case reader
//! (`crate::foam`) takes over: the cell count of `constant/polyMesh` and the engine name in
//! `constant/demProperties`. Deliberately small and isolated so it can be swapped for the nom
//! parser without touching the ABI.

use std::io::Read;
use std::path::{Path, PathBuf};

/// What can be wrong with a case as the coupling layer reads it.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The case has no mesh (or is not a case directory at all).
    #[error("{path}: no polyMesh here; run blockMesh (or decomposePar) first, and pass the case directory (for a parallel run, the processor directory)")]
    NoMesh { path: PathBuf },
    /// A file exists but cannot be read.
    #[error("{path}: {source}")]
    Io { path: PathBuf, #[source] source: std::io::Error },
    /// The owner file states no cell count and its list could not be read.
    #[error("{path}: {what}")]
    Owner { path: PathBuf, what: String },
    /// `constant/demProperties` is missing.
    #[error("{path}: not found; every coupled case needs constant/demProperties (for a run without particles: `engine particleFree;`)")]
    NoDemProperties { path: PathBuf },
    /// `constant/demProperties` names no engine.
    #[error("{path}: no `engine` entry; add one of: {valid}")]
    NoEngine { path: PathBuf, valid: String },
}

/// Number of cells of the mesh in `case/constant/polyMesh`.
///
/// Reads the `note "nPoints:.. nCells:.. ..."` that blockMesh, snappyHexMesh and decomposePar
/// write into the FoamFile header of `owner`; without it, counts from the ascii owner and
/// neighbour lists (cells = 1 + the largest cell label). `owner.gz` is read as well.
pub fn cell_count(case: &Path) -> Result<usize, CaseError> {
    let mesh = case.join("constant").join("polyMesh");
    let owner = read_text(&mesh.join("owner"))?.ok_or_else(|| CaseError::NoMesh { path: mesh.clone() })?;
    if let Some(n) = note_cells(&owner) {
        return Ok(n);
    }
    let owner_path = mesh.join("owner");
    let mut max = max_label(&owner).map_err(|what| CaseError::Owner { path: owner_path.clone(), what })?;
    if let Some(neighbour) = read_text(&mesh.join("neighbour"))? {
        let m = max_label(&neighbour).map_err(|what| CaseError::Owner { path: mesh.join("neighbour"), what })?;
        max = max.max(m);
    }
    max.map(|m| m + 1).ok_or(CaseError::Owner { path: owner_path, what: "the owner list is empty".into() })
}

/// The `engine <name>;` entry of `case/constant/demProperties` (top level, comments ignored).
pub fn engine_name(case: &Path, valid: &[&str]) -> Result<String, CaseError> {
    let path = case.join("constant").join("demProperties");
    let text = read_text(&path)?.ok_or_else(|| CaseError::NoDemProperties { path: path.clone() })?;
    top_level_word(&strip_comments(&text), "engine")
        .ok_or_else(|| CaseError::NoEngine { path, valid: valid.join(", ") })
}

/// Reads `path` or `path.gz`; `None` when neither exists.
fn read_text(path: &Path) -> Result<Option<String>, CaseError> {
    let io = |p: &Path, source| CaseError::Io { path: p.to_path_buf(), source };
    if path.is_file() {
        let bytes = std::fs::read(path).map_err(|e| io(path, e))?;
        return Ok(Some(String::from_utf8_lossy(&bytes).into_owned()));
    }
    let mut gz = path.as_os_str().to_owned();
    gz.push(".gz");
    let gz = PathBuf::from(gz);
    if gz.is_file() {
        let file = std::fs::File::open(&gz).map_err(|e| io(&gz, e))?;
        let mut bytes = Vec::new();
        flate2::read::GzDecoder::new(file).read_to_end(&mut bytes).map_err(|e| io(&gz, e))?;
        return Ok(Some(String::from_utf8_lossy(&bytes).into_owned()));
    }
    Ok(None)
}

/// `nCells:N` inside the header's `note` string.
fn note_cells(text: &str) -> Option<usize> {
    let header_end = text.find('}')?;
    let header = &text[..header_end];
    let note = &header[header.find("note")?..];
    let at = note.find("nCells:")? + "nCells:".len();
    let digits: String = note[at..].trim_start().chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// Largest label of an ascii `labelList` file (`N ( a b c ... )`, after the FoamFile header).
fn max_label(text: &str) -> Result<Option<usize>, String> {
    let body = strip_comments(text);
    let body = match body.find("FoamFile") {
        Some(at) => {
            let close = body[at..].find('}').ok_or("unterminated FoamFile header")?;
            body[at + close + 1..].to_string()
        }
        None => body,
    };
    if body.contains("binary") || !body.contains('(') {
        return Err("no nCells note in the header and the list is not ascii; rewrite the mesh with `foamFormatConvert` (writeFormat ascii) or with a mesh tool that writes the note".into());
    }
    let open = body.find('(').ok_or("no list found")?;
    let close = body.rfind(')').ok_or("unterminated list")?;
    let mut max = None;
    for token in body[open + 1..close].split_whitespace() {
        let v: usize = token.parse().map_err(|_| format!("`{token}` is not a cell label"))?;
        max = Some(max.map_or(v, |m: usize| m.max(v)));
    }
    Ok(max)
}

/// The text with `//` and `/* */` comments removed.
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.find('\n').map_or("", |i| &r[i..]);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.find("*/").map_or("", |i| &r[i + 2..]);
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// Value of `key value;` at brace depth 0.
fn top_level_word(text: &str, key: &str) -> Option<String> {
    let mut depth = 0usize;
    let mut tokens = Vec::new();
    let mut current = String::new();
    for c in text.chars() {
        match c {
            '{' | '}' | ';' => {
                if !current.is_empty() {
                    tokens.push((depth, std::mem::take(&mut current)));
                }
                if c == '{' {
                    depth += 1;
                } else if c == '}' {
                    depth = depth.saturating_sub(1);
                } else {
                    tokens.push((depth, ";".into()));
                }
            }
            c if c.is_whitespace() => {
                if !current.is_empty() {
                    tokens.push((depth, std::mem::take(&mut current)));
                }
            }
            c => current.push(c),
        }
    }
    tokens.windows(3).find_map(|w| {
        (w[0].0 == 0 && w[0].1 == key && w[2].1 == ";").then(|| w[1].1.clone())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn note_of_a_blockmesh_header() {
        let text = "FoamFile\n{\n    version 2.0;\n    note \"nPoints:882  nCells:400  nFaces:1640  nInternalFaces:760\";\n    object owner;\n}\n1640\n(\n0\n)";
        assert_eq!(note_cells(text), Some(400));
    }

    #[test]
    fn engine_entry_at_top_level_only() {
        let text = strip_comments("// engine wrong;\nsub { engine inner; }\n/* engine x; */ engine   particleFree ;\n");
        assert_eq!(top_level_word(&text, "engine").as_deref(), Some("particleFree"));
    }

    #[test]
    fn max_label_of_an_ascii_list() {
        let text = "FoamFile { object owner; }\n5\n(\n0 3 1 7 2\n)\n";
        assert_eq!(max_label(text), Ok(Some(7)));
    }
}
