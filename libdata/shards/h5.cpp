#include "libdata/shards/h5.hpp"

#include <utility>

#include "libdata/core/error.hpp"

namespace timclr::shards::h5 {
namespace {

// HDF5 registers H5_term_library with atexit on its first call, and that shutdown closes every
// file still registered. A file whose H5Fclose failed (its final flush hit a full disk or a file
// size limit) stays registered half-destroyed, and closing it again at exit segfaults. So the
// library is never shut down at exit: the handles are closed by their owners (RAII) and the OS
// reclaims the rest. H5dont_atexit only works before the library initialises, hence a static
// initialiser (no other static initialiser calls HDF5).
[[maybe_unused]] const bool kNoShutdownAtExit = [] {
  H5dont_atexit();
  return true;
}();

std::recursive_mutex& library_mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

// Every entry point starts here: it holds the library lock, and silences HDF5's error stack
// printing (we report through DataError instead; the setting is per thread in thread-safe builds).
[[nodiscard]] std::unique_lock<std::recursive_mutex> locked() {
  std::unique_lock<std::recursive_mutex> lock(library_mutex());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  return lock;
}

hid_t checked(hid_t id, const std::string& what, const std::string& action) {
  if (id < 0) fail({what}, "HDF5: cannot " + action);
  return id;
}

void checked(herr_t status, const Handle& object, const std::string& action) {
  if (status < 0) fail({object.what()}, "HDF5: cannot " + action);
}

Handle property_list(hid_t cls, const std::string& what) {
  return {checked(H5Pcreate(cls), what, "create property list"), H5Pclose, what};
}

Handle scalar_space(const std::string& what) {
  return {checked(H5Screate(H5S_SCALAR), what, "create dataspace"), H5Sclose, what};
}

Handle attribute(const Handle& object, const std::string& name, hid_t type) {
  const auto lock = locked();
  const std::string what = object.what() + " attribute " + name;
  if (H5Aexists(object.id(), name.c_str()) > 0) H5Adelete(object.id(), name.c_str());
  Handle space = scalar_space(what);
  return {checked(H5Acreate2(object.id(), name.c_str(), type, space.id(), H5P_DEFAULT, H5P_DEFAULT), what, "create"),
          H5Aclose, what};
}

Handle open_attribute(const Handle& object, const std::string& name) {
  const auto lock = locked();
  const std::string what = object.what() + " attribute " + name;
  return {checked(H5Aopen(object.id(), name.c_str(), H5P_DEFAULT), what, "open (missing attribute?)"), H5Aclose, what};
}

// Selects rows [first, first + count) of `dataset` and a matching memory space.
std::pair<Handle, Handle> row_selection(const Handle& dataset, hsize_t first, hsize_t count) {
  std::vector<hsize_t> shape = dims(dataset);
  if (shape.empty() || first + count > shape[0]) fail({dataset.what()}, "row range outside the dataset");
  Handle file_space{H5Dget_space(dataset.id()), H5Sclose, dataset.what()};
  std::vector<hsize_t> start(shape.size(), 0), extent = shape;
  start[0] = first;
  extent[0] = count;
  checked(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr), dataset,
          "select rows");
  Handle memory_space{checked(H5Screate_simple(static_cast<int>(extent.size()), extent.data(), nullptr), dataset.what(),
                              "create memory space"),
                      H5Sclose, dataset.what()};
  return {std::move(file_space), std::move(memory_space)};
}

}  // namespace

Handle::Handle(hid_t id, herr_t (*close)(hid_t), std::string what) : id_(id), close_(close), what_(std::move(what)) {}

Handle::~Handle() {
  if (id_ < 0 || !close_) return;
  const auto lock = locked();
  close_(id_);
}

Handle::Handle(Handle&& other) noexcept
    : id_(std::exchange(other.id_, -1)), close_(other.close_), what_(std::move(other.what_)) {}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    if (id_ >= 0 && close_) {
      const auto lock = locked();
      close_(id_);
    }
    id_ = std::exchange(other.id_, -1);
    close_ = other.close_;
    what_ = std::move(other.what_);
  }
  return *this;
}

void Handle::close() {
  if (id_ < 0) return;
  const auto lock = locked();
  const herr_t status = close_(std::exchange(id_, -1));
  if (status < 0) fail({what_}, "HDF5: close failed (disk full?)");
}

std::unique_lock<std::recursive_mutex> lock_library() {
  return std::unique_lock<std::recursive_mutex>(library_mutex());
}

