// crbm predict: one-step prediction error of a model on data, beside the previous-frame and AR(n)
// baselines (the report is evaluate_prediction's).
#include <algorithm>
#include <cstdio>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/model_file.hpp"
#include "crbm/workflow.hpp"

namespace crbm::cli {
namespace {

struct PredictOptions {
  std::string model;
  std::vector<std::string> ar_data;
  int gibbs = -1, chains = 10;
  bool json = false, by_feature = false;
};

// Each dimension's RMS error under the previous frame, AR(n) and the model's mean of chains
// (the report's first two rows and its "..., mean of N chains" row), with the model's over AR(n)'s.
void print_by_feature(const PredictionReport& report) {
  const auto mean = std::find_if(report.rows.begin(), report.rows.end(), [](const auto& r) {
    return r.predictor.find(", mean of ") != std::string::npos;
  });
  if (report.rows.size() < 2 || mean == report.rows.end()) return;
  const auto& prev = report.rows[0].score.rms_per_dim;
  const auto& ar = report.rows[1].score.rms_per_dim;
  const auto& model = mean->score.rms_per_dim;
  std::printf("\nper dimension, rms (normalised units): the previous frame, AR(n), %s\n",
              mean->predictor.c_str());
  std::printf("  %-28s %10s %10s %10s %10s\n", "dimension", "previous", "AR(n)", "model",
              "model/AR");
  for (std::size_t k = 0; k < model.size(); ++k) {
    const std::string name = k < report.features.size() ? report.features[k] : std::to_string(k);
    std::printf("  %-28s %10.4f %10.4f %10.4f %10.2f\n", name.c_str(), prev[k], ar[k], model[k],
                ar[k] > 0 ? model[k] / ar[k] : 0.0);
  }
}

int run_predict(const PredictOptions& p, const DataOptions& dop, const std::string& backend_name) {
  auto backend = make_backend(backend_name);
  ModelBundle b = load_model_file(*backend, p.model);
  const TrainingData data = load_data(dop, b.has_pipeline ? &b.pipeline : nullptr, "test_data");
  PredictionOptions options;
  options.gibbs_steps = p.gibbs;
  options.chains = p.chains;
  TrainingData train;
  if (!p.ar_data.empty()) {
    DataOptions ad;
    ad.paths = p.ar_data;
    train = load_data(ad, b.has_pipeline ? &b.pipeline : nullptr, "train_data");
  }
  const PredictionReport report =
      predict_data(b, data, options, p.ar_data.empty() ? nullptr : &train);
  if (p.json) {
    std::printf("%s\n", prediction_report_json(report).c_str());
  } else {
    std::printf("one-step prediction, %ld frames, %ld dims (normalised units)\n",
                long(report.frames), long(report.dims));
    std::printf("  %-56s %12s %10s\n", "predictor", "sum sq/frame", "rms/dim");
    for (const auto& r : report.rows) {
      std::printf("  %-56s %12.4f %10.4f\n", r.predictor.c_str(), r.score.mean_sum_squared,
                  r.score.rms);
    }
    if (p.by_feature) print_by_feature(report);
  }
  return 0;
}

}  // namespace

Runner add_predict_command(CLI::App& app, std::string& backend_name) {
  auto po = std::make_shared<PredictOptions>();
  auto pdop = std::make_shared<DataOptions>();
  auto* pred = app.add_subcommand(
      "predict", "One-step prediction error beside the previous-frame and AR(n) baselines");
  pred->add_option("model", po->model, "Model file")->required()->check(CLI::ExistingFile);
  pdop->add_to(pred);
  pred->add_option("--ar-data", po->ar_data,
                   "Data to fit the AR(n) baseline on (e.g. the training data)");
  pred->add_option("--gibbs", po->gibbs, "Gibbs steps for the sampled predictions")
      ->check(NonNegative);
  pred->add_option("--chains", po->chains, "Chains averaged for the predictive mean (10)")
      ->check(Positive);
  pred->add_flag("--json", po->json,
                 "Machine-readable result (with each dimension's name and error per predictor)");
  pred->add_flag("--by-feature", po->by_feature,
                 "Also print each dimension's error: the previous frame, AR(n), the model's mean");
  pred->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int { return *pred ? run_predict(*po, *pdop, backend_name) : -1; };
}

}  // namespace crbm::cli
