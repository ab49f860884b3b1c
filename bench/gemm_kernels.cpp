// GEMM kernels at the CD step's own shapes (a program that prints figures, not a test). The
// reference FCRBM's CD-10 step (D 60, n 12, H 600, F 200, Z 100, 7 labels, batch 100) records its
// products; each distinct shape is then timed with every kernel of this build, in rounds:
//   eigen       Eigen, split by rows over crbm's threads (the CPU backend, CRBM_CPU_GEMM=eigen)
//   auto        the CPU backend's default: libxsmm's kernels on the same parts for every product
//               they take, where crbm is built with libxsmm, Eigen for the rest (op(B) = B^T)
//   openblas    OpenBLAS on its own threads (the CPU backend with CRBM_CPU_GEMM=openblas)
//   blis        BLIS on its own threads (bli_sgemm_ex with the thread count in its runtime)
//   blis/parts  BLIS single-threaded on each part of C's rows, on a crbm WorkerPool
// and the step's products are summed per kernel, with the best kernel per shape beside them.
//   bench_gemm_kernels [--rounds 3] [--reps 30] [--threads N]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "cpu/worker_pool.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/registry.hpp"
#include "crbm/sequence_data.hpp"
#include "crbm/training.hpp"
#ifdef CRBM_BENCH_BLIS
#include <blis.h>
#include <dlfcn.h>
#endif

using namespace crbm;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Row-major operands of one product, on the host.
struct Operands {
  GemmCall g;
  std::vector<float> a, b, c;
  explicit Operands(const GemmCall& call) : g(call) {
    a.resize(std::size_t(g.m * g.k));
    b.resize(std::size_t(g.k * g.n));
    c.resize(std::size_t(g.m * g.n));
    for (std::size_t i = 0; i < a.size(); ++i) a[i] = float(i % 7) * 0.1f;
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = float(i % 5) * 0.1f;
  }
  bool ta() const { return g.trans_a == Transpose::kYes; }
  bool tb() const { return g.trans_b == Transpose::kYes; }
  // Rows [r0, r1) of C: where op(A)'s rows begin, and its row and column strides.
  const float* a_rows(std::int64_t r0) const { return a.data() + (ta() ? r0 : r0 * g.k); }
};

using Kernel = std::function<void(Operands&)>;
// C as the kernel left it, for the check against a double reference.
using Result = std::function<std::vector<float>(Operands&)>;

#ifdef CRBM_BENCH_BLIS
// Rows [first, end) of part `part` of `parts` (BLIS's kernels run per part).
std::pair<std::int64_t, std::int64_t> part_rows(std::int64_t m, int part, int parts) {
  return {m * part / parts, m * (part + 1) / parts};
}
#endif

struct BackendKernel {
  Kernel run;
  Result result;
  std::function<void(Operands&)> clear;
};

BackendKernel backend_kernel(Backend& be) {
  auto tensors = std::make_shared<std::map<const Operands*, std::array<Tensor, 3>>>();
  BackendKernel k;
  k.run = [&be, tensors](Operands& x) {
    auto it = tensors->find(&x);
    if (it == tensors->end()) {
      const GemmCall& g = x.g;
      std::array<Tensor, 3> t = {x.ta() ? be.alloc(g.k, g.m) : be.alloc(g.m, g.k),
                                 x.tb() ? be.alloc(g.n, g.k) : be.alloc(g.k, g.n),
                                 be.alloc(g.m, g.n)};
      be.upload(t[0], x.a.data(), x.a.size());
      be.upload(t[1], x.b.data(), x.b.size());
      it = tensors->emplace(&x, t).first;
    }
    be.gemm(x.g.trans_a, x.g.trans_b, 1.0f, it->second[0], it->second[1], x.g.beta, it->second[2]);
  };
  k.result = [&be, tensors](Operands& x) { return be.download(tensors->at(&x)[2]); };
  k.clear = [&be, tensors](Operands& x) { be.fill(tensors->at(&x)[2], 0.0f); };
  return k;
}

