# The book: the manual of the FMUs and of cosim, built by ./test.sh into target/book
# (sphinx-build -W: a broken cross-reference fails the build).
project = "sphere-fmu"
author = "sphere-fmu"
extensions = ["myst_parser"]
source_suffix = {".md": "markdown"}
# Anchors for the headings of every page, so that links name a section (page.md#section).
myst_heading_anchors = 4
# Chapters that include a part of README.md start below its top level.
suppress_warnings = ["myst.header"]
html_theme = "alabaster"
html_title = "sphere-fmu"
exclude_patterns = ["_build"]
