// Models against the double-precision reference (tests/model_reference.hpp), on every backend:
// finite differences of the free energy, CD-k statistics given the same random draws, parameter
// counts, bad hyperparameters, no host round trips.
#include <cmath>
#include <memory>

#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/training.hpp"
#include "harness.hpp"
#include "model_reference.hpp"
#include "philox.h"

using namespace crbm;
using crbm::test::make_tensor;
using crbm::test::Mat;
using crbm::test::random_values;
using crbm::test::RefModel;
using crbm::test::Vec;

namespace {

// kB rows: at least the FCRBM's kTransposedRows (16), so that its products through stored
// transposes are checked as well as the direct ones (5 rows and fewer).
constexpr std::int64_t kD = 3, kH = 4, kL = 2, kB = 20;
constexpr int kOrder = 2;

std::unique_ptr<Model> tiny_model(Backend& be, const std::string& kind, FactorSharing sharing) {
  if (kind == "fcrbm" || kind == "factored-crbm" || kind == "fcrbm-linear") {
    FcrbmConfig c;
    c.visible = kD;
    c.hidden = kH;
    c.order = kOrder;
    c.labels = kind == "factored-crbm" ? 0 : kL;
    c.linear_autoregression = kind == "fcrbm-linear";  // the unfactored A beside the factored path
    c.style_features = 2;
    c.factors = {3, 3, 3};
    c.sharing = sharing;
    return std::make_unique<FactoredConditionalRbm>(be, c);
  }
  CrbmConfig c;
  c.visible = kD;
  c.hidden = kH;
  c.order = kOrder;
  c.visible_type = kind == "crbm-binary" ? VisibleType::kBinary : VisibleType::kGaussian;
  c.labels = kind == "style-crbm" || kind == "gated-crbm" ? kL : 0;
  c.gated = kind == "gated-crbm";
  return std::make_unique<ConditionalRbm>(be, c);
}

// Parameters of magnitude ~0.5, so every term matters (the 0.01 init would hide errors).
void randomize(Model& m, std::uint32_t seed) {
  for (auto& p : m.parameters()) {
    m.backend().upload(p.value, random_values(p.value.size(), seed++, -0.6f, 0.6f).data(),
                       p.value.size());
  }
}

struct HostBatch {
  std::vector<float> v, past, y;
  Vec row(const std::vector<float>& x, std::int64_t i, std::int64_t w) const {
    return Vec(x.begin() + i * w, x.begin() + (i + 1) * w);
  }
};

HostBatch host_batch(bool binary, std::uint32_t seed) {
  HostBatch b;
  b.v = random_values(kB * kD, seed, binary ? 0.0f : -1.5f, binary ? 1.0f : 1.5f);
  b.past = random_values(kB * kOrder * kD, seed + 1, -1.5f, 1.5f);
  b.y = random_values(kB * kL, seed + 2, 0.0f, 1.0f);  // mixture-like style weights
  return b;
}

Batch device_batch(Backend& be, const Model& m, const HostBatch& hb) {
  Batch b;
  b.visible = make_tensor(be, kB, kD, hb.v);
  b.past = make_tensor(be, kB, kOrder * kD, hb.past);
  if (m.label_dim() > 0) b.labels = make_tensor(be, kB, kL, hb.y);
  return b;
}

void check_gradients(Model& m, const std::map<std::string, Vec>& want, double tol) {
  for (auto& p : m.parameters()) {
    INFO("parameter " << p.name << (p.shared_as.empty() ? "" : " (" + p.shared_as + ")"));
    const auto got = m.backend().download(p.gradient);
    const Vec& w = want.at(p.name);
    REQUIRE(got.size() == w.size());
    double worst = 0;
    for (std::size_t i = 0; i < w.size(); ++i) worst = std::max(worst, std::fabs(got[i] - w[i]));
    INFO("worst difference " << worst);
    CHECK(worst <= tol);
  }
}

const std::vector<std::pair<std::string, FactorSharing>> kVariants = {
    {"crbm", FactorSharing::kNone},
    {"crbm-binary", FactorSharing::kNone},
    {"style-crbm", FactorSharing::kNone},
    {"gated-crbm", FactorSharing::kNone},
    {"factored-crbm", FactorSharing::kStyle},
    {"fcrbm", FactorSharing::kNone},
    {"fcrbm", FactorSharing::kStyle},
    {"fcrbm", FactorSharing::kStylePast},
    {"fcrbm", FactorSharing::kStylePastVisible},
    {"fcrbm", FactorSharing::kFull},
    {"fcrbm-linear", FactorSharing::kStyle},
};

std::string variant_name(const std::pair<std::string, FactorSharing>& v) {
  return v.first == "fcrbm" ? "fcrbm/" + std::string(sharing_name(v.second)) : v.first;
}

// Bernoulli samples of prob (rows x kH) with the backends' draw: element (i, j) is i * kH + j.
std::vector<Vec> sample_with(const std::vector<Vec>& prob, RandomDraw d) {
  std::vector<Vec> s = prob;
  for (std::size_t i = 0; i < prob.size(); ++i) {
    for (std::int64_t j = 0; j < kH; ++j) {
      const std::int64_t e = static_cast<std::int64_t>(i) * kH + j;
      const auto blk = crbm_philox_block_at(d.seed, d.stream, d.offset + e / 4);
      s[i][j] = crbm_uniform_from_bits(blk.x[e % 4]) < prob[i][j] ? 1.0 : 0.0;
    }
  }
  return s;
}

}  // namespace

