#include "proto/frames.hpp"

#include <cmath>
#include <cstring>

namespace cfk::proto {
namespace {

void put_u16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>(v >> 8U);
}
std::uint16_t get_u16(const std::uint8_t* p) noexcept { return static_cast<std::uint16_t>(p[0] | (p[1] << 8U)); }
void put_i16(std::uint8_t* p, std::int16_t v) noexcept { put_u16(p, static_cast<std::uint16_t>(v)); }
std::int16_t get_i16(const std::uint8_t* p) noexcept { return static_cast<std::int16_t>(get_u16(p)); }

/// Quantises v / lsb to a non-reserved int16, or fails.
EncodeStatus quantise(double v, double lsb, std::int16_t& out) noexcept {
  if (!std::isfinite(v)) return EncodeStatus::kNonFinite;
  const double counts = std::nearbyint(v / lsb);
  if (!(counts > kInvalidLow && counts < kInvalidHigh)) return EncodeStatus::kOutOfRange;
  out = static_cast<std::int16_t>(counts);
  return EncodeStatus::kOk;
}

/// A joint position in counts; one beyond the 16 bits goes one turn round (layout.hpp), but only
/// when it lies within the sender's window of that joint (its limits): a value beyond them, turned,
/// could land within the receiver's limits and be read as another angle. No window: not turned.
EncodeStatus quantise_position(double q, const JointCounts* window, unsigned j, std::int16_t& out) noexcept {
  if (!std::isfinite(q)) return EncodeStatus::kNonFinite;
  double counts = std::nearbyint(q / kPositionLsb_rad);
  if (!(counts > kInvalidLow && counts < kInvalidHigh)) {
    if (window == nullptr || counts < window->position_lo[j] || counts > window->position_hi[j]) {
      return EncodeStatus::kOutOfRange;
    }
    counts += counts >= kInvalidHigh ? -kPositionTurnCounts : kPositionTurnCounts;
    if (!(counts > kInvalidLow && counts < kInvalidHigh)) return EncodeStatus::kOutOfRange;
  }
  out = static_cast<std::int16_t>(counts);
  return EncodeStatus::kOk;
}

EncodeStatus quantise_positions(const JointVector& q, const JointCounts* window,
                                std::array<std::int16_t, kNumJoints>& out) noexcept {
  for (unsigned j = 0; j < kNumJoints; ++j) {
    const EncodeStatus s = quantise_position(q(static_cast<int>(j)), window, j, out[j]);
    if (s != EncodeStatus::kOk) return s;
  }
  return EncodeStatus::kOk;
}

/// The positions received, each taken back a turn where that puts it within the joint's limits
/// and beyond the 16 bits (only such a position is sent a turn round: one the bits could hold sent
/// so is not how the encoder writes it, and is refused); false when one is outside them either way.
bool unwrap_positions(const std::array<std::int16_t, kNumJoints>& p, const JointCounts& limits,
                      std::array<std::int32_t, kNumJoints>& out) noexcept {
  for (unsigned j = 0; j < kNumJoints; ++j) {
    std::int32_t c = p[j];
    if (c < limits.position_lo[j]) {
      c += kPositionTurnCounts;
      if (c < kInvalidHigh) return false;
    } else if (c > limits.position_hi[j]) {
      c -= kPositionTurnCounts;
      if (c > kInvalidLow) return false;
    }
    if (c < limits.position_lo[j] || c > limits.position_hi[j]) return false;
    out[j] = c;
  }
  return true;
}

template <int N>
EncodeStatus quantise_all(const double* v, double lsb, std::array<std::int16_t, N>& out) noexcept {
  for (int i = 0; i < N; ++i) {
    const EncodeStatus s = quantise(v[i], lsb, out[static_cast<unsigned>(i)]);
    if (s != EncodeStatus::kOk) return s;
  }
  return EncodeStatus::kOk;
}

bool reserved(std::int16_t v) noexcept { return v == kInvalidHigh || v == kInvalidLow; }

/// Format and length check shared by every decoder.
DecodeStatus check_frame(const CanFrame& f, std::uint32_t id, bool fd, int len) noexcept {
  if (hal::standard_id(f) != id) return DecodeStatus::kWrongId;
  if ((f.flags & (hal::kFrameRtr | hal::kFrameError | hal::kFrameExtended)) != 0U) return DecodeStatus::kWrongFormat;
  if (((f.flags & hal::kFrameFd) != 0U) != fd) return DecodeStatus::kWrongFormat;
  if (f.len != len) return DecodeStatus::kWrongLength;
  return DecodeStatus::kOk;
}

bool crc_ok(const CanFrame& f, int crc_at) noexcept {
  return frame_crc(f.id, f.data.data(), crc_at) == get_u16(&f.data[static_cast<unsigned>(crc_at)]);
}

void start_frame(CanFrame& f, std::uint32_t id, bool fd, int len) noexcept {
  f = CanFrame{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(len);
  f.flags = fd ? static_cast<std::uint8_t>(hal::kFrameFd | hal::kFrameBrs) : std::uint8_t{0};
}

void seal(CanFrame& f, int crc_at) noexcept {
  put_u16(&f.data[static_cast<unsigned>(crc_at)], frame_crc(f.id, f.data.data(), crc_at));
}

bool node_ok(int node) noexcept { return node >= 1 && node <= kMaxNodes; }

/// Unpacks 7 int16 at `at`; false when one is reserved.
bool unpack_joints(const CanFrame& f, int at, std::array<std::int16_t, kNumJoints>& out) noexcept {
  for (int j = 0; j < kNumJoints; ++j) {
    out[static_cast<unsigned>(j)] = get_i16(&f.data[static_cast<unsigned>(at + 2 * j)]);
    if (reserved(out[static_cast<unsigned>(j)])) return false;
  }
  return true;
}

/// Packs 7 int16 at `at`.
void pack_joints(CanFrame& f, int at, const std::array<std::int16_t, kNumJoints>& v) noexcept {
  for (int j = 0; j < kNumJoints; ++j) put_i16(&f.data[static_cast<unsigned>(at + 2 * j)], v[static_cast<unsigned>(j)]);
}

/// |v| <= max for every joint (counts).
bool within(const std::array<std::int16_t, kNumJoints>& v, const std::array<std::int32_t, kNumJoints>& max) noexcept {
  for (unsigned j = 0; j < kNumJoints; ++j) {
    if (v[j] > max[j] || -v[j] > max[j]) return false;
  }
  return true;
}

/// One sphere (centre i16[3], velocity i16[3], radius u16: 14 bytes) at `p`, as the sphere
/// broadcast and the obstacle list carry it.
EncodeStatus pack_sphere(const BroadcastSphere& b, std::uint8_t* p) noexcept {
  for (int k = 0; k < 3; ++k) {
    std::int16_t c = 0, v = 0;
    EncodeStatus st = quantise(b.center_m[static_cast<unsigned>(k)], kSphereCenterLsb_m, c);
    if (st == EncodeStatus::kOk) st = quantise(b.velocity_mps[static_cast<unsigned>(k)], kSphereVelocityLsb_mps, v);
    if (st != EncodeStatus::kOk) return st;
    put_i16(p + 2 * k, c);
    put_i16(p + 6 + 2 * k, v);
  }
  if (!std::isfinite(b.radius_m)) return EncodeStatus::kNonFinite;
  const double r = std::nearbyint(b.radius_m / kSphereRadiusLsb_m);
  if (!(r >= 1.0 && r < 65535.0)) return EncodeStatus::kOutOfRange;
  put_u16(p + 12, static_cast<std::uint16_t>(r));
  return EncodeStatus::kOk;
}

/// False when a value is reserved (a zero radius is one).
bool unpack_sphere(const std::uint8_t* p, BroadcastSphere& b) noexcept {
  for (int k = 0; k < 3; ++k) {
    const std::int16_t c = get_i16(p + 2 * k), v = get_i16(p + 6 + 2 * k);
    if (reserved(c) || reserved(v)) return false;
    b.center_m[static_cast<unsigned>(k)] = c * kSphereCenterLsb_m;
    b.velocity_mps[static_cast<unsigned>(k)] = v * kSphereVelocityLsb_mps;
  }
  const std::uint16_t r = get_u16(p + 12);
  if (r == 0U || r == 0xFFFFU) return false;
  b.radius_m = r * kSphereRadiusLsb_m;
  return true;
}

/// Bytes [from, to) are all zero.
bool zero(const CanFrame& f, int from, int to) noexcept {
  for (int i = from; i < to; ++i) {
    if (f.data[static_cast<unsigned>(i)] != 0U) return false;
  }
  return true;
}

void put_i32(std::uint8_t* p, std::int32_t v) noexcept {
  const auto u = static_cast<std::uint32_t>(v);
  put_u16(p, static_cast<std::uint16_t>(u & 0xFFFFU));
  put_u16(p + 2, static_cast<std::uint16_t>(u >> 16U));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(get_u16(p)) | (static_cast<std::uint32_t>(get_u16(p + 2)) << 16U);
}
std::int32_t get_i32(const std::uint8_t* p) noexcept { return static_cast<std::int32_t>(get_u32(p)); }

/// A value in [0, max_counts] of `lsb` as u16, saturated; the caller has checked it is finite.
std::uint16_t saturate_u16(double v, double lsb, double max_counts) noexcept {
  const double c = std::nearbyint(v / lsb);
  return static_cast<std::uint16_t>(c < 0.0 ? 0.0 : (c > max_counts ? max_counts : c));
}

}  // namespace

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kWrongId:
      return "wrong_id";
    case DecodeStatus::kWrongFormat:
      return "wrong_format";
    case DecodeStatus::kWrongLength:
      return "wrong_length";
    case DecodeStatus::kBadCrc:
      return "bad_crc";
    case DecodeStatus::kReservedValue:
      return "reserved_value";
    case DecodeStatus::kOutOfLimits:
      return "out_of_limits";
    case DecodeStatus::kBadField:
      return "bad_field";
    case DecodeStatus::kDuplicate:
      return "duplicate";
    case DecodeStatus::kStale:
      return "stale";
    case DecodeStatus::kSequenceJump:
      return "sequence_jump";
  }
  return "?";
}

