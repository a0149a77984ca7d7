//! Neighbour search: a cell-linked grid that builds Verlet lists of body pairs, and a static
//! uniform grid of wall triangles that builds each body's list of nearby triangles.
//!
//! Both lists are valid while no body has moved more than half the skin since the build: two
//! bodies that were farther apart than `rb_i + rb_j + skin` cannot then overlap (both move), nor
//! can a body reach a (static) triangle that was farther than `rb + skin/2`.

use std::collections::HashMap;

use rayon::prelude::*;

use super::triangle::closest_point_on_triangle;
use super::wall_mesh::WallMesh;
use crate::math::Vec3;

type Cell = [i64; 3];

/// The grid cell of edge `h` [m] holding `p`.
#[inline]
pub(crate) fn cell_of(p: &Vec3, h: f64) -> Cell {
    [(p.x / h).floor() as i64, (p.y / h).floor() as i64, (p.z / h).floor() as i64]
}

/// Verlet list of candidate body pairs `(i, j)`, `i < j`, sorted ascending.
#[derive(Debug, Clone, Default)]
pub struct PairList {
    /// Candidate pairs.
    pub pairs: Vec<(u32, u32)>,
}

/// Largest number of cells of the pair grid per body (and at least [`MIN_CELLS`]): a dilute
/// cloud in a long domain gets coarser cells rather than a huge, mostly empty grid.
const CELLS_PER_BODY: usize = 8;

/// Cells the pair grid may always have. A few dozen bodies spread along a whole elbow (the
/// bodies left on the DEM step under multi-rate sub-stepping) would otherwise get a grid of
/// 2^20 cells whose clearing cost about a millisecond per rebuild; the pair list is the same
/// whatever the cells (sorted).
const MIN_CELLS: usize = 1 << 12;

/// Whether a body at `p` [m] with bounding radius `rb` [m] takes part in pairs: a non-finite
/// position or radius takes part in none (the integrator reports and removes such bodies).
#[inline]
pub(crate) fn pairs_body(p: &Vec3, rb: f64) -> bool {
    p.iter().all(|v| v.is_finite()) && rb.is_finite()
}

/// The pair cut: bodies at `pi`, `pj` [m] with bounding radii `ri`, `rj` [m] are a candidate pair
/// when `|pi - pj| < ri + rj + skin` (the one test of every pair list, full or incremental).
#[inline(always)]
pub(crate) fn pair_candidate(pi: &Vec3, ri: f64, pj: &Vec3, rj: f64, skin: f64) -> bool {
    let cut = ri + rj + skin;
    (pi - pj).norm_squared() < cut * cut
}

/// The dense cell grid of [`build_pair_list`] over the bodies' bounding box: cell edge at least
/// `2 max(rb) + skin` (coarser when that would exceed `max(8 n, 2^12)` cells), the bodies of each
/// cell contiguous and ascending (counting sort). Bodies that take part in no pair
/// ([`pairs_body`]) are left out. Kept by the contact system after a full build, so that bodies
/// added to the standing lists find their candidates in it ([`PairGrid::candidates`]).
#[derive(Debug, Clone, Default)]
pub struct PairGrid {
    lo: Vec3,
    h: f64,
    dims: [usize; 3],
    /// Largest bounding radius of the bodies in the grid [m].
    rmax: f64,
    /// Cell `c` holds `members[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    members: Vec<u32>,
}

