# Sampled validation during training: the layer above train/, infer/ and eval/
# (it runs the cascaded sampler on a run's current weights and scores the layouts).
caslayout_layer(monitor caslayout_train caslayout_infer caslayout_eval)
