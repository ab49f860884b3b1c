// crbm data inspect / convert / synthetic / split / clean-feet / smooth: look at motion files, pass
// them through the feature pipeline and back, write the built-in synthetic gait set, hold
// sequences of a MAT file out, pin a clip's planted feet, low-pass a clip.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/feature_files.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/text.hpp"

namespace crbm::cli {
namespace {

int factor_for_fps(const Motion& m, double fps, const std::string& path) {
  if (fps <= 0) return 1;
  const double ratio = m.fps() / fps;
  const int k = static_cast<int>(std::lround(ratio));
  if (k < 1 || std::fabs(ratio - k) > 0.02 * k) {
    std::ostringstream msg;
    msg.precision(4);
    msg << path << " runs at " << m.fps() << " fps; --fps must divide it by a whole number (e.g. "
        << m.fps() / 2 << " or " << m.fps() / 4 << ")";
    throw InvalidArgument(msg.str());
  }
  return k;
}

// A MAT file's variables (each read as feature sequences, or why it is not one) or a CSV file's
// shape; a damaged file is a FormatError as anywhere else.
void inspect_feature_file(const std::string& path, bool json, bool first) {
  struct Entry {
    std::string name, error;
    std::size_t sequences = 0;
    std::int64_t dim = 0, frames = 0;
  };
  std::vector<Entry> entries;
  const auto describe = [](Entry& e, const std::vector<HostSequence>& seqs) {
    e.sequences = seqs.size();
    for (const auto& q : seqs) {
      e.dim = q.dim;
      e.frames += q.rows;
    }
  };
  if (is_mat_file(path)) {
    for (const auto& name : mat_variables(path)) {
      Entry e;
      e.name = name;
      try {
        describe(e, read_mat_sequences(path, name));
      } catch (const FormatError& err) {
        e.error = err.what();
        const std::string prefix = path + ": ";
        if (e.error.rfind(prefix, 0) == 0) e.error = e.error.substr(prefix.size());
      }
      entries.push_back(e);
    }
  } else {
    Entry e;
    describe(e, {read_csv_sequence(path)});
    entries.push_back(e);
  }
  if (json) {
    std::printf("%s{\"file\": \"%s\", \"variables\": [", first ? "" : ", ",
                json_escape(path).c_str());
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const Entry& e = entries[i];
      std::printf("%s{\"name\": \"%s\", ", i ? ", " : "", json_escape(e.name).c_str());
      if (e.error.empty()) {
        std::printf("\"sequences\": %zu, \"dim\": %ld, \"frames\": %ld}", e.sequences, long(e.dim),
                    long(e.frames));
      } else {
        std::printf("\"error\": \"%s\"}", json_escape(e.error).c_str());
      }
    }
    std::printf("]}");
    return;
  }
  std::printf("%s\n", path.c_str());
  for (const Entry& e : entries) {
    const std::string name = e.name.empty() ? "features" : e.name;
    if (e.error.empty()) {
      std::printf("  %s: %zu sequence%s, %ld dims, %ld frames\n", name.c_str(), e.sequences,
                  e.sequences == 1 ? "" : "s", long(e.dim), long(e.frames));
    } else {
      std::printf("  %s: not feature sequences (%s)\n", name.c_str(), e.error.c_str());
    }
  }
}

}  // namespace

