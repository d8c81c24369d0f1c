// cfk-dds-rogue: a participant that says it is robot K of a DDS cell (issue 21, authenticated
// peers). It publishes sphere sets on rt/<ns>/robot_<K>/spheres — ten large spheres in front of
// robot 0, which would make its arms yield or stop if a controller took them — and listens on the
// same topic. Cyclone's configuration (and so its security, or none) comes from CYCLONEDDS_URI:
// the test gives it no security, a valid identity with permissions it signed itself, or a valid
// identity whose own permissions do not allow the topic. Its summary says what it could do:
// whether its writer could be made, how many readers ever matched it, how many sets it sent and
// heard — at the end of --duration or on SIGINT/SIGTERM. Exit 0 when it ran (whatever it
// achieved), 2 on a bad command line.

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include <dds/dds.h>

#include "cfk_msgs/msg/SphereSet.h"
#include "linux/dds/sphere_qos.hpp"
#include "linux/dds/sphere_set.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

constexpr const char* kUsage =
    "usage: cfk-dds-rogue --robot K [--domain D] [--namespace NS] [--duration S] [--rate HZ] [--summary FILE]\n";

struct Summary {
  std::string topic;
  std::string writer_error;  ///< empty: the writer was made
  long sets_published = 0, write_failures = 0, heard_sets = 0;
  unsigned matched_readers_max = 0, matched_writers_max = 0;
};

void write_summary(const Summary& s, const char* path) {
  std::FILE* f = path ? std::fopen(path, "w") : stdout;
  if (!f) {
    std::fprintf(stderr, "cfk-dds-rogue: error: cannot write %s\n", path);
    return;
  }
  std::fprintf(f,
               "{\"topic\": \"%s\", \"writer_made\": %s, \"writer_error\": \"%s\", \"sets_published\": %ld, "
               "\"write_failures\": %ld, \"matched_readers_max\": %u, \"matched_writers_max\": %u, "
               "\"heard_sets\": %ld}\n",
               s.topic.c_str(), s.writer_error.empty() ? "true" : "false", s.writer_error.c_str(), s.sets_published,
               s.write_failures, s.matched_readers_max, s.matched_writers_max, s.heard_sets);
  if (path) std::fclose(f);
}

}  // namespace

int main(int argc, char** argv) {
  int robot = -1, domain = 0;
  double duration = 10.0, rate = 100.0;
  std::string ns = "cfk";
  const char* summary = nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "cfk-dds-rogue: error: %s lacks its value\n%s", a.c_str(), kUsage);
      return 2;
    }
    const char* v = argv[++i];
    if (a == "--robot") {
      robot = std::atoi(v);
    } else if (a == "--domain") {
      domain = std::atoi(v);
    } else if (a == "--namespace") {
      ns = v;
    } else if (a == "--duration") {
      duration = std::atof(v);
    } else if (a == "--rate") {
      rate = std::atof(v);
    } else if (a == "--summary") {
      summary = v;
    } else {
      std::fprintf(stderr, "cfk-dds-rogue: error: unknown option %s\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (robot < 0 || robot > 15 || domain < 0 || domain > 232 || !(duration > 0.0) || !(rate > 0.0)) {
    std::fprintf(stderr, "cfk-dds-rogue: error: --robot 0..15, --domain 0..232, --duration and --rate > 0\n%s", kUsage);
    return 2;
  }
  Summary s;
  s.topic = "rt/" + ns + "/robot_" + std::to_string(robot) + "/spheres";
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  if (participant < 0) {
    s.writer_error = std::string("no participant: ") + dds_strretcode(participant);
    write_summary(s, summary);
    return 0;
  }
  // Its writer offers what every cell reader asks (hal/linux/dds/sphere_qos.hpp: the realtime
  // cell's deadline and lease at the config's default peer timing, the lockstep cell's reliability
  // and durability), its reader asks nothing a cell writer lacks: QoS never keeps it from matching,
  // only security can. Its reader hears others only, its writer reaches others only.
  const cfk::node::PeerTiming timing{};
  const cfk::dds::Qos offer = cfk::dds::sphere_qos(&timing);
  dds_qset_reliability(offer.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
  dds_qset_durability(offer.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_ignorelocal(offer.get(), DDS_IGNORELOCAL_PARTICIPANT);
  const cfk::dds::Qos ask(dds_create_qos(), &dds_delete_qos);
  dds_qset_reliability(ask.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(ask.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_ignorelocal(ask.get(), DDS_IGNORELOCAL_PARTICIPANT);
  const dds_entity_t topic =
      dds_create_topic(participant, &cfk_msgs_msg_dds__SphereSet__desc, s.topic.c_str(), nullptr, nullptr);
  const dds_entity_t writer = topic < 0 ? topic : dds_create_writer(participant, topic, offer.get(), nullptr);
  const dds_entity_t reader = topic < 0 ? topic : dds_create_reader(participant, topic, ask.get(), nullptr);
  if (writer < 0) s.writer_error = dds_strretcode(writer);

  constexpr int kSpheres = 10;
  std::array<double, kSpheres * cfk::dds::kValuesPerSphere> values{};
  for (int i = 0; i < kSpheres; ++i)
    cfk::dds::put_sphere({{0.45 + 0.03 * i, -0.2 + 0.04 * i, 0.3}, {0, 0, 0}, 0.3},
                         values.data() + cfk::dds::kValuesPerSphere * i);
  cfk_msgs_msg_dds__SphereSet_ set{};
  set.header.frame_id = const_cast<char*>("world");
  set.robot = static_cast<std::uint8_t>(robot);
  set.spheres._buffer = values.data();
  set.spheres._length = set.spheres._maximum = static_cast<std::uint32_t>(values.size());
  set.spheres._release = false;

  const auto period = std::chrono::duration<double>(1.0 / rate);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration);
  std::uint8_t counter = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  while (std::chrono::steady_clock::now() < end && !g_stop) {
    if (writer > 0) {
      const dds_time_t now = dds_time();
      set.header.stamp.sec = static_cast<std::int32_t>(now / DDS_NSECS_IN_SEC);
      set.header.stamp.nanosec = static_cast<std::uint32_t>(now % DDS_NSECS_IN_SEC);
      set.counter = counter++;
      if (dds_write(writer, &set) == DDS_RETCODE_OK) {
        ++s.sets_published;
      } else {
        ++s.write_failures;
      }
      dds_publication_matched_status_t pub{};
      if (dds_get_publication_matched_status(writer, &pub) == DDS_RETCODE_OK)
        s.matched_readers_max = std::max(s.matched_readers_max, pub.current_count);
    }
    if (reader > 0) {
      dds_subscription_matched_status_t sub{};
      if (dds_get_subscription_matched_status(reader, &sub) == DDS_RETCODE_OK)
        s.matched_writers_max = std::max(s.matched_writers_max, sub.current_count);
      void* samples[1] = {nullptr};
      dds_sample_info_t info[1];
      while (dds_take(reader, samples, info, 1, 1) > 0) {
        if (info[0].valid_data) ++s.heard_sets;
        dds_return_loan(reader, samples, 1);
        samples[0] = nullptr;
      }
    }
    std::this_thread::sleep_for(period);
  }
  dds_delete(participant);
  write_summary(s, summary);
  return 0;
}
