// libFuzzer target: the MAT importer (libmatio underneath) on arbitrary bytes. libmatio reads
// files, so each input is written to one scratch file in memory (memfd) and read by its /proc
// path; every variable the file lists is imported.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "crbm/error.hpp"
#include "crbm/motion/feature_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const int fd = memfd_create("fuzz.mat", 0);
  static const std::string path = "/proc/self/fd/" + std::to_string(fd);
  if (fd < 0 || ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
    __builtin_trap();
  try {
    for (const std::string& name : crbm::mat_variables(path)) {
      try {
        for (const crbm::HostSequence& s : crbm::read_mat_sequences(path, name)) {
          if (static_cast<std::int64_t>(s.frames.size()) != s.rows * s.dim) __builtin_trap();
        }
      } catch (const crbm::FormatError&) {
      }
    }
  } catch (const crbm::FormatError&) {
  }
  return 0;
}
