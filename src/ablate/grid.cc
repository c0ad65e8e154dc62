#include "replanbench/ablate/grid.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/synthetic.h"

namespace replanbench::ablate {
namespace {

loop::LoopOptions ParseLoopOptions(JsonReader& r) {
  loop::LoopOptions o;
  const std::string after = r.Enum("after_failure", {"end_episode", "continue"}, "end_episode");
  o.after_failure = *loop::ParseAfterFailure(after);
  const std::string unexec = r.Enum("unexecutable", {"no_op", "fail_step"}, "no_op");
  o.unexecutable = *loop::ParseUnexecutable(unexec);
  const std::string before =
      r.Enum("before_image", {"replace", "keep_initial", "initial_only"}, "replace");
  o.before_image = *loop::ParseBeforeImage(before);
  o.external_sees_history = r.Bool("external_sees_history", false);
  o.external_grip_measurements = r.Bool("external_grip_measurements", false);
  o.annotate_images = r.Bool("annotate_images", false);
  o.shuffle_candidates = r.Bool("shuffle_candidates", false);
  o.occlusion_free_render = r.Bool("occlusion_free_render", false);
  o.second_view = *loop::ParseSecondView(r.Enum("second_view", {"none", "head"}, "none"));
  o.max_internal_rejections = static_cast<int>(r.Int("max_internal_rejections", 3));
  o.max_external_failures = static_cast<int>(r.Int("max_external_failures", 3));
  if (o.max_internal_rejections < 1) {
    r.Fail("max_internal_rejections", "an integer >= 1", std::to_string(o.max_internal_rejections));
  }
  if (o.max_external_failures < 1) {
    r.Fail("max_external_failures", "an integer >= 1", std::to_string(o.max_external_failures));
  }
  r.Finish();
  return o;
}

std::filesystem::path Resolve(const std::filesystem::path& p) {
  return p.is_absolute() ? p : DataPath(p);
}

std::string Indexed(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// the first earlier element equal to items[i], if any
template <class T>
std::optional<std::size_t> EarlierCopy(const std::vector<T>& items, std::size_t i) {
  for (std::size_t j = 0; j < i; ++j) {
    if (items[j] == items[i]) return j;
  }
  return std::nullopt;
}

// each cell of the grid once: a seed, a VLM or a correction named twice is a duplicate
template <class T, class Show>
void RequireUnique(const std::string& file, const std::string& path, const std::vector<T>& items,
                   const char* what, Show show) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (auto j = EarlierCopy(items, i)) {
      throw InputError::At(file, Indexed(path, i), std::string("each ") + what + " once",
                           show(items[i]) + " again (also at " + Indexed(path, *j) + ")");
    }
  }
}

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

// "sweep": {"vlms": [...], "parameter": NAME, "values": [...]}; the points' profiles are
// checked by ValidateVlms with the grid's other VLMs
Sweep ParseSweep(JsonReader& w) {
  Sweep sweep;
  sweep.vlms = w.Strings("vlms");
  if (sweep.vlms.empty()) w.Fail("vlms", "at least one synthetic:PROFILE name", "an empty array");
  for (std::size_t i = 0; i < sweep.vlms.size(); ++i) {
    const std::string& v = sweep.vlms[i];
    if (SplitVlmSpec(v).kind != VlmSpecKind::kSynthetic || v.find('{') != std::string::npos) {
      w.Fail(Indexed("vlms", i), "a synthetic:PROFILE name without overrides", Quoted(v));
    }
  }
  RequireUnique(w.file(), w.PathOf("vlms"), sweep.vlms, "VLM configuration", Quoted);
  sweep.parameter = w.String("parameter");
  const vlm::ProfileParameter* parameter = vlm::FindProfileParameter(sweep.parameter);
  if (!parameter) {
    w.Fail("parameter", "a synthetic-profile parameter (" + vlm::ProfileParameterNames() + ")",
           Quoted(sweep.parameter));
  }
  sweep.values = w.Numbers("values");
  if (sweep.values.empty()) w.Fail("values", "at least one number", "an empty array");
  RequireUnique(w.file(), w.PathOf("values"), sweep.values, "value", FormatNumber);
  for (std::size_t i = 0; i < sweep.values.size(); ++i) {
    // each value within the parameter's range: "FILE: at $.sweep.values[i]: expected ..."
    vlm::SyntheticProfile scratch;
    vlm::SetProfileParameter(&scratch, sweep.parameter, sweep.values[i],
                             w.file() + ": at " + w.PathOf(Indexed("values", i)));
  }
  w.Finish();
  return sweep;
}

// the numbers of a grid file's top-level "seeds" array as written (a number past 2^64-1 or
// with a fraction is kept only as a double by the parser); empty where the file is unreadable
class SeedTexts : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::vector<std::string> texts;

