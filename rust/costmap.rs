//! The two maps MPPI reads its crash cost from.
//!
//! - [`ImageCostmap`]: a first-person costmap as large as the camera image (the AIRL costmap),
//!   borrowed from the caller for one control step, never copied.
//! - [`WorldMap`]: a metric grid in the AutoRally convention (0 on the centre line, 1 on the
//!   border, above 1 off the track), for the expert that knows the track map.

use crate::error::{check_finite, check_positive, Error, Result};

/// A row-major `height x width` costmap in image space; pixel `(col, row)` from the top-left.
#[derive(Clone, Copy, Debug)]
pub struct ImageCostmap<'a> {
    data: &'a [f32],
    width: usize,
    height: usize,
}

impl<'a> ImageCostmap<'a> {
    pub fn new(data: &'a [f32], width: usize, height: usize) -> Result<Self> {
        if data.len() != width * height {
            return Err(Error::shape("costmap", format!("({height}, {width})"), format!("{} values", data.len())));
        }
        check_finite("costmap", data)?;
        Ok(Self { data, width, height })
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    pub fn data(&self) -> &'a [f32] {
        self.data
    }

    /// Value of the pixel containing `(col, row)`. The caller guarantees it is inside.
    #[inline(always)]
    pub fn at(&self, col: f32, row: f32) -> f32 {
        self.data[self.index(col, row)]
    }

    /// Row-major index of the pixel containing `(col, row)` (truncated, clamped to the image).
    #[inline(always)]
    pub fn index(&self, col: f32, row: f32) -> usize {
        let (c, r) = ((col as usize).min(self.width - 1), (row as usize).min(self.height - 1));
        r * self.width + c
    }
}

/// A metric grid: `data[j * cols + i]` is the value at world point
/// `(origin_x + i * resolution, origin_y + j * resolution)`; lookups interpolate bilinearly.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldMap {
    data: Vec<f32>,
    cols: usize,
    rows: usize,
    origin: [f32; 2],
    resolution: f32,
    /// The value read outside the grid (off the map counts as off the track).
    pub outside_value: f32,
}

/// The default [`WorldMap::outside_value`]: twice the border's 1, off the track.
pub const DEFAULT_OUTSIDE_VALUE: f32 = 2.0;

impl WorldMap {
    pub fn new(data: Vec<f32>, rows: usize, cols: usize, origin: [f32; 2], resolution: f32) -> Result<Self> {
        if rows < 2 || cols < 2 || data.len() != rows * cols {
            return Err(Error::shape("world map", "(rows >= 2, cols >= 2)", format!("{} values for {rows}x{cols}", data.len())));
        }
        check_finite("world map", &data)?;
        check_finite("world map origin", &origin)?;
        check_positive("world map resolution", resolution)?;
        Ok(Self { data, cols, rows, origin, resolution, outside_value: DEFAULT_OUTSIDE_VALUE })
    }

    pub fn rows(&self) -> usize {
        self.rows
    }
    pub fn cols(&self) -> usize {
        self.cols
    }
    pub fn origin(&self) -> [f32; 2] {
        self.origin
    }
    pub fn resolution(&self) -> f32 {
        self.resolution
    }
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Bilinear value at world point `(x, y)`.
    #[inline]
    pub fn value(&self, x: f32, y: f32) -> f32 {
        let gx = (x - self.origin[0]) / self.resolution;
        let gy = (y - self.origin[1]) / self.resolution;
        // The negated comparison also catches NaN.
        if !(gx >= 0.0 && gy >= 0.0 && gx <= (self.cols - 1) as f32 && gy <= (self.rows - 1) as f32) {
            return self.outside_value;
        }
        let (i, j) = ((gx as usize).min(self.cols - 2), (gy as usize).min(self.rows - 2));
        let (fx, fy) = (gx - i as f32, gy - j as f32);
        let at = |i: usize, j: usize| self.data[j * self.cols + i];
        let top = at(i, j) + fx * (at(i + 1, j) - at(i, j));
        let bottom = at(i, j + 1) + fx * (at(i + 1, j + 1) - at(i, j + 1));
        top + fy * (bottom - top)
    }
}