TEST_CASE("data statistics equal minus the free energy's derivative (finite differences)",
          "[models][gradients]") {
  CRBM_BACKEND_UNDER_TEST(be);
  for (const auto& variant : kVariants) {
    INFO("model " << variant_name(variant));
    auto model = tiny_model(be, variant.first, variant.second);
    randomize(*model, 100);
    const HostBatch hb = host_batch(model->visible_type() == VisibleType::kBinary, 7);
    const Batch batch = device_batch(be, *model, hb);
    Tensor ph = be.alloc(kB, kH);
    model->condition(batch);
    model->up(batch.visible, ph, Tensor(), RandomDraw{});
    model->statistics(batch.visible, ph, 1.0f / kB, false);
    const RefModel ref = test::reference_of(*model);
    const auto want = ref.minus_gradient([&](const RefModel& r) {
      double f = 0;
      for (std::int64_t i = 0; i < kB; ++i) {
        f += r.free_energy(hb.row(hb.v, i, kD), hb.row(hb.past, i, kOrder * kD),
                           hb.row(hb.y, i, kL));
      }
      return f / kB;
    });
    check_gradients(*model, want, 2e-5);
    // The free energy itself.
    Tensor fe = be.alloc(kB, 1);
    model->free_energy(batch.visible, fe);
    const auto got = be.download(fe);
    for (std::int64_t i = 0; i < kB; ++i) {
      CHECK(got[i] == Approx(ref.free_energy(hb.row(hb.v, i, kD), hb.row(hb.past, i, kOrder * kD),
                                             hb.row(hb.y, i, kL)))
                          .margin(1e-4));
    }
  }
}

