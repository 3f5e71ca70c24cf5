"""The ``amodal`` command line (``amodal.cli``, one module per subcommand in ``amodal.commands``),
what its processes share (``amodal.runtime``), the one name -> predictor lookup
(``amodal.predictors``, ``amodal.visible_sources``), the raw-frame prediction
(``amodal.frame_prediction``), the record of the code every result ran on (``amodal.code_record``)
and the demo (the package ``amodal.demo``)."""
