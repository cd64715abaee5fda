caslayout_layer(nn caslayout_core)
