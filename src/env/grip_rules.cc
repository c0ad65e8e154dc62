#include "replanbench/env/grip_rules.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace replanbench::env {
namespace {

constexpr double kEps = 1e-9;

// one parameter's verdicts: the direction and the size of its change (fraction of its range)
void JudgeParameter(loop::GripDirection dir, loop::GripSize size, double fraction,
                    GripChange* out) {
  if (dir == loop::GripDirection::kAny) return;
  const int want = dir == loop::GripDirection::kIncrease ? 1 : -1;
  const double moved = fraction * want;
  if (!(moved > kEps)) {
    out->direction_ok = false;
    return;
  }
  const bool fits = size == loop::GripSize::kSlight
                        ? moved >= kGripSlightMin - kEps && moved <= kGripSlightMax + kEps
                        : moved >= kGripLargeMin - kEps;
  if (!fits) out->size_ok = false;
}

}  // namespace

GripChange JudgeGripChange(const GripSetting& from, const GripSetting& to,
                           const loop::GripExpectation& e, const GripLimits& limits) {
  GripChange c;
  c.direction_ok = c.size_ok = true;
  const double width_range = std::max(limits.width_max_mm - limits.width_min_mm, kEps);
  const double force_range = std::max(limits.force_max_n - limits.force_min_n, kEps);
  c.width_fraction = (to.width_mm - from.width_mm) / width_range;
  c.force_fraction = (to.force_n - from.force_n) / force_range;
  JudgeParameter(e.width, e.size, c.width_fraction, &c);
  JudgeParameter(e.force, e.size, c.force_fraction, &c);
  if (!c.direction_ok) c.size_ok = false;
  return c;
}

loop::JudgeResult JudgeGripSelection(const loop::Selection& selection, const GripSetting& current,
                                     const loop::GripExpectation& expectation,
                                     const GripLimits& limits) {
  loop::JudgeResult r;
  const std::optional<GripSetting> s = selection.parsed && selection.ids.size() == 1
                                           ? ParseGripId(selection.ids.front())
                                           : std::nullopt;
  if (!s) {
    r.detail = nlohmann::json{{"error", "not one grip setting"}}.dump();
    return r;
  }
  const std::string range = CheckGripSetting(*s, limits);
  if (!range.empty()) {
    r.detail = nlohmann::json{{"error", range}}.dump();
    return r;
  }
  const GripChange c = JudgeGripChange(current, *s, expectation, limits);
  r.ok = c.ok();
  r.measure = r.ok ? 1 : 0;
  r.detail = nlohmann::json{{"width_mm", s->width_mm},
                            {"force_n", s->force_n},
                            {"direction_ok", c.direction_ok},
                            {"size_ok", c.size_ok},
                            {"width_fraction", c.width_fraction},
                            {"force_fraction", c.force_fraction}}
                 .dump();
  return r;
}

bool MeetsGripRequirement(const GripMeasurement& m, const loop::GripRequirement& q,
                          std::string* why) {
  std::string failed;
  if (!m.held) {
    failed = "the piece was not held";
  } else if (q.kind == loop::GripRequirement::Kind::kFirm && m.slip_mm > q.max_slip_mm + kEps) {
    failed = "slip above the allowed distance";
  } else if (q.kind == loop::GripRequirement::Kind::kLight &&
             m.peak_force_n > q.force_cap_n + kEps) {
    failed = "pad force above the cap";
  }
  if (why) *why = failed;
  return failed.empty();
}

loop::TransitionJudgement JudgeGripTransition(const GripSetting& from, const GripSetting& to,
                                              const std::optional<GripMeasurement>& measured,
                                              const loop::GripExpectation& e,
                                              const GripLimits& limits) {
  loop::TransitionJudgement j;
  const GripChange c = JudgeGripChange(from, to, e, limits);
  std::string why = "the grip was not played";
  const bool requirement_ok = measured && MeetsGripRequirement(*measured, e.requirement, &why);
  j.ok = c.ok() && requirement_ok;
  nlohmann::json d = {{"width_mm", to.width_mm},
                      {"force_n", to.force_n},
                      {"direction_ok", c.direction_ok},
                      {"size_ok", c.size_ok},
                      {"requirement", loop::GripRequirementKindName(e.requirement.kind)},
                      {"requirement_ok", requirement_ok}};
  if (!requirement_ok) d["requirement_failed"] = why;
  if (measured) {
    j.measure = e.requirement.kind == loop::GripRequirement::Kind::kFirm ? measured->slip_mm
                                                                         : measured->peak_force_n;
    d["slip_mm"] = measured->slip_mm;
    d["peak_force_n"] = measured->peak_force_n;
    d["held"] = measured->held;
  }
  j.detail_json = d.dump();
  return j;
}

GripLimits StandInGripLimits() { return GripLimits{45.0, 140.0, 10.0, 100.0, 40.0}; }

GripMeasurement StandInGrip(const GripSetting& setting, const loop::GripRequirement& q) {
  GripMeasurement m;
  const bool firm = q.kind == loop::GripRequirement::Kind::kFirm;
  m.push_n = firm ? q.push_n : 0.0;
  m.twist_nm = firm ? q.twist_nm : 0.0;
  m.duration_s = q.duration_s;
  m.peak_force_n = setting.force_n;
  const double capacity = 2.0 * kStandInPadFriction * setting.force_n;
  const double load = m.push_n + m.twist_nm / kStandInTwistLever;
  const double excess = std::max(0.0, load - capacity);
  m.slip_mm = std::min(kStandInPadLength, kStandInSlipRate * excess * q.duration_s);
  const bool carries_weight = capacity >= kStandInPieceMass * 9.81;
  if (!carries_weight) m.slip_mm = kStandInPadLength;
  m.held = m.slip_mm < kStandInPadLength;
  return m;
}

}  // namespace replanbench::env
