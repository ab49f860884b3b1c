#include "crbm/motion/feature_files.hpp"

#include <matio.h>
#include <sys/mman.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/text.hpp"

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

// ---- MAT v5 structure check --------------------------------------------------------------------
// libmatio trusts the sizes in a file's tags: a 4 KB file can make it allocate gigabytes or read
// past a buffer. Before libmatio sees a file, we walk its element tree (inflating compressed
// variables) and check that every element fits inside its parent and that no array claims more
// elements than its bytes can hold. MAT v7.3 (HDF5) files are left to libhdf5.
class Mat5Checker {
 public:
  Mat5Checker(const std::string& path, bool swap) : path_(path), swap_(swap) {}

  void elements(const unsigned char* p, std::size_t n, int depth, bool top) {
    if (depth > 32) fail("nesting deeper than 32 levels");
    std::size_t at = 0;
    while (at < n) {
      if (n - at < 8) {
        if (top) return;  // trailing padding
        fail("an element tag is cut short");
      }
      std::uint32_t type = u32(p + at), bytes = u32(p + at + 4);
      if (type >> 16) {  // small data element: the size in the upper half, data in the tag
        if ((type >> 16) > 4) fail("a small data element claims more than 4 bytes");
        at += 8;
        continue;
      }
      at += 8;
      if (bytes > n - at)
        fail("an element of " + std::to_string(bytes) + " bytes runs past the end");
      // A variable is an array, compressed or not, and not empty (libmatio reads on past an empty
      // one).
      if (top && ((type != 14 && type != 15) || bytes == 0)) {
        fail("a top-level element (type " + std::to_string(type) + ", " + std::to_string(bytes) +
             " bytes) is not a variable: expected a non-empty array or compressed array");
      }
      if (type == 15)
        inflated(p + at, bytes, depth);
      else if (type == 14)
        matrix(p + at, bytes, depth);
      at += type == 15 ? bytes : pad8(bytes, n - at);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw FormatError("damaged MAT file: " + what, path_, 0);
  }
  std::uint32_t u32(const unsigned char* p) const {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return swap_ ? __builtin_bswap32(v) : v;
  }
  static std::size_t pad8(std::size_t bytes, std::size_t room) {
    return std::min(room, (bytes + 7) / 8 * 8);
  }

  void inflated(const unsigned char* p, std::size_t n, int depth) {
    constexpr std::size_t kLimit = std::size_t(1) << 31;  // 2 GiB of uncompressed variable
    std::string out;
    z_stream z{};
    if (inflateInit(&z) != Z_OK) fail("zlib failed to start");
    z.next_in = const_cast<unsigned char*>(p);
    z.avail_in = static_cast<uInt>(std::min<std::size_t>(n, UINT32_MAX));
    int rc = Z_OK;
    unsigned char buffer[1 << 16];
    while (rc == Z_OK) {
      z.next_out = buffer;
      z.avail_out = sizeof buffer;
      rc = inflate(&z, Z_NO_FLUSH);
      out.append(reinterpret_cast<const char*>(buffer), sizeof buffer - z.avail_out);
      if (out.size() > kLimit) rc = Z_MEM_ERROR;
      if (rc == Z_OK && z.avail_in == 0 && z.avail_out != 0) rc = Z_BUF_ERROR;
    }
    inflateEnd(&z);
    if (rc != Z_STREAM_END) fail("a compressed variable does not inflate");
    const auto* q = reinterpret_cast<const unsigned char*>(out.data());
    if (out.size() < 8 || u32(q) != 14 || u32(q + 4) == 0)
      fail("a compressed variable does not hold an array");
    elements(q, out.size(), depth + 1, false);
  }

  // miMATRIX: array flags, dimensions, name, then the class's data elements.
  void matrix(const unsigned char* p, std::size_t n, int depth) {
    if (n == 0) return;  // an empty array
    std::size_t at = 0;
    const auto sub = [&](std::uint32_t& type, const unsigned char*& data, std::size_t& bytes) {
      if (n - at < 8) fail("an array's sub-element is cut short");
      type = u32(p + at);
      if (type >> 16) {
        bytes = type >> 16;
        type &= 0xffff;
        if (bytes > 4) fail("a small data element claims more than 4 bytes");
        data = p + at + 4;
        at += 8;
        return;
      }
      bytes = u32(p + at + 4);
      at += 8;
      if (bytes > n - at) fail("an array's sub-element runs past its end");
      data = p + at;
      at += pad8(bytes, n - at);
    };
    std::uint32_t type;
    const unsigned char* data;
    std::size_t bytes;
    sub(type, data, bytes);  // array flags
    if (bytes < 8) fail("array flags are missing");
    const std::uint32_t cls = u32(data) & 0xff;
    const bool complex = (u32(data) & 0x800) != 0;
    // Function handles are read by libmatio as a run of further variables, and it leaks those it
    // read when a later one fails; crbm never reads them. Classes 1-15 and 17 (opaque objects,
    // which MATLAB files may hold beside data) are the format's; anything else is damage.
    if (cls == 16)
      throw FormatError(
          "holds a function handle (MAT class 16): crbm reads double or single "
          "matrices and cell arrays of them; save those in a file of their own",
          path_, 0);
    if (cls == 0 || cls > 17) fail("an array of unknown class " + std::to_string(cls));
    sub(type, data, bytes);  // dimensions (int32)
    if (type != 5 || bytes % 4 != 0 || bytes < 8) fail("array dimensions are not int32 pairs");
    const std::uint64_t columns = u32(data + 4);
    std::uint64_t count = 1;
    for (std::size_t i = 0; i < bytes; i += 4) {
      std::uint32_t d = u32(data + i);
      if (d > 0x7fffffffu) fail("a negative array dimension");
      count = d == 0
                  ? 0
                  : (count > (std::uint64_t(1) << 40) / d ? (std::uint64_t(1) << 40) : count * d);
    }
    if (cls != 5 && count > n)
      fail("an array claims " + std::to_string(count) + " elements in " + std::to_string(n) +
           " bytes");
    sub(type, data, bytes);      // the name
    if (cls == 2 || cls == 3) {  // struct / object: field name length, field names, the fields
      if (cls == 3) sub(type, data, bytes);  // class name
      sub(type, data, bytes);
      if (bytes < 4) fail("a struct's field name length is missing");
      const std::uint32_t len = u32(data);
      sub(type, data, bytes);
      if (len == 0 || bytes % len != 0) fail("a struct's field names do not match their length");
      if ((bytes / len) * count > n) fail("a struct claims more fields than its bytes hold");
    }
    if (cls == 1 || cls == 2 || cls == 3)
      elements(p + at, n - at, depth + 1, false);  // nested arrays
    if (cls == 5) {  // sparse: row indices, column starts (columns + 1 of them), real [and
                     // imaginary] values
      sub(type, data, bytes);
      if (type != 5 || bytes % 4) fail("a sparse array's row indices are not int32");
      sub(type, data, bytes);
      if (type != 5 || bytes % 4 || bytes / 4 != columns + 1)
        fail("a sparse array's column starts do not match its columns");
      sub(type, data, bytes);
      if (complex) sub(type, data, bytes);
    } else if (cls >= 4 && cls <= 15 &&
               (count > 0 || at < n)) {  // char and numeric: real [and imaginary] part
      sub(type, data, bytes);
      if (complex) sub(type, data, bytes);
    }
  }

  std::string path_;
  bool swap_;
};

void check_mat5(const std::string& path) {
  std::string bytes;
  try {
    bytes = read_file_bytes(path);
  } catch (const FormatError&) {
    throw;
  } catch (const Error& e) {
    throw FormatError(std::string("cannot open as a MAT file: ") + e.what(), path, 0);
  }
  if (bytes.size() < 128)
    throw FormatError("too short for a MAT file (" + std::to_string(bytes.size()) + " bytes)", path,
                      0);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const bool little = p[126] == 'I' && p[127] == 'M', big = p[126] == 'M' && p[127] == 'I';
  if (!little && !big)
    throw FormatError("not a MAT file (no endian indicator at byte 126)", path, 0);
  const unsigned version = little ? p[124] | (p[125] << 8) : (p[124] << 8) | p[125];
  if (version == 0x0200) return;  // v7.3: HDF5, checked by libhdf5
  Mat5Checker(path, big).elements(p + 128, bytes.size() - 128, 0, true);
}

MatFile open_mat(const std::string& path) {
  check_mat5(path);
  MatFile mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat)
    throw FormatError("cannot open as a MAT file (missing, unreadable or not MAT v5/v7.3)", path,
                      0);
  return mat;
}

