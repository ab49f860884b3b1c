#include "program_cache.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "crbm/error.hpp"
#include "crbm/log.hpp"
#include "crbm/version.hpp"

namespace crbm::opencl {
namespace {

constexpr char kMagic[8] = {'C', 'R', 'B', 'M', 'C', 'L', 'B', '1'};

std::uint64_t fnv1a(const std::string& data, std::uint64_t h) {
  for (unsigned char c : data) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

bool make_dirs(const std::string& path) {
  std::string partial;
  std::stringstream in(path);
  std::string part;
  if (!path.empty() && path[0] == '/') partial = "/";
  while (std::getline(in, part, '/')) {
    if (part.empty()) continue;
    partial += part + "/";
    if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) return false;
  }
  return true;
}

}  // namespace

std::string hash_hex(const std::string& data) {
  const std::uint64_t a = fnv1a(data, 0xcbf29ce484222325ULL);
  const std::uint64_t b = fnv1a(data, 0x84222325cbf29ce4ULL ^ data.size());
  char out[33];
  std::snprintf(out, sizeof out, "%016llx%016llx", static_cast<unsigned long long>(a),
                static_cast<unsigned long long>(b));
  return out;
}

std::string disk_cache_dir(const std::string& dir) {
  if (dir.empty()) return {};
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) {
      throw InvalidArgument(
          "the kernel cache folder '" + dir +
          "' (kernel_cache_dir, CRBM_CL_CACHE_DIR) exists but is not a directory");
    }
  } else if (!make_dirs(dir)) {
    throw InvalidArgument(
        "the kernel cache folder '" + dir +
        "' (kernel_cache_dir, CRBM_CL_CACHE_DIR) cannot be created: " + std::strerror(errno));
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw InvalidArgument("the kernel cache folder '" + dir +
                          "' (kernel_cache_dir, CRBM_CL_CACHE_DIR) is not writable");
  }
  return dir;
}

ProgramCache::ProgramCache(cl_context context, cl_device_id device, const std::string& cache_dir)
    : context_(context), device_(device), cache_dir_(disk_cache_dir(cache_dir)) {
  cl_platform_id platform = nullptr;
  clGetDeviceInfo(device, CL_DEVICE_PLATFORM, sizeof platform, &platform, nullptr);
  device_key_ = device_string(device, CL_DEVICE_NAME) + "|" +
                device_string(device, CL_DEVICE_VERSION) + "|" +
                device_string(device, CL_DRIVER_VERSION) + "|" +
                (platform ? platform_string(platform, CL_PLATFORM_VERSION) : std::string()) +
                "|crbm " CRBM_VERSION_STRING;
}

ProgramCache::~ProgramCache() {
  for (auto& [key, program] : programs_) {
    if (clReleaseProgram(program) != CL_SUCCESS) {
      log(LogLevel::kWarn, "clReleaseProgram failed while destroying the program cache");
    }
  }
}

std::string ProgramCache::build_log(cl_program program) const {
  size_t size = 0;
  clGetProgramBuildInfo(program, device_, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size);
  std::string text(size, '\0');
  if (size)
    clGetProgramBuildInfo(program, device_, CL_PROGRAM_BUILD_LOG, size, text.data(), nullptr);
  while (!text.empty() && (text.back() == '\0' || text.back() == '\n')) text.pop_back();
  return text;
}

