// Whole-or-absent files: temporary, checked writes, rename (see atomic_file.h).
#include "util/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "util/error.h"

namespace beamcast {
namespace fs = std::filesystem;
namespace {

// Longer names are cut in the temporary's name, so that it stays within the
// 255 bytes a file name may have however long the target's is.
constexpr size_t kTempNameStem = 100;
constexpr size_t kMaxFileName = 255;

[[noreturn]] void io_error(const std::string& path, const std::string& what) {
  throw Error(ErrorKind::Io, (path.empty() ? std::string("(empty path)") : path) + ": " + what);
}

std::string errno_text(int e) { return std::strerror(e); }

// --- the short-write hook ----------------------------------------------------

std::atomic<int64_t> g_limit{-1};    // bytes the process may still write; < 0: no limit
std::once_flag g_limit_from_env;

void read_limit_from_env() {
  std::call_once(g_limit_from_env, [] {
    if (const char* v = std::getenv("BEAMCAST_TEST_WRITE_LIMIT"); v && *v) g_limit = std::strtoll(v, nullptr, 10);
  });
}

// How many of `want` bytes the hook lets through (all of them without a limit).
size_t take_from_limit(size_t want) {
  int64_t left = g_limit.load();
  while (left >= 0) {
    const int64_t n = std::min<int64_t>(left, static_cast<int64_t>(want));
    if (g_limit.compare_exchange_weak(left, left - n)) return static_cast<size_t>(n);
  }
  return want;
}

// Writes all of `bytes` to `fd`; false with errno set on a failed or short write.
bool write_all(int fd, std::string_view bytes) {
  read_limit_from_env();
  const char* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const size_t n = take_from_limit(left);
    if (n == 0) {
      errno = ENOSPC;
      return false;
    }
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (w == 0) {  // a write that makes no progress would loop for ever
      errno = EIO;
      return false;
    }
    p += w;
    left -= static_cast<size_t>(w);
  }
  return true;
}

// The file a write to `path` replaces: a symbolic link to a regular file is
// followed, so the link survives the rename.
std::string resolve_target(const std::string& path) {
  struct stat ls {}, st {};
  if (::lstat(path.c_str(), &ls) == 0 && S_ISLNK(ls.st_mode) && ::stat(path.c_str(), &st) == 0 &&
      S_ISREG(st.st_mode)) {
    std::error_code ec;
    fs::path real = fs::canonical(path, ec);
    if (!ec) return real.string();
  }
  return path;
}

// The descriptor a path names when it is one of this process's open files
// (/dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N), else -1. These are
// written through the descriptor itself: reopening the file behind
// `> log.txt` would start at its beginning, and renaming over it would cut
// it from the shell's redirection.
int descriptor_of(const std::string& path) {
  const std::string p = fs::path(path).lexically_normal().string();
  if (p == "/dev/stdout") return 1;
  if (p == "/dev/stderr") return 2;
  for (const char* prefix : {"/dev/fd/", "/proc/self/fd/"}) {
    const std::string pre = prefix;
    if (p.size() > pre.size() && p.size() <= pre.size() + 9 && p.compare(0, pre.size(), pre) == 0 &&
        p.find_first_not_of("0123456789", pre.size()) == std::string::npos)  // 9 digits: an int
      return std::atoi(p.c_str() + pre.size());
  }
  return -1;
}

bool writable_descriptor(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  return flags >= 0 && ((flags & O_ACCMODE) == O_WRONLY || (flags & O_ACCMODE) == O_RDWR);
}

fs::path folder_of(const std::string& path) {
  fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

std::atomic<unsigned> g_counter{0};

std::string unique_suffix() { return std::to_string(::getpid()) + "-" + std::to_string(g_counter++); }

void check_file_name(const std::string& path) {
  if (path.empty()) io_error(path, "an output path is empty");
  const fs::path p(path);
  const std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") io_error(path, "names a folder, not a file");
  if (name.size() > kMaxFileName) io_error(path, "the file name is longer than 255 bytes");
}

}  // namespace

void set_write_limit_for_testing(int64_t bytes) {
  read_limit_from_env();  // so a later first write does not overwrite this with the environment's
  g_limit = bytes;
}

void check_output_path(const std::string& path) {
  check_file_name(path);
  if (const int fd = descriptor_of(path); fd >= 0) {
    if (!writable_descriptor(fd)) io_error(path, "is not open for writing");
    return;
  }
  const std::string target = resolve_target(path);
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) io_error(path, "is a folder, not a file");
    if (::access(target.c_str(), W_OK) != 0) io_error(path, "is not writable: " + errno_text(errno));
    if (!S_ISREG(st.st_mode)) return;  // a stream is written in place
  }
  // The nearest folder that exists on the way to the file; missing ones
  // below it are created when the file is written.
  fs::path folder = folder_of(target);
  for (;;) {
    if (::stat(folder.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) io_error(path, folder.string() + " is not a folder");
      break;
    }
    if (errno != ENOENT && errno != ENOTDIR) io_error(path, folder.string() + ": " + errno_text(errno));
    const fs::path up = folder.parent_path();
    if (up.empty() || up == folder) {
      folder = up.empty() ? fs::path(".") : up;
      if (::stat(folder.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) io_error(path, "no folder on its way exists");
      break;
    }
    folder = up;
  }
  // Try it: permissions, read-only mounts and file systems such as /proc
  // each refuse in their own way, and creating a file asks all of them.
  const fs::path probe = folder / (".beamcast-probe-" + unique_suffix());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) io_error(path, "cannot create files in " + folder.string() + ": " + errno_text(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

OutputFiles::~OutputFiles() {
  for (const Staged& s : staged_)
    if (!s.temp.empty()) ::unlink(s.temp.c_str());
}

void OutputFiles::stage(const std::string& path, std::string_view bytes) {
  check_file_name(path);
  Staged s;
  s.target = path;
  s.fd = descriptor_of(path);
  if (s.fd >= 0) {  // a stream of this process: written at commit
    s.stream_bytes.assign(bytes);
    staged_.push_back(std::move(s));
    return;
  }
  s.final = resolve_target(path);
  struct stat st {};
  const bool exists = ::stat(s.final.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) io_error(path, "is a folder, not a file");
  if (exists && !S_ISREG(st.st_mode)) {  // a stream: written at commit
    s.stream_bytes.assign(bytes);
    staged_.push_back(std::move(s));
    return;
  }
  const fs::path folder = folder_of(s.final);
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) io_error(path, "cannot create the folder " + folder.string() + ": " + ec.message());

  std::string name = fs::path(s.final).filename().string();
  if (name.size() > kTempNameStem) name.resize(kTempNameStem);
  s.temp = (folder / ("." + name + ".tmp-" + unique_suffix())).string();
  const int fd = ::open(s.temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int e = errno;
    io_error(path, "cannot create a temporary file in " + folder.string() + ": " + errno_text(e));
  }
  staged_.push_back(s);  // from here on the destructor removes the temporary
  if (exists && keep_permissions_) (void)::fchmod(fd, st.st_mode & 07777);
  // fsync: some file systems (NFS, quotas) report a full disk only there, and
  // without it a crash after the rename can leave an empty file.
  if (!write_all(fd, bytes) || ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    io_error(path, errno_text(e) + "; no file was replaced");
  }
  if (::close(fd) != 0) io_error(path, errno_text(errno) + "; no file was replaced");
}

void OutputFiles::commit() {
  // Streams first: they are the likelier to fail (a closed pipe, /dev/full),
  // and until the renames nothing has been replaced.
  for (const Staged& s : staged_) {
    if (!s.temp.empty()) continue;
    if (s.fd >= 0) {
      std::fflush(nullptr);  // what stdio holds for the descriptor goes first
      if (!write_all(s.fd, s.stream_bytes)) io_error(s.target, errno_text(errno) + "; no file was replaced");
      continue;
    }
    // No O_TRUNC: a device or a pipe has nothing to cut.
    const int fd = ::open(s.final.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) io_error(s.target, errno_text(errno) + "; no file was replaced");
    if (!write_all(fd, s.stream_bytes)) {
      const int e = errno;
      ::close(fd);
      io_error(s.target, errno_text(e) + "; no file was replaced");
    }
    if (::close(fd) != 0) io_error(s.target, errno_text(errno) + "; no file was replaced");
  }
  for (Staged& s : staged_) {
    if (s.temp.empty()) continue;
    if (::rename(s.temp.c_str(), s.final.c_str()) != 0) io_error(s.target, "cannot replace it: " + errno_text(errno));
    s.temp.clear();
  }
  staged_.clear();
}

void write_file_atomically(const std::string& path, std::string_view bytes) {
  OutputFiles files;
  files.stage(path, bytes);
  files.commit();
}

bool write_cache_file(const std::string& path, std::string_view bytes) noexcept {
  try {
    // Only entries live at entry paths, so whatever else is there (a folder,
    // a pipe, a link) is damage to remove, not a stream to write into.
    struct stat ls {};
    if (::lstat(path.c_str(), &ls) == 0 && !S_ISREG(ls.st_mode)) {
      std::error_code ec;
      fs::remove_all(path, ec);
      if (ec) return false;
    }
    OutputFiles files(/*keep_permissions=*/false);
    files.stage(path, bytes);
    files.commit();
    return true;
  } catch (...) {
    return false;
  }
}

}  // namespace beamcast
