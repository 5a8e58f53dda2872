//! A volume's set-up on every host thread: work over voxel slices (gradients, block ranges,
//! texel packing) split into one contiguous run of slices a thread (std::thread::scope). On
//! one thread, a 512^3 volume's gradients, block ranges and texels took much of its 14-20 s
//! set-up, the kernel's zeroing of fresh pages most of the rest
//! (assets/evidence/where-the-time-goes.md, section 18).

/// `f(k, s)` for each slice s of `out` (its consecutive runs of `len` elements, k counted
/// from `first`), on the host's threads (`for_each_run`).
pub fn for_each_slice<T: Send>(out: &mut [T], len: usize, first: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    for_each_run(out, len, first, |k0, run| {
        for (s, slice) in run.chunks_exact_mut(len).enumerate() {
            f(k0 + s, slice);
        }
    });
}

/// `f(k0, run)` for contiguous runs of whole slices of `out` (slices of `len` elements, the
/// run's first slice being slice k0, counted from `first`), one run a thread. Under 1 MiB in
/// all it is one run on the calling thread: a thread costs tens of microseconds.
pub fn for_each_run<T: Send>(out: &mut [T], len: usize, first: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    assert!(len > 0 && out.len() % len == 0, "for_each_run: {} elements are not whole slices of {len}", out.len());
    let slices = out.len() / len;
    let threads = if std::mem::size_of_val(out) < (1 << 20) {
        1
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get()).min(slices).max(1)
    };
    if threads <= 1 {
        return f(first, out);
    }
    let per = slices.div_ceil(threads);
    std::thread::scope(|scope| {
        for (c, part) in out.chunks_mut(per * len).enumerate() {
            let f = &f;
            scope.spawn(move || f(first + c * per, part));
        }
    });
}

#[cfg(test)]
mod tests {
    /// Every slice is visited once, with its own index, whether one thread or several run.
    #[test]
    fn each_slice_once_with_its_index() {
        for (n, len) in [(12usize, 3usize), (1 << 20, 1024), (5 * 300_001, 5)] {
            let mut v = vec![0usize; n];
            super::for_each_slice(&mut v, len, 10, |k, s| s.iter_mut().for_each(|x| *x += k));
            assert!(v.chunks(len).enumerate().all(|(i, s)| s.iter().all(|&x| x == i + 10)), "n {n}, len {len}");
        }
    }
}
