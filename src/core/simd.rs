//! The widest vector instructions the CPU has, found at run time: the release binary is
//! built for any x86-64, where only SSE2 is certain, so kernels that gain from AVX2 are
//! compiled twice and [`avx2_or_reference!`] picks one per call. Both builds are the same
//! source (integer kernels, or float kernels whose multiplies and adds Rust never fuses),
//! so they agree bit for bit; tests compare them.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Whatever the build targets (SSE2 on x86-64).
    Base,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

/// The best level this CPU runs (a cached CPUID read).
pub fn best() -> Level {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        return Level::Avx2;
    }
    Level::Base
}

/// Every level this CPU can run (for tests comparing them).
#[cfg(test)]
pub fn all() -> Vec<Level> {
    let mut v = vec![Level::Base];
    if best() != Level::Base {
        v.push(best());
    }
    v
}

/// `pub fn $name(args)` that runs `$reference(args)` compiled for AVX2 when the CPU has
/// it, and the plain build otherwise. `$reference` must be `#[inline(always)]` so the AVX2
/// copy is vectorised with AVX2.
macro_rules! avx2_or_reference {
    ($(#[$m:meta])* pub fn $name:ident = $reference:ident ($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)?) => {
        $(#[$m])*
        pub fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($arg: $ty),*) $(-> $ret)? {
                $reference($($arg),*)
            }
            match $crate::core::simd::best() {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `Level::Avx2` is only reported when the CPU has AVX2.
                $crate::core::simd::Level::Avx2 => unsafe { avx2($($arg),*) },
                _ => $reference($($arg),*),
            }
        }
    };
}
pub(crate) use avx2_or_reference;
