// SPDX-License-Identifier: MIT
// kf's version, for programs that report what they were built with.
#pragma once

#define KF_VERSION_MAJOR 0
#define KF_VERSION_MINOR 1
#define KF_VERSION_PATCH 0

namespace kf {
/// "major.minor.patch", the KF_VERSION_* numbers as a string.
inline constexpr const char* version = "0.1.0";
}  // namespace kf