namespace {

/// The CRC of each byte value, shifted through the polynomial 0x1021 eight times (512 bytes of
/// flash): one lookup per byte instead of eight shifts, the same CRC (a cell over DDS re-encodes
/// every peer's broadcast, 15 frames a set, and the bitwise loop was its largest cost).
constexpr std::array<std::uint16_t, 256> crc_table() noexcept {
  std::array<std::uint16_t, 256> t{};
  for (unsigned byte = 0; byte < 256U; ++byte) {
    unsigned c = byte << 8U;
    for (int bit = 0; bit < 8; ++bit) c = (c & 0x8000U) != 0U ? ((c << 1U) ^ 0x1021U) & 0xFFFFU : (c << 1U) & 0xFFFFU;
    t[byte] = static_cast<std::uint16_t>(c);
  }
  return t;
}
constexpr std::array<std::uint16_t, 256> kCrcTable = crc_table();

}  // namespace

std::uint16_t crc16_ccitt(const std::uint8_t* data, int len, std::uint16_t crc) noexcept {
  unsigned c = crc;
  for (int i = 0; i < len; ++i) c = ((c << 8U) & 0xFFFFU) ^ kCrcTable[((c >> 8U) ^ data[i]) & 0xFFU];
  return static_cast<std::uint16_t>(c);
}

