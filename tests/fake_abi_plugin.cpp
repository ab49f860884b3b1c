// A plugin that claims an ABI version libcrbm does not have: loading it must be refused.
#include "crbm/impl/plugin.hpp"

namespace {
const crbm::PluginInterface kFake = {999, "opencl", "fake", nullptr, nullptr, nullptr};
}

extern "C" __attribute__((visibility("default"))) const crbm::PluginInterface*
crbm_backend_plugin() {
  return &kFake;
}
