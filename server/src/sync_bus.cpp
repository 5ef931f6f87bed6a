// The sync bus on NATS JetStream (see sync_bus.hpp), with the C client from Debian (libnats,
// <nats/nats.h>): one connection per replica, reconnecting by itself; an ordered push consumer
// (ephemeral, in stream order, re-made by the library after a gap or a server restart) for the
// live deliveries; a short-lived ordered consumer filtered on one robot's subject for each read
// of its older messages.
#include "pss/server/sync_bus.hpp"

#include <nats/nats.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "pss/server/service_error.hpp"

namespace pss {

namespace {

constexpr const char* kStream = "PSS_SYNCS";
constexpr const char* kSubjects = "pss.sync.*";
constexpr const char* kSubjectPrefix = "pss.sync.";
constexpr std::int64_t kNanosPerSecond = 1000000000;
// how long start() waits for the newest message of every robot (a minute: a stream of 100 000
// robots is delivered in a few seconds)
constexpr auto kCatchUp = std::chrono::seconds(60);
// the live consumer's heartbeat: a consumer lost with a restarted server is noticed (and re-made
// by the library) within a few of them
constexpr std::int64_t kHeartbeatNanos = kNanosPerSecond;
// at start-up a JetStream request that times out (a server just started, a loaded machine) is
// asked again for this long before the replica gives up
constexpr auto kStartupPatience = std::chrono::seconds(30);
// a stream being made by another replica can overlap ours for a moment: read it again this
// often, this many times
constexpr auto kOverlapRetry = std::chrono::milliseconds(100);
constexpr int kOverlapRetries = 50;

std::string nats_text(natsStatus s) {
  const char* last = nats_GetLastError(nullptr);
  return last != nullptr && *last != '\0' ? last : natsStatus_GetText(s);
}

std::int64_t millis(double seconds) {
  return static_cast<std::int64_t>(seconds * 1000.0);
}

// the robot of a subject pss.sync.<robot>; empty for any other
std::string robot_of(const char* subject) {
  const std::string s = subject != nullptr ? subject : "";
  return s.rfind(kSubjectPrefix, 0) == 0 ? s.substr(std::string(kSubjectPrefix).size()) : "";
}

// one message of the stream as a sync; nullopt for one that is not ours (it is passed over)
std::optional<StoredSync> stored_sync(natsMsg* msg, std::uint64_t seq) {
  const std::string robot = robot_of(natsMsg_GetSubject(msg));
  if (robot.empty() || !valid_robot_id(robot)) return std::nullopt;
  try {
    StoredSync s{parse_sync(std::string_view(natsMsg_GetData(msg),
                                             static_cast<std::size_t>(natsMsg_GetDataLength(msg)))),
                 seq};
    s.message.robot = robot;
    return s;
  } catch (const Error&) {
    return std::nullopt;
  }
}

class NatsSyncBus : public SyncBus {
 public:
  explicit NatsSyncBus(const NatsOptions& options) : options_(options) {
    // the connection: fails now when no server answers, reconnects for ever once made
    natsStatus s = natsOptions_Create(&opts_);
    std::vector<const char*> urls;
    for (const auto& u : options_.servers) urls.push_back(u.c_str());
    if (s == NATS_OK) s = natsOptions_SetServers(opts_, urls.data(), static_cast<int>(urls.size()));
    if (s == NATS_OK) s = natsOptions_SetTimeout(opts_, millis(options_.timeout));
    if (s == NATS_OK) s = natsOptions_SetMaxReconnect(opts_, -1);
    if (s == NATS_OK) s = natsOptions_SetReconnectWait(opts_, 250);
    if (s == NATS_OK) s = natsOptions_SetRetryOnFailedConnect(opts_, false, nullptr, nullptr);
    if (s != NATS_OK) fail("--nats: " + nats_text(s));
    s = natsConnection_Connect(&nc_, opts_);
    if (s != NATS_OK) fail("--nats: cannot reach " + joined() + ": " + nats_text(s));
    jsOptions jo;
    jsOptions_Init(&jo);
    jo.Wait = millis(options_.timeout);
    s = natsConnection_JetStream(&js_, nc_, &jo);
    if (s != NATS_OK) fail("--nats: " + nats_text(s));
    ensure_stream();
  }

  ~NatsSyncBus() override {
    stop();
    release();
  }

