//! Floating-point mode of every process that simulates: subnormal numbers flushed to zero.
//!
//! # Why
//! Decaying quantities (an attitude error regulated to zero, a rotor coasting down) end in
//! subnormal numbers (below 2.2e-308), which x86 processors handle in microcode at tens to
//! hundreds of times the cost of a normal operation: about 20 % of the benchmark scenario's
//! engine time was spent on them (BENCHMARKS.md). Flushing them changes only values below
//! 2.2e-308 (they become ±0), far under any physical resolution of the models.
//!
//! # Determinism
//! The mode is part of the arithmetic, so it must be the same in every process of a run: it is
//! set at the start of `adcs` (every subcommand, `adcs run` in process included) and of every node
//! process (`adcs_node_common::open`), which keeps the transports bit-identical. A program that
//! runs the engine without calling [`flush_subnormals_to_zero`] (a unit test, a benchmark) computes
//! with IEEE subnormals and may differ from `adcs run` in the last bits of runs that reach them.
//!
//! # Limits
//! The mode is a per-thread register (x86-64 MXCSR FTZ and DAZ, AArch64 FPCR FZ); threads created
//! afterwards inherit it on Linux. On other architectures the call does nothing.

/// Sets flush-to-zero (results) and denormals-are-zero (inputs) for the calling thread.
pub fn flush_subnormals_to_zero() {
    #[cfg(target_arch = "x86_64")]
    {
        /// MXCSR bit 15, flush to zero, and bit 6, denormals are zero.
        const FTZ_DAZ: u32 = 0x8040;
        let mut csr: u32 = 0;
        // SAFETY: reads and writes this thread's MXCSR through a local; only two mode bits
        // change and no memory other than `csr` is touched.
        unsafe {
            core::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= FTZ_DAZ;
            core::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack));
        }
    }
    #[cfg(target_arch = "aarch64")]
    {
        /// FPCR bit 24, flush to zero.
        const FZ: u64 = 1 << 24;
        let mut fpcr: u64;
        // SAFETY: reads and writes this thread's FPCR; only the FZ bit changes.
        unsafe {
            core::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack));
            fpcr |= FZ;
            core::arch::asm!("msr fpcr, {}", in(reg) fpcr, options(nomem, nostack));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subnormals_become_zero_and_normals_are_untouched() {
        // In a thread of its own: the mode is per thread and must not leak into other tests.
        std::thread::spawn(|| {
            let tiny = std::hint::black_box(f64::MIN_POSITIVE);
            let half = std::hint::black_box(0.5);
            assert!((tiny * half).is_subnormal(), "IEEE default before the call");
            flush_subnormals_to_zero();
            if cfg!(any(target_arch = "x86_64", target_arch = "aarch64")) {
                assert_eq!(tiny * half, 0.0);
            }
            assert_eq!(std::hint::black_box(3.0) * half, 1.5);
            assert_eq!(tiny * std::hint::black_box(2.0), 2.0 * f64::MIN_POSITIVE);
        })
        .join()
        .unwrap();
    }
}
