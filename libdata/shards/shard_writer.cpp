#include "libdata/shards/shard_writer.hpp"

#include <vector>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/write_env.hpp"
#include "libdata/shards/h5.hpp"

namespace timclr::shards {

struct ShardWriter::State {
  std::filesystem::path target, partial;
  struct {
    int height, width, deflate_level, views;
  } layout;
  h5::Handle file, rgb, depth, view_rgb, view_depth;
  std::vector<std::string> samples;
  std::vector<std::int32_t> t1, t2, setup, camera, performer, replication, action;
  std::vector<std::int64_t> plan_pair;
  bool finished = false;
};

namespace {

void write_ints(const h5::Handle& file, const std::string& name, const std::vector<std::int32_t>& values) {
  const hsize_t n = values.size();
  h5::DatasetOptions options;
  if (n > 0) options = {{n}, false, true, 6};
  h5::Handle d = h5::create_dataset(file, name, H5T_STD_I32LE, {n}, options);
  if (n > 0) h5::write_rows(d, H5T_NATIVE_INT32, 0, n, values.data());
}

void write_int64s(const h5::Handle& file, const std::string& name, const std::vector<std::int64_t>& values) {
  const hsize_t n = values.size();
  h5::DatasetOptions options;
  if (n > 0) options = {{n}, false, true, 6};
  h5::Handle d = h5::create_dataset(file, name, H5T_STD_I64LE, {n}, options);
  if (n > 0) h5::write_rows(d, H5T_NATIVE_INT64, 0, n, values.data());
}

void write_samples(const h5::Handle& file, const std::vector<std::string>& samples) {
  const hsize_t n = samples.size();
  h5::Handle type = h5::fixed_string_type(kSampleIdLength);
  h5::DatasetOptions options;
  if (n > 0) options = {{n}, false, false, 6};
  h5::Handle d = h5::create_dataset(file, "sample", type.id(), {n}, options);
  std::string packed;
  for (const auto& s : samples) {  // NUL-padded to the fixed length (an NTU id fills it)
    packed += s;
    packed.append(kSampleIdLength - std::min(kSampleIdLength, s.size()), '\0');
  }
  if (n > 0) h5::write_rows(d, type.id(), 0, n, packed.data());
}

}  // namespace

ShardWriter::ShardWriter(std::filesystem::path target, const BuildParameters& build, std::int64_t first_plan_pair)
    : state_(std::make_unique<State>()) {
  if (build.height <= 0 || build.width <= 0) fail({target.string()}, "shard frame size must be positive");
  state_->target = std::move(target);
  state_->partial = partial_path(state_->target);
  state_->layout = {static_cast<int>(build.height), static_cast<int>(build.width),
                    static_cast<int>(build.deflate_level), static_cast<int>(build.views)};
  const auto& layout = state_->layout;
  state_->file = h5::create_file(state_->partial);
  const auto h = static_cast<hsize_t>(layout.height), w = static_cast<hsize_t>(layout.width);
  // One pair per chunk: a random read decompresses exactly the pair it asks for.
  state_->rgb = h5::create_dataset(state_->file, "rgb", H5T_STD_U8LE, {0, 2, h, w, 3},
                                   {{1, 2, h, w, 3}, true, true, layout.deflate_level});
  state_->depth = h5::create_dataset(state_->file, "depth", H5T_STD_U16LE, {0, 2, h, w},
                                     {{1, 2, h, w}, true, true, layout.deflate_level});
  if (layout.views > 0) {
    const auto v = static_cast<hsize_t>(layout.views), sz = static_cast<hsize_t>(kViewSize);
    state_->view_rgb = h5::create_dataset(state_->file, "view_rgb", H5T_STD_U8LE, {0, v, 2, sz, sz, 3},
                                          {{1, v, 2, sz, sz, 3}, true, true, layout.deflate_level});
    state_->view_depth = h5::create_dataset(state_->file, "view_depth", H5T_STD_U16LE, {0, v, 2, sz, sz},
                                            {{1, v, 2, sz, sz}, true, true, layout.deflate_level});
  }
  const h5::Handle& f = state_->file;
  h5::set_attribute(f, "views", std::int64_t{layout.views});
  h5::set_attribute(f, "view_size", std::int64_t{kViewSize});
  h5::set_attribute(f, "format_version", kPairShardFormatVersion);
  h5::set_attribute(f, "delta_t", std::int64_t{build.plan.delta_t});
  h5::set_attribute(f, "height", std::int64_t{layout.height});
  h5::set_attribute(f, "width", std::int64_t{layout.width});
  h5::set_attribute(f, "seed", static_cast<std::int64_t>(build.plan.seed));
  h5::set_attribute(f, "mode", pairs::to_string(build.plan.mode));
  h5::set_attribute(f, "registration", build.registration);
  h5::set_attribute(f, "first_plan_pair", first_plan_pair);
}

ShardWriter::~ShardWriter() {
  if (state_->finished) return;
  state_->rgb = {};
  state_->depth = {};
  state_->view_rgb = {};
  state_->view_depth = {};
  state_->file = {};
  std::error_code ec;
  std::filesystem::remove(state_->partial, ec);
}

void ShardWriter::append(const PairRecord& pair) {
  append(encode_pair(pair, state_->layout.height, state_->layout.width, state_->layout.deflate_level));
}

void ShardWriter::append(const EncodedPair& pair) {
  const hsize_t row = state_->samples.size();
  h5::set_rows(state_->rgb, row + 1);
  h5::set_rows(state_->depth, row + 1);
  h5::write_chunk(state_->rgb, {row, 0, 0, 0, 0}, pair.rgb.data(), pair.rgb.size());
  h5::write_chunk(state_->depth, {row, 0, 0, 0}, pair.depth.data(), pair.depth.size());
  if (state_->layout.views > 0) {
    if (pair.view_rgb.empty() || pair.view_depth.empty())
      fail(Where::in_sample(pair.meta.sample), "the shard materialises views but the pair has none");
    h5::set_rows(state_->view_rgb, row + 1);
    h5::set_rows(state_->view_depth, row + 1);
    h5::write_chunk(state_->view_rgb, {row, 0, 0, 0, 0, 0}, pair.view_rgb.data(), pair.view_rgb.size());
    h5::write_chunk(state_->view_depth, {row, 0, 0, 0, 0}, pair.view_depth.data(), pair.view_depth.size());
  }
  const PairMeta& m = pair.meta;
  state_->samples.push_back(m.sample);
  state_->t1.push_back(m.t1);
  state_->t2.push_back(m.t2);
  state_->setup.push_back(m.setup);
  state_->camera.push_back(m.camera);
  state_->performer.push_back(m.performer);
  state_->replication.push_back(m.replication);
  state_->action.push_back(m.action);
  state_->plan_pair.push_back(m.plan_pair);
}

std::size_t ShardWriter::pairs() const { return state_->samples.size(); }

void ShardWriter::finish() {
  State& s = *state_;
  write_samples(s.file, s.samples);
  write_ints(s.file, "t1", s.t1);
  write_ints(s.file, "t2", s.t2);
  write_ints(s.file, "setup", s.setup);
  write_ints(s.file, "camera", s.camera);
  write_ints(s.file, "performer", s.performer);
  write_ints(s.file, "replication", s.replication);
  write_ints(s.file, "action", s.action);
  write_int64s(s.file, "plan_pair", s.plan_pair);
  s.rgb.close();
  s.depth.close();
  s.view_rgb.close();
  s.view_depth.close();
  s.file.close();
  commit_file(s.partial, s.target);  // fsync + rename; the partial file is removed on failure
  s.finished = true;
}

}  // namespace timclr::shards
