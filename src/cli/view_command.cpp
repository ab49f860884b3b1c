// crbm view: BVH files side by side in the viewer page (e.g. real takes beside generated clips).
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/viewer.hpp"

namespace crbm::cli {
namespace {

struct ViewOptions {
  std::vector<std::string> files;
  std::string output;
  std::string title;
};

int run_view(const ViewOptions& o) {
  check_output_file(o.output);
  std::vector<ViewerClip> clips;
  for (const auto& file : list_bvh_files(o.files)) {
    clips.push_back({std::filesystem::path(file).stem().string(), read_bvh(file), {}, {}});
  }
  write_viewer(o.output, clips,
               o.title.empty() ? std::to_string(clips.size()) + " clips" : o.title);
  std::printf("wrote %s (%zu clips)\n", o.output.c_str(), clips.size());
  return 0;
}

}  // namespace

Runner add_view_command(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  auto* cmd = app.add_subcommand("view", "BVH files side by side in one viewer page");
  cmd->add_option("files", o->files, "BVH files or folders")->required();
  cmd->add_option("-o,--output", o->output, "Page to write")->required();
  cmd->add_option("--title", o->title, "The page's title");
  return [=]() -> int { return *cmd ? run_view(*o) : -1; };
}

}  // namespace crbm::cli
