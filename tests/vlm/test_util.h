// Shared helpers for the vlm tests.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "replanbench/common/image.h"
#include "replanbench/vlm/prompts.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm::testing {

// A small deterministic RGB image with a pattern depending on `salt`.
inline std::shared_ptr<const Image> TestImage(int salt = 0, int w = 32, int h = 24) {
  auto img = std::make_shared<Image>(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img->At(x, y);
      p[0] = static_cast<std::uint8_t>((x * 7 + salt * 31) & 0xff);
      p[1] = static_cast<std::uint8_t>((y * 11 + salt * 17) & 0xff);
      p[2] = static_cast<std::uint8_t>((x * y + salt) & 0xff);
    }
  }
  return img;
}

inline PromptInputs FixationInputs(int n = 15) {
  PromptInputs in;
  in.instruction = "Move a little more to the left";
  in.first_grasp = GraspText{"first", {0.10, 0.05, 0.30}, {0, 0.7071068, 0, 0.7071068}};
  in.current_grasp = GraspText{"current", {0.12, 0.05, 0.30}, {0, 0.7071068, 0, 0.7071068}};
  for (int i = 0; i < n; ++i) {
    in.candidates.push_back(GraspText{std::to_string(i),
                                      {0.12 + 0.01 * (i - n / 2), 0.05, 0.30 + 0.001 * i},
                                      {0, 0.7071068, 0, 0.7071068}});
  }
  in.history = {"Instruction: Move to the left. Executed: grasp 3. Outcome: Success"};
  in.current_image = TestImage(1);
  return in;
}

inline PromptInputs ToolInputs() {
  PromptInputs in;
  in.instruction = "Take a bigger one";
  for (const char* size : {"2", "2.5", "3", "4", "5", "6"}) {
    in.tools.push_back(
        ToolText{std::string("hex_") + size + "mm",
                 std::string("electric screwdriver with a ") + size + " mm hex bit"});
  }
  in.current_tool = "hex_4mm";
  in.current_image = TestImage(2);
  return in;
}

// Oracle for fixation inputs: candidates with id >= n/2 + 2 valid (left, >= 10 % travel),
// n/2 < id < n/2 + 2 too small, id < n/2 opposite.
inline Oracle FixationOracle(int n = 15) {
  Oracle o;
  for (int i = 0; i < n; ++i) {
    CandidateTruth c;
    c.id = std::to_string(i);
    c.displacement_m = 0.01 * (i - n / 2);
    c.travel_fraction = std::abs(c.displacement_m) / 0.1;
    c.valid = c.displacement_m > 0 && c.travel_fraction >= 0.10 + 1e-9 && i >= n / 2 + 2;
    o.candidates.push_back(c);
  }
  return o;
}

}  // namespace replanbench::vlm::testing
