#include "replanbench/vlm/loopback_server.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace replanbench::vlm {
namespace {

TEST(LoopbackServerTest, BindsLoopbackAndAnswersWithTheHandlersReply) {
  LoopbackServer server([](const LoopbackServer::HttpRequest& r) {
    LoopbackServer::HttpReply reply;
    reply.status = r.path == "/v1/chat/completions" ? 200 : 404;
    reply.body = R"({"echo": )" + nlohmann::json(r.body).dump() + "}";
    reply.headers["x-request-id"] = "r1";
    return reply;
  });
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.base_url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/v1");
  httplib::Client client("127.0.0.1", server.port());
  auto res = client.Post("/v1/chat/completions", httplib::Headers{{"Authorization", "Bearer k"}},
                         R"({"model": "m"})", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(nlohmann::json::parse(res->body).at("echo"), R"({"model": "m"})");
  EXPECT_EQ(res->get_header_value("x-request-id"), "r1");
  auto other = client.Post("/v1/other", "{}", "application/json");
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 404);

  const std::vector<LoopbackServer::HttpRequest> seen = server.received();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].method, "POST");
  EXPECT_EQ(seen[0].path, "/v1/chat/completions");
  EXPECT_EQ(seen[0].body, R"({"model": "m"})");
  EXPECT_EQ(seen[0].headers.at("authorization"), "Bearer k");  // names are lower-case
  EXPECT_EQ(seen[1].path, "/v1/other");
}

TEST(LoopbackServerTest, TwoServersGetTwoPorts) {
  auto ok = [](const LoopbackServer::HttpRequest&) { return LoopbackServer::HttpReply{}; };
  LoopbackServer a(ok), b(ok);
  EXPECT_NE(a.port(), b.port());
}

TEST(LoopbackServerTest, ACassetteMissIsAnOpenAiShaped404) {
  auto cassette = std::make_shared<Cassette>(std::filesystem::temp_directory_path() /
                                             "rb_loopback_server_test.cassette.jsonl");
  LoopbackServer server(LoopbackServer::ServeCassette(cassette));
  httplib::Client client("127.0.0.1", server.port());
  auto res =
      client.Post("/v1/chat/completions", R"({"model": "m", "messages": []})", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  const nlohmann::json body = nlohmann::json::parse(res->body);
  ASSERT_TRUE(body.contains("error"));
  EXPECT_TRUE(body["error"].contains("message"));
}

}  // namespace
}  // namespace replanbench::vlm
