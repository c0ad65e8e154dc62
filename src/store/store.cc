#include "replanbench/store/store.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <system_error>
#include <thread>
#include <utility>

#include "replanbench/common/check.h"
#include "replanbench/common/hash.h"
#include "store_impl.h"

namespace replanbench::store {

namespace fs = std::filesystem;

namespace {

std::int64_t SeedToSql(std::uint64_t seed) { return static_cast<std::int64_t>(seed); }

std::string JsonArray(const std::vector<std::string>& items) {
  return nlohmann::json(items).dump();
}

std::string OrEmptyObject(const std::string& s) { return s.empty() ? "{}" : s; }

fs::path DatabasePath(const fs::path& dir_or_file) {
  if (dir_or_file.filename() == kDatabaseFile) return dir_or_file;
  if (fs::is_regular_file(dir_or_file)) return dir_or_file;
  return dir_or_file / kDatabaseFile;
}

Result<void> CheckSchemaVersion(Database& db) {
  auto version = db.QueryInt("PRAGMA user_version;");
  if (!version) return tl::unexpected(version.error());
  if (*version != kSchemaVersion) {
    throw InputError::At(db.path().string(), "PRAGMA user_version",
                         "results schema version " + std::to_string(kSchemaVersion),
                         "version " + std::to_string(*version) +
                             (*version == 0 ? " (not a replanbench results database)" : ""));
  }
  return {};
}

template <class T>
T OrThrow(Result<T> r, const std::string& what) {
  if (!r) throw StoreError(what + ": " + r.error().message);
  if constexpr (!std::is_void_v<T>) return std::move(*r);
}

// SQLite's quick check (every page and index, without comparing indexes to tables): a damaged
// database is a StoreError with SQLite's findings, before anything reads or writes it
void QuickCheck(Database& db, const fs::path& file) {
  Result<Statement> st = db.Prepare("PRAGMA quick_check(8);");
  std::string findings = st ? "" : st.error().message;
  while (st) {
    const Result<bool> row = st->Step();
    if (!row) findings = row.error().message;
    if (!row || !*row) break;
    const std::string line = st->Text(0);
    if (line != "ok") findings += (findings.empty() ? "" : "; ") + line;
  }
  if (!findings.empty()) {
    throw StoreError(file.string() + ": the results database is damaged (SQLite's quick_check: " +
                     findings + "); nothing was read or written");
  }
}

std::string HostName() {
  char host[256] = {0};
  if (gethostname(host, sizeof(host) - 1) != 0) return "unknown";
  return host;
}

}  // namespace

WriterLock::WriterLock(const fs::path& dir) {
  path_ = dir / kLockFile;
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw InputError(path_.string() + ": cannot open the run's lock file: " + std::strerror(errno));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    // the holder wrote "pid <n> host <h> since <utc>" when it took the lock
    std::string holder(256, '\0');
    const ssize_t n = ::pread(fd_, holder.data(), holder.size(), 0);
    holder.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\0')) holder.pop_back();
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw InputError(dir.string() + ": the run is being written by another process (" +
                       (holder.empty() ? std::string("holder unknown") : holder) + ", lock " +
                       path_.string() +
                       "); one writer per run directory: wait for it to finish, or choose "
                       "another --out");
    }
    throw InputError(path_.string() + ": cannot lock the run: " + std::strerror(err));
  }
  const std::string me =
      "pid " + std::to_string(::getpid()) + " host " + HostName() + " since " + NowUtcIso() + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw InputError(path_.string() + ": cannot write the run's lock file: " + why);
  }
}

WriterLock::WriterLock(WriterLock&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)) {}

WriterLock& WriterLock::operator=(WriterLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
  }
  return *this;
}

// the file stays: removing it would let a third process lock a new inode beside a holder
WriterLock::~WriterLock() {
  if (fd_ >= 0) ::close(fd_);
}

nlohmann::json ProvenanceJson(const Provenance& p) {
  nlohmann::json j;
  j["git_revision"] = p.git_revision;
  j["compiler"] = p.compiler;
  j["host"] = p.host;
  j["build_type"] = p.build_type;
  j["library_versions"] = p.library_versions;
  return j;
}

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

