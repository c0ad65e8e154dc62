// Canonical dumps, CSV / JSON-lines exports and the merge of shard runs.
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <system_error>

#include "replanbench/common/output_files.h"
#include "replanbench/store/store.h"
#include "store_impl.h"

namespace replanbench::store {

namespace fs = std::filesystem;

namespace {

// Columns that differ between equal runs (wall clock, measured latency, retries).
bool IsVolatile(const std::string& table, const std::string& column) {
  static const std::set<std::string> kAnyTable = {"created_utc", "started_utc", "finished_utc",
                                                  "wall_s"};
  if (kAnyTable.count(column)) return true;
  return table == "model_calls" && column == "http_attempts";
}

// Provenance fields that do not change a result: the thread count and the host.
std::string StableProvenance(const std::string& json_text) {
  nlohmann::json j = nlohmann::json::parse(json_text, nullptr, false);
  if (!j.is_object()) return json_text;
  j.erase("threads");
  j.erase("host");
  return j.dump();
}

std::string CellText(const Statement& st, int col) {
  switch (st.Type(col)) {
    case ColumnType::kNull:
      return "NULL";
    case ColumnType::kInteger:
      return std::to_string(st.Int(col));
    case ColumnType::kReal: {
      char buf[40];
      std::snprintf(buf, sizeof(buf), "%.17g", st.Real(col));
      return buf;
    }
    default:
      return st.Text(col);
  }
}

std::string CsvQuote(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

Result<std::string> OrderBy(Database& db, const std::string& table) {
  RB_TRY_ASSIGN(pk, db.PrimaryKey(table));
  if (pk.empty()) return std::string(" ORDER BY rowid");
  std::string order = " ORDER BY ";
  for (std::size_t i = 0; i < pk.size(); ++i) {
    if (i) order += ", ";
    order += QuoteIdentifier(pk[i]);
  }
  return order;
}

}  // namespace

Result<std::string> CanonicalDump(Database& db, bool ignore_volatile) {
  RB_TRY_ASSIGN(tables, db.Tables());
  std::ostringstream out;
  for (const std::string& table : tables) {
    RB_TRY_ASSIGN(order, OrderBy(db, table));
    RB_TRY_ASSIGN(st, db.Prepare("SELECT * FROM " + QuoteIdentifier(table) + order));
    out << "## " << table << "\n";
    while (true) {
      RB_TRY_ASSIGN(row, st.Step());
      if (!row) break;
      int modelled_col = -1;
      for (int c = 0; c < st.ColumnCount(); ++c) {
        if (st.ColumnName(c) == "latency_modelled") modelled_col = c;
      }
      bool first = true;
      for (int c = 0; c < st.ColumnCount(); ++c) {
        const std::string name = st.ColumnName(c);
        if (ignore_volatile && IsVolatile(table, name)) continue;
        // measured latencies vary; modelled ones are part of the result
        if (ignore_volatile && name == "latency_s" && modelled_col >= 0 &&
            st.Int(modelled_col) == 0) {
          continue;
        }
        if (!first) out << " | ";
        first = false;
        const bool stable = ignore_volatile && table == "runs" && name == "provenance_json";
        out << name << "=" << (stable ? StableProvenance(st.Text(c)) : CellText(st, c));
      }
      out << "\n";
    }
  }
  return out.str();
}

Result<std::vector<fs::path>> ExportTables(Database& db, const fs::path& out_dir,
                                           ExportFormat format) {
  RB_TRY_ASSIGN(tables, db.Tables());
  OutputFiles files(out_dir);
  for (const std::string& table : tables) {
    RB_TRY_ASSIGN(order, OrderBy(db, table));
    RB_TRY_ASSIGN(st, db.Prepare("SELECT * FROM " + QuoteIdentifier(table) + order));
    std::ostringstream out;
    const int n = st.ColumnCount();
    if (format == ExportFormat::kCsv) {
      for (int c = 0; c < n; ++c) out << (c ? "," : "") << CsvQuote(st.ColumnName(c));
      out << "\r\n";
    }
    while (true) {
      RB_TRY_ASSIGN(row, st.Step());
      if (!row) break;
      if (format == ExportFormat::kCsv) {
        for (int c = 0; c < n; ++c) {
          out << (c ? "," : "") << (st.IsNull(c) ? std::string() : CsvQuote(CellText(st, c)));
        }
        out << "\r\n";
        continue;
      }
      nlohmann::ordered_json j = nlohmann::ordered_json::object();
      for (int c = 0; c < n; ++c) {
        const std::string name = st.ColumnName(c);
        switch (st.Type(c)) {
          case ColumnType::kNull:
            j[name] = nullptr;
            break;
          case ColumnType::kInteger:
            j[name] = st.Int(c);
            break;
          case ColumnType::kReal:
            j[name] = st.Real(c);
            break;
          default: {
            const std::string text = st.Text(c);
            // JSON columns are embedded as JSON values, not strings
            const bool is_json = name.size() > 5 && name.ends_with("_json") && !text.empty();
            j[name] = is_json ? nlohmann::ordered_json::parse(text, nullptr, false)
                              : nlohmann::ordered_json(text);
            if (j[name].is_discarded()) j[name] = text;
          }
        }
      }
      out << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    }
    files.Add(table + (format == ExportFormat::kCsv ? ".csv" : ".jsonl"), out.str());
  }
  return files.Commit();
}

Result<int> MergeRuns(const std::vector<fs::path>& inputs, const fs::path& output) {
  if (inputs.empty()) throw InputError("merge: expected at least one input run, found none");
  // all inputs must be shards of the same grid at the same revision
  std::vector<RunRecord> first_runs;
  std::vector<fs::path> files;
  for (const fs::path& in : inputs) {
    Store s = Store::OpenReadOnly(in);
    std::vector<RunRecord> runs = s.Runs();
    if (runs.empty()) throw InputError(in.string() + ": expected a runs row, found none");
    for (const RunRecord& r : runs) {
      const RunRecord& ref = first_runs.empty() ? r : first_runs.front();
      if (r.grid_hash != ref.grid_hash) {
        throw InputError::At(in.string(), "runs.grid_hash",
                             "grid " + ref.grid_hash + " (as in " + inputs.front().string() + ")",
                             r.grid_hash);
      }
      if (r.git_revision != ref.git_revision) {
        throw InputError::At(
            in.string(), "runs.git_revision",
            "revision " + ref.git_revision + " (as in " + inputs.front().string() + ")",
            r.git_revision);
      }
      first_runs.push_back(r);
    }
    files.push_back(s.db().path());
  }
  // the merged run: the first shard's record becomes the "merged" run row
  RunRecord merged = first_runs.front();
  merged.run_id = first_runs.front().run_id + "+merged";
  merged.created_utc = NowUtcIso();
  merged.shard_index = 0;
  merged.shard_count = 1;
  nlohmann::json prov = nlohmann::json::parse(merged.provenance_json, nullptr, false);
  if (!prov.is_object()) prov = nlohmann::json::object();
  nlohmann::json shards = nlohmann::json::array();
  for (const RunRecord& r : first_runs) {
    shards.push_back(
        {{"run_id", r.run_id}, {"shard_index", r.shard_index}, {"shard_count", r.shard_count}});
  }
  prov["merged_from"] = shards;
  merged.provenance_json = prov.dump();
  Store out = Store::Create(output, merged);
  Database& db = out.db();
  // copy rows; episodes keep their shard's run_id, so the shard rows are copied too
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string attach =
        "ATTACH DATABASE '" + files[i].string() + "' AS shard;";  // paths come from the user
    if (files[i].string().find('\'') != std::string::npos) {
      throw InputError(files[i].string() + ": expected a path without quotes");
    }
    if (auto r = db.Exec(attach); !r) return tl::unexpected(r.error());
    const char* kCopy =
        "BEGIN IMMEDIATE;"
        "INSERT OR IGNORE INTO runs SELECT * FROM shard.runs;"
        "INSERT OR IGNORE INTO configs SELECT * FROM shard.configs;"
        "INSERT OR IGNORE INTO images SELECT * FROM shard.images;"
        "INSERT INTO episodes SELECT * FROM shard.episodes WHERE status = 'complete';"
        "INSERT INTO steps SELECT s.* FROM shard.steps s JOIN shard.episodes e "
        "  USING (episode_key) WHERE e.status = 'complete';"
        "INSERT INTO attempts SELECT a.* FROM shard.attempts a JOIN shard.episodes e "
        "  USING (episode_key) WHERE e.status = 'complete';"
        "INSERT INTO model_calls SELECT c.* FROM shard.model_calls c JOIN shard.episodes e "
        "  USING (episode_key) WHERE e.status = 'complete';"
        "INSERT INTO episode_inputs SELECT i.* FROM shard.episode_inputs i JOIN shard.episodes "
        "  e USING (episode_key) WHERE e.status = 'complete';"
        "COMMIT;";
    if (auto r = db.Exec(kCopy); !r) {
      (void)db.Exec("ROLLBACK;");
      (void)db.Exec("DETACH DATABASE shard;");
      throw InputError(files[i].string() + ": cannot merge (" + r.error().message +
                       "); a key present in two shards means they overlap");
    }
    if (auto r = db.Exec("DETACH DATABASE shard;"); !r) return tl::unexpected(r.error());
    // image files
    const fs::path src_images = files[i].parent_path() / "images";
    std::error_code ec;
    if (fs::is_directory(src_images, ec)) {
      for (const auto& entry : fs::directory_iterator(src_images)) {
        if (entry.path().extension() != ".png") continue;
        const fs::path dst = output / "images" / entry.path().filename();
        if (!fs::exists(dst)) fs::copy_file(entry.path(), dst, ec);
        if (ec) return MakeError(ErrorCode::kIo, "cannot copy " + entry.path().string());
      }
    }
  }
  auto n = db.QueryInt("SELECT count(*) FROM episodes");
  if (!n) return tl::unexpected(n.error());
  return static_cast<int>(*n);
}

}  // namespace replanbench::store
