//! The first-person renderer: each pixel's ray is cast to the ground, where the track's
//! surface, border and lighting give it a colour. Raised border tubes are found by marching
//! the last part of the ray, so they occlude what lies behind them. Edges are pre-filtered
//! by each pixel's footprint on the ground (anti-aliasing without supersampling), and the
//! textures lose their fine octaves with distance, so the image does not flicker.
//!
//! Alongside the image it writes a label per pixel (drivable, border, off-track, sky), the
//! ground truth for tests and for the ACP baseline.

mod material;
#[doc(hidden)] // for rust/tests
pub mod noise;
#[doc(hidden)]
pub mod surface;

use nalgebra::Matrix3;
use rayon::prelude::*;
use wide::f32x4;

use super::appearance::{Appearance, Border};
use super::track::Track;
use crate::camera::Camera;
use crate::error::{Error, Result};
use material::{col4, lerp4, Mip};
use noise::*;
use surface::SurfaceGrid;

pub const LABEL_DRIVABLE: u8 = 0;
pub const LABEL_BORDER: u8 = 1;
pub const LABEL_OFF_TRACK: u8 = 2;
pub const LABEL_SKY: u8 = 3;

/// Ground farther than this (m) is drawn as sky-coloured haze.
const FAR: f32 = 60.0;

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

impl Renderer {
    pub fn new(track: &Track, appearance: Appearance, camera: Camera) -> Result<Self> {
        appearance.validate()?;
        let (ca, sa) = (appearance.sun_azimuth.cos(), appearance.sun_azimuth.sin());
        let (ce, se) = (appearance.sun_elevation.cos(), appearance.sun_elevation.sin());
        let sun = [ca * ce, sa * ce, se];
        let shadow_reach = appearance.border_size / appearance.sun_elevation.tan().max(0.05);
        let grid = SurfaceGrid::new(track, 3.0, 0.05)?;
        let far_ground = col4(scale(appearance.ground_colour, 255.0));
        let noise = noise_table(appearance.texture_seed as u32);
        let mut renderer = Renderer { grid, appearance, camera, sun, shadow_reach, sun_dir: [ca, sa], mips: Vec::new(), far_ground, noise };
        renderer.bake();
        Ok(renderer)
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
        let (sky_top, sky_low) = (a.sky_top, a.sky_low);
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
                                    colour = col4(scale(a.tube_colour, 255.0 * if a.flat { 1.0 } else { shade }));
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
        if a.blur > 0.0 {
            blur3(rgb, w, h, a.blur);
        }
        Ok(())
    }

    /// A top-down view: `width` x `height` pixels of `resolution` m centred on `centre`,
    /// north (+y) up. Tubes are drawn as a dark band.
    pub fn top_down(&self, centre: [f32; 2], resolution: f32, width: usize, height: usize, rgb: &mut [u8]) -> Result<()> {
        crate::error::check_positive("resolution", resolution)?;
        if width.checked_mul(height).and_then(|n| n.checked_mul(3)) != Some(rgb.len()) {
            return Err(Error::shape("image buffer", format!("({height}, {width}, 3)"), format!("{} bytes", rgb.len())));
        }
        let light = col4(scale(self.appearance.tint, self.appearance.brightness));
        let tube = col4(scale(self.appearance.tube_colour, 255.0));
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

/// Mixes each pixel with the mean of its 3x3 neighbourhood (clamped at the edges) by `amount`:
/// the camera blur of a shifted look.
fn blur3(rgb: &mut [u8], w: usize, h: usize, amount: f32) {
    let src = rgb.to_vec();
    rgb.par_chunks_mut(w * 3).enumerate().for_each(|(r, out)| {
        for c in 0..w {
            for ch in 0..3 {
                let mut sum = 0u32;
                for dr in [-1i64, 0, 1] {
                    for dc in [-1i64, 0, 1] {
                        let rr = (r as i64 + dr).clamp(0, h as i64 - 1) as usize;
                        let cc = (c as i64 + dc).clamp(0, w as i64 - 1) as usize;
                        sum += src[(rr * w + cc) * 3 + ch] as u32;
                    }
                }
                let own = src[(r * w + c) * 3 + ch] as f32;
                out[c * 3 + ch] = (own + amount * (sum as f32 / 9.0 - own) + 0.5).clamp(0.0, 255.0) as u8;
            }
        }
    });
}
