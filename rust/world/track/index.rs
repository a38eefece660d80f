//! The track's spatial index: centre-line samples bucketed by square cells, for
//! nearest-point queries.

/// Cell size of the spatial index (m).
const CELL: f32 = 1.0;

/// Centre-line samples bucketed by square cells (1 m, larger on a huge track so that the
/// index stays within [`MAX_INDEX_CELLS`]), for nearest-point queries.
#[derive(Clone, Debug)]
pub(super) struct Grid {
    origin: [f32; 2],
    cell: f32,
    pub(super) cols: usize,
    pub(super) rows: usize,
    cells: Vec<Vec<u32>>,
}

/// The most cells of a track's index (a 1 km square at 1 m).
#[doc(hidden)] // for rust/tests
pub const MAX_INDEX_CELLS: usize = 1_000_000;
/// Points more than this many cells from the index are located by a scan in f64: exact at any
/// distance, and no ring search that grows with it.
const FAR_CELLS: f64 = 10_000.0;

/// The box around `points`, each padded by `pad(i)` m: (lower, upper) corners.
pub(super) fn bounds(points: &[[f32; 2]], pad: impl Fn(usize) -> f32) -> ([f32; 2], [f32; 2]) {
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for (k, p) in points.iter().enumerate() {
        let r = pad(k);
        for i in 0..2 {
            lo[i] = lo[i].min(p[i] - r);
            hi[i] = hi[i].max(p[i] + r);
        }
    }
    (lo, hi)
}

impl Grid {
    pub(super) fn new(points: &[[f32; 2]]) -> Self {
        let (lo, hi) = bounds(points, |_| 0.0);
        let (w, h) = ((hi[0] - lo[0]) as f64, (hi[1] - lo[1]) as f64);
        let mut cell = CELL;
        if (w / CELL as f64 + 1.0) * (h / CELL as f64 + 1.0) > MAX_INDEX_CELLS as f64 {
            cell = ((w * h / MAX_INDEX_CELLS as f64).sqrt() * 1.01).max(w.max(h) / (MAX_INDEX_CELLS as f64 - 2.0)) as f32 + CELL;
        }
        let cols = ((hi[0] - lo[0]) / cell) as usize + 1;
        let rows = ((hi[1] - lo[1]) / cell) as usize + 1;
        let mut cells = vec![Vec::new(); cols * rows];
        for (i, p) in points.iter().enumerate() {
            let c = ((p[0] - lo[0]) / cell) as usize;
            let r = ((p[1] - lo[1]) / cell) as usize;
            cells[r * cols + c].push(i as u32);
        }
        Grid { origin: lo, cell, cols, rows, cells }
    }

    /// Index of the sample nearest to `p`, searching rings of cells outwards; `None` for a
    /// point too far from the index for a ring search ([`Track::locate`](super::Track::locate) scans then).
    pub(super) fn nearest(&self, points: &[[f32; 2]], p: [f32; 2]) -> Option<usize> {
        let fc = ((p[0] - self.origin[0]) / self.cell).floor() as f64;
        let fr = ((p[1] - self.origin[1]) / self.cell).floor() as f64;
        let beyond = |v: f64, n: usize| (-v).max(v - (n as f64 - 1.0)).max(0.0);
        let out = beyond(fc, self.cols).max(beyond(fr, self.rows));
        if out.is_nan() || out > FAR_CELLS {
            return None;
        }
        let (c0, r0) = (fc as i64, fr as i64);
        let (rows, cols) = (self.rows as i64, self.cols as i64);
        let (mut best, mut best_d2) = (0usize, f32::INFINITY);
        let max_ring = rows.max(cols) + c0.abs().max(r0.abs()) + 1;
        for ring in 0..=max_ring {
            // Every point in ring k is at least (k - 1) cells away.
            let reach = (ring - 1).max(0) as f32 * self.cell;
            if best_d2.is_finite() && reach * reach > best_d2 {
                break;
            }
            let mut visit = |r: i64, c: i64| {
                for &i in &self.cells[r as usize * self.cols + c as usize] {
                    let q = points[i as usize];
                    let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
                    if d2 < best_d2 {
                        (best, best_d2) = (i as usize, d2);
                    }
                }
            };
            // The ring's cells inside the grid, row by row and left to right: its top and
            // bottom rows whole, the rows between at their two ends.
            for r in (r0 - ring).max(0)..=(r0 + ring).min(rows - 1) {
                if (r - r0).abs() == ring {
                    for c in (c0 - ring).max(0)..=(c0 + ring).min(cols - 1) {
                        visit(r, c);
                    }
                } else {
                    for c in [c0 - ring, c0 + ring] {
                        if (0..cols).contains(&c) {
                            visit(r, c);
                        }
                    }
                }
            }
        }
        Some(best)
    }
}
