#include "learn/learn_fixture.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>
#include <vector>

#include "libdata/core/files.hpp"
#include "support/test_support.hpp"

namespace timclr::test {

namespace fs = std::filesystem;

namespace {

// Runs `steps` (timclr arguments) once per machine into `root`, under a lock that parallel test
// processes share; a finished build leaves root/ok. What a killed build left in `root` is
// removed first.
void build_once(const fs::path& root, const std::vector<std::string>& steps) {
  fs::create_directories(root);
  const int fd = ::open((root / ".lock").c_str(), O_CREAT | O_RDWR, 0644);
  ::flock(fd, LOCK_EX);
  if (!fs::exists(root / "ok")) {
    for (const auto& entry : fs::directory_iterator(root))
      if (entry.path().filename() != ".lock") fs::remove_all(entry.path());
    for (const auto& args : steps) {
      const auto res = run_timclr(args);
      if (res.status != 0) {
        ::close(fd);
        throw std::runtime_error("fixture step failed: timclr " + args + "\n" + res.output);
      }
    }
    run_command("touch " + (root / "ok").string());
  }
  ::close(fd);
}

}  // namespace

fs::path learn_pair_cache() {
  static const fs::path cache = [] {
    const fs::path root = fs::temp_directory_path() / "timclr-learn-fixture-v1";
    const std::string r = root.string();
    build_once(root, {"synth ntu --out " + r + "/ntu --samples 12 --frames 80 --size 320x180 --seed 1",
                      "ntu index --root " + r + "/ntu --out " + r + "/catalog.json",
                      "ntu register --catalog " + r + "/catalog.json --out " + r + "/registration.json",
                      "pairs build --root " + r + "/ntu --catalog " + r + "/catalog.json --registration " + r +
                          "/registration.json --out " + r +
                          "/pairs --delta-t 20 --pairs-per-video 4 --size 64 "
                          "--shard-pairs 16"});
    return root / "pairs";
  }();
  return cache;
}

fs::path learn_detection_fixture() {
  static const fs::path root = [] {
    const fs::path root = fs::temp_directory_path() / "timclr-detect-fixture-v2";
    const std::string r = root.string();
    build_once(root,
               {"synth people --out " + r + "/people --images 48 --size 320x180 --seed 3",
                "labels import --format ma --root " + r + "/people --out " + r + "/people.json",
                "labels relabel " + r + "/people.json --map ma-person --out " + r + "/person.json",
                "labels split " + r + "/person.json --ratios train=0.75,test=0.25 --group-by none --seed 0 --out " + r +
                    "/split.json",
                "labels shards " + r + "/split.json --split train --size 128 --out " + r + "/train",
                "labels shards " + r + "/split.json --split test --size 128 --out " + r + "/test"});
    return root;
  }();
  return root;
}

std::string tiny_pretrain(const fs::path& out, const std::map<std::string, std::string>& overrides) {
  std::map<std::string, std::string> flags = {{"--learner", "timclr"}, {"--shards", learn_pair_cache().string()},
                                              {"--out", out.string()}, {"--size", "32"},
                                              {"--batch", "8"},        {"--width", "0.125"},
                                              {"--mlp-hidden", "64"},  {"--proj-dim", "32"},
                                              {"--epochs", "4"},       {"--warmup-epochs", "1"},
                                              {"--threads", "1"},      {"--data-threads", "1"}};
  for (const auto& [k, v] : overrides) flags[k] = v;
  std::string cmd = "pretrain --quiet";
  for (const auto& [k, v] : flags)
    if (!v.empty()) cmd += " " + k + (v == "-" ? "" : " " + v);
  return cmd;
}

std::map<std::string, torch::Tensor> checkpoint_tensors(const fs::path& file, const std::string& part) {
  const std::string bytes = read_file(file);
  const auto root = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end())).toGenericDict();
  std::map<std::string, torch::Tensor> out;
  for (const auto& e : root.at(part).toGenericDict()) out[e.key().toStringRef()] = e.value().toTensor();
  return out;
}

std::map<std::string, torch::Tensor> checkpoint_model(const fs::path& file) {
  return checkpoint_tensors(file, "model");
}

std::vector<nlohmann::json> read_metrics(const fs::path& run) {
  std::vector<nlohmann::json> out;
  std::ifstream in(run / "metrics.jsonl");
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

std::string torch_python() {
  static const std::string python = [] {
    const auto r = run_command("/usr/bin/python3 -c 'import torch, torchvision' 2>&1");
    return r.status == 0 ? std::string("/usr/bin/python3") : std::string();
  }();
  return python;
}

int free_port() {
  return std::stoi(run_command("/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind((\"127.0.0.1\", 0)); "
                               "print(s.getsockname()[1])'")
                       .output);
}

std::string reference_script() { return std::string(TIMCLR_SOURCE_DIR) + "/tests/learn/reference.py"; }

}  // namespace timclr::test
