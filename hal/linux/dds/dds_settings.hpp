#pragma once

#include <string>
#include <vector>

/// How a cell's controllers reach each other (the controller config's "cell" block): on their one
/// CAN bus (the sphere broadcast 0x280 + k beside the commands), or over DDS with each robot's
/// drives on their own bus (hal/linux/dds/sphere_exchange.hpp). Plain data, no Cyclone.

namespace cfk::dds {

struct DdsSettings {
  int domain = 0;                                  ///< the DDS domain id (0..232)
  std::string ros_namespace = "cfk";               ///< topics rt/<namespace>/robot_<k>/...
  std::string interface = "lo";                    ///< the network interface Cyclone uses
  std::vector<std::string> peers = {"127.0.0.1"};  ///< unicast discovery: hosts whose participants to look for
  int max_participants = 32;                       ///< participant indices probed on each peer host
  /// Multicast for discovery and data (one send reaches every reader; the interface must have
  /// MULTICAST, which Linux's loopback has not by default). false: unicast to each reader.
  bool multicast = false;
  /// Where the arms' targets come from: false, their robot's CAN bus (0x300 + n, cfk-task and
  /// cfk-send); true, the plant's DDS topics rt/<namespace>/robot_<k>/<arm>/target
  /// (geometry_msgs PoseStamped, hal/linux/dds/plant_port.hpp), target frames on the bus ignored.
  bool targets_from_dds = false;
  /// DDS Security (README, "A cell over DDS"): the folder tools/cell-certs made — the CA, the
  /// signed governance, robot_<k>.{key,cert}.pem and robot_<k>.permissions.p7s per robot. Empty:
  /// no security (any participant on the domain may speak for a peer).
  std::string security;
};

struct CellTransport {
  bool dds = false;  ///< false: the cell's one CAN bus
  DdsSettings settings{};
};

}  // namespace cfk::dds
