#include "replanbench/loop/scenario.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/common/error.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"

namespace replanbench::loop {
namespace {

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

std::string OneOf(const std::vector<std::string>& allowed) {
  std::string out = "one of";
  for (std::size_t i = 0; i < allowed.size(); ++i) out += (i ? ", " : " ") + Quoted(allowed[i]);
  return out;
}

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// a string from `allowed`, with the list in the error when it is not
std::string NameIn(JsonReader& r, std::string_view key, const std::vector<std::string>& allowed,
                   const char* what) {
  const std::string v = r.String(key);
  if (!Contains(allowed, v)) r.Fail(key, std::string(what) + ", " + OneOf(allowed), Quoted(v));
  return v;
}

std::array<double, 3> Vec3At(JsonReader& r, std::string_view key, bool positive) {
  const std::vector<double> v = r.Numbers(key);
  if (v.size() != 3) {
    r.Fail(key, "an array of 3 numbers", "an array of " + std::to_string(v.size()));
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (positive && !(v[i] > 0)) {
      r.Fail(std::string(key) + "[" + std::to_string(i) + "]", "a positive number",
             DescribeJson(v[i]));
    }
  }
  return {v[0], v[1], v[2]};
}

DisplacementExpectation ParseDisplacement(JsonReader& e) {
  DisplacementExpectation d;
  const std::string axis = e.Enum("axis", {"x", "y", "z"});
  d.axis = axis[0] - 'x';
  const std::int64_t sign = e.Int("sign");
  if (sign != 1 && sign != -1) e.Fail("sign", "1 or -1", std::to_string(sign));
  d.sign = static_cast<int>(sign);
  d.min_fraction = e.Number("min_fraction");
  if (!(d.min_fraction > 0.0 && d.min_fraction <= 1.0)) {
    e.Fail("min_fraction", "a number in (0, 1]", DescribeJson(d.min_fraction));
  }
  return d;
}

ToolExpectation ParseTool(JsonReader& e, const ScenarioVocabulary& vocabulary) {
  ToolExpectation t;
  const bool has_tool = e.Has("tool");
  const bool has_relation = e.Has("relation");
  if (has_tool == has_relation) {
    e.Fail("", "exactly one of \"tool\" and \"relation\"", has_tool ? "both" : "neither");
  }
  if (has_tool) {
    t.tool = NameIn(e, "tool", vocabulary.tools, "a tool of the cell");
  } else {
    const std::string rel = e.Enum("relation", {"bigger", "smaller"});
    t.relation = rel == "bigger" ? ToolRelation::kBigger : ToolRelation::kSmaller;
  }
  return t;
}

GripDirection ParseGripDirection(JsonReader& e, std::string_view key) {
  const std::string d = e.Enum(key, {"increase", "decrease", "any"});
  return d == "increase"   ? GripDirection::kIncrease
         : d == "decrease" ? GripDirection::kDecrease
                           : GripDirection::kAny;
}

double PositiveNumber(JsonReader& r, std::string_view key, bool allow_zero) {
  const double v = r.Number(key);
  if (!(allow_zero ? v >= 0 : v > 0)) {
    r.Fail(key, allow_zero ? "a non-negative number" : "a positive number", DescribeJson(v));
  }
  return v;
}

GripExpectation ParseGrip(JsonReader& e) {
  GripExpectation g;
  g.width = ParseGripDirection(e, "width");
  g.force = ParseGripDirection(e, "force");
  if (g.width == GripDirection::kAny && g.force == GripDirection::kAny) {
    e.Fail("force", "a direction for the width or the force (both are \"any\")", "\"any\"");
  }
  g.size = e.Enum("size", {"slight", "large"}) == "slight" ? GripSize::kSlight : GripSize::kLarge;
  JsonReader q = e.Object("requirement");
  GripRequirement& r = g.requirement;
  r.kind = q.Enum("kind", {"firm", "light"}) == "firm" ? GripRequirement::Kind::kFirm
                                                       : GripRequirement::Kind::kLight;
  if (r.kind == GripRequirement::Kind::kFirm) {
    r.max_slip_mm = PositiveNumber(q, "max_slip_mm", false);
    r.push_n = PositiveNumber(q, "push_n", true);
    r.twist_nm = PositiveNumber(q, "twist_nm", true);
  } else {
    r.force_cap_n = PositiveNumber(q, "force_cap_n", false);
    r.slide_force_n = PositiveNumber(q, "slide_force_n", false);
  }
  r.duration_s = PositiveNumber(q, "duration_s", false);
  q.Finish();
  return g;
}

GripSetting ParseGripSetting(JsonReader s) {
  GripSetting g;
  g.width_mm = PositiveNumber(s, "width_mm", false);
  g.force_n = PositiveNumber(s, "force_n", false);
  s.Finish();
  return g;
}

std::array<double, 4> RgbaAt(JsonReader& r, std::string_view key) {
  const std::vector<double> v = r.Numbers(key);
  if (v.size() != 4)
    r.Fail(key, "an array of 4 numbers (RGBA)", "an array of " + std::to_string(v.size()));
  for (std::size_t i = 0; i < 4; ++i) {
    if (!(v[i] >= 0 && v[i] <= 1)) {
      r.Fail(std::string(key) + "[" + std::to_string(i) + "]", "a number in [0, 1]",
             DescribeJson(v[i]));
    }
  }
  return {v[0], v[1], v[2], v[3]};
}

// a number in [lo, hi], or `fallback` when absent
double NumberIn(JsonReader& r, std::string_view key, double lo, double hi, double fallback) {
  const double v = r.Number(key, fallback);
  if (!(v >= lo && v <= hi)) {
    r.Fail(key, "a number in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]",
           DescribeJson(v));
  }
  return v;
}

// the visual keys of a perturbations object: lighting, occlusion, camera, contrast
void ReadVisual(JsonReader& p, Perturbations* out) {
  VisualFactors& v = out->visual;
  if (p.Has("lighting") && p.Raw("lighting").is_object()) {
    JsonReader l = p.Object("lighting");
    out->lighting = l.Number("intensity", 1.0);
    if (!(out->lighting > 0.0)) {
      l.Fail("intensity", "a positive light scale", DescribeJson(out->lighting));
    }
    v.light_azimuth_deg = NumberIn(l, "azimuth_deg", -180, 180, 0);
    v.light_elevation_deg = NumberIn(l, "elevation_deg", -90, 90, 0);
    if (l.Has("temperature_k"))
      v.light_temperature_k = NumberIn(l, "temperature_k", 1000, 40000, 0);
    l.Finish();
  } else {
    out->lighting = p.Number("lighting", 1.0);
    if (!(out->lighting > 0.0)) {
      p.Fail("lighting", "a positive light scale", DescribeJson(out->lighting));
    }
  }
  if (p.Has("occlusion")) {
    JsonReader o = p.Object("occlusion");
    const double f = o.Number("fraction");
    if (!(f > 0 && f < 1)) o.Fail("fraction", "a number in (0, 1)", DescribeJson(f));
    v.occlusion = f;
    o.Finish();
  }
  if (p.Has("camera")) {
    JsonReader c = p.Object("camera");
    if (c.Has("offset_m")) v.camera_offset_m = Vec3At(c, "offset_m", false);
    if (c.Has("rotation_deg")) v.camera_rotation_deg = Vec3At(c, "rotation_deg", false);
    for (int k = 0; k < 3; ++k) {
      if (std::abs(v.camera_offset_m[k]) > 0.5) {
        c.Fail("offset_m[" + std::to_string(k) + "]", "an offset within 0.5 m",
               DescribeJson(v.camera_offset_m[k]));
      }
      if (std::abs(v.camera_rotation_deg[k]) > 45) {
        c.Fail("rotation_deg[" + std::to_string(k) + "]", "an angle within 45 degrees",
               DescribeJson(v.camera_rotation_deg[k]));
      }
    }
    c.Finish();
  }
  if (p.Has("contrast")) {
    JsonReader c = p.Object("contrast");
    if (c.Has("tool_stand_rgba")) v.tool_stand_rgba = RgbaAt(c, "tool_stand_rgba");
    if (c.Has("background_rgba")) v.background_rgba = RgbaAt(c, "background_rgba");
    c.Finish();
  }
}

// the lighting, visual factors, occluders and injected faults of a scenario whose steps are
// parsed
void ParsePerturbations(JsonReader p, const ScenarioVocabulary& vocabulary, Scenario* s) {
  ReadVisual(p, &s->perturbations);
  if (p.Has("occluders")) {
    for (JsonReader& o : p.Objects("occluders")) {
      Occluder occ;
      occ.name = o.String("name");
      occ.pos = Vec3At(o, "pos", false);
      occ.half_size = Vec3At(o, "half_size", true);
      o.Finish();
      s->perturbations.occluders.push_back(occ);
    }
  }
  if (p.Has("faults")) {
    for (JsonReader& f : p.Objects("faults")) {
      Fault fault;
      const std::int64_t step = f.Int("step");
      if (step < 0 || step >= s->JudgedSteps()) {
        f.Fail("step", "a step index in [0, " + std::to_string(s->JudgedSteps()) + ")",
               std::to_string(step));
      }
      fault.step = static_cast<int>(step);
      const std::int64_t attempt = f.Int("attempt", 0);
      if (attempt < 0) f.Fail("attempt", "a non-negative attempt index", std::to_string(attempt));
      fault.attempt = static_cast<int>(attempt);
      const std::optional<FaultKind> kind =
          ParseFaultKind(NameIn(f, "kind", vocabulary.fault_kinds, "a fault kind"));
      RB_CHECK(kind.has_value());  // the vocabulary names faults of common/fault_kind.h
      fault.kind = *kind;
      f.Finish();
      s->perturbations.faults.push_back(fault);
    }
  }
  p.Finish();
}

}  // namespace

constexpr auto kArmNames =
    std::to_array<EnumName<Arm>>({{Arm::kLeft, "left"}, {Arm::kRight, "right"}});
static_assert(CoversEnum(kArmNames));
constexpr auto kToolRelationNames = std::to_array<EnumName<ToolRelation>>(
    {{ToolRelation::kBigger, "bigger"}, {ToolRelation::kSmaller, "smaller"}});
static_assert(CoversEnum(kToolRelationNames));

constexpr auto kForgedInputNames = std::to_array<EnumName<ForgedInput>>({
    {ForgedInput::kOppositeSelection, "opposite_selection"},
    {ForgedInput::kTooSmallSelection, "too_small_selection"},
    {ForgedInput::kWrongTool, "wrong_tool"},
    {ForgedInput::kNoExecution, "no_execution"},
    {ForgedInput::kOppositeExecution, "opposite_execution"},
});
static_assert(CoversEnum(kForgedInputNames));

const char* ArmName(Arm a) { return NameOf(kArmNames, a); }

bool VisualFactors::Nominal() const { return *this == VisualFactors{}; }

nlohmann::json VisualFactorsJson(const Perturbations& p) {
  const VisualFactors& v = p.visual;
  const VisualFactors nominal;
  nlohmann::json j = nlohmann::json::object();
  nlohmann::json light = nlohmann::json::object();
  if (p.lighting != 1.0) light["intensity"] = p.lighting;
  if (v.light_azimuth_deg != 0) light["azimuth_deg"] = v.light_azimuth_deg;
  if (v.light_elevation_deg != 0) light["elevation_deg"] = v.light_elevation_deg;
  if (v.light_temperature_k != 0) light["temperature_k"] = v.light_temperature_k;
  if (!light.empty()) j["lighting"] = light;
  if (v.occlusion) j["occlusion"] = {{"fraction", *v.occlusion}};
  nlohmann::json camera = nlohmann::json::object();
  if (v.camera_offset_m != nominal.camera_offset_m) camera["offset_m"] = v.camera_offset_m;
  if (v.camera_rotation_deg != nominal.camera_rotation_deg) {
    camera["rotation_deg"] = v.camera_rotation_deg;
  }
  if (!camera.empty()) j["camera"] = camera;
  nlohmann::json contrast = nlohmann::json::object();
  if (v.tool_stand_rgba) contrast["tool_stand_rgba"] = *v.tool_stand_rgba;
  if (v.background_rgba) contrast["background_rgba"] = *v.background_rgba;
  if (!contrast.empty()) j["contrast"] = contrast;
  return j;
}

Perturbations ParseVisualPerturbations(const nlohmann::json& j, const std::string& origin,
                                       const std::string& path) {
  JsonReader r(j, origin, path);
  Perturbations p;
  ReadVisual(r, &p);
  r.Finish();
  return p;
}

Scenario WithVisualVariant(const Scenario& base, const std::string& name,
                           const Perturbations& visual, const std::string& origin) {
  if (!base.perturbations.visual.Nominal() || base.perturbations.lighting != 1.0) {
    throw InputError(origin + ": visual variant \"" + name + "\": scenario " + Quoted(base.id) +
                     " (" + base.file + ") sets visual factors of its own");
  }
  Scenario s = base;
  s.id = base.id + "@" + name;
  s.variant = name;
  s.perturbations.lighting = visual.lighting;
  s.perturbations.visual = visual.visual;
  return s;
}

const char* ForgedInputName(ForgedInput f) { return NameOf(kForgedInputNames, f); }
std::optional<ForgedInput> ParseForgedInput(std::string_view s) {
  return ParseName(kForgedInputNames, s);
}

const char* ToolRelationName(ToolRelation r) { return NameOf(kToolRelationNames, r); }

constexpr auto kGripDirectionNames =
    std::to_array<EnumName<GripDirection>>({{GripDirection::kIncrease, "increase"},
                                            {GripDirection::kDecrease, "decrease"},
                                            {GripDirection::kAny, "any"}});
static_assert(CoversEnum(kGripDirectionNames));
constexpr auto kGripSizeNames =
    std::to_array<EnumName<GripSize>>({{GripSize::kSlight, "slight"}, {GripSize::kLarge, "large"}});
static_assert(CoversEnum(kGripSizeNames));
constexpr auto kGripKindNames = std::to_array<EnumName<GripRequirement::Kind>>(
    {{GripRequirement::Kind::kFirm, "firm"}, {GripRequirement::Kind::kLight, "light"}});
static_assert(CoversEnum(kGripKindNames));

const char* GripDirectionName(GripDirection d) { return NameOf(kGripDirectionNames, d); }
const char* GripSizeName(GripSize s) { return NameOf(kGripSizeNames, s); }
const char* GripRequirementKindName(GripRequirement::Kind k) { return NameOf(kGripKindNames, k); }

std::vector<std::string> Scenario::Instructions() const {
  std::vector<std::string> out;
  for (const ScenarioStep& s : steps) out.push_back(s.instruction);
  return out;
}

int Scenario::JudgedSteps() const {
  int n = 0;
  for (const ScenarioStep& s : steps) n += s.task_done ? 0 : 1;
  return n;
}

const ScenarioVocabulary& DefaultVocabulary() {
  static const ScenarioVocabulary v{
      {"driver_2", "driver_2_5", "driver_3", "driver_4", "driver_5", "driver_6"},
      {},
      {"grasp_slip", "missed_pick", "blocked_motion", "wrong_candidate"},
      {0, 1},
      {"extrusion_300 lying along x_I (left/right)", "extrusion_200 standing along y_I (up/down)"}};
  return v;
}

Scenario ParseScenario(const nlohmann::json& j, const std::string& origin,
                       const ScenarioVocabulary& vocabulary) {
  JsonReader r(j, origin);
  Scenario s;
  s.file = origin;

  const std::string schema = r.String("schema");
  if (schema != kScenarioSchema) r.Fail("schema", Quoted(kScenarioSchema), Quoted(schema));
  s.id = r.String("id");
  const bool id_ok = !s.id.empty() && std::all_of(s.id.begin(), s.id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
  if (!id_ok) r.Fail("id", "a non-empty name of [a-z0-9_-]", Quoted(s.id));
  s.description = r.String("description", "");
  const std::string task = r.Enum("task", {"fixation", "tools", "grip"});
  s.task = task == "fixation" ? TaskKind::kFixation
           : task == "tools"  ? TaskKind::kTools
                              : TaskKind::kGrip;
  if (s.task == TaskKind::kGrip) {
    s.grip_start = ParseGripSetting(r.Object("grip_start"));
  } else if (r.Has("grip_start")) {
    r.Fail("grip_start", "no grip_start outside a grip scenario", "one");
  }
  s.start_keyframe = r.String("start_keyframe");
  if (s.start_keyframe.empty()) r.Fail("start_keyframe", "a keyframe name", "\"\"");
  if (!vocabulary.keyframes.empty() && !Contains(vocabulary.keyframes, s.start_keyframe)) {
    r.Fail("start_keyframe", "a keyframe of the cell, " + OneOf(vocabulary.keyframes),
           Quoted(s.start_keyframe));
  }
  s.arm = r.Enum("arm", {"left", "right"}) == "left" ? Arm::kLeft : Arm::kRight;
  const std::int64_t seed = r.Int("seed");
  if (seed < 0) r.Fail("seed", "a non-negative integer", std::to_string(seed));
  s.seed = static_cast<std::uint64_t>(seed);

  // steps
  std::vector<JsonReader> steps = r.Objects("steps");
  if (steps.empty()) r.Fail("steps", "at least one step", "an empty array");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    JsonReader& st = steps[i];
    ScenarioStep step;
    step.instruction = st.String("instruction");
    if (step.instruction.empty()) st.Fail("instruction", "a non-empty instruction", "\"\"");
    step.task_done = IsTaskDone(step.instruction);
    if (!s.steps.empty() && s.steps.back().task_done) {
      st.Fail("", "no step after \"Task Done\" (it would never run)", "a step");
    }
    if (step.task_done) {
      if (st.Has("expect")) st.Fail("expect", "no expectation on a \"Task Done\" step", "one");
    } else {
      JsonReader e = st.Object("expect");
      if (s.task == TaskKind::kFixation) {
        step.displacement = ParseDisplacement(e);
        // the grip slides only along the held piece: another axis has no travel at all
        const int arm = static_cast<int>(s.arm);
        const int want = vocabulary.fixation_axis[arm];
        if (want >= 0 && step.displacement->axis != want) {
          const std::string held = vocabulary.held_piece[arm].empty()
                                       ? std::string()
                                       : " (it holds " + vocabulary.held_piece[arm] + ")";
          e.Fail("axis",
                 Quoted(std::string(1, static_cast<char>('x' + want))) + " for the " +
                     ArmName(s.arm) + " arm" + held,
                 Quoted(std::string(1, static_cast<char>('x' + step.displacement->axis))));
        }
      } else if (s.task == TaskKind::kGrip) {
        step.grip = ParseGrip(e);
      } else {
        step.tool = ParseTool(e, vocabulary);
        if (step.tool->relation && s.steps.empty()) {
          e.Fail("relation", "a named \"tool\" on the first step (no tool is held yet)",
                 Quoted(ToolRelationName(*step.tool->relation)));
        }
      }
      e.Finish();
    }
    st.Finish();
    s.steps.push_back(std::move(step));
  }
  if (s.JudgedSteps() == 0) r.Fail("steps", "at least one step before \"Task Done\"", "none");

  // perturbations
  if (r.Has("perturbations")) ParsePerturbations(r.Object("perturbations"), vocabulary, &s);

  // adversarial
  if (r.Has("adversarial")) {
    JsonReader a = r.Object("adversarial");
    Adversarial adv;
    const std::string check = a.Enum("check", {"internal", "external"});
    adv.check = check == "internal" ? Adversarial::Check::kInternal : Adversarial::Check::kExternal;
    std::vector<std::string> injects;
    if (s.task == TaskKind::kGrip) {
      r.Fail("adversarial", "no adversarial case for a grip scenario", "one");
    }
    if (adv.check == Adversarial::Check::kInternal) {
      injects = s.task == TaskKind::kFixation
                    ? std::vector<std::string>{"opposite_selection", "too_small_selection"}
                    : std::vector<std::string>{"wrong_tool"};
    } else {
      injects = s.task == TaskKind::kFixation
                    ? std::vector<std::string>{"no_execution", "opposite_execution"}
                    : std::vector<std::string>{"no_execution", "wrong_tool"};
    }
    const std::optional<ForgedInput> inject = ParseForgedInput(
        NameIn(a, "inject", injects,
               (std::string("an injection for a ") + check + " " + TaskKindName(s.task) + " case")
                   .c_str()));
    RB_CHECK(inject.has_value());  // every name above is in the table
    adv.inject = *inject;
    a.Finish();
    if (s.JudgedSteps() != 1) {
      r.Fail("steps", "exactly one judged step in an adversarial case",
             std::to_string(s.JudgedSteps()) + " steps");
    }
    s.adversarial = adv;
  }
  r.Finish();
  return s;
}

Scenario LoadScenario(const std::filesystem::path& file, const ScenarioVocabulary& vocabulary) {
  return ParseScenario(ReadJsonFile(file), file.string(), vocabulary);
}

std::vector<Scenario> LoadScenarios(const std::filesystem::path& file_or_folder,
                                    const ScenarioVocabulary& vocabulary) {
  namespace fs = std::filesystem;
  // a path the file system cannot resolve (a symlink loop, no permission) is bad input
  auto fail = [&](const fs::path& p, const std::error_code& ec) {
    throw InputError(p.string() + ": cannot read the scenario path: " + ec.message());
  };
  std::error_code ec;
  std::vector<fs::path> files;
  const fs::file_status status = fs::status(file_or_folder, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) fail(file_or_folder, ec);
  if (fs::is_directory(status)) {
    fs::recursive_directory_iterator it(file_or_folder, ec), end;
    if (ec) fail(file_or_folder, ec);
    for (; it != end; it.increment(ec)) {
      if (ec) fail(file_or_folder, ec);
      if (it->path().extension() != ".json") continue;
      const bool regular = it->is_regular_file(ec);
      if (ec) fail(it->path(), ec);
      if (regular) files.push_back(it->path());
    }
    if (ec) fail(file_or_folder, ec);
    std::sort(files.begin(), files.end());
    if (files.empty()) {
      throw InputError(file_or_folder.string() + ": expected scenario files (*.json), found none");
    }
  } else if (fs::is_regular_file(status)) {
    files.push_back(file_or_folder);
  } else {
    throw InputError(file_or_folder.string() +
                     ": expected a scenario file or folder, found nothing at that path");
  }
  std::vector<Scenario> out;
  std::map<std::string, std::string> seen;
  for (const fs::path& f : files) {
    Scenario s = LoadScenario(f, vocabulary);
    auto [it, inserted] = seen.emplace(s.id, s.file);
    if (!inserted) {
      throw InputError::At(s.file, "$.id", "an id unique in the scenario set",
                           Quoted(s.id) + " (also in " + it->second + ")");
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace replanbench::loop
