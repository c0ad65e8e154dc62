#include "replanbench/vlm/synthetic.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>

#include "replanbench/common/enum_names.h"
#include "replanbench/common/error.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"
#include "replanbench/common/rng.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

double Probability(JsonReader& r, const char* key) {
  const double p = r.Number(key);
  if (!(p >= 0.0 && p <= 1.0)) r.Fail(key, "a probability in [0, 1]", std::to_string(p));
  return p;
}

// an optional probability (keys added after the first profiles)
double Probability(JsonReader& r, const char* key, double fallback) {
  return r.Has(key) ? Probability(r, key) : fallback;
}

double Positive(JsonReader& r, const char* key, double fallback) {
  const double v = r.Number(key, fallback);
  if (!(v > 0.0)) r.Fail(key, "a positive number", std::to_string(v));
  return v;
}

void SkipComment(JsonReader& r) {
  if (r.Has("$comment")) r.Raw("$comment");
}

void CheckSum(JsonReader& r, const char* what, double sum) {
  if (sum > 1.0 + 1e-12) {
    r.Fail("", std::string("exclusive rates (") + what + ") summing to at most 1",
           "a sum of " + std::to_string(sum));
  }
}

SyntheticProfile ReadProfile(JsonReader& r, const std::string& name) {
  SyntheticProfile p;
  p.name = name;
  SkipComment(r);
  p.model_id = r.String("model_id", "synthetic/" + name);
  {
    JsonReader s = r.Object("selection");
    SkipComment(s);
    p.p_opposite = Probability(s, "p_opposite");
    p.p_too_small = Probability(s, "p_too_small");
    p.p_out_of_set = Probability(s, "p_out_of_set");
    p.p_fallback_invalid = Probability(s, "p_fallback_invalid");
    p.magnitude_scale = Positive(s, "magnitude_scale", p.magnitude_scale);
    CheckSum(s, "p_opposite + p_too_small + p_out_of_set",
             p.p_opposite + p.p_too_small + p.p_out_of_set);
    s.Finish();
  }
  if (r.Has("memory")) {
    JsonReader m = r.Object("memory");
    SkipComment(m);
    p.p_repropose = Probability(m, "p_repropose");
    p.p_repair = Probability(m, "p_repair");
    m.Finish();
  }
  {
    JsonReader t = r.Object("tools");
    SkipComment(t);
    p.p_wrong_tool = Probability(t, "p_wrong_tool");
    p.p_tool_out_of_set = Probability(t, "p_out_of_set");
    p.p_comparative_reversed = Probability(t, "p_comparative_reversed", 0.0);
    p.p_comparative_overshoot = Probability(t, "p_comparative_overshoot", 0.0);
    CheckSum(t, "p_wrong_tool + p_out_of_set", p.p_wrong_tool + p.p_tool_out_of_set);
    CheckSum(t, "p_comparative_reversed + p_comparative_overshoot + p_out_of_set",
             p.p_comparative_reversed + p.p_comparative_overshoot + p.p_tool_out_of_set);
    t.Finish();
  }
  {
    JsonReader i = r.Object("internal");
    SkipComment(i);
    p.internal_detection = Probability(i, "detection");
    p.internal_detection_too_small = Probability(i, "detection_too_small", p.internal_detection);
    p.internal_detection_fallback = Probability(i, "detection_fallback", p.internal_detection);
    p.internal_detection_wrong_tool = Probability(i, "detection_wrong_tool", p.internal_detection);
    p.internal_false_alarm = Probability(i, "false_alarm");
    i.Finish();
  }
  {
    JsonReader e = r.Object("external");
    SkipComment(e);
    p.fn_logit_base = e.Number("fn_logit_base");
    p.fn_logit_occlusion = e.Number("fn_logit_occlusion");
    p.fn_logit_lighting = e.Number("fn_logit_lighting");
    p.fn_logit_motion = e.Number("fn_logit_motion", 0.0);
    p.fn_logit_contrast = e.Number("fn_logit_contrast", 0.0);
    p.luminance_ref = Positive(e, "luminance_ref", p.luminance_ref);
    p.motion_ref = Positive(e, "motion_ref", p.motion_ref);
    p.contrast_ref = Positive(e, "contrast_ref", p.contrast_ref);
    p.external_false_positive = Probability(e, "false_positive");
    p.fp_logit_motion = e.Number("fp_logit_motion", 0.0);
    e.Finish();
  }
  {
    JsonReader f = r.Object("format");
    SkipComment(f);
    p.format.p_code_fence = Probability(f, "p_code_fence");
    p.format.p_prose_wrap = Probability(f, "p_prose_wrap");
    p.format.p_plain_text = Probability(f, "p_plain_text");
    p.format.p_truncated = Probability(f, "p_truncated");
    p.format.p_wrong_keys = Probability(f, "p_wrong_keys");
    CheckSum(f, "all format rates",
             p.format.p_code_fence + p.format.p_prose_wrap + p.format.p_plain_text +
                 p.format.p_truncated + p.format.p_wrong_keys);
    f.Finish();
  }
  {
    JsonReader l = r.Object("latency");
    SkipComment(l);
    for (Role role :
         {Role::kSelectFixation, Role::kSelectTools, Role::kInternal, Role::kExternal}) {
      JsonReader m = l.Object(RoleName(role));
      LatencyModel lm;
      lm.mean_s = m.Number("mean_s");
      lm.sigma = m.Number("sigma");
      if (!(lm.mean_s > 0.0)) m.Fail("mean_s", "a positive number of seconds", "<= 0");
      if (!(lm.sigma >= 0.0 && lm.sigma < 3.0)) m.Fail("sigma", "a number in [0, 3)", "other");
      m.Finish();
      p.latency[role] = lm;
    }
    l.Finish();
  }
  {
    JsonReader t = r.Object("tokens");
    SkipComment(t);
    p.tokens.reasoning_tokens_median = t.Number("reasoning_tokens_median");
    p.tokens.reasoning_tokens_sigma = t.Number("reasoning_tokens_sigma");
    p.tokens.tokens_per_image = t.Number("tokens_per_image");
    t.Finish();
  }
  r.Finish();
  return p;
}

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double Logit(double p) {
  const double q = std::clamp(p, 1e-9, 1.0 - 1e-9);
  return std::log(q / (1.0 - q));
}

