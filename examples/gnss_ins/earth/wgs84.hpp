// SPDX-License-Identifier: MIT
// The Earth of the GNSS/INS: the WGS-84 ellipsoid, its rotation, the normal gravity that depends
// on latitude and height, and the local chart in which the filter carries its position.
//
// The chart maps latitude L, longitude λ and height h to metres north, east and up of an origin
// (L₀, λ₀, h₀) by fixed scale factors:
//   n = (L − L₀)(R_M(L₀) + h₀),  e = (λ − λ₀)(R_N(L₀) + h₀) cos L₀,  u = h − h₀.
// It is exact (a fixed linear change of the geodetic coordinates, so nothing is approximated by
// a plane) and its metres are true metres near the origin (within 1e-4 over the few kilometres of
// a recording), which keeps the position's covariance in metres. The mechanisation converts the
// velocity with the radii at the current latitude and height (kf::gnss_ins::rates).
//
// Groves, "Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems" (2nd ed.,
// 2013), is the reference: §2.4 (radii), §2.5.7 (Earth rate, transport rate), §2.4.7 (gravity).
// Every function is a template over the scalar, so that the EKFs differentiate through them.
#pragma once

#include <cmath>
#include <kf/types.hpp>

namespace gnss_ins::earth {

inline constexpr double a = 6378137.0;  // semi-major axis (m)
inline constexpr double flattening = 1 / 298.257223563;
inline constexpr double e2 = flattening * (2 - flattening);  // first eccentricity squared
inline constexpr double omega_ie = 7.292115e-5;              // Earth rotation rate (rad/s)
inline constexpr double mu = 3.986004418e14;                 // gravitational constant (m³/s²)
inline constexpr double b = a * (1 - flattening);            // semi-minor axis (m)
inline constexpr double standard_gravity = 9.80665;          // the "g" of a sensor's unit (m/s²)

/// The meridian radius R_M (north-south curvature) and the transverse radius R_N (east-west) at
/// latitude L (Groves 2.105, 2.106).
template <class T>
struct radii {
  T meridian;
  T transverse;
};
template <class T>
radii<T> radii_at(const T& latitude) {
  using std::sin;
  using std::sqrt;
  const T s = sin(latitude);
  const T w2 = T(1) - e2 * s * s;
  const T w = sqrt(w2);
  return {T(a * (1 - e2)) / (w2 * w), T(a) / w};
}

/// Normal gravity, the plumb-bob gravity (gravitation plus the centrifugal term) of the WGS-84
/// ellipsoid along the local down axis: Somigliana's formula at the surface (Groves 2.134) and
/// the second-order free-air correction for height (Groves 2.139).
template <class T>
T gravity(const T& latitude, const T& height) {
  using std::sin;
  using std::sqrt;
  const T s2 = sin(latitude) * sin(latitude);
  const T g0 = T(9.7803253359) * (T(1) + T(0.001931852652) * s2) / sqrt(T(1) - e2 * s2);
  constexpr double m = omega_ie * omega_ie * a * a * b / mu;
  return g0 * (T(1) - T(2 / a * (1 + flattening + m)) * height + T(3 / (a * a)) * height * height);
}

/// The Earth's rate in the local-level NED frame at latitude L: Ω (cos L, 0, −sin L).
template <class T>
kf::vector<3, T> earth_rate(const T& latitude) {
  using std::cos;
  using std::sin;
  return {T(omega_ie) * cos(latitude), T(0), -T(omega_ie) * sin(latitude)};
}

/// The transport rate ω_en of the NED frame over the ellipsoid at velocity v (NED), latitude L
/// and height h (Groves 5.44).
template <class T>
kf::vector<3, T> transport_rate(const kf::vector<3, T>& v, const T& latitude, const T& height,
                                const radii<T>& r) {
  using std::tan;
  const T east_radius = r.transverse + height;
  return {v[1] / east_radius, -v[0] / (r.meridian + height), -v[1] * tan(latitude) / east_radius};
}

/// The local chart: metres north, east and up of an origin, with fixed scale factors (above).
struct chart {
  double latitude0 = 0;    // rad
  double longitude0 = 0;   // rad
  double height0 = 0;      // m
  double north_scale = 0;  // R_M(L₀) + h₀: metres per radian of latitude
  double east_scale = 0;   // (R_N(L₀) + h₀) cos L₀: metres per radian of longitude

  /// The chart with its origin at (L₀, λ₀, h₀) (radians, metres).
  static chart at(double latitude, double longitude, double height) {
    const radii<double> r = radii_at(latitude);
    return {latitude, longitude, height, r.meridian + height,
            (r.transverse + height) * std::cos(latitude)};
  }

  /// (n, e, u) of a point given in degrees and metres.
  kf::vector<3> to_local(double latitude_deg, double longitude_deg, double height) const {
    constexpr double rad = 3.14159265358979323846 / 180;
    return {(latitude_deg * rad - latitude0) * north_scale,
            (longitude_deg * rad - longitude0) * east_scale, height - height0};
  }
  /// Latitude of a chart point (rad): L₀ + n / (R_M(L₀) + h₀).
  template <class T>
  T latitude(const T& n) const {
    return T(latitude0) + n / T(north_scale);
  }
  /// (latitude°, longitude°, height m) of a chart point.
  kf::vector<3> to_geodetic_deg(const kf::vector<3>& p) const {
    constexpr double deg = 180 / 3.14159265358979323846;
    return {(latitude0 + p[0] / north_scale) * deg, (longitude0 + p[1] / east_scale) * deg,
            height0 + p[2]};
  }
  /// The chart's rate of change for a velocity v (NED, m/s) at chart point p: ṅ, ė, u̇ from
  /// L̇ = v_N / (R_M + h), λ̇ = v_E / ((R_N + h) cos L), ḣ = −v_D (Groves 5.56).
  template <class T>
  kf::vector<3, T> rate(const kf::vector<3, T>& v, const kf::vector<3, T>& p,
                        const radii<T>& r) const {
    using std::cos;
    const T L = latitude(p[0]);
    const T h = T(height0) + p[2];
    return {T(north_scale) * v[0] / (r.meridian + h),
            T(east_scale) * v[1] / ((r.transverse + h) * cos(L)), -v[2]};
  }
  /// A small NED displacement d (m) at chart point p, in chart metres (the lever arm).
  template <class T>
  kf::vector<3, T> displacement(const kf::vector<3, T>& d, const kf::vector<3, T>& p,
                                const radii<T>& r) const {
    return rate(d, p, r);  // the same linear map as a velocity
  }
};

}  // namespace gnss_ins::earth
