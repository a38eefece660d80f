//! Clearance: a cost that rises as the car nears cost, in metres on the ground. Nothing else
//! pulls the car towards the middle of a binary costmap (Nav2 prices nearness through its
//! inflation layer, AutoRally through a track cost that rises from the centre line).
//!
//! Once per control step the term builds a metric grid around the car: in image mode each
//! cell's centre goes through the camera into the costmap (a cell the camera cannot see is
//! not cost), in world mode the cells are the map's own. A Euclidean distance transform of
//! the cost cells (exact within `reach`) turns it into the per-step cost
//! `weight (1 - d / reach)^2` at distance d < reach, stored per cell, so a rollout step is one
//! lookup at its reference point. The car's half-width is part of `reach`: the body itself is
//! the crash term's to check. With `stride` k a rollout is read at every k-th step, each
//! lookup counted k times: the cost changes over `reach` (metres), while a step moves the car
//! 0.1-0.16 m, so most lookups repeat their neighbour's (Nav2's path critics skip points the
//! same way, `trajectory_point_step`).

use crate::simd::{f32x8, gather_in_bounds, Simd};

use super::{lanes_on_every_path, CostContext, CostTerm, Observation};
use crate::camera::Projection;
use crate::costmap::{ImageCostmap, WorldMap};
use crate::dynamics::{Control, Lanes, State, LANES, X, Y};
use crate::error::{check_non_negative, check_positive, Error, Result};

/// The most cells a side of the image-mode grid may have (the grid is at most this squared).
pub const MAX_CELLS: usize = 2048;
/// The largest `stride`: a rollout read more sparsely than every 16 steps (0.32 s) would
/// skip what it passes.
pub const MAX_STRIDE: usize = 16;
/// The most cells `reach` may span: the transform's work grows with it, and its squared
/// distances are u16 (181^2 + 180^2 < 2^16).
pub const MAX_REACH_CELLS: usize = 180;

/// The defaults were chosen on the validation suite with the oracle (`docs/research/clearance.md`): the
/// weight and reach, then the stride.
#[derive(Clone, Debug)]
pub struct ClearanceCost {
    /// The per-step cost on a cost cell; it falls to 0 at `reach`.
    pub weight: f32,
    /// Metres from the nearest cost at which the cost reaches 0.
    pub reach: f32,
    /// A value at or above this is cost; `None` takes the crash terms' defaults: 0.5 in
    /// image mode (binary costmaps), 1.0 in world mode (the map's border).
    pub threshold: Option<f32>,
    /// The grid's cell size (m).
    pub resolution: f32,
    /// Image mode: the grid covers [-extent, extent) m on both ground axes about the reference
    /// point at which the image was taken.
    pub extent: f32,
    /// A rollout is read at steps k - 1, 2k - 1, ... (so its last step is read when k divides
    /// the horizon), each lookup counted k times; 1 reads every step. The default 4 was
    /// chosen on the validation suite with the oracle (`docs/research/clearance.md`).
    pub stride: usize,
    /// This control step's costs, built by `observe` (start from `ClearanceGrid::default()`).
    pub grid: ClearanceGrid,
}

impl Default for ClearanceCost {
    fn default() -> Self {
        Self { weight: 2.0, reach: 2.0, threshold: None, resolution: 0.2, extent: 8.0, stride: 4, grid: ClearanceGrid::default() }
    }
}

impl PartialEq for ClearanceCost {
    fn eq(&self, other: &Self) -> bool {
        (self.weight, self.reach, self.threshold, self.resolution, self.extent, self.stride)
            == (other.weight, other.reach, other.threshold, other.resolution, other.extent, other.stride)
    }
}

/// The bounding box of the cost cells (empty while `lo > hi`).
#[derive(Clone, Copy)]
struct Bounds {
    lo: [usize; 2],
    hi: [usize; 2],
}

impl Default for Bounds {
    fn default() -> Self {
        Self { lo: [usize::MAX; 2], hi: [0; 2] }
    }
}

impl Bounds {
    #[inline(always)]
    fn add(&mut self, i: usize, j: usize) {
        self.lo = [self.lo[0].min(i), self.lo[1].min(j)];
        self.hi = [self.hi[0].max(i), self.hi[1].max(j)];
    }
}

