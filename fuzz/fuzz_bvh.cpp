// libFuzzer target: the BVH parser on arbitrary bytes must throw FormatError or succeed, what
// it parses must write and read back, and the foot clean-up must refuse it (InvalidArgument) or
// return finite values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "crbm/error.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/foot_cleanup.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const crbm::Motion m = crbm::parse_bvh(text, "fuzz.bvh");
    if (m.frames < 1000 && m.skeleton.joints.size() < 200) {
      const crbm::Motion again = crbm::parse_bvh(crbm::format_bvh(m), "again.bvh");
      if (again.values.size() != m.values.size()) __builtin_trap();
      try {
        const crbm::Motion clean = crbm::clean_feet(m);
        for (double v : clean.values) {
          if (!std::isfinite(v)) __builtin_trap();
        }
      } catch (const crbm::InvalidArgument&) {
      }
    }
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
