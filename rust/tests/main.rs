//! The core crate's tests, one module per part. They are an integration test, not unit tests
//! inside the library: `cargo test --release` then links the library that `pip install .` and
//! `cargo bench` build (the same features and profile), instead of compiling the whole crate
//! once more in test mode (docs/research/speed.md, "Build time"). What they reach that users do not is
//! `#[doc(hidden)]`.

mod camera;
mod cost;
mod costmap;
mod dynamics;
mod math;
mod mppi;
mod presets;
mod render;
mod rng;
mod sampler;
mod track;
