#include "reports/html_report.h"

#include <cstdio>
#include <cstdlib>
#include <limits>

#include "util/file_util.h"
#include "util/string_util.h"
#include "util/version.h"

namespace dnd {

HtmlCell TextCell(const std::string& text) {
  HtmlCell cell;
  cell.html = HtmlReport::Escape(text);
  return cell;
}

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

void HtmlReport::AddSortableTable(const std::vector<std::string>& header,
                                  const std::vector<std::vector<HtmlCell>>& rows) {
  sortable_ = true;
  body_ += "<table class=\"sortable\">\n<thead><tr>";
  for (const std::string& cell : header) {
    body_ += "<th title=\"click to sort\">" + Escape(cell) + "</th>";
  }
  body_ += "</tr></thead>\n<tbody>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (const HtmlCell& cell : row) {
      body_ += "<td";
      if (!cell.css_class.empty()) body_ += " class=\"" + Escape(cell.css_class) + "\"";
      if (cell.sort_value == cell.sort_value) {
        char value[40];
        std::snprintf(value, sizeof(value), "%.9g", cell.sort_value);
        body_ += std::string(" data-v=\"") + value + "\"";
      }
      if (!cell.tooltip.empty()) body_ += " title=\"" + Escape(cell.tooltip) + "\"";
      body_ += ">" + cell.html + "</td>";
    }
    body_ += "</tr>\n";
  }
  body_ += "</tbody></table>\n";
}

void HtmlReport::AddHtml(const std::string& html) { body_ += html + "\n"; }

void HtmlReport::AddImageRow(
    const std::vector<std::pair<std::string, std::string>>& images_and_captions) {
  body_ += "<div class=\"row\">";
  for (const auto& [path, caption] : images_and_captions) {
    body_ += "<figure><img src=\"" + Escape(path) + "\" alt=\"" + Escape(caption) +
             "\"><figcaption>" + Escape(caption) + "</figcaption></figure>";
  }
  body_ += "</div>\n";
}

namespace {

// Sorts a table.sortable by the clicked column (data-v numbers, else text; cells without a
// number after those with one), toggling the order.
std::string SortScript() {
  return "<script>\n"
         "document.querySelectorAll('table.sortable th').forEach(function(th){"
         "th.addEventListener('click',function(){"
         "var table=th.closest('table'),body=table.tBodies[0];"
         "var col=Array.prototype.indexOf.call(th.parentNode.children,th);"
         "var up=th.getAttribute('data-dir')!=='up';th.setAttribute('data-dir',up?'up':'down');"
         "var rows=Array.prototype.slice.call(body.rows);"
         "rows.sort(function(a,b){var p=a.cells[col],q=b.cells[col];"
         "var x=parseFloat(p.getAttribute('data-v')),y=parseFloat(q.getAttribute('data-v'));"
         "if(isNaN(x)!==isNaN(y))return isNaN(x)?1:-1;"
         "var c=isNaN(x)?p.textContent.localeCompare(q.textContent):x-y;"
         "return up?c:-c;});"
         "rows.forEach(function(r){body.appendChild(r);});});});\n"
         "</script>\n";
}

}  // namespace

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
         "table.sortable th{cursor:pointer}.ci{display:block;font-size:0.75em;color:#666}"
         ".best{font-weight:bold}td.paper{color:#555;font-style:italic;background:#fafafa}div.scroll{overflow-x:auto}.better{background:#d8f0d8}.worse{background:#f6d6d6}"
         "td{white-space:nowrap}nav a{margin-right:1.2em}img.composite{width:auto}img.view3d{width:560px;image-rendering:auto}"
         ".plots{display:flex;flex-wrap:wrap;gap:10px}svg.plot{border:1px solid #eee}\n"
         "</style>\n</head>\n<body>\n" +
         body_ + (sortable_ ? SortScript() : std::string()) + "<footer>dnd " +
         Escape(DndVersion()) + " (git " + Escape(DndGitHash()) + ")</footer>\n</body>\n</html>\n";
}

void HtmlReport::Write(const std::filesystem::path& path) const { WriteFileAtomic(path, Html()); }

}  // namespace dnd