Handle create_file(const std::filesystem::path& path) {
  const auto lock = locked();
  const std::string what = path.string();
  Handle fcpl = property_list(H5P_FILE_CREATE, what);
  checked(H5Pset_obj_track_times(fcpl.id(), false), fcpl, "disable time tracking");
  return {checked(H5Fcreate(what.c_str(), H5F_ACC_TRUNC, fcpl.id(), H5P_DEFAULT), what, "create file"), H5Fclose, what};
}

Handle open_file(const std::filesystem::path& path, bool writable) {
  const auto lock = locked();
  const std::string what = path.string();
  const unsigned flags = writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY;
  return {checked(H5Fopen(what.c_str(), flags, H5P_DEFAULT), what, "open file (not HDF5, or truncated?)"), H5Fclose,
          what};
}

Handle create_dataset(const Handle& file, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                      const DatasetOptions& options) {
  const auto lock = locked();
  const std::string what = file.what() + ":/" + name;
  std::vector<hsize_t> max_dims = dims;
  if (options.extendable) max_dims[0] = H5S_UNLIMITED;
  Handle space{
      checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()), what, "create dataspace"),
      H5Sclose, what};
  Handle dcpl = property_list(H5P_DATASET_CREATE, what);
  checked(H5Pset_obj_track_times(dcpl.id(), false), dcpl, "disable time tracking");
  if (!options.chunk.empty()) {
    checked(H5Pset_chunk(dcpl.id(), static_cast<int>(options.chunk.size()), options.chunk.data()), dcpl, "set chunk");
    if (options.shuffle) checked(H5Pset_shuffle(dcpl.id()), dcpl, "enable shuffle");
    if (options.deflate > 0)
      checked(H5Pset_deflate(dcpl.id(), static_cast<unsigned>(options.deflate)), dcpl, "enable deflate");
  }
  return {checked(H5Dcreate2(file.id(), name.c_str(), type, space.id(), H5P_DEFAULT, dcpl.id(), H5P_DEFAULT), what,
                  "create dataset"),
          H5Dclose, what};
}

Handle open_dataset(const Handle& file, const std::string& name) {
  const auto lock = locked();
  const std::string what = file.what() + ":/" + name;
  return {checked(H5Dopen2(file.id(), name.c_str(), H5P_DEFAULT), what, "open dataset (missing?)"), H5Dclose, what};
}

bool exists(const Handle& file, const std::string& name) {
  const auto lock = locked();
  return H5Lexists(file.id(), name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<hsize_t> dims(const Handle& dataset) {
  const auto lock = locked();
  Handle space{checked(H5Dget_space(dataset.id()), dataset.what(), "get dataspace"), H5Sclose, dataset.what()};
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 0) fail({dataset.what()}, "HDF5: cannot read the rank");
  std::vector<hsize_t> out(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.id(), out.data(), nullptr);
  return out;
}

hsize_t storage_bytes(const Handle& dataset) {
  const auto lock = locked();
  return H5Dget_storage_size(dataset.id());
}

ElementType element_type(const Handle& dataset) {
  const auto lock = locked();
  const Handle type{checked(H5Dget_type(dataset.id()), dataset.what(), "get type"), H5Tclose, dataset.what()};
  return {H5Tget_class(type.id()), H5Tget_size(type.id()), H5Tget_order(type.id())};
}

bool native_order(const ElementType& type, hid_t native) {
  const auto lock = locked();
  return type.order == H5Tget_order(native);
}

std::vector<hsize_t> chunk_dims(const Handle& dataset) {
  const auto lock = locked();
  const Handle plist{checked(H5Dget_create_plist(dataset.id()), dataset.what(), "creation properties"), H5Pclose,
                     dataset.what() + " creation properties"};
  if (H5Pget_layout(plist.id()) != H5D_CHUNKED) return {};
  const int rank = H5Pget_chunk(plist.id(), 0, nullptr);
  if (rank <= 0) return {};
  std::vector<hsize_t> chunk(static_cast<std::size_t>(rank));
  if (H5Pget_chunk(plist.id(), rank, chunk.data()) != rank) return {};
  return chunk;
}

void set_rows(const Handle& dataset, hsize_t rows) {
  const auto lock = locked();
  std::vector<hsize_t> shape = dims(dataset);
  shape[0] = rows;
  checked(H5Dset_extent(dataset.id(), shape.data()), dataset, "extend");
}

void write_rows(const Handle& dataset, hid_t memory_type, hsize_t first, hsize_t count, const void* data) {
  const auto lock = locked();
  auto [file_space, memory_space] = row_selection(dataset, first, count);
  checked(H5Dwrite(dataset.id(), memory_type, memory_space.id(), file_space.id(), H5P_DEFAULT, data), dataset,
          "write rows (disk full?)");
}

void read_rows(const Handle& dataset, hid_t memory_type, hsize_t first, hsize_t count, void* data) {
  const auto lock = locked();
  auto [file_space, memory_space] = row_selection(dataset, first, count);
  checked(H5Dread(dataset.id(), memory_type, memory_space.id(), file_space.id(), H5P_DEFAULT, data), dataset,
          "read rows (corrupt chunk?)");
}

void write_chunk(const Handle& dataset, const std::vector<hsize_t>& offset, const void* data, std::size_t bytes) {
  const auto lock = locked();
  checked(H5Dwrite_chunk(dataset.id(), H5P_DEFAULT, 0, offset.data(), bytes, data), dataset,
          "write chunk (disk full?)");
}

std::vector<std::uint8_t> read_chunk(const Handle& dataset, const std::vector<hsize_t>& offset,
                                     std::uint32_t* filter_mask) {
  const auto lock = locked();
  hsize_t bytes = 0;
  checked(H5Dget_chunk_storage_size(dataset.id(), offset.data(), &bytes), dataset, "chunk size (corrupt file?)");
  std::vector<std::uint8_t> data(static_cast<std::size_t>(bytes));
  checked(H5Dread_chunk(dataset.id(), H5P_DEFAULT, offset.data(), filter_mask, data.data()), dataset,
          "read chunk (corrupt file?)");
  return data;
}

std::vector<H5Z_filter_t> filters(const Handle& dataset) {
  const auto lock = locked();
  Handle dcpl{checked(H5Dget_create_plist(dataset.id()), dataset.what(), "creation properties"), H5Pclose,
              dataset.what() + " creation properties"};
  std::vector<H5Z_filter_t> out;
  const int n = H5Pget_nfilters(dcpl.id());
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t values = 0;
    out.push_back(H5Pget_filter2(dcpl.id(), static_cast<unsigned>(i), &flags, &values, nullptr, 0, nullptr, &config));
  }
  return out;
}