std::string Pick(Rng& rng, const std::vector<std::string>& v) {
  return v[static_cast<std::size_t>(rng.UniformInt(v.size()))];
}

// draws `n` distinct ids from `primary`, topping up from `rest` (both shuffled), skipping
// `taken`
std::vector<std::string> Draw(Rng& rng, std::vector<std::string> primary,
                              std::vector<std::string> rest, std::size_t n,
                              std::set<std::string>* taken) {
  rng.Shuffle(primary);
  rng.Shuffle(rest);
  std::vector<std::string> out;
  for (auto* pool : {&primary, &rest}) {
    for (const auto& id : *pool) {
      if (out.size() == n) break;
      if (taken->insert(id).second) out.push_back(id);
    }
  }
  return out;
}

// draws up to `n` distinct candidates from `pool` without replacement, each draw weighted
// exp(-(f - f_min) / scale) over the candidates' travel fractions f: the smallest move first,
// with spread
std::vector<std::string> DrawByMagnitude(Rng& rng, std::vector<const CandidateTruth*> pool,
                                         std::size_t n, double scale,
                                         std::set<std::string>* taken) {
  std::vector<std::string> out;
  pool.erase(std::remove_if(pool.begin(), pool.end(),
                            [&](const CandidateTruth* c) { return taken->count(c->id) > 0; }),
             pool.end());
  while (out.size() < n && !pool.empty()) {
    double f_min = 1e9;
    for (const CandidateTruth* c : pool) f_min = std::min(f_min, c->travel_fraction);
    std::vector<double> w;
    double total = 0;
    for (const CandidateTruth* c : pool) {
      w.push_back(std::exp(-(c->travel_fraction - f_min) / scale));
      total += w.back();
    }
    double u = rng.Uniform() * total;
    std::size_t k = 0;
    while (k + 1 < pool.size() && u >= w[k]) u -= w[k++];
    out.push_back(pool[k]->id);
    taken->insert(pool[k]->id);
    pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(k));
  }
  return out;
}

std::string HallucinatedId(Rng& rng, const std::vector<std::string>& allowed) {
  long long top = -1;
  for (const auto& id : allowed) {
    if (!id.empty() && id.size() < 10 &&
        std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      top = std::max(top, std::stoll(id));
    }
  }
  return std::to_string(top + 1 + static_cast<long long>(rng.UniformInt(5)));
}

std::string Join(const std::vector<std::string>& ids) {
  std::string out;
  for (const auto& id : ids) out += (out.empty() ? "" : ", ") + id;
  return out;
}

// splits "a, b, c" (a Selected Action Target line, or the list in a rejection's brackets)
std::vector<std::string> SplitIds(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text + ",") {
    if (c == ',') {
      const auto b = cur.find_first_not_of(' '), e = cur.find_last_not_of(' ');
      if (b != std::string::npos) out.push_back(cur.substr(b, e - b + 1));
      cur.clear();
    } else {
      cur += c;
    }
  }
  return out;
}

