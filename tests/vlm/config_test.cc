#include "replanbench/vlm/config.h"

#include <gtest/gtest.h>

#include <fstream>

#include "replanbench/common/error.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/synthetic.h"

namespace replanbench::vlm {
namespace {

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(RB_BINARY_DIR) / "vlm_test_tmp";
  std::filesystem::create_directories(dir);
  const auto file = dir / name;
  std::ofstream(file) << text;
  return file;
}

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const std::filesystem::path kConfigs = std::filesystem::path(RB_SOURCE_DIR) / "configs/vlm.json";

TEST(VlmConfigTest, ShippedFileHasThePaperColumns) {
  const auto all = LoadVlmConfigs(kConfigs);
  const VlmConfig& o4 = all.at("o4-mini");
  EXPECT_EQ(o4.provider, Provider::kOpenAi);
  EXPECT_EQ(o4.reasoning_effort.value(), "medium");
  EXPECT_EQ(o4.max_output_tokens.value(), 100000);
  EXPECT_FALSE(o4.temperature);
  EXPECT_EQ(o4.api_key_env, "OPENAI_API_KEY");
  const VlmConfig& medium = all.at("5.4-mini-medium");
  EXPECT_EQ(medium.max_output_tokens.value(), 128000);
  EXPECT_TRUE(medium.reasoning());
  const VlmConfig& none = all.at("5.4-mini-none");
  EXPECT_EQ(none.reasoning_effort.value(), "none");
  EXPECT_DOUBLE_EQ(none.temperature.value(), 0.1);
  EXPECT_FALSE(none.reasoning());
  EXPECT_EQ(none.model, medium.model);  // the same snapshot, as in the paper
  EXPECT_EQ(all.at("o4-mini-responses").api, Api::kResponses);
  EXPECT_EQ(all.at("ollama-qwen2.5vl-7b").provider, Provider::kOllama);
  EXPECT_EQ(all.at("synthetic-o4-mini").profile, "o4-mini");
}

TEST(VlmConfigTest, UnknownKeyIsAnErrorNamingTheKey) {
  const auto f = WriteTemp("unknown_key.json", R"({"m": {"provider": "vllm",
      "base_url": "http://127.0.0.1:8000/v1", "model": "x", "temprature": 0.1}})");
  const std::string e = ErrorOf([&] { LoadVlmConfigs(f); });
  EXPECT_NE(e.find("temprature"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown_key.json"), std::string::npos) << e;
}

TEST(VlmConfigTest, BadValuesAreErrorsNamingThePath) {
  struct Case {
    std::string body, expect;
  } cases[] = {
      {R"({"m": {"provider": "azure", "base_url": "http://x/v1", "model": "x"}})", "$.m.provider"},
      {R"({"m": {"provider": "vllm", "base_url": "x/v1", "model": "x"}})", "base_url"},
      {R"({"m": {"provider": "vllm", "base_url": "http://x/v1"}})", "$.m.model"},
      {R"({"m": {"provider": "openai", "base_url": "http://x/v1", "model": "x"}})", "api_key_env"},
      {R"({"m": {"provider": "openai", "base_url": "http://x/v1", "model": "o4-mini",
          "api_key_env": "K", "reasoning_effort": "medium", "temperature": 0.2}})",
       "temperature"},
      {R"({"m": {"provider": "ollama", "base_url": "http://x/v1", "model": "x",
          "api": "responses"}})",
       "$.m.api"},
      {R"({"m": {"provider": "vllm", "base_url": "http://x/v1", "model": "x",
          "reasoning_effort": "extreme"}})",
       "reasoning_effort"},
      {R"({"m": {"provider": "vllm", "base_url": "http://x/v1", "model": "x",
          "max_retries": 50}})",
       "max_retries"},
      {R"({"m": {"provider": "synthetic"}})", "profile"},
      {R"({"m": {"provider": "vllm", "base_url": "http://x/v1", "model": "x",
          "timeout_s": -5}})",
       "$.m.timeout_s: expected a positive number of seconds, found -5"},
      {R"({"m": {"provider": "vllm", "base_url": "http://x/v1", "model": "x",
          "connect_timeout_s": 0}})",
       "expected a positive number of seconds, found 0"},
      {R"({"m": {"provider": "vllm", "base_url": "http://127.0.0.1:99999/v1", "model": "x"}})",
       "a URL whose port is in 1-65535, found \"http://127.0.0.1:99999/v1\""},
      {R"({"m": {"provider": "vllm", "base_url": "http://127.0.0.1:0/v1", "model": "x"}})",
       "a URL whose port is in 1-65535"},
      {R"({"m": {"provider": "vllm", "base_url": "http://127.0.0.1:/v1", "model": "x"}})",
       "a URL whose port is in 1-65535"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const auto f = WriteTemp("bad_" + std::to_string(i++) + ".json", c.body);
    const std::string e = ErrorOf([&] { LoadVlmConfigs(f); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.body << " -> " << e;
  }
}

TEST(VlmConfigTest, PortsInRangeAndIpv6LiteralsAreAccepted) {
  const auto f = WriteTemp("ports_ok.json", R"({
      "a": {"provider": "vllm", "base_url": "http://127.0.0.1:65535/v1", "model": "x"},
      "b": {"provider": "vllm", "base_url": "http://[::1]:8000/v1", "model": "x"},
      "c": {"provider": "vllm", "base_url": "https://example.org/v1", "model": "x"}})");
  EXPECT_EQ(LoadVlmConfigs(f).size(), 3u);
}

