//! The first-person renderer: each pixel's ray is cast to the ground, where the track's
//! surface, border and lighting give it a colour. Raised border tubes are found by marching
//! the last part of the ray, so they occlude what lies behind them. Edges are pre-filtered
//! by each pixel's footprint on the ground (anti-aliasing without supersampling), and the
//! textures lose their fine octaves with distance, so the image does not flicker.
//!
//! Alongside the image it writes a label per pixel (drivable, border, off-track, sky), the
//! ground truth for tests and for the ACP baseline.

use nalgebra::Matrix3;
use rayon::prelude::*;
use wide::f32x4;

use super::appearance::{Appearance, Border, Surface};
use super::track::Track;
use crate::camera::Camera;
use crate::error::{Error, Result};

pub const LABEL_DRIVABLE: u8 = 0;
pub const LABEL_BORDER: u8 = 1;
pub const LABEL_OFF_TRACK: u8 = 2;
pub const LABEL_SKY: u8 = 3;

/// Ground farther than this (m) is drawn as sky-coloured haze.
const FAR: f32 = 60.0;

/// The track rasterised for fast lookups: per 5 cm cell, the nearest centre-line sample
/// within `band` m of the track (or none).
#[derive(Clone, Debug)]
struct SurfaceGrid {
    origin: [f32; 2],
    res: f32,
    cols: usize,
    rows: usize,
    nearest: Vec<u32>,
    /// Per centre-line sample, packed in one cache-friendly record:
    /// [x, y, cos heading, sin heading, arc length, half width].
    samples: Vec<[f32; 6]>,
}

/// What the ground is at a point.
#[derive(Clone, Copy, Debug)]
struct Spot {
    /// Signed distance to the border (m), positive on the track.
    d: f32,
    lateral: f32,
    s: f32,
    /// Unit vector pointing away from the track centre, across the nearer border.
    outward: [f32; 2],
}

impl SurfaceGrid {
    fn new(track: &Track, band: f32, res: f32) -> Self {
        let centre = track.centre().to_vec();
        let max_hw = track.half_widths().iter().copied().fold(0.0, f32::max);
        let reach = max_hw + band;
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in &centre {
            for i in 0..2 {
                lo[i] = lo[i].min(p[i] - reach);
                hi[i] = hi[i].max(p[i] + reach);
            }
        }
        let cols = ((hi[0] - lo[0]) / res) as usize + 2;
        let rows = ((hi[1] - lo[1]) / res) as usize + 2;
        let mut by_y: Vec<u32> = (0..centre.len() as u32).collect();
        by_y.sort_by(|a, b| centre[*a as usize][1].total_cmp(&centre[*b as usize][1]));
        let ys: Vec<f32> = by_y.iter().map(|i| centre[*i as usize][1]).collect();
        let mut nearest = vec![u32::MAX; rows * cols];
        nearest.par_chunks_mut(cols).enumerate().for_each(|(j, row)| {
            let y = lo[1] + j as f32 * res;
            let mut best = vec![reach * reach; cols];
            let first = ys.partition_point(|v| *v < y - reach);
            for k in first..ys.len() {
                if ys[k] > y + reach {
                    break;
                }
                let i = by_y[k];
                let c = centre[i as usize];
                let dy2 = (c[1] - y).powi(2);
                let half = (reach * reach - dy2).max(0.0).sqrt();
                let c_lo = (((c[0] - half - lo[0]) / res).floor().max(0.0)) as usize;
                let c_hi = ((((c[0] + half - lo[0]) / res).ceil()) as usize).min(cols - 1);
                for col in c_lo..=c_hi {
                    let x = lo[0] + col as f32 * res;
                    let d2 = (x - c[0]).powi(2) + dy2;
                    if d2 < best[col] {
                        best[col] = d2;
                        row[col] = i;
                    }
                }
            }
        });
        let samples = (0..centre.len())
            .map(|i| {
                let h = track.headings()[i];
                [centre[i][0], centre[i][1], h.cos(), h.sin(), track.arc_length(i), track.half_widths()[i]]
            })
            .collect();
        SurfaceGrid { origin: lo, res, cols, rows, nearest, samples }
    }

