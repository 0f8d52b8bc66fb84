#include "libdata/ntu/filter.hpp"

#include <algorithm>
#include <cctype>

#include "libdata/core/error.hpp"

namespace timclr::ntu {

bool IdSet::contains(int value) const {
  if (ranges.empty()) return true;
  return std::any_of(ranges.begin(), ranges.end(), [&](const Range& r) { return value >= r.lo && value <= r.hi; });
}

namespace {

int parse_number(std::string_view token, char letter, std::string_view whole) {
  if (!token.empty() && std::toupper(static_cast<unsigned char>(token.front())) == letter) token.remove_prefix(1);
  if (token.empty() || token.size() > 6 ||
      !std::all_of(token.begin(), token.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
    fail("bad id list '" + std::string(whole) + "': '" + std::string(token) + "' is not a number (e.g. " + letter +
         "001-" + letter + "010," + letter + "012)");
  return std::stoi(std::string(token));
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string ranges_text(const IdSet& set) {
  std::string out;
  for (const auto& r : set.ranges) {
    if (!out.empty()) out += ",";
    out += r.lo == r.hi ? std::to_string(r.lo) : std::to_string(r.lo) + "-" + std::to_string(r.hi);
  }
  return out;
}

}  // namespace

IdSet IdSet::parse(std::string_view text, char letter) {
  IdSet set;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view item = trim(text.substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) {
      if (comma == text.size()) break;
      fail("bad id list '" + std::string(text) + "': empty item");
    }
    const std::size_t dash = item.find('-');
    Range r{};
    if (dash == std::string_view::npos) {
      r.lo = r.hi = parse_number(item, letter, text);
    } else {
      r.lo = parse_number(trim(item.substr(0, dash)), letter, text);
      r.hi = parse_number(trim(item.substr(dash + 1)), letter, text);
    }
    if (r.lo > r.hi) fail("bad id list '" + std::string(text) + "': range " + std::string(item) + " is reversed");
    set.ranges.push_back(r);
  }
  return set;
}

Split parse_split(std::string_view t) {
  if (t == "cross-subject" || t == "xsub") return Split::kCrossSubject;
  if (t == "cross-view" || t == "xview") return Split::kCrossView;
  if (t == "cross-setup" || t == "xset") return Split::kCrossSetup;
  if (t == "none" || t.empty()) return Split::kNone;
  fail("unknown split '" + std::string(t) + "' (cross-subject, cross-view, cross-setup or none)");
}

Part parse_part(std::string_view t) {
  if (t == "train") return Part::kTrain;
  if (t == "test") return Part::kTest;
  fail("unknown split part '" + std::string(t) + "' (train or test)");
}

Benchmark parse_benchmark(std::string_view t) {
  if (t == "ntu60") return Benchmark::kNtu60;
  if (t == "ntu120") return Benchmark::kNtu120;
  fail("unknown benchmark '" + std::string(t) + "' (ntu60 or ntu120)");
}

const std::vector<int>& cross_subject_training_performers(Benchmark benchmark) {
  // NTU RGB+D (Shahroudy et al., CVPR 2016) and NTU RGB+D 120 (Liu et al., TPAMI 2019).
  static const std::vector<int> ntu60 = {1, 2, 4, 5, 8, 9, 13, 14, 15, 16, 17, 18, 19, 25, 27, 28, 31, 34, 35, 38};
  static const std::vector<int> ntu120 = {1,  2,  4,  5,  8,  9,  13, 14, 15, 16, 17, 18, 19, 25, 27, 28,  31, 34,
                                          35, 38, 45, 46, 47, 49, 50, 52, 53, 54, 55, 56, 57, 58, 59, 70,  74, 78,
                                          80, 81, 82, 83, 84, 85, 86, 89, 91, 92, 93, 94, 95, 97, 98, 100, 103};
  return benchmark == Benchmark::kNtu60 ? ntu60 : ntu120;
}

bool in_training_part(const SampleId& id, Split split, Benchmark benchmark) {
  switch (split) {
    case Split::kCrossSubject: {
      const auto& train = cross_subject_training_performers(benchmark);
      return std::find(train.begin(), train.end(), id.performer) != train.end();
    }
    case Split::kCrossView:
      return id.camera == 2 || id.camera == 3;
    case Split::kCrossSetup:
      return id.setup % 2 == 0;
    case Split::kNone:
      return true;
  }
  return true;
}

bool in_ntu60(const SampleId& id) { return id.setup <= 17 && id.action <= 60; }

bool SampleFilter::accepts(const SampleId& id) const {
  if (!setups.contains(id.setup) || !cameras.contains(id.camera) || !performers.contains(id.performer) ||
      !replications.contains(id.replication) || !actions.contains(id.action))
    return false;
  if (benchmark == Benchmark::kNtu60 && !in_ntu60(id)) return false;
  if (split == Split::kNone) return true;
  return in_training_part(id, split, benchmark) == (part == Part::kTrain);
}

void SampleFilter::validate() const {
  if (split == Split::kCrossSetup && benchmark == Benchmark::kNtu60)
    fail("--split cross-setup exists only in NTU120 (use --benchmark ntu120)");
}

std::string SampleFilter::describe() const {
  std::string out;
  auto add = [&](const char* name, const IdSet& set) {
    if (set.empty()) return;
    if (!out.empty()) out += ", ";
    out += std::string(name) + " " + ranges_text(set);
  };
  add("setups", setups);
  add("cameras", cameras);
  add("performers", performers);
  add("replications", replications);
  add("actions", actions);
  if (split != Split::kNone) {
    static const char* names[] = {"none", "cross-subject", "cross-view", "cross-setup"};
    if (!out.empty()) out += ", ";
    out += std::string(names[static_cast<int>(split)]) + (part == Part::kTrain ? " train" : " test");
  }
  if (!out.empty()) out += " ";
  return out + (benchmark == Benchmark::kNtu60 ? "(ntu60)" : "(ntu120)");
}

}  // namespace timclr::ntu
