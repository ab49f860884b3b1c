// Training and generation benchmark (a program, not a test). At the reference size (D=60, n=12,
// H=600, F=200, Z=100, batch 100, CD-10, shared style weights) it times a real CD step (gather,
// conditioning, CD-10, fused updates) and, in the same run, the same step's GEMMs alone
// (recorded, then replayed on tensors of the same shapes), and prints the ratio. It also times
// generated frames per second for 1 and for M streams.
//   bench_training [--backend cpu|opencl] [--steps N] [--frames N] [--streams M] [--json]
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "crbm/error.hpp"
#include "crbm/fcrbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/registry.hpp"
#include "crbm/training.hpp"

using namespace crbm;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string backend_name;
  int steps = 20, frames = 200, streams = 64, reps = 5;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--backend" && i + 1 < argc) backend_name = argv[++i];
    else if (a == "--steps" && i + 1 < argc) steps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--frames" && i + 1 < argc) frames = std::max(1, std::atoi(argv[++i]));
    else if (a == "--streams" && i + 1 < argc) streams = std::max(1, std::atoi(argv[++i]));
    else if (a == "--reps" && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--json") json = true;
    else {
      std::fprintf(stderr, "usage: %s [--backend cpu|opencl] [--steps N] [--frames N] "
                           "[--streams M] [--reps N] [--json]\n", argv[0]);
      return 1;
    }
  }
  try {
    auto backend = backend_name.empty() ? create_backend_from_env() : create_backend(backend_name);
    Backend& be = *backend;
    FcrbmConfig c;
    c.visible = 60;
    c.labels = 7;
    FactoredConditionalRbm model(be, c);
    // Synthetic frames: the cost does not depend on the values.
    HostSequence seq;
    seq.dim = 60;
    seq.label_dim = 7;
    seq.rows = 100 * steps + c.order;
    seq.frames.resize(static_cast<std::size_t>(seq.rows * seq.dim));
    seq.labels.assign(static_cast<std::size_t>(seq.rows * seq.label_dim), 0.0f);
    for (std::size_t i = 0; i < seq.frames.size(); ++i) seq.frames[i] = float((i * 2654435761u) % 1000) / 500.0f - 1.0f;
    for (std::int64_t t = 0; t < seq.rows; ++t) seq.labels[static_cast<std::size_t>(t * 7 + t % 7)] = 1.0f;
    const SequenceData data = upload_sequences(be, {seq});
    TrainingConfig t = TrainingConfig::fcrbm_release();
    t.epochs = 1000;
    Trainer trainer(model, data, t);
    const auto cold = Clock::now();
    trainer.train_epoch();  // warm-up: kernels compiled, workspaces made
    const double first_epoch = seconds_since(cold);

    std::vector<GemmCall> gemms;
    be.record_gemms(&gemms);
    be.reset_counters();
    EpochReport r = trainer.train_epoch();
    be.record_gemms(nullptr);
    const BackendCounters counters = be.counters();
    const double per_step_flops = double(counters.gemm_flops) / double(r.batches);

    std::vector<double> step_times;
    for (int i = 0; i < reps; ++i) step_times.push_back(trainer.train_epoch().seconds / double(r.batches));
    // The same GEMMs alone, on tensors of the same shapes.
    std::map<std::tuple<int, int, std::int64_t, std::int64_t, std::int64_t>, std::array<Tensor, 3>> operands;
    for (const auto& g : gemms) {
      auto key = std::make_tuple(int(g.trans_a), int(g.trans_b), g.m, g.n, g.k);
      if (operands.count(key)) continue;
      const bool ta = g.trans_a == Transpose::kYes, tb = g.trans_b == Transpose::kYes;
      std::array<Tensor, 3> ops = {ta ? be.alloc(g.k, g.m) : be.alloc(g.m, g.k),
                                   tb ? be.alloc(g.n, g.k) : be.alloc(g.k, g.n), be.alloc(g.m, g.n)};
      for (auto& o : ops) be.uniform(o, {1, 2, 3});
      operands[key] = ops;
    }
    std::vector<double> gemm_times;
    for (int i = 0; i < reps + 1; ++i) {
      be.synchronize();
      const auto start = Clock::now();
      for (const auto& g : gemms) {
        const auto& o = operands[std::make_tuple(int(g.trans_a), int(g.trans_b), g.m, g.n, g.k)];
        be.gemm(g.trans_a, g.trans_b, 1.0f, o[0], o[1], g.beta, o[2]);
      }
      be.synchronize();
      if (i > 0) gemm_times.push_back(seconds_since(start) / double(r.batches));
    }
    const double step_ms = median(step_times) * 1e3, gemm_ms = median(gemm_times) * 1e3;

    // Generation: 100 Gibbs steps per frame (the release), 1 stream and M streams.
    const auto gen_rate = [&](std::int64_t m) {
      Sampler sampler(model, m, SamplerConfig::for_model("fcrbm"));
      sampler.set_history(std::vector<float>(static_cast<std::size_t>(m * c.order * 60), 0.1f));
      Tensor labels = be.alloc(frames, m * 7), out = be.alloc(frames, m * 60);
      be.fill(labels, 1.0f / 7);
      sampler.generate(1, labels.rows(0, 1), out.rows(0, 1));  // warm-up
      be.synchronize();
      be.reset_counters();
      const auto start = Clock::now();
      sampler.generate(frames, labels, out);
      be.synchronize();
      const double sec = seconds_since(start);
      return std::make_pair(double(frames) * double(m) / sec, be.counters());
    };
    const auto [one_rate, one_counters] = gen_rate(1);
    const auto [many_rate, many_counters] = gen_rate(streams);
    const double gen_flops_per_frame = double(many_counters.gemm_flops) / frames;  // all streams
    // The GEMM-bound rate for M streams: frames/s if the sampler's GEMMs ran at the step's rate.
    const double gemm_rate = per_step_flops / (gemm_ms * 1e-3);
    const double bound = double(streams) / (gen_flops_per_frame / gemm_rate);

    if (json) {
      std::printf("{\"backend\": \"%s\", \"device\": \"%s\", \"cd10_step_ms\": %.3f, "
                  "\"gemm_only_ms\": %.3f, \"ratio\": %.3f, \"gflop_per_step\": %.4f, "
                  "\"gemm_gflops\": %.1f, \"launches_per_step\": %.1f, \"downloads_per_step\": %.3f, "
                  "\"first_epoch_s\": %.3f, \"frames_per_s_1\": %.1f, \"frames_per_s_%d\": %.1f, "
                  "\"gemm_bound_frames_per_s_%d\": %.1f, \"launches_per_frame\": %.1f}\n",
                  be.name().c_str(), be.device().name.c_str(), step_ms, gemm_ms, step_ms / gemm_ms,
                  per_step_flops * 1e-9, gemm_rate * 1e-9, double(counters.launches) / r.batches,
                  double(counters.downloads) / r.batches, first_epoch, one_rate, streams, many_rate,
                  streams, bound, double(one_counters.launches) / frames);
    } else {
      std::printf("backend %s (%s)\n", be.name().c_str(), be.device().name.c_str());
      std::printf("FCRBM D=60 n=12 H=600 F=200 Z=100 L=7, batch 100, CD-10, sharing=style\n");
      std::printf("  CD-10 step (gather, CD, updates)  %8.3f ms   (median of %d epochs of %ld steps)\n",
                  step_ms, reps, long(r.batches));
      std::printf("  its GEMMs alone                   %8.3f ms   %.3f GFLOP/step, %.1f GFLOP/s\n",
                  gemm_ms, per_step_flops * 1e-9, gemm_rate * 1e-9);
      std::printf("  ratio step / GEMMs                %8.3f\n", step_ms / gemm_ms);
      std::printf("  per step: %.1f launches, %.2f downloads, %.2f waits (one per epoch)\n",
                  double(counters.launches) / r.batches, double(counters.downloads) / r.batches,
                  double(counters.waits) / r.batches);
      std::printf("  first epoch (cold start)          %8.3f s\n", first_epoch);
      std::printf("generation, 100 Gibbs steps per frame\n");
      std::printf("  1 stream                          %8.1f frames/s (%.0f launches/frame)\n",
                  one_rate, double(one_counters.launches) / frames);
      std::printf("  %d streams                        %8.1f frames/s (GEMM-bound %.1f: %.0f%%)\n",
                  streams, many_rate, bound, 100.0 * many_rate / bound);
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_training: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
