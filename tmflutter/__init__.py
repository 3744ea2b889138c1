"""tmflutter: propeller whirl flutter with the Transfer-Matrix method.

The package is layered; every import points down (``tests/test_layout.py`` checks it):

- ``errors``, ``units``, ``workers`` (the worker pools of the identification and the study);
  ``present`` (plots and progress bars: drawing only, nothing of the science, so that a result's
  ``.plot()`` imports it downward); ``conventions`` (frames, signs, names); ``modal_fit`` (the
  matrix pencil) and the shared data types ``derivatives`` (the Rodden–Rose fit),
  ``transfer_matrix`` and ``aircraft_model`` — numpy only;
- ``io`` (files, HDF5 schemas, the study cache, shipped models);
- ``inputs`` (validated TOML inputs and the ``Case``), ``model`` (MuJoCo, strip theory, trim,
  blade modes), ``identify`` (``plan``, ``run``, ``assemble``), ``analysis`` (p-k, pylon,
  aircraft), ``validation`` (time domain, FE beam), ``study`` (the sensitivity study) and ``cli``
  on top.
"""

__version__ = "0.1.0"
