// The crbm tool's subcommands, one file per group. Each add_* registers its subcommands on the
// app and returns the function that runs the one chosen (-1 when none of them was).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace crbm::cli {

using Runner = std::function<int()>;

/// crbm data inspect | convert | synthetic
Runner add_data_commands(CLI::App& app);
/// crbm train | generate | predict | demo; `backend` receives --backend.
Runner add_model_commands(CLI::App& app, std::string& backend);
/// crbm bench train | generate
Runner add_bench_commands(CLI::App& app, std::string& backend);

/// crbm compare
Runner add_compare_command(CLI::App& app, std::string& backend);

/// JSON string escaping for --json output.
std::string json_escape(const std::string& s);

}  // namespace crbm::cli