/// The cost per cell, over the part of the grid within `reach` of some cost (elsewhere 0).
#[derive(Clone, Debug, Default)]
pub struct ClearanceGrid {
    /// Ground position of cell (0, 0)'s corner, and the cell size.
    origin: [f32; 2],
    resolution: f32,
    cols: usize,
    rows: usize,
    /// `(cols + 2) x (rows + 2)` costs, row-major: the grid inside a ring of zeros, which a
    /// point off the grid reads (so a lookup needs no mask). Empty when nothing is near cost.
    cost: Vec<f32>,
    /// World mode: the map the grid was built from (its address and shape; a controller's
    /// map never changes), so it is transformed once.
    world: Option<(usize, usize, usize)>,
}

impl ClearanceCost {
    pub fn new(weight: f32, reach: f32, threshold: Option<f32>, resolution: f32, extent: f32, stride: usize) -> Result<Self> {
        let term = Self { weight, reach, threshold, resolution, extent, stride, grid: ClearanceGrid::default() };
        term.validate()?;
        Ok(term)
    }

    pub fn validate(&self) -> Result<()> {
        check_non_negative("clearance weight", self.weight)?;
        check_positive("clearance reach", self.reach)?;
        check_positive("clearance resolution", self.resolution)?;
        check_positive("clearance extent", self.extent)?;
        if let Some(t) = self.threshold {
            if !t.is_finite() {
                return Err(Error::config("clearance threshold", format!("must be finite, got {t}")));
            }
        }
        if !(1..=MAX_STRIDE).contains(&self.stride) {
            return Err(Error::config("clearance stride", format!("must be 1 to {MAX_STRIDE}, got {}", self.stride)));
        }
        self.check_reach(self.resolution)?;
        let cells = self.side_cells();
        if cells.map_or(true, |n| n > MAX_CELLS) {
            return Err(Error::config(
                "clearance extent",
                format!("2 x extent / resolution must be at most {MAX_CELLS} cells, got 2 x {} / {}", self.extent, self.resolution),
            ));
        }
        Ok(())
    }

    /// `reach` in cells of size `res`, at most [`MAX_REACH_CELLS`].
    fn check_reach(&self, res: f32) -> Result<usize> {
        let cells = (self.reach / res).ceil();
        if !(cells >= 1.0 && cells <= MAX_REACH_CELLS as f32) {
            return Err(Error::config("clearance reach", format!("must span at most {MAX_REACH_CELLS} cells of {res} m, got {} m", self.reach)));
        }
        Ok(cells as usize)
    }

    /// Cells along a side of the image-mode grid.
    fn side_cells(&self) -> Option<usize> {
        let n = (2.0 * self.extent / self.resolution).ceil();
        (n.is_finite() && n >= 1.0 && n <= MAX_CELLS as f32).then_some(n as usize)
    }

    /// The per-step cost at distance `d` (m) from the nearest cost.
    #[inline]
    fn cost_at(&self, d: f32) -> f32 {
        let gap = 1.0 - d / self.reach;
        if gap > 0.0 { self.weight * gap * gap } else { 0.0 }
    }

