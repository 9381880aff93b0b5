//! glibc's allocator, tuned for a training process's tensors.
//!
//! libtorch allocates every intermediate tensor with `malloc` and frees it a few
//! microseconds later. An update's tensors are 0.1-10 MB (a minibatch's activations, a
//! neighbourhood's keys): above glibc's dynamic mmap threshold they get fresh pages from
//! the kernel, and freed memory at the top of the heap is trimmed back to it, so the next
//! allocation page-faults again. Measured (`cargo bench --bench learn_update traco 64`,
//! quiet machine): 14% of the samples were in the kernel's fault and unmap paths, and
//! keeping freed memory in the heap made a TraCo update 10-20% faster (IPPO's, with fewer
//! and smaller tensors, unchanged).

/// Allocations below this come from the heap, whose freed memory is reused.
const MMAP_THRESHOLD: i32 = 64 << 20;
/// Free memory kept at the top of the heap before it is returned to the kernel.
const TRIM_THRESHOLD: i32 = 256 << 20;
/// Extra memory requested from the kernel whenever the heap grows.
const TOP_PAD: i32 = 16 << 20;

/// Makes glibc keep freed memory for reuse instead of returning it to the kernel (see the
/// module docs). Process-wide; call it once, early in `main`. A no-op off glibc.
pub fn retain_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator parameters; these are valid values.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
        libc::mallopt(libc::M_TOP_PAD, TOP_PAD);
    }
}