std::uint16_t frame_crc(std::uint32_t id, const std::uint8_t* data, int len) noexcept {
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(id & 0xFFU),
                                    static_cast<std::uint8_t>((id >> 8U) & 0x07U)};
  const int n = len < 0 ? 0 : (len > hal::kMaxCanPayload ? hal::kMaxCanPayload : len);
  return crc16_ccitt(data, n, crc16_ccitt(id_bytes, 2));
}

DecodeStatus check_sequence(const SequenceRule& rule, std::uint8_t seq) noexcept {
  if (!rule.has_last) return DecodeStatus::kOk;
  const auto delta = static_cast<std::uint8_t>(seq - rule.last);
  if (delta == 0) return DecodeStatus::kDuplicate;
  if (delta <= rule.max_delta) return DecodeStatus::kOk;
  return delta >= 128U ? DecodeStatus::kStale : DecodeStatus::kSequenceJump;
}

namespace {

/// The fragment header of the sphere broadcast and the obstacle list (layout.hpp), one codec for both.
struct Fragment {
  std::uint8_t sequence = 0;
  int index = 0;
  int count = 1;
};

void put_fragment(std::uint8_t sequence, int index, int count, CanFrame& f) noexcept {
  f.data[kFragmentSequence] = sequence;
  f.data[kFragmentIndex] = static_cast<std::uint8_t>((index << 4U) | count);
}

/// False when the header is not one of a list of 1..max_count fragments.
bool get_fragment(const CanFrame& f, int max_count, Fragment& out) noexcept {
  out.sequence = f.data[kFragmentSequence];
  out.index = f.data[kFragmentIndex] >> 4U;
  out.count = f.data[kFragmentIndex] & 0x0F;
  return out.count >= 1 && out.count <= max_count && out.index < out.count;
}

/// Only the first fragment of a list advances the sequence; the others repeat it.
DecodeStatus check_fragment_sequence(const SequenceRule& sequence, const Fragment& fragment) noexcept {
  SequenceRule rule = sequence;
  if (fragment.index > 0 && rule.has_last && fragment.sequence == rule.last) rule.has_last = false;
  return check_sequence(rule, fragment.sequence);
}

}  // namespace

JointCounts joint_counts(const ArmModel& model, double slack_rad, double velocity_factor) noexcept {
  JointCounts c;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto u = static_cast<unsigned>(j);
    c.position_lo[u] = static_cast<std::int32_t>(std::nearbyint((model.lower_rad(j) - slack_rad) / kPositionLsb_rad));
    c.position_hi[u] = static_cast<std::int32_t>(std::nearbyint((model.upper_rad(j) + slack_rad) / kPositionLsb_rad));
    c.velocity_max[u] =
        static_cast<std::int32_t>(std::nearbyint(velocity_factor * model.velocity_limit_radps(j) / kVelocityLsb_radps));
    c.effort_max[u] = static_cast<std::int32_t>(std::nearbyint(2.0 * model.effort_limit_nm(j) / kEffortLsb_nm));
  }
  return c;
}

namespace {

EncodeStatus encode_command_within(int node, const ArmCommand& c, const JointCounts* window, CanFrame& frame) noexcept {
  if (!node_ok(node)) return EncodeStatus::kOutOfRange;
  std::array<std::int16_t, kNumJoints> p{}, v{};
  EncodeStatus s = quantise_positions(c.position_rad, window, p);
  if (s == EncodeStatus::kOk) s = quantise_all<kNumJoints>(c.velocity_radps.data(), kVelocityLsb_radps, v);
  if (s != EncodeStatus::kOk) return s;
  CanFrame f;
  start_frame(f, kCommandBase + static_cast<std::uint32_t>(node), true, kCommandLen);
  pack_joints(f, kCmdPosition, p);
  pack_joints(f, kCmdVelocity, v);
  f.data[kCmdControl] = c.control;
  f.data[kCmdSequence] = c.sequence;
  seal(f, kCmdCrc);
  frame = f;
  return EncodeStatus::kOk;
}

}  // namespace

EncodeStatus encode_command(int node, const ArmCommand& c, CanFrame& frame) noexcept {
  return encode_command_within(node, c, nullptr, frame);
}

EncodeStatus encode_command(int node, const ArmCommand& c, const JointCounts& window, CanFrame& frame) noexcept {
  return encode_command_within(node, c, &window, frame);
}

