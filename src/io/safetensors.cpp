// safetensors reading and writing, and moving model parameters in and out of it.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/io.hpp"
#include "crbm/version.hpp"

namespace crbm {
namespace {

constexpr std::uint64_t kMaxHeader = 100u << 20;  // 100 MiB of JSON is certainly not ours

std::uint64_t read_u64_le(const std::string& s) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i)
    v = (v << 8) | static_cast<unsigned char>(s[static_cast<std::size_t>(i)]);
  return v;
}

}  // namespace

const TensorRecord& SafetensorsFile::find(const std::string& name,
                                          const std::string& source) const {
  for (const auto& t : tensors) {
    if (t.name == name) return t;
  }
  throw FormatError("missing tensor '" + name + "'", source, 0);
}

std::string serialize_safetensors(const SafetensorsFile& file) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!file.metadata.empty()) {
    nlohmann::ordered_json meta = nlohmann::ordered_json::object();
    for (const auto& [k, v] : file.metadata) meta[k] = v;
    header["__metadata__"] = meta;
  }
  std::uint64_t offset = 0;
  for (const auto& t : file.tensors) {
    const std::uint64_t bytes = t.data.size() * 4;
    header[t.name] = {
        {"dtype", "F32"}, {"shape", {t.rows, t.cols}}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string json = header.dump();
  while ((json.size() + 8) % 8 != 0) json.push_back(' ');  // align the data to 8 bytes
  std::string out(8, '\0');
  const std::uint64_t n = json.size();
  for (int i = 0; i < 8; ++i)
    out[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  out += json;
  out.reserve(out.size() + offset);
  for (const auto& t : file.tensors) {
    out.append(reinterpret_cast<const char*>(t.data.data()),
               t.data.size() * 4);  // little-endian host
  }
  return out;
}

SafetensorsFile parse_safetensors(const std::string& bytes, const std::string& source) {
  const auto fail = [&](const std::string& what) -> FormatError {
    return FormatError("not a valid safetensors file: " + what, source, 0);
  };
  if (bytes.size() < 8) throw fail("shorter than its 8-byte header length");
  const std::uint64_t n = read_u64_le(bytes);
  if (n < 2 || n > kMaxHeader || n > bytes.size() - 8) {
    throw fail("header length " + std::to_string(n) + " does not fit a file of " +
               std::to_string(bytes.size()) + " bytes");
  }
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8,
                                   bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("the header is not JSON (") + e.what() + ")");
  }
  if (!header.is_object()) throw fail("the header is not a JSON object");
  const std::uint64_t data_size = bytes.size() - 8 - n;
  const char* data = bytes.data() + 8 + n;
  SafetensorsFile file;
  struct Span {
    std::uint64_t begin, end;
    std::string name;
  };
  std::vector<Span> spans;
  for (auto it = header.begin(); it != header.end(); ++it) {
    if (it.key() == "__metadata__") {
      if (!it->is_object()) throw fail("__metadata__ is not an object");
      for (auto m = it->begin(); m != it->end(); ++m) {
        if (!m->is_string()) throw fail("metadata '" + m.key() + "' is not a string");
        file.metadata[m.key()] = m->get<std::string>();
      }
      continue;
    }
    const std::string& name = it.key();
    const auto& info = *it;
    if (!info.is_object() || !info.contains("dtype") || !info.contains("shape") ||
        !info.contains("data_offsets")) {
      throw fail("tensor '" + name + "' lacks dtype, shape or data_offsets");
    }
    if (!info["dtype"].is_string() || info["dtype"].get<std::string>() != "F32") {
      throw fail("tensor '" + name + "' has dtype " + info["dtype"].dump() +
                 "; crbm reads F32 only");
    }
    const auto& shape = info["shape"];
    if (!shape.is_array() || shape.size() > 2)
      throw fail("tensor '" + name + "' shape is not 0-2 dims");
    std::int64_t dims[2] = {1, 1};
    for (std::size_t i = 0; i < shape.size(); ++i) {
      if (!shape[i].is_number_unsigned() || shape[i].get<std::uint64_t>() > (1ull << 31)) {
        throw fail("tensor '" + name + "' has a bad shape " + shape.dump());
      }
      dims[shape.size() == 1 ? 1 : i] = shape[i].get<std::int64_t>();
    }
    const auto& off = info["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() ||
        !off[1].is_number_unsigned()) {
      throw fail("tensor '" + name + "' has bad data_offsets");
    }
    const std::uint64_t begin = off[0].get<std::uint64_t>(), end = off[1].get<std::uint64_t>();
    const std::uint64_t need =
        static_cast<std::uint64_t>(dims[0]) * static_cast<std::uint64_t>(dims[1]) * 4;
    if (begin > end || end > data_size) {
      throw fail("tensor '" + name + "' data [" + std::to_string(begin) + ", " +
                 std::to_string(end) + ") lies outside the " + std::to_string(data_size) +
                 " data bytes");
    }
    if (end - begin != need) {
      throw fail("tensor '" + name + "' has " + std::to_string(end - begin) + " bytes for shape " +
                 shape.dump());
    }
    TensorRecord t;
    t.name = name;
    t.rows = dims[0];
    t.cols = dims[1];
    t.data.resize(static_cast<std::size_t>(need / 4));
    if (need) std::memcpy(t.data.data(), data + begin, need);
    for (float v : t.data) {
      if (!std::isfinite(v)) throw fail("tensor '" + name + "' holds NaN or Inf");
    }
    spans.push_back({begin, end, name});
    file.tensors.push_back(std::move(t));
  }
  std::sort(spans.begin(), spans.end(),
            [](const Span& a, const Span& b) { return a.begin < b.begin; });
  for (std::size_t i = 1; i < spans.size(); ++i) {
    if (spans[i].begin < spans[i - 1].end) {
      throw fail("tensors '" + spans[i - 1].name + "' and '" + spans[i].name + "' overlap");
    }
  }
  return file;
}