cl_program ProgramCache::get(const std::string& source, const std::string& options) {
  const std::string key = hash_hex(source + '\0' + options);
  if (auto it = programs_.find(key); it != programs_.end()) {
    last_origin_ = "memory";
    return it->second;
  }
  const auto start = std::chrono::steady_clock::now();
  const std::string& dir = cache_dir_;
  std::string path;
  cl_program program = nullptr;
  if (!dir.empty()) {
    path = dir + "/crbm-" + hash_hex(source + '\0' + options + '\0' + device_key_) + ".clbin";
    program = load_from_disk(path, options);
    if (program) last_origin_ = "disk";
  }
  if (!program) {
    program = build_from_source(source, options);
    last_origin_ = "source";
    if (!path.empty()) store_on_disk(path, program);
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  log(LogLevel::kDebug, "OpenCL program ", key.substr(0, 8), " ready from ", last_origin_, " in ",
      ms, " ms");
  programs_[key] = program;
  return program;
}

cl_program ProgramCache::build_from_source(const std::string& source, const std::string& options) {
  const char* text = source.c_str();
  const size_t length = source.size();
  cl_int status = CL_SUCCESS;
  cl_program program = clCreateProgramWithSource(context_, 1, &text, &length, &status);
  if (status != CL_SUCCESS)
    throw_device_error(status, "clCreateProgramWithSource", __FILE__, __LINE__);
  status = clBuildProgram(program, 1, &device_, options.c_str(), nullptr, nullptr);
  if (status != CL_SUCCESS) {
    const std::string log_text = build_log(program);
    clReleaseProgram(program);
    throw BuildError("OpenCL kernel build failed (" + std::string(error_name(status)) +
                         ", options '" + options + "'):\n" + log_text,
                     log_text);
  }
  return program;
}

cl_program ProgramCache::load_from_disk(const std::string& path, const std::string& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return nullptr;
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto reject = [&](const char* why) -> cl_program {
    log(LogLevel::kWarn, "kernel cache entry ", path, " ", why, "; rebuilding it");
    return nullptr;
  };
  if (data.size() < 8 + 8 + 32 || std::memcmp(data.data(), kMagic, 8) != 0) {
    return reject("has no valid header");
  }
  std::uint64_t size = 0;
  std::memcpy(&size, data.data() + 8, 8);
  if (size != data.size() - 48) return reject("has the wrong length");
  const std::string binary = data.substr(48);
  if (hash_hex(binary) != data.substr(16, 32)) return reject("fails its checksum");
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(binary.data());
  const size_t length = binary.size();
  cl_int binary_status = CL_SUCCESS;
  cl_int status = CL_SUCCESS;
  cl_program program =
      clCreateProgramWithBinary(context_, 1, &device_, &length, &bytes, &binary_status, &status);
  if (status != CL_SUCCESS || binary_status != CL_SUCCESS) {
    if (program) clReleaseProgram(program);
    return reject("is not accepted by the driver");
  }
  if (clBuildProgram(program, 1, &device_, options.c_str(), nullptr, nullptr) != CL_SUCCESS) {
    clReleaseProgram(program);
    return reject("does not build");
  }
  return program;
}

void ProgramCache::store_on_disk(const std::string& path, cl_program program) {
  size_t size = 0;
  if (clGetProgramInfo(program, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, nullptr) !=
          CL_SUCCESS ||
      size == 0) {
    log(LogLevel::kDebug, "the driver gives no program binary; not caching ", path);
    return;
  }
  std::string binary(size, '\0');
  unsigned char* out = reinterpret_cast<unsigned char*>(binary.data());
  if (clGetProgramInfo(program, CL_PROGRAM_BINARIES, sizeof out, &out, nullptr) != CL_SUCCESS)
    return;
  std::string tmp = path + ".tmp.XXXXXX";
  std::vector<char> name(tmp.begin(), tmp.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    log(LogLevel::kWarn, "cannot write the kernel cache in ", path, ": ", std::strerror(errno));
    return;
  }
  const std::uint64_t length = binary.size();
  std::string file(kMagic, 8);
  file.append(reinterpret_cast<const char*>(&length), 8);
  file += hash_hex(binary);
  file += binary;
  bool ok = true;
  for (std::size_t done = 0; ok && done < file.size();) {
    const ssize_t n = ::write(fd, file.data() + done, file.size() - done);
    if (n <= 0)
      ok = false;
    else
      done += static_cast<std::size_t>(n);
  }
  ok = ok && ::fsync(fd) == 0;
  ok = (::close(fd) == 0) && ok;
  if (!ok || std::rename(name.data(), path.c_str()) != 0) {
    ::unlink(name.data());
    log(LogLevel::kWarn, "writing the kernel cache entry ", path, " failed");
  }
}

}  // namespace crbm::opencl
