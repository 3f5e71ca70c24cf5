"""LAC-Net amodal completion: data, model, training, prediction, evaluation and grasping."""