    #[inline]
    fn query(&self, x: f32, y: f32) -> Option<Spot> {
        let inv = 1.0 / self.res; // a constant: the division folds away
        let c = ((x - self.origin[0]) * inv + 0.5) as isize;
        let r = ((y - self.origin[1]) * inv + 0.5) as isize;
        if c < 0 || r < 0 || c >= self.cols as isize || r >= self.rows as isize {
            return None;
        }
        let i = self.nearest[r as usize * self.cols + c as usize];
        if i == u32::MAX {
            return None;
        }
        let i = i as usize;
        let [px, py, tx, ty, s0, hw] = self.samples[i];
        let (p, t) = ([px, py], [tx, ty]);
        let (dx, dy) = (x - p[0], y - p[1]);
        let lateral = -dx * t[1] + dy * t[0];
        let side = if lateral >= 0.0 { 1.0 } else { -1.0 };
        Some(Spot {
            d: hw - lateral.abs(),
            lateral,
            s: s0 + dx * t[0] + dy * t[1],
            outward: [-t[1] * side, t[0] * side],
        })
    }
}

/// Unit-variance camera noise values, approximately Gaussian: the sum of four uniform
/// bytes of one hash (Irwin-Hall), centred and scaled.
fn noise_table(seed: u32) -> Vec<f32> {
    (0..1 << 16)
        .map(|i| {
            let bits = (hash(i, 0, seed ^ 0x6e6f_6973) * 16_777_216.0) as u32;
            let bytes = (bits & 63) + ((bits >> 6) & 63) + ((bits >> 12) & 63) + ((bits >> 18) & 63);
            (bytes as f32 / 63.0 - 2.0) * 1.732
        })
        .collect()
}

/// Integer hash to [0, 1).
#[inline]
fn hash(ix: i32, iy: i32, seed: u32) -> f32 {
    let mut h = (ix as u32).wrapping_mul(0x8da6_b343) ^ (iy as u32).wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// floor(x) as an integer without a libm call.
#[inline(always)]
fn floor_i(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x {
        i - 1
    } else {
        i
    }
}

#[inline(always)]
fn hypot(x: f32, y: f32) -> f32 {
    (x * x + y * y).sqrt()
}

#[inline]
fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Value noise in [0, 1) with cells of size 1.
#[inline]
fn value_noise(x: f32, y: f32, seed: u32) -> f32 {
    let (ix, iy) = (floor_i(x), floor_i(y));
    let (tx, ty) = (x - ix as f32, y - iy as f32);
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    let a = hash(ix, iy, seed) + sx * (hash(ix + 1, iy, seed) - hash(ix, iy, seed));
    let b = hash(ix, iy + 1, seed) + sx * (hash(ix + 1, iy + 1, seed) - hash(ix, iy + 1, seed));
    a + sy * (b - a)
}

/// Fractal noise around 0.5: octaves of value noise from cells of `scale` m down, each
/// faded out once it is finer than the pixel's footprint (this is what stops the flicker).
#[inline]
fn fbm(x: f32, y: f32, scale: f32, footprint: f32, seed: u32) -> f32 {
    let (mut sum, mut amp, mut cell) = (0.0, 0.5, scale);
    for k in 0..2 {
        let weight = smoothstep(1.0 * footprint, 3.0 * footprint, cell);
        if weight <= 0.0 {
            break;
        }
        sum += weight * amp * (value_noise(x / cell, y / cell, seed.wrapping_add(k)) - 0.5);
        amp *= 0.5;
        cell *= 0.5;
    }
    0.5 + sum
}

#[inline]
fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])]
}

