// The libcurl backend against a loopback OpenAI-compatible server: success, retries, timeouts,
// refused connections, bad bodies, truncation, refusals and every provider's error shape.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/loopback_server.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;
using Reply = LoopbackServer::HttpReply;

constexpr const char* kKeyEnv = "RB_VLM_HTTP_TEST_KEY";
constexpr const char* kKey = "sk-loopback-test-key-0123456789";

std::string ChatBody(const std::string& content, const std::string& finish = "stop",
                     const json& refusal = nullptr) {
  return json{{"id", "c1"},
              {"object", "chat.completion"},
              {"created", 1},
              {"model", "loopback-model"},
              {"system_fingerprint", "fp_loop"},
              {"choices",
               {{{"index", 0},
                 {"logprobs", nullptr},
                 {"message", {{"role", "assistant"}, {"content", content}, {"refusal", refusal}}},
                 {"finish_reason", finish}}}},
              {"usage",
               {{"prompt_tokens", 100},
                {"completion_tokens", 30},
                {"total_tokens", 130},
                {"completion_tokens_details", {{"reasoning_tokens", 12}}}}}}
      .dump();
}

const std::string kVerdictYes = R"({"verdict": "YES", "reason": "moved left"})";

Reply Ok(const std::string& content) {
  Reply r;
  r.body = ChatBody(content);
  return r;
}

Reply Status(int status, const std::string& body, std::map<std::string, std::string> h = {}) {
  Reply r;
  r.status = status;
  r.body = body;
  r.headers = std::move(h);
  return r;
}

class HttpTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv(kKeyEnv, kKey, 1); }

  VlmConfig Config(const std::string& base_url, Provider p = Provider::kOpenAi) {
    VlmConfig c;
    c.name = "loopback";
    c.source = "http_test";
    c.provider = p;
    c.base_url = base_url;
    c.model = "loopback-model";
    c.api_key_env = kKeyEnv;
    c.timeout_s = 0.25;
    c.connect_timeout_s = 0.25;
    c.max_retries = 2;
    c.max_output_tokens = 256;
    return c;
  }

  ClientOptions Options() {
    ClientOptions o;
    o.seed = 7;
    o.sleep = [this](double s) { sleeps_.push_back(s); };
    return o;
  }

  static Request ExternalRequest() {
    static const PromptSet prompts = PromptSet::Load();
    PromptInputs in;
    in.instruction = "Move a little more to the left";
    in.before_image = testing::TestImage(3);
    in.after_image = testing::TestImage(4);
    return prompts.Render("external", Role::kExternal, in);
  }

  // a server answering from a script, one reply per request
  std::unique_ptr<LoopbackServer> Serve(std::vector<Reply> script) {
    auto shared = std::make_shared<std::vector<Reply>>(std::move(script));
    auto next = std::make_shared<std::atomic<std::size_t>>(0);
    return std::make_unique<LoopbackServer>([shared, next](const LoopbackServer::HttpRequest&) {
      const std::size_t i = (*next)++;
      return i < shared->size() ? (*shared)[i] : Status(500, "script exhausted");
    });
  }

  std::vector<double> sleeps_;
};

TEST_F(HttpTest, Success) {
  auto server = Serve({Ok(kVerdictYes)});
  auto client = MakeClient(Config(server->base_url()), Options());
  const Response r = client->Call(ExternalRequest());
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.answer.verdict, Verdict::kYes);
  EXPECT_EQ(r.http_attempts, 1);
  EXPECT_EQ(r.http_status, 200);
  EXPECT_EQ(r.usage.reasoning_tokens, 12);
  EXPECT_EQ(r.model, "loopback-model");
  EXPECT_EQ(r.system_fingerprint, "fp_loop");
  EXPECT_FALSE(r.latency_modelled);
  EXPECT_GT(r.latency_s, 0.0);
  const auto got = server->received();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].path, "/v1/chat/completions");
  EXPECT_EQ(got[0].headers.at("authorization"), std::string("Bearer ") + kKey);
  EXPECT_EQ(got[0].headers.at("content-type"), "application/json");
  const json body = json::parse(got[0].body);
  EXPECT_EQ(body["messages"][1]["content"].size(), 5u);  // text, image, text, image, text
}

