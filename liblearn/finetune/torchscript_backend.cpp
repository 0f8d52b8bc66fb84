#include "liblearn/finetune/torchscript_backend.hpp"

#include <torch/script.h>
#include <torch/torch.h>

#include "libdata/core/error.hpp"
#include "liblearn/core/runtime.hpp"

namespace timclr::learn {

namespace fs = std::filesystem;

namespace {

class TorchScriptBackend : public deploy::Backend {
 public:
  TorchScriptBackend(const fs::path& path, const deploy::DetectorOptions& options) {
    if (options.device != "cpu")
      throw DataError("--device " + options.device + ": the torchscript backend runs on cpu (use --backend torch)");
    threads_ = set_threads(options.threads);
    torch::jit::ExtraFilesMap extra{{"timclr.json", ""}};
    try {
      module_ = torch::jit::load(path.string(), torch::Device(torch::kCPU), extra);
    } catch (const c10::Error& e) {
      throw DataError(path.string() + ": not a TorchScript archive libtorch loads (" +
                      std::string(e.what_without_backtrace()).substr(0, 300) + ")");
    }
    if (extra["timclr.json"].empty())
      throw DataError(path.string() +
                      ": a TorchScript archive without timclr's metadata (extra file timclr.json); "
                      "scripts/export-torchscript DETECTOR.pt --out FILE.torchscript writes it");
    nlohmann::json meta;
    try {
      meta = nlohmann::json::parse(extra["timclr.json"]);
    } catch (const nlohmann::json::exception& e) {
      throw DataError(path.string() + ": timclr.json is not JSON (" + e.what() + ")");
    }
    metadata_ = deploy::ExportMetadata::from_json(meta, path.string());
    if (metadata_.graph != "torchscript")
      throw DataError(path.string() + ": the metadata has no \"torchscript\" entry (its side and input names)");
    module_.eval();
    // The optimisation export-torchscript chose by timing both graphs (it cannot be saved, so it
    // is made here): every conv on oneDNN with prepacked weights and its activation fused.
    optimize_ = meta["torchscript"].value("optimize", std::string("none"));
    if (optimize_ == "mkldnn") {
      module_ = torch::jit::optimize_for_inference(module_);
    } else if (optimize_ != "none") {
      throw DataError(path.string() + ": metadata torchscript.optimize '" + optimize_ + "': expected none or mkldnn");
    }
    // The JIT's profiling executor optimises a graph over its first runs: run them here, so that
    // open() pays for them and the first frame does not.
    const std::size_t plane = static_cast<std::size_t>(metadata_.size) * metadata_.size;
    const std::vector<float> zeros(3 * plane, 0.0f);
    for (int i = 0; i < 2; ++i) forward(zeros.data(), zeros.data(), 1);
  }

  const deploy::ExportMetadata& metadata() const override { return metadata_; }
  std::string name() const override { return "torchscript (" + optimize_ + ")"; }
  int threads() const override { return threads_; }

  std::vector<std::vector<float>> forward(const float* rgb, const float* depth, int batch) override {
    torch::NoGradGuard no_grad;
    const std::int64_t s = metadata_.size;
    std::vector<std::vector<float>> maps(metadata_.graph_outputs.size());
    deploy::for_each_graph_chunk(
        metadata_, metadata_.graph_inputs, rgb, depth, batch, "TorchScript graph",
        [&](int images, const std::vector<deploy::GraphInput>& graph_inputs) {
          std::vector<torch::jit::IValue> inputs;
          for (const auto& in : graph_inputs)
            inputs.emplace_back(
                torch::from_blob(const_cast<float*>(in.data), {images, in.channels, s, s}, torch::kFloat));
          const auto out = module_.forward(inputs);
          if (!out.isTuple() || out.toTuple()->elements().size() != maps.size())
            throw DataError("detect: the TorchScript graph did not return " + std::to_string(maps.size()) + " maps");
          const auto& elements = out.toTuple()->elements();
          for (std::size_t k = 0; k < maps.size(); ++k) {
            const auto map = elements[k].toTensor().to(torch::kFloat).contiguous();
            maps[k].insert(maps[k].end(), map.data_ptr<float>(), map.data_ptr<float>() + map.numel());
          }
        });
    return maps;
  }

 private:
  torch::jit::Module module_;
  deploy::ExportMetadata metadata_;
  std::string optimize_;
  int threads_ = 1;
};

}  // namespace

deploy::BackendEntry torchscript_backend_entry() {
  return {
      "torchscript", "frozen TorchScript graphs (.torchscript, scripts/export-torchscript)",
      [](const fs::path& p) { return p.extension() == ".torchscript"; },
      [](const fs::path& p, const deploy::DetectorOptions& o) { return std::make_unique<TorchScriptBackend>(p, o); }};
}

}  // namespace timclr::learn
