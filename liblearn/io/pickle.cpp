#include "liblearn/io/pickle.hpp"

#include <caffe2/serialize/versions.h>
#include <libdeflate.h>
#include <torch/serialize.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <variant>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::learn::pickle {

namespace {

// Bounds that keep a hostile file from taking memory or stack out of proportion to its size.
constexpr std::size_t kMaxPickleBytes = std::size_t{4} << 20;  // data.pkl of a state dict: KBs to a few 100 KB
// A state dict's pickle makes about 15 values per tensor (a width-1 TimCLR checkpoint with its
// optimiser state: ~2 100 tensors, ~30 000 values). Each value costs ~250 bytes, so this caps the
// interpreter near 65 MB however the pickle is made (a 4 MB run of NONE opcodes took 1.1 GB), with
// 8x headroom over that checkpoint (a width-1 finetune run: model, EMA and momentum, fewer).
constexpr std::size_t kMaxValues = std::size_t{1} << 18;
constexpr int kMaxMetadataDepth = 64;  // nested lists / dicts in metadata

// ---- the zip's central directory ----------------------------------------------------------
// torch.save stores every record uncompressed (method 0), so a record is never larger than the
// file: a deflated record (a zip bomb's way to turn 1 MB into GBs) is refused before any read.
// libtorch's miniz is built without CRC checks; each record read is checked against the CRC-32
// the directory gives for it.

struct ZipEntry {
  std::uint32_t crc = 0;
  std::uint16_t method = 0;
  std::uint64_t header = 0, size = 0;  // the local header's offset, the record's stored size
};
using ZipIndex = std::map<std::string, ZipEntry>;  // by the name after the archive's folder ("data/0")

std::uint64_t le(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int k = n - 1; k >= 0; --k) v = (v << 8) | p[k];
  return v;
}

// The archive's "version" record: a decimal number in the range this libtorch reads, as
// torch.load checks it.
void check_version(const std::string& name, std::ifstream& in, std::uint64_t file_size, const ZipIndex& index) {
  const auto bad = [&](const std::string& what) -> DataError { return DataError(name + ": " + what); };
  const auto it = index.find("version");
  if (it == index.end()) throw bad("the archive has no version record: not a file torch.save wrote");
  const ZipEntry& v = it->second;
  unsigned char local[30];
  if (v.header > file_size || file_size - v.header < 30) throw bad("the version record lies outside the file");
  in.seekg(static_cast<std::streamoff>(v.header));
  in.read(reinterpret_cast<char*>(local), 30);
  if (!in || le(local, 4) != 0x04034b50) throw bad("a damaged zip record (version)");
  const std::uint64_t data = v.header + 30 + le(local + 26, 2) + le(local + 28, 2);
  if (v.size == 0 || v.size > 32 || data > file_size || file_size - data < v.size)
    throw bad("a damaged version record");
  std::string text(v.size, '\0');
  in.seekg(static_cast<std::streamoff>(data));
  in.read(text.data(), static_cast<std::streamsize>(v.size));
  if (!in) throw bad("cannot read the version record");
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const bool digits = !text.empty() && text.size() <= 6 &&
                      std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  const std::uint64_t number = digits ? std::stoull(text) : 0;
  if (!digits || number < caffe2::serialize::kMinSupportedFileFormatVersion ||
      number > caffe2::serialize::kMaxSupportedFileFormatVersion)
    throw bad("archive format version '" + text.substr(0, 8) + "' is not one this libtorch reads (" +
              std::to_string(caffe2::serialize::kMinSupportedFileFormatVersion) + ".." +
              std::to_string(caffe2::serialize::kMaxSupportedFileFormatVersion) + ")");
}

