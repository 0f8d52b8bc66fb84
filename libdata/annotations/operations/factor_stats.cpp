// The factor histogram of `labels stats`: categories counted, amounts binned.
#include <algorithm>
#include <map>
#include <sstream>

#include "libdata/annotations/operations/operations.hpp"

namespace timclr::annotations {

namespace {

struct Column {
  std::map<std::string, std::size_t> categories;
  std::vector<double> amounts;
};

void add(std::map<std::string, Column>& columns, const Factors& f) {
  for (const auto& [k, v] : f) {
    if (const auto* text = std::get_if<std::string>(&v))
      ++columns[k].categories[*text];
    else
      columns[k].amounts.push_back(std::get<double>(v));
  }
}

void print(std::ostringstream& out, const std::map<std::string, Column>& columns) {
  if (columns.empty()) out << "  (none)\n";
  for (const auto& [k, c] : columns) {
    out << "  " << k << ":";
    for (const auto& [value, n] : c.categories) out << " " << value << " " << n << ",";
    if (!c.amounts.empty()) {
      const auto [lo, hi] = std::minmax_element(c.amounts.begin(), c.amounts.end());
      double sum = 0;
      for (double a : c.amounts) sum += a;
      out << " min " << factor_text(*lo) << ", mean " << factor_text(sum / static_cast<double>(c.amounts.size()))
          << ", max " << factor_text(*hi);
      if (*lo >= 0 && *hi <= 1) {  // fractions: a histogram in fifths
        std::size_t bins[5] = {};
        for (double a : c.amounts) ++bins[std::min<std::size_t>(4, static_cast<std::size_t>(a * 5))];
        out << ";";
        for (int b = 0; b < 5; ++b)
          out << " [" << factor_text(b / 5.0) << "," << factor_text((b + 1) / 5.0) << (b == 4 ? "]" : ")") << " "
              << bins[b];
      }
    } else {
      out.seekp(-1, std::ios_base::end);  // drop the last comma
    }
    out << "\n";
  }
}

}  // namespace

std::string describe_factors(const Dataset& d) {
  std::map<std::string, Column> images, boxes;
  for (const auto& im : d.images) add(images, im.factors);
  for (const auto& a : d.annotations) add(boxes, a.factors);
  if (images.empty() && boxes.empty()) return {};
  std::ostringstream out;
  out << "\nfactors per image:\n";
  print(out, images);
  out << "factors per box:\n";
  print(out, boxes);
  return out.str();
}

}  // namespace timclr::annotations