Store Store::Create(const fs::path& dir, const RunRecord& run) {
  std::error_code ec;
  fs::create_directories(dir / "images", ec);
  if (ec) throw InputError(dir.string() + ": cannot create the run directory: " + ec.message());
  const fs::path file = dir / kDatabaseFile;
  // the lock before the existence check: of two creators, the second finds the first's file
  auto impl = std::make_unique<Impl>();
  impl->lock.emplace(dir);
  if (fs::exists(file)) {
    throw InputError(file.string() +
                     ": a results database exists already (resume it, or choose another --out)");
  }
  impl->dir = dir;
  impl->writable = true;
  impl->db = OrThrow(Database::Open(file, Database::Mode::kCreate), file.string());
  Database& db = impl->db;
  OrThrow(db.Exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL;"), file.string());
  {
    Transaction tx(db);
    OrThrow(tx.Begin(), file.string());
    OrThrow(db.Exec(SchemaSql()), file.string());
    OrThrow(db.Exec("PRAGMA user_version = " + std::to_string(kSchemaVersion) + ";"),
            file.string());
    auto st = OrThrow(db.Prepare("INSERT INTO runs (run_id, created_utc, git_revision, "
                                 "grid_hash, shard_index, shard_count, provenance_json, "
                                 "config_json) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"),
                      file.string());
    st.Bind(1, run.run_id)
        .Bind(2, run.created_utc.empty() ? NowUtcIso() : run.created_utc)
        .Bind(3, run.git_revision)
        .Bind(4, run.grid_hash)
        .Bind(5, run.shard_index)
        .Bind(6, run.shard_count)
        .Bind(7, OrEmptyObject(run.provenance_json))
        .Bind(8, OrEmptyObject(run.config_json));
    OrThrow(st.Run(), file.string() + ": writing the run record");
    OrThrow(tx.Commit(), file.string());
  }
  OrThrow(impl->PrepareWrites(), file.string());
  return Store(std::move(impl));
}

Store Store::Open(const fs::path& dir) {
  const fs::path file = DatabasePath(dir);
  if (!fs::exists(file)) {
    throw InputError(file.string() + ": expected a results database (run.sqlite), found none");
  }
  auto impl = std::make_unique<Impl>();
  impl->dir = file.parent_path();
  impl->lock.emplace(impl->dir.empty() ? fs::path(".") : impl->dir);
  impl->writable = true;
  impl->db = OrThrow(Database::Open(file, Database::Mode::kReadWrite), file.string());
  QuickCheck(impl->db, file);
  OrThrow(CheckSchemaVersion(impl->db), file.string());
  OrThrow(impl->db.Exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL;"), file.string());
  OrThrow(impl->PrepareWrites(), file.string());
  return Store(std::move(impl));
}

Store Store::OpenReadOnly(const fs::path& dir) {
  const fs::path file = DatabasePath(dir);
  if (!fs::exists(file)) {
    throw InputError(file.string() + ": expected a results database (run.sqlite), found none");
  }
  auto impl = std::make_unique<Impl>();
  impl->dir = file.parent_path();
  // a WAL database needs its -shm file: in a directory we cannot write, a finished run (no
  // -wal left) is read as immutable; a -wal left there is read through the normal path
  const fs::path dir_of_file = impl->dir.empty() ? fs::path(".") : impl->dir;
  std::error_code ec;
  const bool finished = !fs::exists(fs::path(file.string() + "-wal"), ec);
  const bool read_only_dir = ::access(dir_of_file.c_str(), W_OK) != 0;
  const auto mode =
      finished && read_only_dir ? Database::Mode::kImmutable : Database::Mode::kReadOnly;
  impl->db = OrThrow(Database::Open(file, mode), file.string());
  QuickCheck(impl->db, file);
  OrThrow(CheckSchemaVersion(impl->db), file.string());
  return Store(std::move(impl));
}

std::vector<RunRecord> Store::Runs() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto st = OrThrow(impl_->db.Prepare("SELECT run_id, created_utc, git_revision, grid_hash, "
                                      "shard_index, shard_count, provenance_json, config_json "
                                      "FROM runs ORDER BY shard_index, run_id"),
                    impl_->db.path().string());
  std::vector<RunRecord> runs;
  while (OrThrow(st.Step(), impl_->db.path().string())) {
    RunRecord r;
    r.run_id = st.Text(0);
    r.created_utc = st.Text(1);
    r.git_revision = st.Text(2);
    r.grid_hash = st.Text(3);
    r.shard_index = static_cast<int>(st.Int(4));
    r.shard_count = static_cast<int>(st.Int(5));
    r.provenance_json = st.Text(6);
    r.config_json = st.Text(7);
    runs.push_back(std::move(r));
  }
  return runs;
}

const fs::path& Store::dir() const { return impl_->dir; }

Database& Store::db() { return impl_->db; }

Result<void> Store::BeginEpisode(const EpisodeRecord& e) {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Impl& m = *impl_;
  auto run_id = m.db.QueryText("SELECT run_id FROM runs ORDER BY shard_index, run_id LIMIT 1");
  if (!run_id) return tl::unexpected(run_id.error());
  const std::string key = e.Key();
  Transaction tx(m.db);
  RB_TRY(tx.Begin());
  const ConfigRecord& c = e.config;
  m.insert_config.Bind(1, c.Key())
      .Bind(2, c.vlm_config)
      .Bind(3, CorrectionModeName(c.corrections))
      .Bind(4, c.scenario_set)
      .Bind(5, SeedToSql(c.seed))
      .Bind(6, c.variant)
      .Bind(7, c.synthetic)
      .Bind(8, OrEmptyObject(c.options_json));
  RB_TRY(m.insert_config.Run());
  m.insert_episode.Bind(1, key)
      .Bind(2, *run_id)
      .Bind(3, c.Key())
      .Bind(4, e.scenario_id)
      .Bind(5, e.scenario_file)
      .Bind(6, e.trial)
      .Bind(7, e.task)
      .Bind(8, e.arm)
      .Bind(9, e.num_steps)
      .Bind(10, SeedToSql(e.seed))
      .Bind(11, e.started_utc.empty() ? NowUtcIso() : e.started_utc);
  if (auto r = m.insert_episode.Run(); !r) {
    return MakeError(ErrorCode::kInvalid, "episode " + key + ": " + r.error().message);
  }
  for (const auto& [input, sha256] : e.inputs) {
    m.insert_input.Bind(1, key).Bind(2, input).Bind(3, sha256);
    RB_TRY(m.insert_input.Run());
  }
  RB_TRY(tx.Commit());
  return {};
}

Result<void> Store::CommitStep(const StepRecord& s) {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Impl& m = *impl_;
  const std::string where = "episode " + s.episode_key + " step " + std::to_string(s.step_index);
  Transaction tx(m.db);
  RB_TRY(tx.Begin());
  // the episode must be running
  RB_TRY_ASSIGN(status, m.EpisodeStatus(s.episode_key));
  if (status != "running") {
    return MakeError(ErrorCode::kInvalid,
                     where + ": expected a running episode, found " +
                         (status.empty() ? std::string("none") : "status " + status));
  }
  m.insert_step.Bind(1, s.episode_key)
      .Bind(2, s.step_index)
      .Bind(3, s.instruction)
      .Bind(4, s.category)
      .Bind(5, OrEmptyObject(s.expectation_json))
      .Bind(6, OutcomeName(s.outcome))
      .Bind(7, static_cast<int>(s.attempts.size()))
      .Bind(8, s.internal_rejections)
      .Bind(9, s.external_rejections)
      .Bind(10, JsonArray(s.final_selection))
      .Bind(11, s.judge_task_success)
      .Bind(12, s.judge_selection_valid)
      .Bind(13, s.funnel.sampled)
      .Bind(14, s.funnel.collision_free)
      .Bind(15, s.funnel.reachable)
      .Bind(16, s.funnel.plannable)
      .Bind(17, s.context_json.empty() ? std::string("[]") : s.context_json)
      .Bind(18, s.error)
      .Bind(19, s.started_utc)
      .Bind(20, s.finished_utc)
      .Bind(21, s.wall_s)
      .Bind(22, s.valid_candidates);
  if (auto r = m.insert_step.Run(); !r) {
    return MakeError(ErrorCode::kInvalid, where + ": " + r.error().message);
  }
  for (const AttemptRecord& a : s.attempts) {
    RB_TRY(m.InsertImage(a.before_image));
    RB_TRY(m.InsertImage(a.after_image));
    RB_TRY(m.InsertImage(a.initial_image));
    for (const ImageRef& extra : a.extra_images) RB_TRY(m.InsertImage(extra));
    auto image = [](const std::optional<ImageRef>& ref) {
      return ref ? std::optional<std::string>(ref->sha256) : std::nullopt;
    };
    m.insert_attempt.Bind(1, s.episode_key)
        .Bind(2, s.step_index)
        .Bind(3, a.attempt_index)
        .Bind(4, JsonArray(a.selection))
        .Bind(5, a.selection_reason)
        .Bind(6, a.format_valid)
        .Bind(7, InternalVerdictName(a.internal_verdict))
        .Bind(8, a.internal_reason)
        .Bind(9, a.executed)
        .Bind(10, a.execution_ok)
        .Bind(11, ExternalVerdictName(a.external_verdict))
        .Bind(12, a.external_reason)
        .Bind(13, a.judge_task_success)
        .Bind(14, a.judge_selection_valid)
        .Bind(15, a.judge_detail_json)
        .Bind(16, a.truth_selection_consistent)
        .Bind(17, a.truth_execution_succeeded);
    int col = 18;
    for (const auto& ref : {image(a.before_image), image(a.after_image), image(a.initial_image)}) {
      if (ref) {
        m.insert_attempt.Bind(col, *ref);
      } else {
        m.insert_attempt.BindNull(col);
      }
      ++col;
    }
    m.insert_attempt.Bind(21, a.error);
    m.insert_attempt.Bind(22, JsonArray(a.physics_warnings));
    m.insert_attempt.Bind(23, FailureKindName(a.failure_kind));
    if (auto r = m.insert_attempt.Run(); !r) {
      return MakeError(ErrorCode::kInvalid, where + " attempt " + std::to_string(a.attempt_index) +
                                                ": " + r.error().message);
    }
    for (const ModelCallRecord& c : a.calls) {
      m.insert_call.Bind(1, s.episode_key)
          .Bind(2, s.step_index)
          .Bind(3, a.attempt_index)
          .Bind(4, c.call_index)
          .Bind(5, c.role)
          .Bind(6, c.backend)
          .Bind(7, c.model_id)
          .Bind(8, c.request_hash)
          .Bind(9, c.prompt_template_hash)
          .Bind(10, c.latency_s)
          .Bind(11, c.latency_modelled)
          .Bind(12, c.prompt_tokens)
          .Bind(13, c.completion_tokens)
          .Bind(14, c.reasoning_tokens)
          .Bind(15, c.raw_answer)
          .Bind(16, c.parsed_json)
          .Bind(17, c.outcome_class)
          .Bind(18, c.error)
          .Bind(19, c.http_attempts)
          .Bind(20, c.evidence_json);
      if (auto r = m.insert_call.Run(); !r) {
        return MakeError(ErrorCode::kInvalid,
                         where + " attempt " + std::to_string(a.attempt_index) + " call " +
                             std::to_string(c.call_index) + ": " + r.error().message);
      }
    }
  }
  RB_TRY(tx.Commit());
  return {};
}

Result<void> Store::FinishEpisode(const std::string& episode_key, Outcome outcome,
                                  const std::string& finished_utc, double wall_s,
                                  const std::string& error) {
  RB_CHECK_MSG(impl_->writable, "store opened read-only");
  // a complete episode has every picture it references on disk
  RB_TRY(FlushImages());
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Impl& m = *impl_;
  Transaction tx(m.db);
  RB_TRY(tx.Begin());
  m.finish_episode.Bind(1, episode_key)
      .Bind(2, OutcomeName(outcome))
      .Bind(3, finished_utc.empty() ? NowUtcIso() : finished_utc)
      .Bind(4, wall_s)
      .Bind(5, error);
  RB_TRY(m.finish_episode.Run());
  if (m.db.Changes() != 1) {
    return MakeError(ErrorCode::kInvalid,
                     "episode " + episode_key + ": expected a running episode to finish");
  }
  RB_TRY(tx.Commit());
  return {};
}

// the content address of a picture: SHA-256 of its size and pixels (not of the PNG's bytes, so
// the name is known before the encoding and does not depend on the encoder's version)
std::string ImageSha(const Image& image) {
  const std::string header = "replanbench image v2 " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + "x" + std::to_string(image.channels) +
                             "\n";
  return Sha256Hex(
      {std::string_view(header),
       std::string_view(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size())});
}

namespace {

ImageRef RefOf(const Image& image, const std::string& kind) {
  ImageRef ref;
  ref.sha256 = ImageSha(image);
  ref.width = image.width;
  ref.height = image.height;
  ref.kind = kind;
  return ref;
}

// Encodes `image` into `target` through a temporary file and an atomic rename.
Result<void> WritePngFile(const Image& image, const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  const std::vector<std::uint8_t> png = EncodePng(image);
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  std::ostringstream tmp_name;
  tmp_name << target.filename().string() << ".tmp." << ::getpid() << "."
           << std::hash<std::thread::id>()(std::this_thread::get_id()) << "." << counter++;
  const fs::path tmp = target.parent_path() / tmp_name.str();
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    out.flush();
    if (!out) {
      fs::remove(tmp, ec);
      return MakeError(ErrorCode::kIo, "cannot write " + tmp.string());
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return MakeError(ErrorCode::kIo, "cannot rename into " + target.string() + ": " + ec.message());
  }
  return {};
}

}  // namespace

Store::Impl::ImageWriter::~ImageWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex);
    stop = true;
  }
  wake.notify_all();
  if (thread.joinable()) thread.join();
}