TEST_CASE("CD-k statistics match the reference given the same random draws", "[models][cd]") {
  CRBM_BACKEND_UNDER_TEST(be);
  for (const auto& variant : kVariants) {
    for (int k : {1, 3}) {
      // The negative chain from the positive hiddens (the releases'), or from its own start
      // (TrainingConfig::chain_start: each row's previous frame in training).
      for (bool own_start : {false, true}) {
        // grouped: the rows in 3 (or 7) runs of equal labels (Batch::label_groups) and the
        // FCRBM's chain forced onto the groups' collapsed weights; with 7 groups of these sizes
        // (more than L F / (F - L) = 6) each group's G is mixed from the labels' own.
        for (const auto& shape :
             {std::pair<std::int64_t, int>{5, 0}, {kB, 0}, {5, 3}, {kB, 3}, {kB, 7}}) {
          // Named copies, not a structured binding: C++17 lambdas may not capture one (clang).
          const std::int64_t rows = shape.first;
          const int group_count = shape.second;
          const bool grouped = group_count > 0;
          auto model = tiny_model(be, variant.first, variant.second);
          auto* fcrbm = dynamic_cast<FactoredConditionalRbm*>(model.get());
          if (grouped && !(fcrbm && model->label_dim() > 0)) continue;
          INFO("model " << variant_name(variant) << ", CD-" << k << ", " << rows << " rows"
                        << (own_start ? ", chain from its own start" : "")
                        << (grouped ? ", collapsed per label group" : "") << ", " << group_count
                        << " groups");
          randomize(*model, 300);
          HostBatch hb = host_batch(model->visible_type() == VisibleType::kBinary, 11);
          std::vector<std::int64_t> groups;
          if (grouped) {
            const float group_labels[7][kL] = {{1.0f, 0.0f}, {0.0f, 1.0f}, {0.25f, 0.75f},
                                               {0.5f, 0.5f}, {0.9f, 0.1f}, {0.6f, 0.4f},
                                               {0.1f, 0.95f}};
            for (std::int64_t i = 0; i < rows; ++i) {
              const std::int64_t g = i * group_count / rows;
              if (groups.empty() || (i - 1) * group_count / rows != g) groups.push_back(i);
              for (std::int64_t j = 0; j < kL; ++j) hb.y[i * kL + j] = group_labels[g][j];
            }
            fcrbm->set_chain_path(ChainPath::kCollapsed);
          }
          Batch batch = device_batch(be, *model, hb);
          batch.visible = batch.visible.rows(0, rows);
          batch.past = batch.past.rows(0, rows);
          if (!batch.labels.empty()) batch.labels = batch.labels.rows(0, rows);
          batch.label_groups = groups;
          const HostBatch starts = host_batch(model->visible_type() == VisibleType::kBinary, 41);
          CdWorkspace ws(be, *model, rows);
          Rng rng(5, 3);
          contrastive_divergence(
              *model, batch, k, rng, ws,
              own_start ? make_tensor(be, kB, kD, starts.v).rows(0, rows) : Tensor());
          // The reference CD-k, row by row, sampling with the same Philox draws.
          const RefModel ref = test::reference_of(*model);
          Rng rr(5, 3);
          const auto sample = sample_with;
          std::vector<Vec> v(rows), past(rows), y(rows), ph(rows);
          for (std::int64_t i = 0; i < rows; ++i) {
            v[i] = hb.row(hb.v, i, kD);
            past[i] = hb.row(hb.past, i, kOrder * kD);
            y[i] = hb.row(hb.y, i, kL);
            ph[i] = ref.up(v[i], past[i], y[i]);
          }
          const auto hs = sample(ph, rr.next(rows * kH));
          const std::vector<Vec> h_pos = model->positive_phase_uses_samples() ? hs : ph;
          std::vector<Vec> h = hs, vn(rows), phn(rows);
          if (own_start) {
            std::vector<Vec> ps(rows);
            for (std::int64_t i = 0; i < rows; ++i)
              ps[i] = ref.up(starts.row(starts.v, i, kD), past[i], y[i]);
            h = sample(ps, rr.next(rows * kH));
          }
          double err = 0;
          for (int step = 1; step <= k; ++step) {
            for (std::int64_t i = 0; i < rows; ++i) {
              vn[i] = ref.down(h[i], past[i], y[i]);
              phn[i] = ref.up(vn[i], past[i], y[i]);
              if (step == 1)
                for (std::int64_t d = 0; d < kD; ++d)
                  err += (v[i][d] - vn[i][d]) * (v[i][d] - vn[i][d]);
            }
            if (step < k) h = sample(phn, rr.next(rows * kH));
          }
          const auto want = ref.minus_gradient([&](const RefModel& r) {
            double e = 0;
            for (std::int64_t i = 0; i < rows; ++i) {
              e += r.energy(v[i], h_pos[i], past[i], y[i]) - r.energy(vn[i], phn[i], past[i], y[i]);
            }
            return e / static_cast<double>(rows);
          });
          check_gradients(*model, want, 2e-5);
          CHECK(be.download(ws.error_sum)[0] == Approx(err).epsilon(1e-5));
          if (fcrbm) {
            CHECK(fcrbm->collapsed_by_group() == grouped);
            CHECK(fcrbm->mixed_by_label() == (group_count == 7));
          }
        }
      }
    }
  }
}