Handle fixed_string_type(std::size_t length) {
  const auto lock = locked();
  Handle type{checked(H5Tcopy(H5T_C_S1), "string type", "copy"), H5Tclose, "string type"};
  checked(H5Tset_size(type.id(), length), type, "set string size");
  checked(H5Tset_strpad(type.id(), H5T_STR_NULLPAD), type, "set string padding");
  return type;
}

void set_attribute(const Handle& object, const std::string& name, std::int64_t value) {
  const auto lock = locked();
  Handle a = attribute(object, name, H5T_STD_I64LE);
  checked(H5Awrite(a.id(), H5T_NATIVE_INT64, &value), a, "write");
}

void set_attribute(const Handle& object, const std::string& name, double value) {
  const auto lock = locked();
  Handle a = attribute(object, name, H5T_IEEE_F64LE);
  checked(H5Awrite(a.id(), H5T_NATIVE_DOUBLE, &value), a, "write");
}

void set_attribute(const Handle& object, const std::string& name, const std::string& value) {
  const auto lock = locked();
  Handle type = fixed_string_type(std::max<std::size_t>(1, value.size()));
  Handle a = attribute(object, name, type.id());
  std::string padded = value;
  padded.resize(std::max<std::size_t>(1, value.size()), '\0');
  checked(H5Awrite(a.id(), type.id(), padded.data()), a, "write");
}

bool has_attribute(const Handle& object, const std::string& name) {
  const auto lock = locked();
  return H5Aexists(object.id(), name.c_str()) > 0;
}

std::int64_t int_attribute(const Handle& object, const std::string& name) {
  const auto lock = locked();
  Handle a = open_attribute(object, name);
  std::int64_t value = 0;
  checked(H5Aread(a.id(), H5T_NATIVE_INT64, &value), a, "read as an integer");
  return value;
}

std::string string_attribute(const Handle& object, const std::string& name) {
  const auto lock = locked();
  Handle a = open_attribute(object, name);
  Handle type{checked(H5Aget_type(a.id()), a.what(), "get type"), H5Tclose, a.what()};
  if (H5Tget_class(type.id()) != H5T_STRING || H5Tis_variable_str(type.id()) > 0)
    fail({a.what()}, "expected a fixed-length string attribute");
  std::string value(H5Tget_size(type.id()), '\0');
  checked(H5Aread(a.id(), type.id(), value.data()), a, "read");
  value.resize(value.find('\0') == std::string::npos ? value.size() : value.find('\0'));
  return value;
}

}  // namespace timclr::shards::h5
