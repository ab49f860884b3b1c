// Backend-independent pieces: Philox known answers, the basic-operation log / sin / cos behind
// the gaussians, tensor views, registry errors.
#include <cmath>
#include <cstdlib>

#include "crbm/error.hpp"
#include "crbm/registry.hpp"
#include "harness.hpp"
#include "philox.h"

TEST_CASE("Philox4x32-10 gives Random123's known answers", "[core][rng]") {
  struct Kat {
    crbm_u32 ctr[4], key[2], out[4];
  };
  const Kat kats[] = {
      {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
      {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff},
       {0xffffffff, 0xffffffff},
       {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
      {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344},
       {0xa4093822, 0x299f31d0},
       {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
  };
  for (const auto& k : kats) {
    const auto b = crbm_philox4x32_10(k.ctr[0], k.ctr[1], k.ctr[2], k.ctr[3], k.key[0], k.key[1]);
    for (int i = 0; i < 4; ++i) CHECK(b.x[i] == k.out[i]);
  }
}

TEST_CASE("the basic-operation log and cos/sin are accurate to float precision", "[core][rng]") {
  double worst_log = 0, worst_trig = 0;
  for (crbm_u32 i = 0; i < (1u << 24); i += 997) {
    const float u = crbm_uniform_open_from_bits(i << 8);
    worst_log = std::max(worst_log, std::fabs(crbm_log_basic(u) - std::log(double(u))) /
                                        std::max(1e-3, std::fabs(std::log(double(u)))));
    const float t = crbm_uniform_from_bits(i << 8);
    float c, s;
    crbm_cos_sin_turn(t, &c, &s);
    const double angle = 2 * M_PI * double(t);
    worst_trig =
        std::max({worst_trig, std::fabs(c - std::cos(angle)), std::fabs(s - std::sin(angle))});
  }
  CHECK(worst_log < 1e-6);
  CHECK(worst_trig < 1e-6);
}

TEST_CASE("Rng hands out consecutive non-overlapping draws", "[core][rng]") {
  crbm::Rng rng(5, 2);
  const auto a = rng.next(10);  // 3 blocks
  const auto b = rng.next(4);   // 1 block
  CHECK(a.offset == 0);
  CHECK(b.offset == 3);
  CHECK(rng.offset() == 4);
  CHECK(a.seed == 5);
  CHECK(b.stream == 2);
}

TEST_CASE("tensor views share storage and check their bounds", "[core][tensor]") {
  auto be = crbm::create_backend("cpu");
  crbm::Tensor t = be->alloc(10, 4);
  crbm::Tensor v = t.rows(3, 5);
  CHECK(v.rows() == 5);
  CHECK(v.cols() == 4);
  CHECK(v.offset() == 12);
  CHECK(v.buffer() == t.buffer());
  CHECK(v.row(4).offset() == 28);
  CHECK(t.reshaped(20, 2).cols() == 2);
  CHECK_THROWS_AS(t.rows(8, 3), crbm::InvalidArgument);
  CHECK_THROWS_AS(t.reshaped(3, 3), crbm::InvalidArgument);
  CHECK_THROWS_AS(be->alloc(-1, 3), crbm::InvalidArgument);
  std::vector<float> values(40);
  for (int i = 0; i < 40; ++i) values[i] = float(i);
  be->upload(t, values.data(), values.size());
  const auto got = be->download(v);
  CHECK(got.front() == 12.0f);
  CHECK(got.back() == 31.0f);
}

TEST_CASE("the registry names the valid choices for an unknown backend", "[core][registry]") {
  auto& reg = crbm::Registry::instance();
  CHECK(reg.names() == std::vector<std::string>{"cpu", "opencl"});
  CHECK_THROWS_WITH(reg.create("bogus"), Catch::Contains("valid choices: cpu, opencl"));
  CHECK_THROWS_AS(reg.create("bogus"), crbm::BackendLoadError);
  CHECK(reg.create("CPU")->name() == "cpu");  // case-insensitive
  setenv("CRBM_BACKEND", "Bogus", 1);
  CHECK_THROWS_WITH(reg.create_from_env(),
                    Catch::Contains("CRBM_BACKEND='Bogus'") && Catch::Contains("cpu, opencl"));
  setenv("CRBM_BACKEND", "", 1);
  CHECK(reg.create_from_env()->name() == "cpu");  // unset or empty: cpu
  unsetenv("CRBM_BACKEND");
  const auto path = reg.plugin_search_path();
  REQUIRE(!path.empty());
}

TEST_CASE("plugin_path (CRBM_BACKEND_PATH) entries come first in the plugin search path",
          "[core][registry]") {
  setenv("CRBM_BACKEND_PATH", "/first:/second", 1);
  const crbm::BackendOptions options = crbm::BackendOptions::from_env();
  unsetenv("CRBM_BACKEND_PATH");
  CHECK(options.plugin_path == std::vector<std::string>{"/first", "/second"});
  const auto path = crbm::Registry::instance().plugin_search_path(options);
  REQUIRE(path.size() >= 3);
  CHECK(path[0] == "/first");
  CHECK(path[1] == "/second");
}
