#include "linux/dds/sphere_exchange.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string_view>

#include <pthread.h>
#include <unistd.h>

#include <dds/dds.h>

#include "cfk_msgs/msg/SphereSet.h"
#include "linux/clock.hpp"
#include "linux/dds/sphere_qos.hpp"
#include "linux/dds/sphere_set.hpp"
#include "linux/record/allocation_count.hpp"

namespace cfk::dds {

namespace {

using Sample = cfk_msgs_msg_dds__SphereSet_;

std::string escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '<' || c == '>' || c == '&' || c == '"') return "";  // refused by the config reader already
    out += c;
  }
  return out;
}

std::uint64_t wall_ns() { return static_cast<std::uint64_t>(dds_time()); }

constexpr std::size_t kThreadStack = 512U * 1024U;

/// The remote participants DDS Security refused, each once by its GUID. Cyclone 0.10 gives an
/// application no count of them, only its log ("Remote secure participant <guid> not allowed": a
/// secure participant whose security attributes no local one shares, another cell's governance;
/// "Could not get remote participant <guid> permissions": permissions the cell's CA did not sign),
/// so this is the process's log sink: it counts those lines, once an exchange's participant is
/// there, and writes every line on to stderr (without Cyclone's time stamp header). A participant
/// with no certificate at all is dropped at discovery without a log line, and is not counted.
/// Remembers kRemembered GUIDs; past them each line counts.
class RefusalLog {
 public:
  static RefusalLog& instance() {
    static RefusalLog log;
    return log;
  }
  void install() {
    std::call_once(installed_, [this] { dds_set_log_sink(&RefusalLog::sink, this); });
  }
  /// Counts only while an exchange's participant is there: before it the domain's discovery may
  /// find a real peer no local participant matches yet ("not allowed", for now).
  void arm(bool on) {
    std::lock_guard<std::mutex> lock(mutex_);
    armed_ += on ? 1 : -1;
  }
  /// The participants refused, less those of `admitted` (a participant refused at one moment and
  /// matched at another — a peer whose handshake ran as this participant was still starting — is
  /// no rogue).
  [[nodiscard]] std::uint64_t count_except(const std::vector<std::string>& admitted) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::uint64_t n = count_;
    for (std::size_t k = 0; k < remembered_; ++k) {
      if (std::find(admitted.begin(), admitted.end(), std::string(guids_[k].data())) != admitted.end()) --n;
    }
    return n;
  }

 private:
  static constexpr std::size_t kRemembered = 64;
  static constexpr std::size_t kGuidChars = 40;  ///< "xxxxxxxx:xxxxxxxx:xxxxxxxx:xxxxxxxx" and a margin
  static void sink(void* self, const dds_log_data_t* data) {
    // Cyclone's own sink ends each piece with a newline (its size leaves it out).
    (void)!std::fwrite(data->message, 1, data->size, stderr);
    (void)!std::fputc('\n', stderr);
    static_cast<RefusalLog*>(self)->note(std::string_view(data->message, data->size));
  }
  void note(std::string_view line) {
    for (const std::string_view marker :
         {std::string_view("Remote secure participant "), std::string_view("Could not get remote participant ")}) {
      const std::size_t at = line.find(marker);
      if (at == std::string_view::npos) continue;
      std::string_view guid = line.substr(at + marker.size());
      guid = guid.substr(0, std::min(guid.find(' '), kGuidChars));
      std::lock_guard<std::mutex> lock(mutex_);
      if (armed_ <= 0) return;
      for (std::size_t k = 0; k < remembered_; ++k) {
        if (std::string_view(guids_[k].data()) == guid) return;  // this one is counted already
      }
      ++count_;
      if (remembered_ < kRemembered) {
        std::array<char, kGuidChars + 1>& slot = guids_[remembered_++];
        guid.copy(slot.data(), guid.size());
        slot[guid.size()] = '\0';
      }
      return;
    }
  }
  std::once_flag installed_;
  mutable std::mutex mutex_;
  std::array<std::array<char, kGuidChars + 1>, kRemembered> guids_{};
  std::size_t remembered_ = 0;
  std::uint64_t count_ = 0;
  int armed_ = 0;  ///< exchanges whose participant is there
};

}  // namespace