#[inline]
fn scale(a: [f32; 3], k: f32) -> [f32; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

pub struct Renderer {
    grid: SurfaceGrid,
    appearance: Appearance,
    camera: Camera,
    sun: [f32; 3],
    /// Horizontal length of the tubes' shadow at mid height (m), and the sun's horizontal
    /// direction.
    shadow_reach: f32,
    sun_dir: [f32; 2],
    /// The ground's colour baked on the grid, with its mip chain (each level half the size).
    mips: Vec<Mip>,
    /// The colour of ground beyond the grid (0..255).
    far_ground: f32x4,
    /// Camera noise: unit-variance values, indexed per frame by a pixel permutation.
    noise: Vec<f32>,
}

/// One level of the baked ground colour: texel (i, j) averages 2^k x 2^k grid cells.
#[derive(Clone, Debug)]
struct Mip {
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
    fn downsample(&self) -> Mip {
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
    fn with_geometry(cols: usize, rows: usize, data: Vec<[u8; 4]>, scale: f32, level: u32, origin_res: ([f32; 2], f32)) -> Mip {
        // Texel centres of level k sit at origin + (i 2^k + (2^k - 1) / 2) res.
        let size = (1u32 << level) as f32;
        let offset = 0.5 * (size - 1.0) / size;
        let (origin, _) = origin_res;
        Mip { cols, rows, data, scale, shift: [origin[0] * scale + offset, origin[1] * scale + offset], level, origin_res }
    }

    /// Bilinear colour (0..255 per channel) at world (x, y); None outside the level.
    #[inline(always)]
    fn sample(&self, x: f32, y: f32) -> Option<f32x4> {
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
fn texel(c: [u8; 4]) -> f32x4 {
    f32x4::new([c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32])
}

#[inline(always)]
fn col4(c: [f32; 3]) -> f32x4 {
    f32x4::new([c[0], c[1], c[2], 0.0])
}

#[inline(always)]
fn lerp4(a: f32x4, b: f32x4, t: f32) -> f32x4 {
    f32x4::splat(t).mul_add(b - a, a)
}

const TUBE_COLOUR: [f32; 3] = [0.05, 0.05, 0.06];
const LINE_COLOUR: [f32; 3] = [0.88, 0.88, 0.86];
const LEAF_COLOUR: [f32; 3] = [0.62, 0.38, 0.15];

impl Renderer {
    pub fn new(track: &Track, appearance: Appearance, camera: Camera) -> Result<Self> {
        appearance.validate()?;
        let (ca, sa) = (appearance.sun_azimuth.cos(), appearance.sun_azimuth.sin());
        let (ce, se) = (appearance.sun_elevation.cos(), appearance.sun_elevation.sin());
        let sun = [ca * ce, sa * ce, se];
        let shadow_reach = appearance.border_size / appearance.sun_elevation.tan().max(0.05);
        let grid = SurfaceGrid::new(track, 3.0, 0.05);
        let far_ground = col4(scale(appearance.ground_colour, 255.0));
        let noise = noise_table(appearance.texture_seed as u32);
        let mut renderer = Renderer { grid, appearance, camera, sun, shadow_reach, sun_dir: [ca, sa], mips: Vec::new(), far_ground, noise };
        renderer.bake();
        Ok(renderer)
    }

    /// Bakes the ground colour (texture, ruts, leaves, lines, shadows) once per cell, and its
    /// mip chain for distant, coarse pixels.
    fn bake(&mut self) {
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

    pub fn camera(&self) -> &Camera {
        &self.camera
    }
    pub fn appearance(&self) -> &Appearance {
        &self.appearance
    }

    /// The tube cross-section: a circle of radius r centred r outside the border at height r.
    #[inline]
    fn tube_height(&self, d: f32) -> f32 {
        let r = self.appearance.border_size;
        let e = d + r;
        if e.abs() < r {
            r + (r * r - e * e).sqrt()
        } else {
            0.0
        }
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
                        track = scale(track, 1.0 - 0.18 * rut(0.32).max(rut(-0.32)));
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
                colour = mix(colour, LINE_COLOUR, cover);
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

    /// The label of ground at signed distance `d` from the border.
    #[inline]
    fn label(&self, d: f32) -> u8 {
        let a = &self.appearance;
        if a.border == Border::Lines && (d - (0.5 * a.border_size + 0.02)).abs() < 0.5 * a.border_size {
            LABEL_BORDER
        } else if d > 0.0 {
            LABEL_DRIVABLE
        } else {
            LABEL_OFF_TRACK
        }
    }

    /// The baked ground colour (0..255) at (x, y) for a footprint of `fp` m: trilinear in the mip chain.
    #[inline(always)]
    fn ground(&self, x: f32, y: f32, fp: f32) -> f32x4 {
        // log2 from the float's exponent and a linear mantissa: plenty for a level of detail.
        let bits = (fp * (1.0 / self.grid.res)).max(1.0).to_bits();
        let exponent = ((bits >> 23) as usize).wrapping_sub(127); // >= 0: the ratio is >= 1
        let (k, t) = if exponent + 1 < self.mips.len() {
            (exponent, f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000) - 1.0)
        } else {
            (self.mips.len() - 1, 0.0)
        };
        // Blend two levels only near the switch between them: trilinear where it shows,
        // one level's fetches elsewhere.
        let t = ((t - 0.3) * 2.5).clamp(0.0, 1.0);
        if t <= 0.0 {
            return self.mips[k].sample(x, y).unwrap_or(self.far_ground);
        }
        let b = self.mips[k + 1].sample(x, y);
        if t >= 1.0 {
            if let Some(b) = b {
                return b;
            }
        }
        match (self.mips[k].sample(x, y), b) {
            (Some(a), Some(b)) => lerp4(a, b, t),
            (a, b) => a.or(b).unwrap_or(self.far_ground),
        }
    }

    /// Marches the part of the ray below the tube tops, from `a` (where the ray is at the
    /// tubes' top height) to the ground point `g`, in ground-plane steps bounded by the
    /// distance to the tubes. Returns the tube's shading factor if the ray hits one.
    #[inline]
    fn tube_hit(&self, cam: [f32; 3], g: [f32; 2], dist: f32, d_g: f32) -> Option<f32> {
        let r = self.appearance.border_size;
        let top = 2.0 * r;
        if cam[2] <= top {
            return None;
        }
        // The ray's ground-plane run below the tube tops is this fraction of the distance.
        let below = top / cam[2];
        let len = dist * below;
        // The distance to the border changes at most 1 m per metre along the ground, so a
        // ray ending farther than `len` from the tubes cannot touch them.
        if (d_g + r).abs() > r + len + 0.01 {
            return None;
        }
        let seg = [(g[0] - cam[0]) * below, (g[1] - cam[1]) * below];
        let start = [g[0] - seg[0], g[1] - seg[1]];
        let mut along = 0.0f32; // metres from `start` towards g
        for _ in 0..32 {
            let w = (along / len.max(1e-6)).min(1.0);
            let (px, py) = (start[0] + w * seg[0], start[1] + w * seg[1]);
            let spot = self.grid.query(px, py)?;
            let gap = (spot.d + r).abs() - r;
            let z = top * (1.0 - w);
            if gap <= 0.0 {
                let h = self.tube_height(spot.d);
                if z <= h {
                    // Shade by the tube's normal against the sun.
                    let e = (spot.d + r) / r; // -1 .. 1 across the tube, + towards the track
                    let nz = ((z - r) / r).clamp(-1.0, 1.0);
                    let nh = -e; // outward component
                    let n = [spot.outward[0] * nh, spot.outward[1] * nh, nz];
                    let lambert = (n[0] * self.sun[0] + n[1] * self.sun[1] + n[2] * self.sun[2]).max(0.0);
                    return Some(0.5 + 1.6 * lambert);
                }
                along += 0.25 * r;
            } else {
                along += gap.max(0.25 * r);
            }
            if along > len {
                return None;
            }
        }
        None
    }

    /// Renders the camera view from `pose = (x, y, yaw)` with body `roll`. `frame` seeds the
    /// camera noise. `rgb` is HxWx3, `labels` HxW.
    pub fn render(&self, pose: [f32; 3], roll: f32, frame: u64, rgb: &mut [u8], labels: Option<&mut [u8]>) -> Result<()> {
        let (w, h) = (self.camera.width() as usize, self.camera.height() as usize);
        if rgb.len() != w * h * 3 {
            return Err(Error::shape("image buffer", format!("({h}, {w}, 3)"), format!("{} bytes", rgb.len())));
        }
        if let Some(l) = &labels {
            if l.len() != w * h {
                return Err(Error::shape("label buffer", format!("({h}, {w})"), format!("{} bytes", l.len())));
            }
        }
        if pose.iter().chain([&roll]).any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "pose".into(), value: f64::NAN });
        }
        let p = self.camera.matrix_with_roll(roll as f64);
        let hom = Matrix3::from_columns(&[p.column(0).into_owned(), p.column(1).into_owned(), p.column(3).into_owned()]);
        let inv = hom.try_inverse().ok_or_else(|| Error::config("camera", "cannot see the ground plane"))?;
        // Camera centre: the null vector of P.
        let m = p.fixed_view::<3, 3>(0, 0).into_owned();
        let centre = m.try_inverse().map(|mi| -(mi * p.column(3)));
        let (sy, cy) = (pose[2] as f64).sin_cos();
        let to_world = |v: [f64; 2]| -> [f32; 2] {
            [(pose[0] as f64 + cy * v[0] - sy * v[1]) as f32, (pose[1] as f64 + sy * v[0] + cy * v[1]) as f32]
        };
        let cam = match centre {
            Some(c) => {
                let wc = to_world([c[0], c[1]]);
                [wc[0], wc[1], c[2] as f32]
            }
            None => [pose[0], pose[1], 0.0],
        };
        // Pixel -> world ground point in one homography: the pose's rigid motion composed
        // with the inverse camera homography. A row is then a linear sweep in u.
        let pose_h = Matrix3::new(cy, -sy, pose[0] as f64, sy, cy, pose[1] as f64, 0.0, 0.0, 1.0);
        let world = pose_h * inv;
        // The depth of the ground point, times its homogeneous weight: in front iff the sign
        // matches the weight's.
        let depth = nalgebra::RowVector3::new(p[(2, 0)], p[(2, 1)], p[(2, 3)]) * inv;
        let a = &self.appearance;
        let light = col4(scale(a.tint, a.brightness));
        let sky_light = a.brightness.min(1.2) * 255.0;
        let sky_top = [0.45, 0.62, 0.85];
        let sky_low = [0.80, 0.86, 0.92];
        let haze_colour = col4(scale(mix(sky_low, sky_top, 0.2), 255.0));
        // The noise: one table, a new pixel permutation per frame (an odd stride is a
        // bijection modulo the table's power-of-two size, so no value repeats in a frame).
        let frame_hash = |k: u32| (hash(frame as i32, (frame >> 32) as i32 ^ k as i32, a.texture_seed as u32 ^ 0x2c1b_3c6d) * 16_777_216.0) as u32;
        let (stride, offset) = (frame_hash(1) | 1, frame_hash(2));
        let noise_mask = self.noise.len() - 1;
        let noise_on = a.camera_noise > 0.0;
        let mut dummy = Vec::new();
        let labels: &mut [u8] = match labels {
            Some(l) => l,
            None => {
                dummy.resize(w * h, 0);
                &mut dummy
            }
        };
        // Ground points of one pixel row, and of the row below for the footprints.
        let ground_row = |v: f64, out: &mut Vec<Option<[f32; 2]>>| {
            out.clear();
            let (base, step) = (world * nalgebra::Vector3::new(0.5, v, 1.0), world.column(0).into_owned());
            let (d0, d_step) = (depth[0] * 0.5 + depth[1] * v + depth[2], depth[0]);
            out.extend((0..=w).map(|col| {
                let c = col as f64;
                let g = base + step * c;
                let d = d0 + d_step * c;
                // In front of the camera (depth / weight > 0) and not at infinity.
                (g.z.abs() > 1e-12 && d * g.z > 1e-6 * g.z * g.z).then(|| {
                    let iz = 1.0 / g.z;
                    [(g.x * iz) as f32, (g.y * iz) as f32]
                })
            }));
        };
        // Rows go in bands of ROWS per task, so each row's ground points serve as the footprint
        // neighbours of the row above: about 1.1 homography evaluations per pixel.
        const ROWS: usize = 8;
        let bands = rgb.par_chunks_mut(w * 3 * ROWS).zip(labels.par_chunks_mut(w * ROWS)).enumerate();
        bands.for_each(|(band, (out_band, lab_band))| {
            let first = band * ROWS;
            let n = out_band.len() / (w * 3);
            let mut points: Vec<Vec<Option<[f32; 2]>>> = (0..=n).map(|_| Vec::with_capacity(w + 1)).collect();
            for (k, p) in points.iter_mut().enumerate() {
                ground_row((first + k) as f64 + 0.5, p);
            }
            for k in 0..n {
                let row = first + k;
                let (this, below) = (&points[k], &points[k + 1]);
                let out = &mut out_band[k * w * 3..(k + 1) * w * 3];
                let lab = &mut lab_band[k * w..(k + 1) * w];
                let sky = col4(scale(mix(sky_low, sky_top, 1.0 - row as f32 / h as f32), sky_light));
                for col in 0..w {
                    let (mut lit, mut label) = (sky, LABEL_SKY);
                    if let Some(g) = this[col] {
                        let dist = hypot(g[0] - cam[0], g[1] - cam[1]);
                        if dist < FAR {
                            // The pixel's footprint on the ground: the larger step to a neighbour.
                            let fp = match (this[col + 1], below[col]) {
                                (Some(n1), Some(n2)) => {
                                    let d1 = (n1[0] - g[0]).powi(2) + (n1[1] - g[1]).powi(2);
                                    let d2 = (n2[0] - g[0]).powi(2) + (n2[1] - g[1]).powi(2);
                                    d1.max(d2).sqrt().min(2.0)
                                }
                                _ => 2.0,
                            };
                            let d_g = self.grid.query(g[0], g[1]).map_or(-10.0, |s| s.d);
                            let mut colour = self.ground(g[0], g[1], fp);
                            label = self.label(d_g);
                            if a.border == Border::Tubes {
                                if let Some(shade) = self.tube_hit(cam, g, dist, d_g) {
                                    colour = col4(scale(TUBE_COLOUR, 255.0 * if a.flat { 1.0 } else { shade }));
                                    label = LABEL_BORDER;
                                }
                            }
                            // Haze towards the horizon hides the aliasing of the far field.
                            if dist > 0.5 * FAR {
                                colour = lerp4(colour, haze_colour, smoothstep(0.5 * FAR, FAR, dist));
                            }
                            lit = colour * light;
                        }
                    }
                    if noise_on {
                        let i = ((row * w + col) as u32).wrapping_mul(stride).wrapping_add(offset) as usize & noise_mask;
                        lit += f32x4::splat(self.noise[i] * a.camera_noise);
                    }
                    let px = (lit + f32x4::splat(0.5)).fast_max(f32x4::ZERO).fast_min(f32x4::splat(255.0)).fast_trunc_int().to_array();
                    out[col * 3..col * 3 + 3].copy_from_slice(&[px[0] as u8, px[1] as u8, px[2] as u8]);
                    lab[col] = label;
                }
            }
        });
        Ok(())
    }

    /// A top-down view: `width` x `height` pixels of `resolution` m centred on `centre`,
    /// north (+y) up. Tubes are drawn as a dark band.
    pub fn top_down(&self, centre: [f32; 2], resolution: f32, width: usize, height: usize, rgb: &mut [u8]) -> Result<()> {
        crate::error::check_positive("resolution", resolution)?;
        if rgb.len() != width * height * 3 {
            return Err(Error::shape("image buffer", format!("({height}, {width}, 3)"), format!("{} bytes", rgb.len())));
        }
        let light = col4(scale(self.appearance.tint, self.appearance.brightness));
        let tube = col4(scale(TUBE_COLOUR, 255.0));
        rgb.par_chunks_mut(width * 3).enumerate().for_each(|(row, out)| {
            for col in 0..width {
                let x = centre[0] + (col as f32 + 0.5 - 0.5 * width as f32) * resolution;
                let y = centre[1] + (0.5 * height as f32 - row as f32 - 0.5) * resolution;
                let mut c = self.ground(x, y, resolution);
                if self.appearance.border == Border::Tubes {
                    if let Some(s) = self.grid.query(x, y) {
                        let r = self.appearance.border_size;
                        let cover = 1.0 - smoothstep(r - 0.5 * resolution, r + 0.5 * resolution, (s.d + r).abs());
                        c = lerp4(c, tube, cover);
                    }
                }
                let px = (c * light + f32x4::splat(0.5)).fast_max(f32x4::ZERO).fast_min(f32x4::splat(255.0)).fast_trunc_int().to_array();
                out[col * 3..col * 3 + 3].copy_from_slice(&[px[0] as u8, px[1] as u8, px[2] as u8]);
            }
        });
        Ok(())
    }
}
