//! glibc's allocator, tuned for a training process's tensors.
//!
//! libtorch allocates every intermediate tensor with `malloc` and frees it a few
//! microseconds later. An update's tensors are 0.1-10 MB (a minibatch's activations, a
//! neighbourhood's keys): above glibc's dynamic mmap threshold they get fresh pages from
//! the kernel, and freed memory at the top of the heap is trimmed back to it, so the next
//! allocation page-faults again. Measured (`cargo bench --bench learn_update traco 64`,
//! quiet machine): 14% of the samples were in the kernel's fault and unmap paths, and
//! keeping freed memory in the heap (mmap threshold 64 MB then; 32 MB now, the most older glibc
//! accepts) made a TraCo update 10-20% faster (IPPO's, with fewer
//! and smaller tensors, unchanged).

/// Makes glibc keep freed memory for reuse instead of returning it to the kernel (see the
/// module docs). Process-wide; call it once, early in `main`. Returns whether the settings
/// took (false off glibc).
pub fn retain_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        /// Allocations below this come from the heap, whose freed memory is reused. 32 MB is
        /// the largest value glibc up to 2.34 accepts on 64-bit (HEAP_MAX_SIZE / 2).
        const MMAP_THRESHOLD: i32 = 32 << 20;
        /// Free memory kept at the top of the heap before it is returned to the kernel.
        const TRIM_THRESHOLD: i32 = 256 << 20;
        /// Extra memory requested from the kernel whenever the heap grows.
        const TOP_PAD: i32 = 16 << 20;
        // SAFETY: mallopt only changes allocator parameters and is thread-safe. The two
        // later settings also freeze glibc's adaptive mmap threshold, so they are made only
        // if the threshold itself took: frozen at its 128 KB default, every tensor above it
        // would be mapped and unmapped, slower than glibc's own adaptation.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
                && libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
                && libc::mallopt(libc::M_TOP_PAD, TOP_PAD) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    false
}
