#include "crbm/tensor.hpp"

#include <utility>

#include "crbm/error.hpp"

namespace crbm {

const char* dtype_name(DType type) { return type == DType::kF32 ? "f32" : "i32"; }

Buffer::~Buffer() = default;

Tensor::Tensor(std::shared_ptr<Buffer> buffer, std::size_t offset, std::int64_t rows,
               std::int64_t cols, DType dtype)
    : buffer_(std::move(buffer)), offset_(offset), rows_(rows), cols_(cols), dtype_(dtype) {
  if (rows < 0 || cols < 0) {
    throw InvalidArgument("Tensor: negative shape " + std::to_string(rows) + "x" +
                          std::to_string(cols));
  }
  if (buffer_ && (offset_ + static_cast<std::size_t>(rows * cols)) * 4 > buffer_->bytes()) {
    throw InvalidArgument("Tensor: " + describe() + " at offset " + std::to_string(offset_) +
                          " does not fit in a buffer of " + std::to_string(buffer_->bytes()) +
                          " bytes");
  }
}

Tensor Tensor::rows(std::int64_t first, std::int64_t count) const {
  if (first < 0 || count < 0 || first + count > rows_) {
    throw InvalidArgument("Tensor::rows(" + std::to_string(first) + ", " + std::to_string(count) +
                          ") is outside a " + describe() + " tensor");
  }
  return Tensor(buffer_, offset_ + static_cast<std::size_t>(first * cols_), count, cols_, dtype_);
}

Tensor Tensor::reshaped(std::int64_t rows, std::int64_t cols) const {
  if (rows < 0 || cols < 0 || rows * cols != size()) {
    throw InvalidArgument("Tensor::reshaped(" + std::to_string(rows) + ", " + std::to_string(cols) +
                          ") changes the size of a " + describe() + " tensor");
  }
  return Tensor(buffer_, offset_, rows, cols, dtype_);
}

Tensor Tensor::view(std::int64_t rows, std::int64_t cols) const {
  if (rows < 0 || cols < 0 || rows * cols > size()) {
    throw InvalidArgument("Tensor::view(" + std::to_string(rows) + ", " + std::to_string(cols) +
                          ") is larger than a " + describe() + " tensor");
  }
  return Tensor(buffer_, offset_, rows, cols, dtype_);
}

std::string Tensor::describe() const {
  return std::to_string(rows_) + "x" + std::to_string(cols_) + " " + dtype_name(dtype_);
}

}  // namespace crbm