impl PairGrid {
    /// The grid of the bodies at `position` [m] with bounding radii `bounding_radius` [m];
    /// `None` when no body takes part in pairs.
    pub fn new(position: &[Vec3], bounding_radius: &[f64], skin: f64) -> Option<Self> {
        let n = position.len();
        let rmax = bounding_radius.iter().cloned().filter(|r| r.is_finite()).fold(0.0, f64::max);
        // Bodies with a non-finite position or radius must not stretch the grid.
        let finite = |i: usize| pairs_body(&position[i], bounding_radius[i]);
        let first = (0..n).find(|&i| finite(i))?;
        let mut lo = position[first];
        let mut hi = position[first];
        for (i, p) in position.iter().enumerate() {
            if finite(i) {
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
        }
        let ext = hi - lo;
        let mut h = 2.0 * rmax + skin;
        let max_cells = (CELLS_PER_BODY * n).max(MIN_CELLS) as f64;
        let cells_at = |h: f64| (0..3).map(|k| (ext[k] / h).floor() + 1.0).product::<f64>();
        if cells_at(h) > max_cells {
            // Volume-based first guess, then grow until it fits.
            h = h.max((ext.x.max(h) * ext.y.max(h) * ext.z.max(h) / max_cells).cbrt());
            while cells_at(h) > max_cells {
                h *= 1.1;
            }
        }
        let dims = [(ext.x / h).floor() as usize + 1, (ext.y / h).floor() as usize + 1, (ext.z / h).floor() as usize + 1];
        let mut g = PairGrid { lo, h, dims, rmax, start: Vec::new(), members: Vec::new() };
        let ncell = dims[0] * dims[1] * dims[2];
        let cell_of_body: Vec<u32> =
            (0..n).into_par_iter().map(|i| if finite(i) { g.lin(g.cell3(&position[i])) as u32 } else { u32::MAX }).collect();
        // Counting sort: bodies of a cell are contiguous and ascending.
        let mut start = vec![0u32; ncell + 1];
        for &c in &cell_of_body {
            if c != u32::MAX {
                start[c as usize + 1] += 1;
            }
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; start[ncell] as usize];
        for (i, &c) in cell_of_body.iter().enumerate() {
            if c == u32::MAX {
                continue;
            }
            members[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        (g.start, g.members) = (start, members);
        Some(g)
    }

    /// The cell holding `p`, clamped to the grid (a point outside it goes to the nearest
    /// border cell: its neighbours within one cell edge are then still in the adjacent cells).
    #[inline]
    fn cell3(&self, p: &Vec3) -> [usize; 3] {
        let c = (p - self.lo) / self.h;
        let clamp = |v: f64, d: usize| if v > 0.0 { (v as usize).min(d - 1) } else { 0 };
        [clamp(c.x, self.dims[0]), clamp(c.y, self.dims[1]), clamp(c.z, self.dims[2])]
    }

    #[inline]
    fn lin(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Calls `f(j)` for every body `j` in the cells within `layers` cells of `c`, in cell order.
    #[inline]
    fn around(&self, c: [usize; 3], layers: usize, mut f: impl FnMut(u32)) {
        let range = |k: usize| c[k].saturating_sub(layers)..(c[k] + layers + 1).min(self.dims[k]);
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let k = self.lin([x, y, z]);
                    self.members[self.start[k] as usize..self.start[k + 1] as usize].iter().for_each(|&j| f(j));
                }
            }
        }
    }

    /// Calls `f(j)` for every body `j` of the grid that is a [`pair_candidate`] of a body at `p`
    /// [m] with bounding radius `rb` [m] (`built_at`, `bounding_radius`: those of the grid's
    /// bodies, at the positions the grid was made from).
    pub fn candidates(&self, p: &Vec3, rb: f64, skin: f64, built_at: &[Vec3], bounding_radius: &[f64], mut f: impl FnMut(u32)) {
        if !pairs_body(p, rb) {
            return;
        }
        // A point outside the grid is clamped onto its border, which is no farther from any
        // body inside; one layer more covers the rounding of the clamp.
        let layers = ((rb + self.rmax + skin) / self.h).ceil().max(1.0) as usize + usize::from(self.outside(p));
        self.around(self.cell3(p), layers, |j| {
            if pair_candidate(p, rb, &built_at[j as usize], bounding_radius[j as usize], skin) {
                f(j);
            }
        });
    }

    fn outside(&self, p: &Vec3) -> bool {
        let c = (p - self.lo) / self.h;
        (0..3).any(|k| c[k] < 0.0 || c[k] >= self.dims[k] as f64)
    }

    /// Renumbers the bodies: `map(old)` is the new index, `None` drops the body. Each cell
    /// stays ascending when the map keeps the order (nothing depends on it).
    pub fn renumber(&mut self, map: impl Fn(u32) -> Option<u32>) {
        let mut w = 0;
        let mut cell_start = 0;
        for c in 0..self.start.len() - 1 {
            let end = self.start[c + 1] as usize;
            for k in cell_start..end {
                if let Some(j) = map(self.members[k]) {
                    self.members[w] = j;
                    w += 1;
                }
            }
            cell_start = end;
            self.start[c + 1] = w as u32;
        }
        self.members.truncate(w);
    }
}

/// Builds the candidate body pairs with `|x_i - x_j| < rb_i + rb_j + skin` on a [`PairGrid`]
/// (each body scans the 27 cells around its own).
pub fn build_pair_list(position: &[Vec3], bounding_radius: &[f64], skin: f64) -> PairList {
    build_pair_list_and_grid(position, bounding_radius, skin).0
}

/// [`build_pair_list`] and the grid it used.
pub fn build_pair_list_and_grid(position: &[Vec3], bounding_radius: &[f64], skin: f64) -> (PairList, Option<PairGrid>) {
    let n = position.len();
    let grid = PairGrid::new(position, bounding_radius, skin);
    let Some(g) = grid.as_ref().filter(|_| n >= 2) else {
        return (PairList::default(), grid);
    };
    let pairs: Vec<(u32, u32)> = (0..n)
        .into_par_iter()
        .with_min_len(512)
        .fold_with(Vec::new(), |mut local: Vec<(u32, u32)>, i| {
            if !pairs_body(&position[i], bounding_radius[i]) {
                return local;
            }
            let first = local.len();
            g.around(g.cell3(&position[i]), 1, |j| {
                let j = j as usize;
                if j > i && pair_candidate(&position[i], bounding_radius[i], &position[j], bounding_radius[j], skin) {
                    local.push((i as u32, j as u32));
                }
            });
            local[first..].sort_unstable();
            local
        })
        .collect::<Vec<Vec<(u32, u32)>>>()
        .concat();
    (PairList { pairs }, grid)
}

/// A hashed cell grid of the bodies added to standing lists since the last full build (at their
/// build positions), so that a body added later ([`add_pairs`]) scans only the cells around it:
/// the cost of adding bodies does not grow with the bodies already listed. Holds the bodies that
/// take part in pairs ([`pairs_body`]).
#[derive(Debug, Clone, Default)]
pub struct BuiltGrid {
    /// Cell edge [m].
    h: f64,
    /// Largest bounding radius in the grid [m].
    rmax: f64,
    cells: HashMap<Cell, Vec<u32>>,
}

impl BuiltGrid {
    /// An empty grid of cell edge `h` [m] (e.g. `2 rb + skin` of the bodies it will hold).
    pub fn new(h: f64) -> Self {
        BuiltGrid { h: h.max(1e-12), rmax: 0.0, cells: HashMap::new() }
    }

