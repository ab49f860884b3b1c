// Every backend op against a double-precision reference written with plain loops, on odd shapes,
// all transposes and row-range views. Runs once per backend (cpu.*, opencl.*).
#include <array>
#include <cmath>
#include <limits>

#include "crbm/error.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/registry.hpp"
#include "crbm/rng.hpp"
#include "harness.hpp"
#include "philox.h"

using crbm::DType;
using crbm::GemmCall;
using crbm::Tensor;
using crbm::Transpose;
using crbm::test::make_tensor;
using crbm::test::random_values;

namespace {

struct Shape {
  std::int64_t m, n, k;
};

// C = alpha op(A) op(B) + beta C in double; also returns sum |a||b| per element for the bound.
void reference_gemm(bool ta, bool tb, std::int64_t m, std::int64_t n, std::int64_t k, double alpha,
                    const std::vector<float>& a, const std::vector<float>& b, double beta,
                    std::vector<double>& c, std::vector<double>& magnitude) {
  for (std::int64_t i = 0; i < m; ++i) {
    for (std::int64_t j = 0; j < n; ++j) {
      double s = 0, mag = 0;
      for (std::int64_t p = 0; p < k; ++p) {
        const double av = ta ? a[p * m + i] : a[i * k + p];
        const double bv = tb ? b[j * k + p] : b[p * n + j];
        s += av * bv;
        mag += std::fabs(av * bv);
      }
      c[i * n + j] = alpha * s + beta * c[i * n + j];
      magnitude[i * n + j] = std::fabs(alpha) * mag + std::fabs(beta * c[i * n + j]);
    }
  }
}

}  // namespace

TEST_CASE("gemm matches a double reference on odd shapes and every transpose", "[ops][gemm]") {
  CRBM_BACKEND_UNDER_TEST(be);
  // Few rows (one generated stream), narrow products (fewer than 32 columns: a small model's
  // factors) and both transposed (the OpenCL backend's one-row kernel on CPU devices), the tiled
  // kernels' shapes, uneven parts (97 rows over the CPU backend's threads), and many rows
  // (CLBlast on GPUs, OpenBLAS, libxsmm's kernels on the CPU backend).
  const Shape shapes[] = {{1, 1, 1},    {3, 7, 5},     {1, 600, 200},   {4, 200, 600},
                          {5, 60, 200}, {17, 33, 9},   {100, 30, 60},   {28, 7, 100},
                          {9, 31, 1},   {97, 64, 200}, {100, 600, 744}, {100, 200, 600}};
  // Beta 1 or 0 are the products libxsmm's kernels take on the CPU backend: alpha 1, and the
  // gradients' 1 / batch (scaling C around the kernel), positive and accumulated negative.
  const std::pair<float, float> scales[] = {
      {0.75f, -0.5f}, {1.0f, 1.0f}, {1.0f, 0.0f}, {0.01f, 0.0f}, {-0.01f, 1.0f}};
  for (const auto& s : shapes) {
    for (int t = 0; t < 20; ++t) {
      const bool ta = t & 1, tb = t & 2;
      const float alpha = scales[t / 4].first, beta = scales[t / 4].second;
      INFO("m=" << s.m << " n=" << s.n << " k=" << s.k << " ta=" << ta << " tb=" << tb
                << " alpha=" << alpha << " beta=" << beta);
      const auto av = random_values(s.m * s.k, 1 + t);
      const auto bv = random_values(s.k * s.n, 2 + t);
      auto cv = random_values(s.m * s.n, 3 + t);
      if (beta == 0.0f) cv.assign(cv.size(), std::numeric_limits<float>::quiet_NaN());
      Tensor a = ta ? make_tensor(be, s.k, s.m, av) : make_tensor(be, s.m, s.k, av);
      Tensor b = tb ? make_tensor(be, s.n, s.k, bv) : make_tensor(be, s.k, s.n, bv);
      Tensor c = make_tensor(be, s.m, s.n, cv);
      be.gemm(ta ? Transpose::kYes : Transpose::kNo, tb ? Transpose::kYes : Transpose::kNo, alpha,
              a, b, beta, c);
      std::vector<double> ref(cv.begin(), cv.end()), mag(cv.size());
      if (beta == 0.0f) ref.assign(ref.size(), 0.0);
      reference_gemm(ta, tb, s.m, s.n, s.k, alpha, av, bv, beta, ref, mag);
      const auto got = be.download(c);
      std::size_t bad = 0;
      for (std::size_t i = 0; i < got.size(); ++i) {
        // float rounding of k products: bounded by a few eps times sum |a||b|
        if (!(std::fabs(got[i] - ref[i]) <= 4e-6 * mag[i] + 1e-7)) ++bad;
      }
      CHECK(bad == 0);
    }
  }
}

