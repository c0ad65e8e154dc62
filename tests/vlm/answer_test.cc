#include "replanbench/vlm/answer.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "replanbench/common/rng.h"

namespace replanbench::vlm {
namespace {

std::vector<nlohmann::json> LoadCorpus() {
  std::ifstream in(std::string(RB_TEST_DATA_DIR) + "/vlm/parser_corpus.jsonl");
  std::vector<nlohmann::json> out;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

TEST(ParseAnswerTest, CorpusOfMessyAnswers) {
  const auto corpus = LoadCorpus();
  ASSERT_GE(corpus.size(), 60u);
  std::map<std::string, int> outcomes;
  for (const auto& c : corpus) {
    const std::string name = c["role"].get<std::string>() + "/" + c["name"].get<std::string>();
    const std::optional<Role> parsed = ParseRole(c["role"].get<std::string>());
    ASSERT_TRUE(parsed.has_value()) << name;
    const Role role = *parsed;
    const ParseResult r =
        ParseAnswer(role, c["text"].get<std::string>(), c["finish"].get<std::string>(),
                    c["allowed"].get<std::vector<std::string>>());
    outcomes[OutcomeName(r.outcome)]++;
    EXPECT_EQ(OutcomeName(r.outcome), c["outcome"].get<std::string>()) << name << ": " << r.error;
    if (r.outcome == Outcome::kOk) {
      if (c.contains("ids") && !c["ids"].empty()) {
        EXPECT_EQ(r.answer.ids, c["ids"].get<std::vector<std::string>>()) << name;
      }
      if (c.contains("tool") && !c["tool"].get<std::string>().empty()) {
        EXPECT_EQ(r.answer.tool, c["tool"].get<std::string>()) << name;
      }
      if (c.contains("verdict") && !c["verdict"].get<std::string>().empty()) {
        EXPECT_EQ(VerdictName(r.answer.verdict), c["verdict"].get<std::string>()) << name;
      }
    } else {
      // never a default answer
      EXPECT_TRUE(r.answer.ids.empty() && r.answer.tool.empty() &&
                  r.answer.verdict == Verdict::kNone)
          << name;
      EXPECT_FALSE(r.error.empty()) << name;
    }
    for (const auto& step : c["steps"]) {
      EXPECT_NE(std::find(r.extraction.begin(), r.extraction.end(), step.get<std::string>()),
                r.extraction.end())
          << name << " lacks step " << step;
    }
  }
  std::string summary;
  for (const auto& [k, v] : outcomes) summary += " " + k + "=" + std::to_string(v);
  std::printf("parser corpus: %zu answers;%s\n", corpus.size(), summary.c_str());
}

TEST(ParseAnswerTest, RefusalIsNotParsedFromText) {
  // a refusal is a decoder outcome; as text it is just prose
  const ParseResult r = ParseAnswer(Role::kSelectFixation, "I'm sorry, I can't help with that.",
                                    "stop", {"1", "2", "3"});
  EXPECT_EQ(r.outcome, Outcome::kParseError);
}

TEST(ParseAnswerTest, SchemasAreStrictModeCompatible) {
  for (Role role : {Role::kSelectFixation, Role::kSelectTools, Role::kInternal, Role::kExternal}) {
    const auto s = nlohmann::json::parse(AnswerSchema(role));
    EXPECT_EQ(s["type"], "object");
    EXPECT_EQ(s["additionalProperties"], false);
    std::vector<std::string> props;
    for (auto it = s["properties"].begin(); it != s["properties"].end(); ++it) {
      props.push_back(it.key());
    }
    auto required = s["required"].get<std::vector<std::string>>();
    std::sort(required.begin(), required.end());
    EXPECT_EQ(props, required) << RoleName(role);
  }
}

// random bytes and mutated answers never crash the parser, and an ok outcome always carries a
// complete answer within the candidate set
TEST(ParseAnswerTest, FuzzRandomBytesNeverCrash) {
  const auto corpus = LoadCorpus();
  Rng rng(20240611);
  const std::vector<std::string> allowed = {"0", "1", "2", "3", "4", "5", "6", "7", "8", "9"};
  const char* finishes[] = {"stop", "length", "content_filter", "", "incomplete"};
  const Role roles[] = {Role::kSelectFixation, Role::kSelectTools, Role::kInternal,
                        Role::kExternal};
  int ok = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string text;
    if (i % 2 == 0) {
      const std::size_t n = rng.UniformInt(400);
      for (std::size_t k = 0; k < n; ++k) {
        // bias towards JSON punctuation so deeper paths are reached
        static const char kAlphabet[] = "{}[]\":,0123456789 \n\\<>`tNnYyEeSsOo_";
        text.push_back(rng.Bernoulli(0.5) ? kAlphabet[rng.UniformInt(sizeof kAlphabet - 1)]
                                          : static_cast<char>(rng.UniformInt(256)));
      }
    } else {
      text = corpus[rng.UniformInt(corpus.size())]["text"].get<std::string>();
      const int edits = 1 + static_cast<int>(rng.UniformInt(6));
      for (int e = 0; e < edits && !text.empty(); ++e) {
        const std::size_t at = rng.UniformInt(text.size());
        switch (rng.UniformInt(3)) {
          case 0:
            text[at] = static_cast<char>(rng.UniformInt(256));
            break;
          case 1:
            text.erase(at, 1 + rng.UniformInt(8));
            break;
          default:
            text.insert(at, 1, "{}\"\\`"[rng.UniformInt(5)]);
            break;
        }
      }
    }
    const Role role = roles[rng.UniformInt(4)];
    const ParseResult r = ParseAnswer(role, text, finishes[rng.UniformInt(5)], allowed);
    if (r.outcome == Outcome::kOk) {
      ++ok;
      if (role == Role::kSelectFixation) {
        ASSERT_EQ(r.answer.ids.size(), 3u);
        for (const auto& id : r.answer.ids) {
          ASSERT_NE(std::find(allowed.begin(), allowed.end(), id), allowed.end());
        }
      } else if (role == Role::kInternal || role == Role::kExternal) {
        ASSERT_NE(r.answer.verdict, Verdict::kNone);
      }
    } else {
      ASSERT_TRUE(r.answer.ids.empty() && r.answer.tool.empty() &&
                  r.answer.verdict == Verdict::kNone);
    }
  }
  EXPECT_GT(ok, 0);  // the mutations leave some answers intact
}

TEST(ParseAnswerTest, DeepNestingAndHugeInputAreSafe) {
  std::string deep(100000, '{');
  EXPECT_EQ(ParseAnswer(Role::kInternal, deep, "stop", {}).outcome, Outcome::kParseError);
  std::string arr = "{\"verdict\": " + std::string(50000, '[') + "}";
  EXPECT_NE(ParseAnswer(Role::kInternal, arr, "stop", {}).outcome, Outcome::kOk);
}

}  // namespace
}  // namespace replanbench::vlm
