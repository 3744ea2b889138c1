"""Independent answers the tests compare with, each written from its source without the project's
code: quasi-steady strip theory from the propeller data alone (``independent_strip_theory``),
blade-element momentum theory (``bem``), a low-order flapping rotor from the textbook equations
(``flapping_rotor``), a curved 3-D Euler–Bernoulli frame (``frame_fe``), Goland's wing (``goland``),
DLR's Loads Kernel p-k on given matrices (``loads_kernel``), readers and writers of OUTPUT4, f06
and bulk data from the formats' descriptions (``output4_reference``, ``f06_reader``,
``bulk_data_reader``) and the package's import graph read from its bytecode (``import_graph``)."""
