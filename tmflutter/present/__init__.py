"""Presentation: plots (drawing only, nothing of the science imported) and progress bars."""
