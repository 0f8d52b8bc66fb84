// The VOC XML reader (pugixml underneath): it keeps what VOC needs (element names, decoded
// character data, the line of every start tag) and names the file and line of each error.
#include <gtest/gtest.h>

#include <string>

#include "libdata/annotations/formats/voc_xml.hpp"
#include "libdata/core/error.hpp"

namespace an = timclr::annotations;

namespace {

std::string error_of(const std::string& text) {
  try {
    an::parse_xml(text, "a.xml");
  } catch (const timclr::DataError& e) {
    return e.what();
  }
  return "no error";
}

TEST(VocXml, ElementsKeepTheirLineAndDecodedText) {
  const an::XmlElement root = an::parse_xml(
      "<?xml version=\"1.0\"?>\n<annotation>\n  <name a=\"1\">fish &amp; chips</name>\n  <!-- a comment -->\n"
      "  <note><![CDATA[x<y]]> and more</note>\n</annotation>\n",
      "a.xml");
  EXPECT_EQ(root.name, "annotation");
  EXPECT_EQ(root.line, 2);
  ASSERT_EQ(root.children.size(), 2u);
  EXPECT_EQ(root.children[0].name, "name");
  EXPECT_EQ(root.children[0].line, 3);
  EXPECT_EQ(root.children[0].text, "fish & chips");
  EXPECT_EQ(root.children[1].line, 5);
  EXPECT_EQ(root.children[1].text, "x<y and more");
  ASSERT_NE(root.child("note"), nullptr);
  EXPECT_EQ(root.child("missing"), nullptr);
}

TEST(VocXml, MismatchedTagNamesTheLineOfTheError) {
  const std::string e = error_of("<annotation>\n  <size>\n    <width>3</width>\n  </sise>\n</annotation>\n");
  EXPECT_EQ(e.rfind("a.xml:4: malformed XML: ", 0), 0u) << e;
}

TEST(VocXml, UnclosedRootIsMalformed) {
  const std::string e = error_of("<annotation>\n  <size>\n");
  EXPECT_EQ(e.rfind("a.xml:", 0), 0u) << e;
  EXPECT_NE(e.find("malformed XML"), std::string::npos) << e;
}

TEST(VocXml, TextOrASecondElementAfterTheRootIsRejected) {
  EXPECT_EQ(error_of("<annotation/>\njunk\n"), "a.xml:2: malformed XML: text outside the root element");
  EXPECT_EQ(error_of("<annotation/>\n\n<annotation/>\n"), "a.xml:3: malformed XML: a second root element <annotation>");
}

TEST(VocXml, EmptyOrElementFreeDocumentsAreRejected) {
  EXPECT_EQ(error_of(""), "a.xml: empty annotation file");
  EXPECT_EQ(error_of("<!-- nothing -->\n"), "a.xml: malformed XML: expected the root element");
}

TEST(VocXml, DeepNestingIsDamageNotData) {
  std::string text;
  for (int k = 0; k < 100; ++k) text += "<x>\n";
  for (int k = 0; k < 100; ++k) text += "</x>";
  EXPECT_EQ(error_of(text), "a.xml:66: malformed XML: elements nested too deep");
}

}  // namespace
