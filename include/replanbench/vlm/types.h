// Requests to and responses from a vision-language model, independent of the backend.
//
// The vlm module sees text and images only, never the world. Ground truth reaches the synthetic
// models solely through the Oracle record below, which the caller (the loop module) fills; real
// backends ignore it, and it is never part of a cassette key or a request body.
//
// Units: seconds (latency), tokens as the API reports them. Plain value types (not
// synchronised); no errors: a failed call is a Response with its Outcome.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "replanbench/common/grip.h"
#include "replanbench/common/image.h"
#include "replanbench/common/image_evidence.h"

namespace replanbench::vlm {

// The paper's three models; the selection model has one role per task kind.
enum class Role {
  kSelectFixation,  // Action Target Selection Model, object fixation: three grasp ids + reason
  kSelectTools,     // Action Target Selection Model, tool preparation: one tool + reason
  kInternal,        // Internal Correction Model: YES/NO + reason on a proposed selection
  kExternal,        // External Correction Model: YES/NO + reason on before/after images
  kSelectGrip,      // Action Target Selection Model, grip: a new (width, force) setting + reason
};
// "select_fixation", "select_tools", "internal", "external", "select_grip"
const char* RoleName(Role role);
std::optional<Role> ParseRole(std::string_view s);  // nullopt for an unknown name

// One part of the user message, in order: text or an image (sent as a PNG data URL).
struct ContentPart {
  std::string text;                    // set for a text part
  std::shared_ptr<const Image> image;  // set for an image part
  static ContentPart Text(std::string t);
  static ContentPart Picture(std::shared_ptr<const Image> img);
  bool is_image() const { return image != nullptr; }
};

// Ground truth for one candidate grasp, in the paper's instruction frame (pose.h).
struct CandidateTruth {
  std::string id;                // as written in the prompt ("0", "1", ...)
  double displacement_m = 0.0;   // signed displacement from the current grasp along the
                                 // instruction's axis, multiplied by the instruction's sign, so
                                 // positive means "in the instructed direction"
  double travel_fraction = 0.0;  // |displacement| / total travel range along that axis
  bool valid = false;            // right sign and travel_fraction >= 0.10 (the judge's rule)
};

// Privileged truth for the synthetic models only. The loop fills the fields of the role it calls.
// A synthetic model uses it to place its errors at the profile's rates (which answer is right is
// ground truth); what it reacts to (instruction, history, feedback, the proposal under review) it
// reads from Request::shown, which holds only what the prompt shows.
struct Oracle {
  // kSelectFixation and kInternal (fixation): one entry per candidate id offered in the prompt.
  std::vector<CandidateTruth> candidates;
  // kSelectTools: the tool the instruction asks for (one of Request::allowed_ids).
  std::string expected_tool;
  // kInternal: the harness's judge of the proposal under review (all proposed ids valid for
  // fixation; the expected tool for tools). The synthetic checker's own truth for fixation is
  // ConsistentProposal (synthetic.h) over `candidates` when they are given.
  bool proposal_consistent = true;
  // kExternal: whether the execution really achieved the instruction, the target's visible-pixel
  // fraction (0..1, 1 = fully visible) in the before and after images, and the lighting scale of
  // the renders (1 = nominal).
  bool execution_succeeded = true;
  double visible_fraction_before = 1.0;
  double visible_fraction_after = 1.0;
  double lighting_scale = 1.0;
  // kInternal (grip): which rule the proposal under review breaks ("" none, "direction": a
  // parameter moves the wrong way or not at all, "size": the change is too small or too large).
  std::string grip_error;
  // kExternal (grip): the gripper's measurements were shown as text (the synthetic checker then
  // reads the execution from them, not from the images: only its base error rates apply).
  bool grip_measurements_shown = false;
  // kExternal: the evidence the harness measured on the before/after images shown
  // (common/image_evidence.h; its visible fractions and lighting scale are the three above).
  std::optional<ImageEvidence> evidence;
};

// The prompt's facts in structured form, as PromptSet::Render shows them in the text (the same
// information, nothing more): what a synthetic model decides from. Never sent or recorded.
struct Shown {
  std::string instruction;
  std::vector<std::string> history;       // previous action history, one line per entry
  std::vector<std::string> feedback;      // this instruction's entries ("Selected Action Target:
                                          // ...", "Internal correction feedback: ...", ...)
  std::vector<std::string> proposal_ids;  // internal (fixation): the selection under review
  std::string proposal_tool;              // internal (tools)
  std::string current_tool;               // tools: "" = none held
  // tools: (name, characteristics) in prompt order; sizes are read from the characteristics
  std::vector<std::pair<std::string, std::string>> tools;
  // grip: the setting now, the ranges, and (internal) the setting under review
  std::optional<GripSetting> current_grip;
  std::optional<GripLimits> grip_limits;
  std::optional<GripSetting> proposal_grip;
};

// Generation settings that a request may override; unset fields take the VlmConfig's values.
struct GenerationSettings {
  std::optional<double> temperature;
  std::optional<std::string> reasoning_effort;
  std::optional<std::int64_t> max_output_tokens;
};

struct Request {
  Role role = Role::kSelectFixation;
  std::string system_prompt;
  std::vector<ContentPart> user_content;  // text and images in order
  std::string schema_name;                // name of the structured-output schema
  std::string response_schema;            // JSON Schema text sent as strict json_schema;
                                          // empty: AnswerSchema(role) (schema.h)
  GenerationSettings settings;
  std::vector<std::string> allowed_ids;   // candidate ids (fixation) or tool names (tools)
  std::optional<GripLimits> grip_limits;  // select_grip: the ranges the answer is checked against
  std::optional<Oracle> oracle;           // synthetic models only; never sent or recorded
  Shown shown;                            // the prompt's facts (PromptSet::Render fills it)
  // Seed for synthetic sampling; 0 takes the client's own stream. The loop derives it from
  // (run seed, episode, step, role) so answers do not depend on call order across threads.
  std::uint64_t sample_seed = 0;
  // The prompt template this request was rendered from and its SHA-256 (prompts.h), recorded
  // with every call; not part of the cassette key (the rendered text is).
  std::string template_name;
  std::string template_hash;
};

enum class Verdict { kNone, kYes, kNo };
const char* VerdictName(Verdict v);  // "", "YES", "NO"

// A parsed answer. Fields for other roles stay empty; a failed parse leaves all empty (no
// default answer is ever invented).
struct Answer {
  std::vector<std::string> ids;      // kSelectFixation: three candidate ids in ranked order
  std::string tool;                  // kSelectTools
  std::optional<GripSetting> grip;   // kSelectGrip
  Verdict verdict = Verdict::kNone;  // kInternal, kExternal
  std::string reason;
};

// Outcome classes, checked in this order (vlm-api.md section 5).
enum class Outcome {
  kOk,
  kTransport,      // connection refused, DNS, TLS, timeout (after retries)
  kHttpError,      // non-2xx status after retries, or a 2xx body that is not a response
  kTruncated,      // finish_reason "length" / status "incomplete"
  kRefusal,        // message.refusal set
  kContentFilter,  // finish_reason "content_filter"
  kEmpty,          // no text
  kParseError,     // no JSON object and no plain-text answer could be extracted
  kSchemaError,    // JSON found but keys/types break the schema that was sent
  kInvalidIds,     // schema ok but ids not in the candidate set, repeated, or wrong count
};
const char* OutcomeName(Outcome o);  // "ok", "transport", "http_error", ...

struct Usage {
  std::int64_t prompt_tokens = 0;
  std::int64_t completion_tokens = 0;  // includes reasoning tokens (OpenAI's convention)
  std::int64_t reasoning_tokens = 0;
  std::int64_t total_tokens = 0;
};

struct Response {
  Outcome outcome = Outcome::kOk;
  std::string raw_text;                 // the model's text exactly as received
  std::string reasoning_text;           // message.reasoning / reasoning_content if any
  std::string finish_reason;            // "stop", "length", ... ("incomplete" for Responses)
  Answer answer;                        // valid only when outcome == kOk
  std::vector<std::string> extraction;  // extraction steps applied ("strip_code_fence", ...)
  std::string error;                    // human-readable detail when outcome != kOk
  Usage usage;
  double latency_s = 0.0;         // wall time of the call, or the modelled time (synthetic),
                                  // or the recorded time (cassette replay)
  bool latency_modelled = false;  // true for synthetic models: the time was drawn, not slept
  bool replayed = false;          // served from a cassette
  std::string model;              // model id reported by the server
  std::string system_fingerprint;
  int http_status = 0;       // last HTTP status (0 when none)
  int http_attempts = 0;     // HTTP attempts made (1 + retries); 0 for no HTTP
  std::string cassette_key;  // SHA-256 of the canonical request (RequestKey, wire.h), set
                             // on every call, with or without a cassette
  bool ok() const { return outcome == Outcome::kOk; }
};

}  // namespace replanbench::vlm