TEST_CASE("Gibbs chains of generation match the reference given the same random draws",
          "[models][gibbs]") {
  CRBM_BACKEND_UNDER_TEST(be);
  for (const auto& variant : kVariants) {
    // One row: a single generated stream (the FCRBM's collapsed weights from 3 steps on, its
    // cost rule at these sizes); 5 and kB rows: the factored steps, kB through the stored
    // transposes. 1 step stays factored everywhere.
    for (std::int64_t rows : {std::int64_t{1}, std::int64_t{5}, kB}) {
      for (int steps : {1, 3}) {
        INFO("model " << variant_name(variant) << ", " << rows << " rows, " << steps << " steps");
        auto model = tiny_model(be, variant.first, variant.second);
        randomize(*model, 500);
        const HostBatch hb = host_batch(model->visible_type() == VisibleType::kBinary, 13);
        Batch batch = device_batch(be, *model, hb);
        batch.visible = batch.visible.rows(0, rows);
        batch.past = batch.past.rows(0, rows);
        if (!batch.labels.empty()) batch.labels = batch.labels.rows(0, rows);
        Tensor v = be.alloc(rows, kD), prob = be.alloc(rows, kH), sample = be.alloc(rows, kH);
        be.copy(batch.visible, v);
        model->condition(batch);
        Rng rng(9, 4);
        model->gibbs_chain(v, prob, sample, steps, rng);
        const RefModel ref = test::reference_of(*model);
        Rng rr(9, 4);
        std::vector<Vec> vr(rows), past(rows), y(rows), ph(rows), hs;
        for (std::int64_t i = 0; i < rows; ++i) {
          vr[i] = hb.row(hb.v, i, kD);
          past[i] = hb.row(hb.past, i, kOrder * kD);
          y[i] = hb.row(hb.y, i, kL);
        }
        for (int s = 0; s < steps; ++s) {
          for (std::int64_t i = 0; i < rows; ++i) ph[i] = ref.up(vr[i], past[i], y[i]);
          hs = sample_with(ph, rr.next(rows * kH));
          for (std::int64_t i = 0; i < rows; ++i) vr[i] = ref.down(hs[i], past[i], y[i]);
        }
        const auto got_v = be.download(v), got_p = be.download(prob), got_s = be.download(sample);
        for (std::int64_t i = 0; i < rows; ++i) {
          for (std::int64_t j = 0; j < kH; ++j) {
            CHECK(got_p[i * kH + j] == Approx(ph[i][j]).margin(1e-5));
            CHECK(got_s[i * kH + j] == hs[i][j]);
          }
          for (std::int64_t d = 0; d < kD; ++d)
            CHECK(got_v[i * kD + d] == Approx(vr[i][d]).margin(1e-5));
        }
      }
    }
  }
}