DecodeStatus decode_command(const CanFrame& f, int node, const JointCounts& limits, const SequenceRule& sequence,
                            ArmCommand& out) noexcept {
  DecodeStatus s = check_frame(f, kCommandBase + static_cast<std::uint32_t>(node), true, kCommandLen);
  if (s != DecodeStatus::kOk) return s;
  if (!crc_ok(f, kCmdCrc)) return DecodeStatus::kBadCrc;
  std::array<std::int16_t, kNumJoints> p{}, v{};
  if (!unpack_joints(f, kCmdPosition, p) || !unpack_joints(f, kCmdVelocity, v)) return DecodeStatus::kReservedValue;
  std::array<std::int32_t, kNumJoints> q{};
  if (!unwrap_positions(p, limits, q) || !within(v, limits.velocity_max)) return DecodeStatus::kOutOfLimits;
  const std::uint8_t control = f.data[kCmdControl];
  if ((control & ~(kControlValidMask | kControlModeMask)) != 0U || (control & kControlModeMask) != 0U) {
    return DecodeStatus::kBadField;  // reserved bits set, or a mode other than position
  }
  s = check_sequence(sequence, f.data[kCmdSequence]);
  if (s != DecodeStatus::kOk) return s;
  for (int j = 0; j < kNumJoints; ++j) {
    out.position_rad(j) = q[static_cast<unsigned>(j)] * kPositionLsb_rad;
    out.velocity_radps(j) = v[static_cast<unsigned>(j)] * kVelocityLsb_radps;
  }
  out.control = control;
  out.sequence = f.data[kCmdSequence];
  return DecodeStatus::kOk;
}

namespace {

EncodeStatus encode_state_within(int node, const ArmState& st, const JointCounts* window, CanFrame& frame) noexcept {
  if (!node_ok(node)) return EncodeStatus::kOutOfRange;
  std::array<std::int16_t, kNumJoints> p{}, v{}, e{};
  EncodeStatus s = quantise_positions(st.position_rad, window, p);
  if (s == EncodeStatus::kOk) s = quantise_all<kNumJoints>(st.velocity_radps.data(), kVelocityLsb_radps, v);
  if (s == EncodeStatus::kOk) s = quantise_all<kNumJoints>(st.effort_nm.data(), kEffortLsb_nm, e);
  if (s != EncodeStatus::kOk) return s;
  CanFrame f;
  start_frame(f, kStateBase + static_cast<std::uint32_t>(node), true, kStateLen);
  pack_joints(f, kStatePosition, p);
  pack_joints(f, kStateVelocity, v);
  pack_joints(f, kStateEffort, e);
  f.data[kStateDrive] = static_cast<std::uint8_t>(st.drive);
  f.data[kStateFaultMask] = st.fault_mask;
  f.data[kStateApplied] = st.applied;
  f.data[kStateCounter] = st.counter;
  seal(f, kStateCrc);
  frame = f;
  return EncodeStatus::kOk;
}

}  // namespace

EncodeStatus encode_state(int node, const ArmState& st, CanFrame& frame) noexcept {
  return encode_state_within(node, st, nullptr, frame);
}

EncodeStatus encode_state(int node, const ArmState& st, const JointCounts& window, CanFrame& frame) noexcept {
  return encode_state_within(node, st, &window, frame);
}

DecodeStatus decode_state(const CanFrame& f, int node, const JointCounts& limits, const SequenceRule& counter,
                          ArmState& out) noexcept {
  DecodeStatus s = check_frame(f, kStateBase + static_cast<std::uint32_t>(node), true, kStateLen);
  if (s != DecodeStatus::kOk) return s;
  if (!crc_ok(f, kStateCrc)) return DecodeStatus::kBadCrc;
  std::array<std::int16_t, kNumJoints> p{}, v{}, e{};
  if (!unpack_joints(f, kStatePosition, p) || !unpack_joints(f, kStateVelocity, v) ||
      !unpack_joints(f, kStateEffort, e)) {
    return DecodeStatus::kReservedValue;
  }
  std::array<std::int32_t, kNumJoints> q{};
  if (!unwrap_positions(p, limits, q) || !within(v, limits.velocity_max) || !within(e, limits.effort_max)) {
    return DecodeStatus::kOutOfLimits;
  }
  if (f.data[kStateDrive] >= kNumDriveStates || (f.data[kStateFaultMask] & 0x80U) != 0U) return DecodeStatus::kBadField;
  s = check_sequence(counter, f.data[kStateCounter]);
  if (s != DecodeStatus::kOk) return s;
  for (int j = 0; j < kNumJoints; ++j) {
    out.position_rad(j) = q[static_cast<unsigned>(j)] * kPositionLsb_rad;
    out.velocity_radps(j) = v[static_cast<unsigned>(j)] * kVelocityLsb_radps;
    out.effort_nm(j) = e[static_cast<unsigned>(j)] * kEffortLsb_nm;
  }
  out.drive = static_cast<DriveState>(f.data[kStateDrive]);
  out.fault_mask = f.data[kStateFaultMask];
  out.applied = f.data[kStateApplied];
  out.counter = f.data[kStateCounter];
  return DecodeStatus::kOk;
}

EncodeStatus encode_sphere_frame(int robot, const SphereFrame& s, CanFrame& frame) noexcept {
  if (robot < 0 || robot >= kMaxRobots || s.num_spheres < 1 || s.num_spheres > kSpheresPerFrame ||
      s.fragment_count < 1 || s.fragment_count > kMaxSphereFragments || s.fragment >= s.fragment_count) {
    return EncodeStatus::kOutOfRange;
  }
  CanFrame f;
  start_frame(f, kSphereBase + static_cast<std::uint32_t>(robot), true, kSphereLen);
  put_fragment(s.sequence, s.fragment, s.fragment_count, f);
  f.data[kSphereCount] = static_cast<std::uint8_t>(s.num_spheres);
  for (int i = 0; i < s.num_spheres; ++i) {
    const EncodeStatus st = pack_sphere(s.spheres[static_cast<unsigned>(i)],
                                        &f.data[static_cast<unsigned>(kSphereFirst + kSphereStride * i)]);
    if (st != EncodeStatus::kOk) return st;
  }
  seal(f, kSphereCrc);
  frame = f;
  return EncodeStatus::kOk;
}

