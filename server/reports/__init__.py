"""The reports' pipelines: read an export or the database, join it to what `study` knows, let
`analysis` compute and render, write the files. One module per report (dog, robot_study,
live), each a straight line from its request to the written files; `coachlab report` is
their thin face (server/cli/report.py)."""
