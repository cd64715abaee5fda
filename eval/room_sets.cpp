#include "eval/room_sets.h"

#include <algorithm>
#include <map>
#include <sstream>

#include "core/error.h"

namespace caslayout::eval {

namespace {
bool is_split(const std::string& s) { return s == "train" || s == "val" || s == "test"; }
}  // namespace

std::string RoomSetSpec::text() const {
  std::string s = path;
  for (size_t i = 0; i < splits.size(); ++i) s += (i ? "+" : ":") + splits[i];
  return s;
}

RoomSetSpec parse_room_set(const std::string& text, const std::string& flag) {
  if (text.empty()) throw InputError(SourceLoc{"", 0, 0, flag}, "expected PATH[:SPLITS], found an empty value");
  RoomSetSpec spec;
  spec.path = text;
  size_t colon = text.rfind(':');
  if (colon == std::string::npos) return spec;
  std::vector<std::string> parts;
  std::stringstream ss(text.substr(colon + 1));
  std::string p;
  while (std::getline(ss, p, '+')) parts.push_back(p);
  bool all_splits = !parts.empty() && std::all_of(parts.begin(), parts.end(), is_split);
  if (!all_splits) {
    // "dir:tset" is almost surely a misspelt split, not a path with a colon.
    if (colon + 1 < text.size() && text.find('/', colon) == std::string::npos)
      throw InputError(SourceLoc{"", 0, 0, flag}, "expected PATH[:SPLITS] with splits train, val, test joined by '+', found \":" +
                                                      text.substr(colon + 1) + "\"");
    return spec;
  }
  spec.path = text.substr(0, colon);
  for (const auto& s : parts)
    if (std::find(spec.splits.begin(), spec.splits.end(), s) == spec.splits.end()) spec.splits.push_back(s);
  if (spec.path.empty()) throw InputError(SourceLoc{"", 0, 0, flag}, "expected a path before \":\", found \"" + text + "\"");
  return spec;
}

RoomSet load_room_set(const RoomSetSpec& spec, const data::LoadOptions& base, const std::string& flag) {
  data::LoadOptions opt = base;
  opt.split.clear();
  const std::string& room_type = base.room_type;
  data::LoadReport rep;
  RoomSet set;
  set.spec = spec;
  std::vector<data::Room> all = data::load_rooms(spec.path, opt, &rep);
  set.skipped = long(rep.skipped.size());
  std::map<std::string, long> found;
  for (auto& r : all) {
    ++found[r.split.empty() ? "(none)" : r.split];
    if (spec.splits.empty() || std::find(spec.splits.begin(), spec.splits.end(), r.split) != spec.splits.end())
      set.rooms.push_back(std::move(r));
  }
  if (set.rooms.empty()) {
    std::string have;
    for (const auto& [k, n] : found) have += (have.empty() ? "" : ", ") + k + " " + std::to_string(n);
    std::string what = "expected " + (room_type.empty() ? std::string() : room_type + " ") + "rooms" +
                       (spec.splits.empty() ? std::string() : " of split " + spec.text().substr(spec.path.size() + 1)) +
                       ", found " + (have.empty() ? std::string("none") : have);
    if (!rep.skipped.empty())
      what += detail::cat(" (", rep.skipped.size(), " skipped, first: ", rep.skipped.front().source, ": ",
                          rep.skipped.front().reason, ")");
    throw InputError(SourceLoc{spec.path, 0, 0, flag}, what);
  }
  std::sort(set.rooms.begin(), set.rooms.end(), [](const data::Room& a, const data::Room& b) { return a.uid < b.uid; });
  set.room_type = rep.room_type.empty() ? room_type : rep.room_type;
  if (set.room_type.empty()) set.room_type = set.rooms.front().room_type;
  return set;
}

}  // namespace caslayout::eval