Result<void> Store::Impl::ImageWriter::Enqueue(const fs::path& target,
                                               std::shared_ptr<const Image> image) {
  std::lock_guard<std::mutex> lock(mutex);
  if (!error.empty()) return MakeError(ErrorCode::kIo, error);
  std::error_code ec;
  const std::string name = target.stem().string();
  if (pending.count(name) || fs::exists(target, ec)) return {};
  if (!thread.joinable()) thread = std::thread([this] { Run(); });
  pending.insert(name);
  queue.emplace_back(target, std::move(image));
  wake.notify_one();
  return {};
}

void Store::Impl::ImageWriter::Run() {
  std::unique_lock<std::mutex> lock(mutex);
  for (;;) {
    wake.wait(lock, [&] { return stop || !queue.empty(); });
    if (queue.empty()) return;  // stopped, and everything written
    auto [target, image] = std::move(queue.front());
    queue.pop_front();
    ++writing;
    lock.unlock();
    const Result<void> written = WritePngFile(*image, target);
    lock.lock();
    --writing;
    pending.erase(target.stem().string());
    if (!written && error.empty()) error = written.error().ToString();
    if (queue.empty() && writing == 0) drained.notify_all();
  }
}

Result<void> Store::Impl::ImageWriter::Flush() {
  std::unique_lock<std::mutex> lock(mutex);
  drained.wait(lock, [&] { return queue.empty() && writing == 0; });
  if (!error.empty()) return MakeError(ErrorCode::kIo, error);
  return {};
}