Runner add_data_commands(CLI::App& app) {
  auto* data = app.add_subcommand("data", "Inspect and convert motion files");
  data->require_subcommand(1);

  struct Options {
    std::vector<std::string> files;
    bool json = false;
    double fps = 0;
    std::string input, output;
    int takes = 4;
    std::int64_t frames = 300;
    std::uint64_t seed = 1;
    std::string variable = "train_data", held_out;
    int every = 5;
    double sigma = 0.033;
  };
  auto o = std::make_shared<Options>();
  auto feet = std::make_shared<CleanFeetOptions>();

  auto* inspect = data->add_subcommand(
      "inspect",
      "Joints, channels, frames, fps, rotation orders and feature dimensions of BVH files");
  inspect
      ->add_option("files", o->files,
                   "BVH files, or .mat / .csv feature files (their variables and shapes)")
      ->required()
      ->check(CLI::ExistingFile);
  inspect->add_option("--fps", o->fps, "Feature dimensions after resampling to this frame rate");
  inspect->add_flag("--json", o->json, "Machine-readable output");

  auto* convert = data->add_subcommand(
      "convert", "Pass a BVH file through the feature pipeline and back (clean, resample)");
  convert->add_option("input", o->input, "Input BVH")->required()->check(CLI::ExistingFile);
  convert->add_option("-o,--output", o->output, "Output BVH")->required();
  convert->add_option("--fps", o->fps, "Output frame rate (the input's divided by a whole number)");
  convert->add_flag("--json", o->json, "Machine-readable output");

  auto* synthetic = data->add_subcommand(
      "synthetic", "Write the built-in synthetic gait set as BVH files and a labels.csv");
  synthetic->add_option("-o,--output", o->output, "Output folder (created)")->required();
  synthetic->add_option("--takes", o->takes, "Takes per style")->check(CLI::Range(1, 1000));
  synthetic->add_option("--frames", o->frames, "Frames per take (30 fps)")
      ->check(CLI::Range(2, 1000000));
  synthetic->add_option("--seed", o->seed, "Seed");

  auto* split = data->add_subcommand(
      "split", "Hold every K-th sequence of a MAT feature file out (a validation split)");
  split->add_option("input", o->input, "MAT file")->required()->check(CLI::ExistingFile);
  split->add_option("--variable", o->variable, "Its variable to split (train_data)");
  split->add_option("--every", o->every, "Hold out sequences K-1, 2K-1, ... (5)")
      ->check(CLI::Range(2, 1000000));
  split
      ->add_option("-o,--output", o->output, "MAT file of the kept sequences (variable train_data)")
      ->required();
  split->add_option("--held-out", o->held_out, "MAT file of the held-out ones (variable test_data)")
      ->required();

  auto* clean = data->add_subcommand(
      "clean-feet", "Pin the planted feet of a BVH clip (contacts, then a two-joint leg IK)");
  clean->add_option("input", o->input, "Input BVH")->required()->check(CLI::ExistingFile);
  clean->add_option("-o,--output", o->output, "Output BVH")->required();
  feet->add_to(clean);
  clean->add_flag("--json", o->json, "Machine-readable output");

  auto* smooth = data->add_subcommand(
      "smooth",
      "Low-pass a BVH clip over time in the feature space (what train --smooth-data does)");
  smooth->add_option("input", o->input, "Input BVH")->required()->check(CLI::ExistingFile);
  smooth->add_option("-o,--output", o->output, "Output BVH")->required();
  smooth->add_option("--sigma", o->sigma,
                     "The Gaussian's standard deviation in seconds (0.033: a frame at 30 fps)");

  return [=]() -> int {
    if (*smooth) {
      check_output_file(o->output);
      const Motion in = read_bvh(o->input);
      Motion out;
      try {
        out = smooth_motion(in, o->sigma);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(o->input + ": " + e.what());
      }
      write_bvh(o->output, out);
      std::printf("wrote %s: %ld frames smoothed with sigma %g s (%.3g frames)\n",
                  o->output.c_str(), long(out.frames), o->sigma, o->sigma / in.frame_time);
      return 0;
    }
    if (*clean) {
      check_output_file(o->output);
      const Motion in = read_bvh(o->input);
      FootCleanupReport report;
      Motion out;
      try {
        out = clean_feet(in, feet->settings, &report);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(o->input + ": " + e.what());
      }
      write_bvh(o->output, out);
      if (o->json) {
        std::printf("{\"input\": \"%s\", \"output\": \"%s\", \"clean_up\": %s}\n",
                    json_escape(o->input).c_str(), json_escape(o->output).c_str(),
                    foot_cleanup_json(in, report).c_str());
      } else {
        std::printf("wrote %s; %s\n", o->output.c_str(),
                    CleanFeetOptions::summary(in, report).c_str());
      }
      return 0;
    }
    if (*split) {
      if (!is_mat_file(o->input))
        throw InvalidArgument("data split takes a .mat feature file, not '" + o->input + "'");
      check_output_file(o->output);
      check_output_file(o->held_out);
      const auto seqs = read_mat_sequences(o->input, o->variable);
      std::vector<HostSequence> kept, held;
      for (std::size_t i = 0; i < seqs.size(); ++i) {
        (static_cast<int>(i % static_cast<std::size_t>(o->every)) == o->every - 1 ? held : kept)
            .push_back(seqs[i]);
      }
      if (held.empty()) {
        throw InvalidArgument(o->input + ": " + std::to_string(seqs.size()) +
                              " sequences, none to hold out with --every " +
                              std::to_string(o->every));
      }
      write_mat_sequences(o->output, "train_data", kept);
      write_mat_sequences(o->held_out, "test_data", held);
      std::printf("wrote %s (%zu sequence%s, train_data) and %s (%zu held out, test_data)\n",
                  o->output.c_str(), kept.size(), kept.size() == 1 ? "" : "s", o->held_out.c_str(),
                  held.size());
      return 0;
    }
    if (*inspect) {
      if (o->json) std::printf("[");
      bool first = true;
      for (const auto& path : o->files) {
        if (is_feature_file(path)) {
          inspect_feature_file(path, o->json, first);
          first = false;
          continue;
        }
        const Motion m = read_bvh(path);
        const int k = factor_for_fps(m, o->fps, path);
        FeaturePipeline pipeline(m.skeleton, k, FeaturePipeline::choose_body_root(m));
        pipeline.set_reference(m);
        pipeline.fit({pipeline.raw_features(m)});
        std::set<std::string> orders;
        for (std::size_t j = 0; j < m.skeleton.joints.size(); ++j) {
          const auto order = m.skeleton.rotation_order(static_cast<int>(j));
          if (!order.empty()) orders.insert(order);
        }
        const std::string order_list = join_list(orders, ",");
        const std::string root =
            m.skeleton.joints[static_cast<std::size_t>(pipeline.body_root())].name;
        if (o->json) {
          std::printf(
              "%s{\"file\": \"%s\", \"joints\": %d, \"end_sites\": %d, \"channels\": %d, "
              "\"frames\": %ld, \"fps\": %.6g, \"rotation_orders\": \"%s\", \"body_root\": \"%s\", "
              "\"downsample\": %d, \"raw_features\": %ld, \"features\": %ld}",
              first ? "" : ", ", json_escape(path).c_str(), m.skeleton.joint_count(),
              static_cast<int>(m.skeleton.joints.size()) - m.skeleton.joint_count(),
              m.skeleton.channel_count, long(m.frames), m.fps(), order_list.c_str(),
              json_escape(root).c_str(), k, long(pipeline.raw_dim()), long(pipeline.dim()));
        } else {
          std::printf(
              "%s\n  joints %d (+%d end sites), channels %d, frames %ld, %.6g fps, rotation orders "
              "%s\n"
              "  body root %s; features: %ld raw, %ld after dropping constants%s\n",
              path.c_str(), m.skeleton.joint_count(),
              static_cast<int>(m.skeleton.joints.size()) - m.skeleton.joint_count(),
              m.skeleton.channel_count, long(m.frames), m.fps(), order_list.c_str(), root.c_str(),
              long(pipeline.raw_dim()), long(pipeline.dim()),
              k > 1 ? (" (every " + std::to_string(k) + "th frame)").c_str() : "");
        }
        first = false;
      }
      if (o->json) std::printf("]\n");
      return 0;
    }
    if (*convert) {
      const Motion m = read_bvh(o->input);
      const int k = factor_for_fps(m, o->fps, o->input);
      double error = 0;
      const Motion back = round_trip(m, k, &error);
      write_bvh(o->output, back);
      if (o->json) {
        std::printf(
            "{\"input\": \"%s\", \"output\": \"%s\", \"frames\": %ld, \"fps\": %.6g, "
            "\"max_joint_error_over_height\": %.3e}\n",
            json_escape(o->input).c_str(), json_escape(o->output).c_str(), long(back.frames),
            back.fps(), error);
      } else {
        std::printf(
            "wrote %s: %ld frames at %.6g fps; largest joint position error %.2e of the "
            "skeleton's height\n",
            o->output.c_str(), long(back.frames), back.fps(), error);
      }
      return 0;
    }
    if (*synthetic) {
      namespace fs = std::filesystem;
      std::error_code ec;
      fs::create_directories(o->output, ec);
      if (ec) throw Error("cannot create folder '" + o->output + "': " + ec.message());
      std::string csv = "file,style,take,frames,fps\n";
      const auto& styles = synthetic_gait_styles();
      for (int s = 0; s < static_cast<int>(styles.size()); ++s) {
        for (int t = 0; t < o->takes; ++t) {
          const Motion m =
              synthetic_gait(s, o->frames, o->seed + static_cast<std::uint64_t>(t) * 7919);
          const std::string name = "synthetic_" + styles[static_cast<std::size_t>(s)] + "_" +
                                   std::to_string(t + 1) + ".bvh";
          write_bvh((fs::path(o->output) / name).string(), m);
          csv += name + "," + styles[static_cast<std::size_t>(s)] + "," + std::to_string(t + 1) +
                 "," + std::to_string(o->frames) + ",30\n";
        }
      }
      write_file_atomically((fs::path(o->output) / "labels.csv").string(), csv);
      std::printf("wrote %d BVH files and labels.csv to %s\n",
                  o->takes * static_cast<int>(styles.size()), o->output.c_str());
      return 0;
    }
    return -1;
  };
}

}  // namespace crbm::cli
