#include "libdata/annotations/formats/voc_xml.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <pugixml.hpp>

#include "libdata/annotations/formats/opencv_yaml.hpp"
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

// 1-based line of byte `offset` of `text`, from the sorted offsets of its newlines.
class LineTable {
 public:
  explicit LineTable(const std::string& text) {
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') newlines_.push_back(i);
  }
  long line(std::ptrdiff_t offset) const {
    const auto before = std::lower_bound(newlines_.begin(), newlines_.end(),
                                         static_cast<std::size_t>(std::max<std::ptrdiff_t>(offset, 0)));
    return 1 + static_cast<long>(before - newlines_.begin());
  }

 private:
  std::vector<std::size_t> newlines_;
};

std::string trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  return first == std::string::npos ? "" : text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

// Copies pugixml's tree into ours: element names, their own character data (text and CDATA,
// comments and processing instructions left out) and the line of each start tag.
XmlElement convert(const pugi::xml_node& node, const LineTable& lines, const std::string& shown, int depth) {
  XmlElement e;
  e.name = node.name();
  e.line = lines.line(node.offset_debug());
  if (depth > kMaxDepth) fail({shown, e.line}, "malformed XML: elements nested too deep");
  std::string text;
  for (const pugi::xml_node& c : node.children()) {
    if (c.type() == pugi::node_element)
      e.children.push_back(convert(c, lines, shown, depth + 1));
    else if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata)
      text += c.value();
  }
  e.text = trimmed(text);
  return e;
}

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
  const LineTable lines(text);
  // parse_fragment keeps character data outside the root so that text after the root element
  // can be refused; without parse_eol, line ends stay as written and offsets map to lines.
  const unsigned options = (pugi::parse_default | pugi::parse_fragment) & ~pugi::parse_eol;
  pugi::xml_document doc;
  const pugi::xml_parse_result result = doc.load_buffer(text.data(), text.size(), options, pugi::encoding_utf8);
  if (!result) fail({shown, lines.line(result.offset)}, std::string("malformed XML: ") + result.description());
  pugi::xml_node root;
  for (const pugi::xml_node& c : doc.children()) {
    if (c.type() == pugi::node_element) {
      if (root)
        fail({shown, lines.line(c.offset_debug())},
             "malformed XML: a second root element <" + std::string(c.name()) + ">");
      root = c;
    } else if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) && !trimmed(c.value()).empty()) {
      // The node starts where the whitespace before the text does: name the text's own line.
      const std::string value = c.value();
      const auto first = static_cast<std::ptrdiff_t>(value.find_first_not_of(" \t\r\n"));
      fail({shown, lines.line(c.offset_debug() + first)}, "malformed XML: text outside the root element");
    }
  }
  if (!root) fail({shown}, "malformed XML: expected the root element");
  return convert(root, lines, shown, 0);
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
  // A VOC file is ~250 bytes per object: 16 MiB is 60,000 objects on one image.
  const XmlElement root = parse_xml(read_file(file, std::uint64_t{16} << 20, "a VOC annotation file"), shown);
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
