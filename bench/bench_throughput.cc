// Latency-bound throughput: a loopback OpenAI-compatible server (cpp-httplib, 127.0.0.1 only)
// answers every model call after 1 s; a VLM configuration points at it, and 16 Table 3 episodes
// (5 steps each, corrections "none": one call per step, so 80 calls) are played on the kinematic
// world with --jobs 1, 4 and 16. Reports episodes per minute and the speed-up over --jobs 1
// (target >= 0.9 x N). Also reports peak memory (VmHWM) at the end.
// Run: build/bench/bench_throughput [--benchmark_filter=...]; RB_BENCH_LATENCY_S overrides 1 s.
#include <benchmark/benchmark.h>
#include <httplib.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "replanbench/ablate/parallel_run.h"
#include "replanbench/env/kinematic_environment.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/vlm/prompts.h"

namespace {

using namespace replanbench;
namespace fs = std::filesystem;

constexpr int kEpisodes = 16;
constexpr int kMaxRequests = 2000;  // the server refuses more (bounded)

double Latency() {
  const char* v = std::getenv("RB_BENCH_LATENCY_S");
  return v ? std::atof(v) : 1.0;
}

std::string Completion(const std::string& content) {
  nlohmann::json j = {
      {"id", "chatcmpl-bench"},
      {"object", "chat.completion"},
      {"created", 0},
      {"model", "bench-1s"},
      {"choices",
       nlohmann::json::array({{{"index", 0},
                               {"message", {{"role", "assistant"}, {"content", content}}},
                               {"finish_reason", "stop"}}})},
      {"usage", {{"prompt_tokens", 1000}, {"completion_tokens", 40}, {"total_tokens", 1040}}}};
  return j.dump();
}

// answers after Latency() seconds, by the structured-output schema the request names
class SlowServer {
 public:
  SlowServer() {
    server_.new_task_queue = [] { return new httplib::ThreadPool(64); };
    // like a real API server: no Nagle + delayed-ACK stall (about 25 ms) on every response
    server_.set_tcp_nodelay(true);
    server_.Post(
        R"(/v1/chat/completions)", [this](const httplib::Request& req, httplib::Response& res) {
          if (++count_ > kMaxRequests) {
            res.status = 503;
            return;
          }
          const nlohmann::json body = nlohmann::json::parse(req.body, nullptr, false);
          std::string schema;
          if (body.is_object() && body.contains("response_format")) {
            schema = body["response_format"]["json_schema"].value("name", "");
          }
          std::this_thread::sleep_for(std::chrono::duration<double>(Latency()));
          std::string content;
          if (schema == "fixation_selection") {
            content = R"({"new_grasp_1": 0, "new_grasp_2": 1, "new_grasp_3": 2, "reason": "b"})";
          } else if (schema == "tool_selection") {
            content = R"({"new_tool": "hex_4mm", "reason": "b"})";
          } else {
            content = R"({"verdict": "YES", "reason": "b"})";
          }
          res.set_content(Completion(content), "application/json");
        });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~SlowServer() {
    server_.stop();
    thread_.join();
  }
  std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

 private:
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
  std::atomic<int> count_{0};
};

std::map<int, double> g_episodes_per_min;

void BM_LatencyBoundRun(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  static SlowServer server;
  vlm::VlmConfig config;
  config.name = "loopback-1s";
  config.provider = vlm::Provider::kVllm;
  config.base_url = server.base_url();
  config.model = "bench-1s";
  config.max_retries = 0;
  const std::vector<loop::Scenario> scenarios = bench::Table3Trials(kEpisodes);
  loop::RunConfig rc;
  rc.scenario_set = "table3";
  rc.loop.corrections = loop::Corrections::kNone;
  rc.loop.after_failure = loop::AfterFailure::kContinue;
  env::KinematicEnvironmentFactory env;
  const vlm::PromptSet prompts = vlm::PromptSet::Load();
  auto maker = [&]() -> std::unique_ptr<loop::ModelFactory> {
    return std::make_unique<loop::VlmModelFactory>(config.name, vlm::MakeClient(config), prompts);
  };
  int episodes = 0, calls = 0;
  for (auto _ : state) {
    const fs::path out = fs::temp_directory_path() /
                         ("rb_bench_tp_" + std::to_string(::getpid()) + "_" + std::to_string(jobs));
    fs::remove_all(out);
    const auto start = std::chrono::steady_clock::now();
    const loop::RunSummary s =
        ablate::RunScenariosParallel(scenarios, rc, env, maker, out, false, jobs);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(wall);
    for (const auto& e : s.episodes) {
      ++episodes;
      calls += e.model_calls;
      if (e.outcome == store::Outcome::kInfraError) state.SkipWithError(e.error.c_str());
    }
    g_episodes_per_min[jobs] = s.episodes.size() / wall * 60.0;
    fs::remove_all(out);
  }
  state.counters["episodes_per_min"] = g_episodes_per_min[jobs];
  state.counters["calls"] = calls;
  if (g_episodes_per_min.count(1)) {
    state.counters["speedup"] = g_episodes_per_min[jobs] / g_episodes_per_min[1];
    state.counters["speedup_target"] = 0.9 * jobs;
  }
}
BENCHMARK(BM_LatencyBoundRun)
    ->Arg(1)
    ->Arg(4)
    ->Arg(16)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

long VmHwmKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\nlatency-bound run, %d episodes x 5 calls, %.1f s per call (loopback):\n",
              kEpisodes, Latency());
  for (const auto& [jobs, epm] : g_episodes_per_min) {
    const double base = g_episodes_per_min.count(1) ? g_episodes_per_min[1] : 0;
    std::printf("  --jobs %2d: %7.2f episodes/min, speed-up %5.2f (target >= %.1f)\n", jobs, epm,
                base > 0 ? epm / base : 0.0, 0.9 * jobs);
  }
  std::printf("peak memory (VmHWM) of this process: %.1f MB\n", VmHwmKb() / 1024.0);
  return 0;
}
