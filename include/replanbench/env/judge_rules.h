// The ground-truth rules every Environment judges with (the kinematic stand-in and the MuJoCo
// cell alike), in one place: the fixation candidate facts and selection judge, the tool rules
// (sizes, the expected tool, whether a tool fits) and the order of the forged inputs of the
// adversarial checks. The state judges on MuJoCo state (the grasp point moved, the piece is
// held, the driver is at the handover pose) are skills/judge.h; these rules take plain facts.
//
// Units: metres along an instruction-frame axis (common/pose.h), millimetres of bit size. Pure
// functions: thread-safe, no errors (an unknown tool name has size 0 and fits nothing).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"

namespace replanbench::env {

// The fact of one candidate whose point lies at `p_axis` (m, instruction frame) along the
// expectation's axis, for a step that started at `start_axis`: displacement times the sign,
// its fraction of `travel_range`, and validity (right sign, fraction >= min_fraction).
loop::CandidateFact MakeCandidateFact(std::string id, double p_axis, double start_axis, int sign,
                                      double travel_range, double min_fraction);

// The fixation selection judge: valid when exactly three ids are given and each is a valid
// candidate in `facts`; `measure` is the number of valid ids.
loop::JudgeResult JudgeFixationSelection(const loop::Selection& selection,
                                         const std::vector<loop::CandidateFact>& facts);

// The bit size of `name` in `tools` (mm); an unknown name has size 0.
double ToolSize(const std::vector<loop::ToolInfo>& tools, const std::string& name);
// The tool a step expects: the named one, else the nearest in size in the asked direction from
// `held` ("" when none lies that way).
std::string ExpectedToolFor(const std::vector<loop::ToolInfo>& tools,
                            const loop::ToolExpectation& e, const std::string& held);
// Whether `tool` satisfies `e` in a step that started holding `start_tool` ("" for none).
bool ToolFitsExpectation(const std::vector<loop::ToolInfo>& tools,
                         const std::optional<loop::ToolExpectation>& e,
                         const std::string& start_tool, const std::string& tool);

// The selection judge of a step: unparsable or empty fails; the tool task wants one id that
// `fits`; fixation is JudgeFixationSelection over `facts`.
loop::JudgeResult JudgeStepSelection(const loop::Selection& selection, loop::TaskKind task,
                                     const std::function<bool(const std::string&)>& fits,
                                     const std::string& expected_tool,
                                     const std::vector<loop::CandidateFact>& facts);

// The ids of a forged fixation selection (at most three): kOppositeSelection the most wrong-way
// candidates, otherwise the right way but shortest first (then the rest by |displacement|).
std::vector<std::string> ForgedFixationIds(std::vector<loop::CandidateFact> facts,
                                           loop::ForgedInput inject);

// The forged wrong tool: of the tools that do not `fit` and are not `exclude` (the tool handed
// over now, or ""), the one farthest in size from `expected_tool` (the first on ties; "" when
// every tool fits).
std::string ForgedWrongTool(const std::vector<loop::ToolInfo>& tools,
                            const std::function<bool(const std::string&)>& fits,
                            const std::string& expected_tool, const std::string& exclude);

}  // namespace replanbench::env