  void start(Deliver deliver) override {
    deliver_ = std::move(deliver);
    // where the stream ends now: caught up once a message at or past it is delivered (the
    // newest message of the stream is the newest of its robot, so it is among the first)
    std::uint64_t last = 0;
    {
      jsStreamInfo* si = nullptr;
      jsErrCode jerr = static_cast<jsErrCode>(0);
      const auto deadline = std::chrono::steady_clock::now() + kStartupPatience;
      natsStatus s = NATS_TIMEOUT;
      while (s == NATS_TIMEOUT && std::chrono::steady_clock::now() < deadline)
        s = js_GetStreamInfo(&si, js_, kStream, nullptr, &jerr);
      if (s != NATS_OK)
        throw Error("--nats: cannot read the stream " + std::string(kStream) + ": " + nats_text(s));
      last = si->State.LastSeq;
      jsStreamInfo_Destroy(si);
    }
    // the newest message of each robot, then every new one
    jsSubOptions so;
    jsSubOptions_Init(&so);
    so.Stream = kStream;
    so.Ordered = true;
    so.Config.DeliverPolicy = js_DeliverLastPerSubject;
    so.Config.Heartbeat = kHeartbeatNanos;
    jsErrCode jerr = static_cast<jsErrCode>(0);
    const natsStatus s =
        js_Subscribe(&live_, js_, kSubjects, &NatsSyncBus::on_live, this, nullptr, &so, &jerr);
    if (s != NATS_OK)
      throw Error("--nats: cannot consume the stream " + std::string(kStream) + ": " +
                  nats_text(s));
    // no message is dropped for being slow: JetStream's flow control paces the deliveries
    natsSubscription_SetPendingLimits(live_, -1, -1);
    std::unique_lock lock(mutex_);
    if (!caught_up_.wait_for(lock, kCatchUp, [&] { return delivered_ >= last; }))
      throw Error("--nats: the stream " + std::string(kStream) +
                  " did not deliver its newest "
                  "messages within " +
                  std::to_string(kCatchUp.count()) + " s");
  }

  void stop() override {
    if (live_ == nullptr) return;
    natsSubscription_Unsubscribe(live_);
    // the callback may be running: wait for it (it holds delivering_ while it runs)
    {
      std::unique_lock lock(mutex_);
      stopped_ = true;
      idle_.wait(lock, [&] { return !delivering_; });
    }
    natsSubscription_Destroy(live_);
    live_ = nullptr;
  }

  Published publish(const std::string& robot, const std::string& line,
                    std::uint64_t expected) override {
    check_connected();
    const std::string subject = kSubjectPrefix + robot;
    jsPubOptions po;
    jsPubOptions_Init(&po);
    po.MaxWait = millis(options_.timeout);
    if (expected == 0)
      po.ExpectNoMessage = true;
    else
      po.ExpectLastSubjectSeq = expected;
    jsPubAck* ack = nullptr;
    jsErrCode jerr = static_cast<jsErrCode>(0);
    const natsStatus s = js_Publish(&ack, js_, subject.c_str(), line.data(),
                                    static_cast<int>(line.size()), &po, &jerr);
    if (s == NATS_OK) {
      Published p;
      p.stored = true;
      p.newest.seq = ack->Sequence;
      p.newest.message = parse_sync(std::string_view(line));
      p.newest.message.robot = robot;
      jsPubAck_Destroy(ack);
      return p;
    }
    // another replica stored a newer one meanwhile: that one, to compare with
    if (jerr == JSStreamWrongLastSequenceErr) {
      Published p;
      if (auto newest = last(robot)) p.newest = std::move(*newest);
      return p;
    }
    throw ServiceError(
        503, "the sync stream (NATS JetStream) did not acknowledge the sync: " + nats_text(s));
  }

  std::vector<SyncMessage> tail(const std::string& robot, std::size_t n,
                                double max_stamp) const override {
    std::deque<SyncMessage> kept;
    read(robot, [&](const SyncMessage& m) {
      if (m.stamp > max_stamp) return false;
      kept.push_back(m);
      if (kept.size() > n) kept.pop_front();
      return true;
    });
    return {kept.begin(), kept.end()};
  }

  std::unique_ptr<SyncSlice> slice(const std::string& robot, std::optional<double> from,
                                   std::optional<double> to, std::size_t limit) const override {
    std::string text;
    std::size_t count = 0;
    std::optional<double> next_from;
    read(robot, [&](const SyncMessage& m) {
      if (from && m.stamp < *from) return true;
      if (to && m.stamp > *to) return false;
      if (count == limit) {
        next_from = m.stamp;
        return false;
      }
      text += to_json(m).dump() + "\n";
      ++count;
      return true;
    });
    return std::make_unique<SyncSlice>(std::move(text), count, next_from);
  }

