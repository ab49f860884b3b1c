// What the negative chain of a CD step costs on each path (a program that prints figures, not a
// test), at the reference FCRBM's shapes (D 60, H 600, F 200, batch 100, CD-10; --groups label
// groups of equal size, 7 by default, the bandai2 styles):
//   factored            up: (v Wv .* z) Wh^T, down: (h Wh .* z) Wv^T, the products as A B^T
//   factored, stored    the same through stored transposes Wh^T and Wv^T (op(B) = B; what the
//                       FCRBM does from 16 rows on), the transposes made once per step
//   collapsed           per label group g: G_g = Wv diag(z_g) Wh^T (D x H) once per step, then
//                       up v_g G_g and down h_g G_g^T on the group's rows (G_g^T stored too, so
//                       that both run as op(B) = B), each pass one Backend::gemm_groups
// Each is timed in rounds (median and range) on the backend CRBM_BACKEND chooses, and the CD-k
// step's chain (k + 1 ups, k downs and what each path makes once per step) is summed per path.
// Beside them, round 1's leftovers: the past's two products merged, and the bias copies.
//   bench_chain_costs [--rounds 3] [--reps 200] [--groups 7] [--cd 10]
// docs/performance.md (training speed, round 2) gives the figures and what they decided.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/registry.hpp"
#include "crbm/rng.hpp"

using namespace crbm;
using Clock = std::chrono::steady_clock;

