"""CLASP's terminal app (Textual): it renders ``core.assistant`` events and sends it the user's
input; no math and no physics here.

Entry points: :func:`clasp_tui.app.make_app` (tests) and :func:`clasp_tui.app.run_app` (the
``clasp`` command).
"""