void write_safetensors(const std::string& path, const SafetensorsFile& file) {
  write_file_atomically(path, serialize_safetensors(file));
}

SafetensorsFile read_safetensors(const std::string& path) {
  return parse_safetensors(read_file_bytes(path), path);
}

TensorRecord download_record(Backend& backend, const std::string& name, const Tensor& t) {
  TensorRecord r;
  r.name = name;
  r.rows = t.rows();
  r.cols = t.cols();
  r.data = backend.download(t);
  return r;
}

void upload_record(Backend& backend, const TensorRecord& record, const Tensor& dst,
                   const std::string& source) {
  if (record.rows != dst.rows() || record.cols != dst.cols()) {
    throw FormatError("tensor '" + record.name + "' is " + std::to_string(record.rows) + "x" +
                          std::to_string(record.cols) + ", the model needs " +
                          std::to_string(dst.rows()) + "x" + std::to_string(dst.cols()),
                      source, 0);
  }
  backend.upload(dst, record.data.data(), record.data.size());
}

SafetensorsFile model_to_safetensors(const Model& model) {
  SafetensorsFile file;
  file.metadata["crbm.model"] = model.type();
  file.metadata["crbm.version"] = CRBM_VERSION_STRING;
  for (const auto& [k, v] : model.hyperparameters()) file.metadata["crbm.hyper." + k] = v;
  for (const auto& p : model.parameters()) {
    file.tensors.push_back(download_record(model.backend(), p.name, p.value));
    if (!p.shared_as.empty()) file.metadata["crbm.shared." + p.name] = p.shared_as;
  }
  return file;
}

void load_parameters(Model& model, const SafetensorsFile& file, const std::string& source) {
  const auto type = file.metadata.find("crbm.model");
  if (type == file.metadata.end()) throw FormatError("not a crbm file (no crbm.model)", source, 0);
  if (type->second != model.type()) {
    throw FormatError("holds a " + type->second + ", not a " + model.type(), source, 0);
  }
  for (auto& p : model.parameters()) {
    upload_record(model.backend(), file.find(p.name, source), p.value, source);
  }
}

}  // namespace crbm
