#include "replanbench/vlm/wire.h"

#include <gtest/gtest.h>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/rng.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

const std::map<std::string, VlmConfig>& Configs() {
  static const auto all = LoadVlmConfigs(std::filesystem::path(RB_SOURCE_DIR) / "configs/vlm.json");
  return all;
}

Request FixationRequest() {
  static const PromptSet prompts = PromptSet::Load();
  return prompts.Render("selection_fixation", Role::kSelectFixation, testing::FixationInputs());
}

TEST(WireTest, OpenAiReasoningChatBody) {
  const json b = BuildWireRequest(Configs().at("o4-mini"), FixationRequest()).body;
  EXPECT_EQ(b["model"], "o4-mini-2025-04-16");
  EXPECT_EQ(b["max_completion_tokens"], 100000);
  EXPECT_FALSE(b.contains("max_tokens"));
  EXPECT_EQ(b["reasoning_effort"], "medium");
  EXPECT_FALSE(b.contains("temperature"));
  EXPECT_EQ(b["messages"][0]["role"], "developer");
  const json& content = b["messages"][1]["content"];
  ASSERT_GE(content.size(), 3u);
  EXPECT_EQ(content[1]["type"], "image_url");
  EXPECT_TRUE(
      content[1]["image_url"]["url"].get<std::string>().starts_with("data:image/png;base64,"));
  EXPECT_EQ(b["response_format"]["type"], "json_schema");
  EXPECT_EQ(b["response_format"]["json_schema"]["strict"], true);
  EXPECT_EQ(b["response_format"]["json_schema"]["name"], "fixation_selection");
  // the image round-trips to the same pixels
  const std::string url = content[1]["image_url"]["url"];
  auto img = DecodePng(Base64Decode(std::string_view(url).substr(22)));
  ASSERT_TRUE(img);
  EXPECT_EQ(PixelHash(*img), PixelHash(*testing::FixationInputs().current_image));
}

TEST(WireTest, NonReasoningOpenAiSendsTemperatureAndSystemRole) {
  const json b = BuildWireRequest(Configs().at("5.4-mini-none"), FixationRequest()).body;
  EXPECT_EQ(b["reasoning_effort"], "none");
  EXPECT_DOUBLE_EQ(b["temperature"].get<double>(), 0.1);
  EXPECT_EQ(b["messages"][0]["role"], "system");
  EXPECT_EQ(b["max_completion_tokens"], 128000);
}

TEST(WireTest, LocalProvidersUseMaxTokensAndExplicitTemperature) {
  for (const char* name :
       {"vllm-qwen2.5-vl-7b", "ollama-qwen2.5vl-7b", "llamacpp-local", "lmstudio-local"}) {
    const json b = BuildWireRequest(Configs().at(name), FixationRequest()).body;
    EXPECT_EQ(b["max_tokens"], 2048) << name;
    EXPECT_FALSE(b.contains("max_completion_tokens")) << name;
    EXPECT_TRUE(b.contains("temperature")) << name;
    EXPECT_EQ(b["messages"][0]["role"], "system") << name;
    // always the nested response_format form
    EXPECT_TRUE(b["response_format"]["json_schema"].contains("schema")) << name;
  }
  VlmConfig c = Configs().at("ollama-qwen2.5vl-7b");
  c.temperature.reset();
  EXPECT_DOUBLE_EQ(BuildWireRequest(c, FixationRequest()).body["temperature"].get<double>(), 0.0);
}

TEST(WireTest, ResponsesApiBody) {
  const WireRequest w = BuildWireRequest(Configs().at("o4-mini-responses"), FixationRequest());
  EXPECT_EQ(w.path, "/responses");
  const json& b = w.body;
  EXPECT_TRUE(b["instructions"].get<std::string>().find("Left = +x") != std::string::npos);
  EXPECT_EQ(b["reasoning"]["effort"], "medium");
  EXPECT_EQ(b["max_output_tokens"], 100000);
  EXPECT_EQ(b["store"], false);
  EXPECT_EQ(b["text"]["format"]["type"], "json_schema");
  EXPECT_EQ(b["text"]["format"]["strict"], true);
  const json& content = b["input"][0]["content"];
  EXPECT_EQ(content[0]["type"], "input_text");
  EXPECT_EQ(content[1]["type"], "input_image");
  EXPECT_TRUE(content[1]["image_url"].is_string());
  EXPECT_FALSE(b.contains("temperature"));
}

TEST(WireTest, RequestOverridesMerge) {
  Request r = FixationRequest();
  r.settings.max_output_tokens = 512;
  r.settings.reasoning_effort = "high";
  const json b = BuildWireRequest(Configs().at("o4-mini"), r).body;
  EXPECT_EQ(b["max_completion_tokens"], 512);
  EXPECT_EQ(b["reasoning_effort"], "high");
}

