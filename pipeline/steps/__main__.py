"""``python -m pipeline.steps mesh ...``: :func:`pipeline.steps.mesh.main`."""

from pipeline.steps.mesh import main

raise SystemExit(main())
