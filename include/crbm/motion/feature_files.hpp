// Preprocessed feature data: MAT v5 files in the reference releases' format (a cell array of
// frames x dims matrices, e.g. mit_mocap.mat's train_data / test_data) and CSV feature matrices.
#pragma once

#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/host_sequence.hpp"

namespace crbm {

/// The sequences stored in MAT variable `variable`: a cell array of frames x dims numeric
/// matrices (one sequence per cell) or a single matrix. Throws FormatError naming the file and
/// variable (listing the variables present when it is missing).
CRBM_API std::vector<HostSequence> read_mat_sequences(const std::string& path,
                                                      const std::string& variable);
/// Writes `sequences` as MAT v5 variable `variable`, a cell array of frames x dims double matrices
/// (the releases' layout, which read_mat_sequences reads back), atomically (temp file + rename).
CRBM_API void write_mat_sequences(const std::string& path, const std::string& variable,
                                  const std::vector<HostSequence>& sequences);
/// Names of the variables in a MAT file.
CRBM_API std::vector<std::string> mat_variables(const std::string& path);
/// A CSV file of numbers, one frame per line (a header line of names is skipped), as one
/// sequence. FormatError with file and line on ragged rows or non-numbers.
CRBM_API HostSequence read_csv_sequence(const std::string& path);
/// Parses CSV text (for fuzzing and tests); `source` names it in errors.
CRBM_API HostSequence parse_csv_sequence(const std::string& text, const std::string& source);

}  // namespace crbm
