#pragma once
// Geometric penalties of a furniture layout, with their gradients (issue #21,
// docs/training.md "Geometric losses"). The ε objective treats a centimetre
// through a wall like a centimetre along it; these two terms do not:
//  - floor:   how far the furniture footprints' corners leave the floor polygon,
//  - wall:    for the corners that stand at a wall in the real room, how far the
//             predicted corner's distance to the floor's edge differs from the
//             real one, on either side (training only: it needs the real room);
//  - overlap: how deep pairs of furniture boxes (axis-aligned boxes of the
//             upright OBBs, as the IoU metric) reach into each other: the
//             product of the penetration depths along X, Y and Z over the
//             smaller box's volume (its intersection share while neither box
//             contains the other; not capped, so a contained box is pushed out).
// Used two ways: as training losses on the box stage's x̂0 (train/layout_penalty.h:
// hinged against the room's real layout, so only the excess over the real room's
// own wall contacts and overlaps counts), and as sampling guidance of S4
// (infer/layout_guidance.h: no truth, every excursion counts).
//
// Each room's terms are weighted by a per-room factor, summed, and divided by
// `divisor`. Sizes are given (the box stage does not change them); objects whose
// pose is given keep it and take no gradient.
#include <cstdint>
#include <vector>

#include "data/batch.h"
#include "data/normalize.h"
#include "data/polygon.h"

namespace caslayout::data {

// A unit (cos, sin) is read as the direction r / sqrt(|r|² + kLayoutRotationEps):
// footprints 0.005 % small, and a bounded gradient as r → 0 (x̂0's rotations are
// not unit vectors).
constexpr double kLayoutRotationEps = 1e-4;

// A real footprint corner within this distance (metres) of the floor's edge, inside or
// outside, stands at a wall: the wall term holds the predicted corner at its distance.
// It covers the wall-contact metric's 5 cm and the rasterised floors' few centimetres.
constexpr double kWallNear = 0.15;

struct LayoutPenaltyBatch {
  int B = 0, N = 0;
  // Per slot, metres: centre X, Y, Z, cos θ, sin θ, half sizes hx, hy, hz. The
  // pose is the reference (the real room's, or the given pose of a kept object).
  std::vector<double> truth;       // [B, N, 8]
  std::vector<uint8_t> furniture;  // [B, N] 1 = a furniture object
  std::vector<uint8_t> free;       // [B, N] 1 = its pose is predicted (not given)
  std::vector<double> weight;      // [B] per-room factor
  std::vector<Polygon> floors;     // [B] metres; empty = no floor term for the room
  // Normalised translation -> metres: X = t0·ground, Y = t1·ground, Z = z_lo + (t2 + 1)/2·(z_hi − z_lo).
  double ground = 1, z_lo = 0, z_hi = 1;
  // true: charge only the excess over the reference poses' own penalty (training);
  // false: charge all of it (guidance, where there is no real layout).
  bool hinge_on_truth = true;
  double divisor = 1;
};

// From a training batch (slots scaled with `furniture`, the normaliser's furniture
// bounds) and one weight per room; divisor = the number of predicted objects.
LayoutPenaltyBatch make_layout_penalty_batch(const NodeBatch& nb, const Bounds& furniture,
                                             const std::vector<double>& room_weight);

// x0: (B, N, W) row-major, the predicted layout, translation in channels
// [t_off, t_off + 3), (cos, sin) in [r_off, r_off + 2), normalised as the batch.
// Returns the penalty; grad (same layout, or null) gets scale · ∂penalty/∂x0 added.
double floor_penalty(const LayoutPenaltyBatch& pb, const float* x0, int64_t W, int t_off, int r_off, float* grad,
                     double scale = 1.0);
double overlap_penalty(const LayoutPenaltyBatch& pb, const float* x0, int64_t W, int t_off, int r_off,
                       float* grad, double scale = 1.0);
// Needs pb.hinge_on_truth (the real layout is the target).
double wall_penalty(const LayoutPenaltyBatch& pb, const float* x0, int64_t W, int t_off, int r_off, float* grad,
                    double scale = 1.0);

}  // namespace caslayout::data
