// Answer schemas and the answer parser (vlm-api.md section 5), usable on their own.
//
// Wire format per role (strict json_schema structured output; all keys required):
//   select_fixation: {"new_grasp_1": 4, "new_grasp_2": 9, "new_grasp_3": 1, "reason": "..."}
//   select_tools:    {"new_tool": "hex_4mm", "reason": "..."}
//   select_grip:     {"width_mm": 85.0, "force_n": 40.0, "reason": "..."} (JSON numbers; read
//                    at 0.1 resolution; plain text "New width: 85 mm / New force: 40 N")
//   internal/external: {"verdict": "YES" | "NO", "reason": "..."}
// Fallback: the paper's plain-text format ("New grasp 1: 4 ... Reason: ...", "New tool: ...",
// "YES"/"NO" + reason) is accepted when no JSON object is found, and recorded as such.
//
// Pure functions: thread-safe. ParseAnswer never throws: every failure is an Outcome
// (parse_error, schema_error, invalid_ids) with the raw text kept.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// The JSON Schema text of each role's answer (strict-mode compatible) and its name.
const std::string& AnswerSchema(Role role);
const char* AnswerSchemaName(Role role);  // "fixation_selection", "tool_selection", ...

struct ParseResult {
  Outcome outcome = Outcome::kOk;
  Answer answer;                        // empty unless outcome == kOk
  std::vector<std::string> extraction;  // steps applied, in order
  std::string error;                    // what went wrong, for kParseError and later classes
};

// Classifies and parses one answer text. `finish_reason` is the server's ("stop", "length",
// "content_filter", "incomplete", or ""); `allowed_ids` is the candidate set (fixation: ids;
// tools: tool names; empty = not checked); `grip` the gripper's ranges a grip answer must lie in
// (invalid_ids with CheckGripSetting's reason otherwise; null = not checked). Never throws, for
// any bytes.
//
// Extraction steps, recorded when applied: "strip_bom", "trim", "strip_think",
// "strip_code_fence", "first_balanced_object", "id_string_to_int", "verdict_normalised",
// "plain_text_fallback".
ParseResult ParseAnswer(Role role, std::string_view raw_text, std::string_view finish_reason,
                        const std::vector<std::string>& allowed_ids,
                        const GripLimits* grip = nullptr);

}  // namespace replanbench::vlm