namespace {

int int_option(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) {
      const int v = std::atoi(argv[i + 1]);
      if (v < 1) {
        std::fprintf(stderr, "bench_chain_costs: %s must be a positive integer\n", name);
        std::exit(2);
      }
      return v;
    }
  }
  return fallback;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf("bench_chain_costs [--rounds 3] [--reps 200] [--groups 7] [--cd 10]\n");
      return 0;
    }
  }
  const int rounds = int_option(argc, argv, "--rounds", 3);
  const int reps = int_option(argc, argv, "--reps", 200);
  const int groups = int_option(argc, argv, "--groups", 7);
  const int k = int_option(argc, argv, "--cd", 10);
  const std::int64_t b = 100, d = 60, h = 600, f = 200;
  if (groups > b) {
    std::fprintf(stderr, "bench_chain_costs: at most %d groups in a batch of %d\n", int(b), int(b));
    return 2;
  }
  auto owner = create_backend_from_env();
  Backend& be = *owner;
  Rng rng(1);
  const auto make = [&](std::int64_t r, std::int64_t c) {
    Tensor t = be.alloc(r, c);
    be.gaussian(t, 0.0f, 0.1f, rng.next(t.size()));
    return t;
  };
  const Tensor v = make(b, d), hid = make(b, h), wv = make(d, f), wh = make(h, f), yz = make(b, f);
  const Tensor yf = make(b, f), in = make(b, h), mean = make(b, d);
  const Tensor wh_t = make(f, h), wv_t = make(f, d), gated = make(d, f), style = make(1, f);
  const std::int64_t np = 12 * d;  // the past: order 12
  const Tensor past = make(b, np), ap = make(np, f), bp = make(np, f), apbp = make(np, 2 * f);
  const Tensor pa = make(b, f), pb = make(b, f), papb = make(b, 2 * f);
  const Tensor in_copy = make(b, h), mean_copy = make(b, d);
  const Tensor ones = be.alloc(d, 1);
  be.fill(ones, 1.0f);
  std::vector<Tensor> g(groups), g_t(groups);
  for (int i = 0; i < groups; ++i) g[i] = make(d, h), g_t[i] = make(h, d);
  std::vector<std::int64_t> starts;
  for (int i = 0; i < groups; ++i) starts.push_back(b * i / groups);
  const Transpose N = Transpose::kNo, T = Transpose::kYes;

  struct Part {
    const char* name;
    std::function<void()> run;
    std::vector<double> us = {};
  };
  std::vector<Part> parts = {
      {"factored up",
       [&] {
         be.gemm(N, N, 1, v, wv, 0, yf);
         be.hadamard(yf, yz, yf);
         be.gemm(N, T, 1, yf, wh, 1, in);
       }},
      {"factored down",
       [&] {
         be.gemm(N, N, 1, hid, wh, 0, yf);
         be.hadamard(yf, yz, yf);
         be.gemm(N, T, 1, yf, wv, 1, mean);
       }},
      {"factored up, stored Wh^T",
       [&] {
         be.gemm(N, N, 1, v, wv, 0, yf);
         be.hadamard(yf, yz, yf);
         be.gemm(N, N, 1, yf, wh_t, 1, in);
       }},
      {"factored down, stored Wv^T",
       [&] {
         be.gemm(N, N, 1, hid, wh, 0, yf);
         be.hadamard(yf, yz, yf);
         be.gemm(N, N, 1, yf, wv_t, 1, mean);
       }},
      {"the two transposes (once per step)",
       [&] {
         be.transpose(wh, wh_t);
         be.transpose(wv, wv_t);
       }},
      {"collapsed up (gemm_groups)", [&] { be.gemm_groups(starts, v, g, 1, in); }},
      {"collapsed down (gemm_groups)", [&] { be.gemm_groups(starts, hid, g_t, 1, mean); }},
      {"collapsed G and G^T (once per step)",
       [&] {
         be.transpose(wh, wh_t);
         for (int i = 0; i < groups; ++i) {
           be.gemm(N, N, 1, ones, style, 0, gated);  // Wv diag(z_g Wz): each row times the gate
           be.hadamard(wv, gated, gated);
           be.gemm(N, N, 1, gated, wh_t, 0, g[i]);
           be.transpose(g[i], g_t[i]);
         }
       }},
      // Round 1's leftovers (issue 23, part 3), measured: the past's two products against one
      // over both weights side by side (which would need them stored so), and the bias copies
      // each up and down makes before its product adds to them.
      {"condition: p Ap and p Bp, two products",
       [&] {
         be.gemm(N, N, 1, past, ap, 0, pa);
         be.gemm(N, N, 1, past, bp, 0, pb);
       }},
      {"condition: p [Ap | Bp], one product", [&] { be.gemm(N, N, 1, past, apbp, 0, papb); }},
      {"the bias copies of one up and one down",
       [&] {
         be.copy(in, in_copy);
         be.copy(mean, mean_copy);
       }},
  };
  for (int r = 0; r < rounds; ++r) {
    for (auto& p : parts) {
      for (int i = 0; i < 10; ++i) p.run();
      be.synchronize();
      const auto t0 = Clock::now();
      for (int i = 0; i < reps; ++i) p.run();
      be.synchronize();
      p.us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / reps);
    }
  }
  std::printf(
      "negative chain at D %d, H %d, F %d, batch %d, %d label groups, CD-%d (%s; %d rounds of "
      "%d)\n",
      int(d), int(h), int(f), int(b), groups, k, be.name().c_str(), rounds, reps);
  std::printf("  %-38s %9s %9s %9s\n", "part", "median", "min", "max");
  for (const auto& p : parts) {
    std::printf("  %-38s %7.1f us %7.1f us %7.1f us\n", p.name, median(p.us),
                *std::min_element(p.us.begin(), p.us.end()),
                *std::max_element(p.us.begin(), p.us.end()));
  }
  const auto m = [&](int i) { return median(parts[std::size_t(i)].us); };
  const double ups = k + 1, downs = k;
  const double factored = ups * m(0) + downs * m(1);
  const double stored = ups * m(2) + downs * m(3) + m(4);
  const double collapsed = ups * m(5) + downs * m(6) + m(7);
  std::printf("per CD-%d step's chain (%d ups, %d downs), from the medians:\n", k, int(ups),
              int(downs));
  std::printf("  factored                 %8.1f us\n", factored);
  std::printf("  factored, stored W^T     %8.1f us   %.2fx the factored\n", stored,
              stored / factored);
  std::printf("  collapsed per group      %8.1f us   %.2fx the factored, %.2fx the stored\n",
              collapsed, collapsed / factored, collapsed / stored);
  std::printf("per step, what round 1's leftovers could save at most:\n");
  std::printf("  the past's products merged  %6.1f us (once per step)\n", m(8) - m(9));
  std::printf(
      "  the bias copies             %6.1f us (at most: %d copies of an up's and a down's)\n",
      ups * m(10), int(ups));
  return 0;
}
