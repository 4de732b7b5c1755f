//! The threads a traversal or a batch runs on, chosen by the caller (as faer's `Par`), not
//! by a global setting.

/// The threads a traversal ([`crate::TraverseSettings::parallelism`]) or a batch runs on.
#[derive(Debug, Clone, Default)]
#[non_exhaustive]
pub enum Parallelism {
    /// rayon's global pool (a thread per core unless the program configured it otherwise).
    #[default]
    Global,
    /// One thread: the work runs in order, on a pool of one thread.
    Sequential,
    /// A rayon pool of the caller's.
    Pool(std::sync::Arc<rayon::ThreadPool>),
}

impl Parallelism {
    /// Runs `f` on these threads: rayon's parallel iterators inside `f` use them. Where a
    /// one-thread pool cannot be started (the system refuses a thread), `Sequential` runs `f`
    /// on the global pool rather than not at all.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Parallelism::Global => f(),
            Parallelism::Pool(pool) => pool.install(f),
            Parallelism::Sequential => match rayon::ThreadPoolBuilder::new().num_threads(1).build()
            {
                Ok(pool) => pool.install(f),
                Err(_) => f(),
            },
        }
    }

    /// The number of threads the work runs on.
    pub fn threads(&self) -> usize {
        match self {
            Parallelism::Global => rayon::current_num_threads(),
            Parallelism::Sequential => 1,
            Parallelism::Pool(pool) => pool.current_num_threads(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Parallelism;

    #[test]
    fn sequential_work_runs_on_one_thread_and_a_pool_on_its_own() {
        assert_eq!(
            Parallelism::Sequential.install(rayon::current_num_threads),
            1
        );
        assert_eq!(Parallelism::Sequential.threads(), 1);
        if let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(3).build() {
            let p = Parallelism::Pool(std::sync::Arc::new(pool));
            assert_eq!(p.install(rayon::current_num_threads), 3);
            assert_eq!(p.threads(), 3);
        }
    }
}
