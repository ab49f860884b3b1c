// libFuzzer target: the CSV feature-matrix parser on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <string>

#include "crbm/error.hpp"
#include "crbm/motion/feature_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const crbm::HostSequence s = crbm::parse_csv_sequence(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv");
    if (static_cast<std::int64_t>(s.frames.size()) != s.rows * s.dim) __builtin_trap();
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
