// libFuzzer target: the labels.csv reader (file -> style) on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <string>

#include "crbm/error.hpp"
#include "crbm/motion/dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto labels = crbm::parse_labels_csv(
        std::string(reinterpret_cast<const char*>(data), size), "labels.csv");
    for (const auto& [file, style] : labels) {
      if (file.empty() || style.empty()) __builtin_trap();
    }
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