TEST_CASE("the autoregressive part of a prediction is the reference's mean with the hiddens off",
          "[models][predict]") {
  CRBM_BACKEND_UNDER_TEST(be);
  // One sequence of 9 frames with per-frame mixture labels; frames kOrder.. have a history.
  const std::int64_t rows = 9;
  HostSequence seq;
  seq.rows = rows;
  seq.dim = kD;
  seq.frames = random_values(rows * kD, 71, -1.5f, 1.5f);
  seq.label_dim = kL;
  seq.labels = random_values(rows * kL, 72, 0.0f, 1.0f);
  const std::vector<std::int32_t> frames = {kOrder, 5, 8, 6};
  for (const auto& variant : kVariants) {
    INFO("model " << variant_name(variant));
    auto model = tiny_model(be, variant.first, variant.second);
    randomize(*model, 900);
    HostSequence s = seq;
    if (model->label_dim() == 0) {
      s.labels.clear();
      s.label_dim = 0;
    }
    const SequenceData data = upload_sequences(be, {s});
    Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), kD);
    if (model->visible_type() == VisibleType::kBinary) {
      CHECK_THROWS_WITH(predict_autoregressive_part(*model, data, frames, out),
                        Catch::Contains("Gaussian visibles"));
      continue;
    }
    predict_autoregressive_part(*model, data, frames, out);
    const auto got = be.download(out);
    const RefModel ref = test::reference_of(*model);
    const Vec hidden_off(kH, 0.0);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::int64_t t = frames[i];
      const Vec past(seq.frames.begin() + (t - kOrder) * kD, seq.frames.begin() + t * kD);
      const Vec y(seq.labels.begin() + t * kL, seq.labels.begin() + (t + 1) * kL);
      const Vec want = ref.down(hidden_off, past, y);
      for (std::int64_t d = 0; d < kD; ++d) CHECK(got[i * kD + d] == Approx(want[d]).margin(1e-5));
    }
    // A frame without its history and an output of the wrong shape are refused.
    CHECK_THROWS_WITH(predict_autoregressive_part(*model, data, {1}, out.rows(0, 1)),
                      Catch::Contains("history"));
    CHECK_THROWS_WITH(predict_autoregressive_part(*model, data, frames, out.rows(0, 1)),
                      Catch::Contains("out must be"));
  }
}

TEST_CASE("parameter counts of every sharing variant", "[models][params]") {
  CRBM_BACKEND_UNDER_TEST(be);
  // Reference size: D=60, n=12, H=600, F=200 each, Z=100, L=7.
  FcrbmConfig c;
  c.visible = 60;
  c.labels = 7;
  const std::int64_t d = 60, h = 600, nd = 720, f = 200, z = 100, l = 7;
  const std::int64_t biases = d + h, r = l * z;
  struct Want {
    FactorSharing s;
    std::int64_t count;
    std::size_t tensors;
  };
  const Want wants[] = {
      {FactorSharing::kNone, (d + h + z) * f + (d + nd + z) * f + (nd + z + h) * f + r + biases,
       12},
      {FactorSharing::kStyle, (d + h + z) * f + (d + nd) * f + (nd + h) * f + r + biases, 10},
      {FactorSharing::kStylePast, (d + h + z) * f + (d + nd) * f + h * f + r + biases, 9},
      {FactorSharing::kStylePastVisible, (d + h + z) * f + nd * f + h * f + r + biases, 8},
      {FactorSharing::kFull, (d + h + z) * f + nd * f + r + biases, 7},
  };
  for (const auto& w : wants) {
    c.sharing = w.s;
    FactoredConditionalRbm m(be, c);
    INFO(sharing_name(w.s));
    CHECK(m.parameter_count() == w.count);
    CHECK(m.parameters().size() == w.tensors);
  }
  CrbmConfig cc;
  cc.visible = 49;
  ConditionalRbm crbm_model(be, cc);  // the MIT demo: D=49, n=3, H=150
  CHECK(crbm_model.parameter_count() == 49 * 150 + 147 * 49 + 147 * 150 + 49 + 150);
  // Style as effective biases adds L x (D + H); the gated CRBM's W is (D L) x H.
  cc.labels = 7;
  ConditionalRbm style_model(be, cc);
  CHECK(style_model.type() == "style-crbm");
  CHECK(style_model.parameter_count() == crbm_model.parameter_count() + 7 * (49 + 150));
  cc.gated = true;
  ConditionalRbm gated_model(be, cc);
  CHECK(gated_model.type() == "gated-crbm");
  CHECK(gated_model.parameter_count() == style_model.parameter_count() + 6 * 49 * 150);
  // The factored CRBM: the FCRBM without labels has R as a 1 x Z row.
  c.labels = 0;
  c.sharing = FactorSharing::kStyle;
  FactoredConditionalRbm factored(be, c);
  CHECK(factored.type() == "factored-crbm");
  CHECK(factored.label_dim() == 0);
  CHECK(factored.parameter_count() == (d + h + z) * f + (d + nd) * f + (nd + h) * f + z + biases);
  // The unfactored autoregressive term adds A, n D x D.
  c.labels = 7;
  c.linear_autoregression = true;
  FactoredConditionalRbm linear(be, c);
  CHECK(linear.parameter_count() ==
        (d + h + z) * f + (d + nd) * f + (nd + h) * f + r + biases + nd * d);
  CHECK(linear.parameter("A").value.rows() == nd);
  CHECK(linear.hyperparameters().at("linear_autoregression") == "1");
}

