// Client overhead per call: the libcurl path against a loopback server (no model time), the
// synthetic client, the parser and the cassette key. Run: build/bench/bench_vlm.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <nlohmann/json.hpp>

#include "replanbench/vlm/answer.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/loopback_server.h"
#include "replanbench/vlm/prompts.h"
#include "replanbench/vlm/wire.h"

namespace {

using namespace replanbench;
using namespace replanbench::vlm;

std::shared_ptr<const Image> Render(int w, int h) {
  auto img = std::make_shared<Image>(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img->At(x, y);
      p[0] = static_cast<std::uint8_t>(x);
      p[1] = static_cast<std::uint8_t>(y);
      p[2] = static_cast<std::uint8_t>((x ^ y) & 0xff);
    }
  }
  return img;
}

Request FixationRequest(int w, int h) {
  static const PromptSet prompts = PromptSet::Load();
  PromptInputs in;
  in.instruction = "Move a little more to the left";
  in.current_grasp = GraspText{"current", {0.12, 0.05, 0.30}, {0, 0.7071068, 0, 0.7071068}};
  in.first_grasp = in.current_grasp;
  for (int i = 0; i < 15; ++i) {
    in.candidates.push_back(
        GraspText{std::to_string(i), {0.1 + 0.01 * i, 0.05, 0.3}, {0, 0.7071068, 0, 0.7071068}});
  }
  in.current_image = Render(w, h);
  return prompts.Render("selection_fixation", Role::kSelectFixation, in);
}

const std::string kAnswer =
    nlohmann::json{{"id", "c"},
                   {"object", "chat.completion"},
                   {"created", 1},
                   {"model", "m"},
                   {"choices",
                    {{{"index", 0},
                      {"logprobs", nullptr},
                      {"message",
                       {{"role", "assistant"},
                        {"content", R"({"new_grasp_1": 10, "new_grasp_2": 11,
                                   "new_grasp_3": 12, "reason": "left"})"},
                        {"refusal", nullptr}}},
                      {"finish_reason", "stop"}}}},
                   {"usage", {{"prompt_tokens", 1}, {"completion_tokens", 1}, {"total_tokens", 2}}}}
        .dump();

void BM_LoopbackCall(benchmark::State& state) {
  LoopbackServer server([](const LoopbackServer::HttpRequest&) {
    LoopbackServer::HttpReply r;
    r.body = kAnswer;
    return r;
  });
  VlmConfig c;
  c.name = "bench";
  c.provider = Provider::kVllm;
  c.base_url = server.base_url();
  c.model = std::string("bench-model");
  auto client = MakeClient(c);
  const Request req =
      FixationRequest(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state) {
    Response r = client->Call(req);
    if (!r.ok()) state.SkipWithError(r.error.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_LoopbackCall)->Args({32, 24})->Args({640, 480})->Unit(benchmark::kMicrosecond);

void BM_SyntheticCall(benchmark::State& state) {
  auto client = MakeClient(ParseVlmSpec("synthetic:o4-mini"));
  const Request req = FixationRequest(640, 480);
  for (auto _ : state) benchmark::DoNotOptimize(client->Call(req));
}
BENCHMARK(BM_SyntheticCall)->Unit(benchmark::kMicrosecond);

void BM_ParseAnswer(benchmark::State& state) {
  const std::string text =
      "Here you go:\n```json\n{\"new_grasp_1\": 10, \"new_grasp_2\": 11, "
      "\"new_grasp_3\": 12, \"reason\": \"left\"}\n```";
  const std::vector<std::string> allowed = {"9", "10", "11", "12", "13"};
  for (auto _ : state) {
    benchmark::DoNotOptimize(ParseAnswer(Role::kSelectFixation, text, "stop", allowed));
  }
}
BENCHMARK(BM_ParseAnswer);

void BM_CassetteKey(benchmark::State& state) {
  VlmConfig c = ParseVlmSpec("synthetic:o4-mini");
  const WireRequest w = BuildWireRequest(c, FixationRequest(640, 480));
  for (auto _ : state) benchmark::DoNotOptimize(CassetteKey(w));
}
BENCHMARK(BM_CassetteKey)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