// The rejected proposals of this instruction, oldest first, as the feedback shows them: the
// target before an external rejection ("Selected Action Target: ..." then "External correction
// feedback: ..."), and the ids an internal rejection names in brackets ("... [4, 7, 9] ...").
struct Memory {
  bool had_feedback = false;
  std::vector<std::vector<std::string>> rejected;
  std::set<std::string> rejected_ids;
};

Memory ReadMemory(const Shown& shown) {
  static const std::string kTarget = "Selected Action Target: ";
  static const std::string kInternal = "Internal correction feedback: ";
  static const std::string kExternal = "External correction feedback: ";
  Memory m;
  std::vector<std::string> last_target;
  for (const std::string& line : shown.feedback) {
    if (line.rfind(kTarget, 0) == 0) {
      last_target = SplitIds(line.substr(kTarget.size()));
    } else if (line.rfind(kExternal, 0) == 0) {
      m.had_feedback = true;
      if (!last_target.empty()) m.rejected.push_back(last_target);
      last_target.clear();
    } else if (line.rfind(kInternal, 0) == 0) {
      m.had_feedback = true;
      const auto open = line.find('['), close = line.find(']', open);
      if (open != std::string::npos && close != std::string::npos) {
        const auto ids = SplitIds(line.substr(open + 1, close - open - 1));
        if (!ids.empty()) m.rejected.push_back(ids);
      }
    }
  }
  for (const auto& r : m.rejected) m.rejected_ids.insert(r.begin(), r.end());
  return m;
}

// the memory decision of one call after feedback
enum class Recall { kNone, kRepropose, kRepair };

Recall Decide(const SyntheticProfile& p, const Memory& m, Rng& rng) {
  if (!m.had_feedback) return Recall::kNone;
  const double u = rng.Uniform();
  if (!m.rejected.empty() && u < p.p_repropose) return Recall::kRepropose;
  if (rng.Uniform() < p.p_repair) return Recall::kRepair;
  return Recall::kNone;
}

struct Semantic {
  json object;        // the answer in the role's schema keys
  std::string plain;  // the same answer in the paper's plain-text format
};

Semantic FixationAnswer(std::vector<std::string> ids, const std::string& reason) {
  Semantic s;
  s.object = json::object();
  std::string plain;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string key = "new_grasp_" + std::to_string(k + 1);
    // fewer than three candidates: the model repeats its last choice
    const std::string id = k < ids.size() ? ids[k] : (ids.empty() ? "0" : ids.back());
    // an id read back from feedback text may not be a number: written as the model would, a
    // string, which the parser then refuses like any other malformed id
    const bool numeric =
        !id.empty() && id.size() < 19 &&
        std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; });
    s.object[key] = numeric ? json(std::stoll(id)) : json(id);
    plain += "New grasp " + std::to_string(k + 1) + ": " + id + "\n";
  }
  s.object["reason"] = reason;
  s.plain = plain + "Reason: '" + reason + "'";
  return s;
}

