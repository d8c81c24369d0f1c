#include "math/trig.hpp"

namespace cfk {
namespace {

// Cody-Waite split of pi/2 (fdlibm e_rem_pio2.c).
constexpr double kInvPio2 = 6.36619772367581382433e-01;
constexpr double kPio2_1 = 1.57079632673412561417e+00;   // first 33 bits
constexpr double kPio2_1t = 6.07710050650619224932e-11;  // pi/2 - kPio2_1
constexpr double kPio2_2 = 6.07710050630396597660e-11;   // second 33 bits
constexpr double kPio2_2t = 2.02226624879595063154e-21;  // pi/2 - (kPio2_1 + kPio2_2)
constexpr double kPio4 = 7.85398163397448278999e-01;

// fdlibm k_sin.c / k_cos.c minimax coefficients on [-pi/4, pi/4].
constexpr double kS1 = -1.66666666666666324348e-01, kS2 = 8.33333333332248946124e-03, kS3 = -1.98412698298579493134e-04,
                 kS4 = 2.75573137070700676789e-06, kS5 = -2.50507602534068634195e-08, kS6 = 1.58969099521155010221e-10;
constexpr double kC1 = 4.16666666666666019037e-02, kC2 = -1.38888888888741095749e-03, kC3 = 2.48015872894767294178e-05,
                 kC4 = -2.75573143513906633035e-07, kC5 = 2.08757232129817482790e-09, kC6 = -1.13596475577881948265e-11;

// fdlibm s_atan.c: atan at 0.5, 1, 1.5, inf (hi + lo) and the odd polynomial.
constexpr double kAtanHi[4] = {4.63647609000806093515e-01, 7.85398163397448278999e-01, 9.82793723247329054082e-01,
                               1.57079632679489655800e+00};
constexpr double kAtanLo[4] = {2.26987774529616870924e-17, 3.06161699786838301793e-17, 1.39033110312309984516e-17,
                               6.12323399573676603587e-17};
constexpr double kAT[11] = {3.33333333333329318027e-01,  -1.99999999998764832476e-01, 1.42857142725034663711e-01,
                            -1.11111104054623557880e-01, 9.09088713343650656196e-02,  -7.69187620504482999495e-02,
                            6.66107313738753120669e-02,  -5.83357013379057348645e-02, 4.97687799461593236017e-02,
                            -3.65315727442169155270e-02, 1.62858201153657823623e-02};
constexpr double kPi = 3.14159265358979311600e+00, kPiLo = 1.2246467991473531772e-16;
constexpr double kPio2Hi = 1.57079632679489655800e+00, kPio2Lo = 6.12323399573676603587e-17;

constexpr double kRoundShift = 6755399441055744.0;  // 1.5 * 2^52: x + shift - shift rounds x

double abs(double x) { return x < 0.0 ? -x : x; }
bool is_nan(double x) { return x != x; }

/// sin(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm __kernel_sin with iy = 1).
double kernel_sin(double x, double y) {
  const double z = x * x;
  const double w = z * z;
  const double r = kS2 + z * (kS3 + z * kS4) + z * w * (kS5 + z * kS6);
  const double v = z * x;
  return x - ((z * (0.5 * y - v * r) - y) - v * kS1);
}

/// cos(x + y) for |x + y| <= pi/4 (FreeBSD __kernel_cos).
double kernel_cos(double x, double y) {
  const double z = x * x;
  const double w = z * z;
  const double r = z * (kC1 + z * (kC2 + z * kC3)) + w * w * (kC4 + z * (kC5 + z * kC6));
  const double hz = 0.5 * z;
  const double one_minus = 1.0 - hz;
  return one_minus + (((1.0 - one_minus) - hz) + (z * r - x * y));
}

/// atan(x) for x >= 0 (fdlibm s_atan.c without the sign handling).
double atan_nonnegative(double x) {
  int id = -1;
  if (x >= 0.4375) {
    if (x < 1.1875) {
      if (x < 0.6875) {
        id = 0;
        x = (2.0 * x - 1.0) / (2.0 + x);
      } else {
        id = 1;
        x = (x - 1.0) / (x + 1.0);
      }
    } else if (x < 2.4375) {
      id = 2;
      x = (x - 1.5) / (1.0 + 1.5 * x);
    } else if (x < 7.378697629483821e19) {  // 2^66
      id = 3;
      x = -1.0 / x;
    } else {
      return kAtanHi[3] + kAtanLo[3];
    }
  } else if (x < 3.725290298461914e-09) {  // 2^-28: atan(x) = x to double precision
    return x;
  }
  const double z = x * x;
  const double w = z * z;
  const double s1 = z * (kAT[0] + w * (kAT[2] + w * (kAT[4] + w * (kAT[6] + w * (kAT[8] + w * kAT[10])))));
  const double s2 = w * (kAT[1] + w * (kAT[3] + w * (kAT[5] + w * (kAT[7] + w * kAT[9]))));
  if (id < 0) return x - x * (s1 + s2);
  return kAtanHi[id] - ((x * (s1 + s2) - kAtanLo[id]) - x);
}

}  // namespace

void sin_cos(double x, double& s, double& c) noexcept {
  if (!(abs(x) <= kTrigMaxArgument_rad)) {  // also catches NaN and infinities
    s = c = __builtin_nan("");
    return;
  }
  if (abs(x) <= kPio4) {
    s = kernel_sin(x, 0.0);
    c = kernel_cos(x, 0.0);
    return;
  }
  // x = n pi/2 + (y0 + y1), two Cody-Waite rounds (118 bits of pi/2).
  const double fn = (x * kInvPio2 + kRoundShift) - kRoundShift;
  const int n = static_cast<int>(fn);
  double r = x - fn * kPio2_1;
  double w = fn * kPio2_1t;
  const double t = r;
  w = fn * kPio2_2;
  r = t - w;
  w = fn * kPio2_2t - ((t - r) - w);
  const double y0 = r - w;
  const double y1 = (r - y0) - w;
  const double sy = kernel_sin(y0, y1);
  const double cy = kernel_cos(y0, y1);
  switch (n & 3) {
    case 0:
      s = sy;
      c = cy;
      break;
    case 1:
      s = cy;
      c = -sy;
      break;
    case 2:
      s = -sy;
      c = -cy;
      break;
    default:
      s = -cy;
      c = sy;
      break;
  }
}

double atan2(double y, double x) noexcept {
  if (is_nan(x) || is_nan(y)) return x + y;
  constexpr double kInf = __builtin_inf();
  const bool y_negative = y < 0.0 || (y == 0.0 && 1.0 / y < 0.0);
  const bool x_negative = x < 0.0 || (x == 0.0 && 1.0 / x < 0.0);
  const double ay = abs(y);
  const double ax = abs(x);
  double angle;
  if (ay == 0.0) {
    angle = x_negative ? kPi : 0.0;
  } else if (ax == kInf) {
    angle = ay == kInf ? (x_negative ? 3.0 * kPio4 : kPio4) : (x_negative ? kPi : 0.0);
  } else if (ax == 0.0 || ay == kInf) {
    angle = kPio2Hi + kPio2Lo;
  } else {
    const double a = atan_nonnegative(ay / ax);  // overflow gives pi/2, underflow 0
    angle = x_negative ? kPi - (a - kPiLo) : a;
  }
  return y_negative ? -angle : angle;
}

}  // namespace cfk
