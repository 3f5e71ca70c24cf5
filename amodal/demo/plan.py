"""The demo's sizes: the data, LAC-Net's schedule, the grasp scenes and the raw-frame stage
(``FULL``, ``FULL_CHAIN``; ``QUICK``, ``QUICK_CHAIN`` run every stage on tiny data), and what its
estimate of the time left starts from."""
from __future__ import annotations

from dataclasses import dataclass, replace

from amodal.segment.presets import CPU_SMALL


@dataclass(frozen=True)
class DemoPlan:
    """Sizes of every stage."""

    train_scenes: int
    heldout_scenes: int
    views: int
    width: int
    height: int
    objects: tuple[int, int]
    foam_depth: tuple[float, float]
    steps: int
    size: int
    batch_size: int
    grasp_scenes: int
    val_images: int
    object_size: tuple[float, float] = (1.0, 1.0)  # the generator's factor on the objects' dimensions


# 48 held-out scenes (about 480 instances): fewer make the held-out set's own sampling error as
# large as the spread of the leads over seeds. Validation during training uses the first 24 images.
FULL = DemoPlan(train_scenes=160, heldout_scenes=48, views=2, width=320, height=240, objects=(3, 8),
                foam_depth=(0.01, 0.05), steps=600, size=96, batch_size=16, grasp_scenes=40,
                val_images=24)
GRASP_COVER = (0.3, 0.7)  # buried share of each grasp scene's object, as in the grasp tables of docs/EXPERIMENTS.md
GRASP_FOAM_DEPTH = (0.01, 0.03)
QUICK = DemoPlan(train_scenes=3, heldout_scenes=2, views=1, width=160, height=120, objects=(2, 3),
                 foam_depth=(0.01, 0.04), steps=4, size=64, batch_size=4, grasp_scenes=2, val_images=2)


@dataclass(frozen=True)
class ChainPlan:
    """Sizes of the raw-frame stage: segmenter steps and batch (None: the ``cpu-small`` preset's,
    sized for the demo's scenes), and text-target trials per grasp source."""

    segment_steps: int | None
    segment_batch: int | None
    target_trials: int


# The segmenter trains beside LAC-Net (``amodal.demo.run``), at 1,030 steps (the ``cpu-small``
# preset's) it was held back by its budget on real frames, and 2,060 end about when LAC-Net's 600
# do (docs/EXPERIMENTS.md, recipe v5). A target the detections do not name costs no simulation, so
# 60 targets cost little more than 30 and give the chain more found targets to be compared on.
FULL_CHAIN = ChainPlan(segment_steps=2060, segment_batch=None, target_trials=60)
QUICK_CHAIN = ChainPlan(segment_steps=2, segment_batch=2, target_trials=2)


@dataclass(frozen=True)
class TimeEstimate:
    """What the demo's estimate of its time left starts from: the stages after training took
    ``later_minutes`` on a host that trained LAC-Net at ``reference_rate`` crops/s beside the
    segmenter (measured: docs/PERFORMANCE.md, "The demo's time"); the segmenter's training at the
    plan's steps took ``segmenter_minutes``, ending with LAC-Net's. Not part of the job: it changes
    no output."""

    later_minutes: float
    reference_rate: float
    segmenter_minutes: float

    def later(self, crops_per_s: float) -> float:
        """The minutes the stages after training are expected to take on a host that trains
        LAC-Net at ``crops_per_s``: the reference minutes scaled by the reference rate."""
        return self.later_minutes * self.reference_rate / crops_per_s


FULL_ESTIMATE = TimeEstimate(later_minutes=5.3, reference_rate=11.9,  # an AVX2-only 2-core host, float32, one thread
                             segmenter_minutes=15.0)
QUICK_ESTIMATE = TimeEstimate(later_minutes=0.5, reference_rate=20.0, segmenter_minutes=0.1)


def segmenter_steps(chain: ChainPlan) -> int:
    """The steps the raw-frame stage ``chain`` trains the segmenter: its own, else the ``cpu-small``
    preset's."""
    return chain.segment_steps or CPU_SMALL.steps


def with_segmenter_steps(chain: ChainPlan, estimate: TimeEstimate,
                         steps: int | None) -> tuple[ChainPlan, TimeEstimate]:
    """The raw-frame stage's plan with the segmenter trained ``steps`` steps instead of the plan's
    (None: unchanged), and the estimate of the time left lengthened by the steps past the plan's
    (fewer save nothing: the segmenter trains beside LAC-Net)."""
    if steps is None:
        return chain, estimate
    extra = estimate.segmenter_minutes * max(0.0, steps / segmenter_steps(chain) - 1)
    return replace(chain, segment_steps=steps), replace(estimate, later_minutes=estimate.later_minutes + extra)
