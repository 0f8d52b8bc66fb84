#pragma once
// A thin RAII layer over the HDF5 C API: owned handles, files, chunked datasets with row-wise
// (first dimension) reads and writes, and scalar attributes. Every failure becomes a DataError
// naming the file and object. Every function here, and every Handle's close, takes the library
// lock itself (lock_library), so no path into HDF5 (the writer's included) runs unlocked; libdata
// calls HDF5 only through this file.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace timclr::shards::h5 {

// An owned hid_t, closed with the matching H5*close when it dies. Move-only. `what` names the
// object in error messages ("shard-00000.h5:/rgb").
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t), std::string what);
  ~Handle();
  Handle(Handle&& other) noexcept;
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t id() const { return id_; }
  const std::string& what() const { return what_; }
  explicit operator bool() const { return id_ >= 0; }
  void close();  // closes now; DataError if HDF5 reports a failure (e.g. a flush on a full disk)

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
  std::string what_;
};

// The process-wide HDF5 lock. Debian's HDF5 is built thread-safe (it serialises every call
// itself), but another build may not be, so the calls here serialise themselves with either. It
// is recursive: a caller may also hold it around several calls that belong together.
std::unique_lock<std::recursive_mutex> lock_library();

// A new file (truncating an existing one). Object modification times are not recorded, so equal
// content written in the same order gives byte-identical files.
Handle create_file(const std::filesystem::path& path);
// An existing file, read-only unless `writable`.
Handle open_file(const std::filesystem::path& path, bool writable = false);

struct DatasetOptions {
  std::vector<hsize_t> chunk;  // empty: contiguous layout
  bool extendable = false;     // first dimension unlimited (needs a chunk)
  bool shuffle = false;
  int deflate = 0;  // 0 = no compression, 1..9 = zlib level
};

Handle create_dataset(const Handle& file, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                      const DatasetOptions& options = {});
Handle open_dataset(const Handle& file, const std::string& name);
bool exists(const Handle& file, const std::string& name);

std::vector<hsize_t> dims(const Handle& dataset);
// Bytes the dataset's data occupies in the file (0 for a chunked dataset never written).
hsize_t storage_bytes(const Handle& dataset);
// The stored element type of a dataset: its class, size in bytes and byte order (e.g. H5T_INTEGER
// of 1 byte).
struct ElementType {
  H5T_class_t type_class;
  std::size_t bytes;
  H5T_order_t order;
};
ElementType element_type(const Handle& dataset);
// True when the dataset's numbers have the byte order of this machine's `native` type.
bool native_order(const ElementType& type, hid_t native);
// The chunk shape of a chunked dataset; empty for any other layout.
std::vector<hsize_t> chunk_dims(const Handle& dataset);
// Grows the first dimension to `rows` (dataset must be extendable).
void set_rows(const Handle& dataset, hsize_t rows);
// Rows [first, first + count) along the first dimension, `data` holding count whole rows of
// `memory_type` elements.
void write_rows(const Handle& dataset, hid_t memory_type, hsize_t first, hsize_t count, const void* data);
void read_rows(const Handle& dataset, hid_t memory_type, hsize_t first, hsize_t count, void* data);

// Stores one already-filtered chunk at element offset `offset` (all filters applied, as the
// dataset's pipeline would). The caller filters; HDF5 only copies the bytes into the file.
void write_chunk(const Handle& dataset, const std::vector<hsize_t>& offset, const void* data, std::size_t bytes);

// A fixed-length, NUL-padded ASCII string type of `length` bytes.
// The stored (filtered) bytes of the chunk at `offset`, as H5Dwrite_chunk took them, and the
// filter mask (0 = every filter of the pipeline was applied). Reading the chunk this way keeps
// decompression out of HDF5's global lock: the caller decodes it on its own thread.
std::vector<std::uint8_t> read_chunk(const Handle& dataset, const std::vector<hsize_t>& offset,
                                     std::uint32_t* filter_mask);
// The filters of a dataset's pipeline, in order (H5Z_FILTER_SHUFFLE, H5Z_FILTER_DEFLATE, ...).
std::vector<H5Z_filter_t> filters(const Handle& dataset);

Handle fixed_string_type(std::size_t length);

void set_attribute(const Handle& object, const std::string& name, std::int64_t value);
void set_attribute(const Handle& object, const std::string& name, double value);
void set_attribute(const Handle& object, const std::string& name, const std::string& value);
bool has_attribute(const Handle& object, const std::string& name);
std::int64_t int_attribute(const Handle& object, const std::string& name);
std::string string_attribute(const Handle& object, const std::string& name);

}  // namespace timclr::shards::h5