TEST_CASE("gemm_groups gives each row group its own B, split as one product", "[ops][gemm]") {
  CRBM_BACKEND_UNDER_TEST(be);
  // Shapes of the FCRBM's collapsed chain (100 rows, 7 groups of 14-15, 60 x 600), small odd
  // ones, one group, and groups of one row; C is a view of a taller tensor.
  struct Case {
    std::int64_t m, k, n;
    std::vector<std::int64_t> starts;
  };
  const std::vector<Case> cases = {{100, 60, 600, {0, 14, 28, 42, 57, 71, 85}},
                                   {100, 600, 60, {0, 14, 28, 42, 57, 71, 85}},
                                   {7, 3, 5, {0, 1, 2, 6}},
                                   {9, 4, 6, {0}},
                                   {40, 17, 33, {0, 5, 6, 39}}};
  for (const auto& t : cases) {
    for (float beta : {0.0f, 1.0f}) {
      INFO(t.m << "x" << t.k << " times " << t.n << " columns, " << t.starts.size()
               << " groups, beta " << beta);
      const auto av = random_values(t.m * t.k, 31), cv = random_values((t.m + 3) * t.n, 32);
      Tensor a = make_tensor(be, t.m, t.k, av);
      std::vector<Tensor> b;
      std::vector<std::vector<float>> bv;
      for (std::size_t g = 0; g < t.starts.size(); ++g) {
        bv.push_back(random_values(t.k * t.n, 40 + std::uint32_t(g)));
        b.push_back(make_tensor(be, t.k, t.n, bv.back()));
      }
      Tensor whole = make_tensor(be, t.m + 3, t.n, cv);
      be.gemm_groups(t.starts, a, b, beta, whole.rows(2, t.m));
      const auto got = be.download(whole);
      std::size_t g = 0;
      for (std::int64_t i = 0; i < t.m; ++i) {
        while (g + 1 < t.starts.size() && t.starts[g + 1] <= i) ++g;
        for (std::int64_t j = 0; j < t.n; ++j) {
          double want = beta * cv[(i + 2) * t.n + j];
          for (std::int64_t p = 0; p < t.k; ++p)
            want += double(av[i * t.k + p]) * bv[g][p * t.n + j];
          CHECK(got[(i + 2) * t.n + j] == Approx(want).margin(1e-4));
        }
      }
      for (std::int64_t e = 0; e < 2 * t.n; ++e) CHECK(got[e] == cv[e]);  // rows 0-1 untouched
      for (std::int64_t e = (t.m + 2) * t.n; e < (t.m + 3) * t.n; ++e) CHECK(got[e] == cv[e]);
    }
  }
  Tensor a = be.alloc(6, 3), b = be.alloc(3, 4), c = be.alloc(6, 4), bad = be.alloc(4, 4);
  CHECK_THROWS_WITH(be.gemm_groups({0, 2}, a, {b}, 0.0f, c), Catch::Contains("one start per B"));
  CHECK_THROWS_WITH(be.gemm_groups({1}, a, {b}, 0.0f, c), Catch::Contains("begin at 0"));
  CHECK_THROWS_WITH(be.gemm_groups({0, 3, 3}, a, {b, b, b}, 0.0f, c), Catch::Contains("ascend"));
  CHECK_THROWS_WITH(be.gemm_groups({0, 6}, a, {b, b}, 0.0f, c), Catch::Contains("ascend"));
  CHECK_THROWS_WITH(be.gemm_groups({0}, a, {bad}, 0.0f, c), Catch::Contains("need 3x4"));
  CHECK_THROWS_WITH(be.gemm_groups({0}, a, {b}, 0.0f, be.alloc(5, 4)), Catch::Contains("A's rows"));
  Tensor cb = be.alloc(3, 4);  // C is B itself
  CHECK_THROWS_WITH(be.gemm_groups({0}, be.alloc(3, 3), {cb}, 0.0f, cb),
                    Catch::Contains("overlaps"));
  CHECK_THROWS_AS(be.gemm_groups({}, a, {}, 0.0f, c), crbm::InvalidArgument);
}

TEST_CASE("gemm works on row-range views and leaves the rest alone", "[ops][gemm][views]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const auto big_a = random_values(20 * 9, 11);
  const auto big_b = random_values(9 * 13, 12);
  const auto big_c = random_values(30 * 13, 13);
  Tensor a = make_tensor(be, 20, 9, big_a);
  Tensor b = make_tensor(be, 9, 13, big_b);
  Tensor c = make_tensor(be, 30, 13, big_c);
  // rows 5..11 of A times B into rows 17..23 of C
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, a.rows(5, 7), b, 1.0f, c.rows(17, 7));
  // rows 2..10 of A (as 9 rows x 9) transposed times rows 0..8 of B
  Tensor c2 = be.alloc(9, 13);
  be.gemm(Transpose::kYes, Transpose::kNo, 1.0f, a.rows(2, 9), b, 0.0f, c2);
  const auto got = be.download(c);
  const auto got2 = be.download(c2);
  for (std::int64_t i = 0; i < 30; ++i) {
    for (std::int64_t j = 0; j < 13; ++j) {
      double want = big_c[i * 13 + j];
      if (i >= 17 && i < 24) {
        for (int p = 0; p < 9; ++p) want += double(big_a[(i - 17 + 5) * 9 + p]) * big_b[p * 13 + j];
      }
      CHECK(got[i * 13 + j] == Approx(want).margin(1e-5));
    }
  }
  for (std::int64_t i = 0; i < 9; ++i) {
    for (std::int64_t j = 0; j < 13; ++j) {
      double want = 0;
      for (int p = 0; p < 9; ++p) want += double(big_a[(2 + p) * 9 + i]) * big_b[p * 13 + j];
      CHECK(got2[i * 13 + j] == Approx(want).margin(1e-5));
    }
  }
  // One row (the few-rows path): row 4 of A times B into the middle row of three.
  Tensor c3 = be.alloc(3, 13);
  be.fill(c3, 7.0f);
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, a.rows(4, 1), b, 0.0f, c3.rows(1, 1));
  const auto got3 = be.download(c3);
  for (std::int64_t j = 0; j < 13; ++j) {
    double want = 0;
    for (int p = 0; p < 9; ++p) want += double(big_a[4 * 9 + p]) * big_b[p * 13 + j];
    CHECK(got3[j] == 7.0f);
    CHECK(got3[13 + j] == Approx(want).margin(1e-5));
    CHECK(got3[26 + j] == 7.0f);
  }
}

