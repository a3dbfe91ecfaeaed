"""Evaluation: how well each stage does, judged by models and measures the pipeline does not use.

- :mod:`~robocodraw.evaluation.portrait`: do the drawings read as faces and as the person
  (dlib's detector and landmarks on the rendered strokes), feature coverage, cleanliness;
  :mod:`~robocodraw.evaluation.portrait_report` runs it over held-out photos (``eval-portrait``),
  against the feature curves of :mod:`~robocodraw.evaluation.feature_curves`;
- :mod:`~robocodraw.evaluation.gan`: the avatar model (Table 1's cycle losses, likeness, Fig. 7);
- :mod:`~robocodraw.evaluation.reproduction`: the paper's experiments (Tables 1 and 2, timings);
- :mod:`~robocodraw.evaluation.motion`: the simulated pen path against the planned strokes;
- :mod:`~robocodraw.evaluation.readability`, :mod:`~robocodraw.evaluation.landmarks`: the judges.
"""
