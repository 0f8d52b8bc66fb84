#include "libdata/annotations/formats/opencv_yaml.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <opencv2/core.hpp>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

namespace {

// OpenCV quotes a string scalar unless it is made of letters, digits, '_' and '-' only.
std::string scalar(const std::string& s) {
  const bool plain =
      !s.empty() &&
      std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-'; }) &&
      !std::isdigit(static_cast<unsigned char>(s[0])) && s[0] != '-';
  return plain ? s : "\"" + s + "\"";
}

// Doubles as FileStorage prints them; integral coordinates were written as ints.
std::string real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.16e", v);
  return buf;
}

std::string number(double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e9) return std::to_string(static_cast<long long>(v));
  return real(v);
}

long line_of(const std::string& text, std::size_t offset) {
  return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
}

// An MA or IOD annotation is a few KB nested four levels deep. FileStorage recurses once per
// "[" or "{" and overflows the stack on deep nesting, so anything far beyond that shape is
// refused here, before FileStorage sees it (and a larger file is refused unread).
constexpr std::uint64_t kMaxAnnotationBytes = 1 << 20;
constexpr int kMaxFlowNesting = 64;

void check_nesting(const std::string& text, const std::string& shown) {
  // Brackets inside quoted strings and comments count too: that over-counts only for names
  // holding dozens of brackets, and an unclosed quote cannot hide a deep nest.
  int depth = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '[' || c == '{') {
      if (++depth > kMaxFlowNesting)
        fail({shown, line_of(text, i)},
             "nested more than " + std::to_string(kMaxFlowNesting) + " levels deep: not an annotation file");
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

double read_number(const cv::FileNode& node, const std::string& key, const Where& where) {
  const cv::FileNode v = node[key];
  if (v.empty() || !(v.isInt() || v.isReal())) fail(where, "bndbox." + key + " is missing or not a number");
  const double x = v.real();
  if (!std::isfinite(x)) fail(where, "bndbox." + key + " is not finite");
  return x;
}

// FileStorage reads an integer scalar with strtol and keeps an int, so "width: 4294967297"
// silently becomes 1. Block-style "key: <digits>" lines are checked in the text instead.
void check_integers_fit(const std::string& text, const std::string& shown) {
  long n = 1;
  for (std::size_t pos = 0; pos < text.size(); ++n) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::size_t first = line.find_first_not_of(" \t", colon + 1);
    if (first == std::string::npos) continue;
    const std::string value = line.substr(first, line.find_last_not_of(" \t\r") + 1 - first);
    const std::size_t digits = value.find_first_not_of("+-") == 1 ? 1 : 0;
    if (value.size() == digits || value.find_first_not_of("0123456789", digits) != std::string::npos) continue;
    errno = 0;
    const long long v = std::strtoll(value.c_str(), nullptr, 10);
    if (errno == ERANGE || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      fail({shown, n}, "integer " + value + " is out of the 32-bit range OpenCV reads");
  }
}

struct ParseProblem {
  long line = -1;
  std::string text;
};

// OpenCV's FileStorage parser reports "<file>(<line>): <problem>", but passes it as the
// exception's function name and its own function name ("parseValue") as the message; look
// in every field for the "(<line>): " form so the user gets the line and the problem.
ParseProblem parse_problem(const cv::Exception& e) {
  // In memory mode the "file name" is the document itself, so search from the end.
  for (const std::string& field : {e.func, e.err, e.msg}) {
    const std::size_t close = field.rfind("): ");
    const std::size_t open = close == std::string::npos ? close : field.rfind('(', close);
    if (open == std::string::npos) continue;
    const std::string digits = field.substr(open + 1, close - open - 1);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string text = field.substr(close + 3);
    text = text.substr(0, text.find('\n'));
    return {std::atol(digits.c_str()), text};
  }
  return {-1, e.err.empty() ? e.msg : e.err};
}

}  // namespace

std::string write_opencv_annotation(const FrameAnnotation& a) {
  std::string out = "%YAML:1.0\n---\nannotation:\n";
  out += "   filename: " + scalar(a.filename) + "\n";
  out += "   size:\n      width: " + std::to_string(a.width) + "\n      height: " + std::to_string(a.height) + "\n";
  if (a.objects.empty()) return out;
  out += "   object:\n";
  for (const auto& o : a.objects) {
    out += "      -\n         name: " + scalar(o.name) + "\n         bndbox:\n";
    out += "            xmin: " + number(o.xmin) + "\n            ymin: " + number(o.ymin) + "\n";
    out += "            xmax: " + number(o.xmax) + "\n            ymax: " + number(o.ymax) + "\n";
    out += "            depth: " + (o.depth_m ? real(*o.depth_m) : std::string("-1")) + "\n";
  }
  return out;
}