 private:
  [[noreturn]] void fail(const std::string& message) {
    release();
    throw Error(message);
  }

  void release() {
    if (js_ != nullptr) jsCtx_Destroy(js_);
    if (nc_ != nullptr) {
      natsConnection_Close(nc_);
      natsConnection_Destroy(nc_);
    }
    if (opts_ != nullptr) natsOptions_Destroy(opts_);
    js_ = nullptr;
    nc_ = nullptr;
    opts_ = nullptr;
  }

  // reconnecting: say so now rather than wait for the time-out
  void check_connected() const {
    if (natsConnection_Status(nc_) != NATS_CONN_STATUS_CONNECTED)
      throw ServiceError(
          503, "the sync stream (NATS JetStream) is unreachable: reconnecting to " + joined());
  }

  std::string joined() const {
    std::string all;
    for (const auto& u : options_.servers) all += (all.empty() ? "" : ",") + u;
    return all;
  }

  void ensure_stream() {
    const auto deadline = std::chrono::steady_clock::now() + kStartupPatience;
    const auto again = [&](natsStatus s) {
      return s == NATS_TIMEOUT && std::chrono::steady_clock::now() < deadline;
    };
    int overlaps = 0;
    for (;;) {
      // there already (another replica made it, or an operator with other limits): kept as it is
      jsStreamInfo* si = nullptr;
      jsErrCode jerr = static_cast<jsErrCode>(0);
      natsStatus s = js_GetStreamInfo(&si, js_, kStream, nullptr, &jerr);
      if (s == NATS_OK) {
        jsStreamInfo_Destroy(si);
        return;
      }
      if (again(s)) continue;
      if (jerr == JSNotEnabledErr || jerr == JSNotEnabledForAccountErr || s == NATS_NO_RESPONDERS)
        fail("--nats: JetStream is not enabled on " + joined() + " (nats-server --jetstream)");
      if (s != NATS_NOT_FOUND && jerr != JSStreamNotFoundErr)
        fail("--nats: cannot read the stream " + std::string(kStream) + ": " + nats_text(s));
      // made here: one subject per robot, its newest messages kept
      jsStreamConfig sc;
      jsStreamConfig_Init(&sc);
      const char* subjects[] = {kSubjects};
      sc.Name = kStream;
      sc.Description = "PSS sync messages, pss.sync.<robot>";
      sc.Subjects = subjects;
      sc.SubjectsLen = 1;
      sc.MaxMsgsPerSubject = options_.keep_per_robot;
      sc.Storage = js_FileStorage;
      sc.Replicas = options_.stream_replicas;
      sc.Discard = js_DiscardOld;
      jerr = static_cast<jsErrCode>(0);
      s = js_AddStream(&si, js_, &sc, nullptr, &jerr);
      if (s == NATS_OK) {
        jsStreamInfo_Destroy(si);
        return;
      }
      if (jerr == JSStreamNameExistErr) return;  // another replica was quicker
      if (again(s)) continue;                    // made or not: read it again
      // another replica making it at the same moment can be answered "subjects overlap" before
      // its stream can be read: read it again, for a while (longer, the subjects are another
      // stream's)
      if (jerr == JSStreamSubjectOverlapErr && overlaps++ < kOverlapRetries) {
        std::this_thread::sleep_for(kOverlapRetry);
        continue;
      }
      fail("--nats: cannot create the stream " + std::string(kStream) + ": " + nats_text(s));
    }
  }

  // the stream's newest message of the robot
  std::optional<StoredSync> last(const std::string& robot) const {
    check_connected();
    const std::string subject = kSubjectPrefix + robot;
    natsMsg* msg = nullptr;
    jsErrCode jerr = static_cast<jsErrCode>(0);
    const natsStatus s = js_GetLastMsg(&msg, js_, kStream, subject.c_str(), nullptr, &jerr);
    if (s == NATS_NOT_FOUND) return std::nullopt;
    if (s != NATS_OK)
      throw ServiceError(503, "the sync stream (NATS JetStream) cannot be read: " + nats_text(s));
    auto out = stored_sync(msg, natsMsg_GetSequence(msg));
    natsMsg_Destroy(msg);
    return out;
  }

