// Data for training, validation and prediction, as every front end loads it: BVH takes (files or
// folders, labelled by style as MotionDataset does, fitted to a feature pipeline or mapped through
// a model's) or feature files (.mat sequences, .csv frames).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/host_sequence.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/features.hpp"

namespace crbm {

/// Where data comes from.
struct DataSource {
  std::vector<std::string> paths;  ///< BVH files or folders, or .mat / .csv feature files
  std::string labels_csv;          ///< labels.csv (default: one beside the files)
  std::string pattern;             ///< regex whose first group in a file name is its style
  std::map<std::string, std::string> given;  ///< file name -> style
  std::string variable;                      ///< MAT variable (empty: the caller's default)
  double fps = 0;  ///< resample BVH to this rate (it must divide theirs); 0: as is
  /// BVH: the body root's children's rotations in the heading frame (FeaturePipeline's
  /// constructor). Refused for feature files and when a model's pipeline maps the takes (the
  /// pipeline's choice holds).
  bool children_in_heading_frame = false;
  /// BVH: what the body root's ground velocity features measure (FeaturePipeline's
  /// constructor). Anything but kRoot is refused for feature files and when a model's pipeline
  /// maps the takes.
  RootVelocity root_velocity = RootVelocity::kRoot;
  /// BVH: each take low-passed over time first (smooth_motion, sigma in seconds; 0: as read).
  /// Refused for feature files.
  double smooth_seconds = 0;
  /// BVH: how the fitted pipeline scales the features (FeaturePipeline::fit). Anything but
  /// kUnit is refused for feature files and when a model's pipeline maps the takes.
  FeatureScale feature_scale = FeatureScale::kUnit;
};

/// Loaded data: normalised sequences with one-hot labels, and for BVH the takes and pipeline.
struct CRBM_API TrainingData {
  bool motion = false;    ///< BVH (with a pipeline) rather than feature files
  MotionDataset dataset;  ///< when motion
  std::vector<HostSequence> sequences;
  std::vector<std::string> styles;
  /// The style name of each sequence (empty when the data is unlabelled).
  std::vector<std::string> sequence_styles() const;
  /// The blends of two styles' takes (MotionDataset::blended_sequences of `sequences`);
  /// InvalidArgument for feature files.
  std::vector<HostSequence> blends() const;
  /// From takes already in memory (e.g. synthetic_gait_dataset).
  static TrainingData from_dataset(MotionDataset dataset);
};

/// Whether a path names a feature file (.mat or .csv) rather than BVH motion, and a MAT file.
CRBM_API bool is_feature_file(const std::string& path);
CRBM_API bool is_mat_file(const std::string& path);

/// Loads data. With `pipeline`, BVH takes are mapped through it (a model's) instead of fitting a
/// new one, and must share its skeleton. MAT files read `source.variable`, else
/// `default_variable`. InvalidArgument for no path, a mix of feature files and BVH, another
/// skeleton or an fps that does not divide the data's; FormatError for a damaged file.
CRBM_API TrainingData load_training_data(const DataSource& source,
                                         const FeaturePipeline* pipeline = nullptr,
                                         const std::string& default_variable = "train_data");

}  // namespace crbm