Semantic Fixation(const SyntheticProfile& p, const Request& req, Rng& rng) {
  if (!req.oracle || req.oracle->candidates.empty()) {
    std::set<std::string> taken;
    return FixationAnswer(Draw(rng, req.allowed_ids, {}, 3, &taken),
                          "Selected candidates that appear to follow the instruction.");
  }
  const std::vector<CandidateTruth>& all = req.oracle->candidates;
  std::vector<const CandidateTruth*> valid, opposite, small, every;
  for (const auto& c : all) {
    every.push_back(&c);
    if (c.valid) {
      valid.push_back(&c);
    } else if (c.displacement_m < 0.0) {
      opposite.push_back(&c);
    } else {
      small.push_back(&c);
    }
  }
  // the kind's candidates by magnitude, topped up with the others nearest in magnitude
  auto draw = [&](const std::vector<const CandidateTruth*>& kind, std::set<std::string>* taken) {
    std::vector<std::string> ids = DrawByMagnitude(rng, kind, 3, p.magnitude_scale, taken);
    if (ids.size() < 3) {
      std::vector<const CandidateTruth*> rest = every;
      std::sort(rest.begin(), rest.end(), [](const CandidateTruth* a, const CandidateTruth* b) {
        return std::abs(a->displacement_m) < std::abs(b->displacement_m) ||
               (std::abs(a->displacement_m) == std::abs(b->displacement_m) && a->id < b->id);
      });
      for (const CandidateTruth* c : rest) {
        if (ids.size() == 3) break;
        if (taken->insert(c->id).second) ids.push_back(c->id);
      }
    }
    return ids;
  };

  // memory of this instruction's rejections
  const Memory memory = ReadMemory(req.shown);
  const Recall recall = Decide(p, memory, rng);
  if (recall == Recall::kRepropose) {
    return FixationAnswer(memory.rejected.back(),
                          "These candidates move the grasp in the instructed direction; the "
                          "earlier selection still fits the instruction best.");
  }
  if (recall == Recall::kRepair) {
    // avoid the rejected ids while enough valid candidates remain
    std::vector<const CandidateTruth*> fresh;
    for (const CandidateTruth* c : valid) {
      if (!memory.rejected_ids.count(c->id)) fresh.push_back(c);
    }
    std::set<std::string> taken;
    const auto& pool = fresh.size() >= std::min<std::size_t>(3, valid.size()) ? fresh : valid;
    return FixationAnswer(draw(pool, &taken),
                          "Revised after the feedback: these candidates move the grasp in the "
                          "instructed direction by at least 10 percent of the travel range.");
  }

  // a fresh draw at the profile's error rates
  std::set<std::string> taken;
  const double u = rng.Uniform();
  if (u < p.p_opposite) {
    return FixationAnswer(draw(opposite, &taken),
                          "These candidates move the grasp in the instructed direction.");
  }
  if (u < p.p_opposite + p.p_too_small) {
    return FixationAnswer(draw(small, &taken),
                          "These candidates adjust the grasp slightly as instructed.");
  }
  std::vector<std::string> ids = draw(valid, &taken);
  if (ids.size() == 3 && valid.size() >= 3 && rng.Bernoulli(p.p_fallback_invalid)) {
    std::vector<const CandidateTruth*> invalid;
    for (const CandidateTruth* c : every) {
      if (!c->valid && !taken.count(c->id)) invalid.push_back(c);
    }
    if (!invalid.empty()) {
      // the invalid fallback nearest the threshold: a near miss
      std::set<std::string> none;
      ids[1 + rng.UniformInt(2)] = DrawByMagnitude(rng, invalid, 1, p.magnitude_scale, &none)[0];
    }
  }
  if (u < p.p_opposite + p.p_too_small + p.p_out_of_set && !ids.empty()) {
    std::vector<std::string> known = req.allowed_ids;
    if (known.empty()) {
      for (const CandidateTruth* c : every) known.push_back(c->id);
    }
    ids[rng.UniformInt(ids.size())] = HallucinatedId(rng, known);
  }
  return FixationAnswer(ids,
                        "These candidates move the grasp in the instructed direction by more than "
                        "10 percent of the travel range.");
}

// the size in mm a tool's characteristics give ("... a 2.5 mm hex bit ..."); 0 when none
double SizeOf(const std::string& characteristics) {
  const auto mm = characteristics.find(" mm");
  if (mm == std::string::npos) return 0;
  auto b = mm;
  while (b > 0 && (std::isdigit(static_cast<unsigned char>(characteristics[b - 1])) ||
                   characteristics[b - 1] == '.')) {
    --b;
  }
  return b < mm ? std::atof(characteristics.substr(b, mm - b).c_str()) : 0;
}

// +1 for "bigger"/"larger", -1 for "smaller", 0 for a named tool
int Comparative(const std::string& instruction) {
  std::string l = instruction;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* w : {"bigger", "larger", "thicker"}) {
    if (l.find(w) != std::string::npos) return 1;
  }
  for (const char* w : {"smaller", "thinner"}) {
    if (l.find(w) != std::string::npos) return -1;
  }
  return 0;
}

// the `k`-th nearest tool (1 = the nearest) on side `sign` of size `from`, "" when none
std::string Nth(const std::vector<std::pair<double, std::string>>& sizes, double from, int sign,
                int k) {
  std::vector<std::pair<double, std::string>> side;
  for (const auto& s : sizes) {
    if (sign * (s.first - from) > 1e-9) side.emplace_back(std::abs(s.first - from), s.second);
  }
  std::sort(side.begin(), side.end());
  return static_cast<int>(side.size()) >= k ? side[k - 1].second : "";
}

Semantic ToolAnswer(const std::string& tool) {
  Semantic s;
  const std::string reason = "This tool matches the requested size and the instruction.";
  s.object = {{"new_tool", tool}, {"reason", reason}};
  s.plain = "New tool: " + tool + "\nReason: '" + reason + "'";
  return s;
}