namespace {

/// The files of one participant of a secured cell, as tools/cell-certs names them.
std::array<std::string, 5> security_files(const std::string& identity) {
  return {"ca.cert.pem", "governance.p7s", identity + ".cert.pem", identity + ".key.pem",
          identity + ".permissions.p7s"};
}

/// DDS Security with Cyclone's built-in plugins (Debian's libddsc finds them by these names):
/// authentication by the cell's CA, access control by its governance and this participant's
/// permissions, both signed by the same CA.
std::string security_xml(const DdsSettings& s, const std::string& identity) {
  const std::string dir = "file:" + escaped(s.security) + "/";
  const std::array<std::string, 5> f = security_files(escaped(identity));
  return "<Security><Authentication><Library path=\"dds_security_auth\" initFunction=\"init_authentication\" "
         "finalizeFunction=\"finalize_authentication\"/><IdentityCA>" +
         dir + f[0] + "</IdentityCA><IdentityCertificate>" + dir + f[2] + "</IdentityCertificate><PrivateKey>" + dir +
         f[3] +
         "</PrivateKey></Authentication><AccessControl><Library path=\"dds_security_ac\" "
         "initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/><PermissionsCA>" +
         dir + f[0] + "</PermissionsCA><Governance>" + dir + f[1] + "</Governance><Permissions>" + dir + f[4] +
         "</Permissions></AccessControl><Cryptographic><Library path=\"dds_security_crypto\" "
         "initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/></Cryptographic></Security>";
}

}  // namespace

std::string cyclone_xml(const DdsSettings& s, const std::string& identity) {
  std::string peers;
  for (const std::string& p : s.peers) peers += "<Peer address=\"" + escaped(p) + "\"/>";
  return "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"" + escaped(s.interface) +
         "\"/></Interfaces><AllowMulticast>" + std::string(s.multicast ? "true" : "false") +
         "</AllowMulticast></General><Discovery><ParticipantIndex>auto"
         "</ParticipantIndex><MaxAutoParticipantIndex>" +
         std::to_string(s.max_participants - 1) + "</MaxAutoParticipantIndex><Peers>" + peers + "</Peers></Discovery>" +
         (s.security.empty() || identity.empty() ? "" : security_xml(s, identity)) + "</Domain></CycloneDDS>";
}

std::string missing_security_file(const DdsSettings& s, const std::string& identity) {
  if (s.security.empty()) return "";
  for (const std::string& f : security_files(identity)) {
    if (access((s.security + "/" + f).c_str(), R_OK) != 0) return s.security + "/" + f;
  }
  return "";
}

std::string sphere_topic(const std::string& ros_namespace, int robot) {
  return "rt/" + ros_namespace + "/robot_" + std::to_string(robot) + "/spheres";
}

/// Cyclone's entities, and one listener context per peer reader (the robot it hears).
struct SphereExchange::Impl {
  struct Reader {
    SphereExchange* owner = nullptr;
    int robot = 0;
    dds_entity_t reader = 0;
    // The sequence is bounded (<= 420 values, the IDL): Cyclone drops a longer set on receipt, so
    // it never grows this buffer. Its frame_id string is Cyclone's (allocated once, then reused).
    std::array<double, kMaxSphereValues> values{};
    Sample sample{};
    Reader() {
      sample.spheres._buffer = values.data();
      sample.spheres._maximum = kMaxSphereValues;
      sample.spheres._release = false;
    }
    ~Reader() { dds_free(sample.header.frame_id); }
    Reader(const Reader&) = delete;
    Reader& operator=(const Reader&) = delete;
  };
  dds_entity_t domain = 0, participant = 0, writer = 0;
  std::vector<std::unique_ptr<Reader>> readers;
  // The participants (GUIDs as Cyclone's log writes them) whose writers a reader here ever matched:
  // admitted peers, at most kMaxAdmitted (written on Cyclone's thread).
  static constexpr std::size_t kMaxAdmitted = 64;
  std::mutex admitted_mutex;
  std::vector<std::string> admitted;
  // The outgoing sample, its spheres in fixed storage (Cyclone serialises it in dds_write).
  std::array<double, kMaxSphereValues> values{};
  Sample sample{};

