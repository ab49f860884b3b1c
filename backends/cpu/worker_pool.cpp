#include "cpu/worker_pool.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>

#include "crbm/error.hpp"

namespace crbm {
namespace {

using Clock = std::chrono::steady_clock;

// A worker waiting for the next pass spins (cheap to wake: a pass starts in ~0.1 us), then
// yields its core to any other runnable thread while it keeps looking, then sleeps. The passes
// of a CD step or a generated frame come microseconds apart; between epochs or frames of a
// paced viewer the workers are asleep after kYieldFor.
constexpr auto kSpinFor = std::chrono::microseconds(50);
constexpr auto kYieldFor = std::chrono::milliseconds(2);
constexpr int kDefaultMaxThreads = 8;  // the model's passes (~100 rows) split no further

// A child made by fork() has none of its parent's workers: its pools run every pass on the
// calling thread, and let go of the (absent) threads when destroyed.
std::atomic<unsigned> forks{0};

unsigned fork_count() {
  static const int registered = pthread_atfork(nullptr, nullptr, [] { forks.fetch_add(1); });
  (void)registered;
  return forks.load(std::memory_order_relaxed);
}

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

}  // namespace

WorkerPool::WorkerPool(int threads) : slots_(static_cast<std::size_t>(std::max(threads, 1) - 1)) {
  if (threads < 1)
    throw InvalidArgument("WorkerPool: threads must be >= 1, got " + std::to_string(threads));
  forks_ = fork_count();
  workers_.reserve(static_cast<std::size_t>(threads - 1));
  try {
    for (int i = 1; i < threads; ++i) {
      workers_.emplace_back([this, i] { work(i); });
      // "crbm-worker" in top -H and /proc/PID/task/*/comm (at most 15 characters); a failure
      // to name it is harmless.
      pthread_setname_np(workers_.back().native_handle(), "crbm-worker");
    }
  } catch (...) {  // a thread could not be made: stop the ones that were
    stop_workers();
    throw;
  }
}

WorkerPool::~WorkerPool() {
  if (fork_count() != forks_) {  // in a forked child: the workers are the parent's
    for (auto& w : workers_) w.detach();
    (void)sync_.release();  // may count the parent's sleeping workers as waiters: left alone
    return;
  }
  stop_workers();
}

void WorkerPool::stop_workers() {
  quit_.store(true);
  {
    std::lock_guard<std::mutex> lock(sync_->mutex);
    sync_->wake.notify_all();
  }
  for (auto& w : workers_) w.join();
}

bool WorkerPool::claim(int part, std::uint64_t pass) {
  std::uint64_t offered = pass << 1;
  return slots_[static_cast<std::size_t>(part - 1)].state.compare_exchange_strong(
      offered, offered | 1, std::memory_order_acquire, std::memory_order_relaxed);
}

void WorkerPool::run_part(int part) noexcept {
  try {
    task_(ctx_, part);
  } catch (...) {
    std::lock_guard<std::mutex> lock(sync_->mutex);
    if (!error_) error_ = std::current_exception();
  }
}

void WorkerPool::run_parts(int parts, Task task, void* ctx) {
  parts = std::min(parts, threads());
  bool idle = false;
  if (parts <= 1 || fork_count() != forks_ ||
      !busy_.compare_exchange_strong(idle, true, std::memory_order_acquire)) {
    // Alone: one part, a forked child, or another thread's pass is running.
    for (int p = 0; p < std::max(parts, 1); ++p) task(ctx, p);
    return;
  }
  struct Release {
    std::atomic<bool>& busy;
    ~Release() { busy.store(false, std::memory_order_release); }
  } release{busy_};
  task_ = task;
  ctx_ = ctx;
  error_ = nullptr;
  const std::uint64_t pass = ++pass_;
  finished_.store(0, std::memory_order_relaxed);
  for (int p = 1; p < parts; ++p) {
    slots_[static_cast<std::size_t>(p - 1)].state.store(pass << 1, std::memory_order_release);
  }
  generation_.store(pass);  // seq_cst: ordered with the load of sleepers_ (see work())
  if (sleepers_.load() > 0) {
    std::lock_guard<std::mutex> lock(sync_->mutex);
    sync_->wake.notify_all();
  }
  run_part(0);
  // Parts no worker has come for yet (its core is busy with another process): do them here.
  int stolen = 0;
  for (int p = 1; p < parts; ++p) {
    if (claim(p, pass)) {
      run_part(p);
      ++stolen;
    }
  }
  for (int spins = 0; finished_.load(std::memory_order_acquire) + stolen < parts - 1; ++spins) {
    if (spins < 4096)
      cpu_relax();
    else
      std::this_thread::yield();
  }
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

void WorkerPool::work(int index) {
  std::uint64_t seen = 0;
  for (;;) {
    // Wait for a new pass: spin, then yield, then sleep.
    const Clock::time_point idle_since = Clock::now();
    std::uint64_t g = generation_.load(std::memory_order_acquire);
    bool yielding = false;
    for (int spins = 1; g == seen && !quit_.load(std::memory_order_relaxed); ++spins) {
      if (spins % 256 == 0) {  // the clock costs more than a pause: read it now and then
        const auto idle = Clock::now() - idle_since;
        if (idle > kYieldFor) {
          // seq_cst increment, then a seq_cst load of generation_ under the mutex: either the
          // publisher sees this sleeper and notifies, or this load sees its new pass.
          sleepers_.fetch_add(1);
          std::unique_lock<std::mutex> lock(sync_->mutex);
          sync_->wake.wait(lock, [&] { return generation_.load() != seen || quit_.load(); });
          sleepers_.fetch_sub(1);
        }
        yielding = idle > kSpinFor;
      }
      if (yielding)
        std::this_thread::yield();
      else
        cpu_relax();
      g = generation_.load(std::memory_order_acquire);
    }
    if (quit_.load()) return;
    seen = g;
    // This worker's part of pass g, unless the pass has none for it or the caller took it.
    if (claim(index, g)) {
      run_part(index);
      finished_.fetch_add(1, std::memory_order_release);
    }
  }
}

int cpu_thread_count(int requested) {
  if (requested != 0) {
    if (requested < 1 || requested > 256) {
      throw InvalidArgument("cpu_threads " + std::to_string(requested) +
                            " is not a thread count: use 1 to 256");
    }
    return requested;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  int cpus = 0;
  if (sched_getaffinity(0, sizeof set, &set) == 0) cpus = CPU_COUNT(&set);
  if (cpus < 1) cpus = static_cast<int>(std::thread::hardware_concurrency());
  return std::clamp(cpus, 1, kDefaultMaxThreads);
}

}  // namespace crbm
