#include "support/ntu_fixture.hpp"

#include <unistd.h>

#include "libdata/core/random.hpp"

namespace timclr::test {

synth::NtuSynthOptions small_ntu_options(bool clean) {
  synth::NtuSynthOptions o;
  o.samples = 8;
  o.frames = 60;
  o.width = 160;
  o.height = 90;
  o.seed = 7;
  o.threads = 2;
  if (!clean) o.defects = synth::planted::all();
  return o;
}

std::filesystem::path ntu_fixture(synth::NtuSynthOptions o) {
  std::string key = std::to_string(o.samples) + "/" + std::to_string(o.frames) + "/" + std::to_string(o.width) + "x" +
                    std::to_string(o.height) + "/" + std::to_string(o.seed) + "/" + o.codec;
  for (const auto& d : o.defects) key += "/" + d;
  // Keyed by this test binary too: a rebuilt generator never meets a tree written by an older one.
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    key += "/" + std::to_string(std::filesystem::file_size(exe, ec));
    key += "/" + std::to_string(std::filesystem::last_write_time(exe, ec).time_since_epoch().count());
  }
  const auto dir = std::filesystem::temp_directory_path() /
                   ("timclr-ntu-fixture-v2-" + std::to_string(hash_string(key) % 1000000007ULL));
  if (std::filesystem::exists(dir / "synth_truth.json")) return dir;
  // Generate beside the final name, then rename: concurrent test processes never see half a tree.
  o.out = dir.string() + ".partial-" + std::to_string(::getpid());
  synth::generate_ntu(o);
  std::filesystem::rename(o.out, dir, ec);
  if (ec) std::filesystem::remove_all(o.out);  // another process won the race; use its tree
  return dir;
}

}  // namespace timclr::test