ZipIndex read_zip_index(const std::string& name, std::ifstream& in, std::uint64_t file_size) {
  const auto bad = [&](const std::string& what) -> DataError { return DataError(name + ": " + what); };
  // The end-of-central-directory record: in the last 64 KiB + 22 bytes.
  const std::uint64_t tail = std::min<std::uint64_t>(file_size, 65557);
  std::string buf(tail, '\0');
  in.seekg(static_cast<std::streamoff>(file_size - tail));
  in.read(buf.data(), static_cast<std::streamsize>(tail));
  if (!in) throw bad("cannot read the zip directory");
  const auto* b = reinterpret_cast<const unsigned char*>(buf.data());
  std::int64_t eocd = -1;
  for (std::int64_t k = static_cast<std::int64_t>(tail) - 22; k >= 0; --k)
    if (le(b + k, 4) == 0x06054b50) {
      eocd = k;
      break;
    }
  if (eocd < 0) throw bad("not a complete zip archive (no end of central directory: truncated?)");
  std::uint64_t entries = le(b + eocd + 10, 2), dir_size = le(b + eocd + 12, 4), dir_offset = le(b + eocd + 16, 4);
  if (dir_offset == 0xffffffffu || entries == 0xffffu) {
    // Zip64: the locator sits just before the record and points at the zip64 end record.
    if (eocd < 20 || le(b + eocd - 20, 4) != 0x07064b50) throw bad("a zip64 archive without its locator");
    const std::uint64_t z64 = le(b + eocd - 20 + 8, 8);
    unsigned char rec[56];
    in.seekg(static_cast<std::streamoff>(z64));
    in.read(reinterpret_cast<char*>(rec), 56);
    if (!in || le(rec, 4) != 0x06064b50) throw bad("a damaged zip64 end record");
    entries = le(rec + 32, 8);
    dir_size = le(rec + 40, 8);
    dir_offset = le(rec + 48, 8);
  }
  if (dir_offset > file_size || dir_size > file_size - dir_offset) throw bad("the zip directory lies outside the file");
  std::string dir(dir_size, '\0');
  in.seekg(static_cast<std::streamoff>(dir_offset));
  in.read(dir.data(), static_cast<std::streamsize>(dir_size));
  if (!in) throw bad("cannot read the zip directory");
  const auto* d = reinterpret_cast<const unsigned char*>(dir.data());
  ZipIndex index;
  std::string folder;
  std::uint64_t at = 0;
  for (std::uint64_t e = 0; e < entries; ++e) {
    if (at + 46 > dir_size || le(d + at, 4) != 0x02014b50) throw bad("a damaged zip directory");
    const auto method = static_cast<std::uint16_t>(le(d + at + 10, 2));
    const auto crc = static_cast<std::uint32_t>(le(d + at + 16, 4));
    const auto name_len = le(d + at + 28, 2), extra = le(d + at + 30, 2), comment = le(d + at + 32, 2);
    if (at + 46 + name_len > dir_size) throw bad("a damaged zip directory");
    std::string entry(dir.data() + at + 46, name_len);
    std::string shown = entry.substr(0, 80);  // for messages: printable, one line
    for (char& c : shown)
      if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
    if (method != 0)
      throw bad("record " + shown + " is compressed (method " + std::to_string(method) +
                "); torch.save stores records uncompressed, so this is not a file torch.save wrote (a zip bomb?)");
    // torch.save puts every record in one folder, as torch.load expects.
    const auto slash = entry.find('/');
    if (slash == std::string::npos || slash == 0)
      throw bad("record '" + shown + "' is not in the archive's folder: not a file torch.save wrote");
    if (folder.empty()) folder = entry.substr(0, slash);
    if (entry.compare(0, slash, folder) != 0 || slash != folder.size())
      throw bad("records in two folders ('" + folder.substr(0, 80) + "' and '" + shown.substr(0, slash) +
                "'): not a file torch.save wrote");
    const std::uint64_t stored = le(d + at + 20, 4), size = le(d + at + 24, 4);
    if (stored != size)  // a stored record's two sizes are one; libtorch reads by the second
      throw bad("record " + shown + " says " + std::to_string(stored) + " bytes stored but " + std::to_string(size) +
                " bytes long: a damaged zip directory");
    index[entry.substr(slash + 1)] = {crc, method, le(d + at + 42, 4), size};
    at += 46 + name_len + extra + comment;
  }
  check_version(name, in, file_size, index);
  return index;
}

// The message of a libtorch exception without its C++ backtrace, on one line.
std::string torch_message(const std::exception& e) {
  std::string what;
  if (const auto* c10 = dynamic_cast<const c10::Error*>(&e))
    what = c10->what_without_backtrace();
  else
    what = e.what();
  const auto trace = what.find("Exception raised from");
  if (trace != std::string::npos) what = what.substr(0, trace);
  const auto line = what.find('\n');
  if (line != std::string::npos) what = what.substr(0, line);
  return what.substr(0, 200);
}

