#include "libdata/annotations/voc_xml.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "libdata/annotations/opencv_yaml.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"

namespace timclr::annotations {

const XmlElement* XmlElement::child(const std::string& n) const {
  for (const auto& c : children)
    if (c.name == n) return &c;
  return nullptr;
}

namespace {

constexpr int kMaxDepth = 64;  // VOC files nest 3 deep; anything deeper is damage, not data

class XmlParser {
 public:
  XmlParser(const std::string& text, const std::string& shown) : s_(text), shown_(shown) {}

  XmlElement document() {
    skip_misc();
    if (at_end() || s_[pos_] != '<') bad("expected the root element");
    XmlElement root = element(0);
    skip_misc();
    if (!at_end()) bad("text after the root element");
    return root;
  }

 private:
  [[noreturn]] void bad(const std::string& what) const { fail({shown_, line_}, "malformed XML: " + what); }
  bool at_end() const { return pos_ >= s_.size(); }
  bool starts(const char* p) const { return s_.compare(pos_, std::char_traits<char>::length(p), p) == 0; }
  void advance(std::size_t n) {
    for (std::size_t k = 0; k < n && pos_ < s_.size(); ++k)
      if (s_[pos_++] == '\n') ++line_;
  }
  void skip_until(const char* end) {
    const std::size_t at = s_.find(end, pos_);
    if (at == std::string::npos) bad(std::string("unterminated construct, expected '") + end + "'");
    advance(at - pos_ + std::char_traits<char>::length(end));
  }
  void skip_space() {
    while (!at_end() && std::isspace(static_cast<unsigned char>(s_[pos_]))) advance(1);
  }
  // Whitespace, comments, the prolog and processing instructions between elements.
  void skip_misc() {
    for (;;) {
      skip_space();
      if (starts("<?"))
        skip_until("?>");
      else if (starts("<!--"))
        skip_until("-->");
      else if (starts("<!DOCTYPE"))
        skip_until(">");
      else
        return;
    }
  }
  std::string name() {
    const std::size_t start = pos_;
    while (!at_end() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_' || s_[pos_] == '-' ||
                         s_[pos_] == ':' || s_[pos_] == '.'))
      advance(1);
    if (pos_ == start) bad("expected a tag name");
    return s_.substr(start, pos_ - start);
  }
  void entity(std::string& out) {
    static const std::pair<const char*, char> known[] = {
        {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
    for (const auto& [text, c] : known)
      if (starts(text)) {
        out += c;
        advance(std::char_traits<char>::length(text));
        return;
      }
    bad("unknown entity");
  }
  XmlElement element(int depth) {
    if (depth > kMaxDepth) bad("elements nested too deep");
    XmlElement e;
    e.line = line_;
    advance(1);  // '<'
    e.name = name();
    // Attributes are not used by VOC: skip them, respecting quotes.
    while (!at_end() && s_[pos_] != '>' && !starts("/>")) {
      if (s_[pos_] == '"' || s_[pos_] == '\'') {
        const char q = s_[pos_];
        advance(1);
        while (!at_end() && s_[pos_] != q) advance(1);
      }
      advance(1);
    }
    if (at_end()) bad("unterminated start tag <" + e.name + ">");
    if (starts("/>")) {
      advance(2);
      return e;
    }
    advance(1);
    content(e, depth);
    return e;
  }
  void content(XmlElement& e, int depth) {
    std::string text;
    for (;;) {
      if (at_end()) bad("<" + e.name + "> is never closed");
      if (starts("</")) {
        advance(2);
        const std::string closing = name();
        if (closing != e.name) bad("</" + closing + "> closes <" + e.name + ">");
        skip_space();
        if (at_end() || s_[pos_] != '>') bad("unterminated end tag");
        advance(1);
        break;
      }
      if (starts("<!--"))
        skip_until("-->");
      else if (starts("<![CDATA[")) {
        const std::size_t at = s_.find("]]>", pos_);
        if (at == std::string::npos) bad("unterminated CDATA");
        text += s_.substr(pos_ + 9, at - pos_ - 9);
        advance(at - pos_ + 3);
      } else if (starts("<?"))
        skip_until("?>");
      else if (s_[pos_] == '<')
        e.children.push_back(element(depth + 1));
      else if (s_[pos_] == '&')
        entity(text);
      else {
        text += s_[pos_];
        advance(1);
      }
    }
    const auto first = text.find_first_not_of(" \t\r\n");
    e.text = first == std::string::npos ? "" : text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
  }

  const std::string& s_;
  const std::string& shown_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else
      out += c;
  }
  return out;
}

std::string coord(double v) {
  // Only integral values that fit a long long may go through the cast (else it is undefined).
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  return std::to_string(v);
}

const XmlElement& need(const XmlElement& e, const char* n, const std::string& shown) {
  const XmlElement* c = e.child(n);
  if (!c) fail({shown, e.line}, "<" + e.name + "> has no <" + n + ">");
  return *c;
}

double need_number(const XmlElement& e, const char* n, const std::string& shown) {
  const XmlElement& c = need(e, n, shown);
  char* end = nullptr;
  const double v = std::strtod(c.text.c_str(), &end);
  if (c.text.empty() || *end != '\0' || !std::isfinite(v))
    fail({shown, c.line}, "<" + std::string(n) + "> is not a number: '" + c.text + "'");
  return v;
}

// An integer field (<width>, <height>): a number within int range, so that the cast is defined.
int need_int(const XmlElement& e, const char* n, const std::string& shown) {
  const double v = need_number(e, n, shown);
  if (!(v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max()))
    fail({shown, e.child(n)->line}, "<" + std::string(n) + "> is out of range: '" + e.child(n)->text + "'");
  return static_cast<int>(v);
}

}  // namespace

XmlElement parse_xml(const std::string& text, const std::string& shown) {
  if (text.empty()) fail({shown}, "empty annotation file");
  if (const auto bad = first_invalid_utf8(text); bad != std::string::npos)
    fail({shown, 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(bad), '\n'))},
         "not UTF-8 (byte " + std::to_string(bad) + "); re-save the file as UTF-8");
  return XmlParser(text, shown).document();
}

