//! OpenBLAS, which does libtorch's matrix products on Debian: its kernel and its threads.
//!
//! OpenBLAS picks its kernels when it loads, before `main`, from the CPU model. Version
//! 0.3.21 (Debian 12) does not know recent Intel models (e.g. family 6 model 207) and falls
//! back to its generic SSE3 "Prescott" kernels: measured here, a PPO update took 4.4x as
//! long as with the AVX-512 kernels on the same CPU (`cargo bench --bench learn_update`).
//! The kernel can only be chosen through `OPENBLAS_CORETYPE` at load time, so
//! [`reexec_with_fast_kernel`] restarts the program with it set when OpenBLAS fell back.

use std::ffi::CStr;

/// The variable OpenBLAS reads at load time to force a kernel family.
pub const CORETYPE_VAR: &str = "OPENBLAS_CORETYPE";

/// The kernel OpenBLAS uses in this process (`openblas_get_corename`), if OpenBLAS is loaded.
pub fn current_kernel() -> Option<String> {
    // SAFETY: dlsym with RTLD_DEFAULT only looks a symbol up; if found, it is OpenBLAS's
    // `char *openblas_get_corename(void)`, which returns a static NUL-terminated string.
    unsafe {
        let sym = libc::dlsym(libc::RTLD_DEFAULT, c"openblas_get_corename".as_ptr());
        if sym.is_null() {
            return None;
        }
        let get: extern "C" fn() -> *const libc::c_char = std::mem::transmute(sym);
        let name = get();
        (!name.is_null()).then(|| CStr::from_ptr(name).to_string_lossy().into_owned())
    }
}

/// The best kernel family this CPU can run, by its instruction sets (x86-64 only).
pub fn best_kernel_for_this_cpu() -> Option<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512bw")
            && is_x86_feature_detected!("avx512dq")
            && is_x86_feature_detected!("avx512vl")
        {
            return Some("SkylakeX");
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            return Some("Haswell");
        }
    }
    None
}

/// True when OpenBLAS's `kernel` is one of its pre-AVX2 generic families although the CPU
/// has AVX2: the sign of an unknown CPU model.
pub fn is_fallback(kernel: &str, best: &str) -> bool {
    const OLD: [&str; 6] = [
        "Prescott",
        "Core2",
        "Penryn",
        "Dunnington",
        "Nehalem",
        "Katmai",
    ];
    let kernel = kernel.trim();
    OLD.iter().any(|k| k.eq_ignore_ascii_case(kernel)) && !best.eq_ignore_ascii_case(kernel)
}

/// Restarts the current program with `OPENBLAS_CORETYPE` set to the best kernel for this CPU
/// when OpenBLAS fell back to a generic one and the variable is unset (a user's own choice
/// is kept). Returns when no restart is needed or the restart failed (then the program goes
/// on with the slow kernel, after a warning). Call it first thing in `main`.
pub fn reexec_with_fast_kernel() {
    if std::env::var_os(CORETYPE_VAR).is_some() {
        return;
    }
    let (Some(kernel), Some(best)) = (current_kernel(), best_kernel_for_this_cpu()) else {
        return;
    };
    if !is_fallback(&kernel, best) {
        return;
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let Ok(exe) = std::env::current_exe() else {
            return;
        };
        let err = std::process::Command::new(exe)
            .args(std::env::args_os().skip(1))
            .env(CORETYPE_VAR, best)
            .exec();
        eprintln!(
            "warning: OpenBLAS uses its slow {kernel} kernels on this CPU and restarting with \
             {CORETYPE_VAR}={best} failed ({err}); set it yourself for faster training"
        );
    }
}

/// The kernel in use, for a run's log: its name, and when `OPENBLAS_CORETYPE` forces a
/// kernel below the CPU's (an AVX2 one on a CPU with AVX-512, or a generic one), that the
/// variable costs speed. Some
/// hosts set `OPENBLAS_CORETYPE=Haswell` in every process's environment: on an AMD Zen 5,
/// where OpenBLAS picks Cooperlake's kernels by itself, SkylakeX's made the updates 1.4-1.5x
/// faster than Haswell's (docs/benchmarks.md). The user's choice is still kept.
pub fn kernel_report() -> String {
    let Some(kernel) = current_kernel() else {
        return "none".into();
    };
    let forced = std::env::var(CORETYPE_VAR).ok();
    match (forced, best_kernel_for_this_cpu()) {
        (Some(var), Some(best))
            if is_avx2_on_avx512(&kernel, best) || is_fallback(&kernel, best) =>
        {
            format!(
                "{kernel} ({CORETYPE_VAR}={var} is set; this CPU runs the faster {best} kernels: \
             unset it unless it is on purpose)"
            )
        }
        _ => kernel,
    }
}

/// True when `kernel` is an AVX2 family although the CPU runs the AVX-512 ones (`best`).
pub fn is_avx2_on_avx512(kernel: &str, best: &str) -> bool {
    const AVX2: [&str; 2] = ["Haswell", "Zen"];
    best.eq_ignore_ascii_case("SkylakeX")
        && AVX2.iter().any(|k| k.eq_ignore_ascii_case(kernel.trim()))
}

/// Caps OpenBLAS's own thread pool at `threads`.
///
/// On Debian libtorch does its matrix products in OpenBLAS (pthread build), which sizes its
/// pool to the cores when it loads and ignores `tch::set_num_threads`; `OPENBLAS_NUM_THREADS`
/// is read only at load time, before `main`. With one torch thread the extra OpenBLAS worker
/// spins in `sched_yield` between products, taking a core from SUMO (measured: 13% of the
/// process's samples in `sched_yield` on 2 cores). A no-op when OpenBLAS is not loaded.
pub fn limit_threads(threads: i32) {
    // SAFETY: dlsym with RTLD_DEFAULT only looks a symbol up; if found, it is OpenBLAS's
    // `void openblas_set_num_threads(int)`, called with a positive count.
    unsafe {
        let sym = libc::dlsym(libc::RTLD_DEFAULT, c"openblas_set_num_threads".as_ptr());
        if !sym.is_null() {
            let set: extern "C" fn(libc::c_int) = std::mem::transmute(sym);
            set(threads);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generic_kernels_count_as_a_fallback_only_below_the_cpu() {
        assert!(is_fallback("Prescott", "SkylakeX"));
        assert!(is_fallback("NEHALEM ", "Haswell"));
        assert!(!is_fallback("Cooperlake", "SkylakeX"));
        assert!(!is_fallback("Haswell", "Haswell"));
        assert!(!is_fallback("Zen", "Haswell"));
        // An AVX2 kernel on an AVX-512 CPU is not a fallback (OpenBLAS picked it only if
        // told to), but the run's log says what it costs.
        assert!(!is_fallback("Haswell", "SkylakeX"));
        assert!(is_avx2_on_avx512("Haswell", "SkylakeX"));
        assert!(is_avx2_on_avx512("zen ", "SkylakeX"));
        assert!(!is_avx2_on_avx512("Cooperlake", "SkylakeX"));
        assert!(!is_avx2_on_avx512("Haswell", "Haswell"));
    }

    /// The test binary links libtorch, hence OpenBLAS: its kernel name must be readable.
    #[test]
    fn the_loaded_openblas_reports_its_kernel() {
        let _ = tch::Tensor::zeros(&[2, 2], (tch::Kind::Float, tch::Device::Cpu)).matmul(
            &tch::Tensor::ones(&[2, 2], (tch::Kind::Float, tch::Device::Cpu)),
        );
        let name = current_kernel().expect("OpenBLAS is loaded with libtorch on Debian");
        assert!(!name.trim().is_empty());
    }
}
