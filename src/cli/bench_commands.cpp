// crbm bench train | generate | scaling | load: an FCRBM CD-k step against its own GEMMs replayed
// alone in the same run (the ratio the performance target is about), generated frames per second,
// how the step's cost grows with batch, hidden units and order, and how much slower the step runs
// while other processes load every core.
#include <sched.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <tuple>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/registry.hpp"
#include "crbm/training.hpp"

extern char** environ;

namespace crbm::cli {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct BenchOptions {
  FcrbmConfig model;
  std::int64_t factors = 200;
  std::string sharing = "style";
  std::string chain = "auto";  // bench train: the FCRBM's chain path (ChainPath)
  std::int64_t batch = 100;
  std::int64_t label_blends = 0;  // halfway blends of two labels among the frames' labels
  int cd = 10, steps = 20, reps = 5;
  std::int64_t streams = 64, frames = 200;
  int gibbs = 100;
  std::vector<std::int64_t> batches = {1, 10, 30, 100, 300, 1000},
                            hiddens = {100, 300, 600, 1000, 2000},
                            orders = {1, 3, 6, 12, 24};   // bench scaling's sweeps
  std::vector<std::string> backends = {"cpu", "opencl"};  // bench load
  int rounds = 3, loops = 0;                              // bench load; loops 0: one per core
  std::int64_t sgemm = 2048;  // bench train: the square SGEMM the step is held against (0: none)
  bool json = false;
  bool compare_openblas = false;  // bench train on the CPU: also replay the GEMMs through OpenBLAS
  Clock::time_point started = Clock::now();  // before the backend was made (the start-up figure)
};

// Replays recorded GEMM calls on tensors of the same shapes: the median time of one replay of
// all of them (after a warm-up), i.e. what those products cost alone.
double replay_gemms(Backend& be, const std::vector<GemmCall>& gemms, int reps) {
  std::map<std::tuple<int, int, std::int64_t, std::int64_t, std::int64_t>, std::array<Tensor, 3>>
      operands;
  const auto key = [](const GemmCall& g) {
    return std::make_tuple(int(g.trans_a), int(g.trans_b), g.m, g.n, g.k);
  };
  for (const auto& g : gemms) {
    if (operands.count(key(g))) continue;
    const bool ta = g.trans_a == Transpose::kYes, tb = g.trans_b == Transpose::kYes;
    std::array<Tensor, 3> ops = {ta ? be.alloc(g.k, g.m) : be.alloc(g.m, g.k),
                                 tb ? be.alloc(g.n, g.k) : be.alloc(g.k, g.n), be.alloc(g.m, g.n)};
    for (auto& x : ops) be.uniform(x, {1, 2, 3});
    operands[key(g)] = ops;
  }
  std::vector<double> times;
  for (int i = 0; i <= reps; ++i) {
    be.synchronize();
    const auto start = Clock::now();
    for (const auto& g : gemms) {
      const auto& x = operands[key(g)];
      be.gemm(g.trans_a, g.trans_b, 1.0f, x[0], x[1], g.beta, x[2]);
    }
    be.synchronize();
    if (i > 0) times.push_back(seconds_since(start));
  }
  return median(times);
}

// Beside the CPU backend, a second one with OpenBLAS on its own threads (cpu_gemm = openblas), so
// that products are also measured against the fastest GEMM here, whichever library runs it;
// nullptr for other backends, or when `be` is that one already.
std::unique_ptr<Backend> openblas_twin(const Backend& be) {
  BackendOptions options = BackendOptions::from_env();
  if (be.name() != "cpu" || options.cpu_gemm == "openblas") return nullptr;
  options.cpu_gemm = "openblas";
  return create_backend("cpu", options);
}

// The same GEMMs through OpenBLAS (openblas_twin), in ms per step; 0 where there is no twin.
double openblas_replay_ms(const Backend& be, const std::vector<GemmCall>& gemms, int reps,
                          double steps) {
  const std::unique_ptr<Backend> openblas = openblas_twin(be);
  return openblas ? replay_gemms(*openblas, gemms, reps) / steps * 1e3 : 0.0;
}

// The rate of one large square SGEMM (2048^3 by default, 17.2 GFLOP), the ceiling a step's products
// are held against: on the CPU backend the faster of crbm's GEMM and OpenBLAS on its own threads.
double large_sgemm_gflops(Backend& be, std::int64_t size, int reps) {
  const std::vector<GemmCall> one = {{Transpose::kNo, Transpose::kNo, size, size, size, 0.0f}};
  const double flops = 2.0 * double(size) * double(size) * double(size);
  double best = flops / replay_gemms(be, one, reps);
  if (const std::unique_ptr<Backend> openblas = openblas_twin(be)) {
    best = std::max(best, flops / replay_gemms(*openblas, one, reps));
  }
  return best * 1e-9;
}

FcrbmConfig model_config(const BenchOptions& o) {
  FcrbmConfig c = o.model;
  c.factors = {o.factors, o.factors, o.factors};
  c.sharing = parse_sharing(o.sharing);
  return c;
}

FactoredConditionalRbm make_model(Backend& be, const BenchOptions& o) {
  return FactoredConditionalRbm(be, model_config(o));
}

// One configuration's training figures (bench train prints them; bench scaling sweeps them).
struct TrainFigures {
  std::int64_t steps_per_epoch = 0;
  double step_ms = 0, gemm_ms = 0, flops = 0;  // flops: GEMM FLOPs per step on the path taken
  double factored_flops = 0;    // the same step's on the factored path (the reference's count)
  bool collapsed = false;       // whether the path taken ran the chain collapsed per label group
  bool mixed = false;           // ... with each group's G mixed from the labels' own
  double openblas_gemm_ms = 0;  // the same GEMMs through OpenBLAS (CPU, bench train only)
  double fastest_gemm_ms() const {
    return openblas_gemm_ms > 0 ? std::min(gemm_ms, openblas_gemm_ms) : gemm_ms;
  }
  double launches = 0, downloads = 0, allocations = 0;  // per step
  double first_epoch_s = 0;
  double startup_s = 0;  // from before the backend was made to the end of the first CD step
  std::uint64_t device_bytes = 0;  // what the model, its trainer and the data allocated
};

// Synthetic frames for `o.steps` minibatches: the cost does not depend on the values.
HostSequence synthetic_sequence(const FcrbmConfig& c, const BenchOptions& o) {
  HostSequence seq;
  seq.dim = c.visible;
  seq.label_dim = c.labels;
  seq.rows = o.batch * o.steps + c.order;
  seq.frames.resize(static_cast<std::size_t>(seq.rows * seq.dim));
  for (std::size_t i = 0; i < seq.frames.size(); ++i)
    seq.frames[i] = float((i * 2654435761u) % 1000) / 500.0f - 1.0f;
  seq.labels.assign(static_cast<std::size_t>(seq.rows * seq.label_dim), 0.0f);
  // The frames cycle through the L one-hot labels and then o.label_blends 50/50 blends, the
  // pairs (0, 1), (0, 2), ..., (1, 2), ... in turn (as blended takes train on).
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  for (std::int64_t a = 0; a < c.labels; ++a)
    for (std::int64_t b = a + 1; b < c.labels; ++b) pairs.emplace_back(a, b);
  if (o.label_blends > static_cast<std::int64_t>(pairs.size())) {
    throw InvalidArgument(
        "--label-blends: at most L (L - 1) / 2 = " + std::to_string(pairs.size()) + " pairs of " +
        std::to_string(c.labels) + " labels, got " + std::to_string(o.label_blends));
  }
  const std::int64_t patterns = c.labels + o.label_blends;
  for (std::int64_t t = 0; t < seq.rows; ++t) {
    float* y = seq.labels.data() + t * c.labels;
    const std::int64_t p = t % patterns;
    if (p < c.labels) {
      y[p] = 1.0f;
    } else {
      y[pairs[static_cast<std::size_t>(p - c.labels)].first] = 0.5f;
      y[pairs[static_cast<std::size_t>(p - c.labels)].second] = 0.5f;
    }
  }
  return seq;
}

TrainingConfig bench_training(const BenchOptions& o) {
  TrainingConfig t = TrainingConfig::fcrbm_release();
  t.epochs = 1 << 20;
  t.batch_size = o.batch;
  t.cd_steps = o.cd;
  return t;
}

TrainFigures measure_train(Backend& be, const BenchOptions& o) {
  reset_counters(be);
  FactoredConditionalRbm model = make_model(be, o);
  model.set_chain_path(parse_chain_path(o.chain));
  const FcrbmConfig& c = model.config();
  const HostSequence seq = synthetic_sequence(c, o);
  const TrainingConfig t = bench_training(o);
  TrainFigures f;
  std::uint64_t once_bytes = counters(be).allocated_bytes;
  {  // one CD step on the first batch: what a user waits for before training runs (freed after)
    HostSequence first = seq;
    first.rows = o.batch + c.order;
    first.frames.resize(static_cast<std::size_t>(first.rows * first.dim));
    first.labels.resize(static_cast<std::size_t>(first.rows * first.label_dim));
    const SequenceData first_data = upload_sequences(be, {first});
    Trainer once(model, first_data, t);
    once.train_epoch();
    f.startup_s = seconds_since(o.started);
  }
  once_bytes = counters(be).allocated_bytes - once_bytes;
  const SequenceData data = upload_sequences(be, {seq});
  Trainer trainer(model, data, t);
  const auto cold = Clock::now();
  trainer.train_epoch();  // warm-up: kernels compiled, workspaces made
  f.first_epoch_s = seconds_since(cold);
  f.device_bytes = counters(be).allocated_bytes - once_bytes;
  std::vector<GemmCall> gemms;
  record_gemms(be, &gemms);
  reset_counters(be);
  const EpochReport r = trainer.train_epoch();
  record_gemms(be, nullptr);
  const BackendCounters n = counters(be);
  const double steps = double(r.batches);
  f.steps_per_epoch = r.batches;
  f.flops = double(n.gemm_flops) / steps;
  f.collapsed = model.collapsed_by_group();
  f.mixed = model.mixed_by_label();
  f.factored_flops = f.flops;
  if (f.collapsed) {  // count (not time) one epoch on the factored path, then go back
    const ChainPath taken = model.chain_path();
    model.set_chain_path(ChainPath::kFactored);
    reset_counters(be);
    trainer.train_epoch();
    f.factored_flops = double(counters(be).gemm_flops) / steps;
    model.set_chain_path(taken);
  }
  f.launches = double(n.launches) / steps;
  f.downloads = double(n.downloads) / steps;
  f.allocations = double(n.allocations) / steps;
  std::vector<double> step_times;
  for (int i = 0; i < o.reps; ++i) step_times.push_back(trainer.train_epoch().seconds / steps);
  // The same GEMMs alone, on tensors of the same shapes (one epoch's worth, per step).
  f.gemm_ms = replay_gemms(be, gemms, o.reps) / steps * 1e3;
  if (o.compare_openblas) f.openblas_gemm_ms = openblas_replay_ms(be, gemms, o.reps, steps);
  f.step_ms = median(step_times) * 1e3;
  return f;
}

double mib(std::uint64_t bytes) { return double(bytes) / 1048576.0; }

// A timed workload cannot run faster than its own GEMMs alone: when it seems to (by more than
// timing noise), the replay was disturbed, e.g. by another process on the cores, and the
// figures are not worth comparing. Says so on stderr, so that JSON on stdout stays clean.
void warn_if_disturbed(double work_over_gemms) {
  if (work_over_gemms < 0.9) {
    std::fprintf(
        stderr,
        "crbm bench: warning: the work took %.2fx the time of its GEMMs alone, which cannot "
        "be: the machine was busy during the measurement; run it again on a quiet one\n",
        work_over_gemms);
  }
}

// The cost per GFLOP of `f` relative to that of `ref` (1: grows exactly as the FLOP count).
double relative_cost(const TrainFigures& f, const TrainFigures& ref) {
  return (f.step_ms / f.flops) / (ref.step_ms / ref.flops);
}

// The process's peak resident memory so far, in MiB (host memory: all of it on the CPU backend
// and on PoCL, whose device memory is host memory).
double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

int bench_train(Backend& be, BenchOptions o) {
  o.compare_openblas = true;
  const TrainFigures f = measure_train(be, o);
  const double rss = peak_rss_mib();
  // The step's effective rate: the factored step's FLOPs over the time of the path taken.
  const double sgemm = o.sgemm > 0 ? large_sgemm_gflops(be, o.sgemm, std::max(o.reps, 3)) : 0.0;
  const double effective = f.factored_flops / f.step_ms * 1e-6;
  warn_if_disturbed(f.step_ms / f.fastest_gemm_ms());
  const FcrbmConfig& c = o.model;
  if (o.json) {
    std::printf(
        "{\"backend\": \"%s\", \"device\": \"%s\", \"visible\": %ld, \"hidden\": %ld, \"order\": "
        "%d, "
        "\"factors\": %ld, \"style_features\": %ld, \"batch\": %ld, \"cd\": %d, \"step_ms\": %.4f, "
        "\"gemm_only_ms\": %.4f, \"ratio\": %.4f, \"openblas_gemm_only_ms\": %.4f, "
        "\"ratio_to_fastest_gemms\": %.4f, \"gflop_per_step\": %.5f, \"step_gflops\": %.2f, "
        "\"gemm_gflops\": %.2f, \"launches_per_step\": %.1f, \"downloads_per_step\": %.4f, "
        "\"allocations_per_step\": %.4f, \"first_epoch_s\": %.3f, \"startup_s\": %.3f, "
        "\"device_mib\": %.2f, \"sgemm_size\": %ld, \"sgemm_gflops\": %.2f, "
        "\"step_fraction_of_sgemm\": %.4f, \"chain\": \"%s\", \"factored_gflop_per_step\": %.5f, "
        "\"label_blends\": %ld, \"mixed_by_label\": %s, \"peak_rss_mib\": %.1f}\n",
        be.name().c_str(), json_escape(be.device().name).c_str(), long(c.visible), long(c.hidden),
        c.order, long(o.factors), long(c.style_features), long(o.batch), o.cd, f.step_ms, f.gemm_ms,
        f.step_ms / f.gemm_ms, f.openblas_gemm_ms, f.step_ms / f.fastest_gemm_ms(), f.flops * 1e-9,
        f.flops / f.step_ms * 1e-6, f.flops / f.gemm_ms * 1e-6, f.launches, f.downloads,
        f.allocations, f.first_epoch_s, f.startup_s, mib(f.device_bytes), long(o.sgemm), sgemm,
        sgemm > 0 ? effective / sgemm : 0.0, f.collapsed ? "collapsed" : "factored",
        f.factored_flops * 1e-9, long(o.label_blends), f.mixed ? "true" : "false", rss);
  } else {
    std::printf("backend %s (%s)\n", be.name().c_str(), be.device().name.c_str());
    std::printf("FCRBM D=%ld n=%d H=%ld F=%ld Z=%ld L=%ld sharing=%s, batch %ld, CD-%d%s\n",
                long(c.visible), c.order, long(c.hidden), long(o.factors), long(c.style_features),
                long(c.labels), o.sharing.c_str(), long(o.batch), o.cd,
                o.label_blends > 0
                    ? (", " + std::to_string(o.label_blends) + " label blends").c_str()
                    : "");
    std::printf("  CD step (gather, CD, updates)  %9.3f ms   median of %d epochs of %ld steps\n",
                f.step_ms, o.reps, long(f.steps_per_epoch));
    std::printf("  the negative chain             %s%s\n",
                f.mixed       ? "collapsed per label group, G mixed from the labels' own"
                : f.collapsed ? "collapsed per label group"
                              : "factored",
                o.chain == "auto" ? " (the cost rule's choice; --chain to force)" : " (forced)");
    std::printf("  its GEMMs alone                %9.3f ms   %.3f GFLOP per step, %.1f GFLOP/s\n",
                f.gemm_ms, f.flops * 1e-9, f.flops / f.gemm_ms * 1e-6);
    if (f.openblas_gemm_ms > 0) {
      std::printf(
          "  the same GEMMs through OpenBLAS%9.3f ms   %.1f GFLOP/s (its own threads: "
          "CRBM_CPU_GEMM=openblas)\n",
          f.openblas_gemm_ms, f.flops / f.openblas_gemm_ms * 1e-6);
    }
    std::printf("  ratio step / GEMMs             %9.3f\n", f.step_ms / f.gemm_ms);
    if (f.openblas_gemm_ms > 0) {
      std::printf("  ratio step / fastest GEMMs     %9.3f\n", f.step_ms / f.fastest_gemm_ms());
    }
    if (sgemm > 0) {
      std::printf(
          "  a %ld^3 SGEMM here             %9.1f GFLOP/s%s\n", long(o.sgemm), sgemm,
          be.name() == "cpu" ? " (the faster of crbm's GEMM and OpenBLAS's own threads)" : "");
      std::printf(
          "  the step's effective rate      %9.1f GFLOP/s = %.2fx that SGEMM (the factored "
          "step's %.3f GFLOP per step time; the path taken does %.3f)\n",
          effective, effective / sgemm, f.factored_flops * 1e-9, f.flops * 1e-9);
    }
    std::printf("  per step: %.1f kernel launches, %.3f downloads, %.3f allocations\n", f.launches,
                f.downloads, f.allocations);
    std::printf("  start-up to the first CD step  %9.3f s   (backend, kernels, model, one step)\n",
                f.startup_s);
    std::printf("  first full epoch               %9.3f s\n", f.first_epoch_s);
    std::printf("  memory: %.1f MiB on the device (model, trainer, data), process peak %.0f MiB\n",
                mib(f.device_bytes), rss);
  }
  return 0;
}

// Time per CD step against batch size, hidden units and order, each swept with the others at
// the given (reference) values, beside the GEMM FLOPs it needs: the cost per GFLOP relative to
// the reference configuration shows whether cost grows as the FLOP count predicts.
int bench_scaling(Backend& be, const BenchOptions& o) {
  const TrainFigures ref = measure_train(be, o);
  const double rss = peak_rss_mib();
  struct Point {
    std::string what;
    std::int64_t value;
    TrainFigures f;
  };
  std::vector<Point> points;
  const auto sweep = [&](const char* what, std::vector<std::int64_t> values, auto set) {
    for (std::int64_t v : values) {
      BenchOptions p = o;
      set(p, v);
      // About 2000 frames per timed epoch, at least 3 steps, so small batches time many steps.
      p.steps = static_cast<int>(std::clamp<std::int64_t>(2000 / p.batch, 3, 200));
      p.reps = std::min(o.reps, 3);
      points.push_back({what, v, measure_train(be, p)});
      if (!o.json) {
        const Point& q = points.back();
        std::printf(
            "  %-7s %5ld  %9.3f ms  %8.4f GFLOP  %7.1f GFLOP/s  cost per GFLOP x%.2f  step/GEMMs "
            "%.2f\n",
            what, long(v), q.f.step_ms, q.f.flops * 1e-9, q.f.flops / q.f.step_ms * 1e-6,
            relative_cost(q.f, ref), q.f.step_ms / q.f.gemm_ms);
        std::fflush(stdout);
      }
    }
  };
  if (!o.json) {
    std::printf("backend %s (%s): FCRBM CD-%d, reference D=%ld n=%d H=%ld F=%ld Z=%ld batch %ld\n",
                be.name().c_str(), be.device().name.c_str(), o.cd, long(o.model.visible),
                o.model.order, long(o.model.hidden), long(o.factors), long(o.model.style_features),
                long(o.batch));
    std::printf(
        "  reference  %9.3f ms per step, %.4f GFLOP, %.1f GFLOP/s; memory %.1f MiB on the device, "
        "process peak %.0f MiB\n",
        ref.step_ms, ref.flops * 1e-9, ref.flops / ref.step_ms * 1e-6, mib(ref.device_bytes), rss);
  }
  sweep("batch", o.batches, [](BenchOptions& p, std::int64_t v) { p.batch = v; });
  sweep("hidden", o.hiddens, [](BenchOptions& p, std::int64_t v) { p.model.hidden = v; });
  sweep("order", o.orders,
        [](BenchOptions& p, std::int64_t v) { p.model.order = static_cast<int>(v); });
  if (o.json) {
    std::printf(
        "{\"backend\": \"%s\", \"cd\": %d, \"reference\": {\"step_ms\": %.4f, \"gflop_per_step\": "
        "%.5f, "
        "\"device_mib\": %.2f, \"peak_rss_mib\": %.1f}, \"points\": [",
        be.name().c_str(), o.cd, ref.step_ms, ref.flops * 1e-9, mib(ref.device_bytes), rss);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Point& q = points[i];
      std::printf(
          "%s{\"vary\": \"%s\", \"value\": %ld, \"step_ms\": %.4f, \"gemm_only_ms\": %.4f, "
          "\"gflop_per_step\": %.5f, \"relative_cost_per_gflop\": %.4f, \"device_mib\": %.2f}",
          i ? ", " : "", q.what.c_str(), long(q.value), q.f.step_ms, q.f.gemm_ms, q.f.flops * 1e-9,
          relative_cost(q.f, ref), mib(q.f.device_bytes));
    }
    std::printf("]}\n");
  }
  return 0;
}