  static void on_data(dds_entity_t reader, void* arg) {
    auto* r = static_cast<Reader*>(arg);
    // Taken into the reader's own sample: its sphere buffer holds the largest set, so Cyclone
    // deserialises into it without allocating (a loan would allocate and free one per set).
    void* samples[1] = {&r->sample};
    dds_sample_info_t info[1];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, info, 1, 1);
      if (n <= 0) return;
      if (info[0].valid_data) {
        const auto* s = static_cast<const Sample*>(samples[0]);
        std::array<proto::BroadcastSphere, kMaxBroadcastSpheres> spheres{};
        const int count = spheres_in(s->spheres._length);
        const std::uint64_t stamp =
            static_cast<std::uint64_t>(s->header.stamp.sec) * 1'000'000'000ULL + s->header.stamp.nanosec;
        if (s->robot != r->robot || count < 1) {
          r->owner->on_sample(r->robot, s->counter, nullptr, 0, stamp);  // refused
        } else {
          for (int i = 0; i < count; ++i)
            spheres[static_cast<unsigned>(i)] = get_sphere(s->spheres._buffer + kValuesPerSphere * i);
          r->owner->on_sample(r->robot, s->counter, spheres.data(), count, stamp);
        }
      }
    }
  }
  static void on_matched(dds_entity_t reader, const dds_subscription_matched_status_t status, void* arg) {
    if (status.current_count_change <= 0) return;
    dds_builtintopic_endpoint_t* w = dds_get_matched_publication_data(reader, status.last_publication_handle);
    if (w == nullptr) return;
    // Cyclone's log prints a GUID as four 32-bit words in hex (PGUIDFMT); dds_guid_t holds them big-endian.
    std::array<std::uint32_t, 4> word{};
    for (std::size_t i = 0; i < 16; ++i) word[i / 4] = (word[i / 4] << 8U) | w->participant_key.v[i];
    dds_builtintopic_free_endpoint(w);
    char text[48];
    (void)std::snprintf(text, sizeof text, "%x:%x:%x:%x", word[0], word[1], word[2], word[3]);
    Impl& im = *static_cast<Reader*>(arg)->owner->impl_;
    std::lock_guard<std::mutex> lock(im.admitted_mutex);
    if (im.admitted.size() < kMaxAdmitted &&
        std::find(im.admitted.begin(), im.admitted.end(), text) == im.admitted.end())
      im.admitted.emplace_back(text);
  }
  static void on_deadline(dds_entity_t, const dds_requested_deadline_missed_status_t status, void* arg) {
    auto* r = static_cast<Reader*>(arg);
    std::lock_guard<std::mutex> lock(r->owner->mutex_);
    r->owner->counters_.deadline_missed += status.total_count_change;
  }
  static void on_liveliness(dds_entity_t, const dds_liveliness_changed_status_t status, void* arg) {
    auto* r = static_cast<Reader*>(arg);
    if (status.not_alive_count_change <= 0) return;
    std::lock_guard<std::mutex> lock(r->owner->mutex_);
    r->owner->counters_.liveliness_lost += static_cast<std::uint64_t>(status.not_alive_count_change);
  }
};

