#pragma once
// Projection of S3's sampled relation latents onto the relation VAE's own latents:
// decode them into a relation graph (the decoder's most likely value per pair and
// category), then encode that graph again and keep the posterior means.
//
// Why: the box stage was trained on the encoder's posterior means of real graphs.
// S3 samples latents for the whole scene jointly; on the bedroom test rooms' own objects
// (issue #21, session 16) an ε S3's latents gave the box stage 1.57 % IoU, where the
// encoder's latents of the rooms' own graphs give 0.70 % (projected: 1.02 %). The decoded graph
// is one concrete set of relations between the scene's actual nodes, so its
// encoding is a latent of the kind the box stage knows. Both halves are trained
// networks of the cascade; nothing is searched or hand-set.
#include <vector>

#include "infer/model_set.h"
#include "infer/scene_state.h"
#include "relation/relations.h"

namespace caslayout::infer {

// For every scene of `batch` without an input graph whose latents S3 generated:
// decodes the graph, re-encodes it and overwrites the latents of its furniture and
// elements. Returns each projected scene's decoded graph (nodes: furniture in slot
// order, then elements; empty for scenes left alone), for reports and tests.
std::vector<relation::RelationGraph> project_generated_latents(const ModelSet& models,
                                                               const std::vector<SceneState*>& batch);

}  // namespace caslayout::infer
