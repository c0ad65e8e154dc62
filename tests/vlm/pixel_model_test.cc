#include "replanbench/vlm/pixel_model.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "replanbench/common/provenance.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

const PixelCalibration& Cal() { return DefaultPixelCalibration(); }

constexpr int kW = 640, kH = 360;

// a flat cell: grey floor and wall, a dark gripper block at (u, v)
std::shared_ptr<Image> Scene(double u, double v) {
  auto img = std::make_shared<Image>(kW, kH, 3);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      std::uint8_t* p = img->At(x, y);
      p[0] = p[1] = p[2] = static_cast<std::uint8_t>(100 + (x * 3 + y * 5) % 23);
    }
  }
  for (int y = static_cast<int>(v) - 25; y < static_cast<int>(v) + 25; ++y) {
    for (int x = static_cast<int>(u) - 9; x < static_cast<int>(u) + 9; ++x) {
      if (x < 0 || y < 0 || x >= kW || y >= kH) continue;
      std::uint8_t* p = img->At(x, y);
      // the fingers: two darker slabs below the body
      const int shade = y > v + 10 && (x < u - 3 || x > u + 3) ? 18 : 38;
      p[0] = p[1] = p[2] = static_cast<std::uint8_t>(shade);
    }
  }
  return img;
}

Request External(const std::string& instruction, std::shared_ptr<const Image> before,
                 std::shared_ptr<const Image> after) {
  PromptInputs in;
  in.instruction = instruction;
  in.before_image = std::move(before);
  in.after_image = std::move(after);
  return PromptSet::Load().Render("external", Role::kExternal, in);
}

// pixels per metre along world +y at the gripper's assumed depth
double PxPerMetre(double u, double v) {
  const PixelCamera camera(Cal(), kW, kH);
  const Vec3 p = camera.BackProject(u, v, Cal().work_distance_m);
  return (*camera.Project(p + Vec3(0, 0.01, 0)) - *camera.Project(p)).head<2>().norm() / 0.01;
}

TEST(PixelModelTest, CameraProjectsLikeMujoco) {
  const PixelCamera camera(Cal(), kW, kH);
  // the optical axis lands on the image centre; the robot's left (+y_W) is the image's right
  // (the webcam faces the robot), up (+z_W) the image's top
  const Vec3 ahead = camera.BackProject(kW / 2.0, kH / 2.0, 1.0);
  const Vec3 c = *camera.Project(ahead);
  EXPECT_NEAR(c.x(), kW / 2.0, 1e-9);
  EXPECT_NEAR(c.y(), kH / 2.0, 1e-9);
  EXPECT_NEAR(c.z(), 1.0, 1e-9);
  EXPECT_GT(camera.Project(ahead + Vec3(0, 0.1, 0))->x(), c.x() + 5);
  EXPECT_LT(camera.Project(ahead + Vec3(0, 0, 0.1))->y(), c.y() - 5);
  EXPECT_FALSE(camera.Project(Vec3(5, -0.05, 0.9)).has_value());  // behind the camera
}