int bench_generate(Backend& be, const BenchOptions& o) {
  FactoredConditionalRbm model = make_model(be, o);
  const FcrbmConfig& c = model.config();
  const auto rate = [&](std::int64_t m) {
    SamplerConfig sc = SamplerConfig::for_model("fcrbm");
    sc.gibbs_steps = o.gibbs;
    Sampler sampler(model, m, sc);
    sampler.set_history(
        std::vector<float>(static_cast<std::size_t>(m * c.order * c.visible), 0.1f));
    Tensor labels = be.alloc(o.frames, m * c.labels), out = be.alloc(o.frames, m * c.visible);
    be.fill(labels, 1.0f / float(c.labels));
    sampler.generate(1, labels.rows(0, 1), out.rows(0, 1));  // warm-up
    be.synchronize();
    reset_counters(be);
    const auto start = Clock::now();
    sampler.generate(o.frames, labels, out);
    be.synchronize();
    return std::make_pair(double(o.frames) * double(m) / seconds_since(start), counters(be));
  };
  const auto [one, one_c] = rate(1);
  const auto [many, many_c] = rate(o.streams);
  // The GEMM-bound rate: this sampler's FLOPs per frame at the rate the backend reaches on
  // the same GEMM shapes (measured here by replaying one frame's GEMMs).
  std::vector<GemmCall> gemms;
  {
    SamplerConfig sc = SamplerConfig::for_model("fcrbm");
    sc.gibbs_steps = o.gibbs;
    Sampler sampler(model, o.streams, sc);
    sampler.set_history(
        std::vector<float>(static_cast<std::size_t>(o.streams * c.order * c.visible), 0.1f));
    Tensor labels = be.alloc(o.streams, c.labels), frame = be.alloc(o.streams, c.visible);
    be.fill(labels, 1.0f / float(c.labels));
    record_gemms(be, &gemms);
    sampler.step(labels, frame);
    record_gemms(be, nullptr);
  }
  double flops = 0;
  for (const auto& g : gemms) flops += 2.0 * double(g.m) * double(g.n) * double(g.k);
  const double bound = double(o.streams) / replay_gemms(be, gemms, o.reps);
  warn_if_disturbed(bound / many);
  if (o.json) {
    std::printf(
        "{\"backend\": \"%s\", \"gibbs\": %d, \"frames_per_s_1\": %.2f, \"streams\": %ld, "
        "\"frames_per_s_streams\": %.2f, \"gemm_bound_frames_per_s\": %.2f, \"fraction_of_bound\": "
        "%.4f, "
        "\"launches_per_frame\": %.1f, \"downloads_per_frame\": %.4f, \"allocations_per_frame\": "
        "%.4f, "
        "\"gflop_per_frame_all_streams\": %.5f}\n",
        be.name().c_str(), o.gibbs, one, long(o.streams), many, bound, many / bound,
        double(one_c.launches) / double(o.frames), double(one_c.downloads) / double(o.frames),
        double(one_c.allocations) / double(o.frames), flops * 1e-9);
  } else {
    std::printf("backend %s (%s): FCRBM D=%ld n=%d H=%ld F=%ld, %d Gibbs steps per frame\n",
                be.name().c_str(), be.device().name.c_str(), long(c.visible), c.order,
                long(c.hidden), long(o.factors), o.gibbs);
    std::printf("  1 stream     %10.1f frames/s   %.0f launches, %.0f downloads per frame\n", one,
                double(one_c.launches) / double(o.frames),
                double(one_c.downloads) / double(o.frames));
    std::printf("  %ld streams  %10.1f frames/s   GEMM-bound %.1f frames/s (%.0f%%)\n",
                long(o.streams), many, bound, 100.0 * many / bound);
  }
  return 0;
}

