#include "liblearn/finetune/torch_backend.hpp"

#include <torch/torch.h>

#include "libdata/core/error.hpp"
#include "liblearn/backbones/batch_norm.hpp"
#include "liblearn/core/runtime.hpp"
#include "liblearn/deploy/detector.hpp"
#include "liblearn/finetune/detector_run.hpp"
#include "liblearn/finetune/torchscript_backend.hpp"
#include "liblearn/io/state_dict.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

namespace {

torch::Device parse_device(const std::string& name) {
  if (name == "cpu") return torch::kCPU;
  if (name == "cuda") {
    if (!torch::cuda::is_available()) throw DataError("--device cuda: no CUDA device (or a CPU build of libtorch)");
    return torch::kCUDA;
  }
  throw DataError("--device " + name + ": expected cpu or cuda");
}

class TorchBackend : public deploy::Backend {
 public:
  TorchBackend(const fs::path& path, const deploy::DetectorOptions& options) : device_(parse_device(options.device)) {
    threads_ = set_threads(options.threads);
    nlohmann::json meta;
    if (fs::is_directory(path)) {
      const auto run = load_detector_run(path, /*fold_bn=*/true, device_);
      model_ = run.model;
      meta = detector_metadata(run.model->config(), run.size, run.category_ids, run.category_names, run.input);
    } else {
      const auto dict = read_state_dict(path);
      const auto config = detector_config_of_export(dict.metadata, path.string());
      model_ = MYoloV4(config);
      const auto report = load_into(*model_, dict, "", "");
      if (!report.missing.empty() || !report.mismatched.empty())
        throw DataError(path.string() + ": the export does not fit the network its metadata describes (" +
                        report.summary() + (report.mismatched.empty() ? "" : "; " + report.mismatched.front()) +
                        (report.missing.empty() ? "" : "; missing " + report.missing.front()) + ")");
      model_->eval();
      model_->to(device_);
      fold_batch_norms(*model_);
      if (device_.is_cpu() && model_->channels_last_pays(1, dict.metadata.value("size", 416)))
        model_->set_memory_format(at::MemoryFormat::ChannelsLast);
      meta = dict.metadata;
    }
    metadata_ = deploy::ExportMetadata::from_json(meta, path.string());
    // One image at a side where libtorch would send the 3x3 convs of a batch of one to its
    // native kernel (channels_last_pays false) runs as a batch of two, the image and a blank one:
    // every conv then goes to oneDNN, 5x faster at 128 px (29 ms against 152, width 1, 2 threads;
    // README, "The detector in a robot's program"). Folded BN has no batch statistics, so the
    // image's maps are its own.
    pad_single_ = device_.is_cpu() && !model_->channels_last_pays(1, metadata_.size);
    if (pad_single_) model_->set_memory_format(at::MemoryFormat::ChannelsLast);
  }

  const deploy::ExportMetadata& metadata() const override { return metadata_; }
  std::string name() const override { return "torch"; }
  int threads() const override { return threads_; }

  std::vector<std::vector<float>> forward(const float* rgb, const float* depth, int batch) override {
    torch::NoGradGuard no_grad;
    const std::int64_t s = metadata_.size, b = batch;
    const bool pad = pad_single_ && b == 1;
    const auto input = [&](const float* data, std::int64_t channels) {
      if (!data) return torch::Tensor();
      auto x = torch::from_blob(const_cast<float*>(data), {b, channels, s, s}, torch::kFloat).to(device_);
      return pad ? torch::cat({x, torch::zeros_like(x)}) : x;
    };
    const auto out = model_->forward(input(rgb, 3), input(depth, 1));
    std::vector<std::vector<float>> maps;
    for (auto map : out.maps) {
      if (pad) map = map.narrow(0, 0, 1);
      // [B, A, H, W, D] -> [B, A, D, H, W]: the heads' own [B, A D, H, W] layout (the ONNX outputs').
      const auto heads = map.permute({0, 1, 4, 2, 3}).to(torch::kCPU, torch::kFloat).contiguous();
      maps.emplace_back(heads.data_ptr<float>(), heads.data_ptr<float>() + heads.numel());
    }
    return maps;
  }

 private:
  torch::Device device_;
  MYoloV4 model_{nullptr};
  deploy::ExportMetadata metadata_;
  int threads_ = 1;
  bool pad_single_ = false;  // run one image as a batch of two (oneDNN's convs)
};

}  // namespace

void register_torch_backend() {
  deploy::register_backend(
      {"torch", "finetune run directories and `finetune export` files (.pt)",
       [](const fs::path& p) {
         return (fs::is_directory(p) && fs::exists(p / "config.json")) || p.extension() == ".pt";
       },
       [](const fs::path& p, const deploy::DetectorOptions& o) { return std::make_unique<TorchBackend>(p, o); }});
  deploy::register_backend(torchscript_backend_entry());
}

}  // namespace timclr::learn
