#pragma once
// Random edits of a relation graph's edge values: a training augmentation for the
// relation VAE only. The VAE's encoder reads the edges it must reconstruct, so a
// network that really encodes them generalises to any graph; one that leans on
// the relation statistics of the training rooms (a nightstand is usually left of
// a bed) reconstructs the test rooms worse than the training rooms. Graphs whose
// values were edited at random remove that shortcut. The nodes stay as they are;
// the result is a graph the extractor would not produce, so it must never reach
// the box or relation-latent stages, whose targets are the room's real geometry.
#include <random>

#include "relation/relations.h"

namespace caslayout::relation {

struct GraphNoise {
  // Each edge is edited with this probability: half of the edited edges get
  // another value of their category, half are removed (symmetry, with one value,
  // is always removed). As many edges as were removed are added between valid pairs
  // (furniture -> furniture for direction, distance, alignment and symmetry;
  // furniture -> element for arch distance) that held no value of the category in g.
  double rate = 0.1;
};

// g with its edges edited as above, edges sorted; g.pairs is kept (it names the
// pairs the sparse rule retained, which an edited graph no longer follows).
RelationGraph perturb_relation_values(const RelationGraph& g, const GraphNoise& noise, std::mt19937_64& rng);

}  // namespace caslayout::relation