DecodeStatus decode_sphere_frame(const CanFrame& f, int robot, const SequenceRule& sequence,
                                 SphereFrame& out) noexcept {
  DecodeStatus s = check_frame(f, kSphereBase + static_cast<std::uint32_t>(robot), true, kSphereLen);
  if (s != DecodeStatus::kOk) return s;
  if (!crc_ok(f, kSphereCrc)) return DecodeStatus::kBadCrc;
  Fragment fragment;
  const int n = f.data[kSphereCount];
  if (!get_fragment(f, kMaxSphereFragments, fragment) || n < 1 || n > kSpheresPerFrame ||
      f.data[kSphereCount + 1] != 0U) {
    return DecodeStatus::kBadField;
  }
  SphereFrame tmp;
  for (int i = 0; i < n; ++i) {
    if (!unpack_sphere(&f.data[static_cast<unsigned>(kSphereFirst + kSphereStride * i)],
                       tmp.spheres[static_cast<unsigned>(i)])) {
      return DecodeStatus::kReservedValue;
    }
  }
  s = check_fragment_sequence(sequence, fragment);
  if (s != DecodeStatus::kOk) return s;
  tmp.sequence = fragment.sequence;
  tmp.fragment = static_cast<std::uint8_t>(fragment.index);
  tmp.fragment_count = static_cast<std::uint8_t>(fragment.count);
  tmp.num_spheres = n;
  out = tmp;
  return DecodeStatus::kOk;
}

EncodeStatus encode_time(const TimeFrame& t, CanFrame& frame) noexcept {
  if (!std::isfinite(t.period_s)) return EncodeStatus::kNonFinite;
  const double period = std::nearbyint(t.period_s / kTimePeriodLsb_s);
  if (!(period >= 1.0 && period <= 65535.0) || t.cycle > kTimeCycleMax) return EncodeStatus::kOutOfRange;
  start_frame(frame, kTimeId, false, kTimeLen);
  put_i32(&frame.data[kTimeCycle], static_cast<std::int32_t>(static_cast<std::uint32_t>(t.cycle & 0xFFFFFFFFULL)));
  frame.data[kTimeSyncCounter] = sync_counter_of(t.cycle);
  put_u16(&frame.data[kTimePeriod], static_cast<std::uint16_t>(period));
  frame.data[kTimeCycleHigh] = static_cast<std::uint8_t>(t.cycle >> 32U);
  return EncodeStatus::kOk;
}

DecodeStatus decode_time(const CanFrame& f, TimeFrame& out) noexcept {
  const DecodeStatus s = check_frame(f, kTimeId, false, kTimeLen);
  if (s != DecodeStatus::kOk) return s;
  const std::uint64_t cycle = static_cast<std::uint64_t>(get_u32(&f.data[kTimeCycle])) |
                              static_cast<std::uint64_t>(f.data[kTimeCycleHigh]) << 32U;
  const std::uint16_t period = get_u16(&f.data[kTimePeriod]);
  if (f.data[kTimeSyncCounter] != sync_counter_of(cycle) || period == 0U) return DecodeStatus::kBadField;
  out.cycle = cycle;
  out.period_s = period * kTimePeriodLsb_s;
  return DecodeStatus::kOk;
}

EncodeStatus encode_obstacle_frame(const ObstacleFrame& o, CanFrame& frame) noexcept {
  if (o.fragment_count < 1 || o.fragment_count > kMaxObstacleFragments || o.fragment >= o.fragment_count ||
      o.num_obstacles < 0 || o.num_obstacles > kObstaclesPerFrame || (o.num_obstacles == 0 && o.fragment_count != 1) ||
      o.sync_counter < 1 || o.sync_counter > kSyncCounterMax) {
    return EncodeStatus::kOutOfRange;
  }
  std::int16_t offset = 0;
  const EncodeStatus os = quantise(o.offset_s, kObstacleOffsetLsb_s, offset);
  if (os != EncodeStatus::kOk) return os;
  CanFrame f;
  start_frame(f, kObstacleId, true, kObstacleLen);
  put_fragment(o.sequence, o.fragment, o.fragment_count, f);
  f.data[kObstacleCount] = static_cast<std::uint8_t>(o.num_obstacles);
  f.data[kObstacleSync] = o.sync_counter;
  put_i16(&f.data[kObstacleOffset], offset);
  for (int i = 0; i < o.num_obstacles; ++i) {
    const TrackedSphere& t = o.obstacles[static_cast<unsigned>(i)];
    const auto at = static_cast<unsigned>(kObstacleFirst + kObstacleStride * i);
    const EncodeStatus st = pack_sphere(t.sphere, &f.data[at]);
    if (st != EncodeStatus::kOk) return st;
    f.data[at + static_cast<unsigned>(kObstacleTrack)] = t.track;
  }
  seal(f, kObstacleCrc);
  frame = f;
  return EncodeStatus::kOk;
}

