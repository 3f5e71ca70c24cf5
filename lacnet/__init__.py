"""LAC-Net amodal completion (torch): the model, its presets, instance crops and augmentation,
training, checkpoints, the checkpoint predictor, and a whole-image torch Dataset for loops of
one's own; and the pieces every model's trainer shares (the segmenter's too): the schedule
(``lacnet.schedule``), the loop (``lacnet.training``) and the checkpoint file
(``lacnet.run_checkpoint``). The names below load torch when first used; ``lacnet.presets`` and
``lacnet.schedule`` need no torch.

    import lacnet
    from lacnet.train import train         # the module lacnet.train holds the function train
    config = lacnet.TrainConfig.from_preset("cpu-small", manifest="data/train", out="runs/lacnet")
    predictor = lacnet.load_predictor(train(config))   # an amodal.evaluation predictor
"""
from manifests.lazy import lazy_exports

EXPORTS = {"LACNet": "lacnet.model", "PRESETS": "lacnet.presets", "TrainConfig": "lacnet.train",
           "load_predictor": "lacnet.predict", "CheckpointPredictor": "lacnet.predict",
           "InstanceCrops": "lacnet.data", "SampleDataset": "lacnet.samples", "collate_samples": "lacnet.samples"}
__all__ = list(EXPORTS)
__getattr__ = lazy_exports(__name__, EXPORTS)