  bool null() override { return Value("null"); }
  bool boolean(bool b) override { return Value(b ? "true" : "false"); }
  bool number_integer(number_integer_t v) override { return Value(std::to_string(v)); }
  bool number_unsigned(number_unsigned_t v) override { return Value(std::to_string(v)); }
  bool number_float(number_float_t, const string_t& written) override { return Value(written); }
  bool string(string_t& v) override { return Value("\"" + v + "\""); }
  bool binary(binary_t&) override { return Value("binary"); }
  bool start_object(std::size_t) override {
    Value("an object");
    ++depth_;
    return true;
  }
  bool key(string_t& k) override {
    if (depth_ == 1) seeds_key_ = k == "seeds";
    return true;
  }
  bool end_object() override {
    --depth_;
    return true;
  }
  bool start_array(std::size_t) override {
    if (depth_ == 1 && seeds_key_) {
      in_seeds_ = true;
    } else {
      Value("an array");
    }
    ++depth_;
    return true;
  }
  bool end_array() override {
    if (--depth_ == 1) in_seeds_ = false;
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

 private:
  bool Value(std::string text) {
    if (in_seeds_ && depth_ == 2) texts.push_back(std::move(text));
    return true;
  }
  int depth_ = 0;
  bool seeds_key_ = false;
  bool in_seeds_ = false;
};

// seed i of the array as the file writes it, else as the parser kept it
std::string WrittenSeed(const std::string& origin, const nlohmann::json& seeds, std::size_t i) {
  std::ifstream in(origin, std::ios::binary);
  if (in) {
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    SeedTexts sax;
    if (nlohmann::json::sax_parse(text, &sax) && i < sax.texts.size()) return sax.texts[i];
  }
  return seeds[i].dump();
}

// "seeds": unsigned 64-bit integers written as such; a fraction, a negative or a value past
// 2^64-1 is refused at its index with the value as written
std::vector<std::uint64_t> ReadSeeds(JsonReader& r, const std::string& origin) {
  const nlohmann::json& seeds = r.Raw("seeds");
  if (!seeds.is_array()) r.Fail("seeds", "an array of seeds", DescribeJson(seeds));
  std::vector<std::uint64_t> out;
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const bool natural = seeds[i].is_number_unsigned() ||
                         (seeds[i].is_number_integer() && seeds[i].get<std::int64_t>() >= 0);
    if (!natural) {
      r.Fail(Indexed("seeds", i), "an unsigned 64-bit integer (0 to 18446744073709551615)",
             WrittenSeed(origin, seeds, i));
    }
    out.push_back(seeds[i].get<std::uint64_t>());
  }
  return out;
}

