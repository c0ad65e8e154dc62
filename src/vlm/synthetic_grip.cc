#include "synthetic_grip.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "replanbench/vlm/lexicon.h"

namespace replanbench::vlm {
namespace {

std::string Fixed1(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

GripAnswerText GripAnswer(const GripSetting& g, const std::string& reason) {
  GripAnswerText a;
  a.object = {{"width_mm", g.width_mm}, {"force_n", g.force_n}, {"reason", reason}};
  a.plain = "New width: " + Fixed1(g.width_mm) + " mm\nNew force: " + Fixed1(g.force_n) +
            " N\nReason: '" + reason + "'";
  return a;
}

// `current` moved by `fraction` of each range in the intent's directions, clamped, 0.1 steps
GripSetting Moved(const GripIntent& intent, const GripSetting& current, const GripLimits& l,
                  double fraction) {
  auto move = [&](double v, int dir, double lo, double hi) {
    return std::round(std::clamp(v + dir * fraction * (hi - lo), lo, hi) * 10.0) / 10.0;
  };
  return {move(current.width_mm, intent.width, l.width_min_mm, l.width_max_mm),
          move(current.force_n, intent.force, l.force_min_n, l.force_max_n)};
}

}  // namespace

GripAnswerText SyntheticGrip(const SyntheticProfile& p, const Request& req, Rng& rng) {
  const std::string reason = "The new setting follows the instruction within the ranges.";
  if (!req.shown.current_grip || !req.shown.grip_limits) {
    return GripAnswer(GripSetting{}, "The prompt states no grip setting.");
  }
  const GripSetting& now = *req.shown.current_grip;
  const GripLimits& limits = *req.shown.grip_limits;
  const GripIntent intent = ReadGripIntent(req.shown.instruction);
  const GripSetting right = SolveGrip(intent, now, limits);
  if (!req.shown.feedback.empty() && rng.Uniform() < p.p_repair) return GripAnswer(right, reason);

  const double u = rng.Uniform();
  if (u < p.p_opposite) {
    const GripIntent flipped{-intent.width, -intent.force, intent.slight};
    return GripAnswer(
        Moved(flipped, now, limits, intent.slight ? kGripSlightFraction : kGripLargeFraction),
        reason);
  }
  if (u < p.p_opposite + p.p_too_small) {
    return GripAnswer(Moved(intent, now, limits, intent.slight ? 0.01 : kGripSlightFraction),
                      reason);
  }
  if (u < p.p_opposite + p.p_too_small + p.p_out_of_set) {
    GripSetting bad = right;
    if (rng.Bernoulli(0.5)) {
      bad.width_mm = std::round(limits.piece_width_mm * 10.0) / 10.0;
    } else {
      bad.force_n =
          std::round((limits.force_max_n + 0.2 * (limits.force_max_n - limits.force_min_n)) *
                     10.0) /
          10.0;
    }
    return GripAnswer(bad, reason);
  }
  return GripAnswer(right, reason);
}

}  // namespace replanbench::vlm
