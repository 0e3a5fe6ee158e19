// A triangle's key from its three vertex ids in any order: the tetmesh and tet2hex stages
// find shared and boundary faces through it, never by comparing coordinates.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

namespace pulmo {

using FaceKey = std::array<std::int64_t, 3>;

struct FaceKeyHash {
  std::size_t operator()(const FaceKey& t) const {
    return (static_cast<std::size_t>(t[0]) * 73856093u) ^ (static_cast<std::size_t>(t[1]) * 19349663u) ^
           (static_cast<std::size_t>(t[2]) * 83492791u);
  }
};

inline FaceKey face_key(std::int64_t a, std::int64_t b, std::int64_t c) {
  FaceKey t{a, b, c};
  std::sort(t.begin(), t.end());
  return t;
}

}  // namespace pulmo