// Double reference of op(A) op(B) and the largest error of `got` against it, relative to the
// largest |reference| entry.
double relative_error(const Operands& x, const std::vector<float>& got) {
  const GemmCall& g = x.g;
  double worst = 0, scale = 1e-30;
  for (std::int64_t i = 0; i < g.m; ++i) {
    for (std::int64_t j = 0; j < g.n; ++j) {
      double sum = 0;
      for (std::int64_t l = 0; l < g.k; ++l) {
        const double a = x.ta() ? x.a[std::size_t(l * g.m + i)] : x.a[std::size_t(i * g.k + l)];
        const double b = x.tb() ? x.b[std::size_t(j * g.k + l)] : x.b[std::size_t(l * g.n + j)];
        sum += a * b;
      }
      worst = std::max(worst, std::fabs(sum - got[std::size_t(i * g.n + j)]));
      scale = std::max(scale, std::fabs(sum));
    }
  }
  return worst / scale;
}

#ifdef CRBM_BENCH_BLIS
using BlisGemm = decltype(&bli_sgemm_ex);
// bli_sgemm_ex from BLIS opened on its own (see bench/CMakeLists.txt), or nullptr.
BlisGemm blis_gemm() {
  static const BlisGemm fn = [] {
    void* lib = dlopen(CRBM_BENCH_BLIS_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    return lib ? reinterpret_cast<BlisGemm>(dlsym(lib, "bli_sgemm_ex")) : nullptr;
  }();
  return fn;
}

void blis_rows(Operands& x, std::int64_t r0, std::int64_t r1, dim_t threads) {
  rntm_t rntm = BLIS_RNTM_INITIALIZER;
  bli_rntm_set_num_threads(threads, &rntm);
  const GemmCall& g = x.g;
  float alpha = 1.0f, beta = g.beta;
  // Row-major with explicit strides: A stored m x k (or k x m when transposed), B k x n (n x k).
  blis_gemm()(x.ta() ? BLIS_TRANSPOSE : BLIS_NO_TRANSPOSE,
              x.tb() ? BLIS_TRANSPOSE : BLIS_NO_TRANSPOSE, r1 - r0, g.n, g.k, &alpha,
              const_cast<float*>(x.a_rows(r0)), x.ta() ? g.m : g.k, 1, x.b.data(),
              x.tb() ? g.k : g.n, 1, &beta, x.c.data() + r0 * g.n, g.n, 1, nullptr, &rntm);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  // BLIS's OpenMP runtime otherwise binds the calling thread to one core after its first
  // multi-threaded call, and every thread made later inherits that core (the split kernels then
  // ran 100x slower). Set before libgomp is loaded with BLIS.
  setenv("OMP_PROC_BIND", "false", 0);
  int rounds = 3, reps = 30, threads = 0;
  for (int i = 1; i < argc; ++i) {
    const auto value = [&](const char* flag) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_gemm_kernels: %s needs a value\n", flag);
        std::exit(2);
      }
      return std::atoi(argv[++i]);
    };
    if (!std::strcmp(argv[i], "--rounds")) {
      rounds = value("--rounds");
    } else if (!std::strcmp(argv[i], "--reps")) {
      reps = value("--reps");
    } else if (!std::strcmp(argv[i], "--threads")) {
      threads = value("--threads");
    } else {
      std::fprintf(stderr, "usage: bench_gemm_kernels [--rounds 3] [--reps 30] [--threads N]\n");
      return 2;
    }
  }
  if (rounds < 1 || reps < 1 || threads < 0) {
    std::fprintf(stderr, "bench_gemm_kernels: --rounds and --reps must be >= 1\n");
    return 2;
  }
  BackendOptions options = BackendOptions::from_env();
  options.cpu_gemm = "eigen";
  if (threads > 0) options.cpu_threads = threads;
  std::unique_ptr<Backend> crbm_cpu = create_backend("cpu", options);
  threads = std::max(1, crbm_cpu->device().compute_units);
  options.cpu_gemm = "auto";
  std::unique_ptr<Backend> crbm_auto = create_backend("cpu", options);
  options.cpu_gemm = "openblas";
  std::unique_ptr<Backend> openblas = create_backend("cpu", options);

  // The step's products: one CD-10 step of the reference FCRBM, recorded.
  FcrbmConfig c;
  c.visible = 60;
  c.labels = 7;
  c.sharing = FactorSharing::kStyle;
  FactoredConditionalRbm model(*crbm_cpu, c);
  HostSequence seq;
  seq.dim = c.visible;
  seq.label_dim = c.labels;
  seq.rows = 100 + c.order;
  seq.frames.resize(std::size_t(seq.rows * seq.dim));
  for (std::size_t i = 0; i < seq.frames.size(); ++i) seq.frames[i] = float(i % 11) * 0.1f - 0.5f;
  seq.labels.assign(std::size_t(seq.rows * seq.label_dim), 0.0f);
  for (std::int64_t t = 0; t < seq.rows; ++t)
    seq.labels[std::size_t(t * c.labels + t % c.labels)] = 1;
  const SequenceData data = upload_sequences(*crbm_cpu, {seq});
  TrainingConfig tc = TrainingConfig::fcrbm_release();
  tc.batch_size = 100;
  Trainer trainer(model, data, tc);
  std::vector<GemmCall> calls;
  record_gemms(*crbm_cpu, &calls);
  trainer.train_epoch();  // one batch: one step
  record_gemms(*crbm_cpu, nullptr);

  std::map<std::tuple<int, int, std::int64_t, std::int64_t, std::int64_t, float>, int> count;
  for (const auto& g : calls) ++count[{int(g.trans_a), int(g.trans_b), g.m, g.n, g.k, g.beta}];
  std::vector<std::unique_ptr<Operands>> shapes;
  std::vector<int> per_step;
  for (const auto& [key, n] : count) {
    const auto& [ta, tb, m, nn, k, beta] = key;
    shapes.push_back(std::make_unique<Operands>(GemmCall{ta ? Transpose::kYes : Transpose::kNo,
                                                         tb ? Transpose::kYes : Transpose::kNo, m,
                                                         nn, k, beta}));
    per_step.push_back(n);
  }

  WorkerPool parts(threads);  // crbm's own threads, for the kernels run per part
  struct Entry {
    std::string name;
    Kernel run;
    Result result;                         // C after one call from C = 0
    std::function<void(Operands&)> clear;  // C = 0
  };
  std::vector<Entry> kernels;
  for (auto [name, be] :
       {std::make_pair("eigen", crbm_cpu.get()), std::make_pair("auto", crbm_auto.get()),
        std::make_pair("openblas", openblas.get())}) {
    BackendKernel k = backend_kernel(*be);
    kernels.push_back({name, k.run, k.result, k.clear});
  }
