#include "crbm/motion/feature_files.hpp"

#include <matio.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/io.hpp"

namespace crbm {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

MatFile open_mat(const std::string& path) {
  MatFile mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw FormatError("cannot open as a MAT file (missing, unreadable or not MAT v5/v7.3)", path, 0);
  return mat;
}

// A 2-D real numeric matrix (column-major in the file) as a row-major sequence.
HostSequence matrix_sequence(matvar_t* var, const std::string& path, const std::string& what) {
  if (var->rank != 2 || var->isComplex || var->data == nullptr) {
    throw FormatError(what + " is not a real 2-D matrix", path, 0);
  }
  const std::int64_t rows = static_cast<std::int64_t>(var->dims[0]);
  const std::int64_t cols = static_cast<std::int64_t>(var->dims[1]);
  HostSequence s;
  s.rows = rows;
  s.dim = cols;
  s.name = what;
  s.frames.resize(static_cast<std::size_t>(rows * cols));
  for (std::int64_t c = 0; c < cols; ++c) {
    for (std::int64_t r = 0; r < rows; ++r) {
      const std::size_t src = static_cast<std::size_t>(c * rows + r);
      double v;
      switch (var->class_type) {
        case MAT_C_DOUBLE: v = static_cast<const double*>(var->data)[src]; break;
        case MAT_C_SINGLE: v = static_cast<const float*>(var->data)[src]; break;
        default: throw FormatError(what + " is not a double or single matrix", path, 0);
      }
      if (!std::isfinite(v)) throw FormatError(what + " holds NaN or Inf", path, 0);
      s.frames[static_cast<std::size_t>(r * cols + c)] = static_cast<float>(v);
    }
  }
  return s;
}

}  // namespace

std::vector<std::string> mat_variables(const std::string& path) {
  MatFile mat = open_mat(path);
  std::vector<std::string> names;
  while (matvar_t* v = Mat_VarReadNextInfo(mat.get())) {
    if (v->name) names.emplace_back(v->name);
    Mat_VarFree(v);
  }
  return names;
}

std::vector<HostSequence> read_mat_sequences(const std::string& path, const std::string& variable) {
  MatFile mat = open_mat(path);
  MatVar var(Mat_VarRead(mat.get(), variable.c_str()));
  if (!var) {
    std::string names;
    for (const auto& n : mat_variables(path)) names += (names.empty() ? "" : ", ") + n;
    throw FormatError("has no variable '" + variable + "' (it has: " + names + ")", path, 0);
  }
  std::vector<HostSequence> out;
  if (var->class_type == MAT_C_CELL) {
    const std::size_t n = var->nbytes / var->data_size;
    for (std::size_t i = 0; i < n; ++i) {
      matvar_t* cell = Mat_VarGetCell(var.get(), static_cast<int>(i));
      const std::string what = variable + "{" + std::to_string(i + 1) + "}";
      if (!cell) throw FormatError(what + " is missing", path, 0);
      out.push_back(matrix_sequence(cell, path, what));
    }
  } else {
    out.push_back(matrix_sequence(var.get(), path, variable));
  }
  if (out.empty()) throw FormatError("variable '" + variable + "' holds no sequence", path, 0);
  for (const auto& s : out) {
    if (s.dim != out[0].dim) {
      throw FormatError(s.name + " has " + std::to_string(s.dim) + " columns, " + out[0].name +
                            " has " + std::to_string(out[0].dim), path, 0);
    }
  }
  return out;
}

HostSequence parse_csv_sequence(const std::string& text, const std::string& source) {
  HostSequence s;
  s.name = source;
  if (text.find('\0') != std::string::npos) throw FormatError("binary data (NUL bytes) in a CSV file", source, 0);
  std::istringstream in(text);
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<float> row;
    const char* p = line.c_str();
    bool numeric = true;
    while (*p) {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(p, &end);
      if (end == p || errno == ERANGE || !std::isfinite(v)) {
        numeric = false;
        break;
      }
      row.push_back(static_cast<float>(v));
      p = end;
      while (*p == ' ' || *p == '\t') ++p;
      if (*p == ',') {
        ++p;
      } else if (*p) {
        numeric = false;
        break;
      }
    }
    if (!numeric || row.empty()) {
      if (s.rows == 0) continue;  // a header of column names
      throw FormatError("not a list of numbers: '" + line.substr(0, 60) + "'", source, line_no);
    }
    if (s.rows == 0) s.dim = static_cast<std::int64_t>(row.size());
    if (static_cast<std::int64_t>(row.size()) != s.dim) {
      throw FormatError(std::to_string(row.size()) + " values where earlier rows have " +
                            std::to_string(s.dim), source, line_no);
    }
    s.frames.insert(s.frames.end(), row.begin(), row.end());
    ++s.rows;
  }
  if (s.rows == 0) throw FormatError("holds no rows of numbers", source, 0);
  return s;
}

HostSequence read_csv_sequence(const std::string& path) {
  return parse_csv_sequence(read_file_bytes(path), path);
}

}  // namespace crbm
