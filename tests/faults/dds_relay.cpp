// cfk-dds-relay: the only link between robot K's controller and the rest of a DDS cell, so a test
// can cut it (issue 21, a network partition; User-Mode Linux's kernel has no veth or netem, so the
// link is this process). Robot K's controller runs on its own namespace (--inner, e.g. cfk_r1):
// its set on rt/<inner>/robot_<K>/spheres is forwarded to rt/<outer>/robot_<K>/spheres, and every
// other robot's set the other way. After --cut-after robot K's sets let through (forwarded, or
// held to be with --delay-ms), nothing is let through either way any more (the partition), and
// what it drops is counted. With --delay-ms D robot K's sets go out D ms after they came, their
// stamps unchanged (a slow peer: its sets reach the cell D ms late). --mode: the controllers'
// (their QoS). Cyclone's configuration comes from CYCLONEDDS_URI. Ends on SIGINT/SIGTERM and
// writes its summary.

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <dds/dds.h>

#include "cfk_msgs/msg/SphereSet.h"
#include "linux/dds/sphere_qos.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

constexpr const char* kUsage =
    "usage: cfk-dds-relay --robot K --robots N [--outer NS] [--inner NS] [--domain D] [--cut-after SETS] "
    "[--delay-ms D] [--mode lockstep|realtime] [--summary FILE]\n";

using Clock = std::chrono::steady_clock;
using Sample = cfk_msgs_msg_dds__SphereSet_;

/// One direction of one robot's topic: read on one namespace, written on the other.
struct Link {
  dds_entity_t reader = 0, writer = 0;
  bool from_isolated = false;                    ///< robot K's own set, going out to the cell
  std::atomic<long>* isolated_passed = nullptr;  ///< robot K's sets let through the cut (forwarded or held)
  long cut_after = -1;
  std::atomic<long> forwarded{0}, dropped{0};
  // --delay-ms: the sets taken, each written when it is due (a test tool: allocates per set).
  Clock::duration delay{0};
  std::mutex mutex;
  std::deque<std::pair<Clock::time_point, Sample*>> held;
};

/// Writes `sample` on the link's other side, counting it.
void forward(Link& l, const void* sample) {
  if (dds_write(l.writer, sample) != DDS_RETCODE_OK) {
    ++l.dropped;
    return;
  }
  ++l.forwarded;
}

/// The held sets now due, written in the order they came.
void release_due(Link& l) {
  for (;;) {
    Sample* s = nullptr;
    {
      std::lock_guard<std::mutex> lock(l.mutex);
      if (l.held.empty() || l.held.front().first > Clock::now()) return;
      s = l.held.front().second;
      l.held.pop_front();
    }
    forward(l, s);
    cfk_msgs_msg_dds__SphereSet__free(s, DDS_FREE_ALL);
  }
}

void on_data(dds_entity_t reader, void* arg) {
  auto* l = static_cast<Link*>(arg);
  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  while (dds_take(reader, samples, info, 1, 1) > 0) {
    if (info[0].valid_data) {
      const bool cut = l->cut_after >= 0 && l->isolated_passed->load() >= l->cut_after;
      if (!cut && l->from_isolated) ++*l->isolated_passed;
      if (cut) {
        ++l->dropped;
      } else if (l->delay.count() > 0) {
        // A copy of its own: the loan goes back now.
        const auto* s = static_cast<const Sample*>(samples[0]);
        auto* copy = static_cast<Sample*>(dds_alloc(sizeof(Sample)));
        *copy = *s;  // the header and the counts; the string and the sequence deep-copied next
        copy->header.frame_id = dds_string_dup(s->header.frame_id);
        copy->spheres._buffer = static_cast<double*>(dds_alloc(sizeof(double) * s->spheres._length));
        copy->spheres._maximum = s->spheres._length;
        copy->spheres._release = true;
        for (std::uint32_t i = 0; i < s->spheres._length; ++i) copy->spheres._buffer[i] = s->spheres._buffer[i];
        std::lock_guard<std::mutex> lock(l->mutex);
        l->held.emplace_back(Clock::now() + l->delay, copy);
      } else {
        forward(*l, samples[0]);
      }
    }
    dds_return_loan(reader, samples, 1);
    samples[0] = nullptr;
  }
}

}  // namespace

