#include "reports/html_report.h"

#include <cstdlib>
#include <limits>

#include "util/file_util.h"
#include "util/string_util.h"
#include "util/version.h"

namespace dnd {

HtmlReport::HtmlReport(const std::string& title) : title_(title) {
  body_ += "<h1>" + Escape(title) + "</h1>\n";
}

std::string HtmlReport::Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

void HtmlReport::AddHeading(const std::string& text) { body_ += "<h2>" + Escape(text) + "</h2>\n"; }

void HtmlReport::AddParagraph(const std::string& text) { body_ += "<p>" + Escape(text) + "</p>\n"; }

void HtmlReport::AddPreformatted(const std::string& text) {
  body_ += "<pre>" + Escape(text) + "</pre>\n";
}

void HtmlReport::AddTable(const std::vector<std::string>& header,
                          const std::vector<std::vector<std::string>>& rows,
                          const std::vector<int>& lower_is_better) {
  // Best value per column (first number in a cell, e.g. the F+B part of "0.12 / 0.30").
  std::vector<double> best(header.size(), std::numeric_limits<double>::quiet_NaN());
  auto leading_number = [](const std::string& cell) {
    const auto fields = SplitWhitespace(cell);
    if (fields.empty()) return std::numeric_limits<double>::quiet_NaN();
    const auto value = ParseDouble(fields[0]);
    return value ? *value : std::numeric_limits<double>::quiet_NaN();
  };
  for (size_t c = 0; c < header.size() && c < lower_is_better.size(); ++c) {
    if (lower_is_better[c] == 0) continue;
    for (const auto& row : rows) {
      if (c >= row.size()) continue;
      const double v = leading_number(row[c]);
      if (v != v) continue;
      if (best[c] != best[c] || (lower_is_better[c] > 0 ? v < best[c] : v > best[c])) best[c] = v;
    }
  }
  body_ += "<table>\n<tr>";
  for (const std::string& cell : header) body_ += "<th>" + Escape(cell) + "</th>";
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (size_t c = 0; c < row.size(); ++c) {
      const bool is_best =
          c < best.size() && best[c] == best[c] && leading_number(row[c]) == best[c];
      body_ +=
          is_best ? "<td><b>" + Escape(row[c]) + "</b></td>" : "<td>" + Escape(row[c]) + "</td>";
    }
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void HtmlReport::AddImageRow(
    const std::vector<std::pair<std::string, std::string>>& images_and_captions) {
  body_ += "<div class=\"row\">";
  for (const auto& [path, caption] : images_and_captions) {
    body_ += "<figure><img src=\"" + Escape(path) + "\" alt=\"" + Escape(caption) +
             "\"><figcaption>" + Escape(caption) + "</figcaption></figure>";
  }
  body_ += "</div>\n";
}

std::string HtmlReport::Html() const {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         Escape(title_) +
         "</title>\n<style>\n"
         "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1200px;"
         "margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\n"
         "h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #ddd}\n"
         "table{border-collapse:collapse;margin:1em 0;font-variant-numeric:tabular-nums}\n"
         "th,td{border:1px solid #ccc;padding:4px 10px;text-align:right}"
         "th:first-child,td:first-child{text-align:left}th{background:#f3f3f3}\n"
         "pre{background:#f7f7f7;padding:0.8em;overflow-x:auto;font-size:0.85em}\n"
         ".row{display:flex;flex-wrap:wrap;gap:8px;margin:0.5em 0}"
         "figure{margin:0}img{width:280px;image-rendering:pixelated;border:1px solid #ccc}"
         "figcaption{font-size:0.8em;color:#555;text-align:center}\n"
         "footer{margin-top:3em;font-size:0.8em;color:#777}\n"
         "</style>\n</head>\n<body>\n" +
         body_ + "<footer>dnd " + Escape(DndVersion()) + " (git " + Escape(DndGitHash()) +
         ")</footer>\n</body>\n</html>\n";
}

void HtmlReport::Write(const std::filesystem::path& path) const { WriteFileAtomic(path, Html()); }

}  // namespace dnd
