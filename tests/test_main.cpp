// Catch2 main with one extra option, --backend NAME, choosing the backend under test.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <string>

namespace crbm::test {
extern std::string g_backend_name;
}

int main(int argc, char** argv) {
  Catch::Session session;
  using Catch::clara::Opt;
  auto cli = session.cli() | Opt(crbm::test::g_backend_name,
                                 "name")["--backend"]("backend under test (cpu, opencl)");
  session.cli(cli);
  if (const int rc = session.applyCommandLine(argc, argv); rc != 0) return rc;
  return session.run();
}
