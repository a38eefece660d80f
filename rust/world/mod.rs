//! The driving world: track geometry now; the renderer and the simulator's hot parts come
//! next (issue 3).

pub mod presets;
pub mod track;

pub use presets::{preset, random, PRESETS};
pub use track::{Track, TrackPoint};