std::unique_ptr<SphereExchange> SphereExchange::open(const DdsSettings& settings, int robot, int num_robots,
                                                     const node::PeerTiming* timing, std::string& error) {
  if (robot < 0 || robot >= num_robots || num_robots > kMaxRobots) {
    error = "DDS: robot " + std::to_string(robot) + " of " + std::to_string(num_robots) + " is not in the cell";
    return nullptr;
  }
  std::unique_ptr<SphereExchange> x(new SphereExchange());
  x->robot_ = robot;
  x->stale_after_ns_ = timing ? timing->stale_after_ns : 0;
  x->impl_ = std::make_unique<Impl>();
  Impl& im = *x->impl_;
  if (x->queue_.event_fd() < 0) {
    error = std::string("DDS: eventfd: ") + std::strerror(errno);
    return nullptr;
  }
  // Cyclone's threads (receive, timed events, lease, garbage collection, delivery) get stacks of
  // kThreadStack rather than the 8 MiB default: a controller locks its memory (mlockall), and
  // every page of every stack would be resident — 60 MB a controller, a second of page faults at
  // start-up in a loaded guest. The process's other threads (it has none) would get the same.
  pthread_attr_t attr;
  if (pthread_getattr_default_np(&attr) == 0) {
    (void)pthread_attr_setstacksize(&attr, kThreadStack);
    (void)pthread_setattr_default_np(&attr);
    pthread_attr_destroy(&attr);
  }
  const std::string identity = "robot_" + std::to_string(robot);
  if (const std::string missing = missing_security_file(settings, identity); !missing.empty()) {
    error = "DDS Security: " + identity + " cannot join the cell: no " + missing +
            " (tools/cell-certs DIR --robots N makes every robot's files)";
    return nullptr;
  }
  RefusalLog::instance().install();  // before Cyclone logs anything of this domain
  const auto domain_id = static_cast<dds_domainid_t>(settings.domain);
  im.domain = dds_create_domain(domain_id, cyclone_xml(settings, identity).c_str());
  // A second exchange in one process (a test's two robots) joins the domain the first configured.
  if (im.domain == DDS_RETCODE_PRECONDITION_NOT_MET) im.domain = 0;
  if (im.domain < 0) {
    error = "DDS: cannot create domain " + std::to_string(settings.domain) + " on interface '" + settings.interface +
            "': " + dds_strretcode(im.domain);
    return nullptr;
  }
  im.participant = dds_create_participant(domain_id, nullptr, nullptr);
  if (im.participant < 0) {
    error = std::string("DDS: cannot create a participant: ") + dds_strretcode(im.participant) +
            (settings.security.empty() ? ""
                                       : " (DDS Security: Cyclone's log above says which of " + identity +
                                             "'s certificate, key, permissions or the governance it refused)");
    return nullptr;
  }
  RefusalLog::instance().arm(true);
  x->counting_refusals_ = true;
  const Qos qos = sphere_qos(timing);  // hal/linux/dds/sphere_qos.hpp: which, and why
  for (int k = 0; k < num_robots && error.empty(); ++k) {
    const dds_entity_t topic = dds_create_topic(im.participant, &cfk_msgs_msg_dds__SphereSet__desc,
                                                sphere_topic(settings.ros_namespace, k).c_str(), nullptr, nullptr);
    if (topic < 0) {
      error = "DDS: cannot create topic " + sphere_topic(settings.ros_namespace, k) + ": " + dds_strretcode(topic);
      break;
    }
    if (k == robot) {
      im.writer = dds_create_writer(im.participant, topic, qos.get(), nullptr);
      if (im.writer < 0) error = std::string("DDS: cannot create the writer: ") + dds_strretcode(im.writer);
      continue;
    }
    auto r = std::make_unique<Impl::Reader>();
    r->owner = x.get();
    r->robot = k;
    dds_listener_t* listener = dds_create_listener(r.get());
    dds_lset_data_available(listener, &Impl::on_data);
    dds_lset_requested_deadline_missed(listener, &Impl::on_deadline);
    dds_lset_liveliness_changed(listener, &Impl::on_liveliness);
    dds_lset_subscription_matched(listener, &Impl::on_matched);
    r->reader = dds_create_reader(im.participant, topic, qos.get(), listener);
    dds_delete_listener(listener);
    if (r->reader < 0) error = std::string("DDS: cannot create a reader: ") + dds_strretcode(r->reader);
    im.readers.push_back(std::move(r));
  }
  if (!error.empty()) return nullptr;
  im.sample.header.frame_id = const_cast<char*>("world");
  im.sample.robot = static_cast<std::uint8_t>(robot);
  im.sample.spheres._buffer = im.values.data();
  im.sample.spheres._maximum = kMaxSphereValues;
  im.sample.spheres._release = false;
  return x;
}

