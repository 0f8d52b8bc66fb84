#pragma once
// State dicts as files that Python's torch.load reads and writes.
//
// Reading: any zip-format file written by torch.save(state_dict) (an OrderedDict, as
// torchvision's checkpoints are; libtorch 1.13's pickle_load turns those into None) or by
// torch::pickle_save (a plain dict), timclr's checkpoints included: one bounded reader for every
// file timclr reads (libtorch's own pickle_load checks no bounds): the archive and its pickle are
// read by pickle.hpp's interpreter, tensors from the zip's data/ records; this file gives the
// values their meaning (tensors, metadata, wrappers).
// Pre-1.6 "legacy" files are refused with the one-line conversion to run in Python.
//
// Writing: a plain dict str -> tensor (plus str -> dict metadata entries) through
// torch::pickle_save, written atomically.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

namespace timclr::learn {

struct StateDict {
  std::map<std::string, torch::Tensor> tensors;        // CPU tensors, contiguous
  nlohmann::json metadata = nlohmann::json::object();  // non-tensor entries (nested dicts, numbers, strings)
  std::vector<std::string> notes;                      // what reading adapted, for the load report
};

// DataError naming the file: unreadable, empty, text, not a zip, a legacy file (with the
// conversion command), a compressed record (torch.save writes none: a zip bomb), a record that
// fails its CRC-32, a whole pickled Python object (with the state_dict() hint), or a pickle
// construct a state dict does not use. Wrappers are unwrapped and said in `notes`: a file whose
// root holds no tensor but a 'state_dict' / 'model_state_dict' / 'model' / 'net' / 'weights'
// dict of them, and names that all start with DataParallel's "module.".
StateDict read_state_dict(const std::filesystem::path& file);

// The same reader, for a file whose root dict holds dicts of tensors beside other entries (a
// timclr checkpoint: "model", "optim", "meta"): each tensor dict by its key, the rest as JSON.
struct TensorTree {
  std::map<std::string, std::map<std::string, torch::Tensor>> dicts;
  nlohmann::json metadata = nlohmann::json::object();
};
TensorTree read_tensor_tree(const std::filesystem::path& file);

// Writes `tensors` (moved to CPU) and, when not empty, `metadata` under the key "__metadata__"
// (nested str -> str / int / float / bool / dict), atomically.
void write_state_dict(const std::filesystem::path& file, const StateDict& dict);

// What loading weights into a module did, for the user's report.
struct LoadReport {
  std::vector<std::string> loaded;      // module names that got a tensor
  std::vector<std::string> adapted;     // loaded after a documented adaptation (e.g. conv1 averaged)
  std::vector<std::string> skipped;     // file entries that the module has no use for
  std::vector<std::string> missing;     // module tensors the file does not have (left as initialised)
  std::vector<std::string> mismatched;  // same name, other shape: "name: file [..] vs model [..]"
  std::string summary() const;          // one line with the counts
};

// Copies the entries of `dict` whose name starts with `from_prefix` into the parameters and
// buffers of `module` named `to_prefix` + the rest. With `average_input_channels`, a 4-D weight
// whose only difference is the input channel count (3 in the file, 1 in the module) is averaged
// over its input channels (RGB conv1 -> depth conv1). Shape mismatches are reported, not loaded;
// the caller decides whether they are fatal.
LoadReport load_into(torch::nn::Module& module, const StateDict& dict, const std::string& from_prefix,
                     const std::string& to_prefix, bool average_input_channels = false);

// A branch of a model: the word messages use ("rgb", "depth", "fusion") and the module's
// tensor name prefixes that make it up.
struct Branch {
  std::string name;
  std::vector<std::string> prefixes;
};

// The one weight loader of every --init flag (pretrain --init-rgb / --init-depth, finetune
// --init / --init-rgb / --init-depth / --init-fusion): `branch` of `module` from `dict`, read
// from `source`. Per prefix the module has: the dict's tensors under the same prefix (a timclr
// export or run); else, for a trunk ("rgb." / "depth."), a torchvision ResNet-18's unprefixed
// tensors ("conv1.weight"); else, for "depth.", an RGB-only export's "rgb." trunk (said on
// `log`). A depth conv1 with fewer input channels takes the mean over the file's. The report goes
// to `log`: counts, each adaptation, how many entries were skipped, each tensor left new.
// DataError naming `source` when tensors do not fit (each listed, with `hint`, e.g. "another
// --width?"), or when nothing loads.
LoadReport load_branch(torch::nn::Module& module, const StateDict& dict, const std::string& source,
                       const Branch& branch, std::ostream& log, const std::string& hint);

// The parameters and buffers of `module` whose names start with `prefix` (prefix kept).
std::map<std::string, torch::Tensor> named_state(const torch::nn::Module& module, const std::string& prefix = "");

}  // namespace timclr::learn
