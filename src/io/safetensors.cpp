// safetensors reading and writing, and moving model parameters in and out of it.
#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <random>
#include <nlohmann/json.hpp>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/version.hpp"

namespace crbm {
namespace {

constexpr std::uint64_t kMaxHeader = 100u << 20;  // 100 MiB of JSON is certainly not ours

std::uint64_t read_u64_le(const std::string& s) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[static_cast<std::size_t>(i)]);
  return v;
}

}  // namespace

const TensorRecord& SafetensorsFile::find(const std::string& name, const std::string& source) const {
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
    header[t.name] = {{"dtype", "F32"},
                      {"shape", {t.rows, t.cols}},
                      {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string json = header.dump();
  while ((json.size() + 8) % 8 != 0) json.push_back(' ');  // align the data to 8 bytes
  std::string out(8, '\0');
  const std::uint64_t n = json.size();
  for (int i = 0; i < 8; ++i) out[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  out += json;
  out.reserve(out.size() + offset);
  for (const auto& t : file.tensors) {
    out.append(reinterpret_cast<const char*>(t.data.data()), t.data.size() * 4);  // little-endian host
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
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("the header is not JSON (") + e.what() + ")");
  }
  if (!header.is_object()) throw fail("the header is not a JSON object");
  const std::uint64_t data_size = bytes.size() - 8 - n;
  const char* data = bytes.data() + 8 + n;
  SafetensorsFile file;
  struct Span { std::uint64_t begin, end; std::string name; };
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
    if (!shape.is_array() || shape.size() > 2) throw fail("tensor '" + name + "' shape is not 0-2 dims");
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
    const std::uint64_t need = static_cast<std::uint64_t>(dims[0]) * static_cast<std::uint64_t>(dims[1]) * 4;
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
  std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.begin < b.begin; });
  for (std::size_t i = 1; i < spans.size(); ++i) {
    if (spans[i].begin < spans[i - 1].end) {
      throw fail("tensors '" + spans[i - 1].name + "' and '" + spans[i].name + "' overlap");
    }
  }
  return file;
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw Error("cannot read '" + path + "'");
  return buf.str();
}

namespace {

bool write_all(int fd, const std::string& bytes) {
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    done += static_cast<std::size_t>(w);
  }
  return ::fsync(fd) == 0;
}

// Temp files are named <path>.tmp.<pid>.<random>: the pid says whose they are, so that the next
// write of the same path can remove those of processes that no longer exist.
std::string temp_prefix(const std::string& path) { return path + ".tmp."; }

std::string random_suffix() {
  static thread_local std::mt19937_64 gen{std::random_device{}() ^
                                          (std::uint64_t(::getpid()) << 32)};
  static const char kChars[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  std::string out(8, 'x');
  for (auto& c : out) c = kChars[gen() % (sizeof kChars - 1)];
  return out;
}

// Removes <path>.tmp.<pid>.* left by processes that were killed while writing path.
void remove_stale_temps(const std::string& dir, const std::string& path) {
  const std::string prefix = temp_prefix(path.substr(path.rfind('/') + 1));
  DIR* d = ::opendir(dir.c_str());
  if (!d) return;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    const auto dot = rest.find('.');
    if (dot == std::string::npos || dot == 0 || rest.find_first_not_of("0123456789") != dot) continue;
    const long pid = std::strtol(rest.substr(0, dot).c_str(), nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      ::unlink((dir + "/" + name).c_str());
    }
  }
  ::closedir(d);
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const auto slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    throw Error("cannot write '" + path + "': folder '" + dir + "' does not exist");
  }
  remove_stale_temps(dir, path);
  // The bytes go to an unnamed file in the target folder (O_TMPFILE), which gets a name only
  // once complete and synced, and at once replaces `path` by rename: a process killed at any
  // moment leaves the old file or the new one, and a temp file only when killed between the
  // link and the rename (a few microseconds; the next write of `path` removes it). Where the
  // file system has no O_TMPFILE, a named temp file does the same, and a kill while it is being
  // written leaves it behind (until the next write).
  const std::string stem = temp_prefix(path) + std::to_string(::getpid()) + ".";
  std::string name;
  const auto fail = [&](int err, bool named) {
    if (named) ::unlink(name.c_str());
    throw Error("cannot write '" + path + "': " + std::strerror(err));
  };
#ifdef O_TMPFILE
  const int anon = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  if (anon >= 0) {
    bool ok = write_all(anon, bytes);
    int err = errno;
    if (ok) {
      const std::string proc = "/proc/self/fd/" + std::to_string(anon);
      for (int attempt = 0;; ++attempt) {  // a fresh name: linkat never replaces a file
        name = stem + random_suffix();
        ok = ::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0;
        err = errno;
        if (ok || err != EEXIST || attempt == 100) break;
      }
    }
    ::close(anon);
    if (!ok) fail(err, false);
  } else
#endif
  {
    std::vector<char> templ;
    const std::string t = stem + "XXXXXX";
    templ.assign(t.begin(), t.end());
    templ.push_back('\0');
    const int fd = ::mkstemp(templ.data());
    if (fd < 0) fail(errno, false);
    name = templ.data();
    const bool ok = write_all(fd, bytes);
    const int err = errno;
    if ((::close(fd) != 0 || !ok)) fail(ok ? errno : err, true);
  }
  if (std::rename(name.c_str(), path.c_str()) != 0) fail(errno, true);
  // Make the rename itself durable.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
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
