#pragma once
// Internal to geometry/laser: a minimal fork-join over contiguous chunks (std::thread).

#include <algorithm>
#include <thread>
#include <vector>

namespace crownprep::geo::laser_detail {

template <class F>
void parallel_chunks(std::size_t n, int threads, F&& f) {
    threads = std::max(1, threads);
    if (threads == 1 || n < 2) {
        f(std::size_t(0), n);
        return;
    }
    const std::size_t t = std::min<std::size_t>(std::size_t(threads), n);
    std::vector<std::thread> pool;
    pool.reserve(t - 1);
    for (std::size_t k = 1; k < t; ++k)
        pool.emplace_back([&, k] { f(n * k / t, n * (k + 1) / t); });
    f(0, n / t);
    for (auto& th : pool) th.join();
}

/// Like parallel_chunks, with the chunk's index: f(begin, end, chunk), chunk < threads.
template <class F>
void parallel_chunks_indexed(std::size_t n, int threads, F&& f) {
    threads = std::max(1, threads);
    const std::size_t t = std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(threads), n));
    if (t == 1) {
        f(std::size_t(0), n, std::size_t(0));
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(t - 1);
    for (std::size_t k = 1; k < t; ++k)
        pool.emplace_back([&, k] { f(n * k / t, n * (k + 1) / t, k); });
    f(0, n / t, 0);
    for (auto& th : pool) th.join();
}

}  // namespace crownprep::geo::laser_detail
