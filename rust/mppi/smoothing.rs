//! Savitzky-Golay smoothing of the updated plan (AutoRally).

use crate::dynamics::Control;

/// Savitzky-Golay smoothing window (AutoRally), applied to the updated plan.
const SAVGOL: [f32; 5] = [-3.0 / 35.0, 12.0 / 35.0, 17.0 / 35.0, 12.0 / 35.0, -3.0 / 35.0];

/// Savitzky-Golay smoothing of `plan` into `out`, padded in front with the last two executed
/// controls and at the back by repeating the last control.
pub fn smooth(plan: &[Control], executed: &[Control; 2], out: &mut [Control]) {
    let t = plan.len();
    let at = |i: isize| -> Control {
        if i < 0 {
            executed[(2 + i) as usize]
        } else {
            plan[(i as usize).min(t - 1)]
        }
    };
    for (i, o) in out.iter_mut().enumerate() {
        let mut acc = [0.0f32; 2];
        for (j, c) in SAVGOL.iter().enumerate() {
            let u = at(i as isize + j as isize - 2);
            acc[0] += c * u[0];
            acc[1] += c * u[1];
        }
        *o = acc;
    }
}