TEST_CASE("elementwise ops and broadcasts match a double reference", "[ops][elementwise]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t shapes[][2] = {{1, 1}, {3, 7}, {17, 33}, {100, 744}};
  for (const auto& s : shapes) {
    const std::int64_t r = s[0], c = s[1], n = r * c;
    INFO("shape " << r << "x" << c);
    const auto xv = random_values(n, 21, -8, 8);
    const auto yv = random_values(n, 22, -8, 8);
    const auto rowv = random_values(c, 23, -2, 2);
    Tensor x = make_tensor(be, r, c, xv);
    Tensor row = make_tensor(be, 1, c, rowv);

    Tensor y = make_tensor(be, r, c, yv);
    be.axpby(0.5f, x, -2.0f, y);
    auto got = be.download(y);
    for (std::int64_t i = 0; i < n; ++i)
      CHECK(got[i] == Approx(0.5 * xv[i] - 2.0 * yv[i]).margin(1e-5));

    Tensor h = be.alloc(r, c);
    be.hadamard(x, make_tensor(be, r, c, yv), h);
    got = be.download(h);
    for (std::int64_t i = 0; i < n; ++i) CHECK(got[i] == float(xv[i] * yv[i]));

    Tensor sc = make_tensor(be, r, c, xv);
    be.scale(sc, -3.0f);
    got = be.download(sc);
    for (std::int64_t i = 0; i < n; ++i) CHECK(got[i] == -3.0f * xv[i]);

    Tensor ar = make_tensor(be, r, c, xv);
    be.add_row_vector(ar, row, 2.0f);
    got = be.download(ar);
    for (std::int64_t i = 0; i < n; ++i)
      CHECK(got[i] == Approx(xv[i] + 2.0 * rowv[i % c]).margin(1e-5));

    Tensor sg = be.alloc(r, c);
    be.sigmoid(x, sg);
    got = be.download(sg);
    for (std::int64_t i = 0; i < n; ++i)
      CHECK(got[i] == Approx(1 / (1 + std::exp(-double(xv[i])))).margin(1e-6));

    be.bias_sigmoid(x, row, sg);
    got = be.download(sg);
    for (std::int64_t i = 0; i < n; ++i) {
      CHECK(got[i] == Approx(1 / (1 + std::exp(-(double(xv[i]) + rowv[i % c])))).margin(1e-6));
    }

    Tensor f = be.alloc(r, c);
    be.fill(f, 2.5f);
    Tensor cp = be.alloc(r, c);
    be.copy(f, cp);
    got = be.download(cp);
    for (std::int64_t i = 0; i < n; ++i) CHECK(got[i] == 2.5f);
  }
}

TEST_CASE("sigmoid, the samplers and softplus stay finite for extreme inputs",
          "[ops][elementwise]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const float big = std::numeric_limits<float>::max();
  const std::vector<float> xs = {-big,  -1e30f, -1000.0f, -88.0f, -20.0f, 0.0f,
                                 20.0f, 88.0f,  1000.0f,  1e30f,  big};
  const std::int64_t n = static_cast<std::int64_t>(xs.size());
  Tensor x = make_tensor(be, 1, n, xs);
  Tensor zero = be.alloc(1, n), out = be.alloc(1, n), prob = be.alloc(1, n),
         sample = be.alloc(1, n);
  be.fill(zero, 0.0f);
  const auto in_unit_interval = [&](const Tensor& t) {
    for (float v : be.download(t)) {
      CHECK(std::isfinite(v));
      CHECK(v >= 0.0f);
      CHECK(v <= 1.0f);
    }
  };
  be.sigmoid(x, out);
  in_unit_interval(out);
  crbm::Rng rng(5, 0);
  be.bias_sigmoid_bernoulli(x, zero.row(0), prob, sample, rng.next(n));
  in_unit_interval(prob);
  in_unit_interval(sample);
  be.sigmoid_bernoulli(x, prob, sample, rng.next(n));
  in_unit_interval(prob);
  in_unit_interval(sample);
  // softplus(x) = log(1 + e^x): finite wherever x is, and never below max(x, 0).
  be.softplus(x, out);
  const auto sp = be.download(out);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    CHECK(std::isfinite(sp[i]));
    CHECK(sp[i] >= std::max(xs[i], 0.0f));
  }
}

