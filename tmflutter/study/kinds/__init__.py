"""The study kinds, one module each (docs/studies.md): each module's kind object implements the
protocol of ``study.kind`` and is listed in ``study.registry``."""
