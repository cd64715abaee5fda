// `caslayout data render ROOM --out FILE.png`: a top-down picture of one room.
#include <iostream>

#include "cli/args.h"
#include "cli/command.h"
#include "data/image_io.h"
#include "data/render.h"
#include "data/room_loader.h"
#include "data/vocab.h"

namespace caslayout::cli {
namespace {

using namespace caslayout::data;

int run_render(const std::vector<std::string>& args) {
  ArgParser p("data render", "Render one room top-down (floor, walls, doors, windows, furniture with fronts).");
  std::string room_path, out, uid, room_type, models, cats;
  int index = -1, size = 512;
  double extent = 0;
  bool no_floor = false;
  p.positional("ROOM", &room_path, "anything `data import` reads (an ATISS room folder, a room JSON, ...)");
  p.option("--out", &out, "FILE.png", "output PNG (written atomically)");
  p.option("--uid", &uid, "UID", "which room, when ROOM holds several");
  p.option("--index", &index, "N", "which room by position (0-based), when ROOM holds several");
  p.option("--size", &size, "PX", "image side in pixels");
  p.option("--extent", &extent, "M", "half-width of the view in metres (default 3.1 bedroom, 6.2 living/dining)");
  p.option("--room-type", &room_type, "TYPE", "bedroom, livingroom or diningroom (default: detected)");
  p.option("--models-csv", &models, "FILE", "raw 3D-FRONT: Models.csv");
  p.option("--categories-csv", &cats, "FILE", "raw 3D-FRONT: ModelCategoryMapping.csv");
  p.flag("--no-floor", &no_floor, "do not paint the floor (furniture on black)");
  p.epilog(
      "Colours: floor white, walls grey, doors brown, windows light blue, furniture in the docs/design/metrics.md\n"
      "palette with the front edge darker.");
  if (!p.parse(args)) return 0;
  if (out.empty()) throw UsageError("caslayout data render: --out FILE.png is required");
  if (size < 16 || size > 8192) throw UsageError("caslayout data render: --size expects 16..8192");
  if (extent < 0) throw UsageError("caslayout data render: --extent expects a positive number of metres");
  LoadOptions o;
  o.room_type = room_type;
  o.models_csv = models;
  o.categories_csv = cats;
  LoadReport rep;
  std::vector<Room> rooms = load_rooms(room_path, o, &rep);
  const Room* pick = nullptr;
  if (!uid.empty()) {
    for (const auto& r : rooms)
      if (r.uid == uid) pick = &r;
    if (!pick) throw InputError(SourceLoc{room_path, 0, 0, "--uid"}, "no room with uid \"" + uid + "\"");
  } else if (index >= 0) {
    if (index >= static_cast<int>(rooms.size()))
      throw InputError(SourceLoc{room_path, 0, 0, "--index"},
                       "index " + std::to_string(index) + " out of range (" + std::to_string(rooms.size()) + " rooms)");
    pick = &rooms[index];
  } else {
    if (rooms.size() != 1)
      throw UsageError("caslayout data render: " + room_path + " holds " + std::to_string(rooms.size()) +
                       " rooms; choose one with --uid or --index");
    pick = &rooms[0];
  }
  RenderOptions ro;
  ro.size = size;
  ro.extent = extent;
  ro.floor = !no_floor;
  write_png(out, render_room(*pick, builtin_vocab(pick->room_type), ro));
  size_t doors = 0, windows = 0;
  for (const auto& e : pick->elements) doors += e.kind == ElementKind::Door, windows += e.kind == ElementKind::Window;
  std::cout << "rendered " << pick->uid << " (" << pick->objects.size() << " objects, " << doors << " doors, "
            << windows << " windows) to " << out << "\n";
  return 0;
}

}  // namespace

CL_COMMAND("data render", "render one room top-down to a PNG", run_render);

}  // namespace caslayout::cli
