// bench_det_batches DET_SHARDS [SIZE [BATCH [EPOCHS]]]: images per second of the detection batch
// iterator (default augmentation, reading from the shards each epoch) at SIZE px (default 416),
// batch BATCH (default 8), with 1 and 2 augmentation threads, without and with mosaic (p 0.5).
// The caller consumes nothing: the number is the iterator's throughput.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "libdata/batches/detection_batches.hpp"
#include "libdata/shards/detection_shard_reader.hpp"

using namespace timclr;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_det_batches DET_SHARDS [SIZE [BATCH [EPOCHS]]]\n");
    return 2;
  }
  try {
    const shards::DetectionShardReader reader(argv[1]);
    const int size = argc > 2 ? std::atoi(argv[2]) : 416;
    const std::size_t batch = argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 8;
    const int epochs = argc > 4 ? std::atoi(argv[4]) : 3;
    std::printf("%zu images of %d px in the shards, output %d px, batch %zu, %d epochs per row\n", reader.size(),
                reader.image_size(), size, batch, epochs);
    {
      // The process's first batches run measurably slower (allocator and page-cache warm-up):
      // two unmeasured epochs before any row.
      batches::DetectionBatchConfig c;
      c.batch_size = batch;
      c.augment.size = size;
      batches::DetectionBatchIterator it(reader, c);
      for (std::uint64_t e = 0; e < 2; ++e) {
        it.start_epoch(e);
        while (auto b = it.next()) it.recycle(std::move(*b));
      }
    }
    std::printf("%8s %8s %10s %10s\n", "threads", "mosaic", "images/s", "ms/batch");
    for (double mosaic : {0.0, 0.5}) {
      for (int threads : {1, 2}) {
        batches::DetectionBatchConfig c;
        c.batch_size = batch;
        c.threads = threads;
        c.augment.size = size;
        c.augment.mosaic = mosaic;
        batches::DetectionBatchIterator it(reader, c);
        while (auto b = it.next()) it.recycle(std::move(*b));  // warm-up epoch: buffers, page cache
        std::size_t images = 0, count = 0;
        const auto t0 = Clock::now();
        for (int e = 1; e <= epochs; ++e) {
          it.start_epoch(static_cast<std::uint64_t>(e));
          while (auto b = it.next()) {
            images += b->size();
            ++count;
            it.recycle(std::move(*b));
          }
        }
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        std::printf("%8d %8.1f %10.1f %10.2f\n", threads, mosaic, images / s, 1000 * s / static_cast<double>(count));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_det_batches: %s\n", e.what());
    return 1;
  }
  return 0;
}
