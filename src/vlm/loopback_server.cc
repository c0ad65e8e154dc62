#include "replanbench/vlm/loopback_server.h"

#include <httplib.h>

#include <chrono>
#include <stdexcept>

#include "replanbench/common/hash.h"

namespace replanbench::vlm {

LoopbackServer::LoopbackServer(Handler handler) : server_(std::make_unique<httplib::Server>()) {
  auto serve = [this, handler](const httplib::Request& req, httplib::Response& res) {
    HttpRequest in;
    in.method = req.method;
    in.path = req.path;
    in.body = req.body;
    for (const auto& [k, v] : req.headers) {
      std::string name = k;
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      in.headers[name] = v;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      received_.push_back(in);
    }
    HttpReply out = handler(in);
    if (out.stall_s > 0.0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(out.stall_s));
    }
    res.status = out.status;
    for (const auto& [k, v] : out.headers) res.set_header(k, v);
    res.set_content(out.body, out.content_type.c_str());
  };
  server_->set_tcp_nodelay(true);  // no Nagle + delayed-ACK stall per response
  server_->Post(".*", serve);
  server_->Get(".*", serve);
  port_ = server_->bind_to_any_port("127.0.0.1");
  if (port_ <= 0) throw std::runtime_error("loopback server: cannot bind 127.0.0.1");
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // the socket is bound and listening already; wait for the accept loop anyway
  for (int i = 0; i < 2000 && !server_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

LoopbackServer::~LoopbackServer() {
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string LoopbackServer::base_url() const {
  return "http://127.0.0.1:" + std::to_string(port_) + "/v1";
}

std::vector<LoopbackServer::HttpRequest> LoopbackServer::received() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return received_;
}

LoopbackServer::Handler LoopbackServer::ServeCassette(std::shared_ptr<Cassette> cassette) {
  auto mutex = std::make_shared<std::mutex>();
  return [cassette, mutex](const HttpRequest& req) {
    HttpReply reply;
    WireRequest wire;
    // the cassette's paths are relative to base_url (".../v1")
    wire.path = req.path.starts_with("/v1/") ? req.path.substr(3) : req.path;
    wire.body = nlohmann::json::parse(req.body, nullptr, false);
    if (wire.body.is_discarded()) {
      reply.status = 400;
      reply.body = R"({"error":{"message":"body is not JSON","type":"invalid_request_error",)"
                   R"("param":null,"code":null}})";
      return reply;
    }
    const nlohmann::json canonical = CanonicalRequest(wire);
    std::lock_guard<std::mutex> lock(*mutex);
    const CassetteEntry* e = cassette->Next(Sha256Hex(canonical.dump()));
    if (!e) {
      reply.status = 404;
      reply.body =
          nlohmann::json{{"error",
                          {{"message", "cassette miss: " + cassette->DescribeMiss(canonical)},
                           {"type", "invalid_request_error"},
                           {"param", nullptr},
                           {"code", "cassette_miss"}}}}
              .dump();
      return reply;
    }
    reply.status = e->response.status;
    reply.body = e->response.body;
    return reply;
  };
}

}  // namespace replanbench::vlm
