#include "replanbench/grasp/tools.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "replanbench/common/error.h"
#include "replanbench/sim/world.h"

namespace replanbench::grasp {
namespace {

TEST(ToolsTest, CatalogueHasSixDriversInTheirSlots) {
  const auto cell = sim::World::LoadCell();
  const auto tools = ToolCatalogue(cell->model(), "cell");
  ASSERT_EQ(tools.size(), 6u);
  std::set<int> slots;
  std::set<std::string> sites;
  for (const auto& t : tools) {
    slots.insert(t.slot);
    sites.insert(t.slot_site);
    EXPECT_EQ(t.slot_site, "slot_" + std::to_string(t.slot)) << t.name;
    EXPECT_GE(t.body, 0) << t.name;
    EXPECT_FALSE(t.colour.empty()) << t.name;
  }
  EXPECT_EQ(slots.size(), 6u);
  EXPECT_EQ(sites.size(), 6u);
  // ordered by size, as the tool prompt lists them
  const double sizes[] = {2.0, 2.5, 3.0, 4.0, 5.0, 6.0};
  for (std::size_t i = 0; i < tools.size(); ++i) EXPECT_DOUBLE_EQ(tools[i].hex_mm, sizes[i]);
  EXPECT_EQ(tools[1].name, "driver_2_5");
}

TEST(ToolsTest, AModelWithoutTheStandNamesTheMissingSlot) {
  const auto world = sim::World::LoadXmlString(
      "<mujoco><worldbody><site name='slot_0'/></worldbody></mujoco>", "no_stand.xml");
  try {
    ToolCatalogue(world->model(), "no_stand.xml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_stand.xml: no site named 'slot_1'"), std::string::npos)
        << e.what();
  }
}

TEST(ToolsTest, ColourNameIsTheNearestPaletteEntry) {
  const float red[] = {0.9f, 0.05f, 0.05f};
  const float yellow[] = {1.0f, 0.85f, 0.0f};
  const float white[] = {1.0f, 1.0f, 1.0f};
  const float black[] = {0.0f, 0.0f, 0.0f};
  const float blue[] = {0.0f, 0.2f, 0.9f};
  EXPECT_EQ(ColourName(red), "red");
  EXPECT_EQ(ColourName(yellow), "yellow");
  EXPECT_EQ(ColourName(white), "white");
  EXPECT_EQ(ColourName(black), "black");
  EXPECT_EQ(ColourName(blue), "blue");
}

}  // namespace
}  // namespace replanbench::grasp
