// SPDX-License-Identifier: MIT
// kf's own seeded random numbers: xoshiro256** (seeded through splitmix64), uniform doubles from
// the top 53 bits and standard normals by Marsaglia's polar method with a logarithm written here.
// Why not <random>: std::normal_distribution (and the std engines' seeding helpers) are
// implementation-defined, so libstdc++ and libc++ give different draws; kf's simulations and
// golden test values must be the same bit for bit on every standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace kf {

namespace detail {

/// One step of splitmix64 (Steele, Lea, Flood 2014): advances `state` and returns a well-mixed
/// 64-bit value. Used to expand one 64-bit seed into the 256-bit state of xoshiro256**.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  state += 0x9e3779b97f4a7c15ULL;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

/// Natural logarithm of a positive finite x from exact operations only (frexp, +, −, ×, ÷), so
/// that it gives the same bits wherever IEEE-754 double arithmetic is used without fused
/// multiply-adds; libm's std::log is accurate but not specified to the last bit.
/// x = m·2^e with m in [√½, √2); ln m = 2 atanh(z), z = (m − 1)/(m + 1), |z| < 0.1716, summed
/// to z^43 (term < 1e-34, far below half an ulp). Error ≲ 2 ulp.
inline double portable_log(double x) {
  int e = 0;
  double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    e -= 1;
  }
  const double z = (m - 1.0) / (m + 1.0);
  const double z2 = z * z;
  double series = 0.0;  // Horner in z²: 1 + z²/3 + z⁴/5 + … + z⁴²/43
  for (int k = 43; k >= 3; k -= 2) series = (series + 1.0 / k) * z2;
  const double ln_m = 2.0 * z * (1.0 + series);
  constexpr double ln2_hi = 6.93147180369123816490e-01;  // ln 2 split so e·ln2_hi is exact
  constexpr double ln2_lo = 1.90821492927058770002e-10;
  return (static_cast<double>(e) * ln2_hi + ln_m) + static_cast<double>(e) * ln2_lo;
}

}  // namespace detail

/// xoshiro256** (Blackman and Vigna 2018), a 64-bit generator with a 2^256 − 1 period, seeded
/// from one uint64 through splitmix64. It is a UniformRandomBitGenerator, and adds uniform() in
/// [0, 1) and normal() ~ N(0, 1), both reproducible bit for bit for a given seed.
class random_generator {
 public:
  using result_type = std::uint64_t;  ///< what operator() returns: 64 random bits

  /// The generator of `seed`: its four words of state are splitmix64's first four outputs from
  /// it, so every seed, 0 included, gives a valid state.
  explicit random_generator(std::uint64_t seed) {
    std::uint64_t sm = seed;
    for (auto& word : s_)
      word = detail::splitmix64(sm);  // never all zero: splitmix64 is a bijection
  }

  /// 0, the least value of operator().
  static constexpr result_type min() { return 0; }
  /// 2⁶⁴ − 1, the greatest value of operator().
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  /// The next 64 random bits.
  result_type operator()() {
    const std::uint64_t result = detail::rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = detail::rotl(s_[3], 45);
    return result;
  }

  /// Uniform on [0, 1): the top 53 bits scaled by 2^-53 (every value a multiple of 2^-53).
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }

  /// Standard normal N(0, 1) by Marsaglia's polar method; the second value of each accepted pair
  /// is kept for the next call.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0;
    double v = 0.0;
    double s = 0.0;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double factor = std::sqrt(-2.0 * detail::portable_log(s) / s);  // sqrt is exact-rounded
    spare_ = v * factor;
    has_spare_ = true;
    return u * factor;
  }

  /// N(mean, sigma²).
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

 private:
  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace kf
