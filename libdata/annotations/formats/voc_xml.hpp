#pragma once
// Pascal VOC annotation XML: a reader on pugixml (Debian libpugixml-dev) that keeps elements,
// their character data and the line of each start tag (attributes, comments and processing
// instructions are dropped), and the writer used by the fixtures.
#include <filesystem>
#include <string>
#include <vector>

namespace timclr::annotations {

struct XmlElement {
  std::string name;
  std::string text;  // concatenated character data, entities decoded, trimmed
  long line = 0;     // 1-based line of the start tag
  std::vector<XmlElement> children;
  // First child named `n`, or nullptr.
  const XmlElement* child(const std::string& n) const;
};

// Parses a whole document (one root element). DataError "<shown>:<line>: ..." on malformed XML.
XmlElement parse_xml(const std::string& text, const std::string& shown);

struct VocObject {
  std::string name;
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;  // VOC's 1-based inclusive pixel corners
  int difficult = 0;
  long line = -1;
};

struct VocAnnotation {
  std::string folder, filename;
  int width = 0, height = 0, depth = 3;
  std::vector<VocObject> objects;
};

std::string write_voc(const VocAnnotation& a);
// Reads one VOC file; DataError naming the file and line of the offending element.
VocAnnotation read_voc(const std::filesystem::path& file, const std::string& shown);

}  // namespace timclr::annotations