    /// Registers body `i` built at `p` [m] with bounding radius `rb` [m] (ascending `i` keeps each
    /// cell's bodies ascending; nothing depends on it).
    pub fn insert(&mut self, i: u32, p: &Vec3, rb: f64) {
        if pairs_body(p, rb) {
            self.rmax = self.rmax.max(rb);
            self.cells.entry(cell_of(p, self.h)).or_default().push(i);
        }
    }

    /// Calls `f(j)` for every body `j` of the grid that is a [`pair_candidate`] of a body at `p`
    /// [m] with bounding radius `rb` [m] (`built_at`, `bounding_radius`: those of the grid's bodies).
    pub fn candidates(&self, p: &Vec3, rb: f64, skin: f64, built_at: &[Vec3], bounding_radius: &[f64], mut f: impl FnMut(u32)) {
        if !pairs_body(p, rb) {
            return;
        }
        let mut test = |j: u32| {
            if pair_candidate(p, rb, &built_at[j as usize], bounding_radius[j as usize], skin) {
                f(j);
            }
        };
        // Cells within the largest cut of this body: one layer when rb <= rmax.
        let k = ((rb + self.rmax + skin) / self.h).ceil().max(1.0);
        if (2.0 * k + 1.0).powi(3) > self.cells.len() as f64 {
            self.cells.values().flatten().for_each(|&j| test(j));
            return;
        }
        let k = k as i64;
        let c = cell_of(p, self.h);
        for x in -k..=k {
            for y in -k..=k {
                for z in -k..=k {
                    let cell = [c[0].saturating_add(x), c[1].saturating_add(y), c[2].saturating_add(z)];
                    if let Some(v) = self.cells.get(&cell) {
                        v.iter().for_each(|&j| test(j));
                    }
                }
            }
        }
    }

