//! Which SIMD path the rollout kernels run on. One build carries them all; the path is chosen
//! once from the CPU ([`default_path`]), or forced with the environment variable
//! `AIRL_SIMD` (`baseline`, `avx2`) or [`set_active`], for tests and benchmarks.
//! A path the CPU lacks is refused, so an illegal instruction can never run.

use std::sync::atomic::{AtomicU8, Ordering};

use crate::error::{Error, Result};

/// The environment variable that forces a path.
pub const ENV: &str = "AIRL_SIMD";

/// A SIMD path. `Baseline` is the build's own target: SSE2 on x86-64, NEON on aarch64.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Simd {
    Baseline,
    /// AVX2 and FMA (x86-64-v3). FMA is enabled but never used for a product and a sum, so
    /// that the bits stay the baseline's.
    Avx2,
}
// No AVX-512 path: built and measured, it was slower than AVX2 on every kernel here, and the
// compiler left the dynamic model's sixteen lanes scalar on it (README, "Speed").

impl Simd {
    pub const ALL: [Simd; 2] = [Simd::Baseline, Simd::Avx2];

    pub fn name(self) -> &'static str {
        match self {
            Simd::Baseline => "baseline",
            Simd::Avx2 => "avx2",
        }
    }

    /// A path by name; an unknown or unsupported one is refused with the paths this CPU has.
    pub fn parse(name: &str) -> Result<Simd> {
        let simd = Simd::ALL.into_iter().find(|s| s.name() == name.trim().to_ascii_lowercase());
        match simd {
            Some(s) => s.check(),
            None => Err(Error::config("simd", format!("unknown path {name:?}; this CPU supports {}", names()))),
        }
    }

    /// The path itself if this CPU can run it, else the error that names the ones it can.
    pub fn check(self) -> Result<Simd> {
        if self.is_supported() {
            Ok(self)
        } else {
            Err(Error::config("simd", format!("{:?} is not supported by this CPU; it supports {}", self.name(), names())))
        }
    }

    /// Whether this CPU can run the path.
    pub fn is_supported(self) -> bool {
        match self {
            Simd::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// The paths this CPU supports, narrowest first.
pub fn supported() -> Vec<Simd> {
    Simd::ALL.into_iter().filter(|s| s.is_supported()).collect()
}

fn names() -> String {
    supported().iter().map(|s| s.name()).collect::<Vec<_>>().join(", ")
}

const UNSET: u8 = u8::MAX;
static ACTIVE: AtomicU8 = AtomicU8::new(UNSET);

/// The path a CPU runs unless told otherwise: AVX2 where it has it, else the baseline.
pub fn default_path() -> Simd {
    if Simd::Avx2.is_supported() {
        Simd::Avx2
    } else {
        Simd::Baseline
    }
}

/// The path in use: `AIRL_SIMD` if it names a supported one, else [`default_path`]. (The
/// Python module refuses a bad `AIRL_SIMD` at import, through [`from_env`].)
pub fn active() -> Simd {
    match ACTIVE.load(Ordering::Relaxed) {
        UNSET => {
            let simd = from_env().ok().flatten().unwrap_or_else(default_path);
            ACTIVE.store(simd as u8, Ordering::Relaxed);
            simd
        }
        v => Simd::ALL[v as usize],
    }
}

/// Forces a path for the whole process; one the CPU lacks is refused.
pub fn set_active(simd: Simd) -> Result<()> {
    ACTIVE.store(simd.check()? as u8, Ordering::Relaxed);
    Ok(())
}

/// The path `AIRL_SIMD` forces: None when it is unset or empty, an error when it names an
/// unknown or unsupported path.
pub fn from_env() -> Result<Option<Simd>> {
    match std::env::var(ENV) {
        Ok(v) if !v.trim().is_empty() => Simd::parse(&v).map(Some),
        _ => Ok(None),
    }
}

/// Calls a function compiled once per path and runs the copy of the `simd` path:
///
/// ```ignore
/// multiversion!(simd, fn(term: &SpeedCost, states: &[[Lanes; 7]]) -> Lanes { term.lanes(states) })
/// ```
///
/// The arguments are named after variables in scope, which are passed. Everything the body
/// calls must be `#[inline(always)]` to be compiled for the path too (a call that is not
/// inlined runs the baseline code: still correct, only slower).
macro_rules! multiversion {
    ($simd:expr, fn($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {{
        #[inline(always)]
        fn body($($arg: $ty),*) -> $ret $body
        // Each path's copy is a function of its own, never inlined into its caller: a caller
        // that dispatches between several kernels would otherwise hold all their baseline
        // copies in one function, which the compiler takes minutes over (and a call per
        // kernel costs nothing beside a kernel's work).
        #[inline(never)]
        fn baseline($($arg: $ty),*) -> $ret {
            body($($arg),*)
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn avx2($($arg: $ty),*) -> $ret {
            body($($arg),*)
        }
        let simd: $crate::simd::Simd = $simd;
        // Checked at every call (a cached CPUID bit), so no caller can run a path the CPU lacks.
        match if simd.is_supported() { simd } else { $crate::simd::Simd::Baseline } {
            // SAFETY: the path's features were found on this CPU, just above.
            #[cfg(target_arch = "x86_64")]
            $crate::simd::Simd::Avx2 => unsafe { avx2($($arg),*) },
            _ => baseline($($arg),*),
        }
    }};
}
pub(crate) use multiversion;

/// [`multiversion!`] as a module of its own, for the heaviest functions (the rollout kernels):
///
/// ```ignore
/// multiversion_module!(mod kernel: fn(r: &Rollouts<'_>, pair: usize) -> () { r.pair(pair) });
/// kernel::call(simd, r, pair);
/// ```
///
/// Each path's copy lies in a module of its own (`kernel::baseline`, `kernel::avx2`), outside
/// any function: rustc gives each module a codegen unit of its own (a module nested in a
/// function would go to the function's), so LLVM optimises the copies in parallel. The module
/// sees its parent's names (`use super::*`).
macro_rules! multiversion_module {
    ($vis:vis mod $name:ident: fn($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty $body:block) => {
        $vis mod $name {
            #![allow(unused_imports)]
            use super::*;

            #[inline(always)]
            fn body($($arg: $ty),*) -> $ret $body

            mod baseline {
                use super::*;
                #[inline(never)]
                pub(super) fn run($($arg: $ty),*) -> $ret {
                    body($($arg),*)
                }
            }

            #[cfg(target_arch = "x86_64")]
            mod avx2 {
                use super::*;
                #[target_feature(enable = "avx2,fma")]
                pub(super) unsafe fn run($($arg: $ty),*) -> $ret {
                    body($($arg),*)
                }
            }

            /// The copy of the `simd` path, checked against the CPU at every call.
            #[inline]
            pub(crate) fn call(simd: $crate::simd::Simd, $($arg: $ty),*) -> $ret {
                match if simd.is_supported() { simd } else { $crate::simd::Simd::Baseline } {
                    // SAFETY: the path's features were found on this CPU, just above.
                    #[cfg(target_arch = "x86_64")]
                    $crate::simd::Simd::Avx2 => unsafe { avx2::run($($arg),*) },
                    _ => baseline::run($($arg),*),
                }
            }
        }
    };
}
pub(crate) use multiversion_module;
