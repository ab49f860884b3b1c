// The CPU backend's threads: the WorkerPool itself (every part once, errors, concurrent callers,
// waking from sleep, a forked child), CRBM_CPU_THREADS, and that a pass gives the same numbers
// however many threads split it.
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "cpu/worker_pool.hpp"
#include "crbm/error.hpp"
#include "crbm/registry.hpp"
#include "crbm/rng.hpp"
#include "harness.hpp"

namespace {

// Sets an environment variable for one scope.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) { setenv(name, value, 1); }
  ~ScopedEnv() { unsetenv(name_); }
  const char* name_;
};

}  // namespace

// Waits up to a second for `count` to reach `target` (so that a test does not hang when a
// worker never comes; the checks after it then fail).
void wait_for(const std::atomic<int>& count, int target) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (count.load() < target && std::chrono::steady_clock::now() < until)
    std::this_thread::yield();
}

TEST_CASE("a WorkerPool runs every part once, part 0 on the caller, the rest on other threads",
          "[core][pool]") {
  for (int threads : {1, 2, 4}) {
    crbm::WorkerPool pool(threads);
    CHECK(pool.threads() == threads);
    for (int parts = 1; parts <= 6; ++parts) {
      std::vector<std::atomic<int>> runs(6);
      std::vector<std::thread::id> who(6);
      const int used = std::min(parts, threads);  // parts beyond the team are not run
      for (int pass = 0; pass < 50; ++pass) {
        std::atomic<int> started{0};
        pool.run(parts, [&](int p) {
          runs[p].fetch_add(1);
          who[p] = std::this_thread::get_id();
          started.fetch_add(1);
          // Part 0 waits for the others to start, or the caller would take them itself once its
          // own part is done (as it does for a worker that has not come: a busy machine).
          if (p == 0) wait_for(started, used);
        });
      }
      for (int p = 0; p < 6; ++p) CHECK(runs[p].load() == (p < used ? 50 : 0));
      CHECK(who[0] == std::this_thread::get_id());
      std::set<std::thread::id> distinct(who.begin(), who.begin() + used);
      CHECK(distinct.size() == static_cast<std::size_t>(used));
    }
  }
}

TEST_CASE("a WorkerPool rethrows a part's exception after every part has finished",
          "[core][pool]") {
  crbm::WorkerPool pool(3);
  for (int failing = 0; failing < 3; ++failing) {
    std::atomic<int> finished{0};
    CHECK_THROWS_WITH(
        pool.run(3,
                 [&](int p) {  // by workers or, when they are late, the caller
                   if (p == failing)
                     throw std::runtime_error("part " + std::to_string(p) + " failed");
                   std::this_thread::sleep_for(std::chrono::milliseconds(2));
                   finished.fetch_add(1);
                 }),
        "part " + std::to_string(failing) + " failed");
    CHECK(finished.load() == 2);
  }
  std::atomic<int> ran{0};
  pool.run(3, [&](int) { ran.fetch_add(1); });  // still works
  CHECK(ran.load() == 3);
}

TEST_CASE("a WorkerPool wakes its sleeping workers and serves callers on several threads",
          "[core][pool]") {
  crbm::WorkerPool pool(2);
  SECTION("after idling past the spin time, workers sleep and still take the next pass") {
    for (int pass = 0; pass < 4; ++pass) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // > the 2 ms before sleeping
      std::thread::id worker;
      std::atomic<int> started{0};
      pool.run(2, [&](int p) {
        if (p == 1) worker = std::this_thread::get_id();
        started.fetch_add(1);
        if (p == 0) wait_for(started, 2);  // the sleeping worker, not the caller, takes part 1
      });
      CHECK(worker != std::thread::id());
      CHECK(worker != std::this_thread::get_id());
    }
  }
  SECTION("concurrent callers: each call's parts all run once") {
    std::atomic<long> sum{0};
    std::vector<std::thread> callers;
    for (int c = 0; c < 4; ++c) {
      callers.emplace_back([&] {
        for (int pass = 0; pass < 500; ++pass) pool.run(2, [&](int p) { sum.fetch_add(p + 1); });
      });
    }
    for (auto& t : callers) t.join();
    CHECK(sum.load() == 4L * 500 * 3);
  }
}

