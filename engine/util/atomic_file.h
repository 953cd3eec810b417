// Files that are whole or absent (docs/spec.md §7 "Outputs and caches").
//
// Every file beamcast writes (images, statistics, benchmark records, cache
// entries) goes through here: the bytes are written to a temporary file in
// the target's folder, every write, the fsync and the close are checked, and
// only then is the temporary renamed over the target (atomic on POSIX). A
// failure removes the temporary and leaves the old file as it was.
//
// Several outputs of one command are staged together (OutputFiles): all
// temporaries are written first and renamed only when every one of them was
// written, so a full disk while writing the third output replaces none.
//
// A target that exists and is not a regular file (a terminal, a pipe,
// /dev/null) is a stream: it cannot be renamed over, so its bytes are written
// to it directly, checked, before the renames; /dev/stdout, /dev/stderr,
// /dev/fd/N and /proc/self/fd/N are written through the process's own
// descriptor (after `> log`, at the log's end). A symbolic link to a regular
// file is followed: the file it names is replaced, the link stays.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace beamcast {

// Checks, before the work whose result goes to `path`, that it can be
// written: it has a file name, it is not a folder, an existing file is
// writable, and the nearest existing folder on its way is a folder in which a
// file can be created (a missing folder is created when the file is
// written). Creates nothing. Throws Error(ErrorKind::Io) naming the path.
void check_output_path(const std::string& path);

// The files of one command, replaced together.
class OutputFiles {
 public:
  // keep_permissions: a replaced file keeps its mode (outputs); caches pass
  // false, so that an entry made unreadable heals when it is rewritten.
  explicit OutputFiles(bool keep_permissions = true) : keep_permissions_(keep_permissions) {}
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;
  ~OutputFiles();  // removes the temporaries of a set not committed

  // Writes `bytes` to a new temporary file beside `path` (creating the
  // folder). Throws Error(Io) naming `path`; the set's temporaries are then
  // removed when it is destroyed.
  void stage(const std::string& path, std::string_view bytes);
  // Writes the streams, then renames every temporary over its target.
  // Throws Error(Io) naming the path that failed.
  void commit();

 private:
  struct Staged {
    std::string target;  // the path as given, for messages
    std::string final;   // the file replaced (a symbolic link followed)
    std::string temp;    // empty for a stream
    int fd = -1;         // a stream that is one of this process's descriptors
    std::string stream_bytes;
  };
  std::vector<Staged> staged_;
  bool keep_permissions_ = true;
};

// One file, whole or absent: OutputFiles with one stage and the commit.
void write_file_atomically(const std::string& path, std::string_view bytes);

// Like write_file_atomically, for caches: never throws, returns false when
// the entry could not be written (caching is then skipped). Heals the entry's
// place first: a folder where the entry belongs is removed.
bool write_cache_file(const std::string& path, std::string_view bytes) noexcept;

// The test hook for short writes. After `bytes` more bytes have been written
// to files through this module in this process, every further write fails
// with ENOSPC, as on a full disk; a negative value lifts the limit. The
// environment variable BEAMCAST_TEST_WRITE_LIMIT=N sets the same limit at
// the first write, for tests that run the binary.
void set_write_limit_for_testing(int64_t bytes);

}  // namespace beamcast
