// replanbench vlm ask | prompts | serve: one model call, the prompt hashes, a cassette server.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/provenance.h"
#include "replanbench/vlm/cassette.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/loopback_server.h"
#include "replanbench/vlm/prompts.h"

namespace replanbench::cli {
namespace {

using namespace replanbench::vlm;

struct AskOptions {
  std::string vlm_config;
  std::string vlm = "synthetic:o4-mini";
  std::string role = "select_fixation";
  std::string task;  // fixation | tools; default from the role
  std::string instruction;
  std::string candidates;
  std::vector<std::string> images;
  std::string cassette;
  std::string record_mode = "none";
  std::string dump_requests;
  std::string prompts;
  std::uint64_t seed = 1;
};

GraspText ReadGrasp(JsonReader& r, std::string id) {
  GraspText g;
  g.id = r.Has("id") ? r.String("id") : std::move(id);
  const auto p = r.Numbers("position");
  const auto q = r.Numbers("orientation");
  if (p.size() != 3) r.Fail("position", "[x, y, z]", std::to_string(p.size()) + " numbers");
  if (q.size() != 4) {
    r.Fail("orientation", "[qx, qy, qz, qw]", std::to_string(q.size()) + " numbers");
  }
  std::copy(p.begin(), p.end(), g.p_I.begin());
  std::copy(q.begin(), q.end(), g.q_I.begin());
  r.Finish();
  return g;
}

// the --candidates file: what the prompt shows, plus an optional oracle for synthetic models
void ReadCandidates(const std::string& file, PromptInputs* in, std::optional<Oracle>* oracle) {
  const nlohmann::json j = ReadJsonFile(file);
  JsonReader r(j, file);
  if (r.Has("first_grasp")) {
    JsonReader g = r.Object("first_grasp");
    in->first_grasp = ReadGrasp(g, "first");
  }
  if (r.Has("current_grasp")) {
    JsonReader g = r.Object("current_grasp");
    in->current_grasp = ReadGrasp(g, "current");
  }
  if (r.Has("candidates")) {
    int i = 0;
    for (JsonReader& c : r.Objects("candidates"))
      in->candidates.push_back(ReadGrasp(c, std::to_string(i++)));
  }
  if (r.Has("tools")) {
    for (JsonReader& t : r.Objects("tools")) {
      in->tools.push_back(ToolText{t.String("name"), t.String("characteristics", "")});
      t.Finish();
    }
  }
  in->current_tool = r.String("current_tool", "");
  if (r.Has("history")) in->history = r.Strings("history");
  if (r.Has("feedback")) in->feedback = r.Strings("feedback");
  if (r.Has("proposal")) {
    JsonReader p = r.Object("proposal");
    if (p.Has("ids")) in->proposal.ids = p.Strings("ids");
    in->proposal.tool = p.String("tool", "");
    in->proposal.reason = p.String("reason", "");
    p.Finish();
  }
  if (r.Has("oracle")) {
    JsonReader o = r.Object("oracle");
    Oracle out;
    if (o.Has("candidates")) {
      for (JsonReader& c : o.Objects("candidates")) {
        CandidateTruth t;
        t.id = c.String("id");
        t.displacement_m = c.Number("displacement_m");
        t.travel_fraction = c.Number("travel_fraction");
        t.valid = c.Bool("valid");
        c.Finish();
        out.candidates.push_back(t);
      }
    }
    out.expected_tool = o.String("expected_tool", "");
    out.proposal_consistent = o.Bool("proposal_consistent", true);
    out.execution_succeeded = o.Bool("execution_succeeded", true);
    out.visible_fraction_before = o.Number("visible_fraction_before", 1.0);
    out.visible_fraction_after = o.Number("visible_fraction_after", 1.0);
    out.lighting_scale = o.Number("lighting_scale", 1.0);
    o.Finish();
    *oracle = out;
  }
  r.Finish();
}

std::shared_ptr<const Image> LoadImage(const std::string& file) {
  if (std::filesystem::is_directory(file)) {
    throw InputError("--image " + file + ": expected a PNG file, found a directory");
  }
  auto img = ReadPng(file);
  if (!img) throw InputError(file + ": cannot read PNG: " + img.error().message);
  return std::make_shared<const Image>(std::move(*img));
}

Exit RunAsk(const AskOptions& o) {
  const std::optional<Role> parsed_role = ParseRole(o.role);
  if (!parsed_role) {
    throw InputError(
        "--role: expected select_fixation, select_tools, internal or external, "
        "found \"" +
        o.role + "\"");
  }
  const Role role = *parsed_role;
  const std::optional<RecordMode> parsed_mode = ParseRecordMode(o.record_mode);
  if (!parsed_mode) {
    throw InputError("--record-mode: expected none, once, new_episodes or all, found \"" +
                     o.record_mode + "\"");
  }
  const RecordMode mode = *parsed_mode;
  const VlmConfig config = ParseVlmSpec(o.vlm, o.vlm_config);
  const std::string task = !o.task.empty()              ? o.task
                           : role == Role::kSelectTools ? "tools"
                                                        : "fixation";
  if (task != "fixation" && task != "tools") {
    throw InputError("--task: expected fixation or tools, found \"" + task + "\"");
  }

  PromptInputs in;
  in.instruction = o.instruction;
  std::optional<Oracle> oracle;
  if (!o.candidates.empty()) ReadCandidates(o.candidates, &in, &oracle);
  std::vector<std::shared_ptr<const Image>> images;
  for (const auto& f : o.images) images.push_back(LoadImage(f));
  const std::size_t needed = role == Role::kExternal ? 2 : 1;
  if (images.size() > needed) {
    throw InputError("--image: role " + o.role + " takes " + std::to_string(needed) +
                     " image(s), found " + std::to_string(images.size()));
  }
  if (images.size() < needed) {
    std::fprintf(stderr, "note: %zu of %zu --image given; using 64x48 grey placeholders\n",
                 images.size(), needed);
    auto grey = std::make_shared<Image>(64, 48, 3);
    std::fill(grey->pixels.begin(), grey->pixels.end(), 128);
    while (images.size() < needed) images.push_back(grey);
  }
  if (role == Role::kExternal) {
    in.before_image = images[0];
    in.after_image = images[1];
  } else {
    in.current_image = images[0];
  }

  const PromptSet prompts = PromptSet::Load(o.prompts);
  Request request = prompts.Render(PromptSet::NameFor(role, task), role, in);
  request.oracle = oracle;
  ClientOptions copts;
  copts.cassette = o.cassette;
  copts.record_mode = mode;
  copts.dump_requests_dir = o.dump_requests;
  copts.seed = o.seed;
  auto client = MakeClient(config, copts);
  const Response r = client->Call(request);

  const bool synthetic = config.provider == Provider::kSynthetic;
  std::printf("configuration  %s (%s%s%s)\n", config.name.c_str(), ProviderName(config.provider),
              synthetic ? ", profile " : "", synthetic ? config.profile.c_str() : "");
  if (synthetic) std::printf("note           SYNTHETIC model: answers and latency are modelled\n");
  std::printf("role           %s (prompt %s, sha256 %s)\n", RoleName(role),
              request.template_name.c_str(), request.template_hash.c_str());
  std::printf("outcome        %s%s%s\n", OutcomeName(r.outcome), r.error.empty() ? "" : ": ",
              r.error.c_str());
  if (r.ok()) {
    if (role == Role::kSelectFixation) {
      std::string ids;
      for (const auto& id : r.answer.ids) ids += (ids.empty() ? "" : ", ") + id;
      std::printf("answer         grasps %s\n", ids.c_str());
    } else if (role == Role::kSelectTools) {
      std::printf("answer         tool %s\n", r.answer.tool.c_str());
    } else {
      std::printf("answer         %s\n", VerdictName(r.answer.verdict));
    }
    std::printf("reason         %s\n", r.answer.reason.c_str());
  }
  std::string steps;
  for (const auto& s : r.extraction) steps += (steps.empty() ? "" : ", ") + s;
  std::printf("extraction     %s\n", steps.empty() ? "(none)" : steps.c_str());
  std::printf("latency        %.3f s (%s)\n", r.latency_s,
              r.replayed           ? "recorded, replayed from the cassette"
              : r.latency_modelled ? "modelled, not slept"
                                   : "measured");
  std::printf("tokens         prompt %lld, completion %lld (reasoning %lld), total %lld\n",
              static_cast<long long>(r.usage.prompt_tokens),
              static_cast<long long>(r.usage.completion_tokens),
              static_cast<long long>(r.usage.reasoning_tokens),
              static_cast<long long>(r.usage.total_tokens));
  std::printf("model          %s (fingerprint %s)\n", r.model.c_str(),
              r.system_fingerprint.empty() ? "-" : r.system_fingerprint.c_str());
  std::printf("http           status %d, attempts %d\n", r.http_status, r.http_attempts);
  if (!r.cassette_key.empty()) std::printf("cassette key   %s\n", r.cassette_key.c_str());
  std::printf("raw text       %s\n", r.raw_text.c_str());
  return r.ok() ? Exit::kDone : Exit::kFailed;
}

std::atomic<bool> g_stop{false};

Exit RunServe(const std::string& cassette_file, double seconds) {
  auto cassette = std::make_shared<Cassette>(Cassette::Load(cassette_file));
  LoopbackServer server(LoopbackServer::ServeCassette(cassette));
  std::printf("serving %zu recorded calls from %s at %s\n", cassette->entries().size(),
              cassette_file.c_str(), server.base_url().c_str());
  std::fflush(stdout);
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  const auto start = std::chrono::steady_clock::now();
  while (
      !g_stop &&
      (seconds <= 0 ||
       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return Exit::kDone;
}

}  // namespace

void AddVlmCommand(CLI::App& app) {
  auto* vlm = app.add_subcommand("vlm", "Model calls: one call, prompt hashes, cassette server");
  vlm->require_subcommand(1);

  auto opts = std::make_shared<AskOptions>();
  auto* ask = vlm->add_subcommand(
      "ask",
      "Make one model call and print the parsed answer, outcome, latency and tokens.\n"
      "Exit 0 when the answer parsed (outcome ok), 1 for any other outcome. Synthetic models\n"
      "(--vlm synthetic:PROFILE, the default) are seeded stand-ins: their answers and latency\n"
      "are modelled and labelled SYNTHETIC.");
  ask->add_option("--vlm-config", opts->vlm_config,
                  "VLM configuration file (default: configs/vlm.json)");
  ask->add_option("--vlm", opts->vlm, "configuration name, or synthetic:PROFILE")
      ->capture_default_str();
  ask->add_option("--role", opts->role, "select_fixation | select_tools | internal | external")
      ->capture_default_str();
  ask->add_option("--task", opts->task, "fixation | tools (prompt for the internal checker)");
  ask->add_option("--instruction", opts->instruction, "the human instruction")->required();
  ask->add_option("--candidates", opts->candidates,
                  "JSON file: first_grasp, current_grasp, candidates [{id, position, "
                  "orientation}], tools [{name, characteristics}], current_tool, history, "
                  "feedback, proposal {ids, tool, reason}, oracle (synthetic only)");
  ask->add_option("--image", opts->images,
                  "PNG: the current image (selection, internal) or before and after (external)");
  auto* cassette_option =
      ask->add_option("--cassette", opts->cassette, "record/replay cassette (JSON lines)");
  ask->add_option("--record-mode", opts->record_mode,
                  "none | once | new_episodes | all (needs --cassette)")
      ->capture_default_str()
      ->needs(cassette_option);
  ask->add_option("--dump-requests", opts->dump_requests,
                  "write each request body as sent (no secrets) into this directory");
  ask->add_option("--prompts", opts->prompts, "prompt template directory (default: prompts/)");
  AddSeedOption(ask, "--seed", &opts->seed, "seed for synthetic sampling and retry jitter");
  ask->callback([opts] { CommandExit() = RunAsk(*opts); });

  auto prompts_dir = std::make_shared<std::string>();
  auto* hashes = vlm->add_subcommand("prompts", "Print each prompt template's SHA-256");
  hashes->add_option("--prompts", *prompts_dir, "prompt template directory (default: prompts/)");
  hashes->callback([prompts_dir] {
    const PromptSet set = PromptSet::Load(*prompts_dir);
    for (const auto& [name, hash] : set.hashes()) {
      std::printf("%-20s %s\n", name.c_str(), hash.c_str());
    }
    CommandExit() = Exit::kDone;
  });

  auto cassette = std::make_shared<std::string>();
  auto seconds = std::make_shared<double>(0.0);
  auto* serve = vlm->add_subcommand(
      "serve", "Serve a cassette as an OpenAI-compatible server on 127.0.0.1 (a free port)");
  serve->add_option("--cassette", *cassette, "cassette file")->required();
  serve->add_option("--seconds", *seconds, "stop after this long (0 = until interrupted)");
  serve->callback([cassette, seconds] { CommandExit() = RunServe(*cassette, *seconds); });
}

}  // namespace replanbench::cli