TEST_CASE("reductions match a double reference", "[ops][reduce]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t shapes[][2] = {{1, 1}, {3, 7}, {17, 33}, {100, 744}, {1000, 3}};
  for (const auto& s : shapes) {
    const std::int64_t r = s[0], c = s[1], n = r * c;
    INFO("shape " << r << "x" << c);
    const auto xv = random_values(n, 31, -3, 3);
    const auto yv = random_values(n, 32, -3, 3);
    Tensor x = make_tensor(be, r, c, xv);
    const auto prev = random_values(c, 33);
    Tensor sums = make_tensor(be, 1, c, prev);
    be.column_sums(x, sums, 0.5f, 0.9f);
    const auto got = be.download(sums);
    for (std::int64_t j = 0; j < c; ++j) {
      double want = 0;
      for (std::int64_t i = 0; i < r; ++i) want += xv[i * c + j];
      CHECK(got[j] == Approx(0.5 * want + 0.9 * prev[j]).margin(1e-4));
    }
    Tensor out = be.alloc(1, 1);
    be.sum_squares(x, out);
    double ss = 0, sd = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      ss += double(xv[i]) * xv[i];
      sd += (double(xv[i]) - yv[i]) * (double(xv[i]) - yv[i]);
    }
    CHECK(be.download(out)[0] == Approx(ss).epsilon(1e-5));
    be.squared_distance(x, make_tensor(be, r, c, yv), out);
    CHECK(be.download(out)[0] == Approx(sd).epsilon(1e-5));
  }
}

TEST_CASE("random draws give the Philox reference bits", "[ops][rng]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const crbm::RandomDraw draw{0x1234567890abcdefULL, 7, 1000};
  for (std::int64_t n : {1, 3, 4, 5, 17 * 33, 100 * 600 + 3}) {
    INFO("n = " << n);
    Tensor u = be.alloc(1, n);
    be.uniform(u, draw);
    const auto got = be.download(u);
    Tensor g = be.alloc(1, n);
    be.gaussian(g, 0.5f, 2.0f, draw);
    const auto gauss = be.download(g);
    std::size_t bad_u = 0, bad_g = 0;
    for (std::int64_t j = 0; j < n; ++j) {
      const crbm_philox_block blk =
          crbm_philox_block_at(draw.seed, draw.stream, draw.offset + j / 4);
      if (got[j] != crbm_uniform_from_bits(blk.x[j % 4])) ++bad_u;
      const float z = 2.0f * crbm_gaussian_from_block(blk, static_cast<int>(j % 4));
      if (gauss[j] != 0.5f + z) ++bad_g;
    }
    CHECK(bad_u == 0);
    CHECK(bad_g == 0);
  }
}

TEST_CASE("bernoulli and fused bias-sigmoid-bernoulli sample with the reference uniforms",
          "[ops][rng]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t r = 37, c = 29, n = r * c;
  const crbm::RandomDraw draw{42, 3, 5};
  const auto pv = random_values(n, 41, 0, 1);
  Tensor p = make_tensor(be, r, c, pv);
  Tensor s = be.alloc(r, c);
  be.bernoulli(p, s, draw);
  auto got = be.download(s);
  for (std::int64_t j = 0; j < n; ++j) {
    const auto blk = crbm_philox_block_at(draw.seed, draw.stream, draw.offset + j / 4);
    CHECK(got[j] == (crbm_uniform_from_bits(blk.x[j % 4]) < pv[j] ? 1.0f : 0.0f));
  }
  const auto xv = random_values(n, 42, -4, 4);
  const auto bv = random_values(c, 43, -1, 1);
  Tensor x = make_tensor(be, r, c, xv);
  Tensor bias = make_tensor(be, 1, c, bv);
  Tensor prob = be.alloc(r, c);
  be.bias_sigmoid_bernoulli(x, bias, prob, s, draw);
  const auto probs = be.download(prob);
  got = be.download(s);
  for (std::int64_t j = 0; j < n; ++j) {
    const double want = 1 / (1 + std::exp(-(double(xv[j]) + bv[j % c])));
    CHECK(probs[j] == Approx(want).margin(1e-6));
    const auto blk = crbm_philox_block_at(draw.seed, draw.stream, draw.offset + j / 4);
    CHECK(got[j] == (crbm_uniform_from_bits(blk.x[j % 4]) < probs[j] ? 1.0f : 0.0f));
  }
}

TEST_CASE("gaussian draws have mean 0 and variance 1, and add_gaussian accumulates", "[ops][rng]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t n = 1 << 18;
  Tensor g = be.alloc(1, n);
  be.gaussian(g, 0.0f, 1.0f, {9, 0, 0});
  const auto v = be.download(g);
  double mean = 0, var = 0, tail = 0;
  for (float x : v) mean += x;
  mean /= n;
  for (float x : v) {
    var += (x - mean) * (x - mean);
    tail += std::fabs(x) > 3.0;
  }
  var /= n;
  CHECK(std::fabs(mean) < 0.01);
  CHECK(std::fabs(var - 1.0) < 0.01);
  CHECK(tail / n == Approx(0.0027).margin(0.0006));  // P(|z| > 3)
  be.add_gaussian(g, 0.5f, {9, 1, 0});
  const auto w = be.download(g);
  double dvar = 0;
  for (std::int64_t i = 0; i < n; ++i) dvar += double(w[i] - v[i]) * (w[i] - v[i]);
  CHECK(dvar / n == Approx(0.25).epsilon(0.02));
}