    /// Image mode: the cost cells are those whose centre the camera sees on a cost pixel.
    /// (Inlined into `observe`'s copy for each SIMD path.)
    #[inline(always)]
    fn build_image(&mut self, simd: Simd, costmap: ImageCostmap<'_>, projection: &Projection) {
        let threshold = self.threshold.unwrap_or(0.5);
        let n = self.side_cells().expect("validated");
        let (res, origin) = (self.resolution, [-self.extent, -self.extent]);
        let mut cost_cells = vec![false; n * n];
        let data = costmap.data();
        let mut bounds = Bounds::default();
        // Eight cells of a row at a time: the division is the loop's cost. The pixel is
        // (U / w, V / w) as the crash term computes it (U times 1 / w).
        let [a, b, c] = projection.rows.map(|r| r.map(f32x8::splat));
        let (one, zero) = (f32x8::ONE, f32x8::ZERO);
        let size = [f32x8::splat(projection.width), f32x8::splat(projection.height)];
        // The last column and row of the costmap (its index() clamps to them), its row length.
        let last = [f32x8::splat((costmap.width() - 1) as f32), f32x8::splat((costmap.height() - 1) as f32)];
        let (width, threshold8) = (f32x8::splat(costmap.width() as f32), f32x8::splat(threshold));
        let lane = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| l as f32));
        let (res8, x0) = (f32x8::splat(res), f32x8::splat(origin[0] + 0.5 * res));
        for j in 0..n {
            let y = f32x8::splat(origin[1] + (j as f32 + 0.5) * res);
            // The row's homogeneous pixel is linear in x.
            let (a0, b0, c0) = (a[1] * y + a[3], b[1] * y + b[3], c[1] * y + c[3]);
            for i0 in (0..n).step_by(LANES) {
                let x = x0 + (f32x8::splat(i0 as f32) + lane) * res8;
                let w = c[0] * x + c0;
                let front = w.simd_gt(f32x8::splat(1e-6));
                if front.to_bitmask() == 0 {
                    continue;
                }
                let inv = one / front.select(w, one);
                let (u, v) = ((a[0] * x + a0) * inv, (b[0] * x + b0) * inv);
                let inside = front & u.simd_ge(zero) & v.simd_ge(zero) & u.simd_lt(size[0]) & v.simd_lt(size[1]);
                let lanes_in_row = if n - i0 >= LANES { u32::MAX } else { (1 << (n - i0)) - 1 };
                if inside.to_bitmask() & lanes_in_row == 0 {
                    continue;
                }
                // The pixel `costmap.index` gives, for the 8 lanes at once (pixel (0, 0) out of
                // view, then masked), and one gather instead of a load per lane.
                let (u, v) = (inside.select(u, zero).min(last[0]), inside.select(v, zero).min(last[1]));
                // SAFETY: 0 <= u <= width - 1 and 0 <= v <= height - 1, so the flat index is
                // exact in f32 (an image has < 2^24 pixels) and in bounds.
                let index = unsafe { (v.trunc_in_range() * width + u.trunc_in_range()).to_i32_in_range() };
                let value = f32x8::from(unsafe { gather_in_bounds(simd, data, index) });
                let mut bits = (inside & value.simd_ge(threshold8)).to_bitmask() & lanes_in_row;
                while bits != 0 {
                    let l = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    cost_cells[j * n + i0 + l] = true;
                    bounds.add(i0 + l, j);
                }
            }
        }
        self.set_grid(&cost_cells, n, n, origin, res, bounds);
    }

    /// World mode: the map's own cells, built once per map.
    fn build_world(&mut self, map: &WorldMap) -> Result<()> {
        let key = (map as *const WorldMap as usize, map.rows(), map.cols());
        if self.grid.world == Some(key) {
            return Ok(());
        }
        self.check_reach(map.resolution())?;
        let threshold = self.threshold.unwrap_or(1.0);
        let cost_cells: Vec<bool> = map.data().iter().map(|v| *v >= threshold).collect();
        let mut bounds = Bounds::default();
        for (j, row) in cost_cells.chunks_exact(map.cols()).enumerate() {
            for (i, _) in row.iter().enumerate().filter(|(_, c)| **c) {
                bounds.add(i, j);
            }
        }
        // The map's values sit on its grid points: cell (i, j) is centred on point (i, j).
        let (res, half) = (map.resolution(), 0.5 * map.resolution());
        self.set_grid(&cost_cells, map.cols(), map.rows(), [map.origin()[0] - half, map.origin()[1] - half], res, bounds);
        self.grid.world = Some(key);
        Ok(())
    }

    /// The grid of costs from the cost cells of a `cols` x `rows` grid at `origin`, within
    /// `bounds`: only their box grown by `reach` is transformed, the rest is 0.
    #[inline(always)]
    fn set_grid(&mut self, cost_cells: &[bool], cols: usize, rows: usize, origin: [f32; 2], res: f32, bounds: Bounds) {
        let Bounds { lo, hi } = bounds;
        if lo[0] > hi[0] {
            self.grid = ClearanceGrid { origin, resolution: res, cols: 0, rows: 0, cost: Vec::new(), world: None };
            return;
        }
        // At most MAX_REACH_CELLS: checked by validate, or by build_world for the map's cells.
        let reach = (self.reach / res).ceil() as usize;
        let (i0, j0) = (lo[0].saturating_sub(reach), lo[1].saturating_sub(reach));
        let (i1, j1) = ((hi[0] + reach).min(cols - 1), (hi[1] + reach).min(rows - 1));
        let (w, h) = (i1 - i0 + 1, j1 - j0 + 1);
        let (d2, row_len, pad) = padded_squared_distance(|i, j| cost_cells[(j0 + j) * cols + i0 + i], w, h, reach);
        // Squared distances are whole numbers of cells: one cost per value.
        let table: Vec<f32> = (0..=(reach + 1) * (reach + 1)).map(|d| self.cost_at((d as f32).sqrt() * res)).collect();
        let mut cost = std::mem::take(&mut self.grid.cost);
        cost.clear();
        cost.resize((w + 2) * (h + 2), 0.0);
        for (out, row) in cost.chunks_exact_mut(w + 2).skip(1).zip(d2.chunks_exact(row_len)) {
            for (o, d) in out[1..=w].iter_mut().zip(&row[pad..pad + w]) {
                *o = table[*d as usize];
            }
        }
        self.grid = ClearanceGrid { origin: [origin[0] + i0 as f32 * res, origin[1] + j0 as f32 * res], resolution: res, cols: w, rows: h, cost, world: None };
    }

    /// The grid's cost at ground point (x, y): 0 off the grid.
    #[inline(always)]
    fn at(&self, x: f32, y: f32) -> f32 {
        let g = &self.grid;
        let inv = 1.0 / g.resolution;
        let (gx, gy) = ((x - g.origin[0]) * inv, (y - g.origin[1]) * inv);
        // The negated comparison also catches NaN.
        if !(gx >= 0.0 && gy >= 0.0 && gx < g.cols as f32 && gy < g.rows as f32) {
            return 0.0;
        }
        g.cost[((gy as usize).min(g.rows - 1) + 1) * (g.cols + 2) + (gx as usize).min(g.cols - 1) + 1]
    }
}

