#include "crbm/motion/training_data.hpp"

#include <cmath>
#include <filesystem>

#include "crbm/error.hpp"
#include "crbm/motion/feature_files.hpp"

namespace crbm {
namespace fs = std::filesystem;
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The first BVH file of a path (a folder's first *.bvh in name order, or the file itself).
std::string first_bvh(const std::string& path) {
  if (!fs::is_directory(path)) return path;
  const auto files = list_bvh_files({path});
  return files.front();
}

}  // namespace

bool is_mat_file(const std::string& path) { return ends_with(path, ".mat"); }
bool is_feature_file(const std::string& path) {
  return is_mat_file(path) || ends_with(path, ".csv");
}

std::vector<std::string> TrainingData::sequence_styles() const {
  std::vector<std::string> out;
  if (styles.empty()) return out;
  for (const auto& t : dataset.takes) out.push_back(styles[static_cast<std::size_t>(t.style)]);
  return out;
}

std::vector<HostSequence> TrainingData::blends() const {
  if (!motion) throw InvalidArgument("blended takes need BVH takes, not feature files");
  return dataset.blended_sequences(sequences);
}

TrainingData TrainingData::from_dataset(MotionDataset dataset) {
  TrainingData out;
  out.motion = true;
  out.styles = dataset.styles;
  out.sequences = dataset.sequences();
  out.dataset = std::move(dataset);
  return out;
}

TrainingData load_training_data(const DataSource& o, const FeaturePipeline* pipeline,
                                const std::string& default_variable) {
  if (o.paths.empty())
    throw InvalidArgument("no data given: name BVH files or folders, or .mat / .csv feature files");
  TrainingData out;
  bool features = false, bvh = false;
  for (const auto& p : o.paths) (is_feature_file(p) ? features : bvh) = true;
  if (features && bvh)
    throw InvalidArgument("the data mixes feature files (.mat, .csv) with BVH motion");
  if (o.children_in_heading_frame && features)
    throw InvalidArgument(
        "the heading frame for the body root's children is for BVH motion, not feature files");
  check_smoothing_sigma(o.smooth_seconds);
  if (o.smooth_seconds != 0 && features)
    throw InvalidArgument("smoothing is for BVH motion, not feature files");
  if (o.children_in_heading_frame && pipeline)
    throw InvalidArgument(
        "the takes go through a model's pipeline: its frame for the body root's children holds");
  if (o.feature_scale != FeatureScale::kUnit && features)
    throw InvalidArgument("the feature scale '" + feature_scale_name(o.feature_scale) +
                          "' is for BVH motion, not feature files");
  if (o.feature_scale != FeatureScale::kUnit && pipeline)
    throw InvalidArgument("the takes go through a model's pipeline: its feature scale holds");
  if (o.root_velocity != RootVelocity::kRoot && features)
    throw InvalidArgument("the root velocity '" + root_velocity_name(o.root_velocity) +
                          "' is for BVH motion, not feature files");
  if (o.root_velocity != RootVelocity::kRoot && pipeline)
    throw InvalidArgument("the takes go through a model's pipeline: its root velocity holds");
  if (features) {
    for (const auto& p : o.paths) {
      if (is_mat_file(p)) {
        const auto seqs = read_mat_sequences(p, o.variable.empty() ? default_variable : o.variable);
        out.sequences.insert(out.sequences.end(), seqs.begin(), seqs.end());
      } else {
        out.sequences.push_back(read_csv_sequence(p));
      }
    }
    return out;
  }
  DatasetOptions d;
  d.smooth_seconds = o.smooth_seconds;
  d.labels_csv = o.labels_csv;
  d.pattern = o.pattern;
  d.given = o.given;
  if (pipeline) {
    // Map the takes through the model's pipeline: same skeleton required, no refit.
    MotionDataset loaded = load_motion_dataset(o.paths, d);
    for (auto& t : loaded.takes) {
      try {
        pipeline->raw_features(t.motion, &t.origin);
      } catch (const InvalidArgument&) {
        throw InvalidArgument(
            "'" + t.path +
            "' has another skeleton than the model's (joints, names or channels differ)");
      }
    }
    loaded.pipeline = *pipeline;
    return TrainingData::from_dataset(std::move(loaded));
  }
  int k = 1;
  if (o.fps > 0) {
    const Motion first = read_bvh(first_bvh(o.paths[0]));
    const double ratio = first.fps() / o.fps;
    k = static_cast<int>(std::lround(ratio));
    if (k < 1 || std::fabs(ratio - k) > 0.02 * k) {
      throw InvalidArgument("fps " + std::to_string(o.fps) + " does not divide the data's " +
                            std::to_string(first.fps()) + " fps by a whole number");
    }
  }
  d.downsample = k;
  d.children_in_heading_frame = o.children_in_heading_frame;
  d.feature_scale = o.feature_scale;
  d.root_velocity = o.root_velocity;
  return TrainingData::from_dataset(load_motion_dataset(o.paths, d));
}

}  // namespace crbm