std::size_t first_invalid_utf8(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    std::size_t len = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    if (len == 0 || i + len > n || (len == 2 && c < 0xc2)) return i;
    for (std::size_t k = 1; k < len; ++k)
      if ((s[i + k] & 0xc0) != 0x80) return i;
    i += len;
  }
  return std::string::npos;
}

namespace {

// Every line of a file OpenCV's FileStorage writes is a "key: value", a "- " item, "---" or
// blank, indented with spaces. OpenCV 4.6's YAML reader never returns on some files that break
// this ("   ymax:4\n9 5  -\n g \"", found by fuzzing), so a line of any other shape is refused
// before the reader sees the file.
void check_lines(const std::string& text, const std::string& shown) {
  long line = 1;
  for (std::size_t at = text.find('\n'); at != std::string::npos && at + 1 < text.size(); ++line) {
    const std::size_t begin = at + 1, end = text.find('\n', begin);
    std::string l = text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    const std::size_t first = l.find_first_not_of(' ');
    at = end;
    if (first == std::string::npos) continue;
    if (l[first] == '\t') fail({shown, line + 1}, "YAML does not parse: a tab in the indentation (YAML takes spaces)");
    bool quoted = false;  // a '%' outside quotes is a directive to OpenCV, which then hangs (fuzzing)
    for (std::size_t k = first; k < l.size(); ++k) {
      if (l[k] == '"') quoted = !quoted;
      if (l[k] == '%' && !quoted)
        fail({shown, line + 1},
             "YAML does not parse: '%' outside quotes (a YAML directive, which only the first "
             "line holds)");
    }
    for (std::size_t k = first; k < l.size(); ++k)
      if (static_cast<unsigned char>(l[k]) < 0x20 && l[k] != '\t')
        fail({shown, line + 1},
             "YAML does not parse: control character " + std::to_string(static_cast<int>(l[k])) + " in the line");
    const char c = l[first];
    if (c == '#' || l.compare(first, 3, "---") == 0 || l.compare(first, 3, "...") == 0) continue;
    std::size_t key = first;
    if (c == '-') {
      // A '- ' item (or a bare '-' that opens a map on the next lines), never '-x': OpenCV's
      // reader hung on such a line after a key with a tag in it (fuzzing).
      if (first + 1 < l.size() && l[first + 1] != ' ')
        fail({shown, line + 1}, "YAML does not parse: '-' not followed by a space (a '- ' item)");
      key = l.find_first_not_of(' ', first + 1);
      if (key == std::string::npos) continue;
    }
    const std::size_t colon = l.find(':', key);
    if (colon == std::string::npos) {
      if (c == '-') continue;  // a scalar item ("- 3")
      fail({shown, line + 1},
           "YAML does not parse: Missing ':' (each line of an OpenCV annotation file is 'key: value', "
           "a '- ' item or '---')");
    }
    for (std::size_t k = key; k < colon; ++k) {
      const auto ch = static_cast<unsigned char>(l[k]);
      if (!(std::isalnum(ch) || ch == '_' || ch == '-' || ch == '.'))
        fail({shown, line + 1}, "YAML does not parse: the key '" + l.substr(key, colon - key) +
                                    "' is not letters, digits, '_', '-' or '.' (an OpenCV key)");
    }
    // Nor '---' inside a key: OpenCV's reader never returned on "x---b:" at the margin after an
    // indented first line (fuzzing).
    if (l.substr(key, colon - key).find("---") != std::string::npos)
      fail({shown, line + 1}, "YAML does not parse: the key '" + l.substr(key, colon - key) +
                                  "' holds '---' (YAML's document marker; an OpenCV key has none)");
  }
}

}  // namespace

