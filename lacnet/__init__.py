"""LAC-Net amodal completion (torch): the model, its presets, instance crops and augmentation,
training, checkpoints and the checkpoint predictor."""