DecodeStatus decode_obstacle_frame(const CanFrame& f, const SequenceRule& sequence, ObstacleFrame& out) noexcept {
  DecodeStatus s = check_frame(f, kObstacleId, true, kObstacleLen);
  if (s != DecodeStatus::kOk) return s;
  if (!crc_ok(f, kObstacleCrc)) return DecodeStatus::kBadCrc;
  Fragment fragment;
  const bool header_ok = get_fragment(f, kMaxObstacleFragments, fragment);
  const int n = f.data[kObstacleCount];
  const std::uint8_t sync = f.data[kObstacleSync];
  if (!header_ok || n > kObstaclesPerFrame || (n == 0 && fragment.count != 1) || sync < 1U || sync > kSyncCounterMax ||
      !zero(f, kObstacleFirst + kObstacleStride * n, kObstacleCrc)) {
    return DecodeStatus::kBadField;
  }
  const std::int16_t offset = get_i16(&f.data[kObstacleOffset]);
  if (reserved(offset)) return DecodeStatus::kReservedValue;
  ObstacleFrame tmp;
  for (int i = 0; i < n; ++i) {
    const auto at = static_cast<unsigned>(kObstacleFirst + kObstacleStride * i);
    TrackedSphere& t = tmp.obstacles[static_cast<unsigned>(i)];
    if (!unpack_sphere(&f.data[at], t.sphere)) return DecodeStatus::kReservedValue;
    t.track = f.data[at + static_cast<unsigned>(kObstacleTrack)];
  }
  s = check_fragment_sequence(sequence, fragment);
  if (s != DecodeStatus::kOk) return s;
  tmp.sequence = fragment.sequence;
  tmp.fragment = static_cast<std::uint8_t>(fragment.index);
  tmp.fragment_count = static_cast<std::uint8_t>(fragment.count);
  tmp.num_obstacles = n;
  tmp.sync_counter = sync;
  tmp.offset_s = offset * kObstacleOffsetLsb_s;
  out = tmp;
  return DecodeStatus::kOk;
}

EncodeStatus encode_target(int node, const TargetFrame& t, CanFrame& frame) noexcept {
  if (!node_ok(node)) return EncodeStatus::kOutOfRange;
  if (!std::isfinite(t.valid_for_s)) return EncodeStatus::kNonFinite;
  const double validity = std::nearbyint(t.valid_for_s / kTargetValidityLsb_s);
  if (!(validity >= 0.0 && validity <= 65535.0)) return EncodeStatus::kOutOfRange;
  std::array<std::int32_t, 3> p{};
  std::array<std::int32_t, 4> q{0, 0, 0, 0};
  if (!t.hold) {
    double norm2 = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double v = t.quaternion[static_cast<unsigned>(k)];
      if (!std::isfinite(v)) return EncodeStatus::kNonFinite;
      norm2 += v * v;
    }
    if (!(std::fabs(std::sqrt(norm2) - 1.0) <= kTargetUnitTolerance)) return EncodeStatus::kOutOfRange;
    for (int k = 0; k < 4; ++k) {
      q[static_cast<unsigned>(k)] = static_cast<std::int32_t>(
          std::nearbyint(t.quaternion[static_cast<unsigned>(k)] / std::sqrt(norm2) / kTargetQuaternionLsb));
    }
    for (int k = 0; k < 3; ++k) {
      const double v = t.position_m[static_cast<unsigned>(k)];
      if (!std::isfinite(v)) return EncodeStatus::kNonFinite;
      if (!(std::fabs(v) <= kMaxTargetDistance_m)) return EncodeStatus::kOutOfRange;
      p[static_cast<unsigned>(k)] = static_cast<std::int32_t>(std::nearbyint(v / kTargetPositionLsb_m));
    }
  }
  CanFrame f;
  start_frame(f, kTargetBase + static_cast<std::uint32_t>(node), true, kTargetLen);
  for (int k = 0; k < 3; ++k)
    put_i32(&f.data[static_cast<unsigned>(kTargetPosition + 4 * k)], p[static_cast<unsigned>(k)]);
  for (int k = 0; k < 4; ++k)
    put_i32(&f.data[static_cast<unsigned>(kTargetQuaternion + 4 * k)], q[static_cast<unsigned>(k)]);
  f.data[kTargetFlags] = t.hold ? static_cast<std::uint8_t>(kTargetHold) : std::uint8_t{0};
  f.data[kTargetSequence] = t.sequence;
  put_u16(&f.data[kTargetValidity], static_cast<std::uint16_t>(validity));
  seal(f, kTargetCrc);
  frame = f;
  return EncodeStatus::kOk;
}