int main(int argc, char** argv) {
  int robot = -1, robots = 0, domain = 0;
  long cut_after = -1, delay_ms = 0;
  std::string outer = "cfk", inner, mode = "lockstep";
  const char* summary = nullptr;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const char* v = argv[i + 1];
    if (a == "--robot") {
      robot = std::atoi(v);
    } else if (a == "--robots") {
      robots = std::atoi(v);
    } else if (a == "--domain") {
      domain = std::atoi(v);
    } else if (a == "--outer") {
      outer = v;
    } else if (a == "--inner") {
      inner = v;
    } else if (a == "--cut-after") {
      cut_after = std::atol(v);
    } else if (a == "--mode") {
      mode = v;
    } else if (a == "--delay-ms") {
      delay_ms = std::atol(v);
    } else if (a == "--summary") {
      summary = v;
    } else {
      std::fprintf(stderr, "cfk-dds-relay: error: unknown option %s\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (argc % 2 == 0 || robots < 2 || robots > 16 || robot < 0 || robot >= robots || domain < 0 || domain > 232 ||
      delay_ms < 0 || delay_ms > 10'000 || (mode != "lockstep" && mode != "realtime")) {
    std::fprintf(stderr,
                 "cfk-dds-relay: error: --robot K of --robots N (2..16), --domain 0..232, --delay-ms 0..10000\n%s",
                 kUsage);
    return 2;
  }
  if (inner.empty()) inner = outer + "_r" + std::to_string(robot);
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (participant < 0) {
    std::fprintf(stderr, "cfk-dds-relay: error: no participant: %s\n", dds_strretcode(participant));
    return 1;
  }
  // The controllers' QoS (hal/linux/dds/sphere_qos.hpp; realtime: the config's default peer
  // timing), or their readers would not match the relay's writers.
  const cfk::node::PeerTiming timing{};
  const cfk::dds::Qos qos = cfk::dds::sphere_qos(mode == "realtime" ? &timing : nullptr);
  std::atomic<long> isolated_passed{0};
  std::vector<std::unique_ptr<Link>> links;
  const auto topic = [&](const std::string& ns, int k) {
    const std::string name = "rt/" + ns + "/robot_" + std::to_string(k) + "/spheres";
    return dds_create_topic(participant, &cfk_msgs_msg_dds__SphereSet__desc, name.c_str(), nullptr, nullptr);
  };
  for (int k = 0; k < robots; ++k) {
    auto l = std::make_unique<Link>();
    l->from_isolated = k == robot;
    l->isolated_passed = &isolated_passed;
    l->cut_after = cut_after;
    if (k == robot) l->delay = std::chrono::milliseconds(delay_ms);
    const dds_entity_t from = topic(k == robot ? inner : outer, k), to = topic(k == robot ? outer : inner, k);
    l->writer = dds_create_writer(participant, to, qos.get(), nullptr);
    dds_listener_t* listener = dds_create_listener(l.get());
    dds_lset_data_available(listener, &on_data);
    l->reader = dds_create_reader(participant, from, qos.get(), listener);
    dds_delete_listener(listener);
    // Robot K's controller waits until as many readers as it has peers have matched its writer:
    // the relay stands in for each (the extra readers are never read).
    for (int extra = 0; k == robot && extra < robots - 2; ++extra)
      (void)dds_create_reader(participant, from, qos.get(), nullptr);
    if (from < 0 || to < 0 || l->writer < 0 || l->reader < 0) {
      std::fprintf(stderr, "cfk-dds-relay: error: cannot relay robot %d's topic\n", k);
      dds_delete(participant);  // its listeners stop before the links go
      return 1;
    }
    links.push_back(std::move(l));
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms > 0 ? 1 : 20));
    for (const auto& l : links) release_due(*l);
  }
  dds_delete(participant);  // the listeners stop before the links go
  for (const auto& l : links) {
    for (auto& [due, s] : l->held) cfk_msgs_msg_dds__SphereSet__free(s, DDS_FREE_ALL);
  }
  std::FILE* f = summary ? std::fopen(summary, "w") : stdout;
  if (!f) return 1;
  std::fprintf(
      f, "{\"robot\": %d, \"inner\": \"%s\", \"outer\": \"%s\", \"cut_after\": %ld, \"delay_ms\": %ld, \"links\": [",
      robot, inner.c_str(), outer.c_str(), cut_after, delay_ms);
  for (int k = 0; k < robots; ++k) {
    const Link& l = *links[static_cast<std::size_t>(k)];
    std::fprintf(f, "%s{\"robot\": %d, \"direction\": \"%s\", \"forwarded\": %ld, \"dropped\": %ld}", k ? ", " : "", k,
                 l.from_isolated ? "out" : "in", l.forwarded.load(), l.dropped.load());
  }
  std::fprintf(f, "]}\n");
  if (summary) std::fclose(f);
  return 0;
}