// The records of a checked zip directory, read straight from the file: torch.save stores every
// record uncompressed (read_zip_index refuses any other method), so a record is its local
// header, its name and extra field, then its bytes. Not libtorch's PyTorchStreamReader: its
// miniz reader throws from its constructor on damage our index does not look for (an
// encryption flag, a local header that disagrees) and leaks itself when it does (libtorch
// 1.13; found by fuzzing).
class StoredZip {
 public:
  StoredZip(std::string name, std::uint64_t file_size, const ZipIndex& index)
      : name_(std::move(name)), size_(file_size), index_(index), in_(name_, std::ios::binary) {
    if (!in_) throw DataError(name_ + ": cannot open file");
  }
  bool has(const std::string& record) const { return index_.count(record) > 0; }
  // The record's bytes; DataError naming the record when they do not lie inside the file.
  std::string read(const std::string& record) {
    const auto bad = [&](const std::string& what) { return DataError(name_ + ": record " + record + ": " + what); };
    const auto it = index_.find(record);
    if (it == index_.end()) throw bad("not in the zip directory");
    const ZipEntry& e = it->second;
    unsigned char local[30];
    if (e.header > size_ || size_ - e.header < 30) throw bad("its header lies outside the file");
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(e.header));
    in_.read(reinterpret_cast<char*>(local), 30);
    if (!in_ || le(local, 4) != 0x04034b50) throw bad("a damaged local header");
    const std::uint64_t data = e.header + 30 + le(local + 26, 2) + le(local + 28, 2);
    if (data > size_ || size_ - data < e.size) throw bad("its bytes lie outside the file (truncated?)");
    std::string bytes(static_cast<std::size_t>(e.size), '\0');
    in_.seekg(static_cast<std::streamoff>(data));
    in_.read(bytes.data(), static_cast<std::streamsize>(e.size));
    if (!in_) throw bad("cannot read its bytes");
    return bytes;
  }

 private:
  std::string name_;
  std::uint64_t size_;
  const ZipIndex& index_;
  std::ifstream in_;
};

void check_crc(const ZipIndex& index, const std::string& file, const std::string& record, const void* data,
               std::size_t size) {
  const auto it = index.find(record);
  if (it == index.end()) throw DataError(file + ": record " + record + " is not in the zip directory");
  const auto crc = static_cast<std::uint32_t>(libdeflate_crc32(0, data, size));
  if (crc != it->second.crc)
    throw DataError(file + ": record " + record + " fails its CRC-32 check (the file is damaged: copy it again)");
}

class Unpickler {
 public:
  Unpickler(std::string bytes, StoredZip& zip, const ZipIndex& index, std::string file)
      : data_(std::move(bytes)), zip_(zip), index_(index), file_(std::move(file)) {
    if (data_.size() > kMaxPickleBytes)
      fail("data.pkl is " + std::to_string(data_.size()) + " bytes, more than a state dict's pickle needs (" +
           std::to_string(kMaxPickleBytes) + ")");
  }
  // Every value made is owned here too; clearing their links first frees them without recursion,
  // however deep or cyclic (a list appended to itself) the pickle made them.
  ~Unpickler() {
    for (auto& v : made_) {
      v->items.clear();
      v->entries.clear();
    }
  }
  Unpickler(const Unpickler&) = delete;
  Unpickler& operator=(const Unpickler&) = delete;