SphereExchange::~SphereExchange() {
  if (counting_refusals_) RefusalLog::instance().arm(false);  // what going away logs is no refusal
  // Cyclone's entities first: their listeners stop before what they write to goes.
  if (impl_ && impl_->domain > 0) {
    dds_delete(impl_->domain);
  } else if (impl_ && impl_->participant > 0) {
    dds_delete(impl_->participant);
  }
}

std::int32_t SphereExchange::participant() const noexcept { return impl_->participant; }

bool SphereExchange::peers_matched() const noexcept {
  dds_publication_matched_status_t pub{};
  if (dds_get_publication_matched_status(impl_->writer, &pub) != DDS_RETCODE_OK ||
      pub.current_count < impl_->readers.size())
    return false;
  for (const auto& r : impl_->readers) {
    dds_subscription_matched_status_t sub{};
    if (dds_get_subscription_matched_status(r->reader, &sub) != DDS_RETCODE_OK || sub.current_count < 1) return false;
  }
  return true;
}

std::uint64_t SphereExchange::peer_writers_matched() const noexcept {
  std::uint64_t n = 0;
  for (const auto& r : impl_->readers) {
    dds_subscription_matched_status_t sub{};
    if (dds_get_subscription_matched_status(r->reader, &sub) == DDS_RETCODE_OK) n += sub.total_count;
  }
  return n;
}

std::vector<std::string> SphereExchange::peer_participants() const {
  std::lock_guard<std::mutex> lock(impl_->admitted_mutex);
  return impl_->admitted;
}

std::uint64_t SphereExchange::participants_refused() const {
  return RefusalLog::instance().count_except(peer_participants());
}

bool SphereExchange::is_broadcast(const hal::CanFrame& frame) const noexcept {
  const std::uint32_t id = hal::standard_id(frame);
  return id >= proto::kSphereBase && id < proto::kSphereBase + static_cast<std::uint32_t>(kMaxRobots);
}

