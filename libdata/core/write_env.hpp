#pragma once
// The seam through which the cache, manifest and shard writers make their output durable and
// visible: write, fsync, rename (in the style of LevelDB's Env). Production code uses the POSIX
// calls; tests substitute an implementation that fails the k-th call with ENOSPC or EIO to check
// that every write point ends in a clear error and leaves nothing that looks complete.
// HDF5's own writes inside a shard go through HDF5's file driver, not this seam; their failures
// surface as DataErrors from libdata/shards/h5.hpp. That is enough: HDF5 only ever writes the
// `.partial-PID` file, a shard gets its final name only through commit_file (whose fsync also
// reports write-back errors HDF5 never saw), and the manifest lists only committed shards.
// Routing HDF5 through the seam (core driver, then the image written here) would hold a whole
// shard in memory (about 0.5 GB at the defaults) for no failure mode this does not cover.
// tests/scripts/test_reliability.sh fails HDF5's writes with a file size limit mid-build.
#include <sys/types.h>

#include <filesystem>

namespace timclr {

class WriteEnv {
 public:
  virtual ~WriteEnv() = default;
  // As the POSIX calls: bytes written or -1, 0 or -1; errno set on failure.
  virtual ssize_t write(int fd, const void* data, std::size_t bytes);
  virtual int fsync(int fd);
  virtual int rename(const std::filesystem::path& from, const std::filesystem::path& to);
};

// The process-wide environment (POSIX unless a test replaced it).
WriteEnv& write_env();
// Replaces it (nullptr: back to POSIX) and returns the previous one. Not thread-safe: tests only.
WriteEnv* set_write_env(WriteEnv* env);

// fsync(2) then rename(2) through write_env(): the file at `from` becomes `to`, durable first.
// DataError naming `to` and the system's reason when either fails (`from` is then removed).
void commit_file(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace timclr