// the --vlm resolver takes "oracle" and "synthetic:..." before any file: such an entry could
// never be reached, so the file is refused naming the key
TEST(VlmConfigTest, ReservedNamesAreRefused) {
  for (const char* name : {"oracle", "synthetic:o4-mini", "synthetic:"}) {
    const auto f = WriteTemp("reserved.json", std::string(R"({")") + name +
                                                  R"(": {"provider": "vllm",
        "base_url": "http://127.0.0.1:8000/v1", "model": "x"}})");
    const std::string e = ErrorOf([&] { LoadVlmConfigs(f); });
    EXPECT_NE(e.find("reserved.json"), std::string::npos) << e;
    EXPECT_NE(e.find("$." + std::string(name)), std::string::npos) << e;
    EXPECT_NE(e.find("built in"), std::string::npos) << e;
    // also when the spec names the built-in model: the file is not silently shadowed
    const std::string shadowed = ErrorOf([&] { ParseVlmSpec("oracle", f); });
    EXPECT_NE(shadowed.find("reserved.json"), std::string::npos) << shadowed;
  }
}

TEST(VlmConfigTest, SyntheticSpecNeedsNoFile) {
  const VlmConfig c = ParseVlmSpec("synthetic:5.4-mini-none");
  EXPECT_EQ(c.provider, Provider::kSynthetic);
  EXPECT_EQ(c.profile, "5.4-mini-none");
  EXPECT_NE(ErrorOf([] { ParseVlmSpec("synthetic:"); }), "");
}

TEST(VlmConfigTest, ASweepPointSetsProfileParameters) {
  const VlmConfig c = ParseVlmSpec("synthetic:o4-mini{fn_logit_base=-1.5,p_repair=0.25}");
  EXPECT_EQ(c.name, "synthetic:o4-mini{fn_logit_base=-1.5,p_repair=0.25}");
  EXPECT_EQ(c.profile, "o4-mini");
  EXPECT_EQ(c.model, "synthetic/o4-mini");
  const std::vector<std::pair<std::string, double>> overrides = {{"fn_logit_base", -1.5},
                                                                 {"p_repair", 0.25}};
  EXPECT_EQ(c.profile_overrides, overrides);
  const std::string unknown = ErrorOf([] { ParseVlmSpec("synthetic:o4-mini{fn_logit=1}"); });
  EXPECT_NE(unknown.find("found \"fn_logit\""), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("fn_logit_base"), std::string::npos) << unknown;
  const std::string text = ErrorOf([] { ParseVlmSpec("synthetic:o4-mini{fn_logit_base=low}"); });
  EXPECT_NE(text.find("is not a number"), std::string::npos) << text;
  // the synthetic client plays the profile with the parameter set; a bad value is refused
  EXPECT_NE(ErrorOf([] {
              MakeClient(ParseVlmSpec("synthetic:o4-mini{p_opposite=2}"));
            }).find("expected a probability in [0, 1] for p_opposite, found 2"),
            std::string::npos);
}

TEST(VlmConfigTest, UnknownNameListsTheKnownOnes) {
  const std::string e = ErrorOf([] { ParseVlmSpec("gpt-9", kConfigs); });
  EXPECT_NE(e.find("gpt-9"), std::string::npos);
  EXPECT_NE(e.find("o4-mini"), std::string::npos);
  EXPECT_EQ(ParseVlmSpec("5.4-mini-none", kConfigs).name, "5.4-mini-none");
}

}  // namespace
}  // namespace replanbench::vlm