Semantic Tools(const SyntheticProfile& p, const Request& req, Rng& rng) {
  const std::vector<std::string>& tools = req.allowed_ids;
  if (!req.oracle || req.oracle->expected_tool.empty()) {
    return ToolAnswer(tools.empty() ? "hex_driver" : Pick(rng, tools));
  }
  const std::string& expected = req.oracle->expected_tool;
  const Memory memory = ReadMemory(req.shown);
  const Recall recall = Decide(p, memory, rng);
  if (recall == Recall::kRepropose && !memory.rejected.back().empty()) {
    return ToolAnswer(memory.rejected.back().front());
  }
  if (recall == Recall::kRepair) return ToolAnswer(expected);

  // sizes as the prompt lists them
  std::vector<std::pair<double, std::string>> sizes;
  double held = 0, want = 0;
  for (const auto& [name, text] : req.shown.tools) {
    sizes.emplace_back(SizeOf(text), name);
    if (name == req.shown.current_tool) held = sizes.back().first;
    if (name == expected) want = sizes.back().first;
  }
  const int comparative = req.shown.current_tool.empty() ? 0 : Comparative(req.shown.instruction);
  static const std::vector<std::string> kInvented = {"hex_7mm", "torx_t20", "phillips_2",
                                                     "hex_1.5mm"};
  const double u = rng.Uniform();
  std::string tool = expected;
  if (comparative != 0) {
    if (u < p.p_comparative_reversed) {
      tool = Nth(sizes, held, -comparative, 1);
    } else if (u < p.p_comparative_reversed + p.p_comparative_overshoot) {
      tool = Nth(sizes, held, comparative, 2);
    } else if (u < p.p_comparative_reversed + p.p_comparative_overshoot + p.p_tool_out_of_set) {
      tool = Pick(rng, kInvented);
    }
  } else if (u < p.p_wrong_tool && tools.size() > 1) {
    // a neighbouring size, either side
    const std::string up = Nth(sizes, want, 1, 1), down = Nth(sizes, want, -1, 1);
    if (!up.empty() && !down.empty()) {
      tool = rng.Bernoulli(0.5) ? up : down;
    } else if (!up.empty() || !down.empty()) {
      tool = up.empty() ? down : up;
    } else {
      std::vector<std::string> wrong;
      for (const auto& t : tools) {
        if (t != expected) wrong.push_back(t);
      }
      tool = Pick(rng, wrong);
    }
  } else if (u < p.p_wrong_tool + p.p_tool_out_of_set) {
    tool = Pick(rng, kInvented);
  }
  if (tool.empty()) tool = expected;  // no tool lies that way: the model gets it right
  return ToolAnswer(tool);
}

// `reason_detail` names what the checker found (internal NO); "" for a generic reason
Semantic VerdictAnswer(const Request& req, bool yes, const std::string& reason_detail) {
  Semantic s;
  std::string reason;
  if (req.role == Role::kInternal) {
    reason = yes ? "The selected candidates are consistent with the instruction."
             : reason_detail.empty()
                 ? "The selected candidates do not move the grasp in the instructed "
                   "direction by at least 10 percent of the travel range."
                 : reason_detail;
  } else {
    reason = yes ? "The images show the instructed change of the grasp."
                 : "The before and after images do not show the instructed change.";
  }
  s.object = {{"verdict", yes ? "YES" : "NO"}, {"reason", reason}};
  s.plain = std::string(yes ? "YES" : "NO") + "\nReason: " + reason;
  return s;
}

Semantic Internal(const SyntheticProfile& p, const Request& req, Rng& rng) {
  const bool fixation = !req.shown.proposal_ids.empty();
  ProposalError error = ProposalError::kNone;
  if (fixation && req.oracle && !req.oracle->candidates.empty()) {
    error = ConsistentProposal(req.oracle->candidates, req.shown.proposal_ids);
  } else if (req.oracle && !req.oracle->proposal_consistent) {
    error = fixation ? ProposalError::kOpposite : ProposalError::kWrongTool;
  }
  const bool no = rng.Bernoulli(p.InternalNo(error));
  // the NO reason names the proposal, so the selector can tell what was rejected
  const std::string ids = fixation ? Join(req.shown.proposal_ids) : req.shown.proposal_tool;
  std::string detail;
  switch (error) {
    case ProposalError::kOpposite:
      detail = "moves the grasp the opposite way to the instruction.";
      break;
    case ProposalError::kTooSmall:
      detail = "does not move the grasp by at least 10 percent of the travel range.";
      break;
    case ProposalError::kFallback:
      detail = "includes a lower-ranked candidate that does not move the grasp as instructed.";
      break;
    case ProposalError::kWrongTool:
      detail = "is not the tool the instruction asks for.";
      break;
    case ProposalError::kNone:
      detail = fixation ? "may not move the grasp far enough in the instructed direction."
                        : "may not be the tool the instruction asks for.";
      break;
  }
  return VerdictAnswer(req, !no, ids.empty() ? "" : "The proposal [" + ids + "] " + detail);
}

