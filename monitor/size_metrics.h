#pragma once
// Size scores of the property stage's samples against the train objects of the same
// class (docs/training.md, "Sampled metrics"). Both work on log half extents, so a
// nightstand 10 % too wide costs what a bed 10 % too wide costs.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "data/layout.h"

namespace caslayout::monitor {

// Log half extents (x, y, z) of every train object, by class.
using SizeTable = std::map<std::string, std::vector<std::array<double, 3>>>;

std::array<double, 3> log_size(const data::Object& o);
SizeTable size_table(const std::vector<data::Room>& rooms);

// Mean over objects of the distance to the nearest train size of the same class (mean
// |Δ ln half extent| over the three axes). Blind to a shift of a whole class: a
// sampled nightstand as big as the biggest train nightstand scores 0.
double size_error(const std::vector<data::Room>& rooms, const SizeTable& table);

// The shift that size_error cannot see: per class, |median ln s − the train class's
// median ln s| averaged over the three axes, then averaged over the classes weighted
// by their sampled object counts. 0.1 = the class's typical object is 10 % too big
// (or too small) on a typical axis. Classes the train rooms never show are skipped;
// NaN when no object is scored.
double size_shift(const std::vector<data::Room>& rooms, const SizeTable& table);

}  // namespace caslayout::monitor