  ValuePtr run() {
    while (true) {
      const auto op = static_cast<unsigned char>(byte());
      switch (op) {
        case 0x80:
          byte();
          break;  // PROTO
        case 0x95:
          bytes(8);
          break;  // FRAME
        case 0x94:
          memo_.push_back(top());
          break;  // MEMOIZE
        case '.':
          return pop();  // STOP
        case '(':
          push(make(Value::Kind::mark));
          break;
        case 'N':
          push(make(Value::Kind::none));
          break;
        case 0x88:
          push(boolean(true));
          break;
        case 0x89:
          push(boolean(false));
          break;
        case 'K':
          push(integer(static_cast<unsigned char>(byte())));
          break;
        case 'M':
          push(integer(le_uint(2)));
          break;
        case 'J':
          push(integer(static_cast<std::int32_t>(le_uint(4))));
          break;
        case 0x8a:
          push(long1());
          break;
        case 'G':
          push(binfloat());
          break;
        case 'X':
          push(string(static_cast<std::size_t>(le_uint(4))));
          break;
        case 0x8c:
          push(string(static_cast<unsigned char>(byte())));
          break;
        case 'U':
          push(string(static_cast<unsigned char>(byte())));
          break;
        case 'T':
          push(string(static_cast<std::size_t>(le_uint(4))));
          break;
        case 'c': {
          auto g = make(Value::Kind::global);
          g->global.module = line();
          g->global.name = line();
          push(g);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          auto name = pop(), module = pop();
          auto g = make(Value::Kind::global);
          g->global = {module->s, name->s};
          push(g);
          break;
        }
        case '}':
          push(make(Value::Kind::dict));
          break;
        case ']':
          push(make(Value::Kind::list));
          break;
        case ')':
          push(make(Value::Kind::tuple));
          break;
        case 't':
          push(collect(Value::Kind::tuple));
          break;
        case 'l':
          push(collect(Value::Kind::list));
          break;
        case 0x85:
          push(tuple_of(1));
          break;
        case 0x86:
          push(tuple_of(2));
          break;
        case 0x87:
          push(tuple_of(3));
          break;
        case 'q':
          memo_put(static_cast<unsigned char>(byte()));
          break;
        case 'r':
          memo_put(static_cast<std::size_t>(le_uint(4)));
          break;
        case 'h':
          push(memo_get(static_cast<unsigned char>(byte())));
          break;
        case 'j':
          push(memo_get(static_cast<std::size_t>(le_uint(4))));
          break;
        case 'a': {
          auto v = pop();
          list_target(top())->items.push_back(v);
          break;
        }
        case 'e': {
          auto items = since_mark();
          auto& list = list_target(top())->items;
          list.insert(list.end(), items.begin(), items.end());
          break;
        }
        case 's': {
          auto v = pop(), k = pop();
          dict_target(top())->entries.emplace_back(k, v);
          break;
        }
        case 'u': {
          auto items = since_mark();
          if (items.size() % 2) fail("SETITEMS with an odd number of items");
          auto d = dict_target(top());
          for (std::size_t k = 0; k < items.size(); k += 2) d->entries.emplace_back(items[k], items[k + 1]);
          break;
        }
        case 'R': {
          auto args = pop(), callable = pop();
          push(reduce(*callable, *args));
          break;
        }
        case 0x81: {  // NEWOBJ: an instance of a Python class, as a whole pickled nn.Module holds
          pop();
          const auto cls = pop();
          const std::string what = cls->kind == Value::Kind::global ? cls->global.module + "." + cls->global.name
                                                                    : std::string("a Python class");
          fail("holds a pickled Python object (" + what +
               "), not a state dict: save its weights in Python with torch.save(model.state_dict(), PATH)");
        }
        case 'b':
          pop();
          break;  // BUILD: the state of an OrderedDict (_metadata) carries no tensors
        case 'Q': {
          auto pid = pop();
          push(persistent(*pid));
          break;
        }
        default: {
          std::ostringstream msg;
          msg << "pickle opcode 0x" << std::hex << static_cast<int>(op) << " at byte " << std::dec << pos_ - 1
              << " is not one torch.save writes for a state dict";
          fail(msg.str());
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw DataError(file_ + ": " + what); }
  ValuePtr make(Value::Kind k) {
    // At most one value per pickle byte: memory stays proportional to data.pkl's size.
    if (made_.size() > data_.size()) fail("the pickle makes more values than it has bytes");
    if (made_.size() >= kMaxValues)
      fail("the pickle makes more than " + std::to_string(kMaxValues) +
           " values, far more than a state dict's (about 15 per tensor): a pickle bomb?");
    made_.push_back(Value::create(k));
    return made_.back();
  }
  char byte() {
    if (pos_ >= data_.size()) fail("the pickle ends early");
    return data_[pos_++];
  }
  std::string bytes(std::size_t n) {
    if (pos_ + n > data_.size()) fail("the pickle ends early");
    std::string out = data_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  std::uint64_t le_uint(int n) {
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(byte())) << (8 * k);
    return v;
  }
  std::string line() {
    const auto end = data_.find('\n', pos_);
    if (end == std::string::npos) fail("unterminated GLOBAL");
    std::string out = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }
  ValuePtr boolean(bool b) {
    auto v = make(Value::Kind::boolean);
    v->b = b;
    return v;
  }
  ValuePtr integer(std::int64_t i) {
    auto v = make(Value::Kind::integer);
    v->i = i;
    return v;
  }
  ValuePtr long1() {
    const auto n = static_cast<unsigned char>(byte());
    if (n > 8) fail("integer wider than 64 bits");
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(byte())) << (8 * k);
    if (n > 0 && n < 8 && (v >> (8 * n - 1)) & 1) v |= ~std::uint64_t{0} << (8 * n);  // sign-extend
    return integer(static_cast<std::int64_t>(v));
  }
  ValuePtr binfloat() {
    std::uint64_t bits = 0;
    for (int k = 0; k < 8; ++k) bits = (bits << 8) | static_cast<unsigned char>(byte());  // big-endian
    auto v = make(Value::Kind::real);
    std::memcpy(&v->f, &bits, sizeof bits);
    return v;
  }
  ValuePtr string(std::size_t n) {
    auto v = make(Value::Kind::string);
    v->s = bytes(n);
    return v;
  }
  void push(ValuePtr v) { stack_.push_back(std::move(v)); }
  ValuePtr pop() {
    if (stack_.empty()) fail("pickle stack underflow");
    auto v = stack_.back();
    stack_.pop_back();
    return v;
  }
  ValuePtr& top() {
    if (stack_.empty()) fail("pickle stack underflow");
    return stack_.back();
  }
  std::vector<ValuePtr> since_mark() {
    std::vector<ValuePtr> items;
    while (true) {
      auto v = pop();
      if (v->kind == Value::Kind::mark) break;
      items.push_back(v);
    }
    return {items.rbegin(), items.rend()};
  }
  ValuePtr collect(Value::Kind kind) {
    auto v = make(kind);
    v->items = since_mark();
    return v;
  }
  ValuePtr tuple_of(std::size_t n) {
    auto v = make(Value::Kind::tuple);
    v->items.resize(n);
    for (std::size_t k = n; k-- > 0;) v->items[k] = pop();
    return v;
  }
  void memo_put(std::size_t index) {
    // pickle numbers memo entries from 0 as it puts them: an index beyond the pickle's own size
    // is not one torch.save writes, and would allocate by the file's word.
    if (index > data_.size()) fail("pickle memo index " + std::to_string(index) + " is out of range");
    if (memo_.size() <= index) memo_.resize(index + 1);
    memo_[index] = top();
  }
  ValuePtr memo_get(std::size_t index) {
    if (index >= memo_.size() || !memo_[index]) fail("pickle memo entry " + std::to_string(index) + " unset");
    return memo_[index];
  }
  ValuePtr list_target(const ValuePtr& v) {
    if (v->kind != Value::Kind::list) fail("APPEND on something that is not a list");
    return v;
  }
  ValuePtr dict_target(const ValuePtr& v) {
    if (v->kind != Value::Kind::dict) fail("SETITEM on something that is not a dict");
    return v;
  }

  ValuePtr reduce(const Value& callable, const Value& args) {
    if (callable.kind != Value::Kind::global) fail("REDUCE of something that is not a global");
    const auto& g = callable.global;
    const auto arg = [&](std::size_t k) -> const Value& {
      if (k >= args.items.size()) fail(g.module + "." + g.name + ": too few arguments");
      return *args.items[k];
    };
    if (g.module == "collections" && g.name == "OrderedDict") return make(Value::Kind::dict);
    if (g.module == "torch._utils" && g.name == "_rebuild_tensor_v2") {
      const auto& storage = arg(0);
      if (storage.kind != Value::Kind::storage) fail("_rebuild_tensor_v2 without a storage");
      const auto ints = [&](const Value& t) {
        std::vector<std::int64_t> out;
        for (const auto& v : t.items) out.push_back(v->i);
        return out;
      };
      const auto sizes = ints(arg(2)), strides = ints(arg(3));
      check_geometry(storage.tensor.numel(), arg(1).i, sizes, strides);
      auto t = storage.tensor.as_strided(sizes, strides, arg(1).i).clone();
      auto v = make(Value::Kind::tensor);
      v->tensor = t;
      return v;
    }
    if (g.module == "torch._utils" && g.name == "_rebuild_parameter") {
      auto v = make(Value::Kind::tensor);
      v->tensor = arg(0).tensor;
      return v;
    }
    if (g.module == "torch.jit._pickle" && g.name == "restore_type_tag") return args.items.at(0);
    if (g.module == "torch.jit._pickle" && g.name.rfind("build_", 0) == 0) return args.items.at(0);
    fail("the pickle calls " + g.module + "." + g.name + ", which a state dict does not use");
  }

  // A tensor must lie inside its storage: sizes, strides and offset non-negative, the last element
  // offset + sum (size - 1) * stride computed without overflow and below the storage's numel, and
  // no more elements than the storage holds (a state dict's tensors do not repeat memory; a
  // stride-0 view over 2^28 elements would allocate GBs from a few bytes).
  void check_geometry(std::int64_t numel, std::int64_t offset, const std::vector<std::int64_t>& sizes,
                      const std::vector<std::int64_t>& strides) const {
    if (sizes.size() != strides.size())
      fail("a tensor has " + std::to_string(sizes.size()) + " sizes and " + std::to_string(strides.size()) +
           " strides");
    if (offset < 0) fail("a tensor has a negative storage offset");
    std::int64_t last = offset, count = 1;
    bool empty = false;
    for (std::size_t d = 0; d < sizes.size(); ++d) {
      if (sizes[d] < 0 || strides[d] < 0) fail("a tensor has a negative size or stride");
      if (sizes[d] == 0) empty = true;
      std::int64_t span = 0;
      if (sizes[d] > 0 &&
          (__builtin_mul_overflow(sizes[d] - 1, strides[d], &span) || __builtin_add_overflow(last, span, &last) ||
           __builtin_mul_overflow(count, sizes[d], &count)))
        fail("a tensor's sizes and strides overflow 64 bits");
    }
    if (empty) return;
    if (last >= numel || count > numel)
      fail("a tensor of " + std::to_string(count) + " elements reaches element " + std::to_string(last) +
           " of a storage of " + std::to_string(numel));
  }

  ValuePtr persistent(const Value& pid) {
    // ('storage', torch.<Type>Storage, key, location, numel)
    if (pid.kind != Value::Kind::tuple || pid.items.size() < 5 || pid.items[0]->s != "storage")
      fail("unexpected persistent id");
    const std::string& type = pid.items[1]->global.name;
    const std::string& key = pid.items[2]->s;
    auto cached = storages_.find(key);
    if (cached == storages_.end()) {
      static const std::map<std::string, torch::Dtype> dtypes = {
          {"FloatStorage", torch::kFloat32},     {"DoubleStorage", torch::kFloat64}, {"HalfStorage", torch::kFloat16},
          {"BFloat16Storage", torch::kBFloat16}, {"LongStorage", torch::kInt64},     {"IntStorage", torch::kInt32},
          {"ShortStorage", torch::kInt16},       {"CharStorage", torch::kInt8},      {"ByteStorage", torch::kUInt8},
          {"BoolStorage", torch::kBool}};
      const auto dtype = dtypes.find(type);
      if (dtype == dtypes.end()) fail("storage type " + type + " is not supported");
      const std::string record = "data/" + key;
      if (!zip_.has(record)) fail("the archive has no record " + record);
      const std::string bytes = zip_.read(record);
      const std::size_t size = bytes.size();
      check_crc(index_, file_, record, bytes.data(), size);
      const auto element = torch::elementSize(dtype->second);
      if (size % element != 0)
        fail("record " + record + " holds " + std::to_string(size) + " bytes, not a whole number of " + type +
             " elements (" + std::to_string(element) + " bytes each)");
      auto flat = torch::empty({static_cast<std::int64_t>(size / element)}, torch::TensorOptions(dtype->second));
      if (size > 0) std::memcpy(flat.data_ptr(), bytes.data(), size);
      cached = storages_.emplace(key, flat).first;
    }
    auto v = make(Value::Kind::storage);
    v->tensor = cached->second;
    return v;
  }

  std::string data_;
  std::size_t pos_ = 0;
  StoredZip& zip_;
  const ZipIndex& index_;
  std::string file_;
  std::vector<ValuePtr> stack_, memo_, made_;
  std::map<std::string, torch::Tensor> storages_;
};

}  // namespace

nlohmann::json to_json(const Value& v, const std::string& file, int depth) {
  if (depth > kMaxMetadataDepth)
    throw DataError(file + ": metadata nested deeper than " + std::to_string(kMaxMetadataDepth) +
                    " levels (a list or dict that contains itself?)");
  switch (v.kind) {
    case Value::Kind::boolean:
      return v.b;
    case Value::Kind::integer:
      return v.i;
    case Value::Kind::real:
      return v.f;
    case Value::Kind::string:
      return v.s;
    case Value::Kind::tuple:
    case Value::Kind::list: {
      auto out = nlohmann::json::array();
      for (const auto& item : v.items) out.push_back(to_json(*item, file, depth + 1));
      return out;
    }
    case Value::Kind::dict: {
      auto out = nlohmann::json::object();
      for (const auto& [k, val] : v.entries)
        if (k->kind == Value::Kind::string) out[k->s] = to_json(*val, file, depth + 1);
      return out;
    }
    default:
      return nullptr;
  }
}

c10::IValue to_ivalue(const nlohmann::json& j) {
  if (j.is_object()) {
    c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
    for (const auto& [k, v] : j.items()) dict.insert(k, to_ivalue(v));
    return dict;
  }
  if (j.is_boolean()) return j.get<bool>();
  if (j.is_number_integer()) return j.get<std::int64_t>();
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) return j.get<std::string>();
  if (j.is_array()) {
    c10::impl::GenericList list(c10::AnyType::get());
    for (const auto& v : j) list.push_back(to_ivalue(v));
    return list;
  }
  return c10::IValue();
}