    /// Renumbers the bodies: `map(old)` is the new index, `None` drops the body.
    pub fn renumber(&mut self, map: impl Fn(u32) -> Option<u32>) {
        for v in self.cells.values_mut() {
            v.retain_mut(|j| map(*j).map(|k| *j = k).is_some());
        }
        self.cells.retain(|_, v| !v.is_empty());
    }
}

/// The candidate pairs of the bodies `fresh` (ascending, in neither grid) built at
/// `built_at[k]` [m], against the bodies of the last full build (`built`, its grid) and of
/// `added` (those added since) and each other: `(i, k)` with [`pair_candidate`] at the build
/// positions of both (the cut of [`build_pair_list`]), as `(min, max)`, ascending. The fresh
/// bodies are then in `added`.
pub fn add_pairs(built: Option<&PairGrid>, added: &mut BuiltGrid, built_at: &[Vec3], bounding_radius: &[f64], fresh: &[u32], skin: f64) -> Vec<(u32, u32)> {
    let mut pairs = Vec::new();
    for &k in fresh {
        let (p, rb) = (built_at[k as usize], bounding_radius[k as usize]);
        let mut push = |j: u32| pairs.push((j.min(k), j.max(k)));
        if let Some(g) = built {
            g.candidates(&p, rb, skin, built_at, bounding_radius, &mut push);
        }
        added.candidates(&p, rb, skin, built_at, bounding_radius, &mut push);
        added.insert(k, &p, rb);
    }
    pairs.sort_unstable();
    pairs
}

/// Static uniform grid of wall triangles: each triangle is registered in every cell its bounding
/// box overlaps once inflated by `reach` (the largest body bounding radius plus the skin).
#[derive(Debug, Clone)]
pub struct WallGrid {
    /// Cell size [m].
    pub cell: f64,
    /// Inflation of the triangle boxes [m]; a body with `rb + skin > reach` needs a rebuilt grid.
    pub reach: f64,
    cells: HashMap<Cell, (u32, u32)>,
    items: Vec<u32>,
}

impl WallGrid {
    /// Builds the grid for `mesh` with inflation `reach` [m]; the cell size is `2 reach` but at
    /// least the mean triangle size, to bound the number of cells per triangle.
    pub fn new(mesh: &WallMesh, reach: f64) -> Self {
        let mean_size = if mesh.is_empty() {
            reach
        } else {
            mesh.tri_box.iter().map(|(lo, hi)| (hi - lo).max()).sum::<f64>() / mesh.len() as f64
        };
        let cell = (2.0 * reach).max(mean_size).max(1e-12);
        let mut entries: Vec<(Cell, u32)> = Vec::new();
        for (t, (lo, hi)) in mesh.tri_box.iter().enumerate() {
            let infl = Vec3::repeat(reach);
            let a = cell_of(&(lo - infl), cell);
            let b = cell_of(&(hi + infl), cell);
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        entries.push(([x, y, z], t as u32));
                    }
                }
            }
        }
        entries.sort_unstable();
        let mut cells = HashMap::new();
        let mut items = Vec::with_capacity(entries.len());
        let mut k = 0;
        while k < entries.len() {
            let c = entries[k].0;
            let start = items.len() as u32;
            while k < entries.len() && entries[k].0 == c {
                items.push(entries[k].1);
                k += 1;
            }
            cells.insert(c, (start, items.len() as u32));
        }
        WallGrid { cell, reach, cells, items }
    }

    /// Triangles registered in the cell holding `p` (a superset of those within `reach` of `p`).
    pub fn near(&self, p: &Vec3) -> &[u32] {
        match self.cells.get(&cell_of(p, self.cell)) {
            Some(&(a, b)) => &self.items[a as usize..b as usize],
            None => &[],
        }
    }
}

