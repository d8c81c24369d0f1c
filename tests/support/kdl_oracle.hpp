#pragma once

#include <string>

#include <kdl/chain.hpp>

namespace cfk::test {

/// A KDL chain from `base` to `tip` of the URDF at `path`, built from urdfdom's parse the way
/// kdl_parser builds it (segment per joint, joint axis in the parent frame). Used as the oracle
/// on targets without kdl_parser (aarch64); on the host it is checked against kdl_parser itself.
/// Returns false (and leaves `chain` empty) if the file or the chain is not there.
bool kdl_chain_from_urdf(const std::string& path, const std::string& base, const std::string& tip, KDL::Chain& chain);

}  // namespace cfk::test
