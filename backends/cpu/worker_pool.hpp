// The CPU backend's threads: the calling thread and a few workers that split one pass between
// them. A pass at the model's sizes takes 5-200 us, so the team starts one in well under a
// microsecond and gives the cores back between passes. Why crbm has its own threads rather than
// OpenMP's or OpenBLAS's, and why every pass splits its rows the same way: "How the CPU backend
// uses the cores" in cpu_backend.cpp.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace crbm {

class WorkerPool {
 public:
  /// A team of `threads` (the caller and threads - 1 workers); threads >= 1.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// How many threads a pass can use (the caller included).
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs body(part) for every part in [0, parts) and returns when all are done: part 0 on the
  /// calling thread, part p on worker p, or on the calling thread when that worker has not come
  /// for it by the time part 0 is done (its core busy with other work), so that a pass never
  /// waits for a thread that is not running. parts is capped at threads(). An exception thrown by
  /// a part is rethrown here (the first one, after every part has finished). A call made while
  /// another thread's call is running, or in a child made by fork() (which has no workers), runs
  /// all its parts on its own thread.
  template <typename Body>
  void run(int parts, Body&& body) {
    using Callable = std::remove_reference_t<Body>;
    run_parts(
        parts, [](void* ctx, int part) { (*static_cast<Callable*>(ctx))(part); },
        const_cast<void*>(static_cast<const void*>(&body)));
  }

 private:
  using Task = void (*)(void* ctx, int part);
  void run_parts(int parts, Task task, void* ctx);
  void work(int index);
  void stop_workers();
  void run_part(int part) noexcept;
  // Claims part `part` of pass `pass` for the calling thread; false when it is taken already.
  bool claim(int part, std::uint64_t pass);

  // Part p > 0 of a pass is offered to worker p in slot p - 1 (the pass number times 2); the
  // worker, or the caller when the worker has not come for it by the time its own part is done
  // (a busy machine), takes it by setting the low bit. A part runs once, and a worker that comes
  // late finds its part taken and never reads the pass's fields, which stay unchanged until
  // every part of the pass has finished.
  struct alignas(64) Slot {
    std::atomic<std::uint64_t> state{1};  // taken, of no pass
  };
  std::vector<std::thread> workers_;
  std::vector<Slot> slots_;
  unsigned forks_ = 0;             // fork() count when made: another count means a child
  std::atomic<bool> busy_{false};  // a run() is in progress
  // The current pass: written before its parts are offered, read by whoever takes one.
  Task task_ = nullptr;
  void* ctx_ = nullptr;
  std::uint64_t pass_ = 0;
  std::atomic<std::uint64_t> generation_{0};  // the last pass offered: what idle workers watch
  std::atomic<int> finished_{0};              // parts > 0 of the current pass that have finished
  std::atomic<int> sleepers_{0};              // workers blocked on sync_->wake
  std::atomic<bool> quit_{false};
  // What idle workers sleep on. On the heap, so that a child made by fork() can leave it alone:
  // its copy still counts the parent's sleeping workers as waiters, and destroying a condition
  // variable with waiters waits for them forever.
  struct Sync {
    std::mutex mutex;
    std::condition_variable wake;
  };
  std::unique_ptr<Sync> sync_ = std::make_unique<Sync>();
  std::exception_ptr error_;  // the first exception of the current pass (under sync_->mutex)
};

/// The CPU backend's thread count: `requested` (BackendOptions::cpu_threads, 1-256) when not 0,
/// else the CPUs this process may run on, at most 8. Throws InvalidArgument for a bad value.
int cpu_thread_count(int requested);

}  // namespace crbm
