#include <curl/curl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <thread>

#include "backend.h"
#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"
#include "replanbench/common/rng.h"

namespace replanbench::vlm::internal {
namespace {

// the libcurl version in the provenance of every run of a program that links the HTTP client
[[maybe_unused]] const bool kCurlVersionRegistered = [] {
  RegisterLibraryVersion("libcurl", LIBCURL_VERSION);
  return true;
}();

void GlobalInit() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

// one move-only owner per C handle
class CurlHandle {
 public:
  CurlHandle() : h_(curl_easy_init()) {}
  ~CurlHandle() {
    if (h_) curl_easy_cleanup(h_);
  }
  CurlHandle(const CurlHandle&) = delete;
  CurlHandle& operator=(const CurlHandle&) = delete;
  CURL* get() const { return h_; }

 private:
  CURL* h_;
};

class HeaderList {
 public:
  HeaderList() = default;
  ~HeaderList() {
    if (list_) curl_slist_free_all(list_);
  }
  HeaderList(const HeaderList&) = delete;
  HeaderList& operator=(const HeaderList&) = delete;
  void Add(const std::string& h) { list_ = curl_slist_append(list_, h.c_str()); }
  curl_slist* get() const { return list_; }

 private:
  curl_slist* list_ = nullptr;
};

std::size_t OnBody(char* data, std::size_t size, std::size_t n, void* user) {
  static_cast<std::string*>(user)->append(data, size * n);
  return size * n;
}

std::size_t OnHeader(char* data, std::size_t size, std::size_t n, void* user) {
  auto* headers = static_cast<std::map<std::string, std::string>*>(user);
  std::string line(data, size * n);
  const std::size_t colon = line.find(':');
  if (colon != std::string::npos) {
    std::string name = line.substr(0, colon);
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::string value = line.substr(colon + 1);
    while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.erase(0, 1);
    while (!value.empty() &&
           (value.back() == '\r' || value.back() == '\n' || value.back() == ' ')) {
      value.pop_back();
    }
    // keep only what the client reads; never anything credential-like
    if (name == "retry-after" || name == "retry-after-ms" || name == "x-should-retry" ||
        name == "x-request-id" || name == "openai-processing-ms") {
      (*headers)[name] = value;
    }
  } else if (line.starts_with("HTTP/")) {
    headers->clear();  // a new response (after a redirect or 100-continue)
  }
  return size * n;
}

class HttpBackend : public Backend {
 public:
  HttpBackend(const VlmConfig& config, const ClientOptions& options)
      : config_(config), options_(options), rng_(Mix64(options.seed ^ HashString("http-retry"))) {
    GlobalInit();
    // a missing key is bad input, found before a run writes anything
    LoadKey();
  }

