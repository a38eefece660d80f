//! The ground's material: its colour from the look (texture, ruts, leaves, lines, shadows),
//! baked once per raster cell, and the mip chain that distant, coarse pixels sample.

use rayon::prelude::*;
use wide::f32x4;

use super::noise::*;
use super::Renderer;
use crate::world::appearance::{Border, Surface};

pub(super) const LEAF_COLOUR: [f32; 3] = [0.62, 0.38, 0.15];

/// One level of the baked ground colour: texel (i, j) averages 2^k x 2^k grid cells.
#[derive(Clone, Debug)]
pub(super) struct Mip {
    cols: usize,
    rows: usize,
    /// RGB plus a pad byte, so one texel is one aligned 32-bit load.
    data: Vec<[u8; 4]>,
    /// Texel coordinates of world (x, y): (x * scale - shift[0], y * scale - shift[1]).
    scale: f32,
    shift: [f32; 2],
    level: u32,
    origin_res: ([f32; 2], f32),
}

impl Mip {
    pub(super) fn downsample(&self) -> Mip {
        let (cols, rows) = (self.cols.div_ceil(2), self.rows.div_ceil(2));
        let mut data = vec![[0u8; 4]; cols * rows];
        data.par_chunks_mut(cols).enumerate().for_each(|(j, row)| {
            for (i, texel) in row.iter_mut().enumerate() {
                let mut acc = [0u32; 4];
                for (dj, di) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                    let (ii, jj) = ((2 * i + di).min(self.cols - 1), (2 * j + dj).min(self.rows - 1));
                    let c = self.data[jj * self.cols + ii];
                    for ch in 0..4 {
                        acc[ch] += c[ch] as u32;
                    }
                }
                *texel = acc.map(|v| ((v + 2) / 4) as u8);
            }
        });
        Mip::with_geometry(cols, rows, data, self.scale * 0.5, self.level + 1, self.origin_res)
    }
}

impl Mip {
    /// Level `level` of a chain whose level 0 has cells of `res` m at `origin`.
    pub(super) fn with_geometry(cols: usize, rows: usize, data: Vec<[u8; 4]>, scale: f32, level: u32, origin_res: ([f32; 2], f32)) -> Mip {
        // Texel centres of level k sit at origin + (i 2^k + (2^k - 1) / 2) res.
        let size = (1u32 << level) as f32;
        let offset = 0.5 * (size - 1.0) / size;
        let (origin, _) = origin_res;
        Mip { cols, rows, data, scale, shift: [origin[0] * scale + offset, origin[1] * scale + offset], level, origin_res }
    }

    /// Bilinear colour (0..255 per channel) at world (x, y); None outside the level.
    #[inline(always)]
    pub(super) fn sample(&self, x: f32, y: f32) -> Option<f32x4> {
        let u = x * self.scale - self.shift[0];
        let v = y * self.scale - self.shift[1];
        let (i, j) = (floor_i(u), floor_i(v));
        // One unsigned compare per axis covers both ends.
        if (i as u32) >= (self.cols as u32).wrapping_sub(1) || (j as u32) >= (self.rows as u32).wrapping_sub(1) {
            return None;
        }
        let (tu, tv) = (f32x4::splat(u - i as f32), f32x4::splat(v - j as f32));
        let base = j as usize * self.cols + i as usize;
        let row0 = &self.data[base..base + 2];
        let row1 = &self.data[base + self.cols..base + self.cols + 2];
        let (c00, c10, c01, c11) = (texel(row0[0]), texel(row0[1]), texel(row1[0]), texel(row1[1]));
        let top = tu.mul_add(c10 - c00, c00);
        let bottom = tu.mul_add(c11 - c01, c01);
        Some(tv.mul_add(bottom - top, top))
    }
}

#[inline(always)]
pub(super) fn texel(c: [u8; 4]) -> f32x4 {
    f32x4::new([c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32])
}

#[inline(always)]
pub(super) fn col4(c: [f32; 3]) -> f32x4 {
    f32x4::new([c[0], c[1], c[2], 0.0])
}

#[inline(always)]
pub(super) fn lerp4(a: f32x4, b: f32x4, t: f32) -> f32x4 {
    f32x4::splat(t).mul_add(b - a, a)
}