TEST(WireTest, CassetteKeyIgnoresEncodingAndUrlButNotModel) {
  const Request a = FixationRequest();
  Request b = FixationRequest();  // fresh image objects with equal pixels
  VlmConfig c1 = Configs().at("o4-mini");
  VlmConfig c2 = c1;
  c2.base_url = "http://127.0.0.1:9/v1";
  EXPECT_EQ(CassetteKey(BuildWireRequest(c1, a)), CassetteKey(BuildWireRequest(c2, b)));
  const json canonical = CanonicalRequest(BuildWireRequest(c1, a));
  EXPECT_EQ(canonical.dump().find("base64"), std::string::npos);
  EXPECT_NE(canonical.dump().find("pixel_hash"), std::string::npos);
  VlmConfig c3 = c1;
  c3.model = "o4-mini";
  EXPECT_NE(CassetteKey(BuildWireRequest(c1, a)), CassetteKey(BuildWireRequest(c3, a)));
  Request d = FixationRequest();
  d.user_content[1] = ContentPart::Picture(testing::TestImage(7));
  EXPECT_NE(CassetteKey(BuildWireRequest(c1, a)), CassetteKey(BuildWireRequest(c1, d)));
  // the key straight from the request equals the key of the encoded body, on both APIs
  for (const char* name : {"o4-mini", "o4-mini-responses", "vllm-qwen2.5-vl-7b"}) {
    const VlmConfig& c = Configs().at(name);
    EXPECT_EQ(RequestKey(c, a), CassetteKey(BuildWireRequest(c, a))) << name;
    EXPECT_EQ(CanonicalRequestFor(c, a), CanonicalRequest(BuildWireRequest(c, a))) << name;
  }
  // the oracle is never part of the key
  Request e = FixationRequest();
  e.oracle = testing::FixationOracle();
  EXPECT_EQ(CassetteKey(BuildWireRequest(c1, a)), CassetteKey(BuildWireRequest(c1, e)));
}

WireResponse Ok(const std::string& body) {
  WireResponse w;
  w.status = 200;
  w.body = body;
  w.attempts = 1;
  return w;
}

std::string ChatBody(const std::string& content, const std::string& finish = "stop",
                     const json& refusal = nullptr) {
  return json{{"id", "c1"},
              {"object", "chat.completion"},
              {"created", 1},
              {"model", "o4-mini-2025-04-16"},
              {"system_fingerprint", "fp_abc"},
              {"choices",
               {{{"index", 0},
                 {"message", {{"role", "assistant"}, {"content", content}, {"refusal", refusal}}},
                 {"finish_reason", finish}}}},
              {"usage",
               {{"prompt_tokens", 1200},
                {"completion_tokens", 900},
                {"total_tokens", 2100},
                {"completion_tokens_details", {{"reasoning_tokens", 850}}}}}}
      .dump();
}

TEST(WireTest, DecodeChat) {
  Request req = FixationRequest();
  Response r = DecodeWireResponse(
      Api::kChat,
      Ok(ChatBody(R"({"new_grasp_1": 10, "new_grasp_2": 11, "new_grasp_3": 12, "reason": "x"})")),
      req);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.answer.ids, (std::vector<std::string>{"10", "11", "12"}));
  EXPECT_EQ(r.usage.reasoning_tokens, 850);
  EXPECT_EQ(r.usage.total_tokens, 2100);
  EXPECT_EQ(r.model, "o4-mini-2025-04-16");
  EXPECT_EQ(r.system_fingerprint, "fp_abc");
  EXPECT_EQ(DecodeWireResponse(Api::kChat, Ok(ChatBody("", "length")), req).outcome,
            Outcome::kTruncated);
  EXPECT_EQ(DecodeWireResponse(Api::kChat, Ok(ChatBody("", "content_filter")), req).outcome,
            Outcome::kContentFilter);
  EXPECT_EQ(DecodeWireResponse(Api::kChat, Ok(ChatBody("", "stop", "I can't help")), req).outcome,
            Outcome::kRefusal);
  EXPECT_EQ(DecodeWireResponse(Api::kChat, Ok("<html>bad gateway</html>"), req).outcome,
            Outcome::kHttpError);
  EXPECT_EQ(DecodeWireResponse(Api::kChat, Ok(R"({"object": "chat.completion"})"), req).outcome,
            Outcome::kHttpError);
}