/// The squared Euclidean distance, in cells, from each cell of a `w` x `h` grid (row-major)
/// to the nearest cell where `cost(i, j)`, exact up to `reach` cells and above `reach^2`
/// beyond (at most `(reach + 1)^2`). Separable: the distance along each column (capped at
/// reach + 1), then the least k^2 + g^2 over the row's cells within `reach`. Whole numbers in
/// u16 (`reach` is at most [`MAX_REACH_CELLS`], so no sum overflows), and the rows padded by
/// `reach` cells on each side, so that each k is one pass over the whole grid, which the
/// compiler vectorises.
#[doc(hidden)]
pub fn squared_distance_within(cost: impl Fn(usize, usize) -> bool, w: usize, h: usize, reach: usize) -> Vec<u16> {
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let (d2, row_len, pad) = padded_squared_distance(cost, w, h, reach);
    d2.chunks_exact(row_len).flat_map(|row| row[pad..pad + w].iter().copied()).collect()
}

/// [`squared_distance_within`] in its working layout: rows of `row_len` values, the grid's
/// row at offset `pad` in each (`w` and `h` at least 1).
#[inline(always)]
fn padded_squared_distance(cost: impl Fn(usize, usize) -> bool, w: usize, h: usize, reach: usize) -> (Vec<u16>, usize, usize) {
    assert!(reach <= MAX_REACH_CELLS, "reach {reach} over {MAX_REACH_CELLS} cells");
    let cap = (reach + 1) as u16;
    // Shifts beyond the row's length see only padding.
    let pad = reach.min(w - 1);
    let row_len = w + 2 * pad;
    let mut g = vec![cap * cap; row_len * h];
    let mut column = vec![cap; w];
    for j in 0..h {
        for (i, d) in column.iter_mut().enumerate() {
            *d = if cost(i, j) { 0 } else { (*d + 1).min(cap) };
        }
        g[j * row_len + pad..][..w].copy_from_slice(&column);
    }
    column.fill(cap);
    for j in (0..h).rev() {
        for (d, g) in column.iter_mut().zip(&mut g[j * row_len + pad..][..w]) {
            *d = (*d + 1).min(*g);
            *g = *d;
        }
    }
    for j in 0..h {
        for d in &mut g[j * row_len + pad..][..w] {
            *d *= *d;
        }
    }
    // Cell idx's neighbours idx +- k stay within its padded row for k <= pad.
    let mut d2 = g.clone();
    let n = g.len();
    for k in 1..=pad {
        let kk = (k * k) as u16;
        for ((o, a), b) in d2[pad..n - pad].iter_mut().zip(&g[pad + k..]).zip(&g[pad - k..]) {
            *o = (*o).min(kk + *a).min(kk + *b);
        }
    }
    (d2, row_len, pad)
}