impl Renderer {
    /// Bakes the ground colour (texture, ruts, leaves, lines, shadows) once per cell, and its
    /// mip chain for distant, coarse pixels.
    pub(super) fn bake(&mut self) {
        let g = &self.grid;
        let mut base = vec![[0u8; 4]; g.cols * g.rows];
        base.par_chunks_mut(g.cols).enumerate().for_each(|(j, row)| {
            for (i, texel) in row.iter_mut().enumerate() {
                let c = self.albedo(g.origin[0] + i as f32 * g.res, g.origin[1] + j as f32 * g.res, g.res);
                let c = c.map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8);
                *texel = [c[0], c[1], c[2], 0];
            }
        });
        let mut mips = vec![Mip::with_geometry(g.cols, g.rows, base, 1.0 / g.res, 0, (g.origin, g.res))];
        while mips.len() < 6 && mips.last().is_some_and(|m| m.cols > 4 && m.rows > 4) {
            let next = mips.last().unwrap().downsample();
            mips.push(next);
        }
        self.mips = mips;
    }

    /// Colour and label of the ground at world point (x, y) for a pixel covering about
    /// `footprint` m of ground.
    #[inline]
    fn albedo(&self, x: f32, y: f32, footprint: f32) -> [f32; 3] {
        let a = &self.appearance;
        let seed = a.texture_seed as u32;
        let fp = footprint.max(1e-3);
        let spot = self.grid.query(x, y);
        let d = spot.map_or(-10.0, |s| s.d);
        // The track edge, filtered over the footprint; each texture only where it shows.
        let on_track = smoothstep(-0.5 * fp, 0.5 * fp, d);
        let grass = if a.flat || on_track >= 1.0 { a.ground_colour } else { scale(a.ground_colour, 0.75 + 0.5 * fbm(x, y, 0.8, fp, seed ^ 0x9e37)) };
        let mut track = a.track_colour;
        if !a.flat && on_track > 0.0 {
            match a.surface {
                Surface::Dirt => {
                    track = scale(track, 0.8 + 0.4 * fbm(x, y, 0.6, fp, seed));
                    if let Some(s) = spot {
                        // Two ruts along the driving line, with a little wander.
                        let wander = 0.1 * (value_noise(s.s * 0.15, 0.0, seed ^ 7) - 0.5);
                        let rut = |c: f32| 1.0 - smoothstep(0.06, 0.06 + fp, (s.lateral - c - wander).abs());
                        track = scale(track, 1.0 - a.rut_depth * rut(0.32).max(rut(-0.32)));
                    }
                    // Fallen leaves: a few per square metre; sub-pixel ones fade into the mean.
                    let (cx, cy) = (floor_i(x / 0.25) as f32, floor_i(y / 0.25) as f32);
                    let h = hash(cx as i32, cy as i32, seed ^ 0x51ed);
                    if h < 0.1 {
                        let lx = (cx + 0.2 + 0.6 * hash(cx as i32, cy as i32, seed ^ 1)) * 0.25;
                        let ly = (cy + 0.2 + 0.6 * hash(cx as i32, cy as i32, seed ^ 2)) * 0.25;
                        let r = hypot(x - lx, y - ly);
                        let cover = (1.0 - smoothstep(0.04, 0.04 + fp, r)) * (1.0 - smoothstep(0.05, 0.2, fp));
                        track = mix(track, LEAF_COLOUR, cover);
                    }
                }
                Surface::Tarmac => track = scale(track, 0.9 + 0.2 * fbm(x, y, 0.15, fp, seed)),
            }
        }
        let mut colour = mix(grass, track, on_track);
        match a.border {
            Border::Lines => {
                let w = a.border_size;
                let centre = 0.5 * w + 0.02;
                let cover = 1.0 - smoothstep(0.5 * w - 0.5 * fp, 0.5 * w + 0.5 * fp, (d - centre).abs());
                colour = mix(colour, a.line_colour, cover);
            }
            Border::Tubes if !a.flat => {
                // The tubes' shadow, cast away from the sun: the ray from this point towards
                // the sun passes through a tube at mid height r, a distance r / tan(elevation)
                // towards the sun.
                let (r, k) = (a.border_size, self.shadow_reach);
                if spot.is_some() && (d + r).abs() < 2.0 * r + k {
                    if let Some(q) = self.grid.query(x + self.sun_dir[0] * k, y + self.sun_dir[1] * k) {
                        if self.tube_height(q.d) > r {
                            colour = scale(colour, 0.55);
                        }
                    }
                }
            }
            _ => {}
        }
        if !a.flat && a.tree_shadows > 0.0 {
            let n = value_noise(x * 0.45, y * 0.45, seed ^ 0x7ee5);
            let shade = smoothstep(1.0 - a.tree_shadows - 0.06, 1.0 - a.tree_shadows + 0.06, n);
            colour = scale(colour, 1.0 - 0.45 * shade);
        }
        colour
    }
}
