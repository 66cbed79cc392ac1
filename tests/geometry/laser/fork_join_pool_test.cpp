// The laser code's fork-join (geometry/laser/detail/parallel.h): every chunk runs exactly once,
// whether the pool takes the fork, a nested fork falls back to its own threads, or two callers
// fork at once.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "geometry/laser/detail/parallel.h"

namespace crownprep {
namespace {

using geo::laser_detail::ForkJoinPool;
using geo::laser_detail::parallel_chunks;
using geo::laser_detail::parallel_chunks_indexed;

/// Each index of [0, n) marked once per call (counts), over `repeats` forks.
void expect_each_once(int threads, std::size_t n, int repeats) {
    std::vector<std::atomic<int>> hits(n);
    for (int r = 0; r < repeats; ++r)
        parallel_chunks(n, threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k) hits[k].fetch_add(1);
        });
    for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(hits[k].load(), repeats) << "index " << k;
}

TEST(ForkJoinPool, EveryChunkRunsOnceForAnyThreadCount) {
    for (int threads : {1, 2, 3, 7})
        for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(5), std::size_t(1000)})
            expect_each_once(threads, n, 50);
}

TEST(ForkJoinPool, IndexedChunksAreDistinctAndCoverTheRange) {
    std::vector<std::atomic<int>> chunk_seen(4);
    std::atomic<std::size_t> covered{0};
    parallel_chunks_indexed(103, 4, [&](std::size_t b, std::size_t e, std::size_t chunk) {
        chunk_seen[chunk].fetch_add(1);
        covered.fetch_add(e - b);
    });
    EXPECT_EQ(covered.load(), 103u);
    for (auto& c : chunk_seen) EXPECT_EQ(c.load(), 1);
}

TEST(ForkJoinPool, ANestedForkRunsOnItsOwnThreads) {
    std::atomic<int> inner{0};
    parallel_chunks(4, 4, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k)
            parallel_chunks(10, 3,
                            [&](std::size_t ib, std::size_t ie) { inner.fetch_add(int(ie - ib)); });
    });
    EXPECT_EQ(inner.load(), 40);
    // From a worker of the pool, the pool refuses (and runs nothing).
    std::atomic<int> refused{0};
    ASSERT_TRUE(ForkJoinPool::instance().run(3, [&](std::size_t k) {
        if (k == 0) return;  // the caller's own task: not a worker
        const bool taken = ForkJoinPool::instance().run(2, [](std::size_t) {});
        if (!taken) refused.fetch_add(1);
    }));
    EXPECT_EQ(refused.load(), 2);  // a worker, or the caller that holds the pool
}

TEST(ForkJoinPool, TwoCallersAtOnceBothFinish) {
    std::atomic<long> sum{0};
    const auto caller = [&] {
        for (int r = 0; r < 200; ++r)
            parallel_chunks(64, 2, [&](std::size_t b, std::size_t e) {
                for (std::size_t k = b; k < e; ++k) sum.fetch_add(long(k));
            });
    };
    std::thread other(caller);
    caller();
    other.join();
    EXPECT_EQ(sum.load(), 2L * 200 * (63 * 64 / 2));
}

}  // namespace
}  // namespace crownprep