Result<ImageRef> Store::PutImage(const Image& image, const std::string& kind) {
  const ImageRef ref = RefOf(image, kind);
  const fs::path target = ImagePath(ref.sha256);
  std::error_code ec;
  if (fs::exists(target, ec)) return ref;
  RB_TRY(WritePngFile(image, target));
  return ref;
}

Result<ImageRef> Store::PutImage(const std::shared_ptr<const Image>& image,
                                 const std::string& kind) {
  static constexpr std::size_t kKept = 256;
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.images_mutex);
    auto it = m.put_images.find(image.get());
    if (it != m.put_images.end() && it->second.first.lock() == image) {
      ImageRef ref = it->second.second;
      ref.kind = kind;
      return ref;
    }
  }
  const ImageRef ref = RefOf(*image, kind);
  RB_TRY(m.writer.Enqueue(ImagePath(ref.sha256), image));
  std::lock_guard<std::mutex> lock(m.images_mutex);
  auto [it, fresh] = m.put_images.insert_or_assign(
      image.get(), std::make_pair(std::weak_ptr<const Image>(image), ref));
  if (fresh) {
    m.put_order.push_back(image.get());
    while (m.put_order.size() > kKept) {
      m.put_images.erase(m.put_order.front());
      m.put_order.pop_front();
    }
  }
  return ref;
}

Result<void> Store::FlushImages() { return impl_->writer.Flush(); }

fs::path Store::ImagePath(const std::string& sha256) const {
  return impl_->dir / "images" / (sha256 + ".png");
}

}  // namespace replanbench::store
