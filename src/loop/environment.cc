#include "replanbench/loop/environment.h"

#include <cmath>

namespace replanbench::loop {

CandidateFact MakeCandidateFact(std::string id, double p_axis, double start_axis, int sign,
                                double travel_range, double min_fraction) {
  CandidateFact f;
  f.id = std::move(id);
  f.displacement_m = (p_axis - start_axis) * sign;
  f.travel_fraction = std::abs(f.displacement_m) / travel_range;
  f.valid = f.displacement_m > 0 && f.travel_fraction >= min_fraction;
  return f;
}

JudgeResult JudgeFixationSelection(const Selection& selection,
                                   const std::vector<CandidateFact>& facts) {
  JudgeResult r;
  int valid = 0;
  for (const std::string& id : selection.ids) {
    for (const CandidateFact& f : facts) valid += (f.id == id && f.valid) ? 1 : 0;
  }
  r.ok = selection.ids.size() == 3 && valid == 3;
  r.measure = valid;
  r.detail = std::to_string(valid) + " of " + std::to_string(selection.ids.size()) + " valid";
  return r;
}

}  // namespace replanbench::loop
