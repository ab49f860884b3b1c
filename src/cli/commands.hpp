// The crbm tool's subcommands, one file each (src/cli/<name>_command.cpp; data and bench group
// theirs): each file parses its options, calls the library and prints.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "crbm/files.hpp"

namespace crbm::cli {

using Runner = std::function<int()>;

// Each returns the function that runs its subcommand when it was chosen (-1 otherwise);
// `backend` receives the subcommand's --backend.
/// crbm info
Runner add_info_command(CLI::App& app, std::string& backend);
/// crbm backends
Runner add_backends_command(CLI::App& app);
/// crbm data inspect | convert | synthetic
Runner add_data_commands(CLI::App& app);
/// crbm train
Runner add_train_command(CLI::App& app, std::string& backend);
/// crbm generate
Runner add_generate_command(CLI::App& app, std::string& backend);
/// crbm predict
Runner add_predict_command(CLI::App& app, std::string& backend);
/// crbm demo
Runner add_demo_command(CLI::App& app, std::string& backend);
/// crbm evaluate
Runner add_evaluate_command(CLI::App& app);
/// crbm view
Runner add_view_command(CLI::App& app);
/// crbm compare
Runner add_compare_command(CLI::App& app, std::string& backend);
/// crbm bench train | generate | scaling
Runner add_bench_commands(CLI::App& app, std::string& backend);

/// JSON string escaping for --json output.
using crbm::json_escape;

}  // namespace crbm::cli
