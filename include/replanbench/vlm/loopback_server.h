// A loopback OpenAI-compatible HTTP server (cpp-httplib) for tests and local replay: it binds
// 127.0.0.1 on a free port, runs a handler per request on its own thread, and can serve a
// cassette, so the libcurl path is exercised without a network.
//
// Threads: the server runs its own thread; the handler may be called concurrently (keep it
// thread-safe). Errors: a port that cannot be bound is a std::runtime_error (tests only).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "replanbench/vlm/cassette.h"

namespace httplib {
class Server;
}

namespace replanbench::vlm {

class LoopbackServer {
 public:
  struct HttpRequest {
    std::string method;
    std::string path;  // e.g. "/v1/chat/completions"
    std::string body;
    std::map<std::string, std::string> headers;  // lower-case names
  };
  struct HttpReply {
    int status = 200;
    std::string body;
    std::string content_type = "application/json";
    std::map<std::string, std::string> headers;
    double stall_s = 0.0;  // wait before answering (for timeout tests)
  };
  using Handler = std::function<HttpReply(const HttpRequest&)>;

  // Starts listening; throws std::runtime_error when no port can be bound.
  explicit LoopbackServer(Handler handler);
  ~LoopbackServer();
  LoopbackServer(const LoopbackServer&) = delete;
  LoopbackServer& operator=(const LoopbackServer&) = delete;

  int port() const { return port_; }
  // "http://127.0.0.1:PORT/v1"
  std::string base_url() const;
  // Copies of the requests received so far.
  std::vector<HttpRequest> received() const;

  // A handler that answers from a cassette by CassetteKey of the received body and path; a miss
  // is a 404 with an OpenAI-shaped error body carrying Cassette::DescribeMiss.
  static Handler ServeCassette(std::shared_ptr<Cassette> cassette);

 private:
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
  mutable std::mutex mutex_;
  std::vector<HttpRequest> received_;
};

}  // namespace replanbench::vlm
