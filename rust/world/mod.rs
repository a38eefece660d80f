//! The driving world: track geometry, appearance and the first-person renderer. The
//! gymnasium simulator and the expert that use them live in Python (`airl.sim`).

pub mod appearance;
pub mod presets;
pub mod render;
pub mod track;

pub use appearance::{Appearance, Border, Surface};
pub use presets::{named, preset, presets, random, record, Record, RANDOM_LENGTH, RANDOM_WIDTH, RECORDS};
pub use render::Renderer;
pub use track::{Track, TrackPoint};
