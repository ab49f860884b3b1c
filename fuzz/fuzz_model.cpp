// libFuzzer target: the model-file loader on arbitrary bytes: the safetensors container, then
// the bundle's validation (format version, type, hyperparameters, pipeline, every tensor) on the
// CPU backend. Anything but success or FormatError is a finding.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/model_file.hpp"
#include "crbm/registry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::unique_ptr<crbm::Backend> backend = crbm::create_backend("cpu");
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const crbm::SafetensorsFile f = crbm::parse_safetensors(bytes, "fuzz.crbm");
    const crbm::SafetensorsFile again =
        crbm::parse_safetensors(crbm::serialize_safetensors(f), "again");
    if (again.tensors.size() != f.tensors.size()) __builtin_trap();
    crbm::ModelBundle bundle = crbm::bundle_from_safetensors(*backend, f, "fuzz.crbm");
    if (!bundle.model && !bundle.dbn) __builtin_trap();
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