  WireResponse Send(const Request&, const WireRequest& wire) override {
    LoadKey();
    const std::string body = wire.body.dump();
    const std::string url = config_.base_url + wire.path;
    const auto start = std::chrono::steady_clock::now();
    WireResponse r;
    for (int attempt = 0;; ++attempt) {
      r = Attempt(url, body);
      r.attempts = attempt + 1;
      if (attempt >= config_.max_retries || !ShouldRetry(r)) break;
      const double delay = RetryDelay(attempt, r.headers, rng_.Uniform());
      if (options_.sleep) {
        options_.sleep(delay);
      } else {
        std::this_thread::sleep_for(std::chrono::duration<double>(delay));
      }
    }
    r.duration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

 private:
  void LoadKey() {
    if (key_loaded_ || config_.api_key_env.empty()) return;
    const char* v = std::getenv(config_.api_key_env.c_str());
    if (v == nullptr || *v == '\0') {
      throw InputError("configuration \"" + config_.name + "\" (" + config_.source +
                       "): the environment variable " + config_.api_key_env +
                       " that should hold the API key is not set");
    }
    key_ = v;
    key_loaded_ = true;
  }

  WireResponse Attempt(const std::string& url, const std::string& body) {
    WireResponse r;
    CURL* h = curl_.get();
    curl_easy_reset(h);
    HeaderList headers;
    headers.Add("Content-Type: application/json");
    headers.Add("Accept: application/json");
    headers.Add("Expect:");  // no 100-continue round trip for large bodies
    if (!key_.empty()) headers.Add("Authorization: Bearer " + key_);
    char errbuf[CURL_ERROR_SIZE] = {0};
    curl_easy_setopt(h, CURLOPT_URL, url.c_str());
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, headers.get());
    curl_easy_setopt(h, CURLOPT_POST, 1L);
    curl_easy_setopt(h, CURLOPT_POSTFIELDS, body.data());
    curl_easy_setopt(h, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT_MS,
                     static_cast<long>(std::ceil(config_.connect_timeout_s * 1000.0)));
    curl_easy_setopt(h, CURLOPT_TIMEOUT_MS,
                     static_cast<long>(std::ceil(config_.timeout_s * 1000.0)));
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, OnBody);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, &r.body);
    curl_easy_setopt(h, CURLOPT_HEADERFUNCTION, OnHeader);
    curl_easy_setopt(h, CURLOPT_HEADERDATA, &r.headers);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, errbuf);
    curl_easy_setopt(h, CURLOPT_USERAGENT, "replanbench-vlm/0.1");
    const CURLcode rc = curl_easy_perform(h);
    if (rc != CURLE_OK) {
      r.status = 0;
      r.body.clear();
      r.transport_error = std::string(curl_easy_strerror(rc)) +
                          (errbuf[0] ? std::string(": ") + errbuf : std::string()) + " (" + url +
                          ")";
      return r;
    }
    long status = 0;
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &status);
    r.status = static_cast<int>(status);
    return r;
  }

  VlmConfig config_;
  ClientOptions options_;
  Rng rng_;
  CurlHandle curl_;
  std::string key_;
  bool key_loaded_ = false;
};

// seconds from a retry-after value: a number, or an HTTP date
double ParseRetryAfter(const std::string& v) {
  char* end = nullptr;
  const double seconds = std::strtod(v.c_str(), &end);
  if (end != v.c_str() && *end == '\0') return seconds;
  const time_t when = curl_getdate(v.c_str(), nullptr);
  if (when < 0) return -1.0;
  return static_cast<double>(when - std::time(nullptr));
}

}  // namespace

double RetryDelay(int retries_done, const std::map<std::string, std::string>& headers,
                  double jitter_u) {
  constexpr double kMaxRetryAfter = 60.0;
  double retry_after = -1.0;
  if (auto it = headers.find("retry-after-ms"); it != headers.end()) {
    char* end = nullptr;
    const double ms = std::strtod(it->second.c_str(), &end);
    if (end != it->second.c_str()) retry_after = ms / 1000.0;
  }
  if (retry_after < 0.0) {
    if (auto it = headers.find("retry-after"); it != headers.end()) {
      retry_after = ParseRetryAfter(it->second);
    }
  }
  if (retry_after > 0.0 && retry_after <= kMaxRetryAfter) return retry_after;
  const double base = std::min(0.5 * std::pow(2.0, retries_done), 8.0);
  return base * (1.0 - 0.25 * std::clamp(jitter_u, 0.0, 1.0));
}

bool ShouldRetry(const WireResponse& r) {
  if (auto it = r.headers.find("x-should-retry"); it != r.headers.end()) {
    if (it->second == "true") return true;
    if (it->second == "false") return false;
  }
  if (r.status == 0) return true;
  return r.status == 408 || r.status == 409 || r.status == 429 || r.status >= 500;
}

std::unique_ptr<Backend> MakeHttpBackend(const VlmConfig& config, const ClientOptions& options) {
  return std::make_unique<HttpBackend>(config, options);
}

}  // namespace replanbench::vlm::internal