// Busy processes, one loop each, for as long as the object lives. Each is a shell loop that ends
// by itself once this process is gone, so that a crashed or killed benchmark leaves none behind.
// posix_spawn, not fork: a child forked from a process with OpenCL and OpenBLAS threads would run
// their fork handlers.
class BusyLoops {
 public:
  explicit BusyLoops(int count) {
    const std::string script =
        "while kill -0 " + std::to_string(getpid()) + " 2>/dev/null; do :; done";
    char sh[] = "sh", dash_c[] = "-c";
    std::vector<char> body(script.begin(), script.end());
    body.push_back('\0');
    char* argv[] = {sh, dash_c, body.data(), nullptr};
    for (int i = 0; i < count; ++i) {
      pid_t pid = 0;
      if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, argv, environ) != 0) {
        stop();
        throw Error("crbm bench load: could not start a busy loop (/bin/sh)");
      }
      pids_.push_back(pid);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // on the cores before timing
  }
  ~BusyLoops() { stop(); }
  BusyLoops(const BusyLoops&) = delete;
  BusyLoops& operator=(const BusyLoops&) = delete;

 private:
  void stop() {
    for (pid_t pid : pids_) kill(pid, SIGKILL);
    for (pid_t pid : pids_) waitpid(pid, nullptr, 0);
    pids_.clear();
  }
  std::vector<pid_t> pids_;
};

