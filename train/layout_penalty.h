#pragma once
// Geometric terms on the box stage's predicted clean layout x̂0 (issue #21,
// docs/training.md "Geometric losses"). The ε objective treats a centimetre
// through a wall like a centimetre along it; these two terms do not:
//  - floor:   how far the furniture footprints' corners leave the floor polygon,
//  - overlap: how deep pairs of furniture boxes (axis-aligned boxes of the
//             upright OBBs, as the IoU metric) reach into each other: the
//             product of the penetration depths along X, Y and Z over the
//             smaller box's volume (its intersection share while neither box
//             contains the other; not capped, so a contained box is pushed out).
// Both are hinges against the ground truth of the same room: a corner is charged
// only for the distance it lies outside beyond where the real object's corner
// lies, a pair only for overlap beyond the real pair's. Real rooms have furniture
// flush with (and rasterised slightly through) walls and nightstands touching
// beds; only the excess is a mistake.
//
// Each room's terms are weighted by a per-room factor (the trainer passes ᾱ_t:
// x̂0 from a very noisy x_t is a blurred mean whose overlaps mean nothing, as
// in DiffuScene's IoU loss), summed, and divided by the number of predicted
// furniture objects in the batch. Sizes are the ground truth (given to the box
// stage); completion-kept objects keep their true pose and take no gradient.
#include <cstdint>
#include <vector>

#include "core/var.h"
#include "data/batch.h"
#include "data/normalize.h"
#include "data/polygon.h"

namespace caslayout::train {

struct LayoutPenaltyBatch {
  int B = 0, N = 0;
  // Per slot, metres: centre X, Y, Z, cos θ, sin θ, half sizes hx, hy, hz (ground truth).
  std::vector<double> truth;       // [B, N, 8]
  std::vector<uint8_t> furniture;  // [B, N] 1 = a furniture object
  std::vector<uint8_t> free;       // [B, N] 1 = its pose is predicted (not completion-kept)
  std::vector<double> weight;      // [B] per-room factor
  std::vector<data::Polygon> floors;  // [B] metres; empty = no floor term for the room
  // Normalised translation -> metres: X = t0·ground, Y = t1·ground, Z = z_lo + (t2 + 1)/2·(z_hi − z_lo).
  double ground = 1, z_lo = 0, z_hi = 1;
  int64_t predicted = 0;  // free furniture objects (the divisor)
};

// From a batch (its slots scaled with `furniture`, the furniture bounds of the
// normaliser) and one weight per room.
LayoutPenaltyBatch make_layout_penalty_batch(const data::NodeBatch& nb, const data::Bounds& furniture,
                                             const std::vector<double>& room_weight);

// x0: (B, N, W) the predicted clean block of the box stage; translation in
// channels [t_off, t_off + 3), (cos, sin) in [r_off, r_off + 2), both normalised
// as the batch. Each returns [1] and backpropagates into x0 only. The rotation
// is used as its direction r / sqrt(|r|² + kLayoutRotationEps) (a unit r gives
// footprints 0.005 % small; the gradient stays bounded as r → 0).
constexpr double kLayoutRotationEps = 1e-4;
Var floor_penalty(const Var& x0, int t_off, int r_off, const LayoutPenaltyBatch& pb);
Var overlap_penalty(const Var& x0, int t_off, int r_off, const LayoutPenaltyBatch& pb);

}  // namespace caslayout::train
