//! No silent wrong answers (issue 15 §5): inputs that used to be dropped, guessed or counted
//! without a word are refused with the file and key, or said in the log and counted.
//! None of these needs OpenFOAM (box meshes built in code, the corpus cavity).


use std::path::Path;

use erodem::dem::{DemConfig, DemError};
use erodem::foam::parse_dictionary;

fn config(text: &str) -> Result<DemConfig, DemError> {
    let dict = parse_dictionary(text.as_bytes(), Path::new("constant/demProperties")).expect("dictionary");
    DemConfig::from_dictionary(&dict)
}

/// `ganserK1` is an option of `drag Ganser;`; with another law (given or the default) it was
/// dropped by `DragLaw::with_ganser_k1`. Now refused, naming the key, its line and the law.
#[test]
fn ganser_k1_with_another_drag_law_is_refused() {
    let deck = |forces: &str| format!("timeStep 1e-5; endTime 1;\nfluid {{ type uniform; U (1 0 0);\n forces {{ {forces} }} }}\n");
    let e = config(&deck("drag HaiderLevenspiel; ganserK1 projectedArea;")).unwrap_err().to_string();
    assert!(e.contains("ganserK1") && e.contains("HaiderLevenspiel") && e.contains("drag Ganser"), "{e}");
    assert!(e.contains("line 3"), "the error names the line: {e}");
    let e = config(&deck("ganserK1 isometric;")).unwrap_err().to_string();
    assert!(e.contains("ganserK1") && e.contains("(the default)"), "{e}");
    for k1 in ["isometric", "projectedArea"] {
        config(&deck(&format!("drag Ganser; ganserK1 {k1};"))).unwrap_or_else(|e| panic!("{k1}: {e}"));
    }
}
