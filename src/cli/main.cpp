// The crbm command-line tool. Every failure prints "crbm: error: ..." and exits non-zero.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "commands.hpp"
#include "crbm/error.hpp"
#include "crbm/text.hpp"
#include "crbm/version.hpp"

int main(int argc, char** argv) {
  // A file that outgrows RLIMIT_FSIZE (ulimit -f) must fail its write with EFBIG, reported as
  // "File too large" with the previous file kept, rather than kill the tool with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"crbm: conditional RBMs, factored conditional RBMs and conditional DBNs for motion"};
  app.set_version_flag("--version", std::string(CRBM_VERSION_STRING));
  app.require_subcommand(1);
  // --backend of whichever subcommand runs (one runs per call).
  std::string backend;
  namespace cli = crbm::cli;
  const std::vector<cli::Runner> runners = {
      cli::add_info_command(app, backend),
      cli::add_backends_command(app),
      cli::add_data_commands(app),
      cli::add_train_command(app, backend),
      cli::add_generate_command(app, backend),
      cli::add_predict_command(app, backend),
      cli::add_demo_command(app, backend),
      cli::add_evaluate_command(app),
      cli::add_view_command(app),
      cli::add_compare_command(app, backend),
      cli::add_bench_commands(app, backend),
  };

  if (argc > 1 && argv[1][0] != '-') {
    const auto subcommands = app.get_subcommands({});
    const auto name = [](const CLI::App* sub) { return sub->get_name(); };
    bool known = false;
    for (const auto* sub : subcommands) known = known || sub->get_name() == argv[1];
    if (!known) {
      std::fprintf(stderr, "crbm: error: unknown command '%s'; valid commands: %s\n", argv[1],
                   crbm::join_list(subcommands, ", ", name).c_str());
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const auto& run : runners) {
      if (const int rc = run(); rc >= 0) return rc;
    }
  } catch (const crbm::Error& e) {
    std::fprintf(stderr, "crbm: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crbm: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