TEST_CASE("gather_rows and gather_history read frames by index", "[ops][gather]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t frames = 23, dim = 7;
  std::vector<float> data(frames * dim);
  for (std::int64_t t = 0; t < frames; ++t)
    for (std::int64_t d = 0; d < dim; ++d) data[t * dim + d] = float(t * 100 + d);
  Tensor dataset = make_tensor(be, frames, dim, data);
  const std::vector<std::int32_t> idx = {3, 22, 5, 17, 3};
  Tensor index = be.alloc(static_cast<std::int64_t>(idx.size()), 1, DType::kI32);
  be.upload(index, idx.data(), idx.size());
  Tensor rows = be.alloc(5, dim);
  be.gather_rows(dataset, index, rows);
  auto got = be.download(rows);
  for (int i = 0; i < 5; ++i)
    for (int d = 0; d < dim; ++d) CHECK(got[i * dim + d] == float(idx[i] * 100 + d));
  const int order = 3;
  Tensor hist = be.alloc(5, order * dim);
  be.gather_history(dataset, index, order, hist);
  got = be.download(hist);
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < order; ++k)
      for (int d = 0; d < dim; ++d)
        CHECK(got[(i * order + k) * dim + d] == float((idx[i] - order + k) * 100 + d));
  // Frames outside the data come back as NaN, never as an out-of-bounds read.
  const std::vector<std::int32_t> bad = {1, 40};
  Tensor bad_index = be.alloc(2, 1, DType::kI32);
  be.upload(bad_index, bad.data(), bad.size());
  Tensor bad_hist = be.alloc(2, order * dim);
  be.gather_history(dataset, bad_index, order, bad_hist);
  got = be.download(bad_hist);
  CHECK(std::isnan(got[0]));                      // frame 1 - 3 < 0
  CHECK(got[2 * dim] == float(0 * 100));          // frame 1 - 3 + 2 = 0 is valid
  CHECK(std::isnan(got[order * dim + 2 * dim]));  // frame 39 >= 23
}

TEST_CASE("gibbs_hidden, the fused Gibbs half-sweep, matches a double reference", "[ops][gibbs]") {
  CRBM_BACKEND_UNDER_TEST(be);
  struct Case {
    std::int64_t rows, f, h;
  };
  // Few rows (the backends' fused paths) and many (the GEMMs); widths off and on the vector size.
  const Case cases[] = {{1, 37, 53}, {3, 37, 53},   {9, 37, 53},
                        {1, 8, 16},  {1, 200, 600}, {2, 60, 600}};
  int seed = 900;
  for (const auto& c : cases) {
    for (int variant = 0; variant < 16; ++variant) {
      const bool hidden_major = variant & 1, gated = variant & 2, in_place = variant & 4,
                 biased = variant & 8;
      INFO("rows " << c.rows << " F " << c.f << " H " << c.h
                   << (hidden_major ? " W H x F" : " W F x H") << (gated ? " gated" : "")
                   << (in_place ? " out = x" : "") << (biased ? " out_bias" : ""));
      const auto xv = random_values(c.rows * c.f, ++seed);
      const auto gv = random_values(c.rows * c.f, ++seed, 0.0f, 2.0f);
      const auto wv = random_values(c.h * c.f, ++seed, -0.3f, 0.3f);
      const auto bv = random_values(c.rows * c.h, ++seed);
      const auto obv = random_values(c.rows * c.f, ++seed);
      Tensor x = make_tensor(be, c.rows, c.f, xv);
      Tensor gate = gated ? make_tensor(be, c.rows, c.f, gv) : Tensor();
      Tensor w = hidden_major ? make_tensor(be, c.h, c.f, wv) : make_tensor(be, c.f, c.h, wv);
      Tensor bias = make_tensor(be, c.rows, c.h, bv);
      Tensor prob = be.alloc(c.rows, c.h), sample = be.alloc(c.rows, c.h);
      Tensor out = in_place ? x : be.alloc(c.rows, c.f);
      Tensor out_bias = biased ? make_tensor(be, c.rows, c.f, obv) : Tensor();
      const auto weight = [&](std::int64_t j, std::int64_t f) {
        return double(hidden_major ? wv[j * c.f + f] : wv[f * c.h + j]);
      };
      const crbm::RandomDraw draw{7, 11, 13};
      std::vector<GemmCall> gemms;
      reset_counters(be);
      record_gemms(be, &gemms);
      be.gibbs_hidden(x, gate, hidden_major ? Transpose::kYes : Transpose::kNo, w, bias, prob,
                      sample, draw, out, out_bias);
      record_gemms(be, nullptr);
      CHECK(counters(be).ops == 1);
      CHECK(counters(be).gemm_flops == std::uint64_t(4 * c.rows * c.h * c.f));
      CHECK(gemms.size() == 2);
      CHECK(counters(be).downloads == 0);
      const auto pg = be.download(prob), sg = be.download(sample), og = be.download(out);
      std::size_t bad_p = 0, bad_s = 0, bad_o = 0;
      for (std::int64_t r = 0; r < c.rows; ++r) {
        for (std::int64_t j = 0; j < c.h; ++j) {
          double in = bv[r * c.h + j];
          for (std::int64_t f = 0; f < c.f; ++f) {
            in += double(xv[r * c.f + f]) * (gated ? gv[r * c.f + f] : 1.0) * weight(j, f);
          }
          const std::int64_t e = r * c.h + j;
          if (!(std::fabs(pg[e] - 1 / (1 + std::exp(-in))) <= 2e-6)) ++bad_p;
          const auto blk = crbm_philox_block_at(draw.seed, draw.stream, draw.offset + e / 4);
          if (sg[e] != (crbm_uniform_from_bits(blk.x[e % 4]) < pg[e] ? 1.0f : 0.0f)) ++bad_s;
        }
        for (std::int64_t f = 0; f < c.f; ++f) {
          double acc = 0, mag = 0;
          for (std::int64_t j = 0; j < c.h; ++j) {
            acc += sg[r * c.h + j] * weight(j, f);
            mag += std::fabs(sg[r * c.h + j] * weight(j, f));
          }
          const double g = gated ? gv[r * c.f + f] : 1.0, ob = biased ? obv[r * c.f + f] : 0.0;
          if (!(std::fabs(og[r * c.f + f] - (acc * g + ob)) <= (4e-6 * mag + 1e-7) * g + 1e-7))
            ++bad_o;
        }
      }
      CHECK(bad_p == 0);
      CHECK(bad_s == 0);
      CHECK(bad_o == 0);
    }
  }
  // Bad shapes and aliasing are refused with the shapes in the message.
  Tensor x = be.alloc(2, 5), w = be.alloc(7, 5), bias = be.alloc(2, 7), prob = be.alloc(2, 7),
         sample = be.alloc(2, 7), out = be.alloc(2, 5);
  CHECK_THROWS_WITH(be.gibbs_hidden(x, Tensor(), Transpose::kNo, w, bias, prob, sample, {}, out),
                    Catch::Contains("7x5") && Catch::Contains("F x H"));
  CHECK_THROWS_WITH(be.gibbs_hidden(x, Tensor(), Transpose::kYes, w, bias, prob, prob, {}, out),
                    Catch::Contains("overlap"));
  CHECK_THROWS_AS(
      be.gibbs_hidden(x, be.alloc(2, 4), Transpose::kYes, w, bias, prob, sample, {}, out),
      crbm::InvalidArgument);
  CHECK_THROWS_AS(
      be.gibbs_hidden(x, Tensor(), Transpose::kYes, w, bias, prob, sample, {}, w.view(2, 5)),
      crbm::InvalidArgument);
  CHECK_THROWS_WITH(
      be.gibbs_hidden(x, Tensor(), Transpose::kYes, w, bias, prob, sample, {}, out, out),
      Catch::Contains("out_bias"));
  Tensor two = be.alloc(3, 5);
  CHECK_THROWS_WITH(be.gibbs_hidden(two.rows(0, 2), Tensor(), Transpose::kYes, w, bias, prob,
                                    sample, {}, two.rows(1, 2)),
                    Catch::Contains("x itself"));
}