int cores_of_this_process() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// The CD step of each backend with the machine quiet and with one busy loop per core, in rounds
// (quiet, then loaded, for each backend in turn), so that the ratios compare within one run.
int bench_load(const BenchOptions& o) {
  struct Subject {
    std::string name;
    std::unique_ptr<Backend> backend;
    std::unique_ptr<FactoredConditionalRbm> model;
    std::unique_ptr<SequenceData> data;
    std::unique_ptr<Trainer> trainer;
    std::vector<double> quiet_ms, loaded_ms, ratios;
  };
  std::vector<Subject> subjects;
  for (const std::string& name : o.backends) {
    Subject s;
    s.name = name;
    try {
      s.backend = make_backend(name);
    } catch (const Error& e) {
      std::fprintf(stderr, "crbm bench load: %s left out: %s\n", name.c_str(), e.what());
      continue;
    }
    s.model = std::make_unique<FactoredConditionalRbm>(*s.backend, model_config(o));
    s.data = std::make_unique<SequenceData>(
        upload_sequences(*s.backend, {synthetic_sequence(s.model->config(), o)}));
    s.trainer = std::make_unique<Trainer>(*s.model, *s.data, bench_training(o));
    s.trainer->train_epoch();  // warm-up: kernels compiled, workspaces made
    subjects.push_back(std::move(s));
  }
  if (subjects.empty()) throw InvalidArgument("crbm bench load: none of the backends is available");
  const int loops = o.loops > 0 ? o.loops : cores_of_this_process();
  const auto step_ms = [&](Subject& s) {
    std::vector<double> t;
    for (int i = 0; i < o.reps; ++i) {
      const EpochReport r = s.trainer->train_epoch();
      t.push_back(r.seconds / double(r.batches) * 1e3);
    }
    return median(t);
  };
  const FcrbmConfig& c = subjects.front().model->config();
  if (!o.json) {
    std::printf(
        "FCRBM D=%ld n=%d H=%ld F=%ld Z=%ld L=%ld, batch %ld, CD-%d; %d busy loop(s), one "
        "per core; each figure the median of %d epochs of %d steps\n",
        long(c.visible), c.order, long(c.hidden), long(o.factors), long(c.style_features),
        long(c.labels), long(o.batch), o.cd, loops, o.reps, o.steps);
    std::printf(
        "round  backend  device                                quiet ms  loaded ms  "
        "loaded/quiet\n");
  }
  for (int round = 1; round <= o.rounds; ++round) {
    for (Subject& s : subjects) {
      const double quiet = step_ms(s);
      double loaded = 0;
      {
        BusyLoops busy(loops);
        loaded = step_ms(s);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      s.quiet_ms.push_back(quiet);
      s.loaded_ms.push_back(loaded);
      s.ratios.push_back(loaded / quiet);
      if (!o.json) {
        std::printf("%5d  %-7s  %-36.36s  %8.2f  %9.2f  %12.2f\n", round, s.name.c_str(),
                    s.backend->device().name.c_str(), quiet, loaded, loaded / quiet);
      }
    }
  }
  const auto range = [](const std::vector<double>& v) {
    return std::make_pair(*std::min_element(v.begin(), v.end()),
                          *std::max_element(v.begin(), v.end()));
  };
  if (o.json) {
    std::printf("{\"loops\": %d, \"rounds\": %d, \"backends\": [", loops, o.rounds);
    for (std::size_t i = 0; i < subjects.size(); ++i) {
      const Subject& s = subjects[i];
      std::printf(
          "%s{\"backend\": \"%s\", \"device\": \"%s\", \"quiet_ms\": %.4f, \"loaded_ms\": "
          "%.4f, \"ratio\": %.4f, \"ratio_min\": %.4f, \"ratio_max\": %.4f}",
          i ? ", " : "", s.name.c_str(), json_escape(s.backend->device().name).c_str(),
          median(s.quiet_ms), median(s.loaded_ms), median(s.ratios), range(s.ratios).first,
          range(s.ratios).second);
    }
    std::printf("]}\n");
    return 0;
  }
  for (const Subject& s : subjects) {
    std::printf("%s: loaded/quiet %.2f (median of %d rounds; %.2f-%.2f)\n", s.name.c_str(),
                median(s.ratios), o.rounds, range(s.ratios).first, range(s.ratios).second);
  }
  if (subjects.size() == 2) {
    std::printf("%s's ratio over %s's: %.2f (per round:", subjects[1].name.c_str(),
                subjects[0].name.c_str(), median(subjects[1].ratios) / median(subjects[0].ratios));
    for (int r = 0; r < o.rounds; ++r) {
      std::printf(" %.2f", subjects[1].ratios[std::size_t(r)] / subjects[0].ratios[std::size_t(r)]);
    }
    std::printf(")\n");
  }
  return 0;
}

}  // namespace

