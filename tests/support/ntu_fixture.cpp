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
  // Eight samples, each with a setup+camera of its own (the registration tests need a setup+camera
  // whose only sample has no skeleton: sample 1 carries missing-skeleton), motion-rich actions and
  // two two-person ones (A050, A059), performers of both cross-subject parts.
  for (const char* id :
       {"S001C001P001R001A008", "S002C001P003R001A043", "S003C001P002R002A050", "S004C001P006R002A027",
        "S001C002P004R001A006", "S002C002P007R001A023", "S003C002P005R002A059", "S004C002P010R002A024"})
    o.ids.push_back(*ntu::SampleId::parse(id));
  if (!clean) o.defects = synth::planted::all();
  return o;
}

std::filesystem::path ntu_fixture(synth::NtuSynthOptions o) {
  std::string key = std::to_string(o.samples) + "/" + std::to_string(o.frames) + "/" + std::to_string(o.width) + "x" +
                    std::to_string(o.height) + "/" + std::to_string(o.seed) + "/" + o.codec;
  for (const auto& d : o.defects) key += "/" + d;
  for (const auto& id : o.ids) key += "/" + id.str();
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