TEST_F(HttpTest, RateLimitHonoursRetryAfter) {
  const std::string e429 = R"({"error": {"message": "Rate limit reached", "type": "requests",
      "param": null, "code": "rate_limit_exceeded"}})";
  auto server = Serve({Status(429, e429, {{"retry-after", "3"}}),
                       Status(429, e429, {{"retry-after-ms", "250"}}), Ok(kVerdictYes)});
  auto client = MakeClient(Config(server->base_url()), Options());
  const Response r = client->Call(ExternalRequest());
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.http_attempts, 3);
  ASSERT_EQ(sleeps_.size(), 2u);
  EXPECT_DOUBLE_EQ(sleeps_[0], 3.0);
  EXPECT_DOUBLE_EQ(sleeps_[1], 0.25);
}

TEST_F(HttpTest, ServerErrorThenSuccessBacksOffWithJitter) {
  auto server = Serve({Status(500, R"({"error": {"message": "oops", "type": "server_error"}})"),
                       Status(503, "Service Unavailable"), Ok(kVerdictYes)});
  auto client = MakeClient(Config(server->base_url()), Options());
  const Response r = client->Call(ExternalRequest());
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.http_attempts, 3);
  ASSERT_EQ(sleeps_.size(), 2u);
  EXPECT_GE(sleeps_[0], 0.375);
  EXPECT_LE(sleeps_[0], 0.5);
  EXPECT_GE(sleeps_[1], 0.75);
  EXPECT_LE(sleeps_[1], 1.0);
}

TEST_F(HttpTest, RetriesAreBoundedAndReported) {
  auto server = Serve({Status(500, "e1"), Status(502, "e2"), Status(500, "e3"), Ok(kVerdictYes)});
  auto client = MakeClient(Config(server->base_url()), Options());
  const Response r = client->Call(ExternalRequest());
  EXPECT_EQ(r.outcome, Outcome::kHttpError);
  EXPECT_EQ(r.http_attempts, 3);
  EXPECT_EQ(r.http_status, 500);
  EXPECT_NE(r.error.find("e3"), std::string::npos);
}

TEST_F(HttpTest, ClientErrorsAndShouldRetryFalseAreNotRetried) {
  auto server = Serve({Status(400, R"({"error": {"message": "Unsupported parameter: 'temperature'",
      "type": "invalid_request_error", "param": "temperature", "code": "unsupported_parameter"}})"),
                       Status(500, "no", {{"x-should-retry", "false"}})});
  auto client = MakeClient(Config(server->base_url()), Options());
  Response r = client->Call(ExternalRequest());
  EXPECT_EQ(r.outcome, Outcome::kHttpError);
  EXPECT_EQ(r.http_attempts, 1);
  EXPECT_NE(r.error.find("unsupported_parameter"), std::string::npos) << r.error;
  r = client->Call(ExternalRequest());
  EXPECT_EQ(r.http_attempts, 1);
  EXPECT_TRUE(sleeps_.empty());
}

TEST_F(HttpTest, StalledResponseHitsTheTimeout) {
  Reply stall = Ok(kVerdictYes);
  stall.stall_s = 0.6;
  auto server = Serve({stall});
  VlmConfig c = Config(server->base_url());
  c.timeout_s = 0.15;
  c.max_retries = 0;
  auto client = MakeClient(c, Options());
  const Response r = client->Call(ExternalRequest());
  EXPECT_EQ(r.outcome, Outcome::kTransport);
  EXPECT_NE(r.error.find("imeout"), std::string::npos) << r.error;
}

TEST_F(HttpTest, ConnectionRefusedIsRetriedThenTransport) {
  int port = 0;
  {
    LoopbackServer closed([](const LoopbackServer::HttpRequest&) { return Reply{}; });
    port = closed.port();
  }
  auto client = MakeClient(Config("http://127.0.0.1:" + std::to_string(port) + "/v1"), Options());
  const Response r = client->Call(ExternalRequest());
  EXPECT_EQ(r.outcome, Outcome::kTransport);
  EXPECT_EQ(r.http_attempts, 3);
  EXPECT_EQ(sleeps_.size(), 2u);
  EXPECT_EQ(r.error.find(kKey), std::string::npos);
}

TEST_F(HttpTest, NonJsonBody) {
  Reply html;
  html.body = "<html><body>502 Bad Gateway</body></html>";
  html.content_type = "text/html";
  auto server = Serve({html});
  auto client = MakeClient(Config(server->base_url()), Options());
  const Response r = client->Call(ExternalRequest());
  EXPECT_EQ(r.outcome, Outcome::kHttpError);
  EXPECT_NE(r.error.find("not a JSON object"), std::string::npos) << r.error;
}

