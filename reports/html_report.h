// A small, dependency-free HTML report builder: one self-contained page with headings,
// paragraphs, tables and images (relative paths), styled for reading.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dnd {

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
};

}  // namespace dnd
