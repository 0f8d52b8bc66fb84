#include "liblearn/deploy/onnx_metadata.hpp"

#include <cstdint>

#include "libdata/core/error.hpp"

namespace timclr::deploy {

namespace {

// One protobuf message's fields, read in order.
class WireReader {
 public:
  WireReader(std::string_view bytes, std::size_t base, const std::string& file)
      : bytes_(bytes), base_(base), file_(file) {}
  bool done() const { return at_ >= bytes_.size(); }

  // The next field's number and wire type.
  std::pair<std::uint64_t, int> tag() {
    const auto t = varint();
    const auto field = t >> 3;
    if (field == 0) fail("a field number 0");
    return {field, static_cast<int>(t & 7)};
  }
  std::uint64_t varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 70; shift += 7) {
      if (done()) fail("a varint past the end");
      const auto byte = static_cast<unsigned char>(bytes_[at_++]);
      if (shift == 63 && byte > 1) fail("a varint past 64 bits");
      v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if (!(byte & 0x80)) return v;
    }
    fail("a varint of more than 10 bytes");
  }
  // A length-delimited field's bytes, and their offset in the file.
  std::pair<std::string_view, std::size_t> bytes() {
    const auto n = varint();
    if (n > bytes_.size() - at_) fail("a length of " + std::to_string(n) + " past the end");
    const auto start = at_;
    at_ += static_cast<std::size_t>(n);
    return {bytes_.substr(start, static_cast<std::size_t>(n)), base_ + start};
  }
  void skip(int wire_type) {
    switch (wire_type) {
      case 0:
        varint();
        return;
      case 1:
        advance(8);
        return;
      case 2:
        bytes();
        return;
      case 5:
        advance(4);
        return;
      default:
        fail("wire type " + std::to_string(wire_type) + " (groups are not ONNX)");
    }
  }

 private:
  void advance(std::size_t n) {
    if (n > bytes_.size() - at_) fail("a fixed-size field past the end");
    at_ += n;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw DataError(file_ + ": not an ONNX model (byte " + std::to_string(base_ + at_) + ": " + what + ")");
  }
  std::string_view bytes_;
  std::size_t base_, at_ = 0;
  const std::string& file_;
};

constexpr std::uint64_t kMetadataProps = 14;  // ModelProto.metadata_props

}  // namespace

std::map<std::string, std::string> onnx_metadata(std::string_view bytes, const std::string& file) {
  std::map<std::string, std::string> out;
  WireReader model(bytes, 0, file);
  while (!model.done()) {
    const auto [field, type] = model.tag();
    if (field != kMetadataProps || type != 2) {
      model.skip(type);
      continue;
    }
    const auto [entry_bytes, offset] = model.bytes();
    WireReader entry(entry_bytes, offset, file);
    std::string key, value;
    while (!entry.done()) {
      const auto [f, t] = entry.tag();
      if ((f == 1 || f == 2) && t == 2)
        (f == 1 ? key : value) = std::string(entry.bytes().first);
      else
        entry.skip(t);
    }
    out[key] = value;
  }
  return out;
}

ExportMetadata onnx_export_metadata(std::string_view bytes, const std::string& file) {
  const auto props = onnx_metadata(bytes, file);
  const auto it = props.find("timclr");
  if (it == props.end())
    throw DataError(file +
                    ": an ONNX model without timclr's metadata (metadata_props \"timclr\"); "
                    "scripts/export-onnx DETECTOR.pt --out FILE.onnx writes it");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(it->second);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(file + ": metadata_props \"timclr\" is not JSON (" + e.what() + ")");
  }
  if (!meta.is_object() || !meta.contains("onnx") || !meta["onnx"].is_object())
    throw DataError(file + ": the metadata has no \"onnx\" entry (the graph's side, batch and names)");
  return ExportMetadata::from_json(meta, file);
}

}  // namespace timclr::deploy