// A 2-D real numeric matrix (column-major in the file) as a row-major sequence.
HostSequence matrix_sequence(matvar_t* var, const std::string& path, const std::string& what) {
  if (var->rank != 2 || var->isComplex || var->data == nullptr) {
    throw FormatError(what + " is not a real 2-D matrix", path, 0);
  }
  if (var->class_type != MAT_C_DOUBLE && var->class_type != MAT_C_SINGLE) {
    throw FormatError(what + " is not a double or single matrix", path, 0);
  }
  const std::int64_t rows = static_cast<std::int64_t>(var->dims[0]);
  const std::int64_t cols = static_cast<std::int64_t>(var->dims[1]);
  // The element count must match the bytes read (a damaged file can claim any dims).
  const std::size_t element = var->class_type == MAT_C_DOUBLE ? sizeof(double) : sizeof(float);
  if (var->dims[0] > (std::size_t(1) << 31) || var->dims[1] > (std::size_t(1) << 31) ||
      var->nbytes / element < static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)) {
    throw FormatError(what + " is damaged: " + std::to_string(rows) + "x" + std::to_string(cols) +
                          " elements in " + std::to_string(var->nbytes) + " bytes",
                      path, 0);
  }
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
        case MAT_C_DOUBLE:
          v = static_cast<const double*>(var->data)[src];
          break;
        default:
          v = static_cast<const float*>(var->data)[src];
          break;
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
    throw FormatError(
        "has no variable '" + variable + "' (it has: " + join_list(mat_variables(path)) + ")", path,
        0);
  }
  std::vector<HostSequence> out;
  if (var->class_type == MAT_C_CELL) {
    if (var->data_size == 0 || var->data == nullptr)
      throw FormatError(variable + " is an empty or damaged cell array", path, 0);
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
                            " has " + std::to_string(out[0].dim),
                        path, 0);
    }
  }
  return out;
}

