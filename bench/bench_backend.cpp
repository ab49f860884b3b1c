// Backend benchmark (a program, not a test): GEMM GFLOP/s at the model's shapes in every
// transpose combination, elementwise GB/s, per-op launch overhead, and plain Eigen's GEMM on the
// same shapes for reference.
//   bench_backend [--backend cpu|opencl|all] [--reps N] [--json]
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "crbm/error.hpp"
#include "crbm/registry.hpp"

using crbm::Backend;
using crbm::Tensor;
using crbm::Transpose;
using Clock = std::chrono::steady_clock;

namespace {

struct Result {
  std::string backend, what;
  double value;
  std::string unit;
};
std::vector<Result> results;

void report(const std::string& backend, const std::string& what, double value,
            const std::string& unit, bool json) {
  results.push_back({backend, what, value, unit});
  if (!json)
    std::printf("%-8s %-44s %10.2f %s\n", backend.c_str(), what.c_str(), value, unit.c_str());
}

// Median seconds per call of fn over `reps` timed runs (after one warm-up), synchronizing.
template <typename Fn>
double time_median(Backend& be, int reps, Fn fn) {
  fn();
  be.synchronize();
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto start = Clock::now();
    fn();
    be.synchronize();
    t.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

Tensor filled(Backend& be, std::int64_t r, std::int64_t c) {
  Tensor t = be.alloc(r, c);
  be.uniform(t, {1, 2, 3});
  return t;
}

void bench_backend(Backend& be, int reps, bool json) {
  const std::string name = be.name();
  struct Shape {
    std::int64_t m, n, k;
  };
  for (const Shape s : {Shape{100, 600, 744}, Shape{100, 200, 600}}) {
    for (int t = 0; t < 4; ++t) {
      const bool ta = t & 1, tb = t & 2;
      Tensor a = ta ? filled(be, s.k, s.m) : filled(be, s.m, s.k);
      Tensor b = tb ? filled(be, s.n, s.k) : filled(be, s.k, s.n);
      Tensor c = be.alloc(s.m, s.n);
      const double sec =
          time_median(be, reps,
                      [&] {
                        for (int i = 0; i < 10; ++i) {
                          be.gemm(ta ? Transpose::kYes : Transpose::kNo,
                                  tb ? Transpose::kYes : Transpose::kNo, 1.0f, a, b, 0.0f, c);
                        }
                      }) /
          10;
      char label[96];
      std::snprintf(label, sizeof label, "gemm %ldx%ldx%ld %s%s", long(s.m), long(s.n), long(s.k),
                    ta ? "T" : "N", tb ? "T" : "N");
      report(name, label, 2.0 * s.m * s.n * s.k / sec * 1e-9, "GFLOP/s", json);
    }
  }
  // Elementwise bandwidth on 100 x 600 (the hidden layer of a CD step) and 1000 x 6000.
  for (std::int64_t rows : {100, 1000}) {
    const std::int64_t cols = rows == 100 ? 600 : 6000;
    Tensor x = filled(be, rows, cols), y = filled(be, rows, cols), bias = filled(be, 1, cols);
    Tensor prob = be.alloc(rows, cols), sample = be.alloc(rows, cols);
    const double bytes_axpby = 3.0 * 4 * rows * cols;  // read x, y; write y
    double sec = time_median(be, reps,
                             [&] {
                               for (int i = 0; i < 20; ++i) be.axpby(0.5f, x, 0.5f, y);
                             }) /
                 20;
    char label[96];
    std::snprintf(label, sizeof label, "axpby %ldx%ld", long(rows), long(cols));
    report(name, label, bytes_axpby / sec * 1e-9, "GB/s", json);
    sec = time_median(be, reps,
                      [&] {
                        for (int i = 0; i < 20; ++i)
                          be.bias_sigmoid_bernoulli(x, bias, prob, sample, {1, 1, 0});
                      }) /
          20;
    std::snprintf(label, sizeof label, "bias_sigmoid_bernoulli %ldx%ld", long(rows), long(cols));
    report(name, label, 3.0 * 4 * rows * cols / sec * 1e-9, "GB/s", json);
  }
  // Launch overhead: a 1x1 op, many times.
  Tensor tiny = be.alloc(1, 1);
  const double sec = time_median(be, reps,
                                 [&] {
                                   for (int i = 0; i < 1000; ++i) be.scale(tiny, 1.0f);
                                 }) /
                     1000;
  report(name, "per-op overhead (1x1 scale)", sec * 1e6, "us", json);
}

void bench_plain_eigen(int reps, bool json) {
  using M = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  struct Shape {
    int m, n, k;
  };
  for (const Shape s : {Shape{100, 600, 744}, Shape{100, 200, 600}}) {
    M a = M::Random(s.m, s.k), b = M::Random(s.k, s.n), c(s.m, s.n);
    c.noalias() = a * b;
    std::vector<double> t;
    for (int r = 0; r < reps; ++r) {
      const auto start = Clock::now();
      for (int i = 0; i < 10; ++i) c.noalias() = a * b;
      t.push_back(std::chrono::duration<double>(Clock::now() - start).count() / 10);
    }
    std::sort(t.begin(), t.end());
    char label[96];
    std::snprintf(label, sizeof label, "plain Eigen gemm %dx%dx%d NN", s.m, s.n, s.k);
    report("eigen", label, 2.0 * s.m * s.n * s.k / t[t.size() / 2] * 1e-9, "GFLOP/s", json);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string which = "all";
  int reps = 15;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--backend") && i + 1 < argc)
      which = argv[++i];
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--json"))
      json = true;
    else {
      std::fprintf(stderr, "usage: %s [--backend cpu|opencl|all] [--reps N] [--json]\n", argv[0]);
      return 1;
    }
  }
  try {
    std::vector<std::string> names =
        which == "all" ? crbm::Registry::instance().names() : std::vector<std::string>{which};
    for (const auto& n : names) {
      std::unique_ptr<Backend> be;
      try {
        be = crbm::create_backend(n, crbm::BackendOptions::from_env());
      } catch (const crbm::BackendLoadError& e) {
        if (which != "all") throw;
        std::fprintf(stderr, "%s: skipped (%s)\n", n.c_str(), e.what());
        continue;
      }
      if (!json)
        std::printf("# %s: %s / %s\n", n.c_str(), be->device().platform.c_str(),
                    be->device().name.c_str());
      bench_backend(*be, reps, json);
    }
    bench_plain_eigen(reps, json);
  } catch (const crbm::Error& e) {
    std::fprintf(stderr, "bench_backend: error: %s\n", e.what());
    return 1;
  }
  if (json) {
    std::printf("[");
    for (std::size_t i = 0; i < results.size(); ++i) {
      std::printf("%s{\"backend\": \"%s\", \"what\": \"%s\", \"value\": %.4f, \"unit\": \"%s\"}",
                  i ? ", " : "", results[i].backend.c_str(), results[i].what.c_str(),
                  results[i].value, results[i].unit.c_str());
    }
    std::printf("]\n");
  }
  return 0;
}
