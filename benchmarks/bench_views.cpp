// Augmented RGB-D views per second per core at 224 x 224 (MoCo v3 recipe, both views of a pair,
// normalised to float), through AugmentedBatchIterator, on 1 and 2 threads.
//   bench_views [--pairs N] [--cache DIR] [--batch B]
// Always measures an in-memory source of 455 x 256 pairs; with --cache also a real pair cache
// (ShardReader: HDF5 reads and decompression included). Prints numbers, asserts nothing.
#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "libdata/augment/view_transform.hpp"
#include "libdata/batches/pair_batch_iterator.hpp"
#include "libdata/shards/shard_reader.hpp"

namespace {

using namespace timclr;

// Smooth random colour fields with a few edges, closer to camera frames than white noise.
class SyntheticPairs : public shards::PairSource {
 public:
  explicit SyntheticPairs(std::size_t count) {
    cv::RNG rng(7);
    for (std::size_t i = 0; i < count; ++i) {
      shards::PairRecord record;
      for (int t = 0; t < 2; ++t) {
        cv::Mat coarse(16, 28, CV_8UC3), depth_coarse(16, 28, CV_16UC1);
        rng.fill(coarse, cv::RNG::UNIFORM, 0, 256);
        rng.fill(depth_coarse, cv::RNG::UNIFORM, 0, 4500);
        cv::resize(coarse, record.rgb[t], cv::Size(455, 256), 0, 0, cv::INTER_CUBIC);
        cv::resize(depth_coarse, record.depth[t], cv::Size(455, 256), 0, 0, cv::INTER_NEAREST);
        cv::rectangle(record.rgb[t], cv::Rect(100 + t * 10, 60, 80, 150), cv::Scalar(230, 200, 180), cv::FILLED);
      }
      record.meta.sample = "S001C001P001R001A001";
      pairs_.push_back(record);
    }
  }
  std::size_t size() const override { return pairs_.size(); }
  shards::PairRecord read(std::size_t i) const override {
    shards::PairRecord record = pairs_[i];
    for (int t = 0; t < 2; ++t) {  // a real source hands out fresh frames
      record.rgb[t] = record.rgb[t].clone();
      record.depth[t] = record.depth[t].clone();
    }
    return record;
  }

 private:
  std::vector<shards::PairRecord> pairs_;
};

// CPU time of this thread: stage costs that other processes on a shared machine do not inflate.
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// Runs whole epochs until at least `pairs` pairs went through; prints views/s.
void measure(const char* label, const shards::PairSource& source, int threads, std::size_t pairs, std::size_t batch) {
  batches::BatchConfig config;
  config.batch_size = std::min(batch, source.size());
  config.threads = threads;
  config.seed = 1;
  batches::AugmentedBatchIterator batches(source, config);
  batches.next();  // warm-up: pools, page faults, first HDF5 chunks
  std::size_t done = 0;
  const double cpu0 = cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  for (std::uint64_t epoch = 1; done < pairs; ++epoch) {
    batches.start_epoch(epoch);
    while (done < pairs) {
      auto b = batches.next();
      if (!b) break;
      done += b->size();
      batches.recycle(std::move(*b));
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;
  const double views = 2.0 * static_cast<double>(done) / wall;
  // On a busy machine wall time overstates the cost; views per CPU-second is the per-core rate
  // the augmentation would reach on an idle core.
  std::printf(
      "%-7s threads %d: %7.0f views/s wall, %7.0f per thread; %7.0f views per CPU-second "
      "(cpu %.2f s, wall %.2f s, %zu pairs)\n",
      label, threads, views, views / threads, 2.0 * static_cast<double>(done) / cpu, cpu, wall, done);
}

// Single-thread CPU cost of each stage, so optimisation effort goes where the time is.
void profile_stages(const shards::PairSource& source, std::size_t pairs) {
  const augment::AugmentConfig config;
  std::vector<float> rgb_out(3 * 224 * 224), depth_out(224 * 224);
  double read = 0, draw = 0, apply = 0, normalize = 0;
  for (std::size_t i = 0; i < pairs; ++i) {
    auto t0 = thread_seconds();
    const auto record = source.read(i % source.size());
    auto t1 = thread_seconds();
    read += (t1 - t0);
    for (std::uint64_t v = 0; v < 2; ++v) {
      t0 = thread_seconds();
      const auto params = augment::draw_view_params(config, {1, 0, i, v}, record.rgb[v].size());
      t1 = thread_seconds();
      const auto view = augment::apply_view(params, config, record.rgb[v], record.depth[v]);
      const auto t2 = thread_seconds();
      augment::normalize_rgb(view.rgb, rgb_out.data());
      augment::normalize_depth(view.depth, depth_out.data());
      const auto t3 = thread_seconds();
      draw += (t1 - t0);
      apply += (t2 - t1);
      normalize += (t3 - t2);
    }
  }
  const double per_view = 1e6 / (2.0 * static_cast<double>(pairs));
  std::printf("stages per view (us): read %.0f  draw %.1f  crop+resize+photometric %.0f  normalise %.0f\n",
              read * per_view, draw * per_view, apply * per_view, normalize * per_view);
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t pairs = 2000, batch = 64;
  std::string cache;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--pairs")
      pairs = std::strtoull(argv[i + 1], nullptr, 10);
    else if (flag == "--batch")
      batch = std::strtoull(argv[i + 1], nullptr, 10);
    else if (flag == "--cache")
      cache = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: bench_views [--pairs N] [--batch B] [--cache DIR]\n");
      return 2;
    }
  }
  const SyntheticPairs memory(64);
  profile_stages(memory, 200);
  for (const int threads : {1, 2}) measure("memory", memory, threads, pairs, batch);
  if (!cache.empty()) {
    const shards::ShardReader reader(cache);
    std::printf("cache %s: %zu pairs\n", cache.c_str(), reader.size());
    for (const int threads : {1, 2}) measure("cache", reader, threads, pairs, batch);
  }
  return 0;
}