  // Visits the robot's messages in stream order, each newer than the one before (a message not
  // newer than its predecessor is passed over, as the live replicas do), until `visit` answers
  // false. Reads up to the robot's newest message at the time of the call.
  template <typename Visit>
  void read(const std::string& robot, Visit visit) const {
    const auto newest = last(robot);
    if (!newest) return;
    const std::string subject = kSubjectPrefix + robot;
    jsSubOptions so;
    jsSubOptions_Init(&so);
    so.Stream = kStream;
    so.Ordered = true;
    so.Config.DeliverPolicy = js_DeliverAll;
    natsSubscription* sub = nullptr;
    jsErrCode jerr = static_cast<jsErrCode>(0);
    natsStatus s = js_SubscribeSync(&sub, js_, subject.c_str(), nullptr, &so, &jerr);
    if (s != NATS_OK)
      throw ServiceError(503, "the sync stream (NATS JetStream) cannot be read: " + nats_text(s));
    std::optional<double> previous;
    for (;;) {
      natsMsg* msg = nullptr;
      s = natsSubscription_NextMsg(&msg, sub, millis(options_.timeout));
      if (s != NATS_OK) break;
      jsMsgMetaData* meta = nullptr;
      std::uint64_t seq = 0;
      if (natsMsg_GetMetaData(&meta, msg) == NATS_OK) {
        seq = meta->Sequence.Stream;
        jsMsgMetaData_Destroy(meta);
      }
      const auto m = stored_sync(msg, seq);
      natsMsg_Destroy(msg);
      bool go_on = seq < newest->seq;
      if (m && (!previous || m->message.stamp > *previous)) {
        previous = m->message.stamp;
        go_on = visit(m->message) && go_on;
      }
      if (!go_on) break;
    }
    natsSubscription_Unsubscribe(sub);
    natsSubscription_Destroy(sub);
    if (s != NATS_OK)
      throw ServiceError(503, "the sync stream (NATS JetStream) cannot be read: " + nats_text(s));
  }

  static void on_live(natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
    auto& bus = *static_cast<NatsSyncBus*>(closure);
    {
      const std::lock_guard lock(bus.mutex_);
      if (bus.stopped_) {
        natsMsg_Destroy(msg);
        return;
      }
      bus.delivering_ = true;
    }
    jsMsgMetaData* meta = nullptr;
    std::uint64_t seq = 0;
    if (natsMsg_GetMetaData(&meta, msg) == NATS_OK) {
      seq = meta->Sequence.Stream;
      jsMsgMetaData_Destroy(meta);
    }
    if (const auto m = stored_sync(msg, seq)) bus.deliver_(*m);
    natsMsg_Destroy(msg);
    {
      const std::lock_guard lock(bus.mutex_);
      bus.delivering_ = false;
      bus.delivered_ = std::max(bus.delivered_, seq);
    }
    bus.idle_.notify_all();
    bus.caught_up_.notify_all();
  }

  NatsOptions options_;
  natsOptions* opts_ = nullptr;
  natsConnection* nc_ = nullptr;
  jsCtx* js_ = nullptr;
  natsSubscription* live_ = nullptr;
  Deliver deliver_;
  std::mutex mutex_;  // guards the delivery state below
  std::condition_variable caught_up_, idle_;
  std::uint64_t delivered_ = 0;  // the highest stream sequence delivered
  bool delivering_ = false, stopped_ = false;
};

}  // namespace

std::vector<std::string> parse_nats_servers(const std::string& text) {
  // nats://HOST:PORT, the scheme optional; HOST a name or an IPv4 address
  static const std::regex url(R"((nats://)?([A-Za-z0-9.-]+|\[[0-9A-Fa-f:.]+\]):([0-9]{1,5}))");
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string one = text.substr(start, comma - start);
    std::smatch m;
    if (!std::regex_match(one, m, url) || std::stoi(m[3]) < 1 || std::stoi(m[3]) > 65535)
      throw Error("--nats: '" + one.substr(0, 80) +
                  "' is not a nats://HOST:PORT URL (several: comma-separated)");
    out.push_back("nats://" + m[2].str() + ":" + m[3].str());
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::unique_ptr<SyncBus> connect_nats(const NatsOptions& options) {
  if (options.servers.empty()) throw Error("--nats: no server given");
  if (options.keep_per_robot < 1) throw Error("--nats-keep: expected at least 1");
  return std::make_unique<NatsSyncBus>(options);
}

}  // namespace pss
