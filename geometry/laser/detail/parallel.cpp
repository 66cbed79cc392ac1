#include "geometry/laser/detail/parallel.h"

namespace crownprep::geo::laser_detail {

namespace {
thread_local bool t_pool_worker = false;  ///< this thread is one of a pool's workers
}  // namespace

ForkJoinPool& ForkJoinPool::instance() {
    static ForkJoinPool pool;
    return pool;
}

ForkJoinPool::~ForkJoinPool() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& w : workers_) w.join();
}

std::size_t ForkJoinPool::claim() {
    return next_ < count_ ? next_++ : count_;
}

void ForkJoinPool::work() {
    t_pool_worker = true;
    std::size_t seen = 0;
    std::unique_lock lock(mutex_);
    for (;;) {
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        for (std::size_t k = claim(); k < count_; k = claim()) {
            const auto* task = task_;
            lock.unlock();
            (*task)(k);
            lock.lock();
            if (--unfinished_ == 0) done_.notify_one();
        }
    }
}

bool ForkJoinPool::run(std::size_t count, const std::function<void(std::size_t)>& task) {
    if (count == 0) return true;
    if (t_pool_worker) return false;
    std::unique_lock call(caller_, std::try_to_lock);
    if (!call.owns_lock()) return false;
    std::unique_lock lock(mutex_);
    while (workers_.size() + 1 < count) workers_.emplace_back([this] { work(); });
    task_ = &task;
    count_ = count;
    next_ = 1;
    unfinished_ = count - 1;
    ++generation_;
    lock.unlock();
    wake_.notify_all();
    task(0);
    lock.lock();
    // Take what the workers have not started, then wait for the rest.
    for (std::size_t k = claim(); k < count_; k = claim()) {
        lock.unlock();
        task(k);
        lock.lock();
        --unfinished_;
    }
    done_.wait(lock, [&] { return unfinished_ == 0; });
    task_ = nullptr;
    count_ = next_ = 0;
    return true;
}

}  // namespace crownprep::geo::laser_detail