TEST_CASE("the gated CRBM refuses three-way tensors above its memory limit", "[models][errors]") {
  CRBM_BACKEND_UNDER_TEST(be);
  CrbmConfig c;
  c.visible = 60;
  c.hidden = 600;
  c.labels = 7;
  c.gated = true;
  CHECK_NOTHROW(ConditionalRbm(be, c));  // 60 x 600 x 7 floats: 0.96 MiB
  c.hidden = 2000;
  c.labels = 1000;  // 60 x 2000 x 1000 floats: 457 MiB
  CHECK_THROWS_WITH(ConditionalRbm(be, c),
                    Catch::Contains("60 x 2000 x 1000") && Catch::Contains("457 MiB") &&
                        Catch::Contains("limit of 256 MiB") && Catch::Contains("FCRBM"));
  c.max_gated_weight_bytes = std::int64_t(400) << 20;  // the limit is the caller's to set
  CHECK_THROWS_WITH(ConditionalRbm(be, c), Catch::Contains("limit of 400 MiB"));
  c.labels = 0;
  CHECK_THROWS_WITH(ConditionalRbm(be, c), Catch::Contains("needs labels"));
}

TEST_CASE("bad hyperparameters are refused with a clear message", "[models][errors]") {
  CRBM_BACKEND_UNDER_TEST(be);
  CrbmConfig c;
  c.visible = 10;
  c.hidden = 0;
  CHECK_THROWS_WITH(ConditionalRbm(be, c), Catch::Contains("hidden units must be >= 1"));
  c.hidden = 5;
  c.order = 0;
  CHECK_THROWS_WITH(ConditionalRbm(be, c), Catch::Contains("order"));
  c.order = 2;
  c.learning_rate = std::nanf("");
  CHECK_THROWS_AS(ConditionalRbm(be, c), InvalidArgument);
  FcrbmConfig f;
  f.visible = 10;
  f.labels = -1;
  CHECK_THROWS_WITH(FactoredConditionalRbm(be, f), Catch::Contains("label count"));
  f.labels = 3;
  f.factors = {200, 100, 200};
  CHECK_THROWS_WITH(FactoredConditionalRbm(be, f), Catch::Contains("equal factor counts"));
  f.sharing = FactorSharing::kNone;
  f.slow_rate = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(FactoredConditionalRbm(be, f), InvalidArgument);
  CHECK_THROWS_WITH(parse_sharing("most"), Catch::Contains("none, style, style-past"));
  // A label count mismatch between model and data.
  f = FcrbmConfig{};
  f.visible = 3;
  f.labels = 2;
  f.hidden = 4;
  f.order = 2;
  FactoredConditionalRbm m(be, f);
  HostSequence s;
  s.rows = 10;
  s.dim = 3;
  s.frames = random_values(30, 1);
  s.label_dim = 3;
  s.labels.assign(30, 0.0f);
  const SequenceData data = upload_sequences(be, {s});
  CHECK_THROWS_WITH(Trainer(m, data, TrainingConfig::fcrbm_release()),
                    Catch::Contains("3 labels per frame") && Catch::Contains("expects 2"));
  TrainingConfig t;
  t.learning_rate_scale = std::nanf("");
  s.label_dim = 2;
  s.labels.assign(20, 0.0f);
  const SequenceData data2 = upload_sequences(be, {s});
  CHECK_THROWS_WITH(Trainer(m, data2, t), Catch::Contains("learning rate"));
}