std::string write_voc(const VocAnnotation& a) {
  std::string out = "<annotation>\n\t<folder>" + escape(a.folder) + "</folder>\n\t<filename>" + escape(a.filename) +
                    "</filename>\n\t<size>\n\t\t<width>" + std::to_string(a.width) + "</width>\n\t\t<height>" +
                    std::to_string(a.height) + "</height>\n\t\t<depth>" + std::to_string(a.depth) +
                    "</depth>\n\t</size>\n\t<segmented>0</segmented>\n";
  for (const auto& o : a.objects) {
    out += "\t<object>\n\t\t<name>" + escape(o.name) +
           "</name>\n\t\t<pose>Unspecified</pose>\n\t\t<truncated>0</truncated>\n";
    out += "\t\t<difficult>" + std::to_string(o.difficult) + "</difficult>\n\t\t<bndbox>\n";
    out += "\t\t\t<xmin>" + coord(o.xmin) + "</xmin>\n\t\t\t<ymin>" + coord(o.ymin) + "</ymin>\n";
    out += "\t\t\t<xmax>" + coord(o.xmax) + "</xmax>\n\t\t\t<ymax>" + coord(o.ymax) + "</ymax>\n";
    out += "\t\t</bndbox>\n\t</object>\n";
  }
  return out + "</annotation>\n";
}

VocAnnotation read_voc(const std::filesystem::path& file, const std::string& shown) {
  const XmlElement root = parse_xml(read_file(file), shown);
  if (root.name != "annotation") fail({shown, root.line}, "root element is <" + root.name + ">, not <annotation>");
  VocAnnotation a;
  if (const auto* f = root.child("folder")) a.folder = f->text;
  if (const auto* f = root.child("filename")) a.filename = f->text;
  const XmlElement& size = need(root, "size", shown);
  a.width = need_int(size, "width", shown);
  a.height = need_int(size, "height", shown);
  if (a.width <= 0 || a.height <= 0) fail({shown, size.line}, "<size> must be positive");
  for (const auto& o : root.children) {
    if (o.name != "object") continue;
    VocObject obj;
    obj.line = o.line;
    obj.name = need(o, "name", shown).text;
    if (obj.name.empty()) fail({shown, o.line}, "<object> has an empty <name>");
    if (const auto* d = o.child("difficult")) obj.difficult = d->text == "1" ? 1 : 0;
    const XmlElement& box = need(o, "bndbox", shown);
    obj.xmin = need_number(box, "xmin", shown);
    obj.ymin = need_number(box, "ymin", shown);
    obj.xmax = need_number(box, "xmax", shown);
    obj.ymax = need_number(box, "ymax", shown);
    a.objects.push_back(std::move(obj));
  }
  return a;
}

}  // namespace timclr::annotations
