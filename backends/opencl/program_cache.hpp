// Built OpenCL programs, cached per context (keyed by source hash and options) and optionally on
// disk in BackendOptions::kernel_cache_dir (CRBM_CL_CACHE_DIR) (keyed by source, options, device,
// driver and crbm version; written as temp file + rename; verified by a checksum on load; rebuilt
// on any failure).
#pragma once

#include <map>
#include <string>

#include "cl_common.hpp"

namespace crbm::opencl {

class ProgramCache {
 public:
  /// `cache_dir`: the on-disk cache folder (created if missing), or "" for none.
  ProgramCache(cl_context context, cl_device_id device, const std::string& cache_dir = "");
  ~ProgramCache();
  ProgramCache(const ProgramCache&) = delete;
  ProgramCache& operator=(const ProgramCache&) = delete;

  /// The program built from `source` with `options`; builds (or loads from disk) on first use.
  /// Throws BuildError with the build log when the source does not compile.
  cl_program get(const std::string& source, const std::string& options);

  /// How the last get() that built something was satisfied: "memory", "disk", "source".
  const std::string& last_origin() const { return last_origin_; }

 private:
  cl_program build_from_source(const std::string& source, const std::string& options);
  cl_program load_from_disk(const std::string& path, const std::string& options);
  void store_on_disk(const std::string& path, cl_program program);
  std::string build_log(cl_program program) const;

  cl_context context_;
  cl_device_id device_;
  std::string device_key_;  // device name, versions: part of the disk key
  std::map<std::string, cl_program> programs_;
  std::string last_origin_;
  std::string cache_dir_;
};

/// 128-bit FNV-1a style hash as 32 hex digits (cache keys and checksums; not cryptographic).
std::string hash_hex(const std::string& data);

/// Checks (and creates if missing) an on-disk cache folder; "" stays "". Throws
/// InvalidArgument when it names something that is not a usable directory.
std::string disk_cache_dir(const std::string& dir);

}  // namespace crbm::opencl