json WrongKeys(Role role, const json& o) {
  switch (role) {
    case Role::kSelectFixation:
      return {{"grasps", {o["new_grasp_1"], o["new_grasp_2"], o["new_grasp_3"]}},
              {"reason", o["reason"]}};
    case Role::kSelectTools:
      return {{"tool", o["new_tool"]}, {"explanation", o["reason"]}};
    default:
      return {{"answer", o["verdict"]}, {"reason", o["reason"]}};
  }
}

std::int64_t ApproxTokens(std::size_t chars) { return static_cast<std::int64_t>(chars / 4 + 1); }

}  // namespace

constexpr auto kProposalErrorNames =
    std::to_array<EnumName<ProposalError>>({{ProposalError::kNone, "none"},
                                            {ProposalError::kOpposite, "opposite"},
                                            {ProposalError::kTooSmall, "too_small"},
                                            {ProposalError::kFallback, "fallback"},
                                            {ProposalError::kWrongTool, "wrong_tool"}});
static_assert(CoversEnum(kProposalErrorNames));

const char* ProposalErrorName(ProposalError e) { return NameOf(kProposalErrorNames, e); }

ProposalError ConsistentProposal(const std::vector<CandidateTruth>& candidates,
                                 const std::vector<std::string>& ids) {
  std::size_t n_valid = 0;
  for (const auto& c : candidates) n_valid += c.valid ? 1 : 0;
  const std::size_t k = std::min<std::size_t>(3, n_valid);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < std::max<std::size_t>(k, 1); ++i) {
    const CandidateTruth* c = nullptr;
    if (i < ids.size()) {
      for (const auto& t : candidates) {
        if (t.id == ids[i]) c = &t;
      }
    }
    const bool ok = c != nullptr && c->valid && seen.insert(c->id).second;
    if (ok) continue;
    if (i > 0) return ProposalError::kFallback;
    return c != nullptr && c->displacement_m < 0.0 ? ProposalError::kOpposite
                                                   : ProposalError::kTooSmall;
  }
  return ProposalError::kNone;
}

double SyntheticProfile::InternalNo(ProposalError e) const {
  switch (e) {
    case ProposalError::kNone:
      return internal_false_alarm;
    case ProposalError::kOpposite:
      return internal_detection;
    case ProposalError::kTooSmall:
      return internal_detection_too_small;
    case ProposalError::kFallback:
      return internal_detection_fallback;
    case ProposalError::kWrongTool:
      return internal_detection_wrong_tool;
  }
  return internal_detection;
}

namespace {

// the evidence of an oracle: the measured one, or the visible fractions and lighting alone
ImageEvidence EvidenceOf(const Oracle& o) {
  if (o.evidence) return *o.evidence;
  ImageEvidence e;
  e.target_visible_before = o.visible_fraction_before;
  e.target_visible_after = o.visible_fraction_after;
  e.lighting_scale = o.lighting_scale;
  return e;
}

double Saturate(double x, double ref) { return std::clamp(x / ref, 0.0, 1.0); }

}  // namespace

double SyntheticProfile::ExternalFalseNegative(const Oracle& o) const {
  const ImageEvidence e = EvidenceOf(o);
  const double visible =
      std::clamp(std::min(e.target_visible_before, e.target_visible_after), 0.0, 1.0);
  double x = fn_logit_base + fn_logit_occlusion * (1.0 - visible);
  if (e.measured) {
    x += fn_logit_lighting *
         std::max(0.0, std::log(luminance_ref / std::max(e.luminance_after, 1e-6)));
    x += fn_logit_motion * (1.0 - Saturate(e.motion, motion_ref));
    x += fn_logit_contrast * (1.0 - Saturate(e.target_contrast, contrast_ref));
  } else {
    x += fn_logit_lighting * std::abs(std::log(std::max(e.lighting_scale, 1e-6)));
  }
  return Sigmoid(x);
}

double SyntheticProfile::ExternalFalsePositive(const Oracle& o) const {
  const ImageEvidence e = EvidenceOf(o);
  if (!e.measured || fp_logit_motion == 0.0) return external_false_positive;
  return Sigmoid(Logit(external_false_positive) + fp_logit_motion * Saturate(e.motion, motion_ref));
}

