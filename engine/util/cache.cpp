// The shared on-disk cache folder, key hash and entry format (see cache.h).
#include "util/cache.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "util/atomic_file.h"

namespace beamcast {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kEntryMagic = "BCCACHE1";

void put_u64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

// Reads a u64 at `pos` if 8 bytes are left, advancing `pos`.
bool get_u64(std::string_view in, size_t& pos, uint64_t& v) {
  if (in.size() - pos < 8) return false;
  v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(in[pos + i])) << (8 * i);
  pos += 8;
  return true;
}

}  // namespace

uint64_t fnv1a(const void* data, size_t n, uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;  // the 64-bit FNV prime
  return h;
}

std::string hex64(uint64_t key) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(key));
  return hex;
}

std::string cache_dir() {
  fs::path dir;
  if (const char* d = std::getenv("BEAMCAST_CACHE_DIR"); d && *d) dir = d;
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) dir = fs::path(x) / "beamcast";
  else if (const char* h = std::getenv("HOME"); h && *h) dir = fs::path(h) / ".cache" / "beamcast";
  else return {};
  std::error_code ec;
  fs::create_directories(dir, ec);
  return ec ? std::string() : dir.string();
}

std::string encode_cache_entry(std::string_view key, std::string_view payload) {
  std::string out;
  out.reserve(kEntryMagic.size() + 32 + key.size() + payload.size());
  out += kEntryMagic;
  put_u64(out, key.size());
  out += key;
  put_u64(out, payload.size());
  out += payload;
  put_u64(out, fnv1a(out.data(), out.size()));
  return out;
}

CacheEntry decode_cache_entry(std::string_view bytes, std::string_view key) {
  CacheEntry e;
  e.status = CacheStatus::Damaged;
  if (bytes.substr(0, kEntryMagic.size()) != kEntryMagic) return e;
  size_t pos = kEntryMagic.size();
  uint64_t key_len = 0, payload_len = 0, sum = 0;
  // Each length is checked against what is left before it is used, so a
  // damaged length can neither read past the end nor ask for a huge buffer.
  if (!get_u64(bytes, pos, key_len) || key_len > bytes.size() - pos) return e;
  const std::string_view stored_key = bytes.substr(pos, key_len);
  pos += key_len;
  if (!get_u64(bytes, pos, payload_len) || payload_len > bytes.size() - pos) return e;
  const std::string_view payload = bytes.substr(pos, payload_len);
  pos += payload_len;
  const size_t summed = pos;
  if (!get_u64(bytes, pos, sum) || pos != bytes.size() || sum != fnv1a(bytes.data(), summed)) return e;
  if (stored_key != key) {
    e.status = CacheStatus::OtherKey;
    return e;
  }
  e.status = CacheStatus::Hit;
  e.payload.assign(payload);
  return e;
}

CacheEntry read_cache_entry(const std::string& path, std::string_view key) {
  CacheEntry damaged;
  damaged.status = CacheStatus::Damaged;
  // O_NONBLOCK: a pipe in the entry's place must not block the read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return errno == ENOENT ? CacheEntry{} : damaged;
  struct stat st {};
  std::string bytes;
  bool ok = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  if (ok) bytes.resize(static_cast<size_t>(st.st_size));
  size_t got = 0;
  while (ok && got < bytes.size()) {
    const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) ok = false;
    else got += static_cast<size_t>(r);
  }
  ::close(fd);
  return ok ? decode_cache_entry(bytes, key) : damaged;
}

bool write_cache_entry(const std::string& path, std::string_view key, std::string_view payload) noexcept {
  try {
    return write_cache_file(path, encode_cache_entry(key, payload));
  } catch (...) {  // std::bad_alloc while encoding: skip the cache
    return false;
  }
}

}  // namespace beamcast
