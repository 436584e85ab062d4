// A small, dependency-free HTML report builder: one self-contained page with headings,
// paragraphs, tables and images (relative paths), styled for reading.
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace dnd {

// One cell of a sortable table: HTML the caller built with Escape(), the value the column sorts
// by (NaN: the cell's text), and a tooltip (plain text, escaped here).
struct HtmlCell {
  std::string html;
  double sort_value = std::numeric_limits<double>::quiet_NaN();
  std::string tooltip;
  // Extra CSS class of the <td> (e.g. "better" or "worse"); empty for none.
  std::string css_class;
};

// Returns a cell showing `text` (escaped), sorted as text.
HtmlCell TextCell(const std::string& text);

// Builds an HTML page section by section; Write() saves it atomically.
class HtmlReport {
 public:
  // Starts a page with a <title> and a top-level heading.
  explicit HtmlReport(const std::string& title);

  // Adds a section heading (<h2>).
  void AddHeading(const std::string& text);
  // Adds a paragraph of plain text (escaped).
  void AddParagraph(const std::string& text);
  // Adds preformatted text (escaped), e.g. the terminal table or the conventions.
  void AddPreformatted(const std::string& text);
  // Adds a table; `header` and each row hold plain text cells (escaped). Cells in
  // `highlight_column` that hold the best (lowest or highest per `lower_is_better`) value of a
  // column are bold; pass an empty vector for no highlighting.
  void AddTable(const std::vector<std::string>& header,
                const std::vector<std::vector<std::string>>& rows,
                const std::vector<int>& lower_is_better = {});
  // Adds a table whose columns sort on a click on their heading (a few lines of inline script);
  // `header` is plain text (escaped).
  void AddSortableTable(const std::vector<std::string>& header,
                        const std::vector<std::vector<HtmlCell>>& rows);
  // Adds an HTML fragment as is: only for markup the report code built itself with Escape()
  // (links, SVG plots), never for text from an input file.
  void AddHtml(const std::string& html);
  // Adds a row of captioned images (paths relative to the page).
  void AddImageRow(const std::vector<std::pair<std::string, std::string>>& images_and_captions);

  // Returns the page.
  std::string Html() const;
  // Writes the page atomically to `path`.
  void Write(const std::filesystem::path& path) const;

  // Escapes &, <, >, " and ' for HTML text and attributes.
  static std::string Escape(const std::string& text);

 private:
  std::string title_;
  std::string body_;
  bool sortable_ = false;
};

}  // namespace dnd
