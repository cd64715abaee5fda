#pragma once
// π and the degree conversion, once for the whole tree (configs give angles in degrees).

namespace caslayout {

constexpr double kPi = 3.14159265358979323846;

inline double deg2rad(double d) { return d * kPi / 180.0; }

}  // namespace caslayout
