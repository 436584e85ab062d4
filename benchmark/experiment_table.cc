#include "benchmark/experiment_table.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "benchmark/paper_values.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace {

// Mean and spread of one metric over a row's cells; the paper's rows keep the printed text.
struct Statistic : CellStatistic {
  std::string text;
};

Statistic Summarise(const std::vector<const TableCell*>& cells, int region,
                    const MetricField& field) {
  Statistic s;
  static_cast<CellStatistic&>(s) = SummarizeCells(cells, region, field);
  return s;
}

// One row of a dataset block: the statistics of every (metric, region).
struct Row {
  std::string label;
  bool paper = false;
  int cells = 0;
  // [metric index][0: F+B, 1: F]
  std::vector<std::array<Statistic, 2>> values;
};

struct Block {
  std::string label;
  std::vector<Row> rows;
  // [metric][region]: best mean among the suite's rows.
  std::vector<std::array<double, 2>> best;
};

std::vector<Block> BuildBlocks(const TableInput& input) {
  const ExperimentSpec& spec = *input.spec;
  std::vector<Block> blocks;
  for (const ExperimentDataset& dataset : spec.datasets) {
    if (!dataset.skipped.empty()) continue;  // named in the skipped note instead
    Block block;
    block.label = dataset.label;
    block.best.assign(spec.metrics.size(), {std::nan(""), std::nan("")});
    for (const ExperimentMethod& method : spec.methods) {
      std::vector<const TableCell*> cells;
      for (const TableCell& cell : input.cells) {
        if (cell.dataset == dataset.name && cell.method == method.name) cells.push_back(&cell);
      }
      Row row;
      row.label = method.label;
      row.cells = static_cast<int>(cells.size());
      for (size_t m = 0; m < spec.metrics.size(); ++m) {
        const MetricField& field = MetricFieldByName(spec.metrics[m]);
        std::array<Statistic, 2> pair = {Summarise(cells, kRegionFB, field),
                                         Summarise(cells, kRegionF, field)};
        for (int r = 0; r < 2; ++r) {
          const double v = pair[r].mean;
          double& best = block.best[m][r];
          if (std::isfinite(v) &&
              (!std::isfinite(best) || (field.higher_is_better ? v > best : v < best))) {
            best = v;
          }
        }
        row.values.push_back(pair);
      }
      block.rows.push_back(row);
    }
    for (const PaperTableRow& paper : input.paper) {
      if (dataset.paper_dataset.empty() || paper.dataset != dataset.paper_dataset) continue;
      Row row;
      row.label = paper.method + " (paper, real data)";
      row.paper = true;
      for (const std::string& metric : spec.metrics) {
        std::array<Statistic, 2> pair;
        const auto fb = paper.fb.find(metric);
        const auto f = paper.f.find(metric);
        pair[0].text = fb != paper.fb.end() ? fb->second : "-";
        pair[1].text = f != paper.f.end() ? f->second : "-";
        row.values.push_back(pair);
      }
      block.rows.push_back(row);
    }
    blocks.push_back(block);
  }
  return blocks;
}

std::string Number(double value, int decimals = 3) {
  if (!std::isfinite(value)) return "-";
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

std::string Caption(const TableInput& input) {
  const ExperimentSpec& spec = *input.spec;
  std::string caption = spec.title + ". Budget " + input.budget + ", protocol " + input.protocol +
                        ". Entries: F+B / F (per-image means)";
  bool several = false;
  for (const ExperimentMethod& method : spec.methods) several = several || method.seeds.size() > 1;
  for (const ExperimentDataset& dataset : spec.datasets) {
    several = several || dataset.seeds.size() > 1;
  }
  if (several) caption += ", mean +- sample standard deviation over seeds";
  caption += "; best of the suite's rows in bold.";
  if (!input.paper.empty()) caption += " Rows marked (paper, real data) are the paper's values.";
  return caption;
}

// Renders one entry; `bold(text)` marks a best value.
template <typename Bold, typename Spread>
std::string Entry(const Row& row, size_t metric, const Block& block, Bold bold, Spread spread) {
  std::string parts[2];
  for (int r = 0; r < 2; ++r) {
    const Statistic& s = row.values[metric][r];
    if (row.paper) {
      parts[r] = s.text;
      continue;
    }
    std::string text = Number(s.mean);
    if (std::isfinite(s.spread)) text += spread(Number(s.spread));
    if (!row.paper && std::isfinite(s.mean) && Number(s.mean) == Number(block.best[metric][r])) {
      text = bold(text);
    }
    parts[r] = text;
  }
  return parts[0] + " / " + parts[1];
}

std::string LatexEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '_' || c == '&' || c == '%' || c == '#' || c == '$' || c == '{' || c == '}') {
      out += '\\';
    }
    out += c;
  }
  return out;
}

