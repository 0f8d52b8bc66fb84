#pragma once
// NTU RGB+D sample ids "SsssCcccPpppRrrrAaaa": setup, camera, performer, replication, action.
// A sequence of another source (timclr sequences index) is identified by its name instead; its
// NTU fields are 0, and str() is the name: the pair plan, the shards and the holdout key on str().
#include <optional>
#include <string>
#include <string_view>

namespace timclr::ntu {

struct SampleId {
  int setup = 0;        // S001..S032
  int camera = 0;       // C001..C003
  int performer = 0;    // P001..P106
  int replication = 0;  // R001..R002
  int action = 0;       // A001..A120
  std::string name;     // a non-NTU sequence's name (then the fields above are 0)

  // A non-NTU sequence's id.
  static SampleId named(std::string name);
  // "S001C002P003R002A013".
  std::string str() const;
  // Parses exactly 20 characters of the form above (a suffix such as "_rgb.avi" is not allowed);
  // nullopt on any deviation.
  static std::optional<SampleId> parse(std::string_view text);
  // The registration key "S001C002": cameras are fixed within one setup+camera pair.
  std::string setup_camera() const;

  friend bool operator==(const SampleId& a, const SampleId& b) { return a.str() == b.str(); }
  friend bool operator<(const SampleId& a, const SampleId& b) { return a.str() < b.str(); }
};

}  // namespace timclr::ntu
