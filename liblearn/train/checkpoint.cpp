#include "liblearn/train/checkpoint.hpp"

#include <torch/serialize.h>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/io/state_dict.hpp"

namespace timclr::learn {

namespace {
c10::impl::GenericDict tensor_dict(const std::map<std::string, torch::Tensor>& tensors) {
  c10::impl::GenericDict d(c10::StringType::get(), c10::TensorType::get());
  for (const auto& [name, t] : tensors) d.insert(name, t.detach().to(torch::kCPU).contiguous());
  return d;
}
}  // namespace

void save_checkpoint(const std::filesystem::path& file, const torch::nn::Module& model,
                     const std::map<std::string, torch::Tensor>& optimizer_state, const nlohmann::json& meta) {
  c10::impl::GenericDict root(c10::StringType::get(), c10::AnyType::get());
  root.insert("model", tensor_dict(named_state(model)));
  root.insert("optim", tensor_dict(optimizer_state));
  root.insert("meta", meta.dump());
  const std::vector<char> bytes = torch::pickle_save(root);
  write_file_atomic(file, std::string(bytes.begin(), bytes.end()));
}

LoadedCheckpoint load_checkpoint(const std::filesystem::path& file, torch::nn::Module& model) {
  const std::string name = file.string();
  const std::string bytes = read_file(file);
  c10::IValue root;
  try {
    root = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end()));
  } catch (const std::exception& e) {
    throw DataError(name + ": not a readable checkpoint: " + std::string(e.what()).substr(0, 160));
  }
  if (!root.isGenericDict()) throw DataError(name + ": not a timclr checkpoint");
  const auto dict = root.toGenericDict();
  if (!dict.contains("model") || !dict.contains("optim") || !dict.contains("meta"))
    throw DataError(name + ": not a timclr checkpoint (no model / optim / meta entries)");
  const auto tensors = dict.at("model").toGenericDict();
  LoadedCheckpoint out;
  torch::NoGradGuard no_grad;
  for (auto& [tensor_name, t] : named_state(model)) {
    if (!tensors.contains(tensor_name))
      throw DataError(name + ": checkpoint has no tensor " + tensor_name + " (made by another learner or width?)");
    const auto src = tensors.at(tensor_name).toTensor();
    if (src.sizes() != t.sizes())
      throw DataError(name + ": checkpoint tensor " + tensor_name + " has another shape than the model's");
    t.copy_(src);
  }
  for (const auto& entry : dict.at("optim").toGenericDict())
    out.optimizer_state[entry.key().toStringRef()] = entry.value().toTensor();
  out.meta = nlohmann::json::parse(dict.at("meta").toStringRef());
  return out;
}

}  // namespace timclr::learn