impl CostTerm for ClearanceCost {
    fn name(&self) -> &'static str {
        "ClearanceCost"
    }

    fn observe(&mut self, obs: &Observation<'_>) -> Result<()> {
        match (obs.context.costmap, obs.context.projection, obs.context.world_map) {
            // Once per command, on the command's critical path: compiled for the SIMD path
            // (the same operations, so the same bits), not the baseline's 4-lane halves.
            (Some(map), Some(p), _) => {
                let (term, projection, simd) = (self, &p, crate::simd::active());
                crate::simd::multiversion!(simd, fn(term: &mut ClearanceCost, simd: Simd, map: ImageCostmap<'_>, projection: &Projection) -> () {
                    term.build_image(simd, map, projection)
                })
            }
            (_, _, Some(map)) => self.build_world(map)?,
            _ => self.grid = ClearanceGrid::default(),
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.grid = ClearanceGrid::default();
    }

    #[inline]
    fn rollout_cost(&self, _: &CostContext<'_>, states: &[State], _: &[Control]) -> f32 {
        let sum: f32 = self.read(states).map(|s| self.at(s[X], s[Y])).sum();
        sum * self.stride as f32
    }

    lanes_on_every_path!(ClearanceCost);
}

impl ClearanceCost {
    /// The steps a rollout is read at.
    #[inline(always)]
    fn read<'a, T>(&self, states: &'a [T]) -> impl Iterator<Item = &'a T> + use<'a, T> {
        // validate keeps stride >= 1; max(1) keeps a hand-built term from panicking.
        let k = self.stride.max(1);
        states.iter().skip(k - 1).step_by(k)
    }

    #[inline(always)]
    fn lanes(&self, simd: Simd, _: &CostContext<'_>, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        let g = &self.grid;
        if g.cost.is_empty() {
            return [0.0; LANES];
        }
        let zero = f32x8::ZERO;
        let inv = f32x8::splat(1.0 / g.resolution);
        let origin = [f32x8::splat(g.origin[0]), f32x8::splat(g.origin[1])];
        let (below, last) = (f32x8::splat(-1.0), [f32x8::splat(g.cols as f32), f32x8::splat(g.rows as f32)]);
        // Cell (col, row) is at (row + 1) (cols + 2) + col + 1 inside the ring.
        let (row_len, corner) = (f32x8::splat((g.cols + 2) as f32), f32x8::splat((g.cols + 3) as f32));
        let mut total = zero;
        for s in self.read(states) {
            let gx = (f32x8::from(s[X]) - origin[0]) * inv;
            let gy = (f32x8::from(s[Y]) - origin[1]) * inv;
            // Off the grid (or NaN) goes to the ring: -1 below, cols (rows) above; on it, the
            // cell is truncated as `at` truncates it.
            let cx = gx.simd_ge(zero).select(gx.min(last[0]), below);
            let cy = gy.simd_ge(zero).select(gy.min(last[1]), below);
            // SAFETY: -1 <= cx <= cols and -1 <= cy <= rows, and the ringed grid has at most
            // (MAX_CELLS + 2)^2 < 2^24 cells, so the flat index is exact and in bounds.
            let index = unsafe { (cy.trunc_in_range() * row_len + cx.trunc_in_range() + corner).to_i32_in_range() };
            total += f32x8::from(unsafe { gather_in_bounds(simd, &g.cost, index) });
        }
        (total * f32x8::splat(self.stride as f32)).to_array()
    }
}
