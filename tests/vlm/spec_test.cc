// Every configuration's request bodies, on both APIs, validate against OpenAI's OpenAPI spec
// (tests/vlm/validate_requests.py, with python3-jsonschema from scripts/setup; skipped with a
// message only when no validator module is installed). The spec is $RB_OPENAPI_SPEC, else the
// committed subset tests/data/openapi/openai-subset.json (the request/response schemas and all
// they reference, cut from the official spec by scripts/extract_openapi_subset.py; a test checks
// its source hash against ../shared/reference/openai-openapi.json where that file exists).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>

#include "replanbench/common/hash.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"
#include "replanbench/vlm/synthetic.h"
#include "replanbench/vlm/wire.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The committed subset of OpenAI's official spec (scripts/extract_openapi_subset.py), or the
// file RB_OPENAPI_SPEC names (the full spec works too).
fs::path FindSpec() {
  if (const char* env = std::getenv("RB_OPENAPI_SPEC")) return env;
  return fs::path(RB_SOURCE_DIR) / "tests" / "data" / "openapi" / "openai-subset.json";
}

// The full spec, where this checkout has the reference folder beside it.
std::optional<fs::path> FullSpec() {
  const fs::path root = RB_SOURCE_DIR;
  for (const fs::path& p : {root / ".." / "shared" / "reference" / "openai-openapi.json",
                            root / "shared" / "reference" / "openai-openapi.json"}) {
    if (fs::exists(p)) return p;
  }
  return std::nullopt;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(SpecTest, CommittedSubsetComesFromTheOfficialSpec) {
  const json subset = json::parse(ReadFile(FindSpec()));
  ASSERT_TRUE(subset.contains("x-replanbench-subset")) << FindSpec();
  const std::string recorded = subset["x-replanbench-subset"]["source_sha256"];
  EXPECT_EQ(recorded.size(), 64u);
  for (const char* root : {"CreateChatCompletionRequest", "CreateChatCompletionResponse",
                           "CreateResponse", "Response"}) {
    EXPECT_TRUE(subset["components"]["schemas"].contains(root)) << root;
  }
  const auto full = FullSpec();
  if (!full)
    GTEST_SKIP() << "the full spec is not beside this checkout; the subset's hash says "
                    "which one it came from";
  EXPECT_EQ(Sha256Hex(ReadFile(*full)), recorded)
      << *full << " changed: rerun scripts/extract_openapi_subset.py";
}

std::vector<Request> AllRoles() {
  const PromptSet set = PromptSet::Load();
  std::vector<Request> out;
  PromptInputs fix = testing::FixationInputs();
  out.push_back(set.Render("selection_fixation", Role::kSelectFixation, fix));
  fix.proposal.ids = {"1", "2", "3"};
  out.push_back(set.Render("internal_fixation", Role::kInternal, fix));
  PromptInputs tools = testing::ToolInputs();
  out.push_back(set.Render("selection_tools", Role::kSelectTools, tools));
  tools.proposal.tool = "hex_5mm";
  out.push_back(set.Render("internal_tools", Role::kInternal, tools));
  PromptInputs ext;
  ext.instruction = "Move to the left";
  ext.before_image = testing::TestImage(8, 16, 12);
  ext.after_image = testing::TestImage(9, 16, 12);
  out.push_back(set.Render("external", Role::kExternal, ext));
  return out;
}

TEST(SpecTest, RequestBodiesValidateAgainstOpenApi) {
  const fs::path spec = FindSpec();
  if (!fs::exists(spec)) GTEST_SKIP() << "OpenAI OpenAPI spec not found at " << spec;
  const fs::path dir = fs::path(RB_BINARY_DIR) / "vlm_spec_bodies";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto configs = LoadVlmConfigs(fs::path(RB_SOURCE_DIR) / "configs/vlm.json");
  const auto profiles = LoadSyntheticProfiles();
  const std::vector<Request> requests = AllRoles();
  int n = 0, chat = 0, responses = 0;
  auto write = [&](const std::string& schema, const json& body) {
    char name[32];
    std::snprintf(name, sizeof name, "%04d.json", n++);
    std::ofstream(dir / name) << json{{"schema", schema}, {"body", body}}.dump();
  };
  for (const auto& [name, config] : configs) {
    for (Api api : {Api::kChat, Api::kResponses}) {
      VlmConfig c = config;
      c.api = api;
      if (api == Api::kResponses && !ProfileOf(c.provider).supports_responses) continue;
      if (api == Api::kResponses && c.provider == Provider::kSynthetic) continue;
      for (const Request& r : requests) {
        const WireRequest w = BuildWireRequest(c, r);
        write(api == Api::kChat ? "CreateChatCompletionRequest" : "CreateResponse", w.body);
        (api == Api::kChat ? chat : responses)++;
      }
    }
  }
  // the synthetic models' wire answers are valid chat completion responses too
  int synthetic = 0;
  for (const auto& [name, p] : profiles) {
    for (const Request& r : requests) {
      Request with_oracle = r;
      with_oracle.oracle = testing::FixationOracle();
      with_oracle.oracle->expected_tool = "hex_5mm";
      for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        write("CreateChatCompletionResponse",
              json::parse(SyntheticAnswer(p, with_oracle, seed).body));
        ++synthetic;
      }
    }
  }
  std::printf(
      "spec validation: %d chat request bodies, %d responses request bodies, %d "
      "synthetic response bodies\n",
      chat, responses, synthetic);
  const std::string cmd = "python3 \"" + std::string(RB_SOURCE_DIR) +
                          "/tests/vlm/validate_requests.py\" \"" + spec.string() + "\" \"" +
                          dir.string() + "\"";
  const int status = std::system(cmd.c_str());
  ASSERT_NE(status, -1);
  const int code = WEXITSTATUS(status);
  if (code == 77) GTEST_SKIP() << "validator skipped (see its message above)";
  EXPECT_EQ(code, 0) << "request bodies invalid against " << spec;
  EXPECT_GT(chat, 0);
  EXPECT_GT(responses, 0);

  // negative controls: the validator must reject bodies that break the spec
  const fs::path bad = fs::path(RB_BINARY_DIR) / "vlm_spec_bad_bodies";
  fs::remove_all(bad);
  fs::create_directories(bad);
  const json bad_bodies[] = {
      {{"schema", "CreateChatCompletionRequest"},
       {"body",
        {{"model", "x"},
         {"messages",
          {{{"role", "user"},
            {"content", {{{"type", "image_url"}, {"image_url", {{"detail", "auto"}}}}}}}}}}}},
      {{"schema", "CreateChatCompletionRequest"},
       {"body",
        {{"model", "x"},
         {"messages", {{{"role", "user"}, {"content", "hi"}}}},
         {"reasoning_effort", "extreme"}}}},
      {{"schema", "CreateResponse"},
       {"body",
        {{"model", "x"},
         {"input", "hi"},
         {"text", {{"format", {{"type", "json_schema"}, {"schema", json::object()}}}}}}}},
  };
  int i = 0;
  for (const json& b : bad_bodies) std::ofstream(bad / (std::to_string(i++) + ".json")) << b.dump();
  const std::string bad_cmd = "python3 \"" + std::string(RB_SOURCE_DIR) +
                              "/tests/vlm/validate_requests.py\" \"" + spec.string() + "\" \"" +
                              bad.string() + "\" > /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad_cmd.c_str())), 1) << "the validator accepts bad bodies";
}

}  // namespace
}  // namespace replanbench::vlm
