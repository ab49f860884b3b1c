// Whole-file reading, atomic writing and JSON string escaping: what every layer that writes files
// or reports needs (motion's BVH, CSV, MAT and viewer files, io's model files, the JSON reports of
// evaluation and the front ends), and nothing of backends or models.
#pragma once

#include <string>

#include "crbm/export.hpp"

namespace crbm {

/// Writes bytes to path through a temp file in the same folder, fsync and rename: readers see the
/// old file or the new one, never a part. Throws Error with the reason.
CRBM_API void write_file_atomically(const std::string& path, const std::string& bytes);

/// Checks, before any long work, that a file can be written at `path`: its folder exists and the
/// path is not a folder. InvalidArgument naming the path and the reason.
CRBM_API void check_output_file(const std::string& path);

/// The whole file. InvalidArgument naming the path when it names no file; Error when the file
/// cannot be read otherwise.
CRBM_API std::string read_file_bytes(const std::string& path);

/// `s` escaped for the inside of a JSON string (quotes, backslashes, control characters).
CRBM_API std::string json_escape(const std::string& s);

}  // namespace crbm