const std::vector<ProfileParameter>& ProfileParameters() {
  static const char* kProbability = "a probability in [0, 1]";
  static const char* kPositive = "a positive number";
  static const char* kReal = "a finite number";
  using P = SyntheticProfile;
  static const std::vector<ProfileParameter> kParameters = {
      {"p_opposite", &P::p_opposite, kProbability},
      {"p_too_small", &P::p_too_small, kProbability},
      {"p_out_of_set", &P::p_out_of_set, kProbability},
      {"p_fallback_invalid", &P::p_fallback_invalid, kProbability},
      {"magnitude_scale", &P::magnitude_scale, kPositive},
      {"p_repropose", &P::p_repropose, kProbability},
      {"p_repair", &P::p_repair, kProbability},
      {"p_wrong_tool", &P::p_wrong_tool, kProbability},
      {"p_tool_out_of_set", &P::p_tool_out_of_set, kProbability},
      {"p_comparative_reversed", &P::p_comparative_reversed, kProbability},
      {"p_comparative_overshoot", &P::p_comparative_overshoot, kProbability},
      {"internal_detection", &P::internal_detection, kProbability},
      {"internal_detection_too_small", &P::internal_detection_too_small, kProbability},
      {"internal_detection_fallback", &P::internal_detection_fallback, kProbability},
      {"internal_detection_wrong_tool", &P::internal_detection_wrong_tool, kProbability},
      {"internal_false_alarm", &P::internal_false_alarm, kProbability},
      {"fn_logit_base", &P::fn_logit_base, kReal},
      {"fn_logit_occlusion", &P::fn_logit_occlusion, kReal},
      {"fn_logit_lighting", &P::fn_logit_lighting, kReal},
      {"fn_logit_motion", &P::fn_logit_motion, kReal},
      {"fn_logit_contrast", &P::fn_logit_contrast, kReal},
      {"luminance_ref", &P::luminance_ref, kPositive},
      {"motion_ref", &P::motion_ref, kPositive},
      {"contrast_ref", &P::contrast_ref, kPositive},
      {"external_false_positive", &P::external_false_positive, kProbability},
      {"fp_logit_motion", &P::fp_logit_motion, kReal},
  };
  return kParameters;
}

