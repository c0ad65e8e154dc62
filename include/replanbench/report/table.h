// A small table model and its writers: Markdown, CSV, LaTeX (booktabs), JSON and HTML.
//
// A table has one or more header rows whose cells may span columns (Table 3's VLM columns over
// Task Succ. / Sel. Succ.) and body rows whose cells may span columns too (the latency row).
// CSV and JSON flatten the header into one name per column ("o4-mini / Task Succ.") and repeat
// a spanned body cell in every column it covers; Markdown writes a spanned cell once and leaves
// the covered columns empty; LaTeX and HTML keep the spans.
//
// Plain values and pure writers: thread-safe; no errors.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace replanbench::report {

struct Cell {
  std::string text;
  int span = 1;
  bool bold = false;
};

struct Table {
  std::string id;     // file stem: "table3" -> table3.md, table3.csv, table3.tex, table3.json
  std::string title;  // caption
  std::vector<std::vector<Cell>> header;  // header rows; each covers every column
  std::vector<std::vector<Cell>> rows;    // body rows; each covers every column
  std::vector<int> rule_before;           // body row indices preceded by a \midrule
  std::string align;                      // one of 'l', 'c', 'r' per column
  std::vector<std::string> notes;         // footnotes: labels, methods, the synthetic caveat
  nlohmann::json summary;                 // optional numbers for the JSON file ("summary")

  int Columns() const;
  // One name per column: the header texts over that column, joined with " / ".
  std::vector<std::string> ColumnNames() const;
  // Every body row expanded to one string per column (spanned cells repeated).
  std::vector<std::vector<std::string>> FlatRows() const;
};

std::string ToMarkdown(const Table& t);
std::string ToCsv(const Table& t);
std::string ToLatex(const Table& t);
nlohmann::json ToJson(const Table& t);
std::string ToHtml(const Table& t);

std::string EscapeLatex(const std::string& s);
std::string EscapeHtml(const std::string& s);

}  // namespace replanbench::report