// "visual": [{"name": NAME, "perturbations": {...}}, ...], names of [a-z0-9_.=-], unique
std::vector<Experiment::VisualVariant> ParseVisualVariants(JsonReader& e) {
  std::vector<Experiment::VisualVariant> out;
  std::vector<JsonReader> variants = e.Objects("visual");
  if (variants.empty()) e.Fail("visual", "at least one visual variant", "an empty array");
  std::vector<std::string> names;
  for (JsonReader& v : variants) {
    Experiment::VisualVariant x;
    x.name = v.String("name");
    const bool ok = !x.name.empty() && std::all_of(x.name.begin(), x.name.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.' ||
             c == '=';
    });
    if (!ok) v.Fail("name", "a non-empty name of [a-z0-9_.=-]", Quoted(x.name));
    x.factors =
        loop::ParseVisualPerturbations(v.Raw("perturbations"), v.file(), v.PathOf("perturbations"));
    v.Finish();
    names.push_back(x.name);
    out.push_back(std::move(x));
  }
  RequireUnique(e.file(), e.PathOf("visual"), names, "visual variant name", Quoted);
  return out;
}

}  // namespace

std::string Sweep::Label(const std::string& vlm, const std::string& parameter, double value) {
  return FormatProfileLabel(ProfileLabel{vlm, {{parameter, value}}});
}

void ValidateVlms(const Grid& grid) {
  const std::string file = grid.file.string();
  const std::filesystem::path config_file =
      grid.vlm_config.empty() ? std::filesystem::path() : Resolve(grid.vlm_config);
  std::optional<std::map<std::string, vlm::SyntheticProfile>> profiles;
  // the sweep's points come last in vlms: their place in the file is $.sweep.values[k]
  const std::size_t points = grid.sweep ? grid.sweep->vlms.size() * grid.sweep->values.size() : 0;
  const std::size_t first_point = grid.vlms.size() - std::min(points, grid.vlms.size());
  for (std::size_t i = 0; i < grid.vlms.size(); ++i) {
    const std::string path =
        i < first_point ? Indexed("$.vlms", i)
                        : Indexed("$.sweep.values", (i - first_point) % grid.sweep->values.size());
    const vlm::VlmConfig config =
        vlm::ParseVlmSpec(grid.vlms[i], config_file, file + ": at " + path);
    if (config.provider != vlm::Provider::kSynthetic) continue;
    // the profile the synthetic backend would load, checked now (also for --plan)
    std::map<std::string, vlm::SyntheticProfile> shipped;
    const std::map<std::string, vlm::SyntheticProfile>* known = nullptr;
    if (config.profiles_file.empty()) {
      if (!profiles) profiles = vlm::LoadSyntheticProfiles();
      known = &*profiles;
    } else {
      shipped = vlm::LoadSyntheticProfiles(config.profiles_file);
      known = &shipped;
    }
    if (!known->count(config.profile)) {
      std::string names;
      for (const auto& [n, p] : *known) names += (names.empty() ? "" : ", ") + n;
      throw InputError::At(file, path, "a synthetic profile (" + names + ")",
                           Quoted(grid.vlms[i]) + " (no profile \"" + config.profile + "\")");
    }
    // overridden parameters (a sweep point, or a label written in vlms) within their ranges
    vlm::SyntheticProfile profile = known->at(config.profile);
    for (const auto& [name, value] : config.profile_overrides) {
      vlm::SetProfileParameter(&profile, name, value, file + ": at " + path);
    }
  }
}

