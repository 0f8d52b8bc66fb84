#pragma once
// The bounded reader of torch.save archives that every weight file timclr reads goes through:
// the zip's central directory (stored records only, CRC-32 checked), and an interpreter of the
// pickle opcodes torch.save emits (protocol 2, plus protocol 4's framing), with bounds that keep
// a hostile file from taking memory or stack out of proportion to its size (the limits are in
// pickle.cpp; tests/learn/hostile_files_test.cpp and hostile_pickles.py try them). What the
// values mean (a state dict, a checkpoint) is state_dict.hpp's business.
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

namespace timclr::learn::pickle {

struct Value;
using ValuePtr = std::shared_ptr<Value>;

struct Global {
  std::string module, name;
};
struct Storage {
  torch::Tensor flat;  // 1-D tensor over the record's bytes
};
struct Mark {};

struct Value {
  enum class Kind { none, boolean, integer, real, string, tuple, list, dict, global, tensor, storage, mark };
  Kind kind = Kind::none;
  bool b = false;
  std::int64_t i = 0;
  double f = 0;
  std::string s;
  std::vector<ValuePtr> items;                         // tuple / list
  std::vector<std::pair<ValuePtr, ValuePtr>> entries;  // dict, in insertion order
  Global global;
  torch::Tensor tensor;

  static ValuePtr create(Kind k) {
    auto v = std::make_shared<Value>();
    v->kind = k;
    return v;
  }
};

// Opens `file` as a torch.save archive, checks its zip directory, runs the pickle and hands the
// root value to `walk` (the values live as long as the interpreter, so `walk` copies out what it
// keeps). DataError naming the file for everything that is not a readable torch.save file, and
// when the root is not a dict (a whole pickled model).
void read_archive(const std::filesystem::path& file, const std::function<void(const Value&)>& walk);

// A metadata value as JSON (tensors and globals as null); DataError naming `file` when lists or
// dicts nest deeper than 64 levels.
nlohmann::json to_json(const Value& v, const std::string& file, int depth = 0);

// JSON as the IValue torch::pickle_save writes (dicts str -> any, lists, scalars, strings).
c10::IValue to_ivalue(const nlohmann::json& j);

}  // namespace timclr::learn::pickle
