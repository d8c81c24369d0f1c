#pragma once

/// The firmware's own sine, cosine and arctangent. They use only + - * / on IEEE doubles (no libm,
/// no fused multiply-add: the firmware builds with -ffp-contract=off), so the host, aarch64 and
/// Cortex-M7 builds compute bit-identical results; libm implementations differ in the last bit.
/// The kernels are fdlibm's minimax polynomials (about 1 ulp).

namespace cfk {

/// Largest |x| (rad) for which sin_cos() reduces accurately (fdlibm's medium path, 2^19 pi/2).
inline constexpr double kTrigMaxArgument_rad = 823549.6;

/// sin(x) and cos(x) in one range reduction. NaN for non-finite x or |x| > kTrigMaxArgument_rad.
void sin_cos(double x, double& s, double& c) noexcept;

/// atan2(y, x) in (-pi, pi], IEEE conventions for signed zeros; NaN if either is NaN.
[[nodiscard]] double atan2(double y, double x) noexcept;

}  // namespace cfk