Grid ParseGrid(const nlohmann::json& j, const std::string& origin) {
  JsonReader r(j, origin);
  Grid g;
  g.file = origin;
  g.source = j;
  g.name = r.String("name");
  g.description = r.String("description", "");
  const bool sweeps = r.Has("sweep");
  if (!sweeps || r.Has("vlms")) g.vlms = r.Strings("vlms");
  if (g.vlms.empty() && !sweeps) {
    r.Fail("vlms", "at least one VLM configuration name", "an empty array");
  }
  RequireUnique(origin, r.PathOf("vlms"), g.vlms, "VLM configuration", Quoted);
  if (sweeps) {
    JsonReader w = r.Object("sweep");
    g.sweep = ParseSweep(w);
    for (const std::string& v : g.sweep->vlms) {
      for (double value : g.sweep->values) {
        const std::string label = Sweep::Label(v, g.sweep->parameter, value);
        for (std::size_t i = 0; i < g.vlms.size(); ++i) {
          if (g.vlms[i] == label) {
            throw InputError::At(origin, Indexed("$.vlms", i), "each VLM configuration once",
                                 Quoted(label) + " again (also a point of $.sweep)");
          }
        }
        g.vlms.push_back(label);
      }
    }
  }
  g.vlm_config = r.String("vlm_config", "");
  g.env = *env::ParseEnvKind(
      r.Enum("env", env::EnvKindNames(), env::EnvKindName(env::EnvKind::kMujoco)));
  g.variant = r.String("variant", "paper");
  g.seeds = ReadSeeds(r, origin);
  if (g.seeds.empty()) r.Fail("seeds", "at least one seed", "an empty array");
  RequireUnique(origin, r.PathOf("seeds"), g.seeds, "seed",
                [](std::uint64_t s) { return std::to_string(s); });
  std::vector<std::filesystem::path> experiment_files;  // canonical, to find repeats
  for (JsonReader& e : r.Objects("experiments")) {
    Experiment x;
    x.scenarios = e.String("scenarios");
    for (const std::string& c : e.Strings("corrections")) {
      const std::optional<loop::Corrections> parsed = loop::ParseCorrections(c);
      if (!parsed) {
        e.Fail("corrections", "one of \"none\", \"internal\", \"external\", \"full\"",
               "\"" + c + "\"");
      }
      x.corrections.push_back(*parsed);
    }
    if (x.corrections.empty()) {
      e.Fail("corrections", "at least one correction configuration", "an empty array");
    }
    RequireUnique(origin, e.PathOf("corrections"), x.corrections, "correction configuration",
                  [](loop::Corrections c) { return Quoted(loop::CorrectionsName(c)); });
    if (e.Has("visual")) x.visual = ParseVisualVariants(e);
    const auto resolved = Resolve(x.scenarios);
    if (!std::filesystem::exists(resolved)) {
      std::string found = "\"";
      found += x.scenarios.string();
      found += "\" (looked for ";
      found += resolved.string();
      found += ")";
      e.Fail("scenarios", "an existing scenario file or folder", found);
    }
    const auto set_dir =
        std::filesystem::is_directory(resolved) ? resolved : resolved.parent_path();
    x.scenario_set = std::filesystem::weakly_canonical(set_dir).filename().string();
    e.Finish();
    // the same scenarios under a correction already listed: the same cells twice
    const std::filesystem::path canonical = std::filesystem::weakly_canonical(resolved);
    for (std::size_t k = 0; k < g.experiments.size(); ++k) {
      if (experiment_files[k] != canonical) continue;
      for (std::size_t i = 0; i < x.corrections.size(); ++i) {
        for (std::size_t m = 0; m < g.experiments[k].corrections.size(); ++m) {
          if (g.experiments[k].corrections[m] != x.corrections[i]) continue;
          throw InputError::At(
              origin, Indexed(e.PathOf("corrections"), i), "each experiment's cells once",
              Quoted(loop::CorrectionsName(x.corrections[i])) + " on " +
                  Quoted(x.scenarios.string()) + " again (also at " +
                  Indexed("$.experiments[" + std::to_string(k) + "].corrections", m) + ")");
        }
      }
    }
    experiment_files.push_back(canonical);
    g.experiments.push_back(std::move(x));
  }
  if (g.experiments.empty()) r.Fail("experiments", "at least one experiment", "an empty array");
  if (r.Has("loop")) {
    JsonReader l = r.Object("loop");
    g.loop = ParseLoopOptions(l);
  }
  if (r.Has("pricing")) {
    JsonReader p = r.Object("pricing");
    g.pricing = store::ReadPricing(p);
  }
  r.Finish();
  ValidateVlms(g);
  return g;
}

Grid LoadGrid(const std::filesystem::path& file) {
  return ParseGrid(ReadJsonFile(file), file.string());
}

std::string GridHash(const Grid& grid) { return Sha256Hex(grid.source.dump()); }

