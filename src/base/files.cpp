// Reading whole files and writing them atomically (temp file + fsync + rename).
#include "crbm/files.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "crbm/error.hpp"

namespace crbm {

void check_output_file(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) {
    throw InvalidArgument("cannot write '" + path + "': folder '" + parent.string() +
                          "' does not exist");
  }
  if (fs::is_directory(path)) throw InvalidArgument("cannot write '" + path + "': it is a folder");
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    // A path that names no file is the caller's mistake (the C API's INVALID_ARGUMENT); other
    // failures (permissions, I/O) are not.
    if (err == ENOENT || err == ENOTDIR) {
      throw InvalidArgument("cannot open '" + path + "': " + std::strerror(err));
    }
    throw Error("cannot open '" + path + "': " + std::strerror(err));
  }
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
    if (dot == std::string::npos || dot == 0 || rest.find_first_not_of("0123456789") != dot)
      continue;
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
  const std::string dir =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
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
    struct stat now {};
    if (err == ENOENT && ::stat(dir.c_str(), &now) != 0) {  // removed while the program ran
      throw Error("cannot write '" + path + "': folder '" + dir + "' does not exist (any more)");
    }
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

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace crbm
