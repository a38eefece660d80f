//! How a track looks: surface, border kind, lighting and camera noise. The default is track
//! A's look; the other presets' looks live in their records (`presets.rs`, which sits above
//! this module and `track.rs`: neither imports it); a random look comes from a seed.

use crate::error::{check_non_negative, Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// Packed dirt with ruts along the driving line and fallen leaves.
    Dirt,
    /// Grey tarmac with fine grain.
    Tarmac,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Border {
    /// Raised black plastic tubes lying just outside the border (AutoRally's track).
    Tubes,
    /// White tape or paint on the ground just inside the border.
    Lines,
    /// Nothing but the change of surface.
    None,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Appearance {
    pub surface: Surface,
    pub border: Border,
    /// Base colours (linear RGB in [0, 1]) of the track surface and of the ground off it.
    pub track_colour: [f32; 3],
    pub ground_colour: [f32; 3],
    /// Sun direction: azimuth (rad, world frame, counter-clockwise from +x) and elevation.
    pub sun_azimuth: f32,
    pub sun_elevation: f32,
    /// Overall light level and its colour (a late-afternoon light is orange).
    pub brightness: f32,
    pub tint: [f32; 3],
    /// Share of the ground under dappled tree shadow, 0 to 1.
    pub tree_shadows: f32,
    /// Simulator-style flat shading: no texture, no shadows, no noise.
    pub flat: bool,
    /// Standard deviation of the per-pixel camera noise (0-255 units).
    pub camera_noise: f32,
    /// Radius of the border tubes (m) or width of the lines (m).
    pub border_size: f32,
    /// How much the two ruts along a dirt track's driving line darken it (0: none).
    pub rut_depth: f32,
    /// Seed of the texture pattern.
    pub texture_seed: u64,
    /// The sky's colour at the top of the image and at the horizon.
    pub sky_top: [f32; 3],
    pub sky_low: [f32; 3],
    /// The colour of the border tubes and of the border lines.
    pub tube_colour: [f32; 3],
    pub line_colour: [f32; 3],
    /// Camera blur: the share (0 to 1) of each pixel replaced by its 3x3 neighbourhood's mean.
    pub blur: f32,
}

/// The strongest shift of [`Appearance::shifted`].
pub const MAX_SHIFT: u32 = 6;

/// The defaults of the sky and border colours (the real tracks' looks).
pub const SKY_TOP: [f32; 3] = [0.45, 0.62, 0.85];
pub const SKY_LOW: [f32; 3] = [0.80, 0.86, 0.92];
pub const TUBE_COLOUR: [f32; 3] = [0.05, 0.05, 0.06];
pub const LINE_COLOUR: [f32; 3] = [0.88, 0.88, 0.86];

impl Default for Appearance {
    /// Track A's look (the training track): packed dirt, grass, black tubes, a high sun and
    /// dappled shadow. A track without a record wears it.
    fn default() -> Self {
        Appearance {
            surface: Surface::Dirt,
            border: Border::Tubes,
            track_colour: [0.47, 0.37, 0.27],
            ground_colour: [0.24, 0.40, 0.15],
            sun_azimuth: 0.8,
            sun_elevation: 0.9,
            brightness: 1.0,
            tint: [1.0, 1.0, 1.0],
            tree_shadows: 0.3,
            flat: false,
            camera_noise: 3.0,
            border_size: 0.075,
            rut_depth: 0.18,
            texture_seed: 11,
            sky_top: SKY_TOP,
            sky_low: SKY_LOW,
            tube_colour: TUBE_COLOUR,
            line_colour: LINE_COLOUR,
            blur: 0.0,
        }
    }
}

impl Appearance {
    /// A random look from a seed: surface, border kind, colours, sun and shadows, for tracks
    /// the networks have never seen.
    pub fn random(seed: u64) -> Self {
        let mut state = seed ^ 0x6170_7065_6172_616e;
        let mut u = || crate::rng::uniform_f32(&mut state);
        let tarmac = u() < 0.35;
        let border = match (u() * 3.0) as u32 {
            0 => Border::Tubes,
            1 => Border::Lines,
            _ => Border::None,
        };
        // One brightness for the colour and a slight shift of hue, so dirt stays dirt-coloured.
        let jitter = |base: [f32; 3], u: &mut dyn FnMut() -> f32| {
            let k = 0.7 + 0.6 * u();
            base.map(|c| (c * k * (1.0 + 0.16 * (u() - 0.5))).clamp(0.02, 1.0))
        };
        let track_colour = if tarmac { jitter([0.32, 0.32, 0.34], &mut u) } else { jitter([0.50, 0.40, 0.29], &mut u) };
        let ground_colour = jitter([0.28, 0.42, 0.18], &mut u);
        let sun_elevation = 0.2 + 1.0 * u();
        let warm = (0.6 - sun_elevation).max(0.0);
        Appearance {
            surface: if tarmac { Surface::Tarmac } else { Surface::Dirt },
            border,
            track_colour,
            ground_colour,
            sun_azimuth: std::f32::consts::TAU * u(),
            sun_elevation,
            brightness: 0.75 + 0.45 * u(),
            tint: [1.0, 1.0 - 0.4 * warm, 1.0 - 0.8 * warm],
            tree_shadows: 0.4 * u(),
            flat: false,
            camera_noise: 1.0 + 3.0 * u(),
            border_size: if border == Border::Lines { 0.04 + 0.06 * u() } else { 0.06 + 0.04 * u() },
            rut_depth: 0.18,
            texture_seed: seed,
            sky_top: SKY_TOP,
            sky_low: SKY_LOW,
            tube_colour: TUBE_COLOUR,
            line_colour: LINE_COLOUR,
            blur: 0.0,
        }
    }

    /// This look moved away from itself by `shift` steps (0 = unchanged; 4 is strong, at most
    /// [`MAX_SHIFT`]), along named axes: ground and track colour and texture, border colour,
    /// light and sun, sky, camera exposure, noise and blur. The direction of each axis is
    /// drawn from `seed` alone and its size grows with `shift`, so a larger shift moves
    /// further the same way. Deterministic; the geometry and the border kind (so the true
    /// costmap) never change.
    pub fn shifted(&self, shift: u32, seed: u64) -> Result<Self> {
        if shift > MAX_SHIFT {
            return Err(Error::config("shift", format!("must be in 0..={MAX_SHIFT}, got {shift}")));
        }
        if shift == 0 {
            return Ok(self.clone());
        }
        let s = shift as f32 / 4.0;
        let mut state = seed ^ 0x7368_6966_745f_6c6f;
        let mut u = || crate::rng::uniform_f32(&mut state);
        let colour = |u: &mut dyn FnMut() -> f32| [0.1 + 0.8 * u(), 0.1 + 0.8 * u(), 0.1 + 0.8 * u()];
        let (ground, track, tube, line, sky) = (colour(&mut u), colour(&mut u), colour(&mut u), colour(&mut u), colour(&mut u));
        let towards = |a: [f32; 3], b: [f32; 3], t: f32| std::array::from_fn(|i| (a[i] + t.min(1.0) * (b[i] - a[i])).clamp(0.0, 2.0));
        let (light_dir, sun_turn, warm) = (if u() < 0.5 { -1.0 } else { 1.0 }, u() - 0.5, u() - 0.5);
        let mut a = self.clone();
        // Ground and track colour, and their texture through the shadows.
        a.ground_colour = towards(a.ground_colour, ground, 0.6 * s);
        a.track_colour = towards(a.track_colour, track, 0.6 * s);
        a.tree_shadows = (a.tree_shadows + 0.15 * s).min(1.0);
        // Border colour (the kind stays: the true costmap must not change).
        a.tube_colour = towards(a.tube_colour, tube, 0.6 * s);
        a.line_colour = towards(a.line_colour, line, 0.6 * s);
        // Light and sun, and the camera's exposure.
        a.brightness = (a.brightness * (1.0 + light_dir * 0.25 * s)).clamp(0.2, 2.0);
        a.sun_azimuth += sun_turn * 1.2 * s;
        a.sun_elevation = (a.sun_elevation - 0.12 * s).clamp(0.1, std::f32::consts::FRAC_PI_2);
        a.tint = towards(a.tint, [1.0 + 0.3 * warm, 1.0, 1.0 - 0.3 * warm], s);
        // Sky.
        a.sky_top = towards(a.sky_top, sky, 0.6 * s);
        a.sky_low = towards(a.sky_low, sky, 0.6 * s);
        // Camera noise and blur.
        a.camera_noise += 3.0 * s;
        a.blur = (a.blur + 0.25 * s).min(1.0);
        a.validate()?;
        Ok(a)
    }

    pub fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("brightness", self.brightness),
            ("camera_noise", self.camera_noise),
            ("tree_shadows", self.tree_shadows),
            ("border_size", self.border_size),
            ("rut_depth", self.rut_depth),
            ("sun_elevation", self.sun_elevation),
            ("blur", self.blur),
        ] {
            check_non_negative(what, v)?;
        }
        if self.tree_shadows > 1.0 || self.sun_elevation > std::f32::consts::FRAC_PI_2 || self.border_size > 1.0 || self.blur > 1.0 || self.rut_depth > 1.0 {
            return Err(Error::config("appearance", "tree_shadows <= 1, sun_elevation <= pi/2, border_size <= 1 m, blur <= 1 and rut_depth <= 1"));
        }
        let colours = self.track_colour.iter().chain(&self.ground_colour).chain(&self.tint).chain(&self.sky_top).chain(&self.sky_low).chain(&self.tube_colour).chain(&self.line_colour);
        if colours.clone().any(|c| !(0.0..=2.0).contains(c)) || !self.sun_azimuth.is_finite() {
            return Err(Error::config("appearance", "colours must be in [0, 2] and the sun azimuth finite"));
        }
        Ok(())
    }
}