ScenarioLibrary LoadScenarioLibrary(const Grid& grid) {
  ScenarioLibrary lib;
  for (const Experiment& e : grid.experiments) {
    std::vector<loop::Scenario> loaded = loop::LoadScenarios(Resolve(e.scenarios));
    if (e.visual.empty()) {
      lib.push_back(std::move(loaded));
      continue;
    }
    // each variant in turn, over the whole set
    std::vector<loop::Scenario> played;
    for (const Experiment::VisualVariant& v : e.visual) {
      for (const loop::Scenario& s : loaded) {
        played.push_back(loop::WithVisualVariant(s, v.name, v.factors, grid.file.string()));
      }
    }
    lib.push_back(std::move(played));
  }
  // one scenario in two experiments of one set under one correction (a file and its folder,
  // say) would be the same episode twice
  std::map<std::pair<std::string, std::string>, std::pair<std::size_t, std::string>> seen;
  for (std::size_t k = 0; k < grid.experiments.size(); ++k) {
    const Experiment& x = grid.experiments[k];
    for (const loop::Scenario& s : lib[k]) {
      for (std::size_t i = 0; i < x.corrections.size(); ++i) {
        const std::string corrections = loop::CorrectionsName(x.corrections[i]);
        const std::string here =
            "$.experiments[" + std::to_string(k) + "].corrections[" + std::to_string(i) + "]";
        auto [it, fresh] = seen.emplace(std::make_pair(x.scenario_set + "/" + s.id, corrections),
                                        std::make_pair(k, here));
        if (fresh || it->second.first == k) continue;
        throw InputError::At(grid.file.string(), here, "each experiment's cells once",
                             "scenario " + Quoted(s.id) + " of set " + Quoted(x.scenario_set) +
                                 " (" + s.file + ") under " + Quoted(corrections) +
                                 " again (also at " + it->second.second + ")");
      }
    }
  }
  return lib;
}

std::vector<WorkUnit> ExpandGrid(const Grid& grid, const ScenarioLibrary& library) {
  std::vector<WorkUnit> units;
  for (std::uint64_t seed : grid.seeds) {
    for (std::size_t e = 0; e < grid.experiments.size(); ++e) {
      for (const std::string& vlm : grid.vlms) {
        for (loop::Corrections c : grid.experiments[e].corrections) {
          for (const loop::Scenario& s : library[e]) {
            WorkUnit u;
            u.index = static_cast<int>(units.size());
            u.vlm = vlm;
            u.corrections = c;
            u.experiment = &grid.experiments[e];
            u.seed = seed;
            u.scenario = &s;
            units.push_back(u);
          }
        }
      }
    }
  }
  return units;
}

Shard ParseShard(const std::string& text) {
  // K/N: two decimal integers and nothing else
  auto integer = [](std::string_view digits) -> std::optional<int> {
    int value = 0;
    const char* end = digits.data() + digits.size();
    const auto [ptr, ec] = std::from_chars(digits.data(), end, value);
    if (digits.empty() || ec != std::errc() || ptr != end) return std::nullopt;
    return value;
  };
  const auto slash = text.find('/');
  const std::optional<int> index =
      slash == std::string::npos ? std::nullopt : integer(std::string_view(text).substr(0, slash));
  const std::optional<int> count =
      slash == std::string::npos ? std::nullopt : integer(std::string_view(text).substr(slash + 1));
  if (!index || !count || *count < 1 || *index < 0 || *index >= *count) {
    throw InputError("--shard: expected K/N with integers 0 <= K < N, found \"" + text + "\"");
  }
  return Shard{*index, *count};
}

std::vector<WorkUnit> SelectShard(const std::vector<WorkUnit>& units, const Shard& shard) {
  std::vector<WorkUnit> out;
  for (const WorkUnit& u : units) {
    if (u.index % shard.count == shard.index) out.push_back(u);
  }
  return out;
}

}  // namespace replanbench::ablate