DecodeStatus decode_target(const CanFrame& f, int node, const SequenceRule& sequence, TargetFrame& out) noexcept {
  DecodeStatus s = check_frame(f, kTargetBase + static_cast<std::uint32_t>(node), true, kTargetLen);
  if (s != DecodeStatus::kOk) return s;
  if (!crc_ok(f, kTargetCrc)) return DecodeStatus::kBadCrc;
  const std::uint8_t flags = f.data[kTargetFlags];
  if ((flags & ~kTargetHold) != 0U || !zero(f, kTargetValidity + 2, kTargetCrc)) return DecodeStatus::kBadField;
  TargetFrame tmp;
  tmp.hold = (flags & kTargetHold) != 0U;
  if (tmp.hold) {
    if (!zero(f, kTargetPosition, kTargetFlags)) return DecodeStatus::kBadField;  // a hold carries no pose
  } else {
    double norm2 = 0.0;
    for (int k = 0; k < 4; ++k) {
      const std::int32_t c = get_i32(&f.data[static_cast<unsigned>(kTargetQuaternion + 4 * k)]);
      tmp.quaternion[static_cast<unsigned>(k)] = c * kTargetQuaternionLsb;
      norm2 += tmp.quaternion[static_cast<unsigned>(k)] * tmp.quaternion[static_cast<unsigned>(k)];
    }
    if (!(std::fabs(std::sqrt(norm2) - 1.0) <= kTargetUnitTolerance)) return DecodeStatus::kOutOfLimits;
    for (int k = 0; k < 4; ++k) tmp.quaternion[static_cast<unsigned>(k)] /= std::sqrt(norm2);
    for (int k = 0; k < 3; ++k) {
      const double v = get_i32(&f.data[static_cast<unsigned>(kTargetPosition + 4 * k)]) * kTargetPositionLsb_m;
      if (!(std::fabs(v) <= kMaxTargetDistance_m)) return DecodeStatus::kOutOfLimits;
      tmp.position_m[static_cast<unsigned>(k)] = v;
    }
  }
  s = check_sequence(sequence, f.data[kTargetSequence]);
  if (s != DecodeStatus::kOk) return s;
  tmp.sequence = f.data[kTargetSequence];
  tmp.valid_for_s = get_u16(&f.data[kTargetValidity]) * kTargetValidityLsb_s;
  out = tmp;
  return DecodeStatus::kOk;
}

EncodeStatus encode_arm_status(int node, const StatusFrame& st, CanFrame& frame) noexcept {
  if (!node_ok(node) || (st.flags & ~static_cast<unsigned>(kStatusFlagsMask)) != 0U) return EncodeStatus::kOutOfRange;
  if ((st.has_clearance && !std::isfinite(st.clearance_m)) ||
      (st.has_goal && !(std::isfinite(st.goal_distance_m) && std::isfinite(st.goal_angle_rad)))) {
    return EncodeStatus::kNonFinite;
  }
  CanFrame f;
  start_frame(f, kArmStatusBase + static_cast<std::uint32_t>(node), true, kArmStatusLen);
  f.data[kStatusPlanner] = st.planner;
  f.data[kStatusFault] = st.fault;
  f.data[kStatusFlags] = st.flags;
  f.data[kStatusTargetSequence] = st.target_sequence;
  std::int16_t clearance = kInvalidHigh;
  if (st.has_clearance) {
    const double c = std::nearbyint(st.clearance_m / kStatusClearanceLsb_m);
    clearance = static_cast<std::int16_t>(c < -32767.0 ? -32767.0 : (c > 32766.0 ? 32766.0 : c));
  }
  put_i16(&f.data[kStatusClearance], clearance);
  put_u16(&f.data[kStatusGoalDistance],
          st.has_goal ? saturate_u16(st.goal_distance_m, kStatusGoalDistanceLsb_m, 65534.0) : kStatusNone);
  put_u16(&f.data[kStatusGoalAngle],
          st.has_goal ? saturate_u16(st.goal_angle_rad, kStatusGoalAngleLsb_rad, 65534.0) : kStatusNone);
  f.data[kStatusCounter] = st.counter;
  seal(f, kStatusCrc);
  frame = f;
  return EncodeStatus::kOk;
}

DecodeStatus decode_arm_status(const CanFrame& f, int node, StatusFrame& out) noexcept {
  const DecodeStatus s = check_frame(f, kArmStatusBase + static_cast<std::uint32_t>(node), true, kArmStatusLen);
  if (s != DecodeStatus::kOk) return s;
  if (!crc_ok(f, kStatusCrc)) return DecodeStatus::kBadCrc;
  const std::uint16_t distance = get_u16(&f.data[kStatusGoalDistance]), angle = get_u16(&f.data[kStatusGoalAngle]);
  if (f.data[kStatusPlanner] >= kStatusPlannerValues || f.data[kStatusFault] >= kStatusFaultValues ||
      (f.data[kStatusFlags] & ~static_cast<unsigned>(kStatusFlagsMask)) != 0U ||
      (distance == kStatusNone) != (angle == kStatusNone) || !zero(f, kStatusCounter + 1, kStatusCrc)) {
    return DecodeStatus::kBadField;
  }
  const std::int16_t clearance = get_i16(&f.data[kStatusClearance]);
  if (clearance == kInvalidLow) return DecodeStatus::kReservedValue;
  StatusFrame tmp;
  tmp.planner = f.data[kStatusPlanner];
  tmp.fault = f.data[kStatusFault];
  tmp.flags = f.data[kStatusFlags];
  tmp.target_sequence = f.data[kStatusTargetSequence];
  tmp.has_clearance = clearance != kInvalidHigh;
  tmp.clearance_m = tmp.has_clearance ? clearance * kStatusClearanceLsb_m : 0.0;
  tmp.has_goal = distance != kStatusNone;
  tmp.goal_distance_m = tmp.has_goal ? distance * kStatusGoalDistanceLsb_m : 0.0;
  tmp.goal_angle_rad = tmp.has_goal ? angle * kStatusGoalAngleLsb_rad : 0.0;
  tmp.counter = f.data[kStatusCounter];
  out = tmp;
  return DecodeStatus::kOk;
}

void encode_emcy(int node, const Emcy& e, CanFrame& frame) noexcept {
  start_frame(frame, kEmcyBase + static_cast<std::uint32_t>(node), false, kEmcyLen);
  put_u16(&frame.data[kEmcyCode], static_cast<std::uint16_t>(e.code));
  frame.data[kEmcyRegister] = e.error_register;
  frame.data[kEmcyJoints] = e.joint_mask;
  std::memcpy(&frame.data[kEmcyDetail], &e.detail, sizeof e.detail);  // little-endian targets only
}

