//! The fluid halo of the decomposed mode (`coupled::decomposed::halo`, docs/parallel.md "The
//! fluid halo") on the elbow's meshes: the plans of all ranks agree (what rank r sends rank k
//! is, cell for cell, what k expects from r), every rank holds its own cells and the cells in
//! reach of them, and the bytes of fluid fields a rank receives per fluid step, printed with
//! `--nocapture` against the all-gather's (docs/parallel.md's scaling section).
//!
//! The decompositions are decomposePar's `simple` (N 1 1), N slabs along x, as
//! `foam-case/elbow/Allrun --np N` writes them; the bodies the elbow's (Ar 2 cylinders of
//! 1 mm, 8 spheres, Verlet skin 0.1 diameters, the default). The coarse mesh is the committed
//! one (`foam-case/elbow/fallback/coarse`); `ERODEM_HALO_PAPER_CASE=<case>` adds a case with
//! the paper mesh (`foam-case/elbow/Allrun --mesh paper --mesh-only` in a copy).

mod common;

use std::path::Path;

use erodem::coupled::decomposed::{HaloPlan, HaloReach};
use erodem::coupled::parallel::Decomposition;
use erodem::coupling::sampling::SamplingStencil;
use erodem::mesh::Mesh;
use erodem::particles::ClumpTemplate;

/// Doubles per cell and per message header of the fluid exchange (`coupled::parallel`).
const PER_CELL: usize = 14;
const HEADER: usize = 4;

/// Decomposes `case` (its `constant/polyMesh`) into `n` slabs along x with decomposePar.
fn decompose(foam: &common::OpenFoam, case: &Path, n: usize) {
    std::fs::write(
        case.join("system/decomposeParDict"),
        format!("FoamFile {{ version 2.0; format ascii; class dictionary; object decomposeParDict; }}\nnumberOfSubdomains {n};\nmethod simple;\nsimpleCoeffs {{ n ({n} 1 1); delta 0.001; }}\n"),
    )
    .unwrap();
    foam.run(case, "decomposePar", &["-force"]);
}

/// The plans of every rank of `case` decomposed into `n`; checks them and prints the sizes.
fn measure(foam: &common::OpenFoam, case: &Path, name: &str, n: usize) {
    decompose(foam, case, n);
    let mesh = Mesh::read(case).unwrap();
    let n_cells = mesh.n_cells();
    let decomposition = Decomposition::read(case, n, n_cells).unwrap();
    let mut cell_rank = vec![0u32; n_cells];
    for (k, cells) in decomposition.cells.iter().enumerate() {
        for &c in cells {
            cell_rank[c as usize] = k as u32;
        }
    }
    let stencil = SamplingStencil::new(&mesh).unwrap();
    let clump = ClumpTemplate::cylinder(1e-3, 2.0, 8).unwrap();
    let reach = HaloReach::new(0.1e-3, clump.bounding_radius);
    // Rank 0 writes, and reads the inlet's cell velocities then.
    let inlet = mesh.patches().iter().find(|p| p.name == "inlet").expect("the elbow's inlet patch");
    let inlet_cells: Vec<u32> = (inlet.start..inlet.start + inlet.n_faces).map(|f| mesh.owner()[f]).collect();
    let plans: Vec<HaloPlan> = (0..n).map(|r| HaloPlan::new(&mesh, &stencil, &decomposition, &cell_rank, r, reach, &inlet_cells, None)).collect();
    assert!(inlet_cells.iter().all(|&c| plans[0].cells.held[c as usize]), "{name}, N = {n}: rank 0 holds the inlet's cells");
    let centres = mesh.cell_centres();
    for (r, plan) in plans.iter().enumerate() {
        // What r sends k is what k expects from r, in the same order.
        for (k, other) in plans.iter().enumerate() {
            if k == r {
                assert!(plan.send[k].is_empty() && plan.recv[k].is_empty());
                continue;
            }
            let sent: Vec<u32> = plan.send[k].iter().map(|&i| decomposition.cells[r][i as usize]).collect();
            assert_eq!(sent, other.recv[r], "{name}, N = {n}: rank {r}'s cells for rank {k}");
        }
        // Holds its own cells and what it receives, nothing else.
        let received: usize = plan.recv.iter().map(Vec::len).sum();
        assert_eq!(plan.sizes[r], (decomposition.cells[r].len(), received), "{name}, N = {n}, rank {r}: sizes");
        assert_eq!(plan.cells.held.iter().filter(|&&h| h).count(), decomposition.cells[r].len() + received, "{name}, N = {n}, rank {r}: held cells");
        // Every cell whose centre is within the deposit reach of one of the rank's own cells'
        // centres is held (a weaker statement than the rule's, checked independently of its
        // bounding spheres), and every own cell is sampleable.
        for &c in &decomposition.cells[r] {
            assert!(plan.cells.sampleable[c as usize], "{name}, N = {n}, rank {r}: own cell {c} is sampleable");
        }
        // Own cells by x, so that only those within the reach in x are measured.
        let mut own: Vec<(f64, usize)> = decomposition.cells[r].iter().map(|&c| (centres[c as usize].x, c as usize)).collect();
        own.sort_by(|a, b| a.0.total_cmp(&b.0));
        for e in 0..n_cells {
            if plan.cells.held[e] {
                continue;
            }
            let x = centres[e].x;
            let from = own.partition_point(|o| o.0 < x - reach.deposit);
            let near = own[from..].iter().take_while(|o| o.0 <= x + reach.deposit).any(|&(_, c)| (centres[c] - centres[e]).norm() <= reach.deposit);
            assert!(!near, "{name}, N = {n}, rank {r}: cell {e} is within {} m of an own cell but not held", reach.deposit);
        }
        let bytes = plan.received_bytes(r, PER_CELL, HEADER);
        let gathered = 8 * (PER_CELL * (n_cells - decomposition.cells[r].len()) + HEADER * (n - 1));
        eprintln!(
            "{name} ({n_cells} cells), N = {n}, rank {r}: {} own + {} halo cells; fluid fields received per fluid step {:.3} MB, all-gather {:.3} MB ({:.1} %)",
            plan.sizes[r].0,
            plan.sizes[r].1,
            bytes as f64 / 1e6,
            gathered as f64 / 1e6,
            100.0 * bytes as f64 / gathered as f64
        );
        assert!(bytes < gathered, "{name}, N = {n}, rank {r}: the halo receives less than the all-gather");
    }
}

/// A case folder with `mesh` (a `constant/polyMesh`) and a controlDict for decomposePar.
fn case_with(mesh: &Path) -> tempfile::TempDir {
    let dir = common::corpus_cavity();
    let _ = std::fs::remove_dir_all(dir.path().join("0"));
    let poly = dir.path().join("constant/polyMesh");
    std::fs::remove_dir_all(&poly).unwrap();
    common::copy_tree(mesh, &poly);
    dir
}

#[test]
fn the_fluid_halo_of_the_elbow_holds_a_few_layers_per_rank() {
    let Some(foam) = common::openfoam("the_fluid_halo_of_the_elbow_holds_a_few_layers_per_rank") else { return };
    let coarse = case_with(&common::repo_root().join("foam-case/elbow/fallback/coarse/constant/polyMesh"));
    for n in [2, 3] {
        measure(&foam, coarse.path(), "coarse elbow", n);
    }
    if let Ok(paper) = std::env::var("ERODEM_HALO_PAPER_CASE") {
        let paper = case_with(&Path::new(&paper).join("constant/polyMesh"));
        for n in [2, 3] {
            measure(&foam, paper.path(), "paper elbow", n);
        }
    }
}
