#include "liblearn/train/checkpoint.hpp"

#include <iomanip>
#include <sstream>

#include <torch/serialize.h>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/io/state_dict.hpp"
#include "liblearn/train/job_config.hpp"

namespace timclr::learn {

namespace {

// Every tensor detached, on the CPU, contiguous: copied from the device once per checkpoint,
// for both the digest and the pickle.
std::map<std::string, torch::Tensor> on_host(const std::map<std::string, torch::Tensor>& tensors) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& [name, t] : tensors) out.emplace(name, t.detach().to(torch::kCPU).contiguous());
  return out;
}

c10::impl::GenericDict tensor_dict(const std::map<std::string, torch::Tensor>& host) {
  c10::impl::GenericDict d(c10::StringType::get(), c10::TensorType::get());
  for (const auto& [name, t] : host) d.insert(name, t);
  return d;
}

// XXH3-128 over every tensor's name, dtype, shape and bytes, in name order (a no-op copy for the
// host tensors save_checkpoint gives it; loaded tensors are on the CPU already).
std::string tensors_digest(const std::map<std::string, torch::Tensor>& tensors) {
  ByteDigest digest;
  for (const auto& [name, tensor] : tensors) {
    const auto t = tensor.detach().to(torch::kCPU).contiguous();
    digest.update(name.data(), name.size() + 1);
    const auto dtype = static_cast<std::int64_t>(t.scalar_type());
    digest.update(&dtype, sizeof dtype);
    for (const auto s : t.sizes()) digest.update(&s, sizeof s);
    digest.update(t.data_ptr(), t.numel() * t.element_size());
  }
  return digest.hex();
}

}  // namespace

void save_checkpoint(const std::filesystem::path& file, const torch::nn::Module& model,
                     const std::map<std::string, torch::Tensor>& optimizer_state, const nlohmann::json& meta) {
  const auto state = on_host(named_state(model)), optim = on_host(optimizer_state);
  nlohmann::json m = meta;
  m["model_digest"] = tensors_digest(state);
  m["optim_digest"] = tensors_digest(optim);
  c10::impl::GenericDict root(c10::StringType::get(), c10::AnyType::get());
  root.insert("model", tensor_dict(state));
  root.insert("optim", tensor_dict(optim));
  root.insert("meta", m.dump());
  const std::vector<char> bytes = torch::pickle_save(root);
  write_file_atomic(file, std::string(bytes.begin(), bytes.end()));
}

