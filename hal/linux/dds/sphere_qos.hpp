#pragma once

#include <memory>

#include <dds/dds.h>

#include "node/peer_link.hpp"

/// The QoS of the cell's sphere topics (rt/<namespace>/robot_<k>/spheres), in one place: the
/// controllers' SphereExchange and every test tool that stands in for a controller (the relay, a
/// test's writer) take it from here, or their readers and writers would not match (DDS matches a
/// reader and a writer only when what the writer offers meets what the reader asks).
///
/// Keep last 1 in both modes. Realtime (`timing` given): best effort (a late set is worth nothing,
/// the next one comes a period later), deadline = peer_stale, liveliness (automatic) lease =
/// peer_silent, as the peer rules read (firmware/DESIGN.md §4). Lockstep (`timing` nullptr):
/// reliable — the cell waits for every set of every cycle and a lost one would stall it for the
/// peers' give-up time — and transient-local: discovery is not symmetric (a peer's writer may have
/// matched this controller's reader and sent its first set before this controller's reader has
/// matched that writer, and a volatile reader drops a sample from a writer it does not know yet);
/// a transient-local writer hands its last set to a reader that matches it late, so the cell's
/// first set is not lost. Keep last 1 never blocks the writer.

namespace cfk::dds {

using Qos = std::unique_ptr<dds_qos_t, void (*)(dds_qos_t*)>;

[[nodiscard]] inline Qos sphere_qos(const node::PeerTiming* timing) {
  Qos qos(dds_create_qos(), &dds_delete_qos);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
  if (timing) {
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_deadline(qos.get(), static_cast<dds_duration_t>(timing->stale_after_ns));
    dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, static_cast<dds_duration_t>(timing->silent_after_ns));
  } else {
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
    dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  }
  return qos;
}

}  // namespace cfk::dds