TEST_CASE("gibbs_hidden with steps repeats the sweep in place, on the draws of successive steps",
          "[ops][gibbs]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t f = 37, h = 53;
  int seed = 950;
  for (std::int64_t rows : {1, 3, 9}) {  // the fused chain kernel (OpenCL, <= 4 rows) and the GEMMs
    for (int variant = 0; variant < 8; ++variant) {
      const bool hidden_major = variant & 1, gated = variant & 2, biased = variant & 4;
      INFO(rows << " rows" << (hidden_major ? ", W H x F" : ", W F x H") << (gated ? ", gated" : "")
                << (biased ? ", out_bias" : ""));
      const auto xv = random_values(rows * f, ++seed);
      const auto gv = random_values(rows * f, ++seed, 0.0f, 1.5f);
      const auto wv = random_values(h * f, ++seed, -0.3f, 0.3f);
      const auto bv = random_values(rows * h, ++seed);
      const auto obv = random_values(rows * f, ++seed);
      Tensor gate = gated ? make_tensor(be, rows, f, gv) : Tensor();
      Tensor w = hidden_major ? make_tensor(be, h, f, wv) : make_tensor(be, f, h, wv);
      Tensor bias = make_tensor(be, rows, h, bv);
      Tensor out_bias = biased ? make_tensor(be, rows, f, obv) : Tensor();
      const Transpose t = hidden_major ? Transpose::kYes : Transpose::kNo;
      // Three steps in one op, and three ops of one step on the draws crbm::Rng hands out.
      Tensor chain = make_tensor(be, rows, f, xv), prob = be.alloc(rows, h),
             sample = be.alloc(rows, h);
      crbm::Rng rng(4, 8);
      reset_counters(be);
      be.gibbs_hidden(chain, gate, t, w, bias, prob, sample, rng.next_run(rows * h, 3), chain,
                      out_bias, 3);
      CHECK(counters(be).ops == 1);
      CHECK(counters(be).gemm_flops == std::uint64_t(3 * 4 * rows * h * f));
      Tensor steps = make_tensor(be, rows, f, xv), prob1 = be.alloc(rows, h),
             sample1 = be.alloc(rows, h);
      crbm::Rng rng1(4, 8);
      for (int s = 0; s < 3; ++s) {
        be.gibbs_hidden(steps, gate, t, w, bias, prob1, sample1, rng1.next(rows * h), steps,
                        out_bias);
      }
      CHECK(rng.offset() == rng1.offset());
      const auto cv = be.download(chain), sv = be.download(steps);
      const auto cp = be.download(prob), sp = be.download(prob1);
      const auto cs = be.download(sample), ss = be.download(sample1);
      for (std::size_t i = 0; i < cv.size(); ++i) CHECK(cv[i] == Approx(sv[i]).margin(1e-5));
      for (std::size_t i = 0; i < cp.size(); ++i) {
        CHECK(cp[i] == Approx(sp[i]).margin(1e-6));
        CHECK(cs[i] == ss[i]);
      }
    }
  }
  Tensor x = be.alloc(2, 5), w = be.alloc(7, 5), bias = be.alloc(2, 7), prob = be.alloc(2, 7),
         sample = be.alloc(2, 7), out = be.alloc(2, 5);
  CHECK_THROWS_WITH(
      be.gibbs_hidden(x, Tensor(), Transpose::kYes, w, bias, prob, sample, {}, out, Tensor(), 2),
      Catch::Contains("out must be x"));
  CHECK_THROWS_WITH(
      be.gibbs_hidden(x, Tensor(), Transpose::kYes, w, bias, prob, sample, {}, x, Tensor(), 0),
      Catch::Contains("steps must be >= 1"));
}