TEST_F(HttpTest, TruncatedRefusalAndFilter) {
  Reply truncated, refusal, filtered;
  truncated.body = ChatBody(R"({"verdict": "Y)", "length");
  refusal.body = ChatBody("", "stop", "I'm sorry, I can't assist with that.");
  filtered.body = ChatBody("", "content_filter");
  auto server = Serve({truncated, refusal, filtered});
  auto client = MakeClient(Config(server->base_url()), Options());
  EXPECT_EQ(client->Call(ExternalRequest()).outcome, Outcome::kTruncated);
  const Response r = client->Call(ExternalRequest());
  EXPECT_EQ(r.outcome, Outcome::kRefusal);
  EXPECT_NE(r.error.find("can't assist"), std::string::npos);
  EXPECT_EQ(client->Call(ExternalRequest()).outcome, Outcome::kContentFilter);
}

TEST_F(HttpTest, ProviderErrorShapesOverHttp) {
  struct Case {
    Provider provider;
    int status;
    std::string body;
    std::string expect;
  } cases[] = {
      {Provider::kOpenAi, 401, R"({"error": {"message": "Incorrect API key provided",
          "type": "invalid_request_error", "param": null, "code": "invalid_api_key"}})",
       "invalid_api_key"},
      {Provider::kVllm, 400, R"({"object": "error", "message": "At most 1 image(s) may be provided",
          "type": "BadRequestError", "param": null, "code": 400})",
       "At most 1 image"},
      {Provider::kOllama, 404, R"({"error": {"message": "model \"qwen2.5vl:7b\" not found",
          "type": "api_error", "param": null, "code": null}})",
       "not found"},
      {Provider::kLlamaCpp, 500, R"({"error": {"code": 500,
          "message": "image input is not supported - hint: you may need to provide the mmproj",
          "type": "server_error"}})",
       "mmproj"},
      {Provider::kLmStudio, 400,
       R"x({"error": "Unexpected endpoint or method. (POST /v1/chat/completions)"})x",
       "Unexpected endpoint"},
  };
  for (const auto& c : cases) {
    auto server =
        Serve({Status(c.status, c.body), Status(c.status, c.body), Status(c.status, c.body)});
    VlmConfig cfg = Config(server->base_url(), c.provider);
    if (c.provider != Provider::kOpenAi) cfg.api_key_env.clear();
    auto client = MakeClient(cfg, Options());
    const Response r = client->Call(ExternalRequest());
    EXPECT_EQ(r.outcome, Outcome::kHttpError) << ProviderName(c.provider);
    EXPECT_EQ(r.http_status, c.status);
    EXPECT_NE(r.error.find(c.expect), std::string::npos)
        << ProviderName(c.provider) << ": " << r.error;
    if (c.provider != Provider::kOpenAi) {
      EXPECT_EQ(server->received()[0].headers.count("authorization"), 0u);
    }
  }
}

TEST_F(HttpTest, ResponsesApiOverHttp) {
  const json body = {{"id", "resp_1"},
                     {"object", "response"},
                     {"status", "completed"},
                     {"model", "m"},
                     {"output",
                      {{{"type", "message"},
                        {"role", "assistant"},
                        {"content", {{{"type", "output_text"}, {"text", kVerdictYes}}}}}}},
                     {"usage", {{"input_tokens", 10}, {"output_tokens", 5}, {"total_tokens", 15}}}};
  Reply ok;
  ok.body = body.dump();
  auto server = Serve({ok});
  VlmConfig c = Config(server->base_url());
  c.api = Api::kResponses;
  auto client = MakeClient(c, Options());
  const Response r = client->Call(ExternalRequest());
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(server->received()[0].path, "/v1/responses");
  EXPECT_EQ(json::parse(server->received()[0].body)["store"], false);
}

TEST_F(HttpTest, MissingKeyNamesTheVariableOnly) {
  auto server = Serve({Ok(kVerdictYes)});
  VlmConfig c = Config(server->base_url());
  c.api_key_env = "RB_VLM_SURELY_UNSET_KEY";
  unsetenv("RB_VLM_SURELY_UNSET_KEY");
  // when the client is made, before any request (and before a run creates its database)
  try {
    auto client = MakeClient(c, Options());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("RB_VLM_SURELY_UNSET_KEY"), std::string::npos);
  }
}

TEST(HttpBackendTest, ProvenanceNamesTheLinkedLibcurl) {
  // the HTTP client registers its library's version; common itself does not link libcurl
  EXPECT_FALSE(CollectProvenance().library_versions["libcurl"].empty());
}

}  // namespace
}  // namespace replanbench::vlm
