// crbm predict: one-step prediction error of a model on data, beside the previous-frame and AR(n)
// baselines (the report is evaluate_prediction's).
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
  bool json = false;
};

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
  pred->add_flag("--json", po->json, "Machine-readable result");
  pred->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int { return *pred ? run_predict(*po, *pdop, backend_name) : -1; };
}

}  // namespace crbm::cli