// Opens `file` as a torch.save archive, checks its zip directory, runs the pickle and hands the
// root value to `walk` (the values live as long as the interpreter, so `walk` copies out what it
// keeps). DataError naming the file for everything that is not a readable torch.save file.
void read_archive(const std::filesystem::path& file, const std::function<void(const Value&)>& walk) {
  const std::string name = file.string();
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) throw DataError(name + ": cannot open file (no such file)");
  // A FIFO would block forever and a device (/dev/zero) never end: only regular files are read.
  if (!std::filesystem::is_regular_file(status))
    throw DataError(name + ": not a regular file (a FIFO, device or directory); give a torch.save file");
  const auto file_size = std::filesystem::file_size(file, ec);
  if (ec) throw DataError(name + ": cannot read its size");
  if (file_size == 0) throw DataError(name + ": the file is empty (an interrupted download or copy?)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError(name + ": cannot open file");
  unsigned char magic[2] = {0, 0};
  in.read(reinterpret_cast<char*>(magic), 2);
  if (!in || magic[0] != 'P' || magic[1] != 'K') {
    if (magic[0] == 0x80)  // a pickle: torch.save's format before PyTorch 1.6
      throw DataError(name +
                      ": a legacy torch.save file (from before PyTorch 1.6). Convert it in Python: python3 -c "
                      "\"import torch,sys; torch.save(dict(torch.load(sys.argv[1], map_location='cpu')), sys.argv[2], "
                      "_use_new_zipfile_serialization=True)\" OLD.pth NEW.pt");
    const bool text = std::isprint(magic[0]) || std::isspace(magic[0]);
    throw DataError(name + (text ? ": a text file, not a torch.save file (an HTML error page saved as the download?)"
                                 : ": not a torch.save file (it is no zip archive)"));
  }
  const auto index = read_zip_index(name, in, file_size);
  in.close();
  try {
    StoredZip zip(name, file_size, index);
    if (!zip.has("data.pkl")) throw DataError(name + ": the archive has no data.pkl");
    std::string pickle = zip.read("data.pkl");
    check_crc(index, name, "data.pkl", pickle.data(), pickle.size());
    Unpickler unpickler(std::move(pickle), zip, index, name);
    const auto root = unpickler.run();
    if (root->kind != Value::Kind::dict)
      throw DataError(name + ": the file holds no dict (a whole pickled model?). Save model.state_dict() instead");
    walk(*root);
  } catch (const DataError&) {
    throw;
  } catch (const std::exception& e) {
    throw DataError(name + ": cannot read the archive: " + torch_message(e));
  }
}

}  // namespace timclr::learn::pickle