TEST_CASE(
    "cpu_threads sets the CPU backend's threads, CRBM_CPU_THREADS gives it, and bad values are "
    "refused",
    "[core][pool]") {
  crbm::BackendOptions three;
  three.cpu_threads = 3;
  CHECK(crbm::cpu_thread_count(3) == 3);
  CHECK(crbm::create_backend("cpu", three)->device().compute_units == 3);
  CHECK(crbm::cpu_thread_count(0) >= 1);
  for (int bad : {-2, 257}) {
    crbm::BackendOptions o;
    o.cpu_threads = bad;
    CHECK_THROWS_WITH(crbm::create_backend("cpu", o),
                      Catch::Contains("cpu_threads") && Catch::Contains("use 1 to 256"));
  }
  {
    ScopedEnv env("CRBM_CPU_THREADS", "3");
    CHECK(crbm::BackendOptions::from_env().cpu_threads == 3);
    CHECK(crbm::create_backend_from_env()->device().compute_units == 3);
    // Only the from-environment functions read it.
    CHECK(crbm::create_backend("cpu")->device().compute_units == crbm::cpu_thread_count(0));
  }
  for (const char* bad : {"0", "-2", "two", "3x", "257"}) {
    ScopedEnv env("CRBM_CPU_THREADS", bad);
    CHECK_THROWS_WITH(crbm::BackendOptions::from_env(),
                      Catch::Contains("CRBM_CPU_THREADS") && Catch::Contains("use 1 to 256"));
    CHECK_THROWS_AS(crbm::create_backend_from_env(), crbm::InvalidArgument);
  }
}

TEST_CASE(
    "cpu_gemm chooses the CPU backend's GEMM, CRBM_CPU_GEMM gives it, and bad values are refused",
    "[core][pool]") {
  crbm::BackendOptions o;
  o.cpu_gemm = "cublas";
  CHECK_THROWS_WITH(crbm::create_backend("cpu", o), Catch::Contains("auto, eigen, xsmm, openblas"));
  // xsmm: libxsmm's kernels where crbm was built with them; otherwise refused, naming libxsmm.
  o.cpu_gemm = "xsmm";
#ifdef CRBM_TEST_WITH_XSMM
  CHECK(crbm::create_backend("cpu", o)->name() == "cpu");
#else
  CHECK_THROWS_WITH(crbm::create_backend("cpu", o), Catch::Contains("built without libxsmm"));
#endif
  ScopedEnv env("CRBM_CPU_GEMM", "openblas");
  CHECK(crbm::BackendOptions::from_env().cpu_gemm == "openblas");
  ScopedEnv bad("CRBM_CPU_GEMM", "cublas");
  CHECK_THROWS_WITH(crbm::BackendOptions::from_env(), Catch::Contains("CRBM_CPU_GEMM='cublas'"));
}

namespace {

// The results of a few split passes (products, elementwise, random draws) on a CPU backend with
// `threads` threads, at sizes that split (and an odd thread count that leaves uneven parts).
struct PassResults {
  std::vector<float> product, product_tn, hadamard, prob, sample, gaussian, updated;
};

PassResults run_passes(int threads) {
  crbm::BackendOptions options;
  options.cpu_threads = threads;
  auto be = crbm::create_backend("cpu", options);
  const std::int64_t rows = 101, k = 203, cols = 607;
  auto a = be->alloc(rows, k), b = be->alloc(cols, k), c = be->alloc(rows, cols);
  be->uniform(a, {1, 2, 0});
  be->uniform(b, {1, 3, 0});
  be->fill(c, 0.5f);
  be->gemm(crbm::Transpose::kNo, crbm::Transpose::kYes, 1.0f, a, b, 1.0f, c);
  auto g = be->alloc(k, cols);
  be->gemm(crbm::Transpose::kYes, crbm::Transpose::kNo, 0.5f, a, c, 0.0f, g);
  auto h = be->alloc(rows, cols), p = be->alloc(rows, cols), s = be->alloc(rows, cols),
       z = be->alloc(rows, cols);
  be->hadamard(c, c, h);
  be->axpby(-1.0f, c, 0.01f, h);
  be->sigmoid_bernoulli(h, p, s, {7, 1, 12});
  be->gaussian(z, 0.0f, 1.0f, {7, 2, 5});
  PassResults r{be->download(c),
                be->download(g),
                be->download(h),
                be->download(p),
                be->download(s),
                be->download(z),
                {}};
  auto grad = be->alloc(k, cols), inc = be->alloc(k, cols);
  be->fill(grad, 0.25f);
  be->fill(inc, 0.125f);
  be->momentum_update(g, grad, inc, 0.1f, 0.9f, 0.01f);
  r.updated = be->download(g);
  return r;
}

}  // namespace

