//! The CPU path's worker threads: the per-particle loops run over a rayon pool of
//! `threads()` workers, and each particle's sums are its own, so the result does not
//! depend on the count.

static THREADS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Threads of the CPU path's per-particle loops: EISPH_THREADS, else every core. Each
/// particle's sums are its own, so the result does not depend on the count.
pub fn threads() -> usize {
    match THREADS.load(std::sync::atomic::Ordering::Relaxed) {
        0 => std::env::var("EISPH_THREADS")
            .ok()
            .and_then(|v| v.parse().ok())
            .filter(|&n| n > 0)
            .unwrap_or_else(|| {
                std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
            }),
        n => n,
    }
}

/// Sets the thread count (0: back to EISPH_THREADS or every core); the bench times one.
pub fn set_threads(n: usize) {
    THREADS.store(n, std::sync::atomic::Ordering::Relaxed);
}

/// The worker pool for `t` threads: rayon's global pool when t is every core, else one
/// built once per count (the bench times one thread against all). Workers persist across
/// steps, so a stage costs a wake-up, not a thread start.
fn pool(t: usize) -> Option<std::sync::Arc<rayon::ThreadPool>> {
    static POOLS: std::sync::Mutex<Vec<(usize, std::sync::Arc<rayon::ThreadPool>)>> =
        std::sync::Mutex::new(Vec::new());
    if t == rayon::current_num_threads() {
        return None;
    }
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == t) {
        return Some(p.clone());
    }
    let p = std::sync::Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("the CPU path could not start its worker threads"),
    );
    pools.push((t, p.clone()));
    Some(p)
}

/// Runs op on the pool of `t` threads.
fn on_pool<R: Send>(t: usize, op: impl FnOnce() -> R + Send) -> R {
    match pool(t) {
        Some(p) => p.install(op),
        None => op(),
    }
}

/// f(i) for i in 0..n, over the threads (sequential below 2 048).
pub fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    use rayon::prelude::*;
    let t = threads();
    if t <= 1 || n < 2048 {
        return (0..n).map(f).collect();
    }
    on_pool(t, || {
        (0..n)
            .into_par_iter()
            .with_min_len(n.div_ceil(4 * t))
            .map(f)
            .collect()
    })
}

/// f(range, buffer) for contiguous ranges of `chunk` particles covering 0..n, each with
/// its own persistent buffer from `bufs` (resized to the range count), in order.
pub fn par_ranges_with<B: Send + Default, T: Send>(
    n: usize,
    chunk: usize,
    bufs: &mut Vec<B>,
    f: impl Fn(std::ops::Range<usize>, &mut B) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    let chunk = chunk.max(1);
    let k = n.div_ceil(chunk).max(1);
    bufs.resize_with(k, B::default);
    if k == 1 {
        return vec![f(0..n, &mut bufs[0])];
    }
    let range = |c: usize| c * chunk..((c + 1) * chunk).min(n);
    on_pool(threads(), || {
        bufs.par_iter_mut()
            .enumerate()
            .map(|(c, b)| f(range(c), b))
            .collect()
    })
}

/// The range length par_ranges_with should use for n particles: eight ranges per thread
/// for balance (one range below 2 048 or on one thread).
pub fn range_len(n: usize) -> usize {
    let t = threads();
    if t <= 1 || n < 2048 {
        n.max(1)
    } else {
        n.div_ceil(8 * t)
    }
}

/// par_map for light per-particle work (a Jacobi sweep: a sum over a stored neighbour
/// list), where waking the workers costs more than it saves below LIGHT particles.
pub fn par_map_light<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if n < LIGHT {
        (0..n).map(f).collect()
    } else {
        par_map(n, f)
    }
}

/// Below this many particles the light stages run on one thread.
pub const LIGHT: usize = 16384;
