#include "libdata/ntu/skeleton.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::ntu {

bool Body::is_empty() const {
  bool all_zero = true;
  for (const Joint& j : joints) {
    const float values[] = {j.x, j.y, j.z, j.depth_x, j.depth_y, j.color_x, j.color_y};
    for (float v : values) {
      if (std::isnan(v)) return true;
      if (v != 0.0f) all_zero = false;
    }
  }
  return all_zero;
}

namespace {

// Reads whitespace-separated tokens line by line so that errors can name the line.
class LineReader {
 public:
  LineReader(const std::string& text, std::string name) : in_(text), name_(std::move(name)) {}

  std::istringstream next_line(const char* what) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_number_;
      if (line.find_first_not_of(" \t\r") != std::string::npos) return std::istringstream(line);
    }
    fail(Where(name_, line_number_), std::string("unexpected end of file, expected ") + what);
  }

  template <typename... T>
  void read(const char* what, T&... values) {
    auto line = next_line(what);
    if (!((line >> values) && ...)) fail_here(std::string("cannot parse ") + what);
  }

  [[noreturn]] void fail_here(const std::string& message) const { fail(Where(name_, line_number_), message); }

 private:
  std::istringstream in_;
  std::string name_;
  long line_number_ = 0;
};

// NaN appears in real files as "nan" or "-nan"; iostreams do not parse it.
float parse_float(const std::string& token, bool& ok) {
  char* end = nullptr;
  const float v = std::strtof(token.c_str(), &end);
  ok = end && *end == '\0' && end != token.c_str();
  return v;
}

void read_joint(LineReader& reader, Joint& j) {
  std::string t[12];
  reader.read("joint line (12 values)", t[0], t[1], t[2], t[3], t[4], t[5], t[6], t[7], t[8], t[9], t[10], t[11]);
  float* fields[] = {&j.x,
                     &j.y,
                     &j.z,
                     &j.depth_x,
                     &j.depth_y,
                     &j.color_x,
                     &j.color_y,
                     &j.orientation_w,
                     &j.orientation_x,
                     &j.orientation_y,
                     &j.orientation_z};
  for (int i = 0; i < 11; ++i) {
    bool ok = true;
    *fields[i] = parse_float(t[i], ok);
    if (!ok) reader.fail_here("joint value " + std::to_string(i + 1) + " '" + t[i] + "' is not a number");
  }
  char* end = nullptr;
  j.tracking_state = static_cast<int>(std::strtol(t[11].c_str(), &end, 10));
  if (!end || *end != '\0' || end == t[11].c_str())
    reader.fail_here("joint trackingState '" + t[11] + "' is not an integer");
}

}  // namespace

SkeletonSequence parse_skeleton(const std::string& text, const std::string& name) {
  LineReader reader(text, name);
  long frame_count = 0;
  reader.read("frame count", frame_count);
  if (frame_count < 0 || frame_count > kMaxSkeletonFrames)
    fail(Where(name, 1), "implausible frame count " + std::to_string(frame_count));
  // Frames, bodies and joints are appended as their lines are read, so memory follows the file's
  // content, not the counts it claims.
  SkeletonSequence seq;
  for (long f = 0; f < frame_count; ++f) {
    SkeletonFrame& frame = seq.frames.emplace_back();
    long body_count = 0;
    reader.read("body count", body_count);
    if (body_count < 0 || body_count > 16) reader.fail_here("implausible body count " + std::to_string(body_count));
    for (long b = 0; b < body_count; ++b) {
      Body& body = frame.bodies.emplace_back();
      reader.read("body line (10 values)", body.id, body.clipped_edges, body.hand_left_confidence, body.hand_left_state,
                  body.hand_right_confidence, body.hand_right_state, body.restricted, body.lean_x, body.lean_y,
                  body.tracking_state);
      long joint_count = 0;
      reader.read("joint count", joint_count);
      if (joint_count < 0 || joint_count > 64)
        reader.fail_here("implausible joint count " + std::to_string(joint_count));
      for (long j = 0; j < joint_count; ++j) read_joint(reader, body.joints.emplace_back());
    }
  }
  return seq;
}

SkeletonSequence read_skeleton(const std::filesystem::path& path) {
  return parse_skeleton(read_file(path, kMaxSkeletonBytes, "a .skeleton file"), path.string());
}

long read_skeleton_frame_count(const std::filesystem::path& path) {
  std::ifstream in(path);
  long n = -1;
  if (!in) fail(Where(path.string()), "cannot open skeleton file");
  if (!(in >> n) || n < 0) fail(Where(path.string(), 1), "first line is not a frame count");
  if (n > kMaxSkeletonFrames) fail(Where(path.string(), 1), "implausible frame count " + std::to_string(n));
  return n;
}

std::string format_skeleton(const SkeletonSequence& sequence) {
  std::string out = std::to_string(sequence.frames.size()) + "\n";
  char buf[512];
  for (const auto& frame : sequence.frames) {
    out += std::to_string(frame.bodies.size()) + "\n";
    for (const auto& b : frame.bodies) {
      std::snprintf(buf, sizeof buf, "%llu %d %d %d %d %d %d %.7g %.7g %d\n", static_cast<unsigned long long>(b.id),
                    b.clipped_edges, b.hand_left_confidence, b.hand_left_state, b.hand_right_confidence,
                    b.hand_right_state, b.restricted, b.lean_x, b.lean_y, b.tracking_state);
      out += buf;
      out += std::to_string(b.joints.size()) + "\n";
      for (const auto& j : b.joints) {
        std::snprintf(buf, sizeof buf, "%.7g %.7g %.7g %.7g %.7g %.7g %.7g %.7g %.7g %.7g %.7g %d\n", j.x, j.y, j.z,
                      j.depth_x, j.depth_y, j.color_x, j.color_y, j.orientation_w, j.orientation_x, j.orientation_y,
                      j.orientation_z, j.tracking_state);
        out += buf;
      }
    }
  }
  return out;
}

}  // namespace timclr::ntu