LoadedCheckpoint load_checkpoint(const std::filesystem::path& file, torch::nn::Module& model) {
  const std::string name = file.string();
  // The bounded reader (io/state_dict): regular files only, records CRC-checked, every tensor
  // inside its storage, memory bounded by the file's size.
  const auto tree = read_tensor_tree(file);
  if (!tree.dicts.count("model") || !tree.dicts.count("optim") || !tree.metadata.contains("meta") ||
      !tree.metadata["meta"].is_string())
    throw DataError(name + ": not a timclr checkpoint (no model / optim / meta entries)");
  LoadedCheckpoint out;
  try {
    out.meta = nlohmann::json::parse(tree.metadata["meta"].get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw DataError(name + ": the checkpoint's meta entry is not JSON (" + std::string(e.what()) + ")");
  }
  if (!out.meta.is_object()) throw DataError(name + ": the checkpoint's meta entry is not a JSON object");
  if (out.meta.contains("step") && out.meta.contains("total_steps")) {
    const auto& step = out.meta["step"];
    const auto& total = out.meta["total_steps"];
    if (!step.is_number_integer() || !total.is_number_integer() || step.get<std::int64_t>() < 0 ||
        step.get<std::int64_t>() > total.get<std::int64_t>())
      throw DataError(name + ": its step " + step.dump() + " is outside its own 0.." + total.dump() +
                      " steps (a damaged or edited file)");
  }
  const auto& tensors = tree.dicts.at("model");
  out.optimizer_state = tree.dicts.at("optim");
  // Checkpoints since the digest was added carry one; older ones load without the check.
  for (const auto& [key, what] : {std::pair{"model_digest", "model"}, std::pair{"optim_digest", "optim"}}) {
    if (!out.meta.contains(key)) continue;
    const auto& held = std::string(what) == "model" ? tensors : out.optimizer_state;
    if (!out.meta[key].is_string() || out.meta[key].get<std::string>() != tensors_digest(held))
      throw DataError(name + ": its " + what +
                      " tensors do not match the digest they were saved with (a damaged or edited file: resume "
                      "from a copy under checkpoints/ or start the run again)");
  }
  torch::NoGradGuard no_grad;
  for (auto& [tensor_name, t] : named_state(model)) {
    const auto it = tensors.find(tensor_name);
    if (it == tensors.end())
      throw DataError(name + ": checkpoint has no tensor " + tensor_name + " (made by another learner or width?)");
    const auto& src = it->second;
    if (src.sizes() != t.sizes() || src.scalar_type() != t.scalar_type())
      throw DataError(name + ": checkpoint tensor " + tensor_name + " has another shape or type than the model's");
    t.copy_(src);
  }
  return out;
}

namespace {

// The run's checkpoint (save_checkpoint: atomic), and with keep_checkpoints a copy as
// checkpoints/step-NNNNNNN.pt.
void write_run_checkpoint(const RunnerConfig& config, const torch::nn::Module& model,
                          const std::map<std::string, torch::Tensor>& optimizer_state, const nlohmann::json& meta) {
  const fs::path file = checkpoint_path(config.run_dir);
  save_checkpoint(file, model, optimizer_state, meta);
  if (!config.keep_checkpoints) return;
  std::ostringstream name;
  name << "step-" << std::setw(7) << std::setfill('0') << meta.at("step").get<std::int64_t>() << ".pt";
  fs::create_directories(config.run_dir / "checkpoints");
  fs::copy_file(file, config.run_dir / "checkpoints" / name.str(), fs::copy_options::overwrite_existing);
}

}  // namespace

RunCheckpoint::RunCheckpoint(const RunnerConfig& config, torch::nn::Module& model, Optimizer& optimizer,
                             LossScaler& scaler, std::int64_t total_steps, std::int64_t steps_per_epoch, bool lead)
    : config_(config),
      model_(model),
      optimizer_(optimizer),
      scaler_(scaler),
      total_(total_steps),
      steps_per_epoch_(steps_per_epoch),
      lead_(lead) {}

void RunCheckpoint::save(std::int64_t at, const nlohmann::json& hook_states) const {
  if (!lead_) return;
  nlohmann::json meta = {{"step", at}, {"total_steps", total_}, {"steps_per_epoch", steps_per_epoch_}};
  if (!config_.settings.is_null()) meta["settings"] = config_.settings;
  if (!hook_states.is_null()) meta["hooks"] = hook_states;
  auto state = optimizer_.state();
  for (auto& [k, v] : scaler_.state()) state.emplace(k, v);
  write_run_checkpoint(config_, model_, state, meta);
}

std::int64_t RunCheckpoint::restore(nlohmann::json* hook_states) const {
  const fs::path ckpt = checkpoint_path(config_.run_dir);
  const auto loaded = load_checkpoint(ckpt, model_);
  const auto& meta = loaded.meta;
  if (!meta.contains("step") || !meta["step"].is_number_integer())
    throw DataError(ckpt.string() + ": the checkpoint records no step");
  const auto at = meta["step"].get<std::int64_t>();
  if (at < 0 || at > total_)
    throw DataError(ckpt.string() + ": its step " + std::to_string(at) + " is outside this run's 0.." +
                    std::to_string(total_) + " steps (a damaged file, or another run's checkpoint?)");
  if (meta.contains("steps_per_epoch") && meta["steps_per_epoch"] != steps_per_epoch_)
    throw DataError(ckpt.string() + ": made with " + meta["steps_per_epoch"].dump() +
                    " steps per epoch, this run has " + std::to_string(steps_per_epoch_) +
                    " (another --batch, --nominal-batch or cache?)");
  if (meta.contains("settings") && !config_.settings.is_null()) {
    try {
      check_resume_settings(config_.run_dir, meta["settings"], config_.settings, config_.settings_free,
                            config_.settings_before);
    } catch (const DataError& e) {
      throw DataError(ckpt.string() + ": the run's settings now differ from those its checkpoint was saved with (" +
                      e.what() + "); was config.json edited? Restore it, or start a new run");
    }
  }
  try {
    optimizer_.load_state(loaded.optimizer_state);
    scaler_.load_state(loaded.optimizer_state);
  } catch (const DataError& e) {
    throw DataError(ckpt.string() + ": " + e.what());
  }
  if (hook_states != nullptr) {
    *hook_states = meta.contains("hooks") ? meta["hooks"] : nlohmann::json();
    if (!hook_states->is_null() && !hook_states->is_object())
      throw DataError(ckpt.string() + ": the checkpoint's \"hooks\" entry is not a JSON object");
  }
  return at;
}

}  // namespace timclr::learn
