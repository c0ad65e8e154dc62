#include "replanbench/vlm/prompts.h"

#include <gtest/gtest.h>

#include <fstream>

#include "replanbench/common/error.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

namespace fs = std::filesystem;

std::string AllText(const Request& r) {
  std::string s;
  for (const auto& p : r.user_content) {
    if (!p.is_image()) s += p.text;
  }
  return s;
}

int Images(const Request& r) {
  int n = 0;
  for (const auto& p : r.user_content) n += p.is_image();
  return n;
}

TEST(PromptsTest, LoadsEveryPromptWithHashes) {
  const PromptSet set = PromptSet::Load();
  for (const char* name : {"selection_fixation", "selection_tools", "internal_fixation",
                           "internal_tools", "external"}) {
    ASSERT_TRUE(set.hashes().count(name)) << name;
    EXPECT_EQ(set.hashes().at(name).size(), 64u);
  }
}

TEST(PromptsTest, FixationFollowsFigure3) {
  const PromptSet set = PromptSet::Load();
  PromptInputs in = testing::FixationInputs();
  in.instruction = "Move a \"little\" more to the left & <up>";
  in.feedback = {"Candidate 2 moves right, not left."};
  const Request r = set.Render("selection_fixation", Role::kSelectFixation, in);
  for (const char* section : {"Task:", "Background information:", "Input description:",
                              "Chain of thought:", "Output format:"}) {
    EXPECT_NE(r.system_prompt.find(section), std::string::npos) << section;
  }
  EXPECT_NE(r.system_prompt.find("- Front = -z, Back = +z, Left = +x, Right = -x, Up = +y, "
                                 "Down = -y"),
            std::string::npos);
  EXPECT_NE(r.system_prompt.find("The displacement is at least 10 percent of the total travel "
                                 "range"),
            std::string::npos);
  EXPECT_NE(r.system_prompt.find("[(position[x, y, z], orientation[qx, qy, qz, qw])]"),
            std::string::npos);
  const std::string user = AllText(r);
  EXPECT_NE(user.find("Move a \"little\" more to the left & <up>"), std::string::npos)
      << "no HTML escaping";
  EXPECT_NE(user.find("id 3: (position[0.080, 0.050, 0.303], orientation[0.000, 0.707, 0.000, "
                      "0.707])"),
            std::string::npos)
      << user;
  EXPECT_NE(user.find("Current object: (position[0.120"), std::string::npos);
  EXPECT_NE(user.find("Candidate 2 moves right"), std::string::npos);
  EXPECT_NE(user.find("Instruction: Move to the left. Executed: grasp 3"), std::string::npos);
  EXPECT_EQ(Images(r), 1);
  EXPECT_TRUE(r.user_content[1].is_image());
  EXPECT_EQ(r.allowed_ids.size(), 15u);
  EXPECT_EQ(r.template_name, "selection_fixation");
  EXPECT_EQ(r.template_hash, set.hashes().at("selection_fixation"));
  EXPECT_EQ(r.schema_name, "fixation_selection");
}

TEST(PromptsTest, ToolsFollowFigure4) {
  const PromptSet set = PromptSet::Load();
  const Request r = set.Render("selection_tools", Role::kSelectTools, testing::ToolInputs());
  EXPECT_NE(r.system_prompt.find("- hex_4mm: electric screwdriver with a 4 mm hex bit"),
            std::string::npos);
  EXPECT_NE(r.system_prompt.find("Chain of thought:\nNone"), std::string::npos);
  const std::string user = AllText(r);
  EXPECT_NE(user.find("[hex_2mm, hex_2.5mm, hex_3mm, hex_4mm, hex_5mm, hex_6mm]"),
            std::string::npos)
      << user;
  EXPECT_NE(user.find("Current object: hex_4mm"), std::string::npos);
  EXPECT_EQ(r.allowed_ids.size(), 6u);
}

TEST(PromptsTest, CorrectionModelsFollowFigure5) {
  const PromptSet set = PromptSet::Load();
  PromptInputs in = testing::FixationInputs();
  in.proposal.ids = {"10", "11", "12"};
  in.proposal.reason = "they move left";
  const Request internal = set.Render("internal_fixation", Role::kInternal, in);
  EXPECT_NE(internal.system_prompt.find("output NO and briefly explain why"), std::string::npos);
  EXPECT_NE(AllText(internal).find("New grasp 2: 11"), std::string::npos);
  EXPECT_NE(AllText(internal).find("<figure_1>This is the current environmental information."),
            std::string::npos);
  EXPECT_EQ(internal.allowed_ids.size(), 15u);

  PromptInputs tools = testing::ToolInputs();
  tools.proposal.tool = "hex_5mm";
  EXPECT_NE(AllText(set.Render("internal_tools", Role::kInternal, tools)).find("New tool: hex_5mm"),
            std::string::npos);

  PromptInputs ext;
  ext.instruction = "Move to the left";
  ext.before_image = testing::TestImage(5);
  ext.after_image = testing::TestImage(6);
  const Request e = set.Render("external", Role::kExternal, ext);
  ASSERT_EQ(Images(e), 2);
  std::vector<const Image*> order;
  for (const auto& p : e.user_content) {
    if (p.is_image()) order.push_back(p.image.get());
  }
  EXPECT_EQ(order[0], ext.before_image.get());
  EXPECT_EQ(order[1], ext.after_image.get());
  EXPECT_NE(e.system_prompt.find("error detection of performed preparatory movement"),
            std::string::npos);
  // a missing image is an error, never a silently text-only prompt
  ext.after_image.reset();
  EXPECT_THROW(set.Render("external", Role::kExternal, ext), InputError);
}

TEST(PromptsTest, BadTemplatesAndHashChanges) {
  const fs::path dir = fs::path(RB_BINARY_DIR) / "vlm_prompts_test";
  fs::remove_all(dir);
  fs::copy(fs::path(RB_SOURCE_DIR) / "prompts", dir);
  const std::string before = PromptSet::Load(dir).hashes().at("external");
  std::ofstream(dir / "external.user.mustache", std::ios::app) << "\nextra line\n";
  EXPECT_NE(PromptSet::Load(dir).hashes().at("external"), before);
  std::ofstream(dir / "external.user.mustache") << "{{#unclosed}} oops";
  try {
    PromptSet::Load(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("external.user.mustache"), std::string::npos);
  }
  fs::remove(dir / "external.user.mustache");
  EXPECT_THROW(PromptSet::Load(dir), InputError);
}

}  // namespace
}  // namespace replanbench::vlm
