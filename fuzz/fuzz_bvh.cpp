// libFuzzer target: the BVH parser on arbitrary bytes must throw FormatError or succeed, and
// what it parses must write and read back.
#include <cstddef>
#include <cstdint>
#include <string>

#include "crbm/error.hpp"
#include "crbm/motion/bvh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const crbm::Motion m = crbm::parse_bvh(text, "fuzz.bvh");
    if (m.frames < 1000 && m.skeleton.joints.size() < 200) {
      const crbm::Motion again = crbm::parse_bvh(crbm::format_bvh(m), "again.bvh");
      if (again.values.size() != m.values.size()) __builtin_trap();
    }
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