DecodeStatus decode_emcy(const CanFrame& f, int node, Emcy& out) noexcept {
  const DecodeStatus s = check_frame(f, kEmcyBase + static_cast<std::uint32_t>(node), false, kEmcyLen);
  if (s != DecodeStatus::kOk) return s;
  const std::uint16_t code = get_u16(&f.data[kEmcyCode]);
  switch (static_cast<EmcyCode>(code)) {
    case EmcyCode::kNoError:
    case EmcyCode::kCommandTimeout:
    case EmcyCode::kFollowingError:
    case EmcyCode::kStepTooLarge:
    case EmcyCode::kPositionLimit:
      break;
    default:
      return DecodeStatus::kBadField;
  }
  out.code = static_cast<EmcyCode>(code);
  out.error_register = f.data[kEmcyRegister];
  out.joint_mask = f.data[kEmcyJoints];
  std::memcpy(&out.detail, &f.data[kEmcyDetail], sizeof out.detail);
  return DecodeStatus::kOk;
}

void encode_heartbeat(int node, NmtState state, CanFrame& frame) noexcept {
  start_frame(frame, kHeartbeatBase + static_cast<std::uint32_t>(node), false, kHeartbeatLen);
  frame.data[0] = static_cast<std::uint8_t>(state);
}

DecodeStatus decode_heartbeat(const CanFrame& f, int node, NmtState& out) noexcept {
  const DecodeStatus s = check_frame(f, kHeartbeatBase + static_cast<std::uint32_t>(node), false, kHeartbeatLen);
  if (s != DecodeStatus::kOk) return s;
  switch (static_cast<NmtState>(f.data[0])) {
    case NmtState::kBootUp:
    case NmtState::kStopped:
    case NmtState::kOperational:
    case NmtState::kPreOperational:
      out = static_cast<NmtState>(f.data[0]);
      return DecodeStatus::kOk;
  }
  return DecodeStatus::kBadField;
}

void encode_nmt(const Nmt& n, CanFrame& frame) noexcept {
  start_frame(frame, kNmtId, false, kNmtLen);
  frame.data[0] = static_cast<std::uint8_t>(n.command);
  frame.data[1] = n.node;
}

DecodeStatus decode_nmt(const CanFrame& f, Nmt& out) noexcept {
  const DecodeStatus s = check_frame(f, kNmtId, false, kNmtLen);
  if (s != DecodeStatus::kOk) return s;
  if (f.data[1] > kMaxNodes) return DecodeStatus::kBadField;
  switch (static_cast<NmtCommand>(f.data[0])) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetComm:
      out.command = static_cast<NmtCommand>(f.data[0]);
      out.node = f.data[1];
      return DecodeStatus::kOk;
  }
  return DecodeStatus::kBadField;
}

void encode_sync(std::uint8_t counter, CanFrame& frame) noexcept {
  start_frame(frame, kSyncId, false, kSyncLen);
  frame.data[0] = counter;
}

DecodeStatus decode_sync(const CanFrame& f, std::uint8_t& counter) noexcept {
  const DecodeStatus s = check_frame(f, kSyncId, false, kSyncLen);
  if (s != DecodeStatus::kOk) return s;
  if (f.data[0] < 1U || f.data[0] > kSyncCounterMax) return DecodeStatus::kBadField;
  counter = f.data[0];
  return DecodeStatus::kOk;
}

double frame_time_ns(const CanFrame& f, double nominal_bps, double data_bps, bool worst_case_stuffing) noexcept {
  const int n = f.len;
  const bool fd = (f.flags & hal::kFrameFd) != 0U;
  const bool extended = (f.flags & hal::kFrameExtended) != 0U;
  const int id_bits = extended ? 31 : 11;  // 11 bits, or 11 + SRR + IDE + 18
  if (!fd) {
    // SOF, id, RTR, IDE/r1, r0, DLC, data, CRC 15 | CRC delimiter, ACK, ACK delimiter, EOF 7, IFS 3
    const int stuffed = 1 + id_bits + 3 + 4 + 8 * n + 15;
    const int stuff = worst_case_stuffing ? (stuffed - 1) / 4 : 0;
    return 1e9 * (stuffed + stuff + 13) / nominal_bps;
  }
  // Arbitration phase: SOF, id, RRS, IDE/r1, FDF, res, BRS; then at the data rate ESI, DLC, data,
  // stuff count (4), CRC 17 or 21 with its fixed stuff bits; back at the nominal rate the CRC
  // delimiter, ACK, ACK delimiter, EOF and IFS.
  const int arbitration = 1 + id_bits + (extended ? 4 : 5);
  const int crc_bits = n > 16 ? 21 : 17;
  const int data_dynamic = 1 + 4 + 8 * n;
  const int fixed_stuff = (4 + crc_bits + 3) / 4;
  const double rate = (f.flags & hal::kFrameBrs) != 0U ? data_bps : nominal_bps;
  const int stuff_arbitration = worst_case_stuffing ? (arbitration - 1) / 4 : 0;
  const int stuff_data = worst_case_stuffing ? data_dynamic / 4 : 0;
  return 1e9 * (arbitration + stuff_arbitration + 13) / nominal_bps +
         1e9 * (data_dynamic + stuff_data + 4 + crc_bits + fixed_stuff) / rate;
}

}  // namespace cfk::proto