#ifdef CRBM_BENCH_BLIS
  const auto host_result = [](Operands& x) { return x.c; };
  const auto host_clear = [](Operands& x) { std::fill(x.c.begin(), x.c.end(), 0.0f); };
  if (!blis_gemm()) {
    std::fprintf(stderr, "bench_gemm_kernels: %s: %s\n", CRBM_BENCH_BLIS_LIBRARY, dlerror());
  } else {
    kernels.push_back({"blis", [threads](Operands& x) { blis_rows(x, 0, x.g.m, threads); },
                       host_result, host_clear});
    kernels.push_back({"blis/parts",
                       [&parts](Operands& x) {
                         parts.run(parts.threads(), [&](int p) {
                           const auto [r0, r1] = part_rows(x.g.m, p, parts.threads());
                           if (r1 > r0) blis_rows(x, r0, r1, 1);
                         });
                       },
                       host_result, host_clear});
  }
#endif

#ifdef CRBM_BENCH_BLIS
  if (blis_gemm()) {
    using ArchString = const char* (*)(arch_t);
    using ArchQuery = arch_t (*)();
    void* lib = dlopen(CRBM_BENCH_BLIS_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    const auto name = reinterpret_cast<ArchString>(dlsym(lib, "bli_arch_string"));
    const auto query = reinterpret_cast<ArchQuery>(dlsym(lib, "bli_arch_query_id"));
    if (name && query) std::printf("BLIS runs its '%s' configuration here\n", name(query()));
  }
#endif
  std::printf(
      "bench_gemm_kernels: %zu products per CD-10 step of the reference FCRBM, %zu shapes; "
      "%d threads; each figure the median over %d rounds of the mean of %d calls\n",
      calls.size(), shapes.size(), threads, rounds, reps);
  // times[kernel][shape][round], seconds per call.
  std::vector<std::vector<std::vector<double>>> times(
      kernels.size(), std::vector<std::vector<double>>(shapes.size()));
  // Every kernel's product once from C = 0, against a double reference.
  std::vector<double> worst_error(kernels.size(), 0.0);
  for (std::size_t k = 0; k < kernels.size(); ++k) {
    for (auto& x : shapes) {
      kernels[k].run(*x);  // makes the backends' operands
      kernels[k].clear(*x);
      kernels[k].run(*x);
      worst_error[k] = std::max(worst_error[k], relative_error(*x, kernels[k].result(*x)));
    }
  }
  for (int r = 0; r < rounds; ++r) {
    for (std::size_t s = 0; s < shapes.size(); ++s) {
      for (std::size_t k = 0; k < kernels.size(); ++k) {
        Operands& x = *shapes[s];
        // The previous kernel's pool threads yield for up to 2 ms before they sleep: let them,
        // so that they take no core from this one.
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        kernels[k].run(x);  // warm-up
        crbm_cpu->synchronize();
        const auto start = Clock::now();
        for (int i = 0; i < reps; ++i) kernels[k].run(x);
        crbm_cpu->synchronize();
        times[k][s].push_back(std::chrono::duration<double>(Clock::now() - start).count() / reps);
      }
    }
  }
  std::printf("\n%-4s %-28s %5s", "", "shape (ta tb m n k beta)", "calls");
  for (const auto& k : kernels) std::printf(" %12s", k.name.c_str());
  std::printf("  best (>= 10%% ahead of eigen)\n");
  std::vector<double> step_us(kernels.size(), 0.0);
  double best_step_us = 0;
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const GemmCall& g = shapes[s]->g;
    const double flops = 2.0 * double(g.m) * double(g.n) * double(g.k);
    char shape[64];
    std::snprintf(
        shape, sizeof shape, "%c%c %ld x %ld x %ld b%g", g.trans_a == Transpose::kYes ? 'T' : 'N',
        g.trans_b == Transpose::kYes ? 'T' : 'N', long(g.m), long(g.n), long(g.k), double(g.beta));
    std::printf("%-4zu %-28s %5d", s + 1, shape, per_step[s]);
    std::size_t best = 0;
    std::vector<double> med(kernels.size());
    for (std::size_t k = 0; k < kernels.size(); ++k) {
      med[k] = median(times[k][s]);
      std::printf(" %5.1f %6.1fG", med[k] * 1e6, flops / med[k] * 1e-9);
      step_us[k] += per_step[s] * med[k] * 1e6;
      if (med[k] < med[best]) best = k;
    }
    // Adopted only when at least 10% faster than Eigen on crbm's threads.
    if (med[best] > 0.9 * med[0]) best = 0;
    best_step_us += per_step[s] * med[best] * 1e6;
    std::printf("  %s\n", kernels[best].name.c_str());
  }
  std::printf("\nthe step's products per kernel (us):\n");
  for (std::size_t k = 0; k < kernels.size(); ++k) {
    std::printf("  %-12s %8.1f us  %.2fx eigen's   largest error against double: %.1e%s\n",
                kernels[k].name.c_str(), step_us[k], step_us[k] / step_us[0], worst_error[k],
                worst_error[k] > 1e-4 ? "  WRONG" : "");
  }
  std::printf("  %-12s %8.1f us  %.2fx eigen's (the best kernel per shape, if >= 10%% ahead)\n",
              "table", best_step_us, best_step_us / step_us[0]);
  return 0;
}
