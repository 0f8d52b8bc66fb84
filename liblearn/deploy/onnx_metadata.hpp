#pragma once
// The `metadata_props` of an ONNX model file (ModelProto field 14: repeated
// StringStringEntryProto {key = 1, value = 2}), read straight from the protobuf wire format:
// OpenCV DNN reads the graph but not these, and no protobuf library is needed for two strings.
// The rest of the file is skipped by its wire types (varint, 64-bit, length-delimited, 32-bit).
#include <map>
#include <string>
#include <string_view>

#include "liblearn/deploy/export_metadata.hpp"

namespace timclr::deploy {

// Key → value of every metadata entry (a later entry of one key wins). DataError naming `file`
// and the byte offset on a truncated or malformed message (a length past the end, a varint of
// more than 10 bytes, a group or an unknown wire type).
std::map<std::string, std::string> onnx_metadata(std::string_view bytes, const std::string& file);

// The detector export metadata scripts/export-onnx put in an ONNX file (metadata_props
// "timclr", a JSON object with an "onnx" entry: side, batch, input and output names), checked
// by ExportMetadata::from_json. DataError naming `file` for a file without it, metadata that is
// not JSON, or one without the "onnx" entry.
ExportMetadata onnx_export_metadata(std::string_view bytes, const std::string& file);

}  // namespace timclr::deploy