const ProfileParameter* FindProfileParameter(const std::string& name) {
  for (const ProfileParameter& p : ProfileParameters()) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

std::string ProfileParameterNames() {
  std::string out;
  for (const ProfileParameter& p : ProfileParameters())
    out += (out.empty() ? "" : ", ") + std::string(p.name);
  return out;
}

void SetProfileParameter(SyntheticProfile* profile, const std::string& name, double value,
                         const std::string& where) {
  const ProfileParameter* p = FindProfileParameter(name);
  if (!p) {
    throw InputError(where + ": expected a synthetic-profile parameter (" +
                     ProfileParameterNames() + "), found \"" + name + "\"");
  }
  const std::string range = p->range;
  const bool ok = !std::isfinite(value)                ? false
                  : range == "a probability in [0, 1]" ? value >= 0.0 && value <= 1.0
                  : range == "a positive number"       ? value > 0.0
                                                       : true;
  if (!ok) {
    throw InputError(where + ": expected " + range + " for " + name + ", found " +
                     FormatNumber(value));
  }
  profile->*(p->member) = value;
  const SyntheticProfile& q = *profile;
  const std::pair<const char*, double> sums[] = {
      {"p_opposite + p_too_small + p_out_of_set", q.p_opposite + q.p_too_small + q.p_out_of_set},
      {"p_wrong_tool + p_tool_out_of_set", q.p_wrong_tool + q.p_tool_out_of_set},
      {"p_comparative_reversed + p_comparative_overshoot + p_tool_out_of_set",
       q.p_comparative_reversed + q.p_comparative_overshoot + q.p_tool_out_of_set},
  };
  for (const auto& [what, sum] : sums) {
    if (sum > 1.0 + 1e-12) {
      throw InputError(where + ": expected exclusive rates (" + what +
                       ") summing to at most 1 "
                       "with " +
                       name + " = " + FormatNumber(value) + ", found a sum of " +
                       FormatNumber(sum));
    }
  }
}

SyntheticProfile ResolveSyntheticProfile(
    const std::filesystem::path& file, const std::string& name,
    const std::vector<std::pair<std::string, double>>& overrides, const std::string& where) {
  const auto profiles = LoadSyntheticProfiles(file);
  auto it = profiles.find(name);
  if (it == profiles.end()) {
    std::string names;
    for (const auto& [n, p] : profiles) names += (names.empty() ? "" : ", ") + n;
    throw InputError(where + ": unknown synthetic profile \"" + name + "\" (profiles: " + names +
                     ")");
  }
  SyntheticProfile profile = it->second;
  for (const auto& [parameter, value] : overrides) {
    SetProfileParameter(&profile, parameter, value, where);
  }
  return profile;
}

std::map<std::string, SyntheticProfile> LoadSyntheticProfiles(const std::filesystem::path& file) {
  const std::filesystem::path f = file.empty() ? DataPath("configs/synthetic_profiles.json") : file;
  const json j = ReadJsonFile(f);
  JsonReader top(j, f.string());
  std::map<std::string, SyntheticProfile> out;
  for (const std::string& name : top.Keys()) {
    if (name == "$comment") {
      top.Raw(name);
      continue;
    }
    JsonReader r = top.Object(name);
    out.emplace(name, ReadProfile(r, name));
  }
  top.Finish();
  if (out.empty()) throw InputError(f.string() + ": expected at least one profile");
  return out;
}

SyntheticReply SyntheticAnswer(const SyntheticProfile& p, const Request& req, std::uint64_t seed) {
  // one stream per decision kind, so changing one rate leaves the other draws alone
  Rng semantic_rng(Mix64(seed ^ HashString("semantic")));
  Rng format_rng(Mix64(seed ^ HashString("format")));
  Rng cost_rng(Mix64(seed ^ HashString("cost")));

  Semantic s;
  switch (req.role) {
    case Role::kSelectFixation:
      s = Fixation(p, req, semantic_rng);
      break;
    case Role::kSelectTools:
      s = Tools(p, req, semantic_rng);
      break;
    case Role::kInternal:
      s = Internal(p, req, semantic_rng);
      break;
    case Role::kExternal: {
      const Oracle o = req.oracle.value_or(Oracle{});
      const bool yes = o.execution_succeeded ? !semantic_rng.Bernoulli(p.ExternalFalseNegative(o))
                                             : semantic_rng.Bernoulli(p.ExternalFalsePositive(o));
      s = VerdictAnswer(req, yes, "");
      break;
    }
  }

  // wire text with the profile's format faults
  std::string text = s.object.dump();
  std::string finish = "stop";
  const FormatModel& f = p.format;
  const double u = format_rng.Uniform();
  double edge = f.p_code_fence;
  if (u < edge) {
    text = "```json\n" + s.object.dump(2) + "\n```";
  } else if (u < (edge += f.p_prose_wrap)) {
    text = "Here is my answer based on the images and the candidate list:\n" + text +
           "\nLet me know if you need anything else.";
  } else if (u < (edge += f.p_plain_text)) {
    text = s.plain;
  } else if (u < (edge += f.p_truncated)) {
    text = text.substr(0, text.size() / 2);
    finish = "length";
  } else if (u < (edge += f.p_wrong_keys)) {
    text = WrongKeys(req.role, s.object).dump();
  }

  // modelled usage and latency
  std::size_t prompt_chars = req.system_prompt.size();
  int images = 0;
  for (const auto& part : req.user_content) {
    if (part.is_image()) {
      ++images;
    } else {
      prompt_chars += part.text.size();
    }
  }
  const std::int64_t prompt_tokens =
      ApproxTokens(prompt_chars) + static_cast<std::int64_t>(images * p.tokens.tokens_per_image);
  const std::int64_t reasoning_tokens =
      p.tokens.reasoning_tokens_median > 0.0
          ? static_cast<std::int64_t>(std::llround(cost_rng.LogNormal(
                p.tokens.reasoning_tokens_median, p.tokens.reasoning_tokens_sigma)))
          : 0;
  const std::int64_t completion_tokens = ApproxTokens(text.size()) + reasoning_tokens;
  const LatencyModel lm = p.latency.count(req.role) ? p.latency.at(req.role) : LatencyModel{};
  const double latency =
      cost_rng.LogNormal(lm.mean_s * std::exp(-0.5 * lm.sigma * lm.sigma), lm.sigma);

  json body = {
      {"id", "synthetic-" + std::to_string(seed)},
      {"object", "chat.completion"},
      {"created", 0},
      {"model", p.model_id},
      {"system_fingerprint", "synthetic-" + p.name},
      {"choices",
       json::array({{{"index", 0},
                     {"message", {{"role", "assistant"}, {"content", text}, {"refusal", nullptr}}},
                     {"logprobs", nullptr},
                     {"finish_reason", finish}}})},
      {"usage",
       {{"prompt_tokens", prompt_tokens},
        {"completion_tokens", completion_tokens},
        {"total_tokens", prompt_tokens + completion_tokens},
        {"completion_tokens_details", {{"reasoning_tokens", reasoning_tokens}}}}}};
  return SyntheticReply{body.dump(), latency};
}

}  // namespace replanbench::vlm