std::string LatexHeading(const std::string& metric) {
  if (metric == "delta1") return "$\\delta<1.25$";
  if (metric == "delta2") return "$\\delta<1.25^2$";
  if (metric == "delta3") return "$\\delta<1.25^3$";
  return LatexEscape(MetricFieldByName(metric).heading);
}

std::string CsvNumber(double value) {
  if (!std::isfinite(value)) return "";
  char text[64];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

const MetricField& MetricFieldByName(const std::string& name) {
  for (const MetricField& field : MetricFields()) {
    if (name == field.name) return field;
  }
  Fail("unknown metric '", name, "'");
}

CellStatistic SummarizeCells(const std::vector<const TableCell*>& cells, int region,
                             const MetricField& field) {
  CellStatistic s;
  double sum = 0;
  std::vector<double> values;
  for (const TableCell* cell : cells) {
    const double value = cell->result.regions[region].mean.*field.member;
    if (!std::isfinite(value)) continue;
    values.push_back(value);
    sum += value;
  }
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = sum / static_cast<double>(values.size());
  if (values.size() >= 2) {
    double squares = 0;
    for (double v : values) squares += (v - s.mean) * (v - s.mean);
    s.spread = std::sqrt(squares / static_cast<double>(values.size() - 1));
  }
  return s;
}

std::vector<PaperTableRow> PaperRowsOfExperiment(const std::filesystem::path& paper_values_dir,
                                                 const std::string& experiment) {
  std::vector<PaperTableRow> rows;
  if (paper_values_dir.empty() || experiment.empty()) return rows;
  for (const PaperTable& table : PaperTablesOf(ReadPaperTables(paper_values_dir), experiment)) {
    for (const PaperRow& paper : table.rows) {
      PaperTableRow row;
      row.dataset = table.dataset;
      row.method = paper.Label();
      row.parameters = paper.parameters;
      for (const auto& [region, metrics] : paper.values) {
        for (const auto& [metric, value] : metrics) {
          (region == "F" ? row.f : row.fb)[metric] = value.text;
          if (value.printed()) row.numbers[region == "F" ? "F" : "F+B"][metric] = value.value;
        }
      }
      rows.push_back(row);
    }
  }
  return rows;
}

std::string FormatExperimentMarkdown(const TableInput& input) {
  const ExperimentSpec& spec = *input.spec;
  std::string text = "## " + spec.name + "\n\n" + Caption(input) + "\n";
  for (const Block& block : BuildBlocks(input)) {
    text += "\n### " + block.label + "\n\n| Method |";
    for (const std::string& metric : spec.metrics) {
      text += " " + std::string(MetricFieldByName(metric).heading) + " |";
    }
    text += "\n|---|";
    for (size_t m = 0; m < spec.metrics.size(); ++m) text += "---|";
    text += "\n";
    for (const Row& row : block.rows) {
      text += "| " + row.label + " |";
      for (size_t m = 0; m < spec.metrics.size(); ++m) {
        text += " " +
                Entry(
                    row, m, block, [](const std::string& s) { return "**" + s + "**"; },
                    [](const std::string& s) { return " +- " + s; }) +
                " |";
      }
      text += "\n";
    }
  }
  text += FormatLocalizationMarkdown(input.localization);
  if (!input.missing.empty()) {
    text += "\nCells without a result (not run or failed): ";
    for (size_t i = 0; i < input.missing.size(); ++i) {
      text += (i ? ", " : "") + input.missing[i];
    }
    text += ".\n";
  }
  for (const std::string& line : input.skipped) text += "\nSkipped dataset " + line + "\n";
  if (input.cells.empty() && input.missing.empty() && !input.skipped.empty()) {
    text += "\nThe experiment was skipped: no dataset has its inputs.\n";
  }
  return text;
}

std::string FormatExperimentLatex(const TableInput& input) {
  const ExperimentSpec& spec = *input.spec;
  const size_t columns = spec.metrics.size() + 1;
  std::string text = "% dnd experiment run " + spec.name + " --budget " + input.budget +
                     " (protocol " + input.protocol + ")\n";
  text += "\\begin{table}[t]\n\\centering\n\\caption{" + LatexEscape(Caption(input)) + "}\n";
  text += "\\begin{tabular}{l" + std::string(spec.metrics.size(), 'c') + "}\n\\toprule\n";
  text += "Method";
  for (const std::string& metric : spec.metrics) text += " & " + LatexHeading(metric);
  text += " \\\\\n";
  for (const Block& block : BuildBlocks(input)) {
    text += "\\midrule\n\\multicolumn{" + std::to_string(columns) + "}{l}{\\emph{" +
            LatexEscape(block.label) + "}} \\\\\n";
    for (const Row& row : block.rows) {
      text += LatexEscape(row.label);
      for (size_t m = 0; m < spec.metrics.size(); ++m) {
        text +=
            " & " + Entry(
                        row, m, block, [](const std::string& s) { return "\\textbf{" + s + "}"; },
                        [](const std::string& s) { return "$\\pm$" + s; });
      }
      text += " \\\\\n";
    }
  }
  for (const std::string& line : input.skipped) {
    text += "\\midrule\n\\multicolumn{" + std::to_string(columns) + "}{l}{\\emph{Skipped dataset " +
            LatexEscape(line) + "}} \\\\\n";
  }
  text += "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
  return text;
}

std::string FormatExperimentCsv(const TableInput& input) {
  const ExperimentSpec& spec = *input.spec;
  std::string text = "experiment,budget,protocol,dataset,method,label,data_seed,train_seed,cell";
  for (int region = 0; region < kNumRegions; ++region) {
    for (const MetricField& field : MetricFields()) {
      const std::string column = std::string(RegionName(region)) + "_" + field.name;
      text += "," + column + "," + column + "_ci_low," + column + "_ci_high";
    }
  }
  const bool localization = !input.localization.empty();
  const size_t extra = localization ? LocalizationCsvColumns().size() : 0;
  if (localization) {
    for (const std::string& column : LocalizationCsvColumns()) text += "," + column;
  }
  text += "\n";
  for (const TableCell& cell : input.cells) {
    const ExperimentMethod* method = spec.FindMethod(cell.method);
    text += CsvField(spec.name) + "," + input.budget + "," + input.protocol + "," +
            CsvField(cell.dataset) + "," + CsvField(cell.method) + "," +
            CsvField(method ? method->label : cell.method) + "," + std::to_string(cell.data_seed) +
            "," + std::to_string(cell.train_seed) + "," + CsvField(cell.cell);
    for (int region = 0; region < kNumRegions; ++region) {
      const RegionSummary& summary = cell.result.regions[region];
      for (const MetricField& field : MetricFields()) {
        text += "," + CsvNumber(summary.mean.*field.member) + "," +
                CsvNumber(summary.ci_low.*field.member) + "," +
                CsvNumber(summary.ci_high.*field.member);
      }
    }
    text += std::string(extra, ',') + "\n";
  }
  const size_t metric_columns = static_cast<size_t>(kNumRegions) * MetricFields().size() * 3;
  for (const LocalizationRow& row : input.localization) {
    text += CsvField(spec.name) + "," + input.budget + "," + input.protocol + "," +
            CsvField(row.dataset) + "," + CsvField("localize." + row.name) + "," +
            CsvField("Localization: " + row.name + " (" + row.method + ")") + "," +
            std::to_string(row.data_seed) + ",0," + CsvField(row.cell) +
            std::string(metric_columns, ',');
    for (const std::string& value : LocalizationCsvValues(row)) text += "," + value;
    text += "\n";
  }
  return text;
}

void WriteExperimentTables(const std::filesystem::path& dir, const std::string& stem,
                           const TableInput& input) {
  Check(input.spec != nullptr, "WriteExperimentTables: no experiment");
  WriteFileAtomic(dir / (stem + ".md"), FormatExperimentMarkdown(input));
  WriteFileAtomic(dir / (stem + ".tex"), FormatExperimentLatex(input));
  WriteFileAtomic(dir / (stem + ".csv"), FormatExperimentCsv(input));
}

}  // namespace dnd
