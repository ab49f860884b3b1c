// CPU against OpenCL in one process: identical random bits, GEMM within tolerance, fused ops
// close. Labelled opencl (it needs both backends).
#include <cmath>

#include "harness.hpp"

using crbm::Tensor;
using crbm::Transpose;
using crbm::test::make_tensor;
using crbm::test::random_values;

namespace {
struct Pair {
  crbm::Backend* cpu;
  crbm::Backend* ocl;
};
Pair both() {
  return {crbm::test::named_backend_or_skip("cpu"), crbm::test::named_backend_or_skip("opencl")};
}
}  // namespace

#define CRBM_BOTH_BACKENDS(p) \
  const Pair p = both();      \
  if (!p.cpu || !p.ocl) return

TEST_CASE("uniform, gaussian and bernoulli draws are bit-identical on CPU and OpenCL", "[cross]") {
  CRBM_BOTH_BACKENDS(p);
  const std::int64_t n = 100 * 600 + 1;
  const crbm::RandomDraw draw{0xfeedULL, 11, 123456789ULL};
  std::vector<float> results[2][3];
  const auto pv = random_values(n, 7, 0, 1);
  crbm::Backend* bes[2] = {p.cpu, p.ocl};
  for (int b = 0; b < 2; ++b) {
    Tensor u = bes[b]->alloc(1, n), g = bes[b]->alloc(1, n), s = bes[b]->alloc(1, n);
    bes[b]->uniform(u, draw);
    bes[b]->gaussian(g, 0.0f, 1.0f, draw);
    bes[b]->bernoulli(make_tensor(*bes[b], 1, n, pv), s, draw);
    results[b][0] = bes[b]->download(u);
    results[b][1] = bes[b]->download(g);
    results[b][2] = bes[b]->download(s);
  }
  for (int k = 0; k < 3; ++k) {
    INFO("draw kind " << k << " (0 uniform, 1 gaussian, 2 bernoulli)");
    std::size_t differ = 0;
    for (std::int64_t j = 0; j < n; ++j) differ += results[0][k][j] != results[1][k][j];
    CHECK(differ == 0);
  }
}

TEST_CASE("GEMM agrees between CPU and OpenCL at the model's shapes", "[cross]") {
  CRBM_BOTH_BACKENDS(p);
  // Tolerance: |cpu - opencl| <= 1e-5 * sum_k |a_ik b_kj| (two float orders of summation).
  struct S {
    std::int64_t m, n, k;
  };
  for (const S s : {S{100, 600, 744}, S{100, 200, 600}, S{17, 33, 9}}) {
    for (int t = 0; t < 4; ++t) {
      const bool ta = t & 1, tb = t & 2;
      const auto av = random_values(s.m * s.k, 61 + t), bv = random_values(s.k * s.n, 62 + t);
      std::vector<float> out[2];
      crbm::Backend* bes[2] = {p.cpu, p.ocl};
      for (int b = 0; b < 2; ++b) {
        Tensor a = ta ? make_tensor(*bes[b], s.k, s.m, av) : make_tensor(*bes[b], s.m, s.k, av);
        Tensor bb = tb ? make_tensor(*bes[b], s.n, s.k, bv) : make_tensor(*bes[b], s.k, s.n, bv);
        Tensor c = bes[b]->alloc(s.m, s.n);
        bes[b]->gemm(ta ? Transpose::kYes : Transpose::kNo, tb ? Transpose::kYes : Transpose::kNo,
                     1.0f, a, bb, 0.0f, c);
        out[b] = bes[b]->download(c);
      }
      double worst = 0;
      for (std::size_t i = 0; i < out[0].size(); ++i) {
        worst = std::max(worst, double(std::fabs(out[0][i] - out[1][i])));
      }
      INFO(s.m << "x" << s.n << "x" << s.k << " transposes " << t << ": worst difference "
               << worst);
      CHECK(worst <= 1e-5 * double(s.k));  // |a|,|b| <= 1
    }
  }
}

TEST_CASE("fused bias-sigmoid-bernoulli agrees between CPU and OpenCL", "[cross]") {
  CRBM_BOTH_BACKENDS(p);
  const std::int64_t r = 100, c = 600;
  const auto xv = random_values(r * c, 71, -6, 6), bv = random_values(c, 72, -1, 1);
  const crbm::RandomDraw draw{3, 4, 5};
  std::vector<float> prob[2], sample[2];
  crbm::Backend* bes[2] = {p.cpu, p.ocl};
  for (int b = 0; b < 2; ++b) {
    Tensor x = make_tensor(*bes[b], r, c, xv), bias = make_tensor(*bes[b], 1, c, bv);
    Tensor pr = bes[b]->alloc(r, c), s = bes[b]->alloc(r, c);
    bes[b]->bias_sigmoid_bernoulli(x, bias, pr, s, draw);
    prob[b] = bes[b]->download(pr);
    sample[b] = bes[b]->download(s);
  }
  std::size_t sample_differ = 0;
  double worst = 0;
  for (std::int64_t j = 0; j < r * c; ++j) {
    worst = std::max(worst, double(std::fabs(prob[0][j] - prob[1][j])));
    sample_differ += sample[0][j] != sample[1][j];
  }
  // exp() may differ by a few ulp between the host library and the device compiler; a sample
  // can then flip only where u falls within that distance of p (about 1e-7 of the draws).
  CHECK(worst <= 2e-7);
  CHECK(sample_differ <= 2);
}