/// Per-body candidate triangles (compressed rows): triangles whose closest point is within
/// `rb + skin/2` of the body centre (see [`wall_list_cut`]).
#[derive(Debug, Clone, Default)]
pub struct WallLists {
    /// Row starts, one per body plus one.
    pub start: Vec<u32>,
    /// Triangle indices, ascending within a row.
    pub triangles: Vec<u32>,
}

impl WallLists {
    /// Candidate triangles of body `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.triangles[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// Distance [m] from a body centre within which a wall triangle is kept in the body's list:
/// `rb + skin/2`, plus 1e-9 relative for round-off. The walls are static and the lists are
/// rebuilt once a body has moved more than `skin/2`, so a triangle farther than `rb + skin/2`
/// at the build cannot come within `rb` (the reach of any sub-sphere) before the next build.
/// (The pair list needs the full skin because both bodies move.)
#[inline]
pub fn wall_list_cut(rb: f64, skin: f64) -> f64 {
    (rb + 0.5 * skin) * (1.0 + 1e-9)
}

/// The wall candidate list of one body at `p` [m] with bounding radius `rb` [m]: the triangles
/// of `grid` whose closest point lies within [`wall_list_cut`], ascending (the row of
/// [`build_wall_lists`], and of a body added to standing lists).
pub fn wall_row(mesh: &WallMesh, grid: &WallGrid, p: &Vec3, rb: f64, skin: f64) -> Vec<u32> {
    let cut = wall_list_cut(rb, skin);
    let mut row: Vec<u32> = grid
        .near(p)
        .iter()
        .copied()
        .filter(|&t| {
            let (lo, hi) = &mesh.tri_box[t as usize];
            super::triangle::point_box_distance2(p, lo, hi) < cut * cut
                && (closest_point_on_triangle(p, &mesh.triangles[t as usize].vertices).0 - p).norm_squared() < cut * cut
        })
        .collect();
    row.sort_unstable();
    row
}

/// Builds the per-body wall candidate lists.
pub fn build_wall_lists(mesh: &WallMesh, grid: &WallGrid, position: &[Vec3], bounding_radius: &[f64], skin: f64) -> WallLists {
    let rows: Vec<Vec<u32>> =
        position.par_iter().zip(bounding_radius.par_iter()).map(|(p, &rb)| wall_row(mesh, grid, p, rb, skin)).collect();
    let mut start = Vec::with_capacity(rows.len() + 1);
    let mut triangles = Vec::new();
    start.push(0);
    for r in rows {
        triangles.extend_from_slice(&r);
        start.push(triangles.len() as u32);
    }
    WallLists { start, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    #[test]
    fn pair_list_matches_brute_force() {
        // Pseudo-random cloud (fixed LCG); the grid must find exactly the brute-force pairs.
        let mut s: u64 = 12345;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 500;
        let pos: Vec<Vec3> = (0..n).map(|_| vec3(rnd() - 0.5, rnd(), rnd() * 0.3) * 0.01).collect();
        let rad: Vec<f64> = (0..n).map(|_| 2e-4 + 3e-4 * rnd()).collect();
        let skin = 1e-4;
        let got = build_pair_list(&pos, &rad, skin).pairs;
        let mut want = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let cut = rad[i] + rad[j] + skin;
                if (pos[i] - pos[j]).norm() < cut {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert!(!want.is_empty());
        assert_eq!(got, want);
    }

    #[test]
    fn non_finite_bodies_are_left_out_without_panic() {
        let pos = vec![vec3(0.0, 0.0, 0.0), vec3(f64::NAN, 0.0, 0.0), vec3(f64::INFINITY, 1.0, 0.0), vec3(5e-4, 0.0, 0.0)];
        let rad = vec![3e-4; 4];
        assert_eq!(build_pair_list(&pos, &rad, 1e-4).pairs, vec![(0, 3)]);
    }
}