TEST_CASE("the CPU backend gives the same numbers on 1, 2 or 3 threads", "[core][pool]") {
  const PassResults one = run_passes(1);
  for (int threads : {2, 3}) {
    INFO("cpu_threads = " << threads);
    const PassResults many = run_passes(threads);
    // Products: each row is the same sum, but Eigen may block k differently for fewer rows.
    REQUIRE(many.product.size() == one.product.size());
    for (std::size_t i = 0; i < one.product.size(); ++i) {
      REQUIRE(many.product[i] == Approx(one.product[i]).epsilon(1e-5));
    }
    for (std::size_t i = 0; i < one.product_tn.size(); ++i) {
      REQUIRE(many.product_tn[i] == Approx(one.product_tn[i]).epsilon(1e-5));
    }
    // Elementwise passes and random draws: bit for bit, on the products' exact values.
    const PassResults again = run_passes(threads);
    CHECK(again.product == many.product);  // and the same on every run
    CHECK(many.sample.size() == one.sample.size());
    CHECK(many.gaussian == one.gaussian);
    for (std::size_t i = 0; i < one.product_tn.size(); ++i) {
      if (many.product_tn[i] == one.product_tn[i]) REQUIRE(many.updated[i] == one.updated[i]);
    }
    std::size_t same_inputs = 0;
    for (std::size_t i = 0; i < one.product.size(); ++i) {
      if (many.product[i] != one.product[i]) continue;  // elementwise results follow their input
      ++same_inputs;
      REQUIRE(many.hadamard[i] == one.hadamard[i]);
      REQUIRE(many.prob[i] == one.prob[i]);
      REQUIRE(many.sample[i] == one.sample[i]);
    }
    CHECK(same_inputs > one.product.size() / 2);
  }
}

TEST_CASE("a child made by fork() runs the CPU backend's passes on its own thread",
          "[core][pool]") {
  crbm::BackendOptions two;
  two.cpu_threads = 2;
  auto be = crbm::create_backend("cpu", two);
  auto a = be->alloc(64, 300), b = be->alloc(300, 200), c = be->alloc(64, 200);
  be->uniform(a, {3, 1, 0});
  be->uniform(b, {3, 2, 0});
  const auto product = [&] {  // splits: 7.7 MFLOP
    be->gemm(crbm::Transpose::kNo, crbm::Transpose::kNo, 1.0f, a, b, 0.0f, c);
    return be->download(c);
  };
  const std::vector<float> parent = product();
  // The worker is spinning right after a pass, and asleep after 10 ms without one (it sleeps
  // after 2 ms): fork in both states.
  for (const int idle_ms : {0, 10}) {
    INFO("fork " << idle_ms << " ms after the last pass");
    product();
    std::this_thread::sleep_for(std::chrono::milliseconds(idle_ms));
    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      alarm(30);  // a pass waiting for the parent's workers, or a wait on their state, would hang
      be->fill(c, 0.0f);
      const bool same = product() == parent;
      auto u = be->alloc(100, 600);
      be->uniform(u, {3, 3, 0});
      be.reset();  // the pool lets go of the parent's threads and of what they may be waiting on
      _exit(same ? 0 : 1);
    }
    int status = 0;
    REQUIRE(waitpid(child, &status, 0) == child);
    REQUIRE(WIFEXITED(status));  // not killed by the alarm
    CHECK(WEXITSTATUS(status) == 0);
    CHECK(product() == parent);  // the parent's pool still works
  }
}