TEST(PixelModelTest, CalibrationAgreesWithTheCell) {
  std::ifstream in(DataPath("models/cell_objects.xml"));
  std::stringstream xml;
  xml << in.rdbuf();
  const std::string text = xml.str();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      text, m,
      std::regex(R"re(<camera name="webcam" pos="([^"]+)" xyaxes="([^"]+)" fovy="([^"]+)")re")));
  auto numbers = [](const std::string& s) {
    std::vector<double> out;
    std::istringstream is(s);
    for (double v; is >> v;) out.push_back(v);
    return out;
  };
  const auto pos = numbers(m[1]), axes = numbers(m[2]);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(Cal().p_WC[i], pos[i]);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(Cal().xyaxes[i], axes[i]);
  EXPECT_DOUBLE_EQ(Cal().fovy_deg, std::stod(m[3]));
  for (const PixelTool& t : Cal().tools) {
    const std::regex body(
        "<body name=\"" + t.name +
        "\" pos=\"([^\"]+)\">[^<]*<freejoint[^>]*>"
        "[^<]*<inertial[^>]*>[^<]*<geom[^>]*>[^<]*<geom class=\"driver_visual\" "
        "type=\"cylinder\" pos=\"0 0 ([^ ]+)\" size=\"[^\"]+\" rgba=\"([^\"]+)\"");
    ASSERT_TRUE(std::regex_search(text, m, body)) << t.name;
    const auto p = numbers(m[1]), rgba = numbers(m[3]);
    EXPECT_DOUBLE_EQ(t.p_W_handle[0], p[0]) << t.name;
    EXPECT_DOUBLE_EQ(t.p_W_handle[1], p[1]) << t.name;
    EXPECT_NEAR(t.p_W_handle[2], p[2] + std::stod(m[2]), 1e-12) << t.name;
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(t.rgb[i], rgba[i]) << t.name;
  }
}

TEST(PixelModelTest, FixationNeedsTheGripperToMoveTheInstructedWay) {
  const double u = 380, v = 270;
  const double px = PxPerMetre(u, v) * 0.04;  // a 40 mm move along y_W
  auto before = Scene(u, v);
  // "left" is +x_I = +y_W: the image's right
  PixelVerdict r =
      PixelExternal(External("Move a little more to the left", before, Scene(u + px, v)), Cal());
  EXPECT_TRUE(r.yes) << r.reason;
  EXPECT_NEAR(r.along_m, 0.04, 0.006) << r.reason;
  r = PixelExternal(External("Go a touch more to the right", before, Scene(u + px, v)), Cal());
  EXPECT_FALSE(r.yes) << r.reason;
  // too small a move, a move across the direction, no move at all
  r = PixelExternal(External("Move a little more to the left", before, Scene(u + 2, v)), Cal());
  EXPECT_FALSE(r.yes) << r.reason;
  r = PixelExternal(External("Move a little more to the left", before, Scene(u + px, v - 14)),
                    Cal());
  EXPECT_FALSE(r.yes) << r.reason;
  r = PixelExternal(External("Move a little more to the left", before, Scene(u, v)), Cal());
  EXPECT_FALSE(r.yes) << r.reason;
  EXPECT_EQ(r.changed_px, 0);
}

// the stand with every driver in its slot, and optionally one of them at the handover pose
std::shared_ptr<Image> Stand(const std::string& held) {
  auto img = Scene(-100, -100);  // no gripper in view
  const PixelCamera camera(Cal(), kW, kH);
  auto paint = [&](const Vec3& centre, const std::array<double, 3>& rgb) {
    const Vec3 a = *camera.Project(centre + Vec3(0, -0.02, 0.09));
    const Vec3 b = *camera.Project(centre + Vec3(0, 0.02, -0.09));
    for (int y = static_cast<int>(a.y()); y <= static_cast<int>(b.y()); ++y) {
      for (int x = static_cast<int>(a.x()); x <= static_cast<int>(b.x()); ++x) {
        for (int k = 0; k < 3; ++k) img->At(x, y)[k] = static_cast<std::uint8_t>(255 * rgb[k]);
      }
    }
  };
  for (const PixelTool& t : Cal().tools) {
    const Vec3 slot(t.p_W_handle[0], t.p_W_handle[1], t.p_W_handle[2]);
    paint(t.name == held ? Vec3(0.55, -0.05, 0.0) : slot, t.rgb);
  }
  return img;
}

TEST(PixelModelTest, ToolsToldByTheirHandlesColour) {
  EXPECT_EQ(PixelHeldTool(*Stand(""), Cal()), "");
  for (const PixelTool& t : Cal().tools) EXPECT_EQ(PixelHeldTool(*Stand(t.name), Cal()), t.name);
  PixelVerdict r = PixelExternal(
      External("Pass me the driver with the 3 mm bit", Stand(""), Stand("driver_3")), Cal());
  EXPECT_TRUE(r.yes) << r.reason;
  r = PixelExternal(External("Pass me the driver with the 3 mm bit", Stand(""), Stand("driver_4")),
                    Cal());
  EXPECT_FALSE(r.yes) << r.reason;
  r = PixelExternal(External("I need a larger bit", Stand("driver_3"), Stand("driver_4")), Cal());
  EXPECT_TRUE(r.yes) << r.reason;
  r = PixelExternal(External("I need a larger bit", Stand("driver_3"), Stand("driver_2_5")), Cal());
  EXPECT_FALSE(r.yes) << r.reason;
  r = PixelExternal(External("I need a larger bit", Stand("driver_3"), Stand("")), Cal());
  EXPECT_FALSE(r.yes) << r.reason;
}

TEST(PixelModelTest, InternalChecksTheProposalFromThePromptAlone) {
  const PromptSet prompts = PromptSet::Load();
  PromptInputs in = testing::FixationInputs();
  auto verdict = [&](std::vector<std::string> ids) {
    in.proposal.ids = std::move(ids);
    const Request r = prompts.Render("internal_fixation", Role::kInternal, in);
    return PixelModelBody(r, Cal()).find(R"(\"verdict\":\"YES\")") != std::string::npos;
  };
  // range 0.14 m, at least 14 mm to the left (+x): ids 9.. move +20 mm and more
  EXPECT_TRUE(verdict({"9", "10", "11"}));
  EXPECT_FALSE(verdict({"9", "10", "6"}));  // 6 moves the wrong way
  EXPECT_FALSE(verdict({"9", "10", "8"}));  // 8 moves +10 mm only
  EXPECT_FALSE(verdict({"9", "9", "10"}));
}

// the blindness test: ground truth that lies, and wrong image evidence, change no answer
TEST(PixelModelTest, NeverReadsTheOracle) {
  const PromptSet prompts = PromptSet::Load();
  const double px = PxPerMetre(380, 270) * 0.04;
  std::vector<Request> requests;
  PromptInputs fix = testing::FixationInputs();
  requests.push_back(prompts.Render("selection_fixation", Role::kSelectFixation, fix));
  fix.proposal.ids = {"9", "10", "11"};
  requests.push_back(prompts.Render("internal_fixation", Role::kInternal, fix));
  fix.proposal.ids = {"1", "2", "3"};
  requests.push_back(prompts.Render("internal_fixation", Role::kInternal, fix));
  PromptInputs tools = testing::ToolInputs();
  requests.push_back(prompts.Render("selection_tools", Role::kSelectTools, tools));
  tools.proposal.tool = "hex_5mm";
  requests.push_back(prompts.Render("internal_tools", Role::kInternal, tools));
  requests.push_back(
      External("Move a little more to the left", Scene(380, 270), Scene(380 + px, 270)));
  requests.push_back(External("Move a little more to the left", Scene(380, 270), Scene(380, 270)));
  requests.push_back(
      External("Pass me the driver with the 3 mm bit", Stand(""), Stand("driver_3")));
  requests.push_back(External("I need a larger bit", Stand("driver_3"), Stand("driver_2")));

  Oracle lie = testing::FixationOracle();
  for (CandidateTruth& c : lie.candidates) {
    c.displacement_m = -c.displacement_m;
    c.valid = !c.valid;
  }
  lie.expected_tool = "hex_2mm";
  ImageEvidence wrong;
  wrong.target_visible_before = wrong.target_visible_after = 0.01;
  wrong.lighting_scale = 0.05;
  wrong.target_shift_px = 500;
  for (const bool succeeded : {true, false}) {
    for (Request r : requests) {
      const std::string plain = PixelModelBody(r, Cal());
      Oracle o = lie;
      o.execution_succeeded = succeeded;
      o.proposal_consistent = succeeded;
      o.visible_fraction_before = o.visible_fraction_after = succeeded ? 0.0 : 1.0;
      o.evidence = wrong;
      r.oracle = o;
      r.allowed_ids = {"none"};
      EXPECT_EQ(PixelModelBody(r, Cal()), plain) << RoleName(r.role);
    }
  }
}

TEST(PixelModelTest, AnswersThroughTheWireFormatAndParser) {
  auto client = MakeClient(ParseVlmSpec("pixel"));
  EXPECT_EQ(client->config().provider, Provider::kPixel);
  const double px = PxPerMetre(380, 270) * 0.04;
  const Response r = client->Call(
      External("Move a little more to the left", Scene(380, 270), Scene(380 + px, 270)));
  ASSERT_TRUE(r.ok()) << r.error << " " << r.raw_text;
  EXPECT_EQ(r.answer.verdict, Verdict::kYes) << r.answer.reason;
  EXPECT_TRUE(r.latency_modelled);
  EXPECT_EQ(r.model, "pixel");
}

}  // namespace
}  // namespace replanbench::vlm