TEST_CASE("queued ops never wait for or copy from the device", "[ops][counters]") {
  CRBM_BACKEND_UNDER_TEST(be);
  Tensor a = make_tensor(be, 50, 40, random_values(2000, 51));
  Tensor b = make_tensor(be, 40, 30, random_values(1200, 52));
  Tensor c = be.alloc(50, 30);
  Tensor bias = make_tensor(be, 1, 30, random_values(30, 53));
  Tensor out = be.alloc(1, 1);
  reset_counters(be);
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, a, b, 0.0f, c);
  be.bias_sigmoid_bernoulli(c, bias, c, c, {1, 2, 3});
  be.column_sums(c, bias);
  be.sum_squares(c, out);
  be.add_gaussian(c, 0.1f, {1, 2, 4});
  CHECK(counters(be).downloads == 0);
  CHECK(counters(be).waits == 0);
  CHECK(counters(be).uploads == 0);
  CHECK(counters(be).ops == 5);
  CHECK(counters(be).launches >= 5);
  be.synchronize();
  CHECK(counters(be).waits == 1);
}

TEST_CASE("ops refuse bad shapes, types and foreign tensors with the shapes in the message",
          "[ops][errors]") {
  CRBM_BACKEND_UNDER_TEST(be);
  Tensor a = be.alloc(3, 4), b = be.alloc(5, 6), c = be.alloc(3, 6);
  CHECK_THROWS_WITH(be.gemm(Transpose::kNo, Transpose::kNo, 1, a, b, 0, c),
                    Catch::Contains("3x4") && Catch::Contains("5x6"));
  CHECK_THROWS_AS(be.gemm(Transpose::kNo, Transpose::kNo, 1, a, b, 0, c), crbm::InvalidArgument);
  CHECK_THROWS_AS(be.hadamard(a, b, a), crbm::InvalidArgument);
  CHECK_THROWS_AS(be.add_row_vector(a, be.alloc(1, 5)), crbm::InvalidArgument);
  CHECK_THROWS_AS(be.column_sums(a, be.alloc(2, 4)), crbm::InvalidArgument);
  CHECK_THROWS_AS(be.upload(a, std::vector<float>(5).data(), 5), crbm::InvalidArgument);
  Tensor idx = be.alloc(3, 1, DType::kI32);
  CHECK_THROWS_WITH(be.sigmoid(idx, idx), Catch::Contains("f32"));
  CHECK_THROWS_AS(be.gather_history(a, idx, 0, be.alloc(3, 4)), crbm::InvalidArgument);
  CHECK_THROWS_AS(a.rows(2, 5), crbm::InvalidArgument);
  // A tensor of another backend instance (even of the same kind) is refused.
  auto other = crbm::create_backend("cpu");
  Tensor foreign = other->alloc(3, 4);
  CHECK_THROWS_WITH(be.axpby(1, foreign, 1, a), Catch::Contains("another backend"));
  CHECK_THROWS_AS(be.copy(foreign, a), crbm::InvalidArgument);
}

TEST_CASE("row_outer and row_contract match a double reference", "[ops][elementwise]") {
  CRBM_BACKEND_UNDER_TEST(be);
  for (const auto& [r, n, m] :
       {std::array<std::int64_t, 3>{1, 1, 1}, {3, 7, 2}, {17, 33, 7}, {100, 66, 7}}) {
    INFO(r << "x" << n << " (x) " << r << "x" << m);
    const auto av = random_values(static_cast<std::size_t>(r * n), 91),
               bv = random_values(static_cast<std::size_t>(r * m), 92);
    const auto tv = random_values(static_cast<std::size_t>(r * n * m), 93);
    Tensor a = make_tensor(be, r, n, av), b = make_tensor(be, r, m, bv),
           t = make_tensor(be, r, n * m, tv);
    Tensor outer = be.alloc(r, n * m), contracted = be.alloc(r, n);
    be.row_outer(a, b, outer);
    be.row_contract(t, b, contracted);
    const auto o = be.download(outer), c = be.download(contracted);
    for (std::int64_t row = 0; row < r; ++row) {
      for (std::int64_t i = 0; i < n; ++i) {
        double want = 0;
        for (std::int64_t k = 0; k < m; ++k) {
          const std::size_t e = static_cast<std::size_t>(row * n * m + i * m + k);
          CHECK(o[e] == Approx(double(av[static_cast<std::size_t>(row * n + i)]) *
                               bv[static_cast<std::size_t>(row * m + k)])
                            .margin(1e-7));
          want += double(tv[e]) * bv[static_cast<std::size_t>(row * m + k)];
        }
        CHECK(c[static_cast<std::size_t>(row * n + i)] == Approx(want).margin(1e-6 * double(m)));
      }
    }
  }
  Tensor a = be.alloc(3, 4), b = be.alloc(3, 2);
  CHECK_THROWS_WITH(be.row_outer(a, b, be.alloc(3, 9)),
                    Catch::Contains("R x (n * m)") && Catch::Contains("3x9"));
  CHECK_THROWS_AS(be.row_contract(be.alloc(3, 8), b, be.alloc(2, 4)), crbm::InvalidArgument);
}

