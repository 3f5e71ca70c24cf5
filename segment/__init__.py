"""Visible-instance segmentation of manifest images: a torchvision Mask R-CNN trained from
scratch (RGB-D or RGB input) on the visible masks, and prediction to detections files.

    from segment.train import TrainConfig, train
    path = train(TrainConfig.from_preset("cpu-small", manifest="data/train", out="runs/seg"))
    from segment.predict import load_segmenter
    detections = load_segmenter(path)(sample)      # an evaluation.detections.Detections

Importing this package imports nothing heavy; torch is loaded by the submodules.
"""