FrameAnnotation read_opencv_annotation(const std::filesystem::path& file, const std::string& shown) {
  const std::string text = read_file(file, kMaxAnnotationBytes, "an annotation file");
  if (text.empty()) fail({shown}, "empty annotation file");
  check_nesting(text, shown);
  if (const auto bad = first_invalid_utf8(text); bad != std::string::npos)
    fail({shown, line_of(text, bad)}, "not UTF-8 (byte " + std::to_string(bad) + "); re-save the file as UTF-8");
  if (text.find('\0') != std::string::npos) fail({shown, line_of(text, text.find('\0'))}, "contains a NUL byte");
  if (text.compare(0, 5, "%YAML") != 0) fail({shown, 1}, "missing the OpenCV '%YAML:1.0' header line");
  // OpenCV's YAML reader never returns on some files with a second directive ("   d %YAML:1.0\n
  // -a\n--\n", found by fuzzing); an OpenCV file has one, on its first line.
  if (const auto again = text.find("%YAML", 1); again != std::string::npos)
    fail({shown, line_of(text, again)}, "a second %YAML directive (an OpenCV file has one, on its first line)");
  check_lines(text, shown);
  check_integers_fit(text, shown);
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    const ParseProblem p = parse_problem(e);
    fail({shown, p.line}, "YAML does not parse: " + p.text);
  } catch (const std::exception& e) {
    // OpenCV's YAML parser lets std::length_error out of some malformed keys ("e:e\n   :", found
    // by fuzzing), not only cv::Exception.
    fail({shown}, std::string("YAML does not parse: ") + e.what());
  }
  if (!fs.isOpened()) fail({shown}, "YAML does not parse");
  const cv::FileNode root = fs["annotation"];
  if (root.empty() || !root.isMap()) fail({shown}, "missing the top-level 'annotation' map");
  FrameAnnotation a;
  try {
    const cv::FileNode fn = root["filename"];
    if (!fn.empty() && fn.isString()) a.filename = static_cast<std::string>(fn);
    const cv::FileNode size = root["size"];
    if (size.empty() || !size.isMap() || !size["width"].isInt() || !size["height"].isInt())
      fail({shown}, "annotation.size must hold integer width and height");
    a.width = static_cast<int>(size["width"]);
    a.height = static_cast<int>(size["height"]);
    if (a.width <= 0 || a.height <= 0) fail({shown}, "annotation.size must be positive");
    const cv::FileNode objects = root["object"];
    if (objects.empty()) return a;  // MA and IOD leave the key out for frames without people
    if (!objects.isSeq()) fail({shown}, "annotation.object must be a list");
    // FileStorage keeps no line numbers: find each object's "name:" line in the text instead.
    std::vector<long> lines;
    long n = 1;
    for (std::size_t pos = 0; pos < text.size(); ++n) {
      const std::size_t end = std::min(text.find('\n', pos), text.size());
      const std::size_t first = text.find_first_not_of(" \t-", pos);
      if (first < end && text.compare(first, 5, "name:") == 0) lines.push_back(n);
      pos = end + 1;
    }
    for (int k = 0; k < static_cast<int>(objects.size()); ++k) {
      const long line = lines.size() == objects.size() ? lines[static_cast<std::size_t>(k)] : -1;
      const Where where(shown, line);
      const cv::FileNode o = objects[k];
      if (!o.isMap()) fail(where, "object " + std::to_string(k) + " is not a map");
      FrameObject obj;
      obj.line = line;
      if (!o["name"].isString()) fail(where, "object " + std::to_string(k) + " has no name");
      obj.name = static_cast<std::string>(o["name"]);
      const cv::FileNode box = o["bndbox"];
      if (box.empty() || !box.isMap()) fail(where, "object " + std::to_string(k) + " has no bndbox");
      obj.xmin = read_number(box, "xmin", where);
      obj.ymin = read_number(box, "ymin", where);
      obj.xmax = read_number(box, "xmax", where);
      obj.ymax = read_number(box, "ymax", where);
      if (!box["depth"].empty()) {
        const double d = read_number(box, "depth", where);
        if (d > 0) obj.depth_m = d;  // -1 (or 0) = unknown
      }
      a.objects.push_back(std::move(obj));
    }
  } catch (const cv::Exception& e) {
    fail({shown}, "unreadable annotation: " + std::string(e.err));
  } catch (const DataError&) {
    throw;
  } catch (const std::exception& e) {
    fail({shown}, std::string("unreadable annotation: ") + e.what());
  }
  return a;
}

}  // namespace timclr::annotations