hal::BusStatus SphereExchange::send(const hal::CanFrame& frame) noexcept {
  proto::SphereFrame f;
  const proto::SequenceRule any{};
  if (proto::decode_sphere_frame(frame, robot_, any, f) != proto::DecodeStatus::kOk) {
    ++counters_.publish_failures;
    return hal::BusStatus::kBadFrame;
  }
  if (f.fragment == 0) {
    outgoing_n_ = 0;
    outgoing_next_ = 0;
    outgoing_counter_ = f.sequence;
  }
  if (f.fragment != outgoing_next_ || f.sequence != outgoing_counter_ ||
      outgoing_n_ + f.num_spheres > kMaxBroadcastSpheres) {
    ++counters_.publish_failures;  // a fragment out of order: the set is not sent
    outgoing_next_ = -1;
    return hal::BusStatus::kBadFrame;
  }
  for (int i = 0; i < f.num_spheres; ++i)
    outgoing_[static_cast<unsigned>(outgoing_n_++)] = f.spheres[static_cast<unsigned>(i)];
  ++outgoing_next_;
  if (f.fragment + 1 < f.fragment_count) return hal::BusStatus::kOk;

  Impl& im = *impl_;
  for (int i = 0; i < outgoing_n_; ++i)
    put_sphere(outgoing_[static_cast<unsigned>(i)], im.values.data() + kValuesPerSphere * i);
  im.sample.spheres._length = static_cast<std::uint32_t>(kValuesPerSphere * outgoing_n_);
  im.sample.counter = outgoing_counter_;
  const std::uint64_t now = wall_ns();
  im.sample.header.stamp.sec = static_cast<std::int32_t>(now / 1'000'000'000ULL);
  im.sample.header.stamp.nanosec = static_cast<std::uint32_t>(now % 1'000'000'000ULL);
  const std::uint64_t t0 = hal::linux_clock::read(CLOCK_MONOTONIC);
  dds_return_t rc = 0;
  {
    const record::LibraryScope library;  // Cyclone's allocations are its own (counted apart)
    rc = dds_write(im.writer, &im.sample);
  }
  publish_us_.add(1e-3 * static_cast<double>(hal::linux_clock::read(CLOCK_MONOTONIC) - t0));
  if (rc != DDS_RETCODE_OK) {
    ++counters_.publish_failures;
    return hal::BusStatus::kIoError;
  }
  ++counters_.sets_published;
  return hal::BusStatus::kOk;
}

void SphereExchange::on_sample(int robot, std::uint8_t counter, const proto::BroadcastSphere* spheres, int n,
                               std::uint64_t stamp_ns) noexcept {
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  const int count = (n + proto::kSpheresPerFrame - 1) / proto::kSpheresPerFrame;
  bool ok = spheres != nullptr && n >= 1;
  for (int k = 0; ok && k < count; ++k) {
    proto::SphereFrame f;
    f.sequence = counter;
    f.fragment = static_cast<std::uint8_t>(k);
    f.fragment_count = static_cast<std::uint8_t>(count);
    f.num_spheres = std::min(proto::kSpheresPerFrame, n - k * proto::kSpheresPerFrame);
    for (int i = 0; i < f.num_spheres; ++i)
      f.spheres[static_cast<unsigned>(i)] = spheres[k * proto::kSpheresPerFrame + i];
    ok = proto::encode_sphere_frame(robot, f, frames[static_cast<unsigned>(k)]) == proto::EncodeStatus::kOk;
  }
  // The set is as old as its sender's stamp says (the cell's clocks agree: one clock in HIL, PTP or
  // NTP on a real cell's network): its frames carry the controller's clock at the moment it was
  // sent, so PeerLink ages, and inflates, a late set from when it was true rather than from when it
  // came. A stamp ahead of this clock counts as now.
  const std::uint64_t now_wall = wall_ns();
  const std::uint64_t age_ns = now_wall > stamp_ns ? now_wall - stamp_ns : 0;
  const std::uint64_t now = hal::linux_clock::read(CLOCK_MONOTONIC);
  // The counters are locked before the frames are queued: whoever takes them reads counts that include them.
  std::lock_guard<std::mutex> lock(mutex_);
  const bool queued = ok && queue_.push(frames.data(), static_cast<std::size_t>(count), now - std::min(age_ns, now));
  if (!ok) {
    ++counters_.sets_refused;
    return;
  }
  if (!queued) {
    counters_.queue_full += static_cast<std::uint64_t>(count);
    return;
  }
  ++counters_.sets_received;
  counters_.sets_late += stale_after_ns_ > 0 && age_ns > stale_after_ns_ ? 1U : 0U;
  latency_us_.add(1e-3 * static_cast<double>(age_ns));
}

hal::BusStatus SphereExchange::receive(hal::CanFrame& frame) noexcept { return queue_.take(frame); }

ExchangeCounters SphereExchange::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

record::Histogram SphereExchange::latency_us() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latency_us_;
}

}  // namespace cfk::dds
