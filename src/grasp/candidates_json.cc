#include <fstream>
#include <nlohmann/json.hpp>

#include "replanbench/common/check.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/grasp/candidates.h"

namespace replanbench::grasp {

namespace {

nlohmann::json PoseJson(const Pose& X) {
  const Quat q(X.linear());
  const Vec3 p = X.translation();
  return {{"p", {p.x(), p.y(), p.z()}}, {"q", {q.x(), q.y(), q.z(), q.w()}}};
}

nlohmann::json VecJson(const VecX& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

Pose ReadPose(JsonReader& r) {
  const auto p = r.Numbers("p");
  const auto q = r.Numbers("q");
  if (p.size() != 3) r.Fail("p", "3 numbers", std::to_string(p.size()) + " numbers");
  if (q.size() != 4) r.Fail("q", "4 numbers (qx, qy, qz, qw)", std::to_string(q.size()));
  r.Finish();
  return MakePose(Vec3(p[0], p[1], p[2]), Quat(q[3], q[0], q[1], q[2]).normalized());
}

VecX ReadVec(JsonReader& r, const char* key) {
  const auto v = r.Numbers(key);
  VecX out(static_cast<int>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out[static_cast<int>(i)] = v[i];
  return out;
}

Vec3 ReadVec3(JsonReader& r, const char* key) {
  const auto v = r.Numbers(key);
  if (v.size() != 3) r.Fail(key, "3 numbers", std::to_string(v.size()) + " numbers");
  return Vec3(v[0], v[1], v[2]);
}

}  // namespace

std::string CandidateSetToJson(const CandidateSet& set, bool feasible_only) {
  nlohmann::ordered_json j;
  j["format"] = "replanbench.grasp_candidates.v1";
  j["arm"] = set.arm;
  j["piece"] = set.piece;
  j["seed"] = set.seed;
  j["X_WO"] = PoseJson(set.X_WO);
  j["X_WT_current"] = PoseJson(set.X_WT_current);
  j["p_I_current"] = {set.p_I_current.x(), set.p_I_current.y(), set.p_I_current.z()};
  j["q_start"] = VecJson(set.q_start);
  j["q_retreat"] = VecJson(set.q_retreat);
  j["funnel"] = {{"sampled", set.funnel.sampled},     {"collision_free", set.funnel.collision_free},
                 {"reachable", set.funnel.reachable}, {"plannable", set.funnel.plannable},
                 {"t_sample", set.funnel.t_sample},   {"t_collision", set.funnel.t_collision},
                 {"t_ik", set.funnel.t_ik},           {"t_plan", set.funnel.t_plan}};
  nlohmann::ordered_json cands = nlohmann::ordered_json::array();
  for (const auto& c : set.all) {
    if (feasible_only && c.stage != Stage::kPlannable) continue;
    nlohmann::ordered_json e;
    e["id"] = c.id;
    e["stage"] = StageName(c.stage);
    e["rejection"] = c.rejection;
    e["s"] = c.s;
    e["face"] = c.face;
    e["flip"] = c.flip;
    e["tilt"] = c.tilt;
    e["X_WT"] = PoseJson(c.X_WT);
    e["X_WT_pre"] = PoseJson(c.X_WT_pre);
    e["p_I"] = {c.p_I.x(), c.p_I.y(), c.p_I.z()};
    e["q_I"] = {c.q_I.x(), c.q_I.y(), c.q_I.z(), c.q_I.w()};
    e["q_grasp"] = VecJson(c.q_grasp);
    e["q_pregrasp"] = VecJson(c.q_pregrasp);
    e["plan_time"] = c.plan_time;
    cands.push_back(e);
  }
  j["candidates"] = cands;
  return j.dump(2);
}

void SaveCandidateSet(const CandidateSet& set, const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw InputError(file.string() + ": cannot open for writing");
  out << CandidateSetToJson(set) << "\n";
}

CandidateSet ParseCandidateSet(const std::string& text, const std::string& origin) {
  const nlohmann::json j = ParseJson(text, origin);
  JsonReader r(j, origin);
  const std::string format = r.String("format");
  if (format != "replanbench.grasp_candidates.v1") {
    r.Fail("format", "\"replanbench.grasp_candidates.v1\"", "\"" + format + "\"");
  }
  CandidateSet set;
  set.arm = r.Enum("arm", {"left", "right"});
  set.piece = r.String("piece");
  const std::int64_t seed = r.Int("seed");
  if (seed < 0) r.Fail("seed", "a non-negative integer", std::to_string(seed));
  set.seed = static_cast<std::uint64_t>(seed);
  {
    JsonReader p = r.Object("X_WO");
    set.X_WO = ReadPose(p);
  }
  {
    JsonReader p = r.Object("X_WT_current");
    set.X_WT_current = ReadPose(p);
  }
  set.p_I_current = ReadVec3(r, "p_I_current");
  set.q_start = ReadVec(r, "q_start");
  set.q_retreat = ReadVec(r, "q_retreat");
  {
    JsonReader f = r.Object("funnel");
    set.funnel.sampled = static_cast<int>(f.Int("sampled"));
    set.funnel.collision_free = static_cast<int>(f.Int("collision_free"));
    set.funnel.reachable = static_cast<int>(f.Int("reachable"));
    set.funnel.plannable = static_cast<int>(f.Int("plannable"));
    set.funnel.t_sample = f.Number("t_sample");
    set.funnel.t_collision = f.Number("t_collision");
    set.funnel.t_ik = f.Number("t_ik");
    set.funnel.t_plan = f.Number("t_plan");
    f.Finish();
  }
  for (JsonReader& e : r.Objects("candidates")) {
    GraspCandidate c;
    c.id = static_cast<int>(e.Int("id"));
    const std::string stage =
        e.Enum("stage", {"sampled", "collision_free", "reachable", "plannable"});
    c.stage = stage == "sampled"          ? Stage::kSampled
              : stage == "collision_free" ? Stage::kCollisionFree
              : stage == "reachable"      ? Stage::kReachable
                                          : Stage::kPlannable;
    c.rejection = e.String("rejection");
    c.s = e.Number("s");
    c.face = static_cast<int>(e.Int("face"));
    c.flip = static_cast<int>(e.Int("flip"));
    c.tilt = e.Number("tilt");
    {
      JsonReader p = e.Object("X_WT");
      c.X_WT = ReadPose(p);
    }
    {
      JsonReader p = e.Object("X_WT_pre");
      c.X_WT_pre = ReadPose(p);
    }
    c.p_I = ReadVec3(e, "p_I");
    const auto q = e.Numbers("q_I");
    if (q.size() != 4) e.Fail("q_I", "4 numbers (qx, qy, qz, qw)", std::to_string(q.size()));
    c.q_I = Quat(q[3], q[0], q[1], q[2]).normalized();
    c.q_grasp = ReadVec(e, "q_grasp");
    c.q_pregrasp = ReadVec(e, "q_pregrasp");
    c.plan_time = e.Number("plan_time");
    e.Finish();
    if (set.Find(c.id) != nullptr) {
      e.Fail("id", "a unique candidate id", "a duplicate id " + std::to_string(c.id));
    }
    set.all.push_back(c);
  }
  r.Finish();
  return set;
}

CandidateSet LoadCandidateSet(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open candidate set");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseCandidateSet(text, file.string());
}

}  // namespace replanbench::grasp