TEST(WireTest, DecodeResponses) {
  Request req = FixationRequest();
  req.role = Role::kExternal;
  const json ok = {
      {"id", "resp_1"},
      {"object", "response"},
      {"status", "completed"},
      {"model", "o4-mini"},
      {"output",
       {{{"type", "reasoning"}, {"summary", json::array()}},
        {{"type", "message"},
         {"role", "assistant"},
         {"content",
          {{{"type", "output_text"}, {"text", R"({"verdict": "NO", "reason": "occluded"})"}}}}}}},
      {"usage",
       {{"input_tokens", 10},
        {"output_tokens", 20},
        {"total_tokens", 30},
        {"output_tokens_details", {{"reasoning_tokens", 15}}}}}};
  Response r = DecodeWireResponse(Api::kResponses, Ok(ok.dump()), req);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.answer.verdict, Verdict::kNo);
  EXPECT_EQ(r.usage.reasoning_tokens, 15);
  json inc = ok;
  inc["status"] = "incomplete";
  inc["incomplete_details"] = {{"reason", "max_output_tokens"}};
  EXPECT_EQ(DecodeWireResponse(Api::kResponses, Ok(inc.dump()), req).outcome, Outcome::kTruncated);
  json refusal = ok;
  refusal["output"][1]["content"] = {{{"type", "refusal"}, {"refusal", "no"}}};
  EXPECT_EQ(DecodeWireResponse(Api::kResponses, Ok(refusal.dump()), req).outcome,
            Outcome::kRefusal);
}

TEST(WireTest, ErrorBodiesOfEveryProvider) {
  const Request req = FixationRequest();
  struct Case {
    const char* provider;
    std::string body;
    std::string expect;
  } cases[] = {
      {"openai", R"({"error": {"message": "Rate limit reached", "type": "requests",
          "param": null, "code": "rate_limit_exceeded"}})",
       "rate_limit_exceeded"},
      {"vllm", R"({"object": "error", "message": "bad", "type": "BadRequestError",
          "param": null, "code": 400})",
       "bad"},
      {"vllm-nested", R"({"error": {"message": "too many images", "type": "BadRequestError",
          "code": 400}})",
       "code 400"},
      {"ollama", R"({"error": {"message": "model not found", "type": "api_error",
          "param": null, "code": null}})",
       "model not found"},
      {"llamacpp", R"({"error": {"code": 500, "message": "image input is not supported",
          "type": "server_error"}})",
       "image input is not supported"},
      {"lmstudio", R"({"error": "Unexpected endpoint or method."})", "Unexpected endpoint"},
      {"plain", "Internal Server Error", "Internal Server Error"},
  };
  for (const auto& c : cases) {
    WireResponse w;
    w.status = 400;
    w.body = c.body;
    const Response r = DecodeWireResponse(Api::kChat, w, req);
    EXPECT_EQ(r.outcome, Outcome::kHttpError) << c.provider;
    EXPECT_NE(r.error.find(c.expect), std::string::npos) << c.provider << ": " << r.error;
    EXPECT_NE(r.error.find("HTTP 400"), std::string::npos) << c.provider;
  }
}

}  // namespace
}  // namespace replanbench::vlm

namespace replanbench::vlm {
namespace {

// mutated response bodies of both APIs never crash the decoder
TEST(WireTest, FuzzDecoderNeverCrashes) {
  const std::string chat = ChatBody(R"({"verdict": "YES", "reason": "ok"})");
  const std::string responses =
      R"({"status": "completed", "output": [{"type": "message", "content": [{"type":)"
      R"( "output_text", "text": "{\"verdict\": \"NO\", \"reason\": \"x\"}"}]}],)"
      R"( "usage": {"input_tokens": 1, "output_tokens": 2}})";
  Request req;
  req.role = Role::kExternal;
  Rng rng(77);
  for (int i = 0; i < 5000; ++i) {
    std::string body = (i % 2 ? chat : responses);
    const int edits = 1 + static_cast<int>(rng.UniformInt(5));
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng.UniformInt(body.size());
      switch (rng.UniformInt(3)) {
        case 0:
          body[at] = static_cast<char>(rng.UniformInt(256));
          break;
        case 1:
          body.erase(at, 1 + rng.UniformInt(6));
          break;
        default:
          body = body.substr(0, at) + "{}[]\":,n0"[rng.UniformInt(9)] + body.substr(at);
          break;
      }
      if (body.empty()) body.push_back('{');
    }
    WireResponse w = Ok(body);
    const Response r = DecodeWireResponse(i % 2 ? Api::kChat : Api::kResponses, w, req);
    if (r.ok()) {
      ASSERT_NE(r.answer.verdict, Verdict::kNone);
    } else {
      ASSERT_EQ(r.answer.verdict, Verdict::kNone);
    }
  }
}

}  // namespace
}  // namespace replanbench::vlm
