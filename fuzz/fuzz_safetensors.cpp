// libFuzzer target: the model-file (safetensors) parser on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <string>

#include "crbm/error.hpp"
#include "crbm/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const crbm::SafetensorsFile f = crbm::parse_safetensors(bytes, "fuzz.safetensors");
    const crbm::SafetensorsFile again = crbm::parse_safetensors(crbm::serialize_safetensors(f), "again");
    if (again.tensors.size() != f.tensors.size()) __builtin_trap();
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
