#pragma once
// Internal to geometry/laser: a minimal fork-join over contiguous chunks. The planner forks some
// twenty times a layer, about 1200 times a plan, each a few milliseconds of work: a persistent
// pool saves the ~50 us that starting and joining a std::thread costs each time.

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace crownprep::geo::laser_detail {

/// Threads kept for the fork-joins of geometry/laser (created on first use, grown as needed).
class ForkJoinPool {
  public:
    /// The process's pool.
    static ForkJoinPool& instance();

    /// Runs task(k) for every k in [0, count), k = 0 (and any the workers have not taken yet) on
    /// the calling thread, and returns when all have finished. Returns false, having run
    /// nothing, when another caller holds the pool or the caller is one of its threads (a
    /// nested fork): the caller then forks on its own threads.
    bool run(std::size_t count, const std::function<void(std::size_t)>& task);

    ForkJoinPool() = default;
    ForkJoinPool(const ForkJoinPool&) = delete;
    ForkJoinPool& operator=(const ForkJoinPool&) = delete;
    ~ForkJoinPool();

  private:
    void work();
    /// The next task of the current fork, or count_ when none is left (call with mutex_ held).
    std::size_t claim();

    std::mutex caller_;  ///< held for a whole fork-join: one caller at a time
    std::mutex mutex_;   ///< guards everything below
    std::condition_variable wake_, done_;
    std::vector<std::thread> workers_;
    const std::function<void(std::size_t)>* task_ = nullptr;
    std::size_t generation_ = 0, count_ = 0, next_ = 0, unfinished_ = 0;
    bool stop_ = false;
};

/// Calls f(begin, end, chunk) over [0, n) in up to `threads` contiguous chunks (chunk < threads),
/// the calling thread taking chunk 0; one call f(0, n, 0) when threads <= 1 or n < 2.
template <class F>
void parallel_chunks_indexed(std::size_t n, int threads, F&& f) {
    threads = std::max(1, threads);
    const std::size_t t = std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(threads), n));
    if (t == 1) {
        f(std::size_t(0), n, std::size_t(0));
        return;
    }
    if (ForkJoinPool::instance().run(t, [&](std::size_t k) { f(n * k / t, n * (k + 1) / t, k); }))
        return;
    std::vector<std::thread> pool;
    pool.reserve(t - 1);
    for (std::size_t k = 1; k < t; ++k)
        pool.emplace_back([&, k] { f(n * k / t, n * (k + 1) / t, k); });
    f(0, n / t, 0);
    for (auto& th : pool) th.join();
}

/// As parallel_chunks_indexed, for an f(begin, end) that needs no chunk index.
template <class F>
void parallel_chunks(std::size_t n, int threads, F&& f) {
    parallel_chunks_indexed(n, threads,
                            [&](std::size_t b, std::size_t e, std::size_t) { f(b, e); });
}

}  // namespace crownprep::geo::laser_detail