void write_mat_sequences(const std::string& path, const std::string& variable,
                         const std::vector<HostSequence>& sequences) {
  if (variable.empty()) throw InvalidArgument("write_mat_sequences: empty variable name");
  // libmatio writes to a path: let it write into an anonymous in-memory file, then publish the
  // bytes with write_file_atomically (temp file + rename), so no half-written file appears.
  const int fd = ::memfd_create("crbm.mat", MFD_CLOEXEC);
  if (fd < 0) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  const std::string scratch = "/proc/self/fd/" + std::to_string(fd);
  {
    MatFile mat(Mat_CreateVer(scratch.c_str(), nullptr, MAT_FT_MAT5));
    if (!mat) throw Error("cannot write '" + path + "': libmatio could not create the file");
    std::size_t cell_dims[2] = {sequences.size(), 1};
    MatVar cell(Mat_VarCreate(variable.c_str(), MAT_C_CELL, MAT_T_CELL, 2, cell_dims, nullptr, 0));
    if (!cell) throw Error("cannot write '" + path + "': libmatio could not create the cell array");
    for (std::size_t i = 0; i < sequences.size(); ++i) {
      const HostSequence& s = sequences[i];
      std::vector<double> column_major(static_cast<std::size_t>(s.rows * s.dim));
      for (std::int64_t r = 0; r < s.rows; ++r) {
        for (std::int64_t c = 0; c < s.dim; ++c) {
          column_major[static_cast<std::size_t>(c * s.rows + r)] =
              s.frames[static_cast<std::size_t>(r * s.dim + c)];
        }
      }
      std::size_t dims[2] = {static_cast<std::size_t>(s.rows), static_cast<std::size_t>(s.dim)};
      matvar_t* m =
          Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, column_major.data(), 0);
      if (!m) throw Error("cannot write '" + path + "': libmatio could not create a matrix");
      Mat_VarSetCell(cell.get(), static_cast<int>(i), m);  // the cell array owns it now
    }
    if (Mat_VarWrite(mat.get(), cell.get(), MAT_COMPRESSION_NONE) != 0) {
      throw Error("cannot write '" + path + "': libmatio failed to write '" + variable + "'");
    }
  }
  std::string bytes;
  char buffer[1 << 16];
  for (off_t at = 0;;) {
    const ssize_t r = ::pread(fd, buffer, sizeof buffer, at);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw Error("cannot write '" + path + "': " + std::strerror(errno));
    if (r == 0) break;
    bytes.append(buffer, static_cast<std::size_t>(r));
    at += r;
  }
  write_file_atomically(path, bytes);
}

HostSequence parse_csv_sequence(const std::string& text, const std::string& source) {
  HostSequence s;
  s.name = source;
  if (text.find('\0') != std::string::npos)
    throw FormatError("binary data (NUL bytes) in a CSV file", source, 0);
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
      throw FormatError(
          std::to_string(row.size()) + " values where earlier rows have " + std::to_string(s.dim),
          source, line_no);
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
