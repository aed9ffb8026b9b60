//! Which way the lane loops fetch scattered values ([`Fetch`]) on this
//! machine: timed once per process with the probes of the SIMD helpers
//! ([`crate::avx512`], [`crate::avx2`]), which take the type from the leaf
//! module [`crate::simd`], so that neither the helpers nor the kernels that
//! ask here form an import circle.

use crate::simd::Fetch;

/// The faster of the two on this machine, measured once per process
/// ([`crate::avx512::probe`], or `crate::avx2::probe` where the CPU
/// has AVX2 only); `CEDEM_FETCH=gathers` or `CEDEM_FETCH=loads` sets it.
pub fn fastest() -> Fetch {
    static CHOICE: std::sync::OnceLock<Fetch> = std::sync::OnceLock::new();
    *CHOICE.get_or_init(|| match std::env::var("CEDEM_FETCH").as_deref() {
        Ok("gathers") => Fetch::Gather,
        Ok("loads") => Fetch::Loads,
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `probe` needs AVX-512F/VL, checked first.
        _ if crate::avx512::available() => unsafe { crate::avx512::probe() },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `probe` needs AVX2, checked first.
        _ if crate::avx2::available() => unsafe { crate::avx2::probe() },
        _ => Fetch::Gather,
    })
}