TEST_CASE("transpose copies every element to its mirrored place, views included",
          "[ops][elementwise]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t shapes[][2] = {{1, 1}, {1, 9}, {9, 1}, {3, 7}, {17, 33}, {600, 200}};
  for (const auto& s : shapes) {
    const std::int64_t r = s[0], c = s[1];
    INFO("shape " << r << "x" << c);
    // A view: rows [1, r + 1) of a taller tensor, so that the op reads from an offset.
    const auto av = random_values((r + 2) * c, 91);
    Tensor whole = make_tensor(be, r + 2, c, av);
    Tensor a = whole.rows(1, r);
    Tensor out = make_tensor(be, c + 1, r, random_values((c + 1) * r, 92));
    const auto before = be.download(out);
    be.transpose(a, out.rows(0, c));
    const auto got = be.download(out);
    for (std::int64_t j = 0; j < c; ++j)
      for (std::int64_t i = 0; i < r; ++i) CHECK(got[j * r + i] == av[(i + 1) * c + j]);
    for (std::int64_t k = c * r; k < (c + 1) * r; ++k) CHECK(got[k] == before[k]);  // untouched
  }
  Tensor a = be.alloc(3, 4), wrong = be.alloc(3, 4), square = be.alloc(4, 4);
  CHECK_THROWS_AS(be.transpose(a, wrong), crbm::InvalidArgument);
  CHECK_THROWS_AS(be.transpose(square, square), crbm::InvalidArgument);
  CHECK_THROWS_WITH(be.transpose(a, wrong), Catch::Contains("out must be 4x3"));
}

TEST_CASE("softplus, momentum_update, sigmoid_bernoulli and shift_history match references",
          "[ops][elementwise]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const std::int64_t r = 17, c = 33, n = r * c;
  const auto xv = random_values(n, 81, -30, 30);
  Tensor x = make_tensor(be, r, c, xv);
  Tensor sp = be.alloc(r, c);
  be.softplus(x, sp);
  auto got = be.download(sp);
  for (std::int64_t i = 0; i < n; ++i) {
    CHECK(got[i] == Approx(std::log1p(std::exp(double(xv[i])))).epsilon(1e-6).margin(1e-7));
  }
  const std::vector<float> big = {-1e30f, 1e30f, 100.0f};
  Tensor xb = make_tensor(be, 1, 3, big), ob = be.alloc(1, 3);
  be.softplus(xb, ob);
  got = be.download(ob);
  CHECK(got[0] == 0.0f);
  CHECK(got[1] == 1e30f);
  CHECK(got[2] == 100.0f);

  const auto wv = random_values(n, 82), gv = random_values(n, 83), iv = random_values(n, 84);
  Tensor w = make_tensor(be, r, c, wv), g = make_tensor(be, r, c, gv),
         inc = make_tensor(be, r, c, iv);
  be.momentum_update(w, g, inc, 0.01f, 0.9f, 2e-4f);
  const auto w2 = be.download(w), inc2 = be.download(inc);
  for (std::int64_t i = 0; i < n; ++i) {
    const double step = 0.9 * iv[i] + 0.01 * (gv[i] - 2e-4 * wv[i]);
    CHECK(inc2[i] == Approx(step).margin(1e-7));
    CHECK(w2[i] == Approx(wv[i] + step).margin(1e-7));
  }

  const crbm::RandomDraw draw{77, 1, 2};
  Tensor prob = be.alloc(r, c), sample = be.alloc(r, c);
  be.sigmoid_bernoulli(x, prob, sample, draw);
  const auto p = be.download(prob), s = be.download(sample);
  for (std::int64_t j = 0; j < n; ++j) {
    CHECK(p[j] == Approx(1 / (1 + std::exp(-double(xv[j])))).margin(1e-6));
    const auto blk = crbm_philox_block_at(draw.seed, draw.stream, draw.offset + j / 4);
    CHECK(s[j] == (crbm_uniform_from_bits(blk.x[j % 4]) < p[j] ? 1.0f : 0.0f));
  }

  const std::int64_t frames = 4, dim = 5;
  const auto pv = random_values(3 * frames * dim, 85), fv = random_values(3 * dim, 86);
  Tensor past = make_tensor(be, 3, frames * dim, pv), frame = make_tensor(be, 3, dim, fv);
  Tensor shifted = be.alloc(3, frames * dim);
  be.shift_history(past, frame, shifted);
  got = be.download(shifted);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < frames * dim; ++k) {
      const float want = k < (frames - 1) * dim ? pv[i * frames * dim + k + dim]
                                                : fv[i * dim + k - (frames - 1) * dim];
      CHECK(got[i * frames * dim + k] == want);
    }
  }
  CHECK_THROWS_AS(be.shift_history(past, frame, past), crbm::InvalidArgument);
}
