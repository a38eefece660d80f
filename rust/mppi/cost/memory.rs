//! A short memory of earlier costmaps, for points the current image cannot see (the first
//! 0.55 m ahead and the sides close by). Still image space: each kept costmap is placed by the
//! ego-motion integrated from the measured v_x, v_y and yaw rate, never by a map or a global
//! pose.

use std::collections::VecDeque;

use crate::camera::Projection;
use crate::costmap::ImageCostmap;
use crate::dynamics::{State, VX, VY, YAW_RATE};
use crate::math;

/// At most this many earlier costmaps (one second at 50 Hz).
pub const MAX_MEMORY: usize = 50;

#[derive(Clone, Debug)]
struct Frame {
    data: Vec<f32>,
    width: usize,
    projection: Projection,
    /// Pose of the frame's vehicle origin in the current frame: x, y, and (sin, cos) of yaw.
    x: f32,
    y: f32,
    sin: f32,
    cos: f32,
}

#[derive(Clone, Debug, Default)]
pub struct CostmapMemory {
    capacity: usize,
    /// Earlier frames, newest first, placed in the current frame.
    frames: VecDeque<Frame>,
    /// The latest frame and the velocities measured with it, not yet in `frames`.
    latest: Option<(Frame, [f32; 3])>,
}

impl CostmapMemory {
    pub fn new(capacity: usize) -> Self {
        Self { capacity, frames: VecDeque::new(), latest: None }
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of earlier costmaps held now.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    pub fn clear(&mut self) {
        self.frames.clear();
        self.latest = None;
    }

    /// Takes the current step's costmap. The frame before it moves into the memory, and every
    /// kept frame is moved by the ego-motion over `dt` (constant velocities, the mean of the
    /// two measurements, integrated along the arc).
    pub fn observe(&mut self, costmap: ImageCostmap<'_>, projection: Projection, state: &State, dt: f32) {
        if self.capacity == 0 || self.capacity > MAX_MEMORY {
            return;
        }
        let v = [state[VX], state[VY], state[YAW_RATE]];
        if let Some((frame, v0)) = self.latest.take() {
            let (vx, vy, r) = (0.5 * (v0[0] + v[0]), 0.5 * (v0[1] + v[1]), 0.5 * (v0[2] + v[2]));
            let dyaw = r * dt;
            let (sh, ch) = math::sin_cos(0.5 * dyaw);
            // The current origin in the previous frame.
            let (mx, my) = ((ch * vx - sh * vy) * dt, (sh * vx + ch * vy) * dt);
            let (ms, mc) = math::sin_cos(dyaw);
            self.frames.push_front(frame);
            self.frames.truncate(self.capacity);
            for f in &mut self.frames {
                // pose_in_current = motion^-1 * pose_in_previous.
                let (dx, dy) = (f.x - mx, f.y - my);
                f.x = mc * dx + ms * dy;
                f.y = -ms * dx + mc * dy;
                let (s, c) = (f.sin * mc - f.cos * ms, f.cos * mc + f.sin * ms);
                f.sin = s;
                f.cos = c;
            }
        }
        let frame = Frame { data: costmap.data().to_vec(), width: costmap.width(), projection, x: 0.0, y: 0.0, sin: 0.0, cos: 1.0 };
        self.latest = Some((frame, v));
    }

    /// The value of the newest earlier costmap that saw the ground point (x, y) of the current
    /// frame, if any did.
    #[inline]
    pub fn lookup(&self, x: f32, y: f32) -> Option<f32> {
        self.frames.iter().find_map(|f| {
            let (dx, dy) = (x - f.x, y - f.y);
            let (qx, qy) = (f.cos * dx + f.sin * dy, -f.sin * dx + f.cos * dy);
            f.projection.ground_pixel(qx, qy).map(|(u, v)| f.data[v as usize * f.width + u as usize])
        })
    }
}
