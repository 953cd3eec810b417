// The on-disk cache shared by every part of the engine that keeps results
// between runs (SPIR-V in codegen/, the device pipeline cache in vk/, CPU
// reference frames in cpu/): where it lives, the hash that names entries,
// and the entry format that tells a damaged entry from a good one.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace beamcast {

// The cache folder: $BEAMCAST_CACHE_DIR, else $XDG_CACHE_HOME/beamcast, else
// ~/.cache/beamcast. Created if missing; empty if none can be made (caching
// is then off).
std::string cache_dir();

// 64-bit FNV-1a. Cache keys hash trusted inputs (our own sources, scene
// descriptions), so a fast non-cryptographic hash suffices: with 64 bits a
// collision among even a million entries has probability ~3e-8.
// The default `h` is FNV's 64-bit offset basis (until this file existed the
// constant had lost its last digit, a valid but non-standard hash; fixing it
// renamed every cache entry once).
uint64_t fnv1a(const void* data, size_t n, uint64_t h = 14695981039346656037ull);

// 16 lower-case hex digits, the file-name form of a key.
std::string hex64(uint64_t key);

// --- entries ---------------------------------------------------------------
//
// One entry is one file (integers 64-bit little-endian):
//   "BCCACHE1"                 8 bytes, the format
//   key length K, key text     the full key, so a hash collision or a stale
//                              file is recomputed, never used
//   payload length P, payload
//   checksum                   FNV-1a 64 of every byte before it
// The file must be exactly 8 + 8 + K + 8 + P + 8 bytes: a truncated or
// extended file, a flipped byte, a folder or pipe in its place or a file that
// cannot be read is Damaged and is recomputed and replaced, never an error.
// Entries are written whole or not at all (util/atomic_file.h).

std::string encode_cache_entry(std::string_view key, std::string_view payload);

enum class CacheStatus {
  Hit,       // a whole entry made for this key: `payload` holds it
  Missing,   // no file
  Damaged,   // a file that is not a whole entry (see above)
  OtherKey,  // a whole entry made for another key (a hash collision or a stale file)
};
struct CacheEntry {
  CacheStatus status = CacheStatus::Missing;
  std::string payload;
};

// Decodes an entry's bytes (Missing is never returned).
CacheEntry decode_cache_entry(std::string_view bytes, std::string_view key);
// Reads the entry at `path` made for `key`. Never throws for what the file holds.
CacheEntry read_cache_entry(const std::string& path, std::string_view key);
// Writes the entry, replacing whatever was at `path`; false (and nothing
// replaced) when it could not be written: caching is best effort.
bool write_cache_entry(const std::string& path, std::string_view key, std::string_view payload) noexcept;

}  // namespace beamcast