Runner add_bench_commands(CLI::App& app, std::string& backend_name) {
  auto o = std::make_shared<BenchOptions>();
  o->model.visible = 60;
  o->model.labels = 7;
  auto* bench =
      app.add_subcommand("bench", "Time training steps and generation on the selected backend");
  bench->require_subcommand(1);
  auto* train =
      bench->add_subcommand("train", "ms per CD step against the time of its GEMMs alone");
  auto* gen = bench->add_subcommand("generate", "Generated frames per second, 1 stream and many");
  auto* scaling = bench->add_subcommand(
      "scaling", "ms per CD step against batch (1-1000), hidden units (100-2000) and order (1-24)");
  auto* load = bench->add_subcommand(
      "load", "ms per CD step on each backend, quiet and with one busy process per core");
  for (auto* sub : {train, gen, scaling, load}) {
    sub->add_option("--visible", o->model.visible, "D (60)")->check(Positive);
    sub->add_option("--hidden", o->model.hidden, "H (600)")->check(Positive);
    sub->add_option("--order", o->model.order, "n (12)")->check(Positive);
    sub->add_option("--factors", o->factors, "F per interaction (200)")->check(Positive);
    sub->add_option("--style-features", o->model.style_features, "Z (100)")->check(Positive);
    sub->add_option("--labels", o->model.labels, "L (7)")->check(Positive);
    sub->add_option("--sharing", o->sharing, "Factor sharing (style)")
        ->check(CLI::IsMember({"none", "style", "style-past", "style-past-visible", "full"}));
    sub->add_option("--reps", o->reps, "Timed repetitions (5)")->check(Positive);
    sub->add_flag("--json", o->json, "Machine-readable output");
  }
  for (auto* sub : {train, gen, scaling}) {
    sub->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  }
  for (auto* sub : {train, scaling, load}) {
    sub->add_option("--batch", o->batch, "Minibatch (100)")->check(Positive);
    sub->add_option("--cd", o->cd, "CD-k (10)")->check(Positive);
    sub->add_option("--label-blends", o->label_blends,
                    "Frames labelled halfway between two labels too, this many pairs (0; at most "
                    "L (L - 1) / 2), as blended takes train on")
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--chain", o->chain,
                    "The negative chain: auto (the cost rule), factored, or collapsed per label "
                    "group")
        ->check(CLI::IsMember({"auto", "factored", "collapsed"}));
  }
  scaling->add_option("--batches", o->batches, "Batch sizes swept (1,10,30,100,300,1000)")
      ->delimiter(',')
      ->check(Positive);
  scaling->add_option("--hiddens", o->hiddens, "Hidden unit counts swept (100,300,600,1000,2000)")
      ->delimiter(',')
      ->check(Positive);
  scaling->add_option("--orders", o->orders, "Orders swept (1,3,6,12,24)")
      ->delimiter(',')
      ->check(Positive);
  for (auto* sub : {train, load}) {
    sub->add_option("--steps", o->steps, "Steps per timed epoch (20)")->check(Positive);
  }
  train
      ->add_option("--sgemm", o->sgemm,
                   "Size of the square SGEMM the step is held against (2048; 0: none)")
      ->check(NonNegative);
  load->add_option("--backends", o->backends, "Backends compared (cpu,opencl)")
      ->delimiter(',')
      ->check(CLI::IsMember({"cpu", "opencl"}));
  load->add_option("--rounds", o->rounds, "Rounds of quiet and loaded figures (3)")
      ->check(Positive);
  load->add_option("--loops", o->loops, "Busy processes (one per core of this process)")
      ->check(Positive);
  gen->add_option("--streams", o->streams, "Streams for the batched figure (64)")->check(Positive);
  gen->add_option("--frames", o->frames, "Frames timed (200)")->check(Positive);
  gen->add_option("--gibbs", o->gibbs, "Gibbs steps per frame (100)")->check(NonNegative);
  return [=, &backend_name]() -> int {
    if (!*bench) return -1;
    o->started = Clock::now();
    if (*load) return bench_load(*o);
    auto backend = make_backend(backend_name);
    if (*train) return bench_train(*backend, *o);
    if (*scaling) return bench_scaling(*backend, *o);
    return bench_generate(*backend, *o);
  };
}

}  // namespace crbm::cli
