#include "liblearn/deploy/opencv_backend.hpp"

#include <fstream>
#include <iterator>
#include <thread>

#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>

#include "libdata/core/error.hpp"
#include "liblearn/deploy/onnx_metadata.hpp"

namespace timclr::deploy {

namespace fs = std::filesystem;

namespace {

class OpenCvBackend : public Backend {
 public:
  OpenCvBackend(const fs::path& file, const DetectorOptions& options) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw DataError(file.string() + ": cannot open the ONNX file");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    metadata_ = onnx_export_metadata(bytes, file.string());
    inputs_ = metadata_.graph_inputs;
    outputs_ = metadata_.graph_outputs;
    try {
      net_ = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
    } catch (const cv::Exception& e) {
      throw DataError(file.string() + ": OpenCV DNN cannot read the graph (" + e.what() + ")");
    }
    if (options.device == "cuda") {
      net_.setPreferableBackend(cv::dnn::DNN_BACKEND_CUDA);
      net_.setPreferableTarget(cv::dnn::DNN_TARGET_CUDA);
    } else if (options.device != "cpu") {
      throw DataError("--device " + options.device + ": expected cpu or cuda");
    }
    threads_ =
        options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    cv::setNumThreads(threads_);
  }

  const ExportMetadata& metadata() const override { return metadata_; }
  std::string name() const override { return "opencv"; }
  int threads() const override { return threads_; }

  std::vector<std::vector<float>> forward(const float* rgb, const float* depth, int batch) override {
    const int s = metadata_.size;
    std::vector<std::vector<float>> out(outputs_.size());
    for_each_graph_chunk(metadata_, inputs_, rgb, depth, batch, "ONNX graph",
                         [&](int images, const std::vector<GraphInput>& inputs) {
                           for (const auto& in : inputs) {
                             const int shape[] = {images, in.channels, s, s};
                             // cv::dnn copies its inputs, so a view of the caller's buffer is enough.
                             net_.setInput(cv::Mat(4, shape, CV_32F, const_cast<float*>(in.data)), in.name);
                           }
                           std::vector<cv::Mat> maps;
                           net_.forward(maps, outputs_);
                           for (std::size_t k = 0; k < maps.size(); ++k) {
                             const cv::Mat m = maps[k].isContinuous() ? maps[k] : maps[k].clone();
                             out[k].insert(out[k].end(), m.ptr<float>(), m.ptr<float>() + m.total());
                           }
                         });
    return out;
  }

 private:
  ExportMetadata metadata_;
  cv::dnn::Net net_;
  std::vector<std::string> inputs_, outputs_;
  int threads_ = 1;
};

}  // namespace

BackendEntry opencv_backend_entry() {
  return {"opencv", "ONNX exports (.onnx, scripts/export-onnx)",
          [](const fs::path& p) { return p.extension() == ".onnx"; },
          [](const fs::path& p, const DetectorOptions& o) { return std::make_unique<OpenCvBackend>(p, o); }};
}

}  // namespace timclr::deploy
