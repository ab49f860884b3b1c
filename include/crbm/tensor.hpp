// Tensor: a row-major matrix of float32 (or int32 indices) living on one backend.
//
// A tensor is a shared device buffer plus an element offset and a shape. Row ranges are views of
// the same buffer (no copy); a view keeps the buffer alive. Data moves only through the backend's
// explicit upload / download calls.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "crbm/export.hpp"

namespace crbm {

class Backend;

/// Element type of a tensor: float32 for values, int32 for frame indices.
enum class DType : std::uint8_t { kF32, kI32 };

CRBM_API const char* dtype_name(DType type);

/// Storage owned by a backend. Backends derive from it (host memory, a cl_mem, ...).
class CRBM_API Buffer {
 public:
  Buffer(const Backend* owner, std::size_t bytes) : owner_(owner), bytes_(bytes) {}
  virtual ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  const Backend* owner() const { return owner_; }
  std::size_t bytes() const { return bytes_; }

 private:
  const Backend* owner_;
  std::size_t bytes_;
};

/// A rows x cols row-major matrix on one backend, contiguous (leading dimension = cols).
/// Copying a Tensor copies the handle, not the data.
class CRBM_API Tensor {
 public:
  Tensor() = default;
  Tensor(std::shared_ptr<Buffer> buffer, std::size_t offset, std::int64_t rows, std::int64_t cols,
         DType dtype);

  std::int64_t rows() const { return rows_; }
  std::int64_t cols() const { return cols_; }
  /// Number of elements, rows * cols.
  std::int64_t size() const { return rows_ * cols_; }
  DType dtype() const { return dtype_; }
  /// Offset of element (0, 0) in the buffer, in elements.
  std::size_t offset() const { return offset_; }
  bool empty() const { return buffer_ == nullptr; }
  const Backend* backend() const { return buffer_ ? buffer_->owner() : nullptr; }
  Buffer* buffer() const { return buffer_.get(); }

  /// Rows [first, first + count) as a view sharing this tensor's storage.
  Tensor rows(std::int64_t first, std::int64_t count) const;
  /// Row i as a 1 x cols view.
  Tensor row(std::int64_t i) const { return rows(i, 1); }
  /// The same elements seen as rows x cols (rows * cols must equal size()).
  Tensor reshaped(std::int64_t rows, std::int64_t cols) const;

  /// The first rows * cols elements seen as a rows x cols matrix (workspaces of varying shape).
  Tensor view(std::int64_t rows, std::int64_t cols) const;

  /// "17x33 f32" style description for error messages.
  std::string describe() const;

 private:
  std::shared_ptr<Buffer> buffer_;
  std::size_t offset_ = 0;
  std::int64_t rows_ = 0;
  std::int64_t cols_ = 0;
  DType dtype_ = DType::kF32;
};

}  // namespace crbm
